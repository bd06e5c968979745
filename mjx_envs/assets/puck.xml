<!-- reach, push, pick-place: Meta-World's puck (sawyer_reach_v3.xml, sawyer_push_v3.xml,
     sawyer_pick_place_v3.xml share it) on the Franka scene: a free cylinder of radius 2 cm and
     half-height 2 cm, 0.75 kg, Meta-World's inertia, friction and contact softness (condim 4).
     contype 3 lets the retaining walls (conaffinity 2) catch it. The three tasks differ only in
     their goal, which is drawn per reset and observed, not drawn in the scene. The gripper is
     hammer's Meta-World-like force grip (force_grip.xml): Meta-World's push and pick-place
     policies start closing 10 / 7 cm above the puck, and the Panda mapping would shut the
     fingers on top of it in one step. -->
<mujoco model="puck">
  <include file="scene.xml"/>
  <worldbody>
    <body name="obj" pos="0 0.6 0.02">
      <freejoint name="obj_free"/>
      <inertial pos="0 0 0" mass="0.75" diaginertia="8.80012e-04 8.80012e-04 8.80012e-04"/>
      <geom name="objGeom" type="cylinder" size="0.02 0.02" contype="3" conaffinity="1"
            condim="4" friction="1 0.1 0.002" density="0" solimp="0.99 0.99 0.01"
            solref="0.01 1" rgba="1 0 0 1"/>
    </body>
  </worldbody>
  <equality>
    <joint name="finger_coupling" joint1="finger_left" joint2="finger_right"/>
  </equality>
</mujoco>
