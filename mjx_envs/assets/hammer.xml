<!-- hammer: Meta-World's hammer, block and nail (sawyer_hammer.xml + objects/assets/hammer.xml,
     hammerblock.xml) on the Franka scene. The hammer is free, with Meta-World's masses (handle
     0.1 kg, head 1.0 kg) and inertia; it collides with its handle capsule (r 2 cm, half length
     14 cm) and one capsule along y for its head (radius of the 3.8 cm face discs, ends at their faces, so it rolls and tilts onto the handle like Meta-World's discs), since MJX
     has no cylinder-box contacts. The nail slides along y (0..0.1, damping 2, armature 0.001) and
     its head disc collides as a box; the block (fixed, as in Meta-World) is one collision box.
     The hammer starts at rest on the table (Meta-World drops it into the table at z = 0 and
     lets the contacts pop it out).
     Gripper (hammer only; see Hammer._gripper_ctrl): Meta-World's Sawyer fingers are force
     driven (position actuators, kp 400, aimed at +-effort, far past the 4 cm travel: ~400 N per
     unit effort) and slow (armature 100, damping 1000: ~10 env steps to close), so effort 0 is
     open and the pads come down around the handle before they squeeze. The robot-wide Panda
     mapping half-closes at effort 0 and closes in one step, on top of the handle, with 40 N at
     most, so the 1 kg head makes the hammer slide and pitch in the 1.8 cm pads. Here the
     Panda's position actuators only hold the fingers open (target 0.04) and the two grip_*
     actuators below squeeze with ~200 N per unit of effort > 0, through a 0.2 s lag. -->
<mujoco model="hammer">
  <include file="scene.xml"/>
  <default>
    <default class="hmr_vis">
      <geom contype="0" conaffinity="0" group="1" density="0"/>
    </default>
    <default class="hmr_col">
      <geom contype="3" conaffinity="1" condim="3" group="3" density="0"
            solimp="0.99 0.99 0.01" solref="0.01 1" rgba="0.3 0.3 1 0.5"/>
    </default>
  </default>
  <worldbody>
    <body name="hammer" pos="0 0.45 0.03">
      <freejoint name="hammer_free"/>
      <inertial pos="0.145454545 0 0" quat="-2.59932576e-05 7.07035835e-01 -2.59728222e-05 7.07177719e-01"
                mass="1.1" diaginertia="0.00551808 0.00367168 0.00240685"/>
      <geom name="HammerHandle" class="hmr_vis" type="capsule" euler="0 1.57 0" size="0.02 0.14" rgba="0.6 0.1 0.1 1"/>
      <geom name="HammerHead" class="hmr_vis" type="cylinder" euler="0 1.57 0" pos="0.16 0 0" size="0.026 0.025" rgba="0.7 0.7 0.72 1"/>
      <geom class="hmr_vis" type="cylinder" euler="1.57 0 0" pos="0.16 0.026 0" size="0.02 0.015" rgba="0.7 0.7 0.72 1"/>
      <geom class="hmr_vis" type="cylinder" euler="1.57 0 0" pos="0.16 0.056 0" size="0.038 0.016" rgba="0.7 0.7 0.72 1"/>
      <geom class="hmr_vis" type="cylinder" euler="1.57 0 0" pos="0.16 -0.056 0" size="0.038 0.016" rgba="0.7 0.7 0.72 1"/>
      <geom class="hmr_vis" type="cylinder" euler="1.57 0 0" pos="0.16 -0.026 0" size="0.02 0.015" rgba="0.7 0.7 0.72 1"/>
      <geom name="handle_col" class="hmr_col" type="capsule" euler="0 1.57 0" size="0.02 0.14" friction="1 0.005 0.0001"/>
      <geom name="head_col" class="hmr_col" type="capsule" euler="1.57 0 0" pos="0.16 0 0" size="0.038 0.034"/>
    </body>
    <body name="box" pos="0.24 0.85 0">
      <geom name="block" class="fixture" type="box" pos="0 0 0.11" size="0.1 0.1 0.11" rgba="0.55 0.4 0.25 1"/>
      <site name="nailHead" pos="0 -.215 .11" size="0.005" rgba="0.8 0 0 0"/>
      <site name="goal" pos="0 -0.11 0.11" size="0.005" rgba="0 0.8 0 0"/>
      <body name="nail_link" pos="0 -0.21 0.11">
        <inertial pos="0 0.02425532 0" quat="0.7071989 0.70701465 0 0" mass="0.0885929"
                  diaginertia="1.29370037e-04 1.29370022e-04 2.47871806e-05"/>
        <joint name="NailSlideJoint" type="slide" axis="0 1 0" range="0 0.1" damping="2" armature="0.001"/>
        <geom class="hmr_vis" type="cylinder" euler="1.57 0 0" pos="0 0.057 0" size="0.01 0.06" rgba="0.7 0.7 0.72 1"/>
        <geom class="hmr_vis" type="cylinder" euler="1.57 0 0" size="0.03 0.009" rgba="0.7 0.7 0.72 1"/>
        <geom name="nail_head" class="fixture" type="box" size="0.03 0.009 0.03" group="3"/>
      </body>
    </body>
  </worldbody>
  <actuator>
    <!-- ctrl = effort in [-1, 1] through a 0.2 s lag (filterexact) -> act, held in [0, 1]: a
         positive effort squeezes, a negative one only brings act back to 0 sooner (Meta-World's
         effort -1 opens fast, 0 slowly). Force on each finger's q (0.04 open .. 0 shut) =
         -act * (40 N + 8000 N/m * q): 200 N per unit effort on the 4 cm handle (q = 0.02),
         fading towards shut, so an empty grip stops at q ~ 0 (at effort 1 the Panda servo's
         40 N there balances it) instead of driving the fingers through their soft joint limits
         and each other. -->
    <include file="force_grip.xml"/>
  </actuator>
</mujoco>
