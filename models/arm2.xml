<!--
  Two-joint series-elastic arm: the test actuator of Haninger & Tomizuka, "Nonparametric
  Inverse Dynamic Models for Multimodal Interactive Robots" (Sections III and VI), grown
  to the serial manipulator of their Section III (issue 21, item 1).

  The arm alone, as a MuJoCo Menagerie robot file; the bench around it (light, camera,
  mallet, probe) is models/arm2_scene.xml, which includes this file.

  Two series-elastic revolute joints in one vertical plane (x-z), the same SEA module of
  models/actuator.xml at each: motor rotor -> torsion spring (a fixed tendon) -> link.
  The shoulder drive sits on the frame, the elbow drive rides on link 1 at the elbow
  (the usual layout of a serial SEA arm: the motor at its joint).  Joint angles are
  relative (each link's angle from its parent's), as in every serial-arm textbook:
    q1 = load_1_joint  link 1 from hanging straight down,
    q2 = load_2_joint  link 2 from link 1's direction,
    motor_k_joint      rotor k from the same reference as load_k_joint,
  positive counter-clockwise seen from the front (the viewer at -y looking along +y:
  every hinge turns about world -y, and a positive angle moves a hanging link towards
  +x), as in the actuator.  Spring k's torque is k_s (motor_k - load_k).

  "DESIGN 2" is docs/design.md section 2 (the actuator's reference plant), "ARM" is
  docs/arm.md (this arm's table, with the reason for every value that no source gives).
  SI units throughout: m, kg, s, rad, N, N m.

  What MuJoCo cannot express here and testbed adds every step (as for the actuator):
    * each load joint's dry-friction level f_c,k(q) = c0 + c1 |tau_g,k(q)| (tau_g,k: the
      gravity torque about joint k, link(s) and mounted payload; DESIGN 2's
      0.05 + 0.15 |m g r sin theta| is this law for one joint) and its Stribeck excess,
      written into model.dof_frictionloss of load_k_joint.  The sensors link_k_com,
      axis_k_pos and payload_mount_pos below give tau_g,k without another MuJoCo call
      (docs/arm.md section 3).  The frictionloss below is the floor c0;
    * sensor models and the SEA torque loops.
-->
<mujoco model="sea_arm2">
  <compiler angle="radian" autolimits="true"/>

  <!-- As models/actuator.xml (DESIGN 2): 1 kHz physics = the control rate,
       implicitfast (joint and tendon damping implicit), noslip_iterations 10 against
       frictionloss creep below breakaway; energy for the passivity bookkeeping; parked
       payloads sleep. -->
  <option timestep="0.001" integrator="implicitfast" gravity="0 0 -9.81"
          noslip_iterations="10">
    <flag energy="enable" sleep="enable"/>
  </option>

  <default>
    <default class="arm2">
      <!-- no collisions unless the scene's contact pair says so (mallet on striker) -->
      <geom contype="0" conaffinity="0" group="1"/>
      <site group="3"/>
      <!-- every hinge turns about world -y (the sign convention above) -->
      <joint type="hinge" axis="0 -1 0"/>

      <default class="motor_hinge">
        <!-- The actuator's motor side at both joints (DESIGN 2): reflected rotor inertia
             0.005 kg m^2 (armature), Coulomb 0.10 N m, viscous 0.05 N m s/rad; unlimited. -->
        <joint armature="0.005" frictionloss="0.10" damping="0.05" limited="false"/>
      </default>

      <default class="load_hinge">
        <!-- The actuator's load joint at both joints (DESIGN 2): viscous 0.01 N m s/rad;
             frictionloss 0.05 N m = the floor c0 of the load-dependent Coulomb law,
             overwritten each step by testbed; range +-1.75 rad beyond the +-1.5 rad
             range of motion, solreflimit 0.002 s (2 physics steps) holds a runaway at
             full motor torque (checked on this arm: tests/testbed/test_arm2_model.py).
             The elbow's +-1.75 rad keeps link 2 from folding onto link 1 (ARM: choice). -->
        <joint damping="0.01" frictionloss="0.05" range="-1.75 1.75" solreflimit="0.002 1"
               armature="0"/>
      </default>

      <default class="series_spring">
        <!-- The series spring = torque sensor of each joint (DESIGN 2): k_s 30 N m/rad,
             damping 0.005 N m s/rad, springlength 0 rad (relaxed at motor = load). -->
        <tendon stiffness="30" damping="0.005" springlength="0"/>
      </default>

      <default class="drive">
        <!-- direct torque at the rotor, gear folded into the armature, +-5 N m (DESIGN 2) -->
        <motor gear="1" ctrlrange="-5 5"/>
      </default>

      <default class="rotor">
        <!-- A rotor: 0.05 kg on its own axis (no gravity torque about it), 1e-6 kg m^2
             of body inertia; its reflected inertia is the joint armature (DESIGN 2, the
             actuator's rotor body). -->
        <geom type="cylinder" size="0.04 0.01" euler="1.5707963 0 0" group="2" material="rotor"/>
      </default>

      <default class="payload">
        <!-- A payload at the tip: a steel disc (radius 0.025 m, 0.024 m thick, the
             actuator's discs) with its axis along the hinges.  Parked, it floats on its
             shelf (gravcomp 1); mounted, gravcomp 0 and its weld on. -->
        <geom type="cylinder" size="0.025 0.012" euler="1.5707963 0 0" contype="0" conaffinity="0"
              group="2" material="steel"/>
      </default>

      <default class="visual">
        <geom group="2"/>
        <default class="on_axis">
          <!-- a cylinder whose axis is the hinge axis (y) -->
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
    <!-- Frame: a fixed plate behind the arm (visual only). -->
    <geom name="frame" class="visual" type="box" pos="0 0.09 -0.05" size="0.12 0.005 0.15"
          material="steel"/>

    <!-- Shoulder rotor, on the shoulder axis, 5 cm behind link 1 (as the actuator). -->
    <body name="rotor_1" pos="0 0.05 0" childclass="arm2">
      <joint name="motor_1_joint" class="motor_hinge"/>
      <inertial pos="0 0 0" mass="0.05" diaginertia="1e-6 1e-6 1e-6"/>
      <geom name="rotor_1_disc" class="rotor"/>
      <geom name="rotor_1_mark" class="visual" type="box" pos="0 -0.011 -0.025"
            size="0.003 0.001 0.015" material="steel"/>
    </body>

    <!-- Link 1 (upper arm): the paper's 0.73 kg (Sec. VII, the test actuator's load),
         centre of mass 0.100 m from the shoulder and 5.0e-4 kg m^2 about it, so
         0.73 * 0.1^2 + 5.0e-4 = 7.80e-3 kg m^2 about the shoulder: the actuator's load
         link (DESIGN 2), lengthened to l1 = 0.20 m to carry the elbow (ARM: choice, the
         COM at mid-length as on a uniform link). -->
    <body name="link_1" pos="0 0 0" childclass="arm2">
      <joint name="load_1_joint" class="load_hinge"/>
      <inertial pos="0 0 -0.1" mass="0.73" diaginertia="5.0e-4 5.0e-4 1.0e-4"/>
      <geom name="link_1_bar" class="visual" type="capsule" fromto="0 0 0 0 0 -0.2" size="0.008"
            material="aluminium"/>
      <geom name="link_1_weight" class="on_axis" pos="0 0 -0.1" size="0.025 0.012" material="steel"/>
      <geom name="shoulder_hub" class="on_axis" size="0.015 0.015" material="steel"/>
      <!-- on the shoulder axis: the anchor of joint 1's gravity torque (sensor axis_1_pos) -->
      <site name="axis_1" pos="0 0 0" size="0.004"/>

      <!-- Elbow rotor, riding on link 1 on the elbow axis (0.20 m), 5 cm behind link 2:
           the same rotor as the shoulder's; its 0.05 kg is a point mass on link 1 at
           the elbow for the shoulder. -->
      <body name="rotor_2" pos="0 0.05 -0.2">
        <joint name="motor_2_joint" class="motor_hinge"/>
        <inertial pos="0 0 0" mass="0.05" diaginertia="1e-6 1e-6 1e-6"/>
        <geom name="rotor_2_disc" class="rotor"/>
        <geom name="rotor_2_mark" class="visual" type="box" pos="0 -0.011 -0.025"
              size="0.003 0.001 0.015" material="steel"/>
      </body>

      <!-- Link 2 (forearm): 0.40 kg (ARM: choice, about half of link 1 as a forearm is
           lighter than the upper arm; it keeps the shoulder's peak gravity torque with
           the heaviest payload, 2.9 N m, well under the 5 N m drive), a uniform bar of
           0.15 m from the elbow to the pad: COM at 0.075 m, inertia about the COM
           m L^2 / 12 = 0.40 * 0.15^2 / 12 = 7.5e-4 kg m^2 (about the bar's own axis,
           z: m r^2 / 2 with r = 0.008 m, 1.3e-5). -->
      <body name="link_2" pos="0 0 -0.2">
        <joint name="load_2_joint" class="load_hinge"/>
        <inertial pos="0 0 -0.075" mass="0.40" diaginertia="7.5e-4 7.5e-4 1.3e-5"/>
        <geom name="link_2_bar" class="visual" type="capsule" fromto="0 0 0 0 0 -0.15" size="0.008"
              material="aluminium"/>
        <geom name="elbow_hub" class="on_axis" size="0.015 0.015" material="steel"/>
        <site name="axis_2" pos="0 0 0" size="0.004"/>
        <!-- Payload mount: the flange at the tip, 0.15 m from the elbow on link 2's line,
             0.035 m behind the pad along the hinge axis (so the disc and the pad do not
             overlap; an offset along the axis changes no torque about it).  The welds
             below put a mounted payload's centre here.  On link 2, not on the pad: a
             payload is the robot's load, not an external force for the pad's sensor. -->
        <site name="payload_mount" pos="0 0.035 -0.15" size="0.005"/>

        <!-- Contact pad at the tip, 0.15 m from the elbow, rigidly fixed to link 2
             through a 6-axis force/torque sensor (the actuator's pad, DESIGN 2): all
             outside forces act on it (hand, mallet, probe), so the sensor reads the
             true interaction.  1 g, 1e-8 kg m^2. -->
        <body name="pad" pos="0 0 -0.15">
          <inertial pos="0 0 0" mass="0.001" diaginertia="1e-8 1e-8 1e-8"/>
          <geom name="striker" type="box" size="0.012 0.015 0.012" material="pad"/>
          <!-- site frame = pad frame: x the tangent of positive angles, z along link 2
               away from the elbow -->
          <site name="contact" pos="0 0 0" size="0.006"/>
        </body>
      </body>
    </body>

    <!-- Payloads: three steel discs of 0.1, 0.2 and 0.3 kg for the tip (ARM: choice; at
         0.35 m from the shoulder the 0.3 kg disc adds 1.03 N m there, about what the
         actuator's 0.9 kg disc adds at 0.10 m, 0.88 N m).  Parked on shelves out of the
         arm's 0.37 m reach.  diaginertia (kg m^2) of a solid disc about its centre:
         across m (3 r^2 + h^2) / 12, along the axis m r^2 / 2 (r 0.025 m, h 0.024 m). -->
    <body name="payload_1" pos="-0.50 0 -0.45" gravcomp="1" childclass="payload">
      <freejoint name="payload_1_joint"/>
      <inertial pos="0 0 0" mass="0.1" diaginertia="2.0425e-05 3.125e-05 2.0425e-05"/>
      <geom name="payload_1_disc"/>
    </body>
    <body name="payload_2" pos="-0.57 0 -0.45" gravcomp="1" childclass="payload">
      <freejoint name="payload_2_joint"/>
      <inertial pos="0 0 0" mass="0.2" diaginertia="4.085e-05 6.25e-05 4.085e-05"/>
      <geom name="payload_2_disc"/>
    </body>
    <body name="payload_3" pos="-0.64 0 -0.45" gravcomp="1" childclass="payload">
      <freejoint name="payload_3_joint"/>
      <inertial pos="0 0 0" mass="0.3" diaginertia="6.1275e-05 9.375e-05 6.1275e-05"/>
      <geom name="payload_3_disc"/>
    </body>
  </worldbody>

  <tendon>
    <!-- length = motor_k - load_k (relative angles at both ends, so spring 2 acts
         between rotor 2 and link 2 and nowhere else); applies +k_s (motor_k - load_k)
         to link k. -->
    <fixed name="spring_1" class="series_spring">
      <joint joint="motor_1_joint" coef="1"/>
      <joint joint="load_1_joint" coef="-1"/>
    </fixed>
    <fixed name="spring_2" class="series_spring">
      <joint joint="motor_2_joint" coef="1"/>
      <joint joint="load_2_joint" coef="-1"/>
    </fixed>
  </tendon>

  <equality>
    <!-- Payload mounts at the tip flange (site payload_mount): each welds its payload to
         link 2 with its centre there, aligned with link 2 (relpose: link 2's frame seen
         from the payload's).  Inactive until a payload is mounted (eq_active).  Stiff
         as the actuator's (DESIGN 2): time constant 0.002 s, critically damped,
         impedance 0.99-0.999. -->
    <weld name="payload_1_mount" body1="payload_1" body2="link_2" relpose="0 -0.035 0.15 1 0 0 0"
          active="false" solref="0.002 1" solimp="0.99 0.999 0.001"/>
    <weld name="payload_2_mount" body1="payload_2" body2="link_2" relpose="0 -0.035 0.15 1 0 0 0"
          active="false" solref="0.002 1" solimp="0.99 0.999 0.001"/>
    <weld name="payload_3_mount" body1="payload_3" body2="link_2" relpose="0 -0.035 0.15 1 0 0 0"
          active="false" solref="0.002 1" solimp="0.99 0.999 0.001"/>
  </equality>

  <actuator>
    <motor name="motor_1" class="drive" joint="motor_1_joint"/>
    <motor name="motor_2" class="drive" joint="motor_2_joint"/>
  </actuator>

  <sensor>
    <!-- Ground-truth interaction at the tip's contact site (never given to the learner),
         in the site frame: N and N m. -->
    <force name="contact_force" site="contact"/>
    <torque name="contact_torque" site="contact"/>
    <!-- What the load-dependent friction law needs per joint, world frame, m
         (docs/arm.md section 3): the centre of mass of everything the joint carries on
         its own tree (link_k_com: link k and all beyond it, rotor 2 included for the
         shoulder), the joint's axis point, and the tip flange where a mounted payload
         sits (a welded payload is a tree of its own, outside link_k's subtree). -->
    <subtreecom name="link_1_com" body="link_1"/>
    <subtreecom name="link_2_com" body="link_2"/>
    <framepos name="axis_1_pos" objtype="site" objname="axis_1"/>
    <framepos name="axis_2_pos" objtype="site" objname="axis_2"/>
    <framepos name="payload_mount_pos" objtype="site" objname="payload_mount"/>
  </sensor>

  <keyframe>
    <!-- qpos (rad): motor_1_joint, load_1_joint, motor_2_joint, load_2_joint, the arm
         hanging at rest with the springs relaxed.  The payloads' free joints (and a
         scene's mallet) get qpos0, as MuJoCo pads a short keyframe. -->
    <key name="home" qpos="0 0 0 0"/>
  </keyframe>
</mujoco>
