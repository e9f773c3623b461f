<!--
  Series-elastic test actuator of Haninger & Tomizuka, "Nonparametric Inverse Dynamic
  Models for Multimodal Interactive Robots" (Section VI), rebuilt for simulation.

  The actuator alone, as a MuJoCo Menagerie robot file: motor rotor -> torsion spring ->
  load link with its contact pad.  The bench around it (light, camera, the mallet, the
  probe) is models/scene.xml, which includes this file; the rig loads the scene.

  One hinge axis, the link swinging in a vertical plane.  theta is the load angle: 0
  with the link hanging straight down, positive counter-clockwise seen from the front
  (the viewer at -y looking along +y, so both hinges turn about world -y and a positive
  theta moves the link towards +x).

  Reference values are those of docs/design.md section 2 ("DESIGN 2" below).  SI units
  throughout: m, kg, s, rad, N, N m.

  What MuJoCo cannot express here and testbed/ adds every step:
    * the load-dependent Coulomb level f_c(theta) = 0.05 + 0.15 |m g r sin theta| and
      its Stribeck static excess (1.3 f_c below ~0.1 rad/s): written into
      model.dof_frictionloss of the load joint (testbed/friction.py);
    * sensor models (encoder quantisation, torque-sensor noise) and the SEA torque loop.
  The load joint's frictionloss below is only the unloaded floor value f_c(0).
-->
<mujoco model="sea_test_actuator">
  <compiler angle="radian" autolimits="true"/>

  <!-- timestep 0.001 s: 1 kHz physics = the control rate (DESIGN 2).  implicitfast treats
       joint and tendon damping implicitly.  noslip_iterations=10 stops the frictionloss
       creep below breakaway (DESIGN 2: 2.7e-2 rad in 10 s without it). -->
  <option timestep="0.001" integrator="implicitfast" gravity="0 0 -9.81"
          noslip_iterations="10">
    <!-- energy: data.energy = [potential (gravity + spring), kinetic], used by the
         passivity storage function.  sleep: parked free bodies (payloads, mallet)
         sleep, their 24 DOFs cost nothing until a mount, a strike or a contact wakes
         them (MuJoCo sleeping; the actuator's trees never sleep, and its trajectories
         are the same bit for bit, docs/design.md) -->
    <flag energy="enable" sleep="enable"/>
  </option>

  <default>
    <default class="sea">
      <!-- No collisions unless a contact pair says so: the only contact is the scene's
           mallet on the striker. -->
      <geom contype="0" conaffinity="0" group="1"/>
      <site group="3"/>
      <!-- Both hinges turn about world -y (the sign convention above). -->
      <joint type="hinge" axis="0 -1 0"/>

      <default class="motor_hinge">
        <!-- armature: reflected rotor inertia 0.005 kg m^2 (DESIGN 2; at 0.02 the rotor
             is 2.6x the load and a torque step reaches the free load only slowly);
             frictionloss: motor-side Coulomb 0.10 N m (DESIGN 2);
             damping: motor viscous friction 0.05 N m s/rad (DESIGN 2). -->
        <joint armature="0.005" frictionloss="0.10" damping="0.05" limited="false"/>
      </default>

      <default class="load_hinge">
        <!-- damping: load viscous friction 0.01 N m s/rad (DESIGN 2).
             frictionloss: 0.05 N m, the floor f_c(0) of the Coulomb law (DESIGN 2),
             overwritten each step by testbed.
             range: +-1.75 rad, beyond the +-1.5 rad range of motion (DESIGN 2);
             solreflimit time constant 0.002 s (2 physics steps) holds a runaway at full
             motor torque.  armature 0 kg m^2: the load's inertia is its body's. -->
        <joint damping="0.01" frictionloss="0.05" range="-1.75 1.75" solreflimit="0.002 1"
               armature="0"/>
      </default>

      <default class="series_spring">
        <!-- The series spring, which is also the torque sensor: stiffness k_s = 30 N m/rad
             (DESIGN 2), damping 0.005 N m s/rad (small, a real spring's loss),
             springlength 0 rad (the default -1 means "automatic"): the spring is relaxed
             at theta_motor = theta. -->
        <tendon stiffness="30" damping="0.005" springlength="0"/>
      </default>

      <default class="drive">
        <!-- Direct-drive torque at the rotor, gear 1 (the gear is folded into the
             armature), limit +-5 N m (DESIGN 2). -->
        <motor gear="1" ctrlrange="-5 5"/>
      </default>

      <default class="payload">
        <!-- A payload: a steel disc (radius 0.025 m, 0.024 m thick, on the hinge axis)
             that a person mounts on the link at 0.10 m from the axis.  Parked off the
             link it floats where it is (gravcomp 1: a shelf that holds it); mounted, the
             rig switches gravcomp off and its mount weld on (testbed/payloads.py).  No
             collisions. -->
        <geom type="cylinder" size="0.025 0.012" euler="1.5707963 0 0" contype="0" conaffinity="0"
              group="2" material="steel"/>
      </default>

      <default class="visual">
        <geom group="2"/>
        <default class="on_axis">
          <!-- a cylinder whose axis is the hinge axis (y): turned 90 deg about x -->
          <geom type="cylinder" euler="1.5707963 0 0"/>
        </default>
      </default>
    </default>
  </default>

  <asset>
    <material name="aluminium" rgba="0.75 0.77 0.8 1"/>
    <material name="steel" rgba="0.45 0.47 0.5 1"/>
    <material name="rotor" rgba="0.8 0.35 0.1 1"/>
    <material name="pad" rgba="0.1 0.5 0.9 1"/>
  </asset>

  <worldbody>
    <!-- Frame: a fixed plate behind the actuator (visual only). -->
    <geom name="frame" class="visual" type="box" pos="0 0.09 -0.05" size="0.12 0.005 0.15"
          material="steel"/>

    <!-- Motor rotor, on the same axis as the load, 5 cm behind it.  Its own 0.05 kg sits
         on the axis (no gravity torque), 1e-6 kg m^2 of body inertia; the reflected
         inertia is the joint armature. -->
    <body name="rotor" pos="0 0.05 0" childclass="sea">
      <joint name="motor_joint" class="motor_hinge"/>
      <inertial pos="0 0 0" mass="0.05" diaginertia="1e-6 1e-6 1e-6"/>
      <geom name="rotor_disc" class="on_axis" size="0.04 0.01" material="rotor"/>
      <geom name="rotor_mark" class="visual" type="box" pos="0 -0.011 -0.025"
            size="0.003 0.001 0.015" material="steel"/>
    </body>

    <!-- Load link: 0.73 kg in all (link 0.729 + pad 0.001), centre of mass 0.100 m from
         the axis (DESIGN 2).  Inertia about the axis
         0.729 * 0.09997^2 + 5.0e-4 + 0.001 * 0.12^2 = 7.80e-3 kg m^2 (DESIGN 2: about 7.8e-3). -->
    <body name="load" pos="0 0 0" childclass="sea">
      <joint name="load_joint" class="load_hinge"/>
      <!-- COM at 0.09997 m so that, with the 1 g pad at 0.12 m, the whole load's COM is
           at 0.100 m.  diaginertia (kg m^2): about the COM, y is the hinge direction. -->
      <inertial pos="0 0 -0.09997" mass="0.729" diaginertia="5.0e-4 5.0e-4 1.0e-4"/>
      <geom name="link" class="visual" type="capsule" fromto="0 0 0 0 0 -0.15" size="0.008"
            material="aluminium"/>
      <geom name="link_weight" class="on_axis" pos="0 0 -0.1" size="0.025 0.012" material="steel"/>
      <geom name="hub" class="on_axis" size="0.015 0.015" material="steel"/>

      <!-- Contact pad, rigidly fixed to the link through a 6-axis force/torque sensor at
           0.12 m from the axis (DESIGN 2).  Everything from outside acts on the pad: the
           simulated hand (xfrc_applied at its centre of mass = the site), the mallet
           (contact with the striker) and the probe (the scene's connect equality), so
           the sensor reads the true interaction.  Its 1 g mass (1e-8 kg m^2) keeps its
           own gravity and inertia in the reading below 1.2e-3 N m. -->
      <body name="pad" pos="0 0 -0.12">
        <inertial pos="0 0 0" mass="0.001" diaginertia="1e-8 1e-8 1e-8"/>
        <geom name="striker" type="box" size="0.012 0.015 0.012" material="pad"/>
        <!-- Site frame = pad frame: x is the tangent of positive theta, z points along
             the link away from the axis... (body frame, so it turns with the link). -->
        <site name="contact" pos="0 0 0" size="0.006"/>
      </body>
    </body>

    <!-- Payloads: three steel discs of 0.3, 0.6 and 0.9 kg (the default modes are 0,
         0.3 and 0.6 kg at 0.10 m, docs/design.md section 2; the rig may set other
         masses at run time, scaling the inertia with the mass).  Each waits on its
         shelf pose below, out of the link's reach; the diaginertia is that of a solid
         disc about its centre (kg m^2: across m (3 r^2 + h^2)/12, along the axis
         m r^2/2). -->
    <body name="payload_1" pos="-0.25 0 -0.20" gravcomp="1" childclass="payload">
      <freejoint name="payload_1_joint"/>
      <inertial pos="0 0 0" mass="0.3" diaginertia="6.128e-05 9.375e-05 6.128e-05"/>
      <geom name="payload_1_disc"/>
    </body>
    <body name="payload_2" pos="-0.32 0 -0.20" gravcomp="1" childclass="payload">
      <freejoint name="payload_2_joint"/>
      <inertial pos="0 0 0" mass="0.6" diaginertia="0.0001226 0.0001875 0.0001226"/>
      <geom name="payload_2_disc"/>
    </body>
    <body name="payload_3" pos="-0.39 0 -0.20" gravcomp="1" childclass="payload">
      <freejoint name="payload_3_joint"/>
      <inertial pos="0 0 0" mass="0.9" diaginertia="0.0001838 0.0002813 0.0001838"/>
      <geom name="payload_3_disc"/>
    </body>
  </worldbody>

  <tendon>
    <!-- length = theta_motor - theta; applies +k_s (theta_motor - theta) to the load. -->
    <fixed name="spring" class="series_spring">
      <joint joint="motor_joint" coef="1"/>
      <joint joint="load_joint" coef="-1"/>
    </fixed>
  </tendon>

  <equality>
    <!-- Payload mounts: each welds its payload to the link with its centre at 0.10 m
         from the axis on the link's line (relpose: the load's frame seen from the
         payload's).  Inactive until the rig mounts the payload (eq_active).  Stiff:
         time constant 0.002 s (2 physics steps, the least that integrates), critically
         damped, impedance 0.99-0.999; measured, 0.6 kg at 0.5 rad sags 0.03 mm and
         the static torque is 0.05 % below the rigid value (0.6 % with MuJoCo's
         default 0.9-0.95 at 0.004 s, docs/design.md section 2). -->
    <weld name="payload_1_mount" body1="payload_1" body2="load" relpose="0 0 0.1 1 0 0 0"
          active="false" solref="0.002 1" solimp="0.99 0.999 0.001"/>
    <weld name="payload_2_mount" body1="payload_2" body2="load" relpose="0 0 0.1 1 0 0 0"
          active="false" solref="0.002 1" solimp="0.99 0.999 0.001"/>
    <weld name="payload_3_mount" body1="payload_3" body2="load" relpose="0 0 0.1 1 0 0 0"
          active="false" solref="0.002 1" solimp="0.99 0.999 0.001"/>
  </equality>

  <actuator>
    <motor name="motor" class="drive" joint="motor_joint"/>
  </actuator>

  <sensor>
    <!-- Ground-truth interaction at the contact site (never given to the learner), in
         the site frame: N and N m. -->
    <force name="contact_force" site="contact"/>
    <torque name="contact_torque" site="contact"/>
  </sensor>

  <keyframe>
    <!-- qpos (rad): motor_joint, load_joint, both hanging at rest.  A scene that adds
         bodies after this file (models/scene.xml: the mallet's free joint) gets their
         qpos0 for the values not listed here, as MuJoCo pads a short keyframe. -->
    <key name="home" qpos="0 0"/>
  </keyframe>
</mujoco>
