<!--
  The arm's bench (models/arm2_scene.xml) with a wall for the passivity experiment on the
  arm (scenarios/protocols/arm_passivity.py, docs/arm.md section 12).  SI units: m, kg, s.

  A fixed vertical board whose face is the plane x = 0.060 m (normal -x, facing the arm),
  spanning z -0.45 to -0.05 m: the pad's striker (half width 0.012 m along x) touches it
  when the pad's centre is at x = 0.048 m.  Frictionless normal contact (condim 1), as
  the mallet's, stiffer than its rubber: solref 0.002 s, damping ratio 1 (choice: a
  hard board, the 1 ms timestep resolves it).  Only the contact pair below touches it.
  The include comes first so that the arm's qpos/qvel layout is arm2_scene.xml's.
-->
<mujoco model="sea_arm2_wall_bench">
  <include file="arm2_scene.xml"/>

  <asset>
    <material name="board" rgba="0.55 0.45 0.35 0.5"/>
  </asset>

  <worldbody>
    <body name="wall" pos="0.110 0 -0.25">
      <geom name="wall_face" type="box" size="0.050 0.06 0.20" material="board" contype="0" conaffinity="0"
            group="1"/>
    </body>
  </worldbody>

  <contact>
    <pair name="wall_contact" geom1="wall_face" geom2="striker" condim="1" solref="0.002 1"
          solimp="0.9 0.95 0.001"/>
  </contact>
</mujoco>
