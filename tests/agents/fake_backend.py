"""A scripted RobotBackend (protocol version 2) for agent tests: no physics, every call recorded."""

from __future__ import annotations

import math
import threading

import numpy as np

from hammr.agents.perception import SceneEstimate
from hammr.backend import (
    GRIPPER_ACTIONS,
    PROTOCOL_VERSION,
    Capabilities,
    GripperGeometry,
    GripperResult,
    MoveResult,
    Observation,
    Reachability,
    RobotState,
    TaskInfo,
)
from hammr.errors import InvalidInputError, PerceptionError

PANDA_LIKE = GripperGeometry(
    max_opening=0.08,
    finger_width=0.021,
    finger_depth=0.020,
    tip_offset=0.01,
    hand_half_length=0.095,
    hand_half_width=0.025,
    hand_clearance=0.045,
)
"""A hand about the size of a Panda's (metres); tests pass other sizes."""
GRASP_BELOW = 0.15
"""A close with the tool below this height (m) closes on an object (when ``holds``); higher
up it closes on nothing."""


class FakeBackend:
    """Moves succeed instantly unless ``fail_move`` names the 1-based move that fails.

    Args:
        fail_move: the 1-based move that fails (``None``: none).
        holds: a close with the tool below ``GRASP_BELOW`` ends holding something.
        gripper: the gripper geometry it declares.
        capabilities: what it declares it can do (``yaw_range`` is enforced: a yaw outside
            it is refused with InvalidInputError, a yaw given to a fixed wrist too).
        variations: what ``task_variations`` returns for every task name.
        wrist_yaw: the tool yaw at start, rad.
        world: where the objects really are (what a MotionAgent's own look before it moves
            finds, see tests/agents/conftest.py); ``None``: the scene each execution is handed.
            Its cameras' frames are black either way.
    """

    def __init__(
        self,
        *,
        fail_move: int | None = None,
        holds: bool = True,
        gripper: GripperGeometry = PANDA_LIKE,
        capabilities: Capabilities | None = None,
        variations: tuple[dict[str, object], ...] = (),
        wrist_yaw: float = 0.0,
        world: SceneEstimate | None = None,
    ) -> None:
        self.world = world
        self.calls: list[tuple[str, object]] = []
        self.position = np.array([0.4, 0.0, 0.4])
        self.yaw = float(wrist_yaw)
        self.fail_move = fail_move
        self.holds = holds
        self.closed = False
        self.grasped = False
        self.moves = 0
        self.time = 0.0
        self.stopped = threading.Event()
        self._gripper = gripper
        self._capabilities = capabilities or Capabilities()
        self._variations = variations

    @property
    def protocol_version(self) -> int:
        return PROTOCOL_VERSION

    @property
    def gripper(self) -> GripperGeometry:
        return self._gripper

    @property
    def capabilities(self) -> Capabilities:
        return self._capabilities

    def task_variations(self, name: str) -> tuple[dict[str, object], ...]:
        return self._variations

    def load_task(self, name, *, seed=None, variation=None):
        self.calls.append(("load_task", (name, variation)))
        n = max(1, len(self._variations))
        return TaskInfo(name, variation or 0, n, {}, ("do it",), seed)

    def cameras(self) -> tuple[str, ...]:
        return ("front",)

    def get_camera_observation(self, camera: str = "front") -> Observation:
        if camera not in self.cameras():
            raise InvalidInputError(f"Unknown camera {camera!r}; the cameras are front.")
        self.calls.append(("observe", camera))
        h, w = 4, 4
        k = np.array([[4.0, 0.0, (w - 1) / 2], [0.0, 4.0, (h - 1) / 2], [0.0, 0.0, 1.0]])
        t = np.eye(4)
        t[:3, 3] = (0.0, 0.0, 1.0)
        t[:3, :3] = np.diag([1.0, -1.0, -1.0])  # looking straight down from 1 m
        depth = np.ones((h, w), np.float32)
        v, u = np.mgrid[0:h, 0:w]
        rays = np.stack([(u - k[0, 2]) / k[0, 0], (v - k[1, 2]) / k[1, 1], np.ones((h, w))], -1)
        points = (rays * depth[..., None]) @ t[:3, :3].T + t[:3, 3]
        return Observation(
            camera,
            np.zeros((h, w, 3), np.uint8),
            depth,
            points.astype(np.float32),
            k,
            t,
        )

    def _check_pose(self, position, yaw, approach) -> np.ndarray:
        try:
            target = np.asarray(position, dtype=float)
        except (TypeError, ValueError):
            target = np.full(1, np.nan)
        if target.shape != (3,) or not np.all(np.isfinite(target)):
            raise InvalidInputError(f"position must be three finite numbers, got {position!r}.")
        if approach is not None and tuple(float(a) for a in approach) != (0.0, 0.0, -1.0):
            raise InvalidInputError("This fake's tool points straight down only.")
        yaw_range = self._capabilities.yaw_range
        if yaw is not None:
            if yaw_range is None:
                raise InvalidInputError("This wrist has no yaw control; yaw must be None.")
            if not (math.isfinite(yaw) and yaw_range[0] - 1e-9 <= yaw <= yaw_range[1] + 1e-9):
                raise InvalidInputError(f"yaw {yaw!r} is outside the wrist's range {yaw_range}.")
        return target

    def reachable(self, position, *, yaw=None, approach=None) -> Reachability:
        target = np.asarray(position, dtype=float)
        if target.shape != (3,) or not np.all(np.isfinite(target)):
            raise InvalidInputError(f"position must be three finite numbers, got {position!r}.")
        try:
            self._check_pose(position, yaw, approach)
        except InvalidInputError as exc:  # a pose the arm cannot take
            return Reachability(False, str(exc))
        return Reachability(True)

    def move_to_position(self, position, *, yaw=None, speed=None, approach=None):
        target = self._check_pose(position, yaw, approach)
        if speed is not None and not (
            isinstance(speed, (int, float)) and 0.0 < speed <= self._capabilities.max_speed
        ):
            raise InvalidInputError(f"speed must be in (0, max_speed] m/s, got {speed!r}.")
        self.moves += 1
        self.calls.append(("move", (tuple(np.round(target, 4)), yaw)))
        self.time += 0.5
        if self.fail_move == self.moves:
            return MoveResult(False, self.position.copy(), 0.05, 10, 0.1, "blocked", blocked=True)
        self.position = target
        if yaw is not None:
            self.yaw = float(yaw)
        return MoveResult(True, target.copy(), 0.0, 10, 0.5)

    def control_gripper(self, action: str) -> GripperResult:
        if not isinstance(action, str) or action not in GRIPPER_ACTIONS:
            raise InvalidInputError("action must be 'open' or 'close'")
        self.calls.append(("gripper", action))
        self.closed = action == "close"
        self.grasped = self.closed and self.holds and self.position[2] < GRASP_BELOW
        self.time += 0.2
        return GripperResult(action, self._opening(), self._holding(), 10, 0.2)  # type: ignore[arg-type]

    def _holding(self) -> bool:
        return self.grasped

    def _opening(self) -> float:
        if self._holding():
            return 0.05
        return 0.0 if self.closed else self._gripper.max_opening

    def get_state(self) -> RobotState:
        return RobotState(
            self.position.copy(),
            np.eye(3),
            self.yaw,
            np.zeros(7),
            self._opening(),
            self._holding(),
            self.time,
        )

    def stop(self) -> None:
        self.stopped.set()

    def motions(self) -> list[tuple[str, object]]:
        """Every call that moved something (arm or gripper)."""
        return [c for c in self.calls if c[0] in ("move", "gripper")]


class Sees:
    """A perception that finds ``scene`` in any frames (a world the test lays out); counts its
    looks."""

    def __init__(self, scene: SceneEstimate | None) -> None:
        self.scene = scene
        self.looks = 0

    def perceive(self, observations, plan, *, task=None, state=None) -> SceneEstimate:  # type: ignore[no-untyped-def]
        self.looks += 1
        if self.scene is None:
            raise PerceptionError("The frames are black: nothing is located.")
        return self.scene


class FakeScorer:
    """A scorer that says solved after the ``solved_after``-th call (1-based) only, like a button
    that springs back; counts its calls."""

    def __init__(self, solved_after: int | None = None, *, stays: bool = False) -> None:
        self.calls = 0
        self.solved_after = solved_after
        self.stays = stays

    def task_success(self) -> bool:
        self.calls += 1
        if self.solved_after is None:
            return False
        if self.stays:
            return self.calls >= self.solved_after
        return self.calls == self.solved_after


def wrap_pi(angle: float) -> float:
    return (angle + math.pi / 2) % math.pi - math.pi / 2


__all__ = ["PANDA_LIKE", "FakeBackend", "FakeScorer", "Sees", "wrap_pi"]
