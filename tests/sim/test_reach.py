"""The layout rule: resample only where the arm, tilting its tool, could not work the layout."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest

from hammr.errors import InvalidInputError
from hammr.sim import robot, scene
from hammr.sim.arm_ik import ArmIK, ControllerSettings
from hammr.sim.tasks import TASKS, Layout, get_task, reach
from hammr.sim.tasks.placement import footprints_overlap
from hammr.sim.tool_pose import tool_rotation
from hammr.sim.workspace import DEFAULT_WORKSPACE, MAX_TILT, TILTED_REACH


def _draws(name: str, seeds: range) -> list[tuple[Layout, int]]:
    task = get_task(name)
    out = []
    for seed in seeds:
        layout = task.sample(np.random.default_rng(seed), seed % task.num_variations)
        out.append((layout, int(layout.info[reach.LAYOUT_DRAWS])))  # type: ignore[call-overload]
    return out


@pytest.mark.parametrize("name", list(TASKS))
def test_kept_layouts_are_workable_and_count_their_draws(name: str) -> None:
    for layout, draws in _draws(name, range(60)):
        assert draws >= 1
        assert reach.workable(layout)
        for p in reach.work_points(layout):
            assert TILTED_REACH.contains(reach.to_base(p), reach.REACH_MARGIN), p


@pytest.mark.parametrize("name", list(TASKS))
def test_the_rule_is_what_rejects_layouts(name: str, monkeypatch) -> None:  # type: ignore[no-untyped-def]
    """Each rejected draw was unworkable; the kept one is the first workable draw."""
    verdicts: list[bool] = []
    original = reach.workable

    def recording(layout: Layout, envelope=TILTED_REACH) -> bool:  # type: ignore[no-untyped-def]
        ok = original(layout, envelope)
        verdicts.append(ok)
        return ok

    monkeypatch.setattr(reach, "workable", recording)
    task = get_task(name)
    for seed in range(40):
        verdicts.clear()
        layout = task.sample(np.random.default_rng(seed), seed % task.num_variations)
        assert verdicts[-1] and not any(verdicts[:-1])
        assert layout.info[reach.LAYOUT_DRAWS] == len(verdicts)


def test_stack_blocks_needs_only_the_blocks_it_stacks() -> None:
    """Layouts with a target block beyond reach are kept when enough others are reachable."""
    task = get_task("stack_blocks")
    kept_with_one_out = 0
    for seed in range(120):
        layout = task.sample(np.random.default_rng(seed), seed % task.num_variations)
        needed, groups = layout.info["work_options"]  # type: ignore[misc]
        reachable = sum(1 for g in groups if reach.reachable(g))
        assert reachable >= needed
        kept_with_one_out += reachable < len(groups)
    assert kept_with_one_out > 0


@pytest.mark.parametrize("name", ["pick_and_lift", "push_button", "stack_blocks"])
def test_objects_are_placed_clear_of_the_robot_pedestal(name: str) -> None:
    half = reach.ROBOT_FOOTPRINT / 2.0
    for layout, _ in _draws(name, range(60)):
        model = scene.build_model(layout, scene_dressing=False)
        for obj in layout.objects.values():
            if obj.kind in ("zone", "plate"):
                continue
            p = model.body(obj.body).pos
            gap = max(abs(p[0] - scene.ROBOT_BASE_POS[0]), abs(p[1] - scene.ROBOT_BASE_POS[1]))
            assert gap > half + 0.02, obj


def test_robot_obstacle_is_the_pedestal_in_the_layout_frame() -> None:
    from hammr.sim.tasks.common import layout_frame
    from hammr.sim.tasks.placement import Placement

    for yaw in (0.0, 0.7, -2.0):
        frame = layout_frame(yaw)
        obstacle = reach.robot_obstacle(frame)
        world = frame.to_world(obstacle.x, obstacle.y, 0.0)
        np.testing.assert_allclose(world[:2], scene.ROBOT_BASE_POS[:2], atol=1e-9)
        assert frame.world_yaw(obstacle.yaw) == pytest.approx(0.0, abs=1e-9)
        beside = Placement(obstacle.x, obstacle.y, 0.0, (0.05, 0.05))
        assert footprints_overlap(obstacle, beside)


def test_envelope_bounds_and_margin() -> None:
    low = (0.0, 0.0, 0.05)
    assert not TILTED_REACH.contains(np.array(low))  # on the base axis
    lo, hi = TILTED_REACH.bounds(0.15) or (0.0, 0.0)
    assert 0.0 < lo < 0.2 and 0.8 < hi < 1.0
    edge = np.array([hi - 0.005, 0.0, 0.15])
    assert TILTED_REACH.contains(edge) and not TILTED_REACH.contains(edge, margin=0.01)
    assert "beyond" in (TILTED_REACH.violation(np.array([hi + 0.01, 0.0, 0.15])) or "")
    assert TILTED_REACH.violation(np.array([0.5, 0.0, 2.0])) is not None
    # tilting reaches beyond the top-down workspace
    far = np.array([0.84, 0.0, 0.15])
    assert TILTED_REACH.contains(far) and not DEFAULT_WORKSPACE.contains(far)


def test_envelope_agrees_with_the_arm() -> None:
    """Points inside the envelope are reached by the IK at some tilt; points well beyond are not."""
    ik = ArmIK(ControllerSettings())
    fingers = np.full(2, robot.GRIPPER_OPEN)

    def reached(r: float, z: float) -> bool:
        for tilt in (0.0, -15.0, 15.0, -30.0, 30.0, -45.0, 45.0):
            t = math.radians(tilt)
            approach = np.array([math.sin(t), 0.0, -math.cos(t)])
            goal = scene.ROBOT_BASE_POS + np.array([r, 0.0, z])
            probe = ik.probe(
                robot.HOME_ARM_QPOS, fingers, goal, tool_rotation(math.pi / 2, approach)
            )
            if probe.reachable:
                return True
        return False

    for z in (0.062, 0.212):
        lo, hi = TILTED_REACH.bounds(z) or (0.0, 0.0)
        assert reached(lo + 0.01, z) and reached(hi - 0.01, z)
        assert not reached(hi + 0.08, z)
    assert math.degrees(MAX_TILT) == pytest.approx(45.0)


def test_columns_and_base_frame() -> None:
    np.testing.assert_allclose(reach.to_base(scene.WORKSPACE_CENTRE), [0.40, 0.0, 0.0])
    col = reach.column((0.0, 0.0, 0.8), 0.1)
    assert col[0] == (0.0, 0.0, 0.8) and col[-1][2] == pytest.approx(0.9)
    assert all(b[2] - a[2] <= 0.025 + 1e-12 for a, b in itertools.pairwise(col))


def test_sample_reachable_gives_up_with_a_clear_error() -> None:
    far = Layout(xml="", info={"work_points": ((5.0, 0.0, 1.0),)})
    calls = []

    def draw() -> Layout:
        calls.append(1)
        return far

    with pytest.raises(InvalidInputError, match="no layout"):
        reach.sample_reachable("far_task", draw, max_resamples=7)
    assert len(calls) == 7


def test_layout_share_script_counts_draws(capsys) -> None:  # type: ignore[no-untyped-def]
    from hammr.sim.layout_share import layout_share, main

    row = layout_share("stack_blocks", 20, seed=3)
    assert row["episodes"] == 20 and row["draws"] >= 20
    assert row["layouts_kept"] == pytest.approx(20 / row["draws"])
    assert main(["--episodes", "3"]) == 0
    assert "reach_target" in capsys.readouterr().out
