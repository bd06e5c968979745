<!-- door-unlock: Meta-World's locked door safe (sawyer_door_lock.xml + objects/assets/doorlockA.xml)
     on the Franka scene. Safe, handle and lock base are visual (the fingers never reach them);
     the door panel and the lock bar (hinge about y, range 0..1.57, damping 2, armature 0.001,
     1 g) collide. Meta-World's scripted policy turns the lock by pushing it with the Sawyer's
     hand body, so the Franka's hand shell (visual otherwise) gets an explicit contact pair with
     the lock bar. The safe rides on heavy fixture joints (x, y). -->
<mujoco model="door_unlock">
  <include file="scene.xml"/>
  <default>
    <default class="dl_vis">
      <geom type="box" contype="0" conaffinity="0" group="1" density="0" rgba="0.45 0.45 0.5 1"/>
    </default>
    <default class="dl_col">
      <geom type="box" contype="0" conaffinity="1" condim="3" group="1" density="0"
            solimp="0.99 0.99 0.01" solref="0.01 1" rgba="0.75 0.75 0.78 1"/>
    </default>
  </default>
  <worldbody>
    <!-- default x 0.1 keeps the lock bar (level at qpos 0) clear of the hand while it settles -->
    <body name="door" pos="0.1 0.825 0.15">
      <joint name="door_x" class="fixture" axis="1 0 0"/>
      <joint name="door_y" class="fixture" axis="0 1 0"/>
      <inertial pos="0 0.021 0" mass="10.18" diaginertia="0.358 0.287 0.161"/>
      <geom class="dl_vis" pos="-0.204 0 0" size="0.016 0.106 0.15"/>
      <geom class="dl_vis" pos="0.204 0 0" size="0.016 0.106 0.15"/>
      <geom class="dl_vis" pos="0 0 0.138" size="0.188 0.106 0.012"/>
      <geom class="dl_vis" pos="0 0 -0.138" size="0.189 0.106 0.012"/>
      <geom class="dl_vis" pos="0 0.094 0" size="0.188 0.012 0.126"/>
      <body name="door_link" pos="-0.185 -0.1 0">
        <inertial pos="0.22663683 -0.0227609 -0.00575338" mass="2.638952" diaginertia="0.05229171 0.04428907 0.01407634"/>
        <geom name="door_panel" class="dl_col" pos="0.185 0 0" size="0.184 0.01 0.124" rgba="0.45 0.45 0.5 1"/>
        <geom class="dl_vis" pos="0.185 -0.009 0.061" size="0.047 0.013 0.047" rgba="0.75 0.75 0.78 1"/>
        <geom class="dl_vis" pos="0.325 -0.006 -0.05" size="0.028 0.012 0.028" rgba="0.75 0.75 0.78 1"/>
        <geom class="dl_vis" euler="1.57 0 0" pos="0.325 -0.065 -0.05" size="0.013 0.013 0.047" rgba="0.75 0.75 0.78 1"/>
        <geom class="dl_vis" euler="0 1.57 0" pos="0.381 -0.12 -0.05" size="0.019 0.019 0.075" rgba="0.75 0.75 0.78 1"/>
        <geom class="dl_vis" type="cylinder" pos="0 0 .07" size="0.013 .045"/>
        <geom class="dl_vis" type="cylinder" pos="0 0 -.07" size="0.013 .045"/>
        <body name="lock_link" pos="0.185 -0.018 0.061">
          <inertial pos="0.042 -0.024 0" mass="0.001" diaginertia="1.53666667e-07 8.66666667e-07 9.53666667e-07"/>
          <!-- armature 0.01 (Meta-World 0.001): the scene integrates damping explicitly (eulerdamp off),
               which needs damping * timestep / inertia < 2 to be stable; 0.001 gives 5 -->
          <joint name="lock_joint" type="hinge" axis="0 1 0" range="0 1.57" damping="2" armature="0.01"/>
          <geom name="lock_bar" class="dl_col" pos="0.042 -0.024 0" size="0.05 0.019 0.01" rgba="0.8 0.8 0.3 1"/>
          <site name="lockStartLock" pos="0.09 -0.04 0.01" size="0.005" rgba="1 1 1 0"/>
          <site name="lockStartUnlock" pos="0.09 -0.04 -0.01" size="0.005" rgba="0 0 0 0"/>
        </body>
      </body>
    </body>
  </worldbody>
  <contact>
    <pair geom1="hand_shell" geom2="lock_bar" condim="3" solimp="0.99 0.99 0.01" solref="0.01 1"/>
  </contact>
</mujoco>
