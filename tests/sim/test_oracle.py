"""The scripted ground-truth oracle solves each task, and its command writes the promised JSON."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from hammr.errors import InvalidInputError
from hammr.sim.backend import MujocoBackend
from hammr.sim.oracle import episode_seed, main, run_episode, run_oracle
from hammr.sim.scripted import route, segment_inside
from hammr.sim.workspace import DEFAULT_WORKSPACE

# (task, variation, seed): one seeded episode each; stack_blocks stacks 3 blocks. Every sampled
# layout keeps its work points in reach (hammr.sim.tasks.reach), so any seed will do.
EPISODES = [
    ("reach_target", 3, episode_seed(0, 3)),
    ("push_button", 5, episode_seed(0, 5)),
    ("pick_and_lift", 1, episode_seed(0, 1)),
    ("put_rubbish_in_bin", 0, episode_seed(0, 2)),
    ("stack_blocks", 1, episode_seed(0, 1)),
    ("place_on", 45, episode_seed(0, 4)),
]


@pytest.fixture(scope="module")
def backend() -> MujocoBackend:
    sim = MujocoBackend(render=False)
    yield sim
    sim.close()


@pytest.mark.parametrize(("task", "variation", "seed"), EPISODES)
def test_oracle_solves_a_seeded_episode(
    backend: MujocoBackend, task: str, variation: int, seed: int
) -> None:
    outcome = run_episode(backend, task, variation=variation, seed=seed)
    assert outcome.success, outcome.notes
    assert outcome.task == task and outcome.variation == variation and outcome.seed == seed
    assert outcome.sim_time > 0.0
    assert backend.task_success() or task == "push_button"  # the spring lifts the cap back


def test_route_detours_around_the_region_near_the_base() -> None:
    ws = DEFAULT_WORKSPACE
    start, goal = np.array([0.05, 0.32, 0.2]), np.array([0.05, -0.32, 0.2])
    assert ws.contains(start) and ws.contains(goal) and not segment_inside(ws, start, goal)
    via, end = route(ws, start, goal)
    assert end is goal and via[0] > 0.05 and via[2] == pytest.approx(0.2)
    assert segment_inside(ws, start, via) and segment_inside(ws, via, goal)
    far = np.array([0.6, 0.1, 0.1])
    assert len(route(ws, goal, far)) == 1  # a straight line in reach needs no detour


def test_oracle_episode_is_reproducible(backend: MujocoBackend) -> None:
    a = run_episode(backend, "pick_and_lift", variation=2, seed=11)
    pose_a = backend.ground_truth().objects["target"].position
    b = run_episode(backend, "pick_and_lift", variation=2, seed=11)
    pose_b = backend.ground_truth().objects["target"].position
    assert a.success == b.success and a.sim_time == pytest.approx(b.sim_time)
    assert pose_a == pytest.approx(pose_b, abs=1e-9)


def test_run_oracle_uses_variations_in_turn(backend: MujocoBackend) -> None:
    results = run_oracle(["ReachTarget"], 3, 4, backend=backend)
    outcomes = results["reach_target"]
    assert [o.variation for o in outcomes] == [0, 1, 2]
    assert [o.seed for o in outcomes] == [episode_seed(4, i) for i in range(3)]


def test_run_oracle_rejects_bad_arguments(backend: MujocoBackend) -> None:
    with pytest.raises(InvalidInputError):
        run_oracle(["reach_target"], 0, 0, backend=backend)
    with pytest.raises(InvalidInputError):
        run_oracle(["reach_target"], 1, -1, backend=backend)
    with pytest.raises(InvalidInputError, match="valid tasks"):
        run_oracle(["fly_away"], 1, 0, backend=backend)


def test_command_prints_table_and_writes_json(tmp_path: Path, capsys) -> None:
    path = tmp_path / "oracle.json"
    assert (
        main(["--episodes", "2", "--seed", "0", "--tasks", "reach_target", "--json", str(path)])
        == 0
    )
    out = capsys.readouterr().out
    assert "reach_target" in out and "2/2" in out
    data = json.loads(path.read_text())
    assert data["tasks"]["reach_target"]["episodes"] == 2
    assert data["tasks"]["reach_target"]["successes"] == 2
    assert set(data["tasks"]) == {"reach_target"}


def test_command_rejects_unknown_task(capsys) -> None:
    with pytest.raises(SystemExit) as exc:
        main(["--episodes", "1", "--tasks", "juggle"])
    assert exc.value.code == 2
    assert "valid tasks" in capsys.readouterr().err
