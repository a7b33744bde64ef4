"""Whether what one camera saw of an object is still there: the stack re-look's evidence."""

from __future__ import annotations

from dataclasses import replace

import mujoco
import numpy as np
import pytest

from hammr.agents.still_there import object_pixels_moved
from hammr.perception.ground import Object3D
from hammr.sim import MujocoBackend


@pytest.fixture(scope="module")
def sim() -> MujocoBackend:
    backend = MujocoBackend(width=320, height=240)
    yield backend
    backend.close()


def _cube(sim: MujocoBackend) -> tuple[str, Object3D]:
    """The task's cube as an estimate exactly where it is (base frame, m), and its body."""
    truth = next(o for o in sim.ground_truth().objects.values() if o.kind == "cube")
    size = np.asarray(truth.size, dtype=float)
    position = np.asarray(truth.position, dtype=float)
    top = float(position[2] + size[2] / 2.0)
    return truth.body, Object3D("red cube", position, top, float(truth.yaw), size, 0.9, "red", ())


def _shift(sim: MujocoBackend, body: str, dx: float) -> None:
    """Someone moves ``body`` by ``dx`` m along x (the simulator's own state)."""
    episode = sim._episode
    assert episode is not None
    address = episode.model.jnt_qposadr[episode.model.body(body).jntadr[0]]
    episode.data.qpos[address] += dx
    mujoco.mj_forward(episode.model, episode.data)


def test_an_object_left_alone_is_seen_at_its_earlier_depth(sim) -> None:
    sim.load_task("pick_and_lift", seed=0)
    _, cube = _cube(sim)
    before = sim.get_camera_observation("front")
    seen = object_pixels_moved(before, sim.get_camera_observation("front"), cube)
    assert seen is not None and seen.pixels > 10
    assert seen.same == seen.pixels and seen.moved == seen.hidden == 0


def test_an_object_moved_off_its_pixels_is_seen_gone(sim) -> None:
    sim.load_task("pick_and_lift", seed=0)
    body, cube = _cube(sim)
    before = sim.get_camera_observation("front")
    _shift(sim, body, 0.08)  # farther than the cube is wide: none of it stands there now
    seen = object_pixels_moved(before, sim.get_camera_observation("front"), cube)
    assert seen is not None and seen.pixels > 10
    assert seen.moved == seen.pixels and seen.same == 0


def test_frames_of_a_camera_that_moved_are_not_compared(sim) -> None:
    sim.load_task("pick_and_lift", seed=0)
    _, cube = _cube(sim)
    before = sim.get_camera_observation("front")
    T = before.T_base_camera.copy()
    T[0, 3] += 0.01
    assert object_pixels_moved(before, replace(before, T_base_camera=T), cube) is None
    far = replace(cube, position=np.array([5.0, 5.0, 0.0]))
    assert object_pixels_moved(before, before, far).pixels == 0  # out of view: no evidence
