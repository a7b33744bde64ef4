"""The overhead benchmark runs the oracle and the pipeline on the same episodes."""

from __future__ import annotations

import re

from hammr.evaluation.bench_overhead import main


def test_the_benchmark_prints_each_pair_and_the_medians(capsys) -> None:
    assert main(["--task", "reach_target", "--episodes", "1", "--seed", "0"]) == 0
    out = capsys.readouterr().out
    assert re.search(r"^\s+0\s+[\d.]+\s+[\d.]+\s+-?[\d.]+\s+[\d.]+\s+[\d.]+/[\d.]+\s+", out, re.M)
    assert re.search(r"^median: oracle [\d.]+ s, pipeline [\d.]+ s, extra -?[\d.]+ s", out, re.M)
    cpu = r"^median CPU: oracle [\d.]+ s, pipeline [\d.]+ s, extra -?[\d.]+ s"
    assert re.search(cpu, out, re.M)
