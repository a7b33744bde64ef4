"""MotionAgent: approval is re-checked, geometry follows the plan, the first failure halts."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest
from fake_backend import FakeBackend, FakeScorer

from hammr.agents import MotionAgent, SceneEstimate
from hammr.approval import Decision, always_approve, request_approval
from hammr.audit import AuditLog, verify
from hammr.backend import Capabilities, GripperGeometry
from hammr.errors import ApprovalError
from hammr.perception.ground import Object3D
from hammr.planner import Planner


def cube(phrase: str, xy: tuple[float, float], yaw: float = 0.3) -> Object3D:
    return Object3D(
        phrase,
        np.array([*xy, 0.025]),
        0.05,
        yaw,
        np.array([0.05, 0.05, 0.05]),
        0.9,
        "red",
        ("front",),
        "cube",
    )


def zone() -> Object3D:
    return Object3D(
        "lift target",
        np.array([0.45, 0.1, 0.25]),
        0.29,
        None,
        np.full(3, 0.08),
        0.9,
        None,
        ("front",),
        "zone",
    )


def push_button() -> Object3D:
    """A button 10 cm square, its top 4.8 cm up (base frame, m)."""
    return Object3D(
        "button",
        np.array([0.5, 0.0, 0.01]),
        0.048,
        0.2,
        np.array([0.1, 0.1, 0.048]),
        0.9,
        "maroon",
        ("front",),
        "button",
    )


def pick_scene() -> SceneEstimate:
    return SceneEstimate({"red cube": (cube("red cube", (0.5, -0.1)),), "lift target": (zone(),)})


def _stack_scene(blocks: tuple[Object3D, ...]) -> SceneEstimate:
    plane = Object3D(
        "target plane",
        np.array([0.45, 0.0, 0.0005]),
        0.001,
        0.0,
        np.array([0.075, 0.075, 0.001]),
        0.9,
        "green",
        ("front",),
        "plate",
    )
    return SceneEstimate({"green cube": blocks, "target plane": (plane,)})


PLANNER = Planner()


def approved(command: str):
    return request_approval(PLANNER.plan(command), always_approve)


def test_refuses_anything_but_an_approved_plan() -> None:
    backend = FakeBackend()
    plan = PLANNER.plan("pick up the red block and lift it up to the target")
    with pytest.raises(ApprovalError):
        MotionAgent(backend).execute(plan, pick_scene())  # type: ignore[arg-type]
    assert backend.motions() == []


def test_pick_and_lift_geometry() -> None:
    backend = FakeBackend()
    result = MotionAgent(backend).execute(
        approved("pick up the red block and lift it up to the target"), pick_scene()
    )
    assert result.success and result.failed_step is None
    moves = [c[1] for c in backend.calls if c[0] == "move"]
    (approach, yaw), (grasp, _), (lift, _), *transport = moves
    # 15 cm above the cube's centre, turned to the cube's yaw (0.3 or 0.3 + pi/2).
    assert approach == pytest.approx((0.5, -0.1, 0.025 + 0.15))
    assert yaw == pytest.approx(0.3)
    # grasp_offset 1.5 cm below the top face, then straight up by lift_height.
    assert grasp == pytest.approx((0.5, -0.1, 0.05 - 0.015))
    assert lift == pytest.approx((0.5, -0.1, 0.035 + 0.10))
    # Rise first, then level to the lift target's centre.
    assert transport[-1][0] == pytest.approx((0.45, 0.1, 0.25))
    assert transport[0][0][2] == pytest.approx(0.25)
    assert [c[1] for c in backend.calls if c[0] == "gripper"] == ["open", "close"]


def test_edited_parameter_changes_the_motion() -> None:
    plan = PLANNER.edit(
        PLANNER.plan("pick up the red block and lift it up to the target"),
        "increase grasp offset to 0.02m",
    )
    backend = FakeBackend()
    MotionAgent(backend).execute(request_approval(plan, always_approve), pick_scene())
    grasp = [c[1][0] for c in backend.calls if c[0] == "move"][1]
    assert grasp[2] == pytest.approx(0.05 - 0.02)


def test_halts_on_the_first_failed_move(tmp_path) -> None:
    backend = FakeBackend(fail_move=2)
    log = AuditLog(tmp_path / "audit.jsonl")
    result = MotionAgent(backend, audit=log).execute(
        approved("pick up the red block and lift it up to the target"), pick_scene()
    )
    assert not result.success
    assert result.failed_step == 3  # OPEN, APPROACH (move 1), DESCEND (move 2) fails
    assert [o.index for o in result.outcomes] == [1, 2, 3]
    assert "blocked" in (result.error or "")
    assert backend.moves == 2 and ("gripper", "close") not in backend.calls
    assert verify(tmp_path / "audit.jsonl")
    events = [line for line in (tmp_path / "audit.jsonl").read_text().splitlines()]
    assert any('"execution_halted"' in e for e in events)


def test_a_missed_grasp_is_a_failure() -> None:
    backend = FakeBackend(holds=False)
    result = MotionAgent(backend).execute(
        approved("pick up the red block and lift it up to the target"), pick_scene()
    )
    assert not result.success and result.failed_step == 4
    assert "nothing is held" in (result.error or "")
    assert backend.moves == 2  # no lift after the miss


def test_press_uses_the_fingertips() -> None:
    button = push_button()
    backend = FakeBackend()
    result = MotionAgent(backend).execute(
        approved("push the button"), SceneEstimate({"button": (button,)})
    )
    assert result.success
    press = [c[1][0] for c in backend.calls if c[0] == "move"][1]
    # nothing stops this fake's press: it goes the whole press_limit beyond first contact
    limit = PLANNER.plan("push the button").parameters["press_limit"].value
    assert press[2] == pytest.approx(0.048 + backend.gripper.tip_offset - limit)


def test_stack_uses_each_block_once_and_builds_up() -> None:
    blocks = tuple(cube("green cube", xy) for xy in [(0.5, 0.2), (0.45, -0.2), (0.6, 0.1)])
    backend = FakeBackend()
    plan = PLANNER.plan("stack 3 green blocks")
    result = MotionAgent(backend).execute(
        request_approval(plan, always_approve), _stack_scene(blocks)
    )
    assert result.success
    moves = [c[1][0] for c in backend.calls if c[0] == "move"]
    grasp_z = 0.05 - plan.parameters["grasp_offset"].value
    grasps = [m for m in moves if m[2] == pytest.approx(grasp_z)]
    assert [g[:2] for g in grasps] == [pytest.approx(b.position[:2]) for b in blocks]
    places = [o.commanded for o in result.outcomes if o.primitive.value == "PLACE"]
    assert all(p is not None and p[:2] == pytest.approx((0.45, 0.0)) for p in places)
    heights = [float(p[2]) for p in places if p is not None]
    # each block goes onto the one below it: up by the measured block height
    assert np.diff(heights) == pytest.approx([0.05, 0.05])


def _sized(phrase: str, xy: tuple[float, float], edge: float) -> Object3D:
    return Object3D(
        phrase,
        np.array([*xy, edge / 2]),
        edge,
        0.0,
        np.full(3, edge),
        0.9,
        "green",
        ("front",),
        "cube",
    )


@pytest.mark.parametrize("edges", [(0.06, 0.06, 0.06), (0.04, 0.04, 0.04), (0.06, 0.04, 0.05)])
def test_stack_heights_follow_the_measured_blocks(edges: tuple[float, float, float]) -> None:
    # blocks of other sizes than 5 cm: each is let go drop_height above the measured top of
    # the blocks under it, never pressed into them nor dropped from a 5 cm guess
    xys = [(0.5, 0.2), (0.45, -0.2), (0.6, 0.1)]
    blocks = tuple(_sized("green cube", xy, e) for xy, e in zip(xys, edges, strict=True))
    plan = PLANNER.plan("stack 3 green blocks")
    agent = MotionAgent(FakeBackend())
    scene = _stack_scene(blocks)
    result = agent.execute(request_approval(plan, always_approve), scene)
    assert result.success
    values = {k: v.value for k, v in plan.parameters.items()}
    places = [o.commanded for o in result.outcomes if o.primitive.value == "PLACE"]
    plane_top = 0.001
    seats = [plane_top, plane_top + edges[0], plane_top + edges[0] + edges[1]]
    expected = [
        seat + values["drop_height"] + e - values["grasp_offset"]
        for seat, e in zip(seats, edges, strict=True)
    ]
    assert [float(p[2]) for p in places if p is not None] == pytest.approx(expected)
    grounded = agent.ground(plan, scene)
    shown = [s for s in grounded.steps if s.primitive.value == "PLACE"]
    assert [s.stack_top for s in shown] == pytest.approx(seats)
    assert [len(s.stack_below) for s in shown] == [0, 1, 2]
    assert "onto the stack top" in grounded.to_text()


def test_stack_clearance_is_added_per_block_below() -> None:
    blocks = tuple(_sized("green cube", xy, 0.06) for xy in [(0.5, 0.2), (0.45, -0.2)])
    plan = PLANNER.edit(PLANNER.plan("stack 2 green blocks"), "set the stack clearance to 5 mm")
    result = MotionAgent(FakeBackend()).execute(
        request_approval(plan, always_approve), _stack_scene(blocks)
    )
    assert result.success
    places = [float(o.commanded[2]) for o in result.outcomes if o.primitive.value == "PLACE"]
    assert np.diff(places) == pytest.approx([0.06 + 0.005])


def test_a_stack_seen_again_is_built_on_its_measured_top() -> None:
    first = tuple(_sized("green cube", xy, 0.06) for xy in [(0.5, 0.2), (0.45, -0.2)])

    def relocate(plan, scene):  # type: ignore[no-untyped-def]
        # the first block settled 4 mm higher than it measured (a tilted seat)
        return replace(_stack_scene(scene.instances("green cube")[1:]), stack_top=0.065)

    plan = PLANNER.plan("stack 2 green blocks")
    result = MotionAgent(FakeBackend(), relocate=relocate).execute(
        request_approval(plan, always_approve), _stack_scene(first)
    )
    assert result.success
    places = [float(o.commanded[2]) for o in result.outcomes if o.primitive.value == "PLACE"]
    values = {k: v.value for k, v in plan.parameters.items()}
    assert places[1] == pytest.approx(0.065 + values["drop_height"] + 0.06 - values["grasp_offset"])


def test_rejection_means_nothing_moves() -> None:
    backend = FakeBackend()
    agent = MotionAgent(backend)
    plan = PLANNER.plan("pick up the red block and lift it up to the target")
    with pytest.raises(ApprovalError, match="rejected"):
        request_approval(plan, lambda p: Decision.reject("not now", "operator"))
    with pytest.raises(ApprovalError, match="needs an ApprovedPlan"):
        agent.execute(plan, pick_scene())  # type: ignore[arg-type]
    assert backend.motions() == []


def test_stack_looks_again_before_each_later_cycle() -> None:
    first = tuple(cube("green cube", xy) for xy in [(0.5, 0.2), (0.45, -0.2), (0.6, 0.1)])
    seen: list[int] = []

    def relocate(plan, scene):
        seen.append(len(seen))
        # The block meant for the next cycle was nudged by 2 cm; the stacked one is gone.
        remaining = scene.instances("green cube")[1:]
        nudged = cube("green cube", (remaining[0].position[0] + 0.02, remaining[0].position[1]))
        return _stack_scene((nudged, *remaining[1:]))

    backend = FakeBackend()
    plan = PLANNER.plan("stack 3 green blocks")
    result = MotionAgent(backend, relocate=relocate).execute(
        request_approval(plan, always_approve), _stack_scene(first)
    )
    assert result.success and seen == [0, 1]
    grasp_z = 0.05 - plan.parameters["grasp_offset"].value
    grasps = [
        c[1][0] for c in backend.calls if c[0] == "move" and c[1][0][2] == pytest.approx(grasp_z)
    ]
    assert [g[:2] for g in grasps] == [
        pytest.approx((0.5, 0.2)),
        pytest.approx((0.47, -0.2)),
        pytest.approx((0.62, 0.1)),
    ]


def test_each_look_between_stack_cycles_is_told_how_many_blocks_are_stacked() -> None:
    first = tuple(cube("green cube", xy) for xy in [(0.5, 0.2), (0.45, -0.2), (0.6, 0.1)])
    told: list[int] = []

    def relocate(plan, scene):  # type: ignore[no-untyped-def]
        told.append(scene.placed)
        return _stack_scene(scene.instances("green cube")[1:])

    result = MotionAgent(FakeBackend(), relocate=relocate).execute(
        approved("stack 3 green blocks"), _stack_scene(first)
    )
    assert result.success and told == [1, 2]


def test_a_failed_look_keeps_the_first_estimate(tmp_path) -> None:
    from hammr.errors import PerceptionError

    def relocate(plan, scene):
        raise PerceptionError("the hand hides the blocks")

    blocks = tuple(cube("green cube", xy) for xy in [(0.5, 0.2), (0.45, -0.2)])
    log = AuditLog(tmp_path / "audit.jsonl")
    result = MotionAgent(FakeBackend(), audit=log, relocate=relocate).execute(
        approved("stack 2 green blocks"), _stack_scene(blocks)
    )
    assert result.success
    assert '"relocate_failed"' in (tmp_path / "audit.jsonl").read_text()


def test_after_action_sees_every_action_and_never_a_scorer() -> None:
    seen = []
    backend = FakeBackend()
    result = MotionAgent(backend, after_action=seen.append).execute(
        approved("pick up the red block and lift it up to the target"), pick_scene()
    )
    assert result.success
    assert len(seen) == len(backend.motions())
    assert [a.step for a in seen] == sorted(a.step for a in seen)
    assert not hasattr(result, "task_completed")
    scorer = FakeScorer()
    MotionAgent(FakeBackend(), after_action=lambda a: scorer.task_success()).execute(
        approved("pick up the red block and lift it up to the target"), pick_scene()
    )
    assert scorer.calls == len(seen)


def _gripper(opening: float) -> GripperGeometry:
    return GripperGeometry(opening, 0.015, 0.012, 0.008, opening / 2 + 0.03, 0.02, 0.04)


def test_a_gripper_too_small_fails_before_moving() -> None:
    backend = FakeBackend(gripper=_gripper(0.04))
    result = MotionAgent(backend).execute(
        approved("pick up the red block and lift it up to the target"), pick_scene()
    )
    assert not result.success and result.failed_step == 2  # the approach, before it moves
    assert "cannot fit" in (result.error or "") and "4.0 cm" in (result.error or "")
    assert backend.moves == 0


def test_a_wider_gripper_grasps_the_same_cube() -> None:
    backend = FakeBackend(gripper=_gripper(0.12))
    result = MotionAgent(backend).execute(approved(PICK), pick_scene())
    assert result.success, result.error


def test_pressing_uses_the_declared_tip_offset() -> None:
    button = push_button()
    backend = FakeBackend(gripper=_gripper(0.12))
    MotionAgent(backend).execute(approved("push the button"), SceneEstimate({"button": (button,)}))
    press = [c[1][0] for c in backend.calls if c[0] == "move"][1]
    limit = PLANNER.plan("push the button").parameters["press_limit"].value  # nothing stops it
    assert press[2] == pytest.approx(0.048 + 0.008 - limit)


def test_yaws_stay_within_the_wrist_range() -> None:
    caps = Capabilities(yaw_range=(-0.5, 0.5))
    backend = FakeBackend(capabilities=caps)  # it refuses any yaw outside the range
    rotated = SceneEstimate(
        {"red cube": (cube("red cube", (0.5, -0.1), yaw=1.3),), "lift target": (zone(),)}
    )
    result = MotionAgent(backend).execute(
        approved("pick up the red block and lift it up to the target"), rotated
    )
    assert result.success, result.error
    yaws = [c[1][1] for c in backend.calls if c[0] == "move"]
    # A square: 1.3 (nor 1.3 - pi) does not fit the range, the other side, 1.3 - pi/2, does.
    assert yaws == pytest.approx([1.3 - math.pi / 2] * len(yaws))


def test_a_fixed_wrist_gets_no_yaw_and_grasps_at_its_own() -> None:
    caps = Capabilities(yaw_range=None)
    backend = FakeBackend(capabilities=caps, wrist_yaw=0.3)
    result = MotionAgent(backend).execute(
        approved("pick up the red block and lift it up to the target"), pick_scene()
    )
    assert result.success, result.error
    assert all(c[1][1] is None for c in backend.calls if c[0] == "move")


def test_a_fixed_wrist_fails_before_moving_when_the_fingers_cannot_fit() -> None:
    caps = Capabilities(yaw_range=None)
    long_box = Object3D(
        "red cube",
        np.array([0.5, -0.1, 0.025]),
        0.05,
        0.0,
        np.array([0.04, 0.10, 0.05]),  # 10 cm along y
        0.9,
        "red",
        ("front",),
        "cube",
    )
    scene = SceneEstimate({"red cube": (long_box,), "lift target": (zone(),)})
    ok = FakeBackend(capabilities=caps, wrist_yaw=0.0)  # fingers close along x: 4 cm, fits
    assert MotionAgent(ok).execute(approved(PICK), scene).success
    turned = FakeBackend(capabilities=caps, wrist_yaw=math.pi / 2)  # along y: 10 cm
    result = MotionAgent(turned).execute(approved(PICK), scene)
    assert not result.success and result.failed_step == 2
    assert "cannot turn" in (result.error or "") and turned.moves == 0


def test_a_fixed_wrist_judges_the_grasp_from_the_points() -> None:
    from test_grasp import box_points

    caps = Capabilities(yaw_range=None)
    box = cube("red cube", (0.5, -0.1), yaw=0.0)
    pts = box_points((0.5, -0.1), (0.05, 0.05, 0.05)).astype(np.float32)
    neighbour = box_points((0.57, -0.1), (0.03, 0.03, 0.05)).astype(np.float32)  # beside +x
    scene = SceneEstimate(
        {"red cube": (box,), "lift target": (zone(),)},
        surroundings={"red cube": (np.vstack([pts, neighbour]),)},
    )
    blocked = FakeBackend(capabilities=caps, wrist_yaw=0.0)  # a finger would land on it
    result = MotionAgent(blocked).execute(approved(PICK), scene)
    assert not result.success and "beside it" in (result.error or "") and blocked.moves == 0
    clear = FakeBackend(capabilities=caps, wrist_yaw=math.pi / 2)  # fingers along y: free
    assert MotionAgent(clear).execute(approved(PICK), scene).success


PICK = "pick up the red block and lift it up to the target"


def test_the_executor_places_at_the_plans_place_height() -> None:
    """Plan.place_height is the one home of the release height above the stack's measured
    top; the executor follows it."""
    blocks = tuple(cube("green cube", xy) for xy in [(0.5, 0.2), (0.45, -0.2), (0.6, 0.1)])
    scene = _stack_scene(blocks)
    backend = FakeBackend()
    seal = approved("stack 3 green blocks")
    plan = seal.plan
    result = MotionAgent(backend).execute(seal, scene)
    assert result.success
    plane = scene.first("target plane")
    grasp = plan.parameters["grasp_offset"].value
    places = [o for o in result.outcomes if o.primitive.value == "PLACE"]
    steps = [s for s in plan.steps if s.primitive.value == "PLACE"]
    assert len(places) == 3
    for outcome, step in zip(places, steps, strict=True):
        below = 0.05 * step.stack_level  # the measured heights of the blocks under it
        expected = plane.top_z + below + plan.place_height(step) + 0.05 - grasp
        assert outcome.commanded is not None
        assert outcome.commanded[2] == pytest.approx(expected)


def test_a_grasp_beside_the_growing_stack_keeps_the_hand_off_it() -> None:
    # the third block stands 11 cm from the destination, square to it: by its turn two
    # blocks (10 cm) stand there, which no image taken before the stack was built shows; the
    # hand (19 cm long across the fingers) must not reach over them
    xys = [(0.5, 0.2), (0.62, -0.15), (0.545, 0.055)]  # the third 30 deg off +x from it
    blocks = tuple(cube("green cube", xy, yaw=math.radians(30.0)) for xy in xys)
    plan = PLANNER.plan("stack 3 green blocks")
    grounded = MotionAgent(FakeBackend()).ground(plan, _stack_scene(blocks))
    approaches = [s for s in grounded.steps if s.primitive.value == "APPROACH_ABOVE"]
    yaw = approaches[2].yaw
    assert yaw is not None
    # the hand: a box of the gripper's half length along the closing axis (yaw) and half
    # width across it, centred over the block; the stack: a 2.5 cm x 2.5 cm column at (0.45, 0)
    hand = FakeBackend().gripper
    axis = np.array([math.cos(yaw), math.sin(yaw)])
    rel = np.array([0.45, 0.0]) - np.array(xys[2])
    along, across = abs(float(rel @ axis)), abs(float(rel @ np.array([-axis[1], axis[0]])))
    stack = 0.025 * math.sqrt(2.0)
    assert along > hand.hand_half_length + stack or across > hand.hand_half_width + stack
