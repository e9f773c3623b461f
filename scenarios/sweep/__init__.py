"""Robustness sweeps (``sea sweep``): the spec (``spec``), its tasks (``tasks``), the
engines that run them (``engines``: serial, a process pool, Ray), the journal
(``journal``), the aggregates (``aggregate``), the detection methods a task runs
(``detection``), the working folder (``workdir``), the figures (``figures``) and the
command (``command``).  Nothing is imported here, so that ``sea sweep --help`` stays fast."""
