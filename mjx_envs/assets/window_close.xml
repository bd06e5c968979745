<!-- window-close: Meta-World's sliding window (sawyer_window_horizontal.xml +
     objects/assets/window_horiz.xml) on the Franka scene: frame and fixed pane visual, the sliding
     sash (slide 0..0.2 along x, damping 2, armature 0.001, Meta-World's computed mass and
     inertia) with its handle (three capsules, as in Meta-World) as the only collision geoms.
     Meta-World's scripted policy closes it by pushing the handle with the Sawyer's hand body, so
     the Franka's hand shell (visual otherwise) gets explicit contact pairs with the handle.
     The window rides on a heavy fixture joint along y (its randomised axis). -->
<mujoco model="window_close">
  <include file="scene.xml"/>
  <default>
    <include file="window_defaults.xml"/>
  </default>
  <worldbody>
    <body name="window" pos="0 0.825 0.2">
      <joint name="window_y" class="fixture" axis="0 1 0"/>
      <include file="window_body.xml"/>
    </body>
  </worldbody>
  <contact>
    <include file="window_contacts.xml"/>
  </contact>
</mujoco>
