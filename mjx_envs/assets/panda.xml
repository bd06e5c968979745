<!-- Franka Emika Panda built from primitives: real kinematic chain (link offsets, joint axes and
     limits as in Franka's datasheet / MuJoCo Menagerie), capsule visuals, collision only on the
     two finger pads (MJX-friendly). Included inside <worldbody> by the task scenes. -->
<mujocoinclude>
  <body name="link0" childclass="panda" pos="0 0.1 0">
    <geom class="panda_vis" type="cylinder" size="0.07 0.05" pos="0 0 0.05"/>
    <geom class="panda_vis" type="capsule" size="0.06" fromto="0 0 0.08 0 0 0.2"/>
    <body name="link1" gravcomp="1" pos="0 0 0.333">
      <inertial pos="0 -0.04 -0.05" mass="2.74" diaginertia="0.012 0.012 0.004"/>
      <joint name="joint1" axis="0 0 1" range="-2.8973 2.8973"/>
      <geom class="panda_vis" type="capsule" size="0.06" fromto="0 0 -0.13 0 0 0.02"/>
      <body name="link2" gravcomp="1" quat="1 -1 0 0">
        <inertial pos="0 -0.04 0.05" mass="2.74" diaginertia="0.012 0.012 0.004"/>
        <joint name="joint2" axis="0 0 1" range="-1.7628 1.7628"/>
        <geom class="panda_vis" type="capsule" size="0.06" fromto="0 0 -0.06 0 0 0.06"/>
        <geom class="panda_vis" type="capsule" size="0.055" fromto="0 0 0 0 -0.25 0"/>
        <body name="link3" gravcomp="1" pos="0 -0.316 0" quat="1 1 0 0">
          <inertial pos="0.04 0.02 -0.05" mass="2.38" diaginertia="0.01 0.01 0.004"/>
          <joint name="joint3" axis="0 0 1" range="-2.8973 2.8973"/>
          <geom class="panda_vis" type="capsule" size="0.055" fromto="0 0 -0.1 0 0 0"/>
          <geom class="panda_vis" type="capsule" size="0.05" fromto="0 0 0 0.0825 0 0"/>
          <body name="link4" gravcomp="1" pos="0.0825 0 0" quat="1 1 0 0">
            <inertial pos="-0.04 0.05 0.02" mass="2.38" diaginertia="0.01 0.01 0.004"/>
            <joint name="joint4" axis="0 0 1" range="-3.0718 -0.0698"/>
            <geom class="panda_vis" type="capsule" size="0.055" fromto="0 0 -0.05 0 0 0.05"/>
            <geom class="panda_vis" type="capsule" size="0.05" fromto="0 0 0 -0.0825 0.1 0"/>
            <body name="link5" gravcomp="1" pos="-0.0825 0.384 0" quat="1 -1 0 0">
              <inertial pos="0 0.04 -0.1" mass="2.74" diaginertia="0.025 0.025 0.005"/>
              <joint name="joint5" axis="0 0 1" range="-2.8973 2.8973"/>
              <geom class="panda_vis" type="capsule" size="0.05" fromto="0 0 -0.26 0 0 0"/>
              <body name="link6" gravcomp="1" quat="1 1 0 0">
                <inertial pos="0.06 0 0" mass="1.55" diaginertia="0.004 0.004 0.004"/>
                <joint name="joint6" axis="0 0 1" range="-0.0175 3.7525"/>
                <geom class="panda_vis" type="capsule" size="0.045" fromto="0 0 -0.04 0 0 0.03"/>
                <geom class="panda_vis" type="capsule" size="0.04" fromto="0 0 0 0.088 0 0"/>
                <body name="link7" gravcomp="1" pos="0.088 0 0" quat="1 1 0 0">
                  <inertial pos="0 0 0.08" mass="0.54" diaginertia="0.001 0.001 0.001"/>
                  <joint name="joint7" axis="0 0 1" range="-2.8973 2.8973"/>
                  <geom class="panda_vis" type="cylinder" size="0.04 0.05" pos="0 0 0.057"/>
                  <body name="hand" gravcomp="1" pos="0 0 0.107" quat="0.9238795 0 0 -0.3826834">
                    <inertial pos="0 0 0.03" mass="0.73" diaginertia="0.002 0.0005 0.002"/>
                    <!-- hand_shell: visual only; a task may give it explicit contact pairs with the
                         few object geoms that Meta-World's Sawyer pushes with its hand body -->
                    <geom name="hand_shell" class="panda_vis" type="box" size="0.02 0.1 0.03" pos="0 0 0.03" rgba="0.95 0.95 0.95 1"/>
                    <!-- collision for the housing's underside around the finger mounts only: it
                         catches handles above the short Panda fingers, while the 20 cm housing
                         stays visual so it does not bump into drawer cases and door frames -->
                    <geom name="hand_housing" type="box" size="0.02 0.045 0.005" pos="0 0 0.053" contype="1" conaffinity="1" condim="4" friction="2 0.1 0.002" solimp="0.95 0.99 0.001" solref="0.01 1" rgba="0.3 0.3 0.3 1"/>
                    <!-- "mw_hand": the point playing Meta-World's `hand` body: 4.5 cm above the
                         fingertip midpoint, as the Sawyer hand sits above its finger-pad tips. -->
                    <body name="mw_hand" pos="0 0 0.0674">
                      <site name="mw_hand" size="0.005" rgba="1 0 0 0"/>
                      <camera name="gripperPOV" mode="track" pos="0 0.06 -0.02" xyaxes="1 0 0 0 0.5 0.866" fovy="90"/>
                    </body>
                    <body name="left_finger" pos="0 0 0.0584">
                      <inertial pos="0 0.01 0.027" mass="0.05" diaginertia="1e-5 1e-5 1e-5"/>
                      <joint name="finger_left" class="panda_finger"/>
                      <geom name="left_pad" class="panda_pad" pos="0 0.006 0.027"/>
                      <site name="left_tip" pos="0 0 0.054" size="0.004"/>
                    </body>
                    <body name="right_finger" pos="0 0 0.0584" quat="0 0 0 1">
                      <inertial pos="0 0.01 0.027" mass="0.05" diaginertia="1e-5 1e-5 1e-5"/>
                      <joint name="finger_right" class="panda_finger"/>
                      <geom name="right_pad" class="panda_pad" pos="0 0.006 0.027"/>
                      <site name="right_tip" pos="0 0 0.054" size="0.004"/>
                    </body>
                  </body>
                </body>
              </body>
            </body>
          </body>
        </body>
      </body>
    </body>
  </body>
</mujocoinclude>
