"""Scripted solvers that read ground truth, proving each task solvable with this robot and physics.

An oracle is not an agent: it reads object poses from :meth:`MujocoBackend.ground_truth` (the
evaluation interface), which no agent receives. It moves only through the backend's public
motion calls (``move_to_position``, ``control_gripper``, ``wait``), so it exercises the same
controller, friction grasps and success checks as an agent would.

Grasps turn the gripper to the object's yaw. Stacking places each block on the *measured* top
of the stack (the last placed block's pose as it settled) with the held block's measured offset
in the hand, and releases from a drop height that grows with every placed block.

All positions are in the robot base frame (the table top is at z = 0), metres and radians.

Run ``python -m hammr.sim.oracle --episodes N --seed S [--tasks ...] [--randomize]
[--json PATH]``.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from hammr.errors import HammrError, InvalidInputError, WorkspaceError
from hammr.sim.backend import GroundTruth, MujocoBackend, ObjectTruth
from hammr.sim.robot import TIP_OFFSET
from hammr.sim.tasks import TASKS, get_task
from hammr.sim.workspace import Workspace

__all__ = [
    "EpisodeOutcome",
    "OracleFailure",
    "episode_seed",
    "main",
    "run_episode",
    "run_oracle",
    "solve",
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


class OracleFailure(HammrError, RuntimeError):
    """A scripted step could not be carried out (the message says which and why)."""


@dataclass
class _Run:
    """Bookkeeping of one scripted episode."""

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
        for point in _route(self.backend.workspace, self.tool(), goal):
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


def _wrap(angle: float) -> float:
    return float((angle + math.pi) % (2.0 * math.pi) - math.pi)


def _opening_axis(yaw: float) -> NDArray[np.float64]:
    return np.array([math.cos(yaw), math.sin(yaw)])


def _grasp_yaw(truth: GroundTruth, role: str, candidates: Sequence[float], current: float) -> float:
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
        key = (min(room, 0.05), -abs(_wrap(yaw - current) % math.pi))
        if key > best_key:
            best, best_key = yaw, key
    return best


def _segment_inside(
    workspace: Workspace, a: NDArray[np.float64], b: NDArray[np.float64], samples: int = 24
) -> bool:
    """Whether the straight line from ``a`` to ``b`` (base frame, m) stays in ``workspace``."""
    return all(workspace.contains(a + t * (b - a)) for t in np.linspace(0.0, 1.0, samples + 1))


def _route(
    workspace: Workspace, start: NDArray[np.float64], goal: NDArray[np.float64]
) -> list[NDArray[np.float64]]:
    """Points to move through from ``start`` to ``goal`` (base frame, m): ``[goal]`` when the
    straight line stays in ``workspace``, else a detour point above the two ends' mid-bearing
    farther out from the base axis first (the region near the base is what a line may cut)."""
    if not workspace.contains(start) or _segment_inside(workspace, start, goal):
        return [goal]
    z = max(float(start[2]), float(goal[2]))
    bearing = 0.5 * (start[:2] / max(float(np.linalg.norm(start[:2])), 1e-9))
    bearing += 0.5 * (goal[:2] / max(float(np.linalg.norm(goal[:2])), 1e-9))
    if float(np.linalg.norm(bearing)) < 1e-6:
        bearing = np.array([1.0, 0.0])
    bearing /= float(np.linalg.norm(bearing))
    for radius in np.arange(0.30, 0.72, 0.02):
        via = np.array([*(radius * bearing), z])
        if _segment_inside(workspace, start, via) and _segment_inside(workspace, via, goal):
            return [via, goal]
    return [goal]


def _cube_yaws(yaw: float) -> list[float]:
    return [_wrap(yaw), _wrap(yaw + math.pi / 2.0)]


def _pick(
    run: _Run, role: str, yaws: Sequence[float], grasp_height: float, clear_z: float = 0.0
) -> bool:
    """Open, come down on ``role`` from straight above at the roomiest of ``yaws``, close, and
    lift it back to the approach height.

    ``grasp_height`` is the tool height above the object's centre at the grasp, m. The tool
    passes over to the object at least ``clear_z`` (base frame, m) high and ``APPROACH_HEIGHT``
    above the object: it first rises in place if it is lower.
    """
    truth = run.truth()
    obj = truth.objects[role]
    yaw = _grasp_yaw(truth, role, yaws, run.tool_yaw())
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


# --- the five solvers -----------------------------------------------------------------------


def _reach_target(run: _Run) -> None:
    goal = np.array(run.truth().objects["target"].position, float)
    goal[2] = max(goal[2], TIP_OFFSET + 0.02)  # fingertips stay off the table
    run.travel(goal)


def _push_button(run: _Run) -> None:
    cap = run.truth().objects["cap"]
    top = cap.position[2] + cap.size[2] / 2.0
    above = np.array([*cap.position[:2], top + TIP_OFFSET + 0.06])
    run.grip("close")
    run.travel(above)
    run.move(np.array([*cap.position[:2], top + TIP_OFFSET - 0.0055]), speed=SLOW_SPEED)
    run.wait(0.2)
    run.move(above, speed=SLOW_SPEED)


def _pick_and_lift(run: _Run) -> None:
    target = run.truth().objects["target"]
    if not _pick(run, "target", _cube_yaws(target.yaw), 0.0):
        return
    truth = run.truth()
    zone = truth.objects["zone"].position  # the lift-target sphere's centre
    offset = truth.objects["target"].position - run.tool()
    run.travel(zone - offset, speed=SLOW_SPEED)
    run.wait(0.3)


def _put_rubbish_in_bin(run: _Run) -> None:
    truth = run.truth()
    rubbish = truth.objects["rubbish"]
    carry = float(truth.info["carry_height"])  # type: ignore[arg-type]
    yaws = [_wrap(rubbish.yaw + math.pi / 2.0)]  # close across the paper's narrow core
    if not _pick(run, "rubbish", yaws, 0.0):
        return
    bin_pos = run.truth().objects["bin"].position
    tool = run.tool()
    run.move(np.array([tool[0], tool[1], carry]), speed=SLOW_SPEED)
    run.travel(np.array([bin_pos[0], bin_pos[1], carry]), speed=SLOW_SPEED)
    run.grip("open")
    run.wait(0.6)


def _put_held_on(
    run: _Run, role: str, base_xy: NDArray[np.float64], base_yaw: float, top: float, drop: float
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
    turn = _wrap(base_yaw - (tool_yaw + in_hand_yaw))
    turn = (turn + math.pi / 4.0) % (math.pi / 2.0) - math.pi / 4.0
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


def _stack_blocks(run: _Run) -> None:
    truth = run.truth()
    needed = int(truth.info["num_blocks"])  # type: ignore[call-overload]
    plane = truth.objects["plane"]
    # Nearest the plane first: the shortest carries.
    targets = sorted(
        truth.info["targets"],  # type: ignore[call-overload]
        key=lambda r: float(np.linalg.norm(truth.objects[r].position[:2] - plane.position[:2])),
    )
    base_xy = plane.position[:2].copy()
    base_yaw = plane.yaw
    top = 0.0  # height of the stack's top face above the table
    placed = 0
    for role in targets:
        if placed == needed:
            break
        block = run.truth().objects[role]
        clear_z = top + TIP_OFFSET + STACK_CLEARANCE if placed else 0.0
        try:
            picked = _pick(run, role, _cube_yaws(block.yaw), 0.0, clear_z=clear_z)
        except WorkspaceError as exc:  # out of reach: try another target block
            run.notes.append(f"{role}: {exc}")
            picked = False
        if not picked:
            run.grip("open")
            continue
        settled = _put_held_on(run, role, base_xy, base_yaw, top, 0.004 + 0.003 * placed)
        half_plane = float(run.truth().info["plane_half"])  # type: ignore[arg-type]
        if float(np.linalg.norm(settled.position[:2] - plane.position[:2])) > half_plane:
            run.notes.append(f"{role} fell off the stack")
            continue
        placed += 1
        top = float(settled.position[2] + 0.5 * settled.size[2])
        base_xy = settled.position[:2].copy()
        base_yaw = settled.yaw
    run.wait(0.3)


def _place_on(run: _Run) -> None:
    truth = run.truth()
    below = truth.objects["destination"]
    block = truth.objects["object"]
    top = float(below.position[2] + 0.5 * below.size[2])
    if not _pick(
        run, "object", _cube_yaws(block.yaw), 0.0, clear_z=top + TIP_OFFSET + STACK_CLEARANCE
    ):
        return
    _put_held_on(run, "object", below.position[:2].copy(), below.yaw, top, 0.004)
    run.wait(0.3)


SOLVERS: dict[str, Callable[[_Run], None]] = {
    "reach_target": _reach_target,
    "push_button": _push_button,
    "pick_and_lift": _pick_and_lift,
    "put_rubbish_in_bin": _put_rubbish_in_bin,
    "stack_blocks": _stack_blocks,
    "place_on": _place_on,
}
"""Canonical task name -> scripted solver."""


# --- episodes and the benchmark -------------------------------------------------------------


@dataclass(frozen=True)
class EpisodeOutcome:
    """One scripted episode.

    Attributes:
        task, variation, seed: what was run.
        success: the task reported success during or at the end of the script.
        sim_time: simulated seconds of the script (after loading), s.
        wall_time: wall-clock seconds of load plus script, s.
        notes: moves that did not arrive and steps that failed, in order.
    """

    task: str
    variation: int
    seed: int
    success: bool
    sim_time: float
    wall_time: float
    notes: tuple[str, ...] = ()


def solve(backend: MujocoBackend) -> tuple[bool, float, tuple[str, ...]]:
    """Run the scripted solver of the task loaded in ``backend``.

    Returns ``(success, simulated seconds, notes)``; success is the task's own check, true as
    soon as any step reported it (as RLBench ends an episode on success) or at the end.
    """
    task = backend.ground_truth().task
    run = _Run(backend)
    try:
        SOLVERS[task](run)
    except HammrError as exc:  # e.g. a target outside the workspace: the script fails
        run.notes.append(f"{type(exc).__name__}: {exc}")
    success = run.completed or backend.scorer.task_success()
    return success, run.sim_time, tuple(run.notes)


def episode_seed(seed: int, episode: int) -> int:
    """The layout seed of episode ``episode`` of a benchmark run with seed ``seed``."""
    return seed * 100_000 + episode


def run_episode(backend: MujocoBackend, task: str, *, variation: int, seed: int) -> EpisodeOutcome:
    """Load ``task`` (variation, seed) into ``backend`` and run its solver."""
    start = time.perf_counter()
    info = backend.load_task(task, seed=seed, variation=variation)
    success, sim_time, notes = solve(backend)
    return EpisodeOutcome(
        info.name, info.variation, seed, success, sim_time, time.perf_counter() - start, notes
    )


def run_oracle(
    tasks: Sequence[str],
    episodes: int,
    seed: int,
    *,
    backend: MujocoBackend | None = None,
    on_episode: Callable[[EpisodeOutcome], None] | None = None,
) -> dict[str, list[EpisodeOutcome]]:
    """Run ``episodes`` episodes of each task; episode ``i`` uses variation
    ``i % num_variations`` and seed :func:`episode_seed` ``(seed, i)``."""
    if episodes < 1:
        raise InvalidInputError(f"episodes must be at least 1, got {episodes}.")
    if seed < 0:
        raise InvalidInputError(f"seed must be a non-negative integer, got {seed}.")
    names = [get_task(t).name for t in tasks]
    sim = backend if backend is not None else MujocoBackend(render=False)
    results: dict[str, list[EpisodeOutcome]] = {}
    for name in names:
        n = TASKS[name].num_variations
        outcomes = []
        for i in range(episodes):
            outcome = run_episode(sim, name, variation=i % n, seed=episode_seed(seed, i))
            outcomes.append(outcome)
            if on_episode is not None:
                on_episode(outcome)
        results[name] = outcomes
    return results


def _table(results: dict[str, list[EpisodeOutcome]]) -> str:
    lines = [f"{'task':<20} {'success':>9} {'sim s':>7} {'wall s':>7}"]
    for name, outcomes in results.items():
        k = sum(o.success for o in outcomes)
        sim = float(np.mean([o.sim_time for o in outcomes]))
        wall = float(np.mean([o.wall_time for o in outcomes]))
        lines.append(f"{name:<20} {f'{k}/{len(outcomes)}':>9} {sim:>7.2f} {wall:>7.2f}")
    return "\n".join(lines)


def main(argv: Sequence[str] | None = None) -> int:
    """Command line: run the oracle, print a per-task table, optionally write JSON."""
    parser = argparse.ArgumentParser(
        prog="python -m hammr.sim.oracle",
        description="Solve the simulated tasks with scripted, ground-truth oracles.",
    )
    parser.add_argument("--episodes", type=int, default=10, help="episodes per task")
    parser.add_argument("--seed", type=int, default=0, help="benchmark seed")
    parser.add_argument("--tasks", nargs="+", default=list(TASKS), help="task names (default: all)")
    parser.add_argument("--json", type=str, default=None, help="write results to this file")
    parser.add_argument("--verbose", action="store_true", help="print every failed episode")
    parser.add_argument(
        "--randomize", action="store_true", help="lay every episode out in the randomised world"
    )
    args = parser.parse_args(argv)

    def report(outcome: EpisodeOutcome) -> None:
        if args.verbose and not outcome.success:
            print(
                f"FAIL {outcome.task} variation {outcome.variation} seed {outcome.seed}: "
                f"{'; '.join(outcome.notes) or 'task not solved'}",
                file=sys.stderr,
            )

    try:
        backend = MujocoBackend(render=False, randomize=args.randomize)
        results = run_oracle(
            args.tasks, args.episodes, args.seed, backend=backend, on_episode=report
        )
    except InvalidInputError as exc:
        parser.error(str(exc))
    print(_table(results))
    if args.json:
        payload = {
            "seed": args.seed,
            "tasks": {
                name: {
                    "episodes": len(outcomes),
                    "successes": sum(o.success for o in outcomes),
                    "mean_sim_seconds": float(np.mean([o.sim_time for o in outcomes])),
                    "mean_wall_seconds": float(np.mean([o.wall_time for o in outcomes])),
                    "failures": [
                        {"variation": o.variation, "seed": o.seed, "notes": list(o.notes)}
                        for o in outcomes
                        if not o.success
                    ],
                }
                for name, outcomes in results.items()
            },
        }
        with open(args.json, "w", encoding="utf-8") as fh:
            json.dump(payload, fh, indent=2)
        print(f"wrote {args.json}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
