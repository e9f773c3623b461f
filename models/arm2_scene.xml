<!--
  The test bench around the two-joint series-elastic arm (models/arm2.xml), MuJoCo
  Menagerie style, as models/scene.xml is the actuator's: the arm file holds the robot,
  this file the scene.  SI units: m, kg, s, rad, N, N m; "DESIGN 2" is docs/design.md
  section 2, "ARM" docs/arm.md.

  Adds a light and a camera, the free rubber mallet of the impact experiments and the
  mocap probe of the rendering experiments with its coupling to the tip's contact pad.
  The include comes first so that the arm's four hinges keep the first qpos/qvel
  entries: its home keyframe lists only those, and MuJoCo fills the payloads' and the
  mallet's free joints from qpos0.
-->
<mujoco model="sea_arm2_bench">
  <include file="arm2.xml"/>

  <visual>
    <!-- offscreen buffer of the recordings, pixels -->
    <global offwidth="800" offheight="600"/>
  </visual>

  <default>
    <default class="rubber">
      <!-- The actuator bench's mallet head (models/scene.xml, DESIGN 2): radius 0.015 m,
           soft rubber on aluminium (time constant 0.004 s, critically damped),
           frictionless normal contact; it touches only what the contact pair names. -->
      <geom type="sphere" size="0.015" rgba="0.15 0.15 0.15 1" contype="0" conaffinity="0"
            group="1"/>
      <pair condim="1" solref="0.004 1" solimp="0.9 0.95 0.001"/>
    </default>
  </default>

  <asset>
    <material name="probe" rgba="0.2 0.8 0.3 0.6"/>
    <material name="handle" rgba="0.55 0.35 0.15 1"/>
  </asset>

  <worldbody>
    <light name="key" pos="0.4 -0.9 0.5" dir="-0.4 0.9 -0.6"/>
    <!-- frames the arm's whole reach (0.37 m about the shoulder) -->
    <camera name="front" pos="0 -1.1 -0.1" xyaxes="1 0 0 0 0 1"/>

    <!-- Rubber-headed mallet, 0.2 kg (head 0.19 + handle 0.01), thrown by hand at
         1-3 m/s (DESIGN 2), carried on a straight flight (gravcomp 1).  pos is the park
         point (m), out of the arm's reach. -->
    <body name="mallet" pos="0.6 0 0.3" gravcomp="1">
      <freejoint name="mallet_joint"/>
      <geom name="mallet_head" class="rubber" mass="0.19"/>
      <geom name="mallet_handle" class="visual" type="capsule" fromto="0 0 0 0 0 0.12"
            size="0.005" mass="0.01" material="handle"/>
    </body>

    <!-- Probe: a mocap body coupled stiffly to the pad through the equality below.  It
         starts on the pad's centre in the home pose (0 0 -0.35 m: l1 0.20 + 0.15,
         arm2.xml): the compiler takes the connect's anchor on the probe from this pose. -->
    <body name="probe" mocap="true" pos="0 0 -0.35">
      <geom name="probe_tip" class="visual" type="sphere" size="0.01" material="probe" density="0"/>
    </body>
  </worldbody>

  <contact>
    <pair name="mallet_strike" class="rubber" geom1="mallet_head" geom2="striker"/>
  </contact>

  <equality>
    <!-- Probe coupling: pins the pad centre to the probe (0.005 s, damping ratio 1, as
         the actuator's bench).  Inactive unless an experiment drives the probe. -->
    <connect name="probe_coupling" body1="pad" body2="probe" anchor="0 0 0"
             active="false" solref="0.005 1"/>
  </equality>
</mujoco>
