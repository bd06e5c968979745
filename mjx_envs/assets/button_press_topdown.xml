<!-- button-press-topdown: Meta-World's button box (sawyer_button_press_topdown.xml +
     objects/assets/buttonbox.xml) on the Franka scene. Same frame (euler -1.57 about x), button
     slide joint, spring, damping, range and masses; the meshes become visual primitives and the
     collision cylinders boxes (MJX has no cylinder-box contacts). The box rides on heavy fixture
     joints (x, y) so that its reset position can be randomised per env in Data. -->
<mujoco model="button_press_topdown">
  <include file="scene.xml"/>
  <default>
    <default class="btn_vis">
      <geom contype="0" conaffinity="0" group="1" density="0"/>
    </default>
    <default class="btn_col">
      <geom type="box" contype="0" conaffinity="1" condim="3" group="1" density="0"
            solimp="0.99 0.99 0.01" solref="0.01 1"/>
    </default>
  </default>
  <worldbody>
    <body name="button_base" pos="0 0.85 0.115">
      <joint name="box_x" class="fixture" axis="1 0 0"/>
      <joint name="box_y" class="fixture" axis="0 1 0"/>
      <body name="box" euler="-1.57 0 0">
        <inertial pos="0 0.012 0" mass="11.24" diaginertia="0.113 0.095 0.095"/>
        <!-- housing: 24 x 20.4 x 24 cm (four collision boxes in Meta-World around the button
             hole; one visual box here, plus a thin collision slab on its top face) -->
        <geom class="btn_vis" type="box" pos="0 0.012 0" size="0.12 0.102 0.12" rgba="0.15 0.15 0.15 1"/>
        <geom class="btn_vis" type="cylinder" euler="1.57 0 0" pos="0 -0.089 0" size="0.06 0.003" rgba="0.8 0.8 0.8 1"/>
        <geom name="box_top" class="btn_col" pos="0 -0.085 0" size="0.12 0.005 0.12" rgba="0.15 0.15 0.15 1"/>
        <site name="buttonStart" pos="0 -0.1935 0" size="0.005" rgba="0 0.8 0 0"/>
        <site name="hole" pos="0 -0.1 0" size="0.005" rgba="0 0.8 0 0"/>
        <body name="button">
          <inertial pos="0 -0.1935 0" mass="0.01" diaginertia="0.001 0.001 0.001"/>
          <joint name="btnbox_joint" type="slide" axis="0 -1 0" range="-0.06 0" springref="0.5"
                 stiffness="0.5" damping="1" armature="0.001"/>
          <!-- rod r 2.1 cm and cap r 4.3 cm as in Meta-World (visual cylinders); the cap collides
               as a 8.6 x 8.6 x 2.2 cm box -->
          <geom class="btn_vis" type="cylinder" euler="1.57 0 0" pos="0 -0.128 0" size="0.021 0.039" rgba="0.15 0.15 0.15 1"/>
          <geom class="btn_vis" type="cylinder" euler="1.57 0 0" pos="0 -0.166 0" size="0.026 0.008" rgba="0.6 0 0 1"/>
          <geom class="btn_vis" type="cylinder" euler="1.57 0 0" pos="0 -0.183 0" size="0.043 0.011" rgba="0.6 0 0 1"/>
          <geom name="btnGeom" class="btn_col" pos="0 -0.183 0" size="0.043 0.011 0.043" group="3"/>
          <!-- the rod collides too (Meta-World's does), so fingers pushed through the thin cap
               under a hard press rest on it instead of passing the button -->
          <geom name="btnRod" class="btn_col" pos="0 -0.128 0" size="0.021 0.039 0.021" group="3"/>
        </body>
      </body>
    </body>
  </worldbody>
  <contact>
    <!-- a pressed cap rests on the housing's top face (q ~ -0.082, obj_to_target ~1 cm), as in
         Meta-World, whose box is welded to the world so parent-child contacts count; the fixture
         joints here make MuJoCo filter them (and btn_col geoms never collide with each other) -->
    <pair geom1="btnGeom" geom2="box_top" condim="3" solimp="0.99 0.99 0.01" solref="0.01 1"/>
  </contact>
</mujoco>
