<!-- peg-insert-side: Meta-World's peg and hole block (sawyer_peg_insertion_side.xml,
     objects/assets/peg_block.xml) on the Franka scene. The peg: a free 24 x 3 x 3 cm box, 0.1 kg
     with Meta-World's (huge, rotation-locking) inertia, free-joint damping 0.005, MuJoCo's default
     contact (as Meta-World's); sites pegHead / pegEnd / pegGrasp. The block: Meta-World's seven
     collision boxes (condim 3, solimp / solref, 1000 kg each) around a 6 x 6 cm hole running along
     x, visible here in place of the meshes, its `hole` site and the four collision-box corner
     sites the reward reads. Meta-World moves the block per reset (x, y and +-1 mm in z): it rides
     on heavy fixture joints (x, y, z), gravity compensated. The block's geoms (contype 0) touch
     the peg and the pads, not the table. The fingers are coupled as in puck.xml. -->
<mujoco model="peg_insert_side">
  <include file="scene.xml"/>
  <asset>
    <material name="peg_block_wood" rgba="0.55 0.42 0.3 1"/>
    <material name="peg_block_red" rgba="0.55 0 0 1"/>
  </asset>
  <worldbody>
    <body name="peg" pos="0 0.6 0.03">
      <freejoint name="peg_free"/>
      <inertial pos="0 0 0" mass="0.1" diaginertia="100000 100000 100000"/>
      <geom name="peg" euler="0 1.57 0" size="0.015 0.015 0.12" type="box" mass=".1"
            rgba="0.3 1 0.3 1" contype="3" conaffinity="1" group="1"/>
      <site name="pegHead" pos="-0.1 0 0" size="0.005" rgba="0.8 0 0 1"/>
      <site name="pegEnd" pos="0.1 0 0" size="0.005" rgba="0.8 0 0 1"/>
      <site name="pegGrasp" pos=".03 .0 .01" size="0.005" rgba="0.8 0 0 1"/>
    </body>
    <body name="box_base" pos="-0.3 0.6 0" gravcomp="1">
      <joint name="box_x" class="fixture" axis="1 0 0"/>
      <joint name="box_y" class="fixture" axis="0 1 0"/>
      <joint name="box_z" class="fixture" axis="0 0 1"/>
      <body name="box" euler="0 0 1.57" gravcomp="1">
        <geom class="fixture" material="peg_block_wood" pos="0 0 0.195" size="0.09 0.1 0.005" type="box" mass="1000"/>
        <geom class="fixture" material="peg_block_wood" pos="0 0 0.05" size="0.09 0.096 0.05" type="box" mass="1000"/>
        <geom class="fixture" material="peg_block_wood" pos="-0.06 0 0.13" size="0.03 0.096 0.03" type="box" mass="1000"/>
        <geom class="fixture" material="peg_block_wood" pos="0.06 0 0.13" size="0.03 0.096 0.03" type="box" mass="1000"/>
        <geom class="fixture" material="peg_block_wood" pos="0 0 0.175" size="0.09 0.096 0.015" type="box" mass="1000"/>
        <geom class="fixture" material="peg_block_wood" pos="0.095 0 0.1" size="0.005 0.1 0.1" type="box" mass="1000"/>
        <geom class="fixture" material="peg_block_wood" pos="-0.095 0 0.1" size="0.005 0.1 0.1" type="box" mass="1000"/>
        <site name="hole" pos="0 -.096 0.13" size="0.005" rgba="0 0.8 0 1"/>
        <site name="bottom_right_corner_collision_box_1" pos="0.1 -0.11 0.01" size="0.0001"/>
        <site name="top_left_corner_collision_box_1" pos="-0.1 -.15 0.096" size="0.0001"/>
        <site name="bottom_right_corner_collision_box_2" pos="0.1 -0.11 0.16" size="0.0001"/>
        <site name="top_left_corner_collision_box_2" pos="-0.1 -.17 0.19" size="0.0001"/>
      </body>
    </body>
  </worldbody>
  <equality>
    <joint name="finger_coupling" joint1="finger_left" joint2="finger_right"/>
  </equality>
</mujoco>
