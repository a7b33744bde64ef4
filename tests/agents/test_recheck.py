"""The check after approval: the scene shown is kept only when nothing it shows has changed."""

from __future__ import annotations

import json
from dataclasses import replace
from pathlib import Path

import mujoco
import numpy as np
import pytest

from hammr.agents.perception import SceneEstimate
from hammr.agents.recheck import (
    CHANGED_PIXEL_FRACTION,
    COLOR_STEP,
    DEPTH_STEP,
    check_unchanged,
    frame_change,
    robot_moved,
    watching_camera,
)
from hammr.approval import always_approve
from hammr.errors import InvalidInputError
from hammr.perception.ground import Object3D
from hammr.pipeline import run
from hammr.sim import MujocoBackend

PICK = "pick up the red block and lift it up to the target"


@pytest.fixture(scope="module")
def sim() -> MujocoBackend:
    backend = MujocoBackend(width=320, height=240)
    yield backend
    backend.close()


def _shift_block(backend: MujocoBackend, dx: float) -> None:
    """Someone moves the task's block by ``dx`` m along x (the simulator's own state)."""
    episode = backend._episode
    assert episode is not None
    body = next(o.body for o in episode.layout.objects.values() if o.kind == "cube")
    joint = episode.model.body(body).jntadr[0]
    address = episode.model.jnt_qposadr[joint]
    episode.data.qpos[address] += dx
    mujoco.mj_forward(episode.model, episode.data)


def _events(path: Path, name: str) -> list[dict]:
    records = [json.loads(line) for line in path.read_text().splitlines()]
    return [r["data"] for r in records if r["event"] == name]


def _obj(position, size=0.05) -> Object3D:
    return Object3D(
        "red cube", np.asarray(position, float), 0.05, 0.0, np.full(3, size), 0.9, "red", ()
    )


# ================================================================= frames of one camera
def test_a_frame_compared_with_itself_or_its_noisy_twin_is_unchanged(sim) -> None:
    sim.load_task("pick_and_lift", seed=0)
    shown = sim.get_camera_observation("front")
    assert frame_change(shown, shown) == 0
    rng = np.random.default_rng(0)
    depth = shown.depth * (1.0 + rng.normal(0.0, 0.003, shown.depth.shape)).astype(np.float32)
    depth[shown.depth == 0.0] = 0.0
    rgb = np.clip(shown.rgb + rng.normal(0.0, 2.0, shown.rgb.shape), 0, 255).astype(np.uint8)
    noisy = replace(shown, depth=depth, rgb=rgb)
    assert frame_change(shown, noisy) <= CHANGED_PIXEL_FRACTION * shown.depth.size


def test_a_block_moved_by_a_centimetre_changes_the_frame(sim) -> None:
    sim.load_task("pick_and_lift", seed=0)
    shown = sim.get_camera_observation("front")
    _shift_block(sim, 0.01)
    moved = sim.get_camera_observation("front")
    assert frame_change(shown, moved) > CHANGED_PIXEL_FRACTION * shown.depth.size


def _changed_by_the_rule(before, after) -> int:  # type: ignore[no-untyped-def]
    """The module's rule written out pixel by pixel, in 16-bit colour differences."""
    z0, z1 = before.depth, after.depth
    valid0, valid1 = z0 > 0.0, z1 > 0.0
    both = valid0 & valid1
    changed = valid0 != valid1
    dz = np.abs(z1 - z0)
    sigma = 1.4826 * float(np.median(dz[both] / z0[both])) / np.sqrt(2.0)
    changed |= both & (dz > np.maximum(DEPTH_STEP, 6.0 * np.sqrt(2.0) * sigma * z0))
    dc = np.abs(after.rgb.astype(np.int16) - before.rgb.astype(np.int16))
    step = max(float(COLOR_STEP), 6.0 * np.sqrt(2.0) * 1.4826 * float(np.median(dc)) / np.sqrt(2.0))
    changed |= np.any(dc > step, axis=-1)
    return int(np.count_nonzero(changed))


@pytest.mark.parametrize("sigma", [0.0, 2.0, 9.0])
def test_the_count_of_changed_pixels_is_the_rule_exactly(sim, sigma: float) -> None:  # type: ignore[no-untyped-def]
    sim.load_task("pick_and_lift", seed=0)
    shown = sim.get_camera_observation("front")
    rng = np.random.default_rng(1)
    rgb = np.clip(shown.rgb + rng.normal(0.0, sigma, shown.rgb.shape), 0, 255).astype(np.uint8)
    rgb[10:20, 30:45] = 255 - rgb[10:20, 30:45]  # a patch that changed
    depth = shown.depth * (1.0 + rng.normal(0.0, 0.002, shown.depth.shape)).astype(np.float32)
    depth[shown.depth == 0.0] = 0.0
    after = replace(shown, rgb=rgb, depth=depth)
    assert frame_change(shown, after) == _changed_by_the_rule(shown, after) > 0
    assert frame_change(after, shown) == _changed_by_the_rule(after, shown)


def test_the_same_frame_again_and_frames_one_value_apart_count_by_the_rule(sim) -> None:  # type: ignore[no-untyped-def]
    sim.load_task("pick_and_lift", seed=0)
    shown = sim.get_camera_observation("front")
    again = sim.get_camera_observation("front")  # the unchanged scene's frame, new arrays
    assert again.rgb is not shown.rgb
    assert frame_change(shown, again) == _changed_by_the_rule(shown, again) == 0
    rgb = shown.rgb.copy()
    rgb[100, 200] = 255 - rgb[100, 200]  # one pixel of colour
    assert frame_change(shown, replace(shown, rgb=rgb)) == 1
    depth = shown.depth.copy()
    depth[200, 300] *= 1.5  # one pixel of depth
    after = replace(shown, depth=depth)
    assert frame_change(shown, after) == _changed_by_the_rule(shown, after) == 1


def test_another_camera_pose_or_size_counts_as_every_pixel_changed(sim) -> None:
    sim.load_task("pick_and_lift", seed=0)
    shown = sim.get_camera_observation("front")
    T = shown.T_base_camera.copy()
    T[0, 3] += 0.01
    assert frame_change(shown, replace(shown, T_base_camera=T)) == shown.depth.size


# ===================================================================== robot and camera
def test_any_motion_of_the_robot_is_seen(sim) -> None:
    sim.load_task("pick_and_lift", seed=0)
    before = sim.get_state()
    assert robot_moved(before, sim.get_state()) is None
    sim.move_to_position(before.tool_position + np.array([0.0, 0.0, 0.02]))
    assert "tool position" in (robot_moved(before, sim.get_state()) or "")
    assert robot_moved(before, None) is not None


def test_the_camera_compared_must_see_every_object(sim) -> None:
    sim.load_task("pick_and_lift", seed=0)
    observations = tuple(sim.get_camera_observation(c) for c in ("front", "overhead"))
    block = sim.ground_truth().objects
    cube = next(o for o in block.values() if o.kind == "cube")
    assert watching_camera(observations, SceneEstimate({"red cube": (_obj(cube.position),)})) == 0
    nowhere = SceneEstimate({"red cube": (_obj([5.0, 5.0, 0.0]),)})
    assert watching_camera(observations, nowhere) is None
    for bad in ([np.nan, 0.0, 0.0], [np.inf, 0.0, 0.0]):
        assert watching_camera(observations, SceneEstimate({"red cube": (_obj(bad),)})) is None
    check = check_unchanged(observations, nowhere, sim.get_state(), sim.get_state(), lambda c: 1)  # type: ignore[arg-type,return-value]
    assert not check.unchanged and check.camera is None


# ========================================================================== in run()
# After approval run() does not look again itself: the Motion agent does, once, in full, before
# its first motion (hammr.agents.motion.look), whatever ``relook`` says.
def test_after_approval_the_motion_agent_looks_once(sim, tmp_path) -> None:
    log = tmp_path / "audit.jsonl"
    result = run(PICK, approve=always_approve, backend=sim, scorer=sim.scorer, seed=0, audit=log)
    assert result.success, result.error
    (looked,) = _events(log, "looked")
    assert looked["error"] is None and "red cube" in looked["objects"]
    assert len(_events(log, "perceived")) == 1  # run() perceived once, before approval
    assert _events(log, "rechecked") == []


def test_a_block_moved_while_the_person_decides_is_looked_at_again_and_refused(
    sim, tmp_path
) -> None:
    log = tmp_path / "audit.jsonl"

    def meanwhile(plan):  # type: ignore[no-untyped-def]
        _shift_block(sim, 0.05)  # someone moves the block 5 cm while the plan is shown
        return always_approve(plan)

    result = run(PICK, approve=meanwhile, backend=sim, scorer=sim.scorer, seed=0, audit=log)
    (looked,) = _events(log, "looked")
    assert "has moved" in looked["error"]
    assert not result.success and result.execution is not None
    assert result.execution.halted_by == "off_plan" and "moved" in (result.error or "")
    assert result.sim_time == 0.0  # the arm never moved


def test_a_robot_moved_while_the_person_decides_is_looked_at_again(sim, tmp_path) -> None:
    log = tmp_path / "audit.jsonl"

    def meanwhile(plan):  # type: ignore[no-untyped-def]
        state = sim.get_state()
        sim.move_to_position(state.tool_position + np.array([0.0, 0.0, 0.01]))
        return always_approve(plan)

    result = run(PICK, approve=meanwhile, backend=sim, scorer=sim.scorer, seed=0, audit=log)
    (looked,) = _events(log, "looked")
    assert looked["error"] is None  # the objects are where they were shown: the agent moves
    assert len(_events(log, "execution_started")) == 1 and result.executed


def test_a_full_relook_can_be_asked_for_and_other_values_are_refused(sim, tmp_path) -> None:
    log = tmp_path / "audit.jsonl"
    result = run(PICK, approve=always_approve, backend=sim, seed=0, audit=log, relook="full")
    assert result.executed and _events(log, "rechecked") == []
    with pytest.raises(InvalidInputError, match="relook"):
        run(PICK, approve=always_approve, backend=sim, seed=0, relook="never")
