"""Each scenario's command-line options: ``scenarios.cli.args.MOD`` has ``DESCRIPTION``,
``add_arguments(parser)`` and ``config_from_args(args)`` for ``scenarios.MOD``'s Config
(scenarios.cli.registry puts them together).  Light: importing one imports no numerics,
so that ``sea run NAME --help`` and every refusal of bad input answer fast
(tests/scenarios/test_fast_answers.py); ``impedance`` holds what the three impedance
experiments share."""
