<!-- Meta-World's sliding window (sawyer_window_horizontal.xml + objects/assets/window_horiz.xml),
     shared by window-close and window-open: the frame and fixed pane (visual), the sliding sash
     (slide 0..0.2 along x, damping 2, armature 0.001, Meta-World's computed mass and inertia) with
     its handle capsules and the handleOpenStart / handleCloseStart sites; the task file wraps it in
     the window body with the fixture joints of its randomised axes -->
<mujocoinclude>
      <inertial pos="0 0 0" mass="1" diaginertia="0.01 0.01 0.01"/>
      <geom class="win_vis" pos="-0.216 0 0" size="0.015 0.03 0.181"/>
      <geom class="win_vis" pos="0 0 -0.192" size="0.25 0.06 0.01"/>
      <geom class="win_vis" pos="0.216 0 0" size="0.015 0.03 0.181"/>
      <geom class="win_vis" pos="0 0 -0.166" size="0.201 0.03 0.015"/>
      <geom class="win_vis" pos="0 0 0.166" size="0.201 0.03 0.015"/>
      <body name="windowb_a">
        <inertial pos="-0.08676913 -0.01886872 0" mass="0.6377869" diaginertia="0.00946201 0.0062119 0.00368036"/>
        <joint name="window_slide" type="slide" axis="1 0 0" range="0 0.2" damping="2" armature="0.001"/>
        <geom class="win_vis" pos="-0.014 -0.013 0" size="0.014 0.012 0.15"/>
        <geom class="win_vis" pos="-0.19 -0.013 0" size="0.01 0.012 0.15"/>
        <geom class="win_vis" pos="-0.104 -0.013 0.14" size="0.076 0.012 0.01"/>
        <geom class="win_vis" pos="-0.104 -0.013 -0.14" size="0.076 0.012 0.01"/>
        <geom class="win_vis" pos="-0.104 -0.018 0" size="0.076 0.001 0.13" rgba="0.7 0.85 0.9 0.4"/>
        <geom class="win_vis" type="cylinder" euler="1.57 0 0" pos="-0.014 -0.028 0.045" size="0.012 0.003" rgba="0.9 0.9 0.9 1"/>
        <geom class="win_vis" type="cylinder" euler="1.57 0 0" pos="-0.014 -0.028 -0.045" size="0.012 0.003" rgba="0.9 0.9 0.9 1"/>
        <geom name="handle_top" class="win_col" euler="1.57 0 0" pos="-0.014 -0.06 0.045" size="0.008 0.035"/>
        <geom name="handle_bottom" class="win_col" euler="1.57 0 0" pos="-0.014 -0.06 -0.045" size="0.008 0.035"/>
        <geom name="handle_bar" class="win_col" pos="-0.014 -0.095 0" size="0.008 0.045"/>
        <site name="handleOpenStart" pos="-0.04 -0.095 0" size="0.005" rgba="1 0 0 0"/>
        <site name="handleCloseStart" pos="0.01 -0.095 0" size="0.005" rgba="0 1 0 0"/>
      </body>
      <body name="windowb_b" pos="0.1 0.013 0">
        <geom class="win_vis" pos="0 0 -0.14" size="0.08 0.012 0.01"/>
        <geom class="win_vis" pos="0 0 0.14" size="0.08 0.012 0.01"/>
        <geom class="win_vis" pos="0 -0.005 0" size="0.08 0.001 0.13" rgba="0.7 0.85 0.9 0.4"/>
        <geom class="win_vis" pos="-0.09 0 0" size="0.01 0.012 0.15"/>
        <geom class="win_vis" pos="0.09 0 0" size="0.01 0.012 0.15"/>
      </body>
</mujocoinclude>
