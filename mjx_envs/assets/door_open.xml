<!-- door-open: Meta-World's door safe (sawyer_door_pull.xml + objects/assets/doorlockB.xml) on
     the Franka scene. The safe is visual (the fingers never reach it); the door (hinge range
     -2..0 rad, damping 2, armature 0.001, Meta-World's computed mass and inertia) collides with
     its panel box and its handle: the rod and the two grip cylinders become capsules of the same
     radii and overall lengths (MJX has no cylinder-box contacts). "handle" is Meta-World's
     handle mesh geom frame (visual here), which the observation reads. The safe rides on heavy
     fixture joints (x, y). -->
<mujoco model="door_open">
  <include file="scene.xml"/>
  <default>
    <default class="door_vis">
      <geom type="box" contype="0" conaffinity="0" group="1" density="0" rgba="0.45 0.45 0.5 1"/>
    </default>
    <default class="door_col">
      <geom contype="0" conaffinity="1" condim="3" group="1" density="0"
            solimp="0.99 0.99 0.01" solref="0.01 1" rgba="0.75 0.75 0.78 1"/>
    </default>
  </default>
  <worldbody>
    <body name="door" pos="0.05 0.9 0.15">
      <joint name="door_x" class="fixture" axis="1 0 0"/>
      <joint name="door_y" class="fixture" axis="0 1 0"/>
      <inertial pos="0 0.021 0" mass="10.18" diaginertia="0.358 0.287 0.161"/>
      <geom class="door_vis" pos="-0.204 0 0" size="0.016 0.106 0.15"/>
      <geom class="door_vis" pos="0.204 0 0" size="0.016 0.106 0.15"/>
      <geom class="door_vis" pos="0 0 0.138" size="0.188 0.106 0.012"/>
      <geom class="door_vis" pos="0 0 -0.138" size="0.189 0.106 0.012"/>
      <geom class="door_vis" pos="0 0.094 0" size="0.188 0.012 0.126"/>
      <body name="door_link" pos="-0.185 -0.1 0">
        <inertial pos="0.22370159 -0.02042807 0" quat="0.55544607 0.55543384 0.43759147 0.43759184"
                  mass="2.2298223" diaginertia="0.0436175 0.03733801 0.0116904"/>
        <joint name="doorjoint" type="hinge" axis="0 0 1" range="-2 0" damping="2" armature="0.001"/>
        <geom class="door_vis" type="cylinder" pos="0 0 0.07" size="0.013 0.045"/>
        <geom class="door_vis" type="cylinder" pos="0 0 -0.07" size="0.013 0.045"/>
        <geom class="door_vis" type="cylinder" euler="1.57 0 0" pos="0.325 -0.006 0" size="0.028 0.012" rgba="0.75 0.75 0.78 1"/>
        <geom name="handle" class="door_vis" type="box" pos="0.375721629 -0.107139896 0.0000359487"
              quat="0.15117107 0.6907585 -0.15062095 0.69087866" size="0.002 0.002 0.002" rgba="0 0 0 0"/>
        <geom name="door_panel" class="door_col" type="box" pos="0.185 0 0" size="0.18 0.01 0.123" rgba="0.45 0.45 0.5 1"/>
        <!-- cylinders (r, half length): rod (0.013, 0.047) along y, grips (0.019, 0.075) and
             (0.023, 0.054) along x; capsule half lengths are shortened by r to keep the ends -->
        <geom name="handle_rod" class="door_col" type="capsule" euler="1.57 0 0" pos="0.325 -0.065 0" size="0.013 0.034"/>
        <geom name="handle_grip" class="door_col" type="capsule" euler="0 1.57 0" pos="0.381 -0.12 0" size="0.019 0.056"/>
        <geom name="handle_grip2" class="door_col" type="capsule" euler="0 1.57 0" pos="0.395 -0.12 0" size="0.023 0.031"/>
      </body>
    </body>
  </worldbody>
</mujoco>
