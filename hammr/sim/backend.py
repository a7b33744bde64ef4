"""``MujocoBackend``: the simulated Panda as a :class:`hammr.backend.RobotBackend`.

Everything the protocol returns is in the robot base frame (x forward, y left, z up, metres;
radians). The base stands at ``hammr.sim.scene.ROBOT_BASE_POS`` in the world with the world's
axes, so ``p_base = p_world - ROBOT_BASE_POS``.

This module is the protocol implementation, what agents may call. Ground truth lives outside
the protocol, in the evaluation interface the backend inherits
(:mod:`hammr.sim.evaluation_interface`: :meth:`MujocoBackend.ground_truth`,
:attr:`MujocoBackend.scorer`, :attr:`MujocoBackend.world` ...), for oracles and scoring only.
"""

from __future__ import annotations

import math
import secrets
from collections.abc import Mapping

import numpy as np
from numpy.typing import NDArray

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
from hammr.errors import BackendError, InvalidInputError, WorkspaceError
from hammr.sim import robot, scene
from hammr.sim.arguments import MAX_SPEED, check_approach, check_speed, check_target, is_int, real
from hammr.sim.arm_ik import ArmIK, ControllerSettings, ProbeResult
from hammr.sim.cameras import CameraRig
from hammr.sim.episode import Episode, Recorder, lay_out
from hammr.sim.evaluation_interface import EvaluationInterface, GroundTruth, ObjectTruth
from hammr.sim.randomize import Randomizer
from hammr.sim.reach_probe import ReachProbe
from hammr.sim.sensor_noise import MAX_DEPTH_NOISE, with_depth_noise, with_rgb_noise
from hammr.sim.tasks.base import Task
from hammr.sim.tool_pose import nearest_yaw, site_to_tool, tool_yaw
from hammr.sim.workspace import DEFAULT_WORKSPACE, MAX_TILT, TILTED_REACH, Workspace
from hammr.sim.world import SimWorld

__all__ = ["MAX_DEPTH_NOISE", "MAX_SPEED", "GroundTruth", "MujocoBackend", "ObjectTruth"]

DEFAULT_SPEED = 0.3
"""Default peak tool speed of a move, m/s."""
MAX_WAIT = 60.0
"""Longest single :meth:`MujocoBackend.wait`, simulated seconds."""


class MujocoBackend(EvaluationInterface):
    """A simulated Franka-Panda-like arm on a table, in MuJoCo, driven by mink IK.

    The :class:`~hammr.backend.RobotBackend` protocol is defined here; the evaluation
    interface (ground truth, the scorer) comes from :class:`EvaluationInterface`.

    Args:
        width, height: camera image size in pixels (16 to 4096).
        render: create cameras; ``False`` runs physics only (observations then raise
            :class:`BackendError`).
        speed: default peak tool speed of a move, m/s, in (0, ``MAX_SPEED``].
        settings: controller tuning (see :class:`ControllerSettings`).
        depth_noise: relative Gaussian depth noise of the cameras: each valid depth pixel gets a
            standard deviation of ``depth_noise * depth`` (0.001 is 1 mm at 1 m, like a good
            RGB-D sensor); the point cloud is computed from the noisy depth. Reproducible per
            episode seed. 0 (the default) renders exact depth.
        robot_mask: render each observation's ``robot_mask`` (a segmentation render: pixels
            showing a geom of the robot's links, hand or fingers); ``False`` leaves it
            ``None`` and saves that render.
        randomize: lay every episode out in the randomised world
            (:mod:`hammr.sim.randomize`: lights, sizes, colour shades, table and floor
            colours, camera poses and fields of view, RGB and depth noise), reproducible from
            the episode seed; :meth:`load_task` may override it per episode.
    """

    def __init__(
        self,
        *,
        width: int = 640,
        height: int = 480,
        render: bool = True,
        speed: float = DEFAULT_SPEED,
        settings: ControllerSettings | None = None,
        depth_noise: float = 0.0,
        robot_mask: bool = True,
        randomize: bool = False,
    ) -> None:
        for label, value in (("width", width), ("height", height)):
            if not is_int(value) or not 16 <= int(value) <= 4096:
                raise InvalidInputError(
                    f"{label} must be an integer number of pixels from 16 to 4096, got {value!r}."
                )
        if not isinstance(render, bool):
            raise InvalidInputError(f"render must be True or False, got {render!r}.")
        if not isinstance(robot_mask, bool):
            raise InvalidInputError(f"robot_mask must be True or False, got {robot_mask!r}.")
        self.robot_mask = robot_mask
        if not isinstance(randomize, bool):
            raise InvalidInputError(f"randomize must be True or False, got {randomize!r}.")
        self.randomize = randomize
        check_speed(speed)
        noise = real(depth_noise)
        if noise is None or not 0.0 <= noise <= MAX_DEPTH_NOISE:
            raise InvalidInputError(
                f"depth_noise must be a number from 0 to {MAX_DEPTH_NOISE} (relative), got "
                f"{depth_noise!r}."
            )
        self.depth_noise = noise
        self._noise_rng = np.random.default_rng(0)
        self.width = int(width)
        self.height = int(height)
        self.render = render
        self.default_speed = float(speed)
        self.settings = settings or ControllerSettings()
        self._iks: tuple[ArmIK, ReachProbe] | None = None  # built at first use (see _ik)
        self._episode: Episode | None = None
        self._recorder: Recorder | None = None

    @property
    def _ik(self) -> ArmIK:
        """The IK the episodes' controllers share, built (with its library) at first use, so
        that a backend made at a server's start costs little until a task is laid out."""
        return self._arm_iks()[0]

    @property
    def _reach(self) -> ReachProbe:
        """The reachability probe (its own IK, which leaves the episode's as it is)."""
        return self._arm_iks()[1]

    def _arm_iks(self) -> tuple[ArmIK, ReachProbe]:
        if self._iks is None:
            self._iks = (ArmIK(self.settings), ReachProbe(self.settings))
        return self._iks

    def _validate_target(
        self, position: object, yaw: object, speed: object, *, check_bounds: bool = True
    ) -> tuple[NDArray[np.float64], float | None, float]:
        return check_target(
            position,
            yaw,
            speed,
            default_speed=self.default_speed,
            workspace=self.workspace,
            check_bounds=check_bounds,
        )

    @property
    def workspace(self) -> Workspace:
        """Tool positions :meth:`move_to_position` accepts (base frame, m)."""
        return DEFAULT_WORKSPACE

    @property
    def base_position(self) -> NDArray[np.float64]:
        """World position of the robot base, m (base axes are the world's)."""
        return np.array(scene.ROBOT_BASE_POS)

    # --- RobotBackend -------------------------------------------------------------------
    @property
    def protocol_version(self) -> int:
        """The RobotBackend protocol version spoken here."""
        return PROTOCOL_VERSION

    @property
    def gripper(self) -> GripperGeometry:
        """The simulated Panda hand's geometry (m)."""
        return robot.GRIPPER_GEOMETRY

    @property
    def capabilities(self) -> Capabilities:
        """Approach directions tilted up to ``MAX_TILT`` from straight down; any wrist yaw
        (the hand is symmetric); speeds in m/s."""
        return Capabilities(
            approach="any",
            max_tilt=MAX_TILT,
            yaw_range=(-math.pi, math.pi),
            default_speed=self.default_speed,
            max_speed=MAX_SPEED,
            position_tolerance=self.settings.position_tolerance,
        )

    def task_variations(self, name: str) -> tuple[Mapping[str, object], ...]:
        """The parameters of each variation of task ``name``; moves nothing."""
        from hammr.sim.tasks import get_task

        task = get_task(name)
        return tuple(task.parameters(v) for v in range(task.num_variations))

    def reachable(
        self,
        position: NDArray[np.float64] | tuple[float, float, float] | list[float],
        *,
        yaw: float | None = None,
        approach: tuple[float, float, float] | None = None,
    ) -> Reachability:
        """Whether :meth:`move_to_position` can take the tool from where it is to ``position``
        (base frame, m) with the finger-opening axis at ``yaw`` (rad; ``None`` keeps the
        current one) and the approach ``approach`` (unit vector, base frame; ``None`` straight
        down).

        Answered by the arm's own inverse kinematics from the current posture (joint limits,
        speed limits, the table), on a model of its own: nothing in the simulation moves. It
        is the search the move runs (:meth:`ArmIK.plan`; see :meth:`move_to_position` for
        where): the straight line from the current posture, and where that falls just short,
        the line after an elbow swivel, then the line with the joints allowed
        ``close_margin`` of their ranges. A yes is a move that gets there; its ``assist``
        names the swivel or the closer margin when the plain line does not (``None`` when it
        does). Where the move runs no search (straight down inside the workspace, more than
        ``NEAR_INNER`` beyond its inner sphere) this is the plain line's answer, and a no
        there may still go. The answer is a function of the current posture and the
        arguments only. Malformed input raises InvalidInputError as :meth:`move_to_position`
        does.
        """
        target, yaw_value, _ = self._validate_target(position, yaw, None, check_bounds=False)
        direction = check_approach(approach)
        searched = self._reach.searched(target, direction, self.workspace)
        return self._reach.probe(self._episode, target, yaw_value, direction, swivel=searched)[0]

    def stop(self) -> None:
        """Cut the move in progress short; the arm holds where it is. Thread-safe."""
        episode = self._episode
        if episode is not None:
            episode.controller.stop_requested.set()

    def load_task(
        self,
        name: str | Task,
        *,
        seed: int | None = None,
        variation: int | None = None,
        randomize: bool | None = None,
    ) -> TaskInfo:
        """Reset to a new episode of task ``name`` laid out from ``seed``.

        ``name`` is a registered task name or alias (``hammr.sim.tasks.get_task``), or a
        :class:`~hammr.sim.tasks.base.Task` instance (a task of your own).

        ``seed`` ``None`` draws a fresh seed; ``variation`` ``None`` draws one from the seeded
        generator. The arm starts at the home posture with the gripper open and the objects
        are left to settle for ``SETTLE_TIME`` simulated seconds.

        ``randomize`` (``None``: the constructor's choice) lays the episode out in the
        randomised world; its actual values come from the seed as well, and only the
        evaluation interface (:meth:`ground_truth`) reports them: ``TaskInfo.objects`` always
        holds the task's nominal descriptions. Object positions of a seed do not depend on
        ``randomize`` except where randomised sizes change which layouts fit.

        Raises:
            InvalidInputError: unknown task, a seed that is not a non-negative integer, a
                variation outside ``[0, num_variations)``, or a non-bool ``randomize``.
            BackendError: the layout does not compile (a task bug).
        """
        from hammr.sim.tasks import get_task

        task = name if isinstance(name, Task) else get_task(name)
        if seed is not None and (not is_int(seed) or int(seed) < 0):
            raise InvalidInputError(f"seed must be None or a non-negative integer, got {seed!r}.")
        n = task.num_variations
        if variation is not None and (not is_int(variation) or not 0 <= int(variation) < n):
            raise InvalidInputError(
                f"variation must be None or an integer from 0 to {n - 1} for {task.name}, "
                f"got {variation!r}."
            )
        if randomize is not None and not isinstance(randomize, bool):
            raise InvalidInputError(f"randomize must be None, True or False, got {randomize!r}.")
        randomized = self.randomize if randomize is None else randomize
        drawn_seed = int(seed) if seed is not None else secrets.randbits(63)
        rng = np.random.default_rng(drawn_seed)
        self._noise_rng = np.random.default_rng([drawn_seed, 1])
        # Draw the variation even when it is given, so that (seed, variation) lays out the
        # same scene whether the variation was drawn or named.
        drawn_variation = int(rng.integers(n))
        var = int(variation) if variation is not None else drawn_variation
        randomizer = Randomizer(np.random.default_rng([drawn_seed, 2])) if randomized else None
        laid = lay_out(
            task,
            var,
            rng,
            randomizer,
            image_size=(self.width, self.height),
            settings=self.settings,
            ik=self._ik,
        )
        model, data, layout, look = laid.model, laid.data, laid.layout, laid.look

        self.stop_recording()
        previous = self._episode.rig if self._episode is not None else None
        rig = CameraRig(model, self.width, self.height) if self.render else None
        if previous is not None and (rig is None or not rig.adopt(previous)):
            previous.close()  # the renderer is reused across episodes where it can be
        self._episode = Episode(
            task,
            layout,
            var,
            drawn_seed,
            model,
            data,
            laid.controller,
            SimWorld(model, data),
            rig,
            randomized,
            look,
        )
        return TaskInfo(
            name=task.name,
            variation=var,
            num_variations=n,
            parameters=dict(task.parameters(var)),
            descriptions=tuple(task.descriptions(var)),
            seed=None if seed is None else int(seed),
            objects=tuple(task.objects(var)),
        )

    def cameras(self) -> tuple[str, ...]:
        """Names of the cameras: ``("front", "overhead", "wrist")``."""
        return scene.CAMERA_NAMES

    def get_camera_observation(self, camera: str = "front") -> Observation:
        """RGB, depth (m), base-frame point cloud, intrinsics and pose of one camera, and the
        robot mask (unless the backend was created with ``robot_mask=False``)."""
        if not isinstance(camera, str) or camera not in scene.CAMERA_NAMES:
            raise InvalidInputError(
                f"Unknown camera {camera!r}; the cameras are {', '.join(scene.CAMERA_NAMES)}."
            )
        episode = self._require_episode("get_camera_observation")
        if episode.rig is None:
            raise BackendError(
                "This backend was created with render=False; create MujocoBackend(render=True) "
                "to get camera observations."
            )
        observation = episode.rig.observe(camera, episode.data, mask=self.robot_mask)
        # The constructor's depth noise and a randomised episode's add as independent terms.
        depth_noise = math.hypot(self.depth_noise, episode.look.depth_noise)
        if depth_noise > 0.0:
            observation = with_depth_noise(observation, depth_noise, self._noise_rng)
        if episode.look.rgb_noise > 0.0:
            observation = with_rgb_noise(observation, episode.look.rgb_noise, self._noise_rng)
        return observation

    def move_to_position(
        self,
        position: NDArray[np.float64] | tuple[float, float, float] | list[float],
        *,
        yaw: float | None = None,
        speed: float | None = None,
        approach: tuple[float, float, float] | None = None,
    ) -> MoveResult:
        """Move the TCP in a straight line to ``position`` (base frame, m).

        ``yaw`` (rad) is the finger-opening axis's rotation about base +z; the symmetric
        gripper treats ``yaw`` and ``yaw + pi`` alike and takes the one nearer the current
        yaw. ``None`` keeps the current yaw. ``speed`` is the peak tool speed in m/s.
        ``approach`` is the tool's approach direction (unit vector, base frame; ``None``
        straight down), tilted at most ``capabilities.max_tilt``; the finger-opening axis is
        then the yaw's horizontal direction made perpendicular to it. A tilted move is checked
        first by the arm's IK from the current posture, as :meth:`reachable` answers, and
        refused when out of reach; so is a downward move outside :attr:`workspace` (where the
        arm reaches straight down without a check). Where that line falls short by less than
        ``SELF_MOTION_TRIGGER`` (near the base, a joint at its limit), the lines from postures
        along the arm's self-motion are checked too (:meth:`ArmIK.plan`); when one reaches,
        the arm first swivels its elbow there with the tool held still
        (:meth:`ArmController.reconfigure`; ``steps`` and ``sim_time`` include it), then moves
        along the line. Where no swivel does, the line from the current posture with the
        joints allowed ``settings.close_margin`` (0.005 rad) of their ranges, rather than
        ``joint_margin`` (0.02 rad), is the last resort. A downward move inside the workspace
        is never refused; within ``NEAR_INNER`` of its inner sphere it takes the same search
        and goes its way (the plain line where the search finds none). This is what
        :meth:`reachable` answers, so every move it says yes to goes, the way its ``assist``
        says. A move stopped by contact ends early with ``blocked=True``.

        Raises:
            InvalidInputError: malformed, NaN or infinite position, yaw, speed or approach;
                an approach tilted beyond ``capabilities.max_tilt``.
            WorkspaceError: a pose the arm cannot reach: outside :attr:`workspace` and the
                tilted reach, or refused by the IK check (the message says why). Nothing
                moves.
            BackendError: no task loaded.
        """
        direction = check_approach(approach)
        target, yaw_value, speed_value = self._validate_target(
            position, yaw, speed, check_bounds=False
        )
        episode = self._require_episode("move_to_position")
        tilted = float(direction[2]) > -1.0 + 1e-12
        problems = self.workspace.violations(target)
        if not tilted and problems and TILTED_REACH.violation(target) is not None:
            raise WorkspaceError(
                f"Target {np.round(target, 4).tolist()} m is outside the reachable workspace: "
                f"{'; '.join(problems)}. The workspace is {self.workspace.describe()}."
            )
        plan: ProbeResult | None = None
        if tilted or problems:
            answer, plan = self._reach.probe(
                self._episode, target, yaw_value, direction, swivel=True
            )
            if not answer.reachable:
                bounds = f" ({'; '.join(problems)})" if problems else ""
                raise WorkspaceError(
                    f"Target {np.round(target, 4).tolist()} m with approach "
                    f"{np.round(direction, 3).tolist()} is out of reach{bounds}: "
                    f"{answer.reason}. The top-down workspace is {self.workspace.describe()}."
                )
        elif self._reach.searched(
            target, direction, self.workspace
        ):  # straight down, near the inner bound
            found = self._reach.probe(self._episode, target, yaw_value, direction, swivel=True)[1]
            plan = found if found is not None and found.reachable else None
        controller = episode.controller
        current = tool_yaw(controller.tcp_rotation())
        if yaw_value is None:
            goal_yaw = current
        else:
            goal_yaw = nearest_yaw(yaw_value, current, float(controller.arm_command[6]))
        outcome = controller.move_linear(
            target + scene.ROBOT_BASE_POS,
            goal_yaw,
            speed_value,
            direction,
            self_motion=None if plan is None else plan.self_motion,
            close_limits=plan is not None and plan.close_limits,
        )
        return MoveResult(
            success=outcome.reached,
            position=outcome.position - scene.ROBOT_BASE_POS,
            error=outcome.error,
            steps=outcome.steps,
            sim_time=outcome.sim_time,
            reason=outcome.reason,
            blocked=outcome.blocked,
            stopped=outcome.reason == "stopped",
        )

    def control_gripper(self, action: str) -> GripperResult:
        """Open or close the gripper and run physics until the fingers stop.

        ``action`` must be exactly ``"open"`` or ``"close"``. The returned opening and holding
        are measured: the pad distance, and whether the fingers stopped short of closed while
        the actuator still pushes (:meth:`SimWorld.fingers_holding`; no contacts are read).
        """
        if not isinstance(action, str) or action not in GRIPPER_ACTIONS:
            raise InvalidInputError(
                f"Gripper action must be exactly 'open' or 'close', got {action!r}."
            )
        episode = self._require_episode("control_gripper")
        target = robot.GRIPPER_OPEN if action == "open" else robot.GRIPPER_CLOSED
        start = episode.data.time
        steps = episode.controller.actuate_gripper(target)
        return GripperResult(
            action="open" if action == "open" else "close",
            opening=episode.world.pad_opening(),
            holding=episode.world.fingers_holding(),
            steps=steps,
            sim_time=float(episode.data.time - start),
        )

    def get_state(self) -> RobotState:
        """Measured tool pose (base frame), joints, pad opening and grasp."""
        episode = self._require_episode("get_state")
        controller = episode.controller
        rotation = controller.tcp_rotation()
        return RobotState(
            tool_position=controller.tcp_position() - scene.ROBOT_BASE_POS,
            tool_rotation=site_to_tool(rotation),
            tool_yaw=tool_yaw(rotation),
            joint_positions=controller.arm_q,
            gripper_opening=episode.world.pad_opening(),
            holding=episode.world.fingers_holding(),
            time=float(episode.data.time),
        )

    def wait(self, seconds: float) -> int:
        """Step physics for ``seconds`` (simulated, 0 to ``MAX_WAIT``) with the arm holding
        still; returns the physics steps taken."""
        value = real(seconds)
        if value is None or not 0 <= value <= MAX_WAIT:
            raise InvalidInputError(
                f"seconds must be a number from 0 to {MAX_WAIT}, got {seconds!r}."
            )
        episode = self._require_episode("wait")
        return episode.controller.hold(value)

    def close(self) -> None:
        """Release rendering resources."""
        self.stop_recording()
        if self._episode is not None and self._episode.rig is not None:
            self._episode.rig.close()
