"""What scripted oracles share: a run's bookkeeping, routes, grasps and placing a held block.

An oracle is not an agent: it reads object poses from the simulator's evaluation interface
(:meth:`MujocoBackend.ground_truth`), which no agent receives, and moves only through the
backend's public motion calls (``move_to_position``, ``control_gripper``, ``wait``), so it
exercises the same controller, friction grasps and success checks as an agent would. Each
task's own script is its :meth:`hammr.sim.tasks.base.Task.solve`; this module holds what
several of them use, once.

Grasps turn the gripper to the object's yaw. A held block is placed on the *measured* top of
what is below it, with its measured offset in the hand.

All positions are in the robot base frame (the table top is at z = 0), metres and radians.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from hammr.angles import wrap_angle
from hammr.sim.robot import TIP_OFFSET
from hammr.sim.workspace import Workspace

if TYPE_CHECKING:
    from hammr.sim.backend import MujocoBackend
    from hammr.sim.evaluation_interface import GroundTruth, ObjectTruth

__all__ = [
    "APPROACH_HEIGHT",
    "SLOW_SPEED",
    "SPEED",
    "STACK_CLEARANCE",
    "ScriptedRun",
    "cube_yaws",
    "grasp_yaw",
    "pick",
    "put_held_on",
    "route",
    "segment_inside",
]

APPROACH_HEIGHT = 0.12
"""Height of the tool above a grasp point before descending, m (within the layouts' work
column, ``hammr.sim.tasks.reach.WORK_COLUMN``)."""
SPEED = 0.35
"""Peak tool speed of ordinary moves, m/s."""
SLOW_SPEED = 0.15
"""Peak tool speed close to objects, m/s."""
STACK_CLEARANCE = 0.03
"""Least height of the fingertips above the stack's top while the empty hand passes, m."""


@dataclass
class ScriptedRun:
    """Bookkeeping of one scripted episode: its simulated time, whether the task was solved at
    any moment, and notes on moves that did not arrive and steps that failed."""

    backend: MujocoBackend
    sim_time: float = 0.0
    completed: bool = False
    notes: list[str] = field(default_factory=list)

    def truth(self) -> GroundTruth:
        return self.backend.ground_truth()

    def move(
        self, position: NDArray[np.float64], yaw: float | None = None, speed: float = SPEED
    ) -> None:
        """One straight move of the tool to ``position`` (base frame, m)."""
        result = self.backend.move_to_position(np.asarray(position, float), yaw=yaw, speed=speed)
        self.sim_time += result.sim_time
        self.score()
        if not result.success:
            self.notes.append(f"move to {np.round(position, 3).tolist()}: {result.reason}")

    def travel(
        self, position: NDArray[np.float64], yaw: float | None = None, speed: float = SPEED
    ) -> None:
        """Move to ``position``, by way of a point farther out from the base when the straight
        line would cut through the region near the base that the arm cannot point down in."""
        goal = np.asarray(position, float)
        for point in route(self.backend.workspace, self.tool(), goal):
            self.move(point, yaw=yaw, speed=speed)

    def grip(self, action: str) -> bool:
        result = self.backend.control_gripper(action)
        self.sim_time += result.sim_time
        self.score()
        return result.holding

    def wait(self, seconds: float) -> None:
        self.backend.wait(seconds)
        self.sim_time += seconds
        self.score()

    def score(self) -> None:
        """Ask the simulator's scorer after an action: a task solved for a moment counts."""
        self.completed = self.completed or self.backend.scorer.task_success()

    def tool(self) -> NDArray[np.float64]:
        return np.asarray(self.backend.get_state().tool_position, float)

    def tool_yaw(self) -> float:
        return float(self.backend.get_state().tool_yaw)


def _opening_axis(yaw: float) -> NDArray[np.float64]:
    return np.array([math.cos(yaw), math.sin(yaw)])


def grasp_yaw(truth: GroundTruth, role: str, candidates: Sequence[float], current: float) -> float:
    """Of ``candidates`` (tool yaws that close on ``role``), the one with the most room.

    Room is the least clearance, along the finger-opening axis, between the open fingers and
    any other object standing near the grasp; ties go to the smaller wrist turn.
    """
    centre = truth.objects[role].position[:2]
    best, best_key = candidates[0], (-math.inf, 0.0)
    for yaw in candidates:
        axis = _opening_axis(yaw)
        across = np.array([-axis[1], axis[0]])
        room = math.inf
        for other, obj in truth.objects.items():
            if other == role or obj.kind in ("zone", "plate", "sphere") or obj.position[2] > 0.2:
                continue
            d = obj.position[:2] - centre
            reach = 0.5 * math.hypot(obj.size[0], obj.size[1])
            if abs(float(d @ across)) - reach > 0.025:  # beside the fingers, not in their way
                continue
            room = min(room, abs(float(d @ axis)) - reach - 0.06)
        key = (min(room, 0.05), -abs(wrap_angle(yaw - current) % math.pi))
        if key > best_key:
            best, best_key = yaw, key
    return best


def segment_inside(
    workspace: Workspace, a: NDArray[np.float64], b: NDArray[np.float64], samples: int = 24
) -> bool:
    """Whether the straight line from ``a`` to ``b`` (base frame, m) stays in ``workspace``."""
    return all(workspace.contains(a + t * (b - a)) for t in np.linspace(0.0, 1.0, samples + 1))


def route(
    workspace: Workspace, start: NDArray[np.float64], goal: NDArray[np.float64]
) -> list[NDArray[np.float64]]:
    """Points to move through from ``start`` to ``goal`` (base frame, m): ``[goal]`` when the
    straight line stays in ``workspace``, else a detour point above the two ends' mid-bearing
    farther out from the base axis first (the region near the base is what a line may cut)."""
    if not workspace.contains(start) or segment_inside(workspace, start, goal):
        return [goal]
    z = max(float(start[2]), float(goal[2]))
    bearing = 0.5 * (start[:2] / max(float(np.linalg.norm(start[:2])), 1e-9))
    bearing += 0.5 * (goal[:2] / max(float(np.linalg.norm(goal[:2])), 1e-9))
    if float(np.linalg.norm(bearing)) < 1e-6:
        bearing = np.array([1.0, 0.0])
    bearing /= float(np.linalg.norm(bearing))
    for radius in np.arange(0.30, 0.72, 0.02):
        via = np.array([*(radius * bearing), z])
        if segment_inside(workspace, start, via) and segment_inside(workspace, via, goal):
            return [via, goal]
    return [goal]


def cube_yaws(yaw: float) -> list[float]:
    """The two tool yaws that close on a cube's faces turned by ``yaw`` (rad)."""
    return [wrap_angle(yaw), wrap_angle(yaw + math.pi / 2.0)]


def pick(
    run: ScriptedRun, role: str, yaws: Sequence[float], grasp_height: float, clear_z: float = 0.0
) -> bool:
    """Open, come down on ``role`` from straight above at the roomiest of ``yaws``, close, and
    lift it back to the approach height.

    ``grasp_height`` is the tool height above the object's centre at the grasp, m. The tool
    passes over to the object at least ``clear_z`` (base frame, m) high and ``APPROACH_HEIGHT``
    above the object: it first rises in place if it is lower.
    """
    truth = run.truth()
    obj = truth.objects[role]
    yaw = grasp_yaw(truth, role, yaws, run.tool_yaw())
    run.grip("open")
    above_z = max(float(obj.position[2]) + APPROACH_HEIGHT, clear_z)
    tool = run.tool()
    if tool[2] < above_z - 0.005:
        run.move(np.array([tool[0], tool[1], above_z]), speed=SLOW_SPEED)
    run.travel(np.array([*obj.position[:2], above_z]), yaw=yaw)
    obj = run.truth().objects[role]  # re-measure: nothing should have moved, but be sure
    grasp = obj.position + np.array([0.0, 0.0, grasp_height])
    grasp[2] = max(grasp[2], TIP_OFFSET + 0.006)
    run.move(grasp, yaw=yaw, speed=SLOW_SPEED)
    held = run.grip("close")
    if not held:
        run.notes.append(f"the gripper closed on nothing at {role}")
        return False
    tool = run.tool()
    run.move(np.array([tool[0], tool[1], above_z]), speed=SLOW_SPEED)
    return True


def put_held_on(
    run: ScriptedRun,
    role: str,
    base_xy: NDArray[np.float64],
    base_yaw: float,
    top: float,
    drop: float,
) -> ObjectTruth:
    """Carry the held ``role`` over ``base_xy`` (base frame, m), turn its faces to
    ``base_yaw``, release it ``drop`` m above ``top`` (the support's top face, base frame z)
    and rise clear; returns where it settled."""
    truth = run.truth()
    block = truth.objects[role]
    tool = run.tool()
    tool_yaw = run.tool_yaw()
    # The block's pose in the hand, measured after the lift.
    offset_world = block.position - tool
    c, s = math.cos(-tool_yaw), math.sin(-tool_yaw)
    offset_hand = np.array(
        [c * offset_world[0] - s * offset_world[1], s * offset_world[0] + c * offset_world[1]]
    )
    in_hand_yaw = block.yaw - tool_yaw
    # Turn the tool so the block's faces line up with the stack's (cubes: modulo pi/2).
    turn = wrap_angle(base_yaw - (tool_yaw + in_hand_yaw))
    turn = wrap_angle(turn, math.pi / 2.0)
    new_yaw = tool_yaw + turn
    c, s = math.cos(new_yaw), math.sin(new_yaw)
    offset_new = np.array(
        [c * offset_hand[0] - s * offset_hand[1], s * offset_hand[0] + c * offset_hand[1]]
    )
    bottom_below_centre = 0.5 * block.size[2]
    carry = top + 2.0 * bottom_below_centre + 0.08
    goal_xy = base_xy - offset_new
    release_z = top + drop + bottom_below_centre - offset_world[2]
    carry_z = max(float(tool[2]), carry - float(offset_world[2]))
    run.travel(np.array([goal_xy[0], goal_xy[1], carry_z]), yaw=new_yaw)
    run.move(np.array([goal_xy[0], goal_xy[1], release_z]), yaw=new_yaw, speed=SLOW_SPEED)
    run.grip("open")
    run.wait(0.3)
    settled = run.truth().objects[role]
    # Rise straight up until the fingertips clear the stack's new top.
    new_top = float(settled.position[2] + 0.5 * settled.size[2])
    tool = run.tool()
    rise_z = max(float(tool[2]) + 0.03, new_top + TIP_OFFSET + STACK_CLEARANCE)
    run.move(np.array([tool[0], tool[1], rise_z]), speed=SLOW_SPEED)
    return settled
