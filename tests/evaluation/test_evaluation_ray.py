"""Episodes as Ray tasks on a local instance give the same records as in this process."""

from __future__ import annotations

import pytest

from hammr.evaluation import evaluate

ray = pytest.importorskip("ray")


def test_ray_gives_the_same_records_as_one_process() -> None:
    here = evaluate(["reach_target"], episodes=2, seed=4)
    ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False)
    try:
        there = evaluate(["reach_target"], episodes=2, seed=4, ray=True)
    finally:
        ray.shutdown()
    assert [r.outcome() for r in there] == [r.outcome() for r in here]
