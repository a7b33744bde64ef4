"""The simulated backend in two modules: the protocol agents call, the interface only the
evaluation holds (ground truth, scoring, the simulation itself)."""

from __future__ import annotations

import inspect
from pathlib import Path

import pytest

from hammr.backend import RobotBackend
from hammr.errors import BackendError
from hammr.sim import GroundTruth, MujocoBackend, ObjectTruth, evaluation_interface
from hammr.sim import backend as protocol_module

EVALUATION = (
    "task_success",
    "scorer",
    "loaded_task",
    "world",
    "controller",
    "camera_rig",
    "model",
    "data",
    "ground_truth",
    "start_recording",
    "stop_recording",
)
"""What only the evaluation (and scripted oracles) may use."""


def _home(name: str) -> str:
    """The module that defines ``MujocoBackend.<name>``."""
    for cls in MujocoBackend.__mro__:
        if name in vars(cls):
            return cls.__module__
    raise AssertionError(name)


def test_the_protocol_is_implemented_in_the_backend_module_alone() -> None:
    members = [n for n in vars(RobotBackend) if not n.startswith("_")]
    assert members and all(_home(n) == "hammr.sim.backend" for n in members)


def test_ground_truth_and_scoring_live_in_the_evaluation_interface() -> None:
    assert all(_home(n) == "hammr.sim.evaluation_interface" for n in EVALUATION)
    source = inspect.getsource(protocol_module)
    assert "def ground_truth" not in source and "class GroundTruth" not in source
    assert GroundTruth is evaluation_interface.GroundTruth
    assert ObjectTruth is evaluation_interface.ObjectTruth


SIM = Path(inspect.getfile(protocol_module)).parent


@pytest.mark.parametrize("path", sorted(SIM.rglob("*.py")), ids=lambda p: p.name)
def test_every_simulator_module_stays_under_500_lines(path: Path) -> None:
    assert len(path.read_text().splitlines()) < 500


def test_the_evaluation_interface_needs_an_episode() -> None:
    sim = MujocoBackend(render=False)
    for name in ("ground_truth", "task_success"):
        with pytest.raises(BackendError, match="call load_task"):
            getattr(sim, name)()
    with pytest.raises(BackendError, match="call load_task"):
        _ = sim.loaded_task
