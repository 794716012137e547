"""The benchmarks: each script one measurement, run from the repository root as ``python -m benchmarks.<name>``
(``python -m benchmarks all`` runs the suite); their shared helpers are in benchmarks/harness.py.

A regular package, so that ``benchmarks`` is this folder and not merged with another distribution's
top-level ``benchmarks`` namespace (torchrl ships one)."""
