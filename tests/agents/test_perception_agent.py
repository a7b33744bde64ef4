"""PerceptionAgent's sizes come from measurement and the protocol, not from hammr's own blocks.

Scenes from the ray caster of tests/perception/synthetic.py: destinations and blocks of sizes
hammr's simulator never uses.
"""

from __future__ import annotations

import sys
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "perception"))
from synthetic import ABOVE, FLOOR, FRONT, TABLE, Box, Camera, Rect, Scene, render

from hammr import Planner
from hammr.agents.perception import (
    PerceptionAgent,
    expected_in_view,
    finger_reach,
    hand_reach,
    over_footprint,
)
from hammr.backend import Capabilities, GripperGeometry, ObjectDescription, TaskInfo
from hammr.colors import COLORS
from hammr.perception import Object3D


def _stack_scene(target: float, edge: float, beside: float) -> Scene:
    """A green target of side ``target`` at (0.45, 0); a red block of ``edge`` standing
    ``beside`` m from its centre (along y); two more red blocks well away."""
    half = target / 2
    return Scene(
        [
            TABLE,
            FLOOR,
            Rect(0.002, (0.45 - half, 0.45 + half, -half, half), COLORS["green"]),
            Box((0.45, beside, 0.002 + edge / 2), (edge, edge, edge), COLORS["red"]),
            Box((0.45, -0.22, edge / 2), (edge, edge, edge), COLORS["red"]),
            Box((0.62, 0.2, edge / 2), (edge, edge, edge), COLORS["red"]),
        ]
    )


@pytest.mark.parametrize(
    ("target", "edge", "beside", "stacked"),
    [
        (0.20, 0.05, 0.065, True),  # a broad target: a block 6.5 cm off its centre is on it
        (0.04, 0.04, 0.045, False),  # a small one: a 4 cm block 4.5 cm off stands beside it
    ],
)
def test_blocks_on_the_destination_are_told_by_its_measured_footprint(
    target: float, edge: float, beside: float, stacked: bool
) -> None:
    scene = _stack_scene(target, edge, beside)
    obs = [render(scene, FRONT), render(scene, ABOVE)]
    plan = Planner().plan("stack 2 red blocks on the green target")
    found = PerceptionAgent().perceive(obs, plan).instances("red cube")
    near = [o for o in found if abs(float(o.position[1]) - beside) < 0.01]
    assert len(found) == (2 if stacked else 3)
    assert bool(near) is not stacked


def _obj(x: float, y: float, size: tuple[float, float], yaw: float | None) -> Object3D:
    return Object3D(
        phrase="x",
        position=np.array([x, y, 0.0]),
        top_z=0.0,
        yaw=yaw,
        size=np.array([size[0], size[1], 0.0]),
        confidence=1.0,
        color=None,
        cameras=(),
    )


def test_over_footprint_follows_the_destinations_yaw() -> None:
    base = _obj(0.0, 0.0, (0.30, 0.06), np.pi / 2)  # long along y once turned
    assert over_footprint(_obj(0.0, 0.12, (0.05, 0.05), 0.0), base)
    assert not over_footprint(_obj(0.12, 0.0, (0.05, 0.05), 0.0), base)
    disc = _obj(0.0, 0.0, (0.10, 0.10), None)
    assert over_footprint(_obj(0.03, 0.03, (0.05, 0.05), 0.0), disc)
    assert not over_footprint(_obj(0.05, 0.04, (0.05, 0.05), 0.0), disc)


def test_hand_and_finger_reach_come_from_the_gripper() -> None:
    small = GripperGeometry(0.06, 0.015, 0.01, 0.01, 0.05, 0.02, 0.03)
    big = GripperGeometry(0.14, 0.03, 0.03, 0.01, 0.15, 0.05, 0.06)
    assert hand_reach(small) < hand_reach(big)
    assert hand_reach(small) == pytest.approx(float(np.hypot(0.05, 0.02)))
    tilted = Capabilities(approach="any", max_tilt=np.pi / 4)
    assert hand_reach(small, tilted) == pytest.approx(np.hypot(0.05, 0.02) + 0.03 * np.sqrt(0.5))
    assert finger_reach(small) == pytest.approx(0.04)
    assert finger_reach(big) == pytest.approx(0.10)


# Cameras far from the table, as a fixed rig's are: one high above it, one looking from low
# down; blocks of 5 cm (no size of hammr's own tasks is assumed anywhere below).
_HIGH = Camera("high", (0.35, 0.0, 1.5), (0.35001, 0.0, 0.0), fovy_deg=45.0, width=640, height=480)
_LOW = Camera("low", (2.2, 0.0, 1.2), (0.4, 0.0, 0.0), fovy_deg=40.0, width=640, height=480)
_BLOCKS = ((0.2, -0.18), (0.55, 0.2), (0.25, 0.2), (0.6, -0.2))


def _far_scene() -> Scene:
    target = Rect(0.001, (0.41, 0.49, -0.04, 0.04), COLORS["green"])
    blocks = [Box((x, y, 0.025), (0.05, 0.05, 0.05), COLORS["red"]) for x, y in _BLOCKS]
    return Scene([TABLE, FLOOR, target, *blocks])


def _depth_noise(obs, fraction: float, rng: np.random.Generator):  # type: ignore[no-untyped-def]
    """``obs`` with Gaussian depth noise of ``fraction`` of the range, its points moved along
    their rays to match (as a noisy depth camera measures them)."""
    scale = 1.0 + fraction * rng.standard_normal(obs.depth.shape)
    cam = np.asarray(obs.T_base_camera, dtype=np.float64)[:3, 3]
    points = cam + (np.asarray(obs.points, dtype=np.float64) - cam) * scale[..., None]
    return replace(
        obs, depth=(obs.depth * scale).astype(np.float32), points=points.astype(np.float32)
    )


def _off(found: tuple[Object3D, ...], xy: tuple[float, float]) -> float:
    """m: horizontal distance from ``xy`` to the nearest of ``found``."""
    return min(float(np.hypot(o.position[0] - xy[0], o.position[1] - xy[1])) for o in found)


def test_a_look_between_stack_cycles_finds_every_block_a_far_noisy_camera_sees() -> None:
    # between stack cycles the hand stands over the stack and the far cameras see the blocks
    # left; under 0.3 % depth noise (4.5 mm at 1.5 m) each must still be found where it stands
    scene = _far_scene()
    high, low = render(scene, _HIGH), render(scene, _LOW)
    plan = Planner().plan("stack 2 red blocks on the green target")
    agent = PerceptionAgent()
    first = agent.perceive([low, high], plan)
    for seed in range(5):
        seen = agent.relocate([_depth_noise(high, 0.003, np.random.default_rng(seed))], plan, first)
        assert all(_off(seen.instances("red cube"), xy) < 0.01 for xy in _BLOCKS), seed


def test_a_camera_low_down_under_depth_noise_does_not_shift_the_blocks() -> None:
    # seen from low down, depth noise scatters a block's points along the rays, mostly
    # sideways: pooled with a view from above it must not widen the block towards that camera
    scene = _far_scene()
    high, low = render(scene, _HIGH), render(scene, _LOW)
    plan = Planner().plan("stack 2 red blocks on the green target")
    for seed in range(5):
        rng = np.random.default_rng(seed)
        obs = [_depth_noise(low, 0.003, rng), _depth_noise(high, 0.003, rng)]
        found = PerceptionAgent().perceive(obs, plan).instances("red cube")
        assert max(_off(found, xy) for xy in _BLOCKS) < 0.0025, seed
        assert all(float(o.size[:2].max()) < 0.055 for o in found), seed


def test_the_surroundings_are_every_point_around_each_object_not_the_robot() -> None:
    from hammr.agents.perception import _surroundings
    from hammr.perception.selfmask import ToolPose, robot_pixels
    from hammr.sim import MujocoBackend

    backend = MujocoBackend(width=160, height=120)
    try:
        task = backend.load_task("stack_blocks", seed=2)
        observations = [backend.get_camera_observation(c) for c in backend.cameras()]
        plan = Planner().plan(task.descriptions[0])
        state = backend.get_state()
        agent = PerceptionAgent(gripper=backend.gripper, capabilities=backend.capabilities)
        scene = agent.perceive(observations, plan, task=task, state=state)
    finally:
        backend.close()
    tool = ToolPose.from_state(state, backend.gripper)
    cloud = np.concatenate(
        [o.points[~robot_pixels(o, tool, grow=1)].reshape(-1, 3) for o in observations]
    )
    reach = hand_reach(backend.gripper, backend.capabilities)
    beyond = finger_reach(backend.gripper)
    found = _surroundings(observations, scene.objects, tool, reach, beyond)
    assert found.keys() == scene.objects.keys()
    for phrase, instances in scene.objects.items():
        for obj, points in zip(instances, found[phrase], strict=True):
            radius = max(float(np.hypot(obj.size[0], obj.size[1])) / 2.0 + beyond, reach)
            with np.errstate(invalid="ignore"):
                near = (
                    (np.hypot(*(cloud[:, :2] - obj.position[:2]).T) < radius)
                    & (cloud[:, 2] > float(obj.top_z - obj.size[2]) + 0.004)
                    & (cloud[:, 2] < obj.top_z + 0.15)
                )
            assert np.array_equal(points, cloud[near])
    assert sum(len(p) for kept in found.values() for p in kept) > 0


_EDGE = 0.045  # m: the blocks of the stack scenes below


def _stacked_scene(color: str, near: str, stacked: int) -> Scene:
    """A green target with the first ``stacked`` of four blocks of ``color`` standing on one
    another on it, the others where all four stood at first, and four blocks of the near
    colour ``near`` around."""
    e = _EDGE
    parts: list[Box | Rect] = [
        TABLE,
        FLOOR,
        Rect(0.002, (0.41, 0.49, -0.04, 0.04), COLORS["green"]),
    ]
    starts = ((0.62, 0.0), (0.25, 0.0), (0.45, -0.32), (0.30, 0.22))
    for k, (x, y) in enumerate(starts):
        z = 0.002 + e * (k + 0.5) if k < stacked else e / 2
        parts.append(Box((0.45, 0.0, z) if k < stacked else (x, y, z), (e, e, e), COLORS[color]))
    near_xy = ((0.62, 0.2), (0.30, -0.22), (0.62, -0.2), (0.5, 0.3))
    parts += [Box((x, y, e / 2), (e, e, e), COLORS[near]) for x, y in near_xy]
    return Scene(parts)


def test_a_look_at_a_stack_in_progress_counts_the_stacked_blocks_as_one_column() -> None:
    # three silver blocks stand on the target, one is left; the task holds four silver and
    # four other blocks. Were the look to expect four separate silver objects in view, the
    # frame's light would bend until the four gray blocks look silver and the silver one white
    size = (_EDGE,) * 3
    task = TaskInfo(
        name="stack",
        variation=0,
        num_variations=1,
        parameters={},
        descriptions=(),
        objects=(
            ObjectDescription("silver cube", "cube", "silver", size, count=4),
            ObjectDescription("cube", "cube", None, size, count=4),
            ObjectDescription("green target", "plate", None, (0.08, 0.08, 0.002)),
        ),
    )
    plan = Planner().plan("stack 4 silver blocks on the green target")
    agent = PerceptionAgent()
    first = _stacked_scene("silver", "gray", 0)
    start = agent.perceive([render(first, FRONT), render(first, ABOVE)], plan, task=task)
    later = _stacked_scene("silver", "gray", 3)
    obs = [render(later, FRONT), render(later, ABOVE)]
    seen = agent.relocate(obs, plan, replace(start, placed=3))
    found = seen.instances("silver cube")
    assert len(found) == 1 and _off(found, (0.30, 0.22)) < 0.005


def test_expected_in_view_counts_a_stack_once_and_leaves_other_descriptions() -> None:
    size = (0.05, 0.05, 0.05)
    red = ObjectDescription("red cube", "cube", "red", size, count=4)
    other = ObjectDescription("cube", "cube", None, size, count=4)
    ball = ObjectDescription("red ball", "sphere", "red", (0.04,) * 3, count=2)
    objects = (red, other, ball)
    assert expected_in_view(objects, "red cube", 0) == objects
    assert expected_in_view(objects, "red cube", 1) == objects
    assert expected_in_view(objects, "red cube", 3) == (replace(red, count=2), other, ball)
    assert expected_in_view(objects, "red cube", 9) == (replace(red, count=1), other, ball)
    assert expected_in_view(objects, "blue cube", 3) == objects  # no description names it
    assert expected_in_view(objects, "cube", 3) == objects  # no colour to count


_FRONT_VGA = Camera("front", FRONT.position, FRONT.target, fovy_deg=45.0, width=640, height=480)
_ABOVE_VGA = Camera("above", ABOVE.position, ABOVE.target, fovy_deg=50.0, width=640, height=480)
_HIDDEN = (0.3, 0.18)  # the block the arm comes to hide


def _arm_scene(block: tuple[float, float] | None, arm: bool) -> Scene:
    """Red blocks of 4.5 cm, one at ``block`` (none when ``None``); with ``arm``, parts of the
    robot over ``_HIDDEN`` (hiding it from above) and in front of it (hiding most of it from
    the front camera)."""
    e = 0.045
    parts: list[Box | Rect] = [
        TABLE,
        FLOOR,
        Rect(0.002, (0.41, 0.49, -0.04, 0.04), COLORS["green"]),
    ]
    spots = [(0.62, 0.2), (0.62, -0.2), (0.3, -0.2), *([block] if block else [])]
    parts += [Box((x, y, e / 2), (e, e, e), COLORS["red"]) for x, y in spots]
    if arm:
        x, y = _HIDDEN
        grey = (0.9, 0.9, 0.9)
        parts.append(Box((x, y, 0.2), (0.12, 0.12, 0.04), grey, robot=True))
        parts.append(Box((x + 0.07, y, 0.06), (0.03, 0.03, 0.12), grey, robot=True))
    return Scene(parts)


def test_a_block_the_arm_hides_at_a_later_look_keeps_its_estimate_while_it_has_not_moved() -> None:
    plan = Planner().plan("stack 2 red blocks on the green target")
    agent = PerceptionAgent()
    cams = (_FRONT_VGA, _ABOVE_VGA)
    start = _arm_scene(_HIDDEN, arm=False)
    first = agent.perceive([render(start, c) for c in cams], plan)
    assert _off(first.instances("red cube"), _HIDDEN) < 0.002

    def later(block: tuple[float, float] | None, frames: bool) -> tuple[Object3D, ...]:
        obs = [render(_arm_scene(block, arm=True), c) for c in cams]
        previous = first if frames else replace(first, frames=())
        return agent.relocate(obs, plan, previous).instances("red cube")

    # too little of it shows to find it again; the pixels that do show it have not moved
    assert _off(later(_HIDDEN, frames=False), _HIDDEN) > 0.02
    assert _off(later(_HIDDEN, frames=True), _HIDDEN) < 0.002
    # nudged by a centimetre, or gone: what lay behind it shows, and nothing is kept there
    assert _off(later((_HIDDEN[0], _HIDDEN[1] + 0.01), frames=True), _HIDDEN) > 0.02
    assert _off(later(None, frames=True), _HIDDEN) > 0.02
