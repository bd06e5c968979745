<!-- Meta-World-like base scene for the Franka: options, table, walls, lights, cameras, the hand
     mocap target, and the Panda. Task files include this inside <mujoco> and add their objects. -->
<mujocoinclude>
  <!-- Meta-World steps at 2.5 ms; few solver iterations keep MJX fast (MuJoCo Playground's Panda
       tasks use the same budget). -->
  <option timestep="0.0025" iterations="6" ls_iterations="8" solver="Newton" cone="pyramidal">
    <flag eulerdamp="disable"/>
  </option>
  <compiler angle="radian" autolimits="true"/>
  <size memory="4M"/>
  <visual>
    <headlight ambient="0.4 0.4 0.4" diffuse="0.6 0.6 0.6"/>
    <map znear="0.01"/>
    <global offwidth="640" offheight="480"/>
  </visual>
  <asset>
    <texture type="skybox" builtin="gradient" rgb1=".50 .495 .48" rgb2=".50 .495 .48" width="32" height="32"/>
    <material name="table_wood" rgba="0.62 0.45 0.3 1"/>
    <material name="floor_mat" rgba="0.25 0.27 0.3 1"/>
    <material name="wall_metal" rgba="0.55 0.57 0.6 1"/>
    <material name="panda_white" rgba="0.92 0.92 0.92 1"/>
  </asset>
  <default>
    <default class="panda">
      <joint armature="0.1" damping="5" frictionloss="0"/>
      <geom contype="0" conaffinity="0" group="1" material="panda_white"/>
      <default class="panda_vis"><geom contype="0" conaffinity="0" density="0"/></default>
      <default class="panda_finger">
        <joint type="slide" axis="0 1 0" range="0 0.04" armature="0.01" damping="2"/>
      </default>
      <default class="panda_pad">
        <geom type="box" size="0.009 0.006 0.027" contype="1" conaffinity="1" condim="4"
              friction="2 0.1 0.002" solimp="0.95 0.99 0.001" solref="0.01 1" rgba="0.2 0.2 0.2 1"/>
      </default>
    </default>
    <!-- static task furniture that fingers touch -->
    <default class="fixture">
      <joint type="slide" armature="100000" damping="0" limited="false"/>
      <geom contype="0" conaffinity="1" condim="3" group="1" solimp="0.99 0.99 0.01" solref="0.01 1"/>
    </default>
  </default>
  <worldbody>
    <light directional="true" castshadow="false" diffuse=".3 .3 .3" specular=".3 .3 .3" pos="-1 -1 1" dir="1 1 -1"/>
    <light directional="true" castshadow="false" diffuse=".3 .3 .3" specular=".3 .3 .3" pos="1 -1 1" dir="-1 1 -1"/>
    <light directional="true" castshadow="false" diffuse=".3 .3 .3" specular=".3 .3 .3" pos="0 1 1" dir="0 -1 -1"/>
    <!-- cameras: Meta-World's corner view (upright), a top view, one behind the gripper -->
    <camera name="corner" mode="fixed" pos="-1.1 -0.4 0.6" xyaxes="1 -1 0 0.2 0.2 1" fovy="45"/>
    <camera name="topview" mode="fixed" pos="0 0.5 1.5" fovy="45"/>
    <camera name="corner2" mode="fixed" pos="1.3 -0.2 1.1" xyaxes="0.6 0.8 0 -0.45 0.34 0.83" fovy="60"/>
    <geom name="floor" type="plane" size="4 4 0.1" pos="0 0 -0.913" material="floor_mat" contype="0" conaffinity="0"/>
    <body name="table" pos="0 0.6 0">
      <geom type="box" size="0.7 0.4 0.027" pos="0 0 -0.027" material="table_wood" contype="0" conaffinity="0"/>
      <geom type="box" size="0.65 0.35 0.43" pos="0 0 -0.48" material="table_wood" contype="0" conaffinity="0"/>
      <!-- collision: the table top as a plane (cheap in MJX); objects and pads rest on it -->
      <geom name="table_top" type="plane" size="0.7 0.4 0.1" contype="0" conaffinity="1" group="3"/>
    </body>
    <!-- retaining walls: collide with loose objects only (contype 2), not with the fingers -->
    <body name="walls" pos="0 0.6 0.06">
      <geom type="box" size=".7 .01 .06" pos="0 -0.39 0" material="wall_metal" contype="0" conaffinity="2"/>
      <geom type="box" size=".7 .01 .06" pos="0 0.39 0" material="wall_metal" contype="0" conaffinity="2"/>
      <geom type="box" size=".01 .38 .06" pos="-.69 0 0" material="wall_metal" contype="0" conaffinity="2"/>
      <geom type="box" size=".01 .38 .06" pos=".69 0 0" material="wall_metal" contype="0" conaffinity="2"/>
    </body>
    <body name="mocap" mocap="true" pos="0 0.6 0.2" quat="0 1 0 0"/>
    <geom name="pedestal" type="box" size="0.12 0.12 0.45" pos="0 0.1 -0.45" material="wall_metal" contype="0" conaffinity="0"/>
    <include file="panda.xml"/>
  </worldbody>
  <equality>
    <!-- the hand follows the mocap target through a soft weld, as in Meta-World -->
    <weld name="hand_weld" body1="mocap" body2="mw_hand" solref="0.02 1" relpose="0 0 0 1 0 0 0"/>
  </equality>
  <contact>
    <exclude body1="hand" body2="left_finger"/>
    <exclude body1="hand" body2="right_finger"/>
    <exclude body1="left_finger" body2="right_finger"/>
  </contact>
  <actuator>
    <!-- gripper: a[3] in [-1, 1] maps to finger targets 0.04 (open) .. 0 (closed) -->
    <position name="finger_left" joint="finger_left" kp="1000" kv="10" ctrlrange="-0.02 0.06"/>
    <position name="finger_right" joint="finger_right" kp="1000" kv="10" ctrlrange="-0.02 0.06"/>
  </actuator>
</mujocoinclude>
