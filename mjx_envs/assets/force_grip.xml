<!-- Meta-World-like force grip (hammer.xml's grip_* actuators, shared by the puck tasks): the
     Sawyer's fingers are force driven and slow, so Meta-World's policies that start closing
     above an object rely on the pads coming down around it before they squeeze. Tasks that
     include this (inside <actuator>) drive it with mjx_envs.base.force_grip_ctrl: the Panda's
     position actuators hold the fingers open and these squeeze with act * (40 N + 8000 N/m * q)
     (~200 N per unit effort on a 4 cm object, fading towards shut), act = effort through a
     0.2 s lag, held in [0, 1] (effort <= 0: open). -->
<mujocoinclude>
    <general name="grip_left" joint="finger_left" ctrlrange="-1 1" actrange="0 1"
             dyntype="filterexact" dynprm="0.2" gaintype="affine" gainprm="-40 -8000 0"/>
    <general name="grip_right" joint="finger_right" ctrlrange="-1 1" actrange="0 1"
             dyntype="filterexact" dynprm="0.2" gaintype="affine" gainprm="-40 -8000 0"/>
</mujocoinclude>
