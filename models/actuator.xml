<!--
  Series-elastic test actuator of Haninger & Tomizuka, "Nonparametric Inverse Dynamic
  Models for Multimodal Interactive Robots" (Section VI), rebuilt for simulation.

  Motor rotor -> torsion spring -> load link, one hinge axis, the link swinging in a
  vertical plane.  theta is the load angle: 0 with the link hanging straight down,
  positive counter-clockwise seen from the front (the viewer at -y looking along +y,
  so both hinges turn about world -y and a positive theta moves the link towards +x).

  Reference values are those of shared/DESIGN.md section 2 ("DESIGN 2" below).  SI
  units throughout: m, kg, s, rad, N, N m.

  What MuJoCo cannot express here and testbed/ adds every step:
    * the load-dependent Coulomb level f_c(theta) = 0.05 + 0.15 |m g r sin theta| and
      its Stribeck static excess (1.3 f_c below ~0.1 rad/s): written into
      model.dof_frictionloss of the load joint (testbed/friction.py);
    * sensor models (encoder quantisation, torque-sensor noise) and the SEA torque loop.
  The load joint's frictionloss below is only the unloaded floor value.
-->
<mujoco model="sea_test_actuator">
  <compiler angle="radian" autolimits="true"/>

  <!-- 1 kHz physics = the control rate (DESIGN 2).  implicitfast treats joint and
       tendon damping implicitly.  noslip_iterations=10 stops the frictionloss creep
       below breakaway (DESIGN 2: 2.7e-2 rad in 10 s without it). -->
  <option timestep="0.001" integrator="implicitfast" gravity="0 0 -9.81"
          noslip_iterations="10">
    <!-- data.energy = [potential (gravity + spring), kinetic], used by the
         passivity storage function -->
    <flag energy="enable"/>
  </option>

  <visual>
    <global offwidth="800" offheight="600"/>
  </visual>

  <default>
    <default class="sea">
      <!-- No collisions unless a contact pair says so: the only contact is mallet/striker. -->
      <geom contype="0" conaffinity="0" group="1"/>
      <site group="3"/>

      <default class="motor_joint">
        <!-- armature: reflected rotor inertia 0.005 kg m^2 (DESIGN 2; at 0.02 the rotor
             is 2.6x the load and a torque step reaches the free load only slowly);
             frictionloss: motor-side Coulomb 0.10 N m; damping: viscous 0.05 N m s/rad -->
        <joint type="hinge" axis="0 -1 0" armature="0.005" frictionloss="0.10"
               damping="0.05" limited="false"/>
      </default>

      <default class="load_joint">
        <!-- damping: load viscous friction 0.01 N m s/rad (DESIGN 2).
             frictionloss: floor of f_c(theta), overwritten each step by testbed.
             range: +-1.75 rad, beyond the +-1.5 rad range of motion; solreflimit
             time constant 2 ms (2 physics steps) holds a runaway at full motor torque. -->
        <joint type="hinge" axis="0 -1 0" damping="0.01" frictionloss="0.05"
               range="-1.75 1.75" solreflimit="0.002 1" armature="0"/>
      </default>

      <default class="rubber">
        <!-- soft rubber mallet head: contact properties live on the pair below -->
        <geom type="sphere" size="0.015" rgba="0.15 0.15 0.15 1"/>
      </default>

      <default class="visual">
        <geom group="2"/>
      </default>
    </default>
  </default>

  <asset>
    <material name="aluminium" rgba="0.75 0.77 0.8 1"/>
    <material name="steel" rgba="0.45 0.47 0.5 1"/>
    <material name="rotor" rgba="0.8 0.35 0.1 1"/>
    <material name="pad" rgba="0.1 0.5 0.9 1"/>
    <material name="probe" rgba="0.2 0.8 0.3 0.6"/>
    <material name="handle" rgba="0.55 0.35 0.15 1"/>
  </asset>

  <worldbody>
    <light name="key" pos="0.3 -0.6 0.5" dir="-0.3 0.6 -0.5"/>
    <camera name="front" pos="0 -0.6 -0.05" xyaxes="1 0 0 0 0 1"/>

    <!-- Frame: a fixed plate behind the actuator (visual only). -->
    <geom name="frame" class="visual" type="box" pos="0 0.09 -0.05" size="0.12 0.005 0.15"
          material="steel"/>

    <!-- Motor rotor, on the same axis as the load, 5 cm behind it.  Its own mass sits
         on the axis (no gravity torque); the reflected inertia is the joint armature. -->
    <body name="rotor" pos="0 0.05 0" childclass="sea">
      <joint name="motor" class="motor_joint"/>
      <inertial pos="0 0 0" mass="0.05" diaginertia="1e-6 1e-6 1e-6"/>
      <geom name="rotor_disc" class="visual" type="cylinder" size="0.04 0.01"
            euler="1.5707963 0 0" material="rotor"/>
      <geom name="rotor_mark" class="visual" type="box" pos="0 -0.011 -0.025"
            size="0.003 0.001 0.015" material="steel"/>
    </body>

    <!-- Load link: 0.73 kg in all (link 0.729 + pad 0.001), centre of mass 0.100 m from
         the axis (DESIGN 2).  Inertia about the axis
         0.729 * 0.09997^2 + 5.0e-4 + 0.001 * 0.12^2 = 7.80e-3 kg m^2 (DESIGN 2: about 7.8e-3). -->
    <body name="load" pos="0 0 0" childclass="sea">
      <joint name="load" class="load_joint"/>
      <!-- COM at 0.09997 m so that, with the 1 g pad at 0.12 m, the whole load's COM is
           at 0.100 m.  diaginertia: about the COM, y is the hinge direction. -->
      <inertial pos="0 0 -0.09997" mass="0.729" diaginertia="5.0e-4 5.0e-4 1.0e-4"/>
      <geom name="link" class="visual" type="capsule" fromto="0 0 0 0 0 -0.15" size="0.008"
            material="aluminium"/>
      <geom name="payload" class="visual" type="cylinder" pos="0 0 -0.1" size="0.025 0.012"
            euler="1.5707963 0 0" material="steel"/>
      <geom name="hub" class="visual" type="cylinder" size="0.015 0.015"
            euler="1.5707963 0 0" material="steel"/>

      <!-- Contact pad, rigidly fixed to the link through a 6-axis force/torque sensor at
           0.12 m from the axis (DESIGN 2).  Everything from outside acts on the pad: the
           simulated hand (xfrc_applied at its centre of mass = the site), the mallet
           (contact with the striker) and the probe (the connect equality), so the
           sensor reads the true interaction.  Its 1 g mass keeps its own gravity and
           inertia in the reading below 1.2e-3 N m. -->
      <body name="pad" pos="0 0 -0.12">
        <inertial pos="0 0 0" mass="0.001" diaginertia="1e-8 1e-8 1e-8"/>
        <geom name="striker" type="box" size="0.012 0.015 0.012" material="pad"/>
        <!-- Site frame = pad frame: x is the tangent of positive theta, z points along
             the link away from the axis... (body frame, so it turns with the link). -->
        <site name="contact" pos="0 0 0" size="0.006"/>
      </body>
    </body>

    <!-- Rubber-headed mallet, about 0.2 kg, thrown by hand: gravcomp=1 models the hand
         carrying it on a straight flight, so throw speed and direction are exact.
         Parked out of reach between throws. -->
    <body name="mallet" pos="0.5 0 0.3" gravcomp="1" childclass="sea">
      <freejoint name="mallet"/>
      <geom name="mallet_head" class="rubber" mass="0.19"/>
      <geom name="mallet_handle" class="visual" type="capsule" fromto="0 0 0 0 0 0.12"
            size="0.005" mass="0.01" material="handle"/>
    </body>

    <!-- Probe: a position-driven (mocap) body that the rendering experiments couple
         stiffly to the contact site through the equality below. -->
    <body name="probe" mocap="true" pos="0 0 -0.12">
      <!-- massless: a mocap body's mass would only show up in data.energy -->
      <geom name="probe_tip" class="visual" type="sphere" size="0.01" material="probe" density="0"/>
    </body>
  </worldbody>

  <contact>
    <!-- Soft rubber on aluminium: time constant 4 ms (>= 2 physics steps), critically
         damped; frictionless normal contact (a strike is a push along the normal). -->
    <pair name="mallet_strike" geom1="mallet_head" geom2="striker" condim="1"
          solref="0.004 1" solimp="0.9 0.95 0.001"/>
  </contact>

  <equality>
    <!-- Probe coupling: pins the pad centre to the probe (stiff: 5 ms time constant).
         Inactive unless an experiment drives the probe. -->
    <connect name="probe_coupling" body1="pad" body2="probe" anchor="0 0 0"
             active="false" solref="0.005 1"/>
  </equality>

  <tendon>
    <!-- The series spring, which is also the torque sensor: length = theta_motor - theta,
         springlength 0 (the default -1 means "automatic"), stiffness k_s = 30 N m/rad
         (DESIGN 2), small damping 0.005 N m s/rad.  It applies +k_s (theta_motor - theta)
         to the load. -->
    <fixed name="spring" stiffness="30" damping="0.005" springlength="0">
      <joint joint="motor" coef="1"/>
      <joint joint="load" coef="-1"/>
    </fixed>
  </tendon>

  <actuator>
    <!-- Direct-drive torque at the rotor (gear folded into the armature), limit 5 N m
         (DESIGN 2). -->
    <motor name="motor" joint="motor" gear="1" ctrlrange="-5 5"/>
  </actuator>

  <sensor>
    <jointpos name="theta" joint="load"/>
    <jointpos name="theta_motor" joint="motor"/>
    <jointvel name="theta_dot" joint="load"/>
    <tendonpos name="spring_deflection" tendon="spring"/>
    <!-- Ground-truth interaction at the contact site (never given to the learner). -->
    <force name="contact_force" site="contact"/>
    <torque name="contact_torque" site="contact"/>
  </sensor>

  <keyframe>
    <!-- qpos: motor, load, mallet free joint (parked).  mocap: probe at the pad. -->
    <key name="home" qpos="0 0 0.5 0 0.3 1 0 0 0" mpos="0 0 -0.12" mquat="1 0 0 0"/>
  </keyframe>
</mujoco>
