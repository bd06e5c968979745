<!-- bin-picking: Meta-World's two bins and cube (sawyer_bin_picking.xml + objects/assets/binA.xml,
     binB.xml, objA.xml) on the Franka scene: each bin is a 1 cm floor and four 6 cm walls
     (Meta-World's collision boxes; the bins are fixed, as there), the cube a free 4 cm box of
     0.1 kg (condim 4). -->
<mujoco model="bin_picking">
  <include file="scene.xml"/>
  <default>
    <default class="bin_col">
      <geom type="box" contype="0" conaffinity="1" condim="3" group="1" density="0"
            solimp="0.99 0.99 0.01" solref="0.01 1"/>
    </default>
  </default>
  <worldbody>
    <body name="obj" pos="-0.12 0.7 0.03">
      <freejoint name="obj_free"/>
      <inertial pos="0 0 0" mass="0.1" diaginertia="2.66666667e-05 2.66666667e-05 2.66666667e-05"/>
      <geom name="objGeom" type="box" size="0.02 0.02 0.02" contype="3" conaffinity="1" condim="4"
            density="0" solimp="0.99 0.99 0.01" solref="0.01 1" rgba="0.2 0.7 0.2 1"/>
    </body>
    <body name="bin_start" pos="-0.12 0.7 0">
      <geom class="bin_col" pos="0 -0.095 0.03" size="0.1 0.005 0.03" rgba="0.7 0.15 0.15 1"/>
      <geom class="bin_col" pos="0 0.095 0.03" size="0.1 0.005 0.03" rgba="0.7 0.15 0.15 1"/>
      <geom class="bin_col" pos="0.095 0 0.03" size="0.005 0.09 0.03" rgba="0.7 0.15 0.15 1"/>
      <geom class="bin_col" pos="-0.095 0 0.03" size="0.005 0.09 0.03" rgba="0.7 0.15 0.15 1"/>
      <geom class="bin_col" pos="0 0 0.005" size="0.1 0.1 0.005" rgba="0.7 0.15 0.15 1"/>
    </body>
    <body name="bin_goal" pos="0.12 0.7 0">
      <geom class="bin_col" pos="0 -0.095 0.03" size="0.1 0.005 0.03" rgba="0.15 0.25 0.7 1"/>
      <geom class="bin_col" pos="0 0.095 0.03" size="0.1 0.005 0.03" rgba="0.15 0.25 0.7 1"/>
      <geom class="bin_col" pos="0.095 0 0.03" size="0.005 0.09 0.03" rgba="0.15 0.25 0.7 1"/>
      <geom class="bin_col" pos="-0.095 0 0.03" size="0.005 0.09 0.03" rgba="0.15 0.25 0.7 1"/>
      <geom class="bin_col" pos="0 0 0.005" size="0.1 0.1 0.005" rgba="0.15 0.25 0.7 1"/>
    </body>
  </worldbody>
</mujoco>
