<!-- drawer-open / drawer-close: Meta-World's drawer (collision boxes and handle capsules, masses
     and slide range) on the Franka scene. The case rides on heavy fixture joints so that its
     reset position can be randomised per env in Data (MJX cannot move mocap children). -->
<mujoco model="drawer">
  <include file="scene.xml"/>
  <default>
    <default class="drawer">
      <geom type="box" contype="1" conaffinity="1" condim="3" group="1" rgba="0.4 0.65 0.4 1"
            solimp="0.99 0.99 0.01" solref="0.01 1"/>
    </default>
  </default>
  <worldbody>
    <body name="drawer" pos="0 0.9 0">
      <joint name="drawer_x" class="fixture" axis="1 0 0"/>
      <body name="drawercase_link" pos="0 0 0.084">
        <inertial pos="0 0 0" mass="0.25" diaginertia="0.002 0.002 0.002"/>
        <geom class="drawer" pos="-0.11 0 0" size="0.008 0.1 0.084" contype="0" conaffinity="0"/>
        <geom class="drawer" pos="0.11 0 0" size="0.008 0.1 0.084" contype="0" conaffinity="0"/>
        <geom class="drawer" pos="0 0.092 -0.008" size="0.102 0.008 0.076" contype="0" conaffinity="0"/>
        <geom class="drawer" pos="0 -0.008 -0.07" size="0.102 0.092 0.014" contype="0" conaffinity="0"/>
        <geom class="drawer" pos="0 0 0.076" size="0.102 0.1 0.008" contype="0"/>
        <body name="drawer_link" pos="0 -0.01 0.006">
          <joint name="drawer_slide" type="slide" axis="0 1 0" range="-0.16 0" damping="2" armature="0.001"/>
          <geom class="drawer" pos="0 -0.082 0.008" size="0.1 0.008 0.052" mass="0.04" contype="0" rgba="0.45 0.7 0.45 1"/>
          <geom class="drawer" pos="0 0.082 0.008" size="0.1 0.008 0.052" mass="0.04" contype="0" conaffinity="0"/>
          <geom class="drawer" pos="-0.092 0 0.008" size="0.008 0.074 0.052" mass="0.04" contype="0" conaffinity="0"/>
          <geom class="drawer" pos="0.092 0 0.008" size="0.008 0.074 0.052" mass="0.04" contype="0" conaffinity="0"/>
          <geom class="drawer" pos="0 0 -0.052" size="0.1 0.09 0.008" mass="0.04" contype="0" conaffinity="0"/>
          <geom name="handle_left" class="drawer" type="capsule" euler="1.571 0 0" pos="-0.05 -0.12 0" size="0.009 0.03" mass="0.06" contype="0" rgba="0.75 0.75 0.75 1"/>
          <geom name="handle" class="drawer" type="box" pos="0 -0.15 0" size="0.05 0.009 0.009" mass="0.06" contype="0" rgba="0.75 0.75 0.75 1"/>
          <geom name="handle_right" class="drawer" type="capsule" euler="1.57 0 0" pos="0.05 -0.12 0" size="0.009 0.03" mass="0.06" contype="0" rgba="0.75 0.75 0.75 1"/>
        </body>
      </body>
    </body>
    <site name="goal" pos="0 0.74 0.09" size="0.02" rgba="0 0.8 0 1"/>
  </worldbody>
</mujoco>
