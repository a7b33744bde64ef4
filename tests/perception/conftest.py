"""Shared fixtures for the perception tests: one simulated backend, the tiny GroundingDINO."""

from __future__ import annotations

from collections.abc import Callable, Iterator
from pathlib import Path

import pytest

from hammr.backend import Observation
from hammr.sim import MujocoBackend


@pytest.fixture(scope="session")
def backend() -> Iterator[MujocoBackend]:
    sim = MujocoBackend()
    yield sim
    sim.close()


Observe = Callable[[str, int, int, tuple[str, ...]], list[Observation]]


@pytest.fixture(scope="session")
def observe(backend: MujocoBackend) -> Observe:
    """``observe(task, seed, variation, cameras)``: load an episode, capture the cameras."""

    def run(task: str, seed: int, variation: int, cameras: tuple[str, ...]) -> list[Observation]:
        backend.load_task(task, seed=seed, variation=variation)
        return [backend.get_camera_observation(c) for c in cameras]

    return run


@pytest.fixture(scope="session")
def tiny_dino(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A random-weight GroundingDINO written offline to a temporary folder (no download)."""
    from hammr.perception.grounding_dino import build_tiny_grounding_dino

    return build_tiny_grounding_dino(tmp_path_factory.mktemp("tiny-grounding-dino"))
