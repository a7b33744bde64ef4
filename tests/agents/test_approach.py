"""Approach choice: down where the robot says it reaches, tilted (in or out) where it must."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from fake_backend import PANDA_LIKE, FakeBackend
from test_motion_agent import PLANNER, _stack_scene, approved, cube, zone

from hammr.agents import MotionAgent, SceneEstimate
from hammr.agents.approach import (
    allowed_yaws,
    choose_approach,
    hand_obstructions,
    lean_vector,
    reach_memo,
    tool_frame,
)
from hammr.audit import AuditLog
from hammr.backend import Capabilities, MoveResult, Reachability
from hammr.errors import InvalidInputError

TILTED = Capabilities(approach="any", max_tilt=math.radians(45.0))


class ReachFake(FakeBackend):
    """Reaches down between 0.3 and 0.75 m from the base axis; beyond, only leaning away by at
    least 15 degrees (to 0.9 m); nearer, only leaning towards the base (from 0.12 m)."""

    def __init__(self, **kwargs) -> None:  # type: ignore[no-untyped-def]
        kwargs.setdefault("capabilities", TILTED)
        super().__init__(**kwargs)
        self.asked: list[tuple[tuple[float, ...], object]] = []

    def _check_pose(self, position, yaw, approach) -> np.ndarray:  # type: ignore[no-untyped-def]
        return super()._check_pose(position, yaw, None)

    def reachable(self, position, *, yaw=None, approach=None) -> Reachability:  # type: ignore[no-untyped-def]
        self.asked.append((tuple(np.round(position, 3)), approach))
        p = np.asarray(position, dtype=float)
        r = math.hypot(p[0], p[1])
        a = np.array(approach if approach is not None else (0.0, 0.0, -1.0))
        if approach is not None and self.capabilities.approach == "down":
            return Reachability(False, "down only")
        outward = float(a[:2] @ p[:2]) / max(r, 1e-9)  # sin(tilt) along the radial direction
        if 0.3 <= r <= 0.75:
            return Reachability(True)
        if 0.75 < r <= 0.9 and outward >= math.sin(math.radians(14.0)):
            return Reachability(True)
        if 0.12 <= r < 0.3 and outward <= -math.sin(math.radians(14.0)):
            return Reachability(True)
        return Reachability(False, f"r = {r:.2f} m is out of reach with this approach")

    def move_to_position(self, position, *, yaw=None, speed=None, approach=None):  # type: ignore[no-untyped-def]
        if not self.reachable(position, yaw=yaw, approach=approach).reachable:
            raise InvalidInputError("out of reach")
        self.calls.append(("approach", approach))
        return super().move_to_position(position, yaw=yaw, speed=speed, approach=None)


def _points(a: np.ndarray, off: float, anchor: np.ndarray) -> list[np.ndarray]:
    return [anchor - off * a, anchor]


@pytest.mark.parametrize(
    ("x", "lean"),
    [(0.5, "down"), (0.82, "away from the base"), (0.2, "towards the base")],
)
def test_choice_follows_where_the_object_is(x: float, lean: str) -> None:
    robot = ReachFake()
    anchor = np.array([x, 0.05, 0.03])
    choice, _ = choose_approach(
        robot,
        anchor,
        lambda a, off: _points(a, off, anchor),
        yaws=[0.2, 0.2 + math.pi / 2],  # a cube: either pair of faces
        offsets=[0.12],
        what="the grasp",
    )
    assert choice is not None and choice.lean == lean
    assert (choice.approach is None) == (lean == "down")
    assert choice.reason.startswith("Straight down" if lean == "down" else "Tilted")
    if lean != "down":
        assert "out of reach" in choice.reason
        a = choice.vector
        assert a @ a == pytest.approx(1.0)
        # the lean is perpendicular to the finger axis: the fingers still close horizontally;
        # so the yaw whose finger axis lies across the radial direction is taken
        assert choice.yaw == pytest.approx(0.2 + math.pi / 2)
        assert choice.yaw is not None
        assert abs(a[:2] @ np.array([math.cos(choice.yaw), math.sin(choice.yaw)])) < 1e-9
        # the pre-point lies back along the approach
        assert all(
            robot.reachable(p, yaw=0.2, approach=choice.approach).reachable
            for p in _points(a, choice.offset, anchor)
        )


class AnyLeanFake(ReachFake):
    """As :class:`ReachFake`, but near the base any lean of at least 14 degrees reaches, in
    whatever horizontal direction (sideways too)."""

    def reachable(self, position, *, yaw=None, approach=None) -> Reachability:  # type: ignore[no-untyped-def]
        p = np.asarray(position, dtype=float)
        a = np.array(approach if approach is not None else (0.0, 0.0, -1.0))
        if 0.12 <= math.hypot(p[0], p[1]) < 0.3 and math.hypot(a[0], a[1]) >= math.sin(
            math.radians(14.0)
        ):
            self.asked.append((tuple(np.round(position, 3)), approach))
            return Reachability(True)
        return super().reachable(position, yaw=yaw, approach=approach)


@pytest.mark.parametrize(
    ("yaws", "lean"), [([0.0], "sideways"), ([0.0, math.pi / 2], "towards the base")]
)
def test_a_sideways_lean_is_the_last_resort(yaws: list[float], lean: str) -> None:
    # the finger axis at yaw 0 points at the base: its lean goes across the radial direction
    robot = AnyLeanFake()
    anchor = np.array([0.2, 0.0, 0.03])
    choice, _ = choose_approach(
        robot,
        anchor,
        lambda a, off: _points(a, off, anchor),
        yaws=yaws,
        offsets=[0.12],
        what="the grasp",
    )
    assert choice is not None and choice.lean == lean
    assert f"leaning {lean}" in choice.reason
    a = choice.vector
    assert choice.yaw is not None
    assert abs(a[:2] @ np.array([math.cos(choice.yaw), math.sin(choice.yaw)])) < 1e-9
    if lean == "sideways":
        assert abs(a[0]) < 1e-9 and abs(a[1]) > 0.2


def test_down_only_backend_gets_only_top_down_and_the_reasons() -> None:
    robot = ReachFake(capabilities=Capabilities())  # approach="down"
    anchor = np.array([0.82, 0.0, 0.03])
    choice, refusals = choose_approach(
        robot,
        anchor,
        lambda a, off: _points(a, off, anchor),
        yaws=[0.0],
        offsets=[0.1],
        what="the grasp",
    )
    assert choice is None
    assert refusals and all(r.startswith("down:") for r in refusals)
    assert all(a is None for _, a in robot.asked)


def test_an_approach_point_out_of_reach_is_brought_closer() -> None:
    robot = ReachFake(capabilities=Capabilities())
    centre = np.array([0.7, 0.0, 0.3])

    def points(a: np.ndarray, off: float) -> list[np.ndarray]:
        # the point above is out of reach 10 cm up, in reach 5 cm up
        return [centre - off * a + np.array([0.06 if off > 0.06 else 0.0, 0.0, 0.0]), centre]

    choice, _ = choose_approach(
        robot, centre, points, yaws=[None], offsets=[0.1, 0.05, 0.025], what="the sphere"
    )
    assert choice is not None and choice.offset == pytest.approx(0.05)
    assert "instead of 10 cm" in choice.reason


def test_yaws_respect_the_wrist_range() -> None:
    caps = Capabilities(yaw_range=(-0.5, 0.5))
    assert allowed_yaws([0.2, math.pi - 0.1, 1.2], caps) == pytest.approx([0.2, -0.1])
    assert allowed_yaws([0.3, None], Capabilities(yaw_range=None)) == [None]


def test_hand_obstructions_counts_what_the_hand_would_meet() -> None:
    grasp = np.array([0.5, 0.0, 0.03])
    down = tool_frame(0.0, np.array([0.0, 0.0, -1.0]))
    np.testing.assert_allclose(down[:, 0], [1.0, 0.0, 0.0])
    gripper = FakeBackend().gripper
    # a tall neighbour under the palm, along the finger axis
    neighbour = np.array([[0.58, 0.0, z] for z in np.linspace(0.0, 0.12, 13)])
    assert hand_obstructions(neighbour, grasp, down, gripper) > 0
    # the same neighbour across the fingers, 10 cm away: clear
    across = neighbour + np.array([-0.08, 0.1, 0.0])
    assert hand_obstructions(across, grasp, down, gripper) == 0
    # an object between the fingers is not an obstruction
    inside = np.array([[0.5 + dx, dy, 0.05] for dx in (-0.02, 0.02) for dy in (-0.02, 0.02)])
    assert hand_obstructions(inside, grasp, down, gripper) == 0
    tilted = tool_frame(0.0, np.array(lean_vector(np.array([0.0, 1.0]), math.radians(30.0))))
    np.testing.assert_allclose(tilted[:, 0], [1.0, 0.0, 0.0], atol=1e-12)


def test_motion_tilts_at_the_far_edge_and_logs_why(tmp_path) -> None:  # type: ignore[no-untyped-def]
    robot = ReachFake()
    far = cube("red cube", (0.82, 0.1), yaw=0.0)
    scene = SceneEstimate({"red cube": (far,), "lift target": (zone(),)})
    log = AuditLog(tmp_path / "audit.jsonl")
    result = MotionAgent(robot, audit=log).execute(
        approved("pick up the red cube and lift it to the lift target"), scene
    )
    assert result.success, result.error
    approach_step = next(o for o in result.outcomes if o.approach is not None)
    assert approach_step.approach is not None
    assert approach_step.approach.lean == "away from the base"
    assert "Tilted" in approach_step.detail
    used = [a for name, a in robot.calls if name == "approach"]
    assert used[0] is not None and all(a == used[0] for a in used)  # kept while holding
    events = [json.loads(line) for line in (tmp_path / "audit.jsonl").read_text().splitlines()]
    chosen = [e for e in events if e.get("event") == "approach_chosen"]
    assert chosen and "lean" in json.dumps(chosen[0])


def test_no_way_in_fails_before_the_arm_moves() -> None:
    robot = ReachFake()
    beyond = cube("red cube", (1.2, 0.0))
    scene = SceneEstimate({"red cube": (beyond,), "lift target": (zone(),)})
    result = MotionAgent(robot).execute(
        approved("pick up the red cube and lift it to the lift target"), scene
    )
    assert not result.success and "no way in" in (result.error or "")
    assert not [c for c in robot.calls if c[0] == "move"]


def test_a_press_stopped_by_the_button_has_used_its_travel() -> None:
    class Bottoming(ReachFake):
        def move_to_position(self, position, *, yaw=None, speed=None, approach=None):  # type: ignore[no-untyped-def]
            result = super().move_to_position(position, yaw=yaw, speed=speed, approach=approach)
            if self.moves == 2:  # the press: stopped 1 cm short of its goal
                self.position = result.position + np.array([0.0, 0.0, 0.01])
                return MoveResult(
                    False, self.position.copy(), 0.01, 10, 0.3, "blocked", blocked=True
                )
            return result

    robot = Bottoming()
    button = cube("maroon button", (0.5, 0.0))
    result = MotionAgent(robot).execute(
        approved("push the maroon button"), SceneEstimate({"maroon button": (button,)})
    )
    assert result.success, result.error
    press = next(o for o in result.outcomes if o.primitive.value == "PRESS")
    assert "travel is used" in press.detail
    # the retract rises from where the press was sent (as the grounded plan shows it)
    moves = [np.array(c[1][0]) for c in robot.calls if c[0] == "move"]
    height = approved("push the maroon button").plan.parameters["approach_height"].value
    np.testing.assert_allclose(moves[-1], moves[1] + np.array([0.0, 0.0, height]), atol=1e-4)


def test_the_grounded_plan_shows_the_approach_and_executes_it() -> None:
    from hammr.approval import always_approve, request_approval

    robot = ReachFake()
    far = cube("red cube", (0.82, 0.1), yaw=0.0)
    scene = SceneEstimate({"red cube": (far,), "lift target": (zone(),)})
    agent = MotionAgent(robot)
    plan = approved("pick up the red cube and lift it to the lift target").plan
    grounded = agent.ground(plan, scene)
    shown = next(s for s in grounded.steps if s.primitive.value == "APPROACH_ABOVE")
    assert shown.approach is not None and "Tilted" in (shown.approach_reason or "")
    sealed = request_approval(plan, always_approve, ground=lambda p: agent.ground(p, scene))
    result = agent.execute(sealed, scene)
    assert result.success, result.error
    used = [a for name, a in robot.calls if name == "approach"]
    assert used and used[0] == pytest.approx(shown.approach)


def test_a_tilted_press_retracts_back_along_its_approach() -> None:
    robot = ReachFake()
    button = cube("maroon button", (0.2, 0.05))  # near the base: only a tilt reaches it
    plan = approved("push the maroon button")
    result = MotionAgent(robot).execute(plan, SceneEstimate({"maroon button": (button,)}))
    assert result.success, result.error
    used = [a for name, a in robot.calls if name == "approach"]
    a = np.array(used[-1])
    assert a[2] > -0.999  # tilted
    moves = [np.array(c[1][0]) for c in robot.calls if c[0] == "move"]
    height = plan.plan.parameters["approach_height"].value
    rise = moves[-1] - moves[-2]
    assert rise[2] == pytest.approx(height, abs=1e-6)  # the approved height ...
    np.testing.assert_allclose(np.cross(rise, a), 0.0, atol=1e-4)  # ... back along the press


def test_a_tilted_grasp_lifts_back_along_its_approach() -> None:
    robot = ReachFake()
    near = cube("red cube", (0.2, -0.05), yaw=0.0)
    scene = SceneEstimate({"red cube": (near,), "lift target": (zone(),)})
    plan = approved("pick up the red cube and lift it to the lift target")
    result = MotionAgent(robot).execute(plan, scene)
    assert result.success, result.error
    outcomes = {o.primitive.value: o for o in result.outcomes}
    assert outcomes["APPROACH_ABOVE"].approach is not None
    a = np.array(outcomes["APPROACH_ABOVE"].approach.vector)
    assert a[2] > -0.999
    moves = [np.array(c[1][0]) for c in robot.calls if c[0] == "move"]
    grasp, lift = moves[1], moves[2]
    rise = lift - grasp
    assert rise[2] == pytest.approx(plan.plan.parameters["lift_height"].value, abs=1e-6)
    np.testing.assert_allclose(np.cross(rise, a), 0.0, atol=1e-4)
    assert math.hypot(*lift[:2]) > math.hypot(*grasp[:2])  # away from the base


# ================================================================= questions asked once
class QuietReachFake(ReachFake):
    """Moves without asking itself whether it reaches (every question is the agent's)."""

    def move_to_position(self, position, *, yaw=None, speed=None, approach=None):  # type: ignore[no-untyped-def]
        return FakeBackend.move_to_position(self, position, yaw=yaw, speed=speed, approach=None)


def test_a_question_is_asked_once_while_the_robot_stays_where_it_is() -> None:
    robot = ReachFake()
    scope = SceneEstimate({"red cube": (cube("red cube", (0.5, 0.0)),)})
    point = np.array([0.5, 0.0, 0.1])
    first = reach_memo(scope, robot).reachable(point, yaw=0.2, approach=None)
    again = reach_memo(scope, robot).reachable(point.copy(), yaw=0.2, approach=None)
    assert again == first and len(robot.asked) == 1
    robot.time += 1.0  # the clock ran on, the robot did not move: the same posture
    reach_memo(scope, robot).reachable(point, yaw=0.2)
    assert len(robot.asked) == 1
    reach_memo(scope, robot).reachable(point, yaw=0.3)  # another question
    reach_memo(scope, robot).reachable(point, yaw=0.2, approach=(0.0, 0.259, -0.966))
    assert len(robot.asked) == 3


def test_a_robot_that_moved_or_another_scene_is_asked_anew() -> None:
    robot = ReachFake()
    scope = SceneEstimate({"red cube": (cube("red cube", (0.5, 0.0)),)})
    point = (0.5, 0.0, 0.1)
    reach_memo(scope, robot).reachable(point)
    robot.position = robot.position + np.array([0.0, 0.0, 1e-6])  # a micrometre
    reach_memo(scope, robot).reachable(point)
    assert len(robot.asked) == 2
    other = SceneEstimate({"red cube": (cube("red cube", (0.5, 0.0)),)})  # a new look
    reach_memo(other, robot).reachable(point)
    assert len(robot.asked) == 3
    reach_memo(scope, ReachFake()).reachable(point)  # another robot
    assert len(robot.asked) == 3


def test_a_malformed_question_goes_to_the_robot_every_time() -> None:
    class Refusing(ReachFake):
        def reachable(self, position, *, yaw=None, approach=None) -> Reachability:  # type: ignore[no-untyped-def]
            self.asked.append((tuple(np.ravel(position)), approach))
            raise InvalidInputError("position must be three finite numbers")

    robot = Refusing()
    scope = SceneEstimate({})
    for _ in range(2):
        with pytest.raises(InvalidInputError):
            reach_memo(scope, robot).reachable((0.5, float("nan"), 0.1))
    assert len(robot.asked) == 2


def test_execution_asks_nothing_grounding_asked_from_the_same_posture() -> None:
    from hammr.approval import always_approve, request_approval

    robot = QuietReachFake()
    far = cube("red cube", (0.82, 0.1), yaw=0.0)
    scene = SceneEstimate({"red cube": (far,), "lift target": (zone(),)})
    agent = MotionAgent(robot)
    plan = approved("pick up the red cube and lift it to the lift target").plan
    sealed = request_approval(plan, always_approve, ground=lambda p: agent.ground(p, scene))
    asked = list(robot.asked)
    assert asked  # grounding asked the robot how to come at the cube
    result = agent.execute(sealed, scene)  # opening the open gripper first moves nothing
    assert result.success, result.error
    assert robot.asked == asked
    used = [c for c in robot.calls if c[0] == "move"]
    assert used  # and it moved as grounded


def test_refusals_of_one_kind_are_said_once_with_a_count() -> None:
    from hammr.agents.motion.approaches import summarize_refusals

    refusals = [
        "down: the arm's inverse kinematics stopped 4.7 mm short (joint(s) 2, 4 at their limits)",
        *(
            f"tilt {t} deg towards the base: the hand would meet {n} measured points"
            for t, n in ((8, 7), (8, 33), (15, 8), (45, 812))
        ),
        "tilt 45 deg away from the base: outside the arm's reach",
    ]
    text = summarize_refusals(refusals)
    assert text == (
        "down: the arm's inverse kinematics stopped 4.7 mm short (joint(s) 2, 4 at their "
        "limits); tilt 8 deg towards the base: the hand would meet 7 measured points (and 3 "
        "more like it); tilt 45 deg away from the base: outside the arm's reach"
    )


# ============================================================ ways in that need an assist
class AssistFake(ReachFake):
    """As ReachFake, and from 0.25 m to 0.3 m from the base axis also straight down (or any
    approach that ReachFake refuses there): between the heights ``assisted`` (m) only with
    an assist (say, an elbow swivel first), plainly elsewhere; ``tilts`` False refuses every
    tilted approach there. By default only a grasp's pre-point (15 cm up) needs the assist."""

    def __init__(  # type: ignore[no-untyped-def]
        self, *, tilts: bool = True, assisted: tuple[float, float] = (0.16, 0.2), **kwargs
    ) -> None:
        super().__init__(**kwargs)
        self.tilts = tilts
        self.assisted = assisted

    def reachable(self, position, *, yaw=None, approach=None) -> Reachability:  # type: ignore[no-untyped-def]
        p = np.asarray(position, dtype=float)
        r = math.hypot(p[0], p[1])
        if 0.25 <= r < 0.3:
            self.asked.append((tuple(np.round(position, 3)), approach))
            if approach is not None and not self.tilts:
                return Reachability(False, "no tilt here")
            plain = super().reachable(position, yaw=yaw, approach=approach)
            if plain.reachable or not self.assisted[0] <= p[2] < self.assisted[1]:
                return Reachability(True)
            return Reachability(True, assist="after swivelling the elbow")
        return super().reachable(position, yaw=yaw, approach=approach)


def _lift(robot: ReachFake, x: float):  # type: ignore[no-untyped-def]
    near = cube("red cube", (x, 0.0), yaw=0.0)
    scene = SceneEstimate({"red cube": (near,), "lift target": (zone(),)})
    plan = approved("pick up the red cube and lift it to the lift target")
    agent = MotionAgent(robot)
    return agent, plan, scene


def test_a_way_in_that_needs_no_assist_is_taken_before_one_that_does() -> None:
    robot = AssistFake()
    agent, plan, scene = _lift(robot, 0.28)
    grounded = agent.ground(plan.plan, scene)
    shown = next(s for s in grounded.steps if s.primitive.value == "APPROACH_ABOVE")
    # Straight down needs a swivel there; a tilt towards the base needs none: the tilt.
    assert shown.approach is not None and shown.approach[2] > -0.999
    reason = shown.approach_reason or ""
    assert reason.startswith("Tilted") and "reaches the pre-point only" not in reason
    assert "straight down is out of reach (the arm gets there only after swivelling" in reason


def test_where_only_an_assisted_way_in_exists_it_is_taken_and_said() -> None:
    from hammr.approval import always_approve, request_approval

    robot = AssistFake(tilts=False)
    agent, plan, scene = _lift(robot, 0.28)
    grounded = agent.ground(plan.plan, scene)
    shown = next(s for s in grounded.steps if s.primitive.value == "APPROACH_ABOVE")
    assert shown.approach is None  # straight down
    assert "reaches the pre-point only after swivelling the elbow" in (shown.approach_reason or "")
    sealed = request_approval(plan.plan, always_approve, ground=lambda p: agent.ground(p, scene))
    result = agent.execute(sealed, scene)
    assert result.success, result.error
    approach_step = next(o for o in result.outcomes if o.approach is not None)
    assert approach_step.approach is not None
    assert approach_step.approach.reason == shown.approach_reason  # as approved


def test_an_assist_counts_only_for_the_point_the_arm_moves_to_from_where_it_is() -> None:
    # The pre-point needs no assist, the grasp below it would (from the posture asked in,
    # not from the pre-point the arm reaches it from): no way in, nothing moves.
    robot = AssistFake(tilts=False, assisted=(0.0, 0.1))
    agent, plan, scene = _lift(robot, 0.28)
    result = agent.execute(plan, scene)
    assert not result.success and "no way in" in (result.error or "")
    assert "from here the arm gets there only after swivelling the elbow" in (result.error or "")
    assert not [c for c in robot.calls if c[0] == "move"]


_APPROVED_DOWN = (None, math.pi / 2, "Straight down, as approved.")


def _choice_over(robot: AssistFake, prefer):  # type: ignore[no-untyped-def]
    """The way in to a grasp at (0.28, 0, 0.05) m (pre-point 0.17 m up) that the execution's
    choice takes with ``prefer`` approved (``None``: nothing approved)."""
    from hammr.agents.motion.approaches import _choose_plain_first

    anchor = np.array([0.28, 0.0, 0.05])

    def points(a: np.ndarray, off: float) -> list[np.ndarray]:
        return _points(a, off, anchor)

    def choose(r, needed):  # type: ignore[no-untyped-def]
        return choose_approach(
            r, anchor, needed, yaws=[math.pi / 2], offsets=[0.12], what="it", prefer=prefer
        )

    return _choose_plain_first(robot, choose, points, prefer)[0]


def test_the_approved_way_in_is_kept_when_it_goes_only_with_an_assist() -> None:
    robot = AssistFake()  # the pre-point needs the assist
    choice = _choice_over(robot, _APPROVED_DOWN)
    assert choice is not None and choice.approach is None
    assert choice.reason == "Straight down, as approved."
    # With nothing approved, the plain tilt is taken.
    choice = _choice_over(robot, None)
    assert choice is not None and choice.approach is not None


def test_the_approved_way_in_is_not_kept_on_an_assist_at_a_later_point() -> None:
    # Over a stack in progress the approved way in goes, from where the arm is, only with an
    # assist at its grasp point below the pre-point. That assist says nothing of the descent
    # from the pre-point, which may then fail after the arm has moved: it is not taken.
    choice = _choice_over(AssistFake(assisted=(0.0, 0.1)), _APPROVED_DOWN)
    assert choice is not None and choice.approach is not None  # a plain tilt, not the approved


def _tall(x: float, y: float, height: float):  # type: ignore[no-untyped-def]
    from hammr.perception.ground import Object3D

    return Object3D(
        "gray box",
        np.array([x, y, height / 2.0]),
        height,
        0.0,
        np.array([0.04, 0.04, height]),
        0.9,
        "gray",
        "box",
    )


@pytest.mark.parametrize(("height", "goes"), [(0.30, True), (0.45, False)])
def test_a_route_waypoint_takes_an_assisted_yes_only_first(height: float, goes: bool) -> None:
    # From (0.6, 0, 0.4) to the pre-point above a cube 0.28 m from the base a tall box is in
    # the way. At 0.30 m the route comes down over it to a point above the pre-point, which
    # the arm reaches from here with an assist; at 0.45 m it rises first, and that point
    # above the pre-point is the second waypoint: an assist found from here says nothing of
    # the move from the first, so there is no clear path and nothing moves.
    level = height + 0.02 + PANDA_LIKE.tip_offset
    robot = AssistFake(tilts=False, assisted=(level - 0.01, level + 0.01))
    robot.position = np.array([0.6, 0.0, 0.4])
    near = cube("red cube", (0.28, 0.0), yaw=math.pi / 2)
    scene = SceneEstimate(
        {"red cube": (near,), "gray box": (_tall(0.45, -0.05, height),), "lift target": (zone(),)}
    )
    result = MotionAgent(robot).execute(
        approved("pick up the red cube and lift it to the lift target"), scene
    )
    approach = next(o for o in result.outcomes if o.primitive.value == "APPROACH_ABOVE")
    asked = [p for p, _ in robot.asked]
    assert any(abs(p[0] - 0.28) < 1e-3 and abs(p[2] - level) < 2e-3 for p in asked)
    if goes:
        assert approach.success, result.error
    else:
        assert not approach.success and "no clear path" in (result.error or "")
        assert "says nothing of the move from the waypoint before" in (result.error or "")
        assert not [c for c in robot.calls if c[0] == "move"]


@pytest.mark.parametrize(
    ("spots", "taken"),
    [
        # the cycle's first block needs a tilt; two others go straight down: they are taken
        ([(0.2, 0.1), (0.5, 0.2), (0.55, -0.2)], [((0.5, 0.2), None), ((0.55, -0.2), None)]),
        # only one other goes straight down: the tilted block is taken after it
        ([(0.2, 0.1), (0.5, 0.2)], [((0.5, 0.2), None), ((0.2, 0.1), "towards the base")]),
    ],
)
def test_a_stack_takes_a_block_reached_straight_down_before_one_that_needs_a_tilt(
    spots: list[tuple[float, float]], taken: list[tuple[tuple[float, float], str | None]]
) -> None:
    blocks = tuple(cube("green cube", xy) for xy in spots)
    grounded = MotionAgent(ReachFake()).ground(
        PLANNER.plan("stack 2 green blocks"), _stack_scene(blocks)
    )
    where = {o.key: o.position[:2] for o in grounded.objects}
    approaches = [s for s in grounded.steps if s.primitive.value == "APPROACH_ABOVE"]
    assert [pytest.approx(where[s.object]) for s in approaches] == [xy for xy, _ in taken]  # type: ignore[index]
    for step, (_, lean) in zip(approaches, taken, strict=True):
        assert (step.approach is None) == (lean is None)
        if lean is not None:
            assert f"leaning {lean}" in (step.approach_reason or "")
