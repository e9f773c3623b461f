<!--
  The test bench around the series-elastic actuator (models/actuator.xml), MuJoCo
  Menagerie style: the actuator file holds the robot, this file the scene.  This is the
  model testbed.Rig loads by default.

  Adds a light and a camera, the free rubber mallet of the impact experiments and the
  mocap probe of the rendering experiments with its coupling to the contact pad.  SI
  units: m, kg, s, rad, N, N m; "DESIGN 2" is docs/design.md section 2.

  The include comes first so that the actuator's joints keep the first qpos/qvel
  entries: its home keyframe lists only those, and MuJoCo fills the mallet's free joint
  from qpos0 (the mallet's pos below).
-->
<mujoco model="sea_test_bench">
  <include file="actuator.xml"/>

  <visual>
    <!-- offscreen buffer of the recordings, pixels -->
    <global offwidth="800" offheight="600"/>
  </visual>

  <default>
    <default class="rubber">
      <!-- Soft rubber mallet head, radius 0.015 m.  contype/conaffinity 0: it touches
           only what the contact pair below names. -->
      <geom type="sphere" size="0.015" rgba="0.15 0.15 0.15 1" contype="0" conaffinity="0"
            group="1"/>
      <!-- Soft rubber on aluminium: time constant 0.004 s (>= 2 physics steps),
           critically damped (damping ratio 1); condim 1: frictionless normal contact
           (a strike is a push along the normal). -->
      <pair condim="1" solref="0.004 1" solimp="0.9 0.95 0.001"/>
    </default>
  </default>

  <asset>
    <material name="probe" rgba="0.2 0.8 0.3 0.6"/>
    <material name="handle" rgba="0.55 0.35 0.15 1"/>
  </asset>

  <worldbody>
    <light name="key" pos="0.3 -0.6 0.5" dir="-0.3 0.6 -0.5"/>
    <camera name="front" pos="0 -0.6 -0.05" xyaxes="1 0 0 0 0 1"/>

    <!-- Rubber-headed mallet, 0.2 kg (head 0.19 + handle 0.01), thrown by hand at 1-3 m/s
         (DESIGN 2): gravcomp=1 models the hand carrying it on a straight flight, so throw
         speed and direction are exact.  pos is the park point (m), out of the link's
         reach: the rig parks the mallet at this qpos0 between throws. -->
    <body name="mallet" pos="0.5 0 0.3" gravcomp="1">
      <freejoint name="mallet_joint"/>
      <geom name="mallet_head" class="rubber" mass="0.19"/>
      <geom name="mallet_handle" class="visual" type="capsule" fromto="0 0 0 0 0 0.12"
            size="0.005" mass="0.01" material="handle"/>
    </body>

    <!-- Probe: a position-driven (mocap) body that the rendering experiments couple
         stiffly to the contact site through the equality below; the rig moves it with
         the pad (Rig.place_probe).  It must start on the pad's centre at theta = 0
         (0 0 -0.12 m, actuator.xml): the compiler takes the connect's anchor on the
         probe from this pose. -->
    <body name="probe" mocap="true" pos="0 0 -0.12">
      <!-- massless: a mocap body's mass would only show up in data.energy -->
      <geom name="probe_tip" class="visual" type="sphere" size="0.01" material="probe" density="0"/>
    </body>
  </worldbody>

  <contact>
    <pair name="mallet_strike" class="rubber" geom1="mallet_head" geom2="striker"/>
  </contact>

  <equality>
    <!-- Probe coupling: pins the pad centre to the probe, stiff (time constant 0.005 s,
         damping ratio 1).  Inactive unless an experiment drives the probe. -->
    <connect name="probe_coupling" body1="pad" body2="probe" anchor="0 0 0"
             active="false" solref="0.005 1"/>
  </equality>
</mujoco>
