"""What a run shows a person: the Rerun recording of every scenario (``recording``, its
layout ``blueprint`` and the file format read back ``rrd_format``), the passivity
figures (``passivity_figures``) and ``sea reproduce``'s REPORT.md (``reproduce``).
Numerics never live here; the scenarios hand their data objects over."""
