"""What a run shows a person: each experiment's presenter ``scenarios.report.NAME``
(``present(result, out, progress) -> summary``: its files, figures, recording and
summary.json; the impedance experiments share ``rendering``, passivity's figures are
``passivity_figures``), the Rerun recording (``recording``, its layout ``blueprint`` and
the file format read back ``rrd_format``), matplotlib's file backend (``plotting``) and
``sea reproduce``'s REPORT.md (``reproduce``).  Numerics never live here; the scenarios
hand their data objects over."""
