"""The MJCF files of the simulated actuator (``actuator.xml``) and its bench
(``scene.xml``).  Installed inside the ``testbed`` package as ``testbed.models``, so
an installed ``sea`` finds them from any directory (``testbed.model``)."""
