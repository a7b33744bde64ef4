"""A target the task needs seen is in some camera's view at the start of an episode."""

from __future__ import annotations

import mujoco
import numpy as np

from hammr.sim import MujocoBackend, robot, scene, visibility
from hammr.sim.tasks import get_task
from hammr.sim.visibility import seen

HIDDEN_SEED, HIDDEN_VARIATION = 830024918, 18
"""A ReachTarget layout whose first draw floats the target behind the arm at its home posture,
in no camera's view."""


def _points_on(backend: MujocoBackend, role: str) -> int:
    """Points of all cameras' clouds within the object's radius of its centre."""
    truth = backend.ground_truth().objects[role]
    radius = float(truth.size[0]) / 2.0
    total = 0
    for camera in backend.cameras():
        points = backend.get_camera_observation(camera).points.reshape(-1, 3)
        total += int((np.linalg.norm(points - truth.position, axis=1) <= radius + 1e-3).sum())
    return total


def test_a_target_hidden_behind_the_arm_is_drawn_again() -> None:
    task = get_task("reach_target")
    rng = np.random.default_rng(HIDDEN_SEED)
    rng.integers(task.num_variations)  # as load_task draws the variation first
    first = task.sample(rng, HIDDEN_VARIATION)
    model = scene.build_model(first)
    data = mujoco.MjData(model)
    arm = [model.joint(j).qposadr[0] for j in robot.ARM_JOINTS]
    data.qpos[arm] = robot.HOME_ARM_QPOS
    mujoco.mj_forward(model, data)
    assert not seen(model, data, first.objects["target"].body, scene.CAMERA_NAMES, 640 / 480)

    backend = MujocoBackend()
    backend.load_task("reach_target", seed=HIDDEN_SEED, variation=HIDDEN_VARIATION)
    assert backend.ground_truth().info["layout_draws"] == 2
    assert _points_on(backend, "target") > 20  # the cameras now show it


def test_a_target_seen_only_as_a_sliver_past_the_arm_is_drawn_again(monkeypatch) -> None:  # type: ignore[no-untyped-def]
    # this seed's first layout floats the target behind the arm: two of the five rays reach it
    # from the front camera, none from the others
    seed = 8420 * 100003 + 26
    backend = MujocoBackend(render=False)
    backend.load_task("reach_target", seed=seed, variation=0)
    kept = backend.ground_truth()
    monkeypatch.setattr(visibility, "MOST_RAYS", 1)
    backend.load_task("reach_target", seed=seed, variation=0)
    sliver = backend.ground_truth()
    assert kept.info["layout_draws"] > sliver.info["layout_draws"]
    assert not np.allclose(kept.objects["target"].position, sliver.objects["target"].position)
