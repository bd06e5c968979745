<!-- Meta-World's sliding window (sawyer_window_horizontal.xml + objects/assets/window_horiz.xml),
     shared by window-close and window-open: the Franka hand shell's contact pairs with the handle
     (Meta-World's scripted policies push the handle with the hand body) -->
<mujocoinclude>
    <pair geom1="hand_shell" geom2="handle_bar" condim="3" solimp="0.99 0.99 0.01" solref="0.01 1"/>
    <pair geom1="hand_shell" geom2="handle_top" condim="3" solimp="0.99 0.99 0.01" solref="0.01 1"/>
    <pair geom1="hand_shell" geom2="handle_bottom" condim="3" solimp="0.99 0.99 0.01" solref="0.01 1"/>
</mujocoinclude>
