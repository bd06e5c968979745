<!-- Meta-World's sliding window (sawyer_window_horizontal.xml + objects/assets/window_horiz.xml),
     shared by window-close and window-open: the geom classes (visual boxes; the handle's three collision capsules) -->
<mujocoinclude>
    <default class="win_vis">
      <geom type="box" contype="0" conaffinity="0" group="1" density="0" rgba="0.6 0.1 0.1 1"/>
    </default>
    <default class="win_col">
      <geom type="capsule" contype="0" conaffinity="1" condim="3" group="1" density="0"
            solimp="0.99 0.99 0.01" solref="0.01 1" rgba="0.9 0.9 0.9 1"/>
    </default>
</mujocoinclude>
