"""The simulated push_to_target: its layouts, its success check, its oracle, and a seeded
episode through the whole pipeline (plan, approve, sense, perceive, push) that solves."""

from __future__ import annotations

import dataclasses
import math
from typing import Any

import numpy as np
import pytest

from hammr.approval import always_approve
from hammr.errors import InvalidInputError
from hammr.pipeline import run
from hammr.planner import Planner
from hammr.sim import MujocoBackend
from hammr.sim.oracle import run_episode
from hammr.sim.tasks import get_task
from hammr.sim.tasks.push_to_target import COLOURS, PushToTarget
from hammr.sim.tasks.reach import workable

TASK = PushToTarget()


@pytest.fixture(scope="module")
def backend() -> MujocoBackend:
    return MujocoBackend()


def test_variations_pair_a_target_colour_with_another_block_colour() -> None:
    pairs = {(TASK.parameters(v)["destination"], TASK.parameters(v)["color"]) for v in range(42)}
    assert len(pairs) == TASK.num_variations == 42
    for v in range(TASK.num_variations):
        params = TASK.parameters(v)
        target = str(params["destination"]).removesuffix(" target square")
        assert target in COLOURS and params["color"] in COLOURS and params["color"] != target
    assert get_task("SlideBlockToColorTarget") is get_task("push_to_target")


@pytest.mark.parametrize("seed", range(6))
def test_layouts_place_the_block_10_to_25_cm_from_its_target_among_distractors(
    seed: int,
) -> None:
    v = (seed * 11) % TASK.num_variations
    layout = TASK.sample(np.random.default_rng(seed), v)
    assert workable(layout)
    squares = [o for o in layout.objects.values() if o.kind == "plate"]
    assert len(squares) == 4 and len({o.color for o in squares}) == 4
    assert layout.objects["target"].color == str(TASK.parameters(v)["destination"]).split()[0]
    positions = {b.name: np.asarray(b.pos) for b in layout.bodies}
    block = positions[layout.objects["block"].body]
    target = positions[layout.objects["target"].body]
    assert 0.10 - 1e-9 <= math.dist(block[:2], target[:2]) <= 0.25 + 1e-9
    for role, obj in layout.objects.items():
        if role.startswith("distractor"):
            assert math.dist(block[:2], positions[obj.body][:2]) >= 0.10 - 1e-9


def test_bad_variation_is_refused() -> None:
    with pytest.raises(InvalidInputError, match="variations 0"):
        TASK.sample(np.random.default_rng(0), TASK.num_variations)


def test_the_oracle_pushes_the_block_onto_its_target(backend: MujocoBackend) -> None:
    backend.load_task("push_to_target", seed=21, variation=9)
    assert not backend.scorer.task_success()  # it starts 10-25 cm away
    outcome = run_episode(backend, "push_to_target", variation=9, seed=21)
    assert outcome.success, outcome.notes
    truth = backend.ground_truth()
    block, square = truth.objects["block"].position, truth.objects["target"].position
    assert math.dist(block[:2], square[:2]) < 0.03


def test_a_seeded_episode_through_run_solves(backend: MujocoBackend) -> None:
    result = run(
        "push the red block to the green target",
        approve=always_approve,
        backend=backend,
        planner=Planner(),
        seed=5,
        scorer=backend.scorer,
    )
    assert result.plan.task == "push_to_target"
    assert result.executed and result.solved, result.error
    truth = backend.ground_truth()
    assert truth.objects["block"].color == "red" and truth.objects["target"].color == "green"


class _FixedWrist:
    """The simulator behind a wrist that cannot turn and a tool that only points down: any
    yaw or approach is refused."""

    def __init__(self, inner: MujocoBackend) -> None:
        self._inner = inner

    def __getattr__(self, name: str) -> Any:
        return getattr(self._inner, name)

    @property
    def capabilities(self) -> Any:
        caps = self._inner.capabilities
        return dataclasses.replace(caps, approach="down", max_tilt=0.0, yaw_range=None)

    def move_to_position(self, position: Any, *, yaw: Any = None, speed: Any = None,
                         approach: Any = None) -> Any:  # fmt: skip
        if yaw is not None or approach is not None:
            raise InvalidInputError("This wrist cannot turn or tilt.")
        return self._inner.move_to_position(position, speed=speed)

    def reachable(self, position: Any, *, yaw: Any = None, approach: Any = None) -> Any:
        if yaw is not None or approach is not None:
            raise InvalidInputError("This wrist cannot turn or tilt.")
        return self._inner.reachable(position)


def test_a_wrist_that_cannot_turn_pushes_straight_down_with_the_yaw_it_has(
    backend: MujocoBackend,
) -> None:
    v = 5
    result = run(
        TASK.descriptions(v)[0],
        approve=always_approve,
        backend=_FixedWrist(backend),  # type: ignore[arg-type]
        planner=Planner(),
        seed=301,
        variation=v,
        scorer=backend.scorer,
    )
    assert result.executed and result.solved, result.error
