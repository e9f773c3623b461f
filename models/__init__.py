"""The MJCF files of the simulated actuator (``actuator.xml``) and its bench
(``scene.xml``), and of the two-joint arm (``arm2.xml``) and its bench
(``arm2_scene.xml``, docs/arm.md).  Installed inside the ``testbed`` package as
``testbed.models``, so an installed ``sea`` finds them from any directory
(``testbed.model``)."""
