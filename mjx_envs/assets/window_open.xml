<!-- window-open: Meta-World's sliding window (sawyer_window_horizontal.xml, shared with
     window-close through window_*.xml) starting shut. Meta-World randomises the window's x and y,
     so it rides on two heavy fixture joints (x, y); z is Meta-World's 0.16. -->
<mujoco model="window_open">
  <include file="scene.xml"/>
  <default>
    <include file="window_defaults.xml"/>
  </default>
  <worldbody>
    <body name="window" pos="0 0.8 0.16">
      <joint name="window_x" class="fixture" axis="1 0 0"/>
      <joint name="window_y" class="fixture" axis="0 1 0"/>
      <include file="window_body.xml"/>
    </body>
  </worldbody>
  <contact>
    <include file="window_contacts.xml"/>
  </contact>
</mujoco>
