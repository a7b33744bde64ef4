"""Benchmark scripts that read a simulator's ground truth to score what the agents did.

They sit outside the rooms the agents use (:mod:`hammr.agents`, :mod:`hammr.perception`):
ground truth is read only after the agents have answered, to count and measure. Run them as
modules, e.g. ``python -m hammr.benchmarks.perception``; their figures go into
docs/benchmarks.md with the exact command.
"""
