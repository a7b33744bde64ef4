"""``MujocoBackend``: the simulated Panda as a :class:`hammr.backend.RobotBackend`.

Everything the protocol returns is in the robot base frame (x forward, y left, z up, metres;
radians). The base stands at ``hammr.sim.scene.ROBOT_BASE_POS`` in the world with the world's
axes, so ``p_base = p_world - ROBOT_BASE_POS``.

Ground truth lives outside the protocol: :meth:`MujocoBackend.ground_truth`,
:meth:`MujocoBackend.task_success` (:attr:`MujocoBackend.scorer`) and :attr:`MujocoBackend.world`
are the evaluation interface, for oracles and scoring only.
"""

from __future__ import annotations

import math
import secrets
from collections.abc import Mapping
from dataclasses import dataclass, replace
from numbers import Integral, Real

import mujoco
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
    Scorer,
    TaskInfo,
)
from hammr.errors import BackendError, InvalidInputError, WorkspaceError
from hammr.sim import robot, scene
from hammr.sim.cameras import CameraRig, depth_to_points
from hammr.sim.controller import (
    ArmController,
    ControllerSettings,
    ProbeResult,
    _ArmIK,
    nearest_yaw,
    site_to_tool,
    tool_rotation,
    tool_yaw,
)
from hammr.sim.randomize import Randomizer
from hammr.sim.tasks.base import Layout, Task
from hammr.sim.tasks.reach import LAYOUT_DRAWS
from hammr.sim.visibility import seen
from hammr.sim.workspace import DEFAULT_WORKSPACE, MAX_TILT, TILTED_REACH, Workspace
from hammr.sim.world import SimWorld

__all__ = ["GroundTruth", "MujocoBackend", "ObjectTruth"]

DEFAULT_SPEED = 0.3
"""Default peak tool speed of a move, m/s."""
MAX_SPEED = 1.0
"""Highest tool speed a move accepts, m/s."""
MAX_WAIT = 60.0
"""Longest single :meth:`MujocoBackend.wait`, simulated seconds."""
SETTLE_TIME = 0.3
"""Simulated seconds objects are left to settle after a task is loaded."""
NEAR_INNER = 0.05
"""How far beyond the top-down workspace's inner sphere (m) a downward move, though inside the
workspace, runs the reach search of a tilted one (it is never refused there)."""


_VIEW_REDRAWS = 50
"""Layouts drawn at most until the task's ``in_view`` objects are seen (the last is kept)."""


@dataclass(frozen=True, eq=False)
class ObjectTruth:
    """Ground truth of one layout object (robot base frame).

    Attributes:
        body: MJCF body name.
        kind: object kind (``"cube"``, ``"sphere"``, ...).
        color: RLBench colour name or ``None``.
        size: actual full extents of the bounding box in the body frame, m (randomised
            values in a randomised world).
        position: ``(3,)`` body origin, base frame, m.
        rotation: ``(3, 3)`` body orientation in the base frame.
        yaw: rotation of the body's x axis about base +z, rad.
        rgb: actual linear RGB of its main geom (a shade of ``color`` when randomised), or
            ``None`` when the task does not record it.
    """

    body: str
    kind: str
    color: str | None
    size: tuple[float, float, float]
    position: NDArray[np.float64]
    rotation: NDArray[np.float64]
    yaw: float
    rgb: tuple[float, float, float] | None = None


@dataclass(frozen=True, eq=False)
class GroundTruth:
    """The simulator's evaluation view of an episode; never handed to agents.

    Attributes:
        task: canonical task name.
        variation: variation index.
        seed: the seed the episode was laid out from (drawn when none was given).
        objects: layout role -> ground truth of that object.
        info: the layout's task internals (world frame, as the task wrote them).
        success: whether the task's success condition holds now.
        layout_draws: how many layouts were drawn before this one was kept (1: the first
            RLBench-style draw was workable; see ``hammr.sim.tasks.reach``).
        randomized: whether the episode was laid out in the randomised world.
        look: the actual lights, surface colours, camera poses and sensor noise of the
            episode (:class:`hammr.sim.scene.SceneLook`; the nominal one when not randomised).
    """

    task: str
    variation: int
    seed: int
    objects: Mapping[str, ObjectTruth]
    info: Mapping[str, object]
    success: bool
    layout_draws: int = 1
    randomized: bool = False
    look: scene.SceneLook = scene.NOMINAL_LOOK


@dataclass
class _Episode:
    task: Task
    layout: Layout
    variation: int
    seed: int
    model: mujoco.MjModel
    data: mujoco.MjData
    controller: ArmController
    world: SimWorld
    rig: CameraRig | None
    randomized: bool = False
    look: scene.SceneLook = scene.NOMINAL_LOOK


def _is_int(value: object) -> bool:
    return isinstance(value, Integral) and not isinstance(value, bool)


def _real(value: object) -> float | None:
    """``value`` as a float when it is a real number (not a bool), else ``None``."""
    if isinstance(value, Real) and not isinstance(value, bool):
        return float(value)
    return None


class _Recorder:
    """Renders one camera at a fixed frame rate of simulated time."""

    def __init__(self, episode: _Episode, camera: str, fps: float) -> None:
        assert episode.rig is not None
        self.rig = episode.rig
        self.data = episode.data
        self.camera = camera
        self.period = 1.0 / fps
        self.next_time = float(episode.data.time)
        self.frames: list[NDArray[np.uint8]] = []

    def __call__(self) -> None:
        if self.data.time + 1e-9 >= self.next_time:
            self.frames.append(self.rig.picture(self.camera, self.data))
            self.next_time += self.period


MAX_DEPTH_NOISE = 0.05
"""The largest depth noise a backend takes: a standard deviation of 5 % of the range."""


class _SimScorer:
    """The simulator's success check as a :class:`~hammr.backend.Scorer`."""

    def __init__(self, backend: MujocoBackend) -> None:
        self._backend = backend

    def task_success(self) -> bool:
        """Whether the loaded task's success condition holds now."""
        return self._backend.task_success()


class MujocoBackend:
    """A simulated Franka-Panda-like arm on a table, in MuJoCo, driven by mink IK.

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
            if not _is_int(value) or not 16 <= int(value) <= 4096:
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
        self._check_speed(speed)
        noise = _real(depth_noise)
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
        self._ik = _ArmIK(self.settings)
        self._probe_ik = _ArmIK(self.settings)
        self._episode: _Episode | None = None
        self._recorder: _Recorder | None = None

    # --- helpers ------------------------------------------------------------------------
    @staticmethod
    def _check_speed(speed: object) -> float:
        value = _real(speed)
        if value is None or not 0 < value <= MAX_SPEED:  # NaN fails the comparison too
            raise InvalidInputError(
                f"speed must be a number of m/s in (0, {MAX_SPEED}], got {speed!r}."
            )
        return value

    def _require_episode(self, call: str) -> _Episode:
        if self._episode is None:
            raise BackendError(f"{call} needs a task: call load_task(name) first.")
        return self._episode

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
        is the search the move runs (:meth:`_ArmIK.plan`; see :meth:`move_to_position` for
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
        direction = self._validate_approach(approach)
        searched = self._searched(target, direction)
        return self._probe(target, yaw_value, direction, swivel=searched)[0]

    def _searched(self, target: NDArray[np.float64], direction: NDArray[np.float64]) -> bool:
        """Whether a move to ``target`` (base frame, m) along ``direction`` runs the search of
        :meth:`_ArmIK.plan`: tilted, outside the top-down workspace, or within
        ``NEAR_INNER`` of its inner sphere (where the arm folds)."""
        if float(direction[2]) > -1.0 + 1e-12 or self.workspace.violations(target):
            return True
        ws = self.workspace
        return float(np.linalg.norm(target - ws.inner_centre)) < ws.inner_radius + NEAR_INNER

    def _probe(
        self,
        target: NDArray[np.float64],
        yaw: float | None,
        approach: NDArray[np.float64],
        *,
        swivel: bool = False,
    ) -> tuple[Reachability, ProbeResult | None]:
        """IK probe of a straight move to ``target`` (base frame) from the current posture,
        and with ``swivel`` the searches of :meth:`_ArmIK.plan` too where that line falls just
        short: the answer, and the probe's result (``None`` outside the tilted reach)."""
        outside = TILTED_REACH.violation(target)
        if outside is not None:
            return Reachability(False, f"outside the arm's reach at any tilt: {outside}"), None
        result = self._plan(target, yaw, approach, swivel)
        return Reachability(result.reachable, result.reason(), result.assist()), result

    def _plan(
        self,
        target: NDArray[np.float64],
        yaw: float | None,
        approach: NDArray[np.float64],
        swivel: bool,
    ) -> ProbeResult:
        """:meth:`_ArmIK.probe` (``swivel`` false) or :meth:`_ArmIK.plan` (true) of a straight
        move to ``target`` (base frame, inside ``TILTED_REACH``) from the current posture."""
        episode = self._episode
        if episode is not None:
            start_q = episode.controller.ik.arm_q
            finger_q = episode.controller.finger_q
            current = tool_yaw(episode.controller.tcp_rotation())
            joint7 = float(episode.controller.arm_command[6])
        else:
            start_q = robot.HOME_ARM_QPOS
            finger_q = np.full(2, robot.GRIPPER_OPEN)
            current, joint7 = 0.0, float(robot.HOME_ARM_QPOS[6])
        goal_yaw = current if yaw is None else nearest_yaw(yaw, current, joint7)
        try:
            rotation = tool_rotation(goal_yaw, approach)
        except ValueError as exc:
            raise InvalidInputError(f"approach and yaw do not define a tool pose: {exc}.") from exc
        search = self._probe_ik.plan if swivel else self._probe_ik.probe
        return search(start_q, finger_q, target + scene.ROBOT_BASE_POS, rotation)

    def _validate_approach(self, approach: object) -> NDArray[np.float64]:
        """``approach`` as a unit base-frame vector within ``MAX_TILT`` of straight down."""
        if approach is None:
            return np.array([0.0, 0.0, -1.0])
        try:
            raw = np.asarray(approach, dtype=float)
        except (TypeError, ValueError):
            raw = np.asarray(None)
        if raw.shape != (3,) or not np.all(np.isfinite(raw.astype(float, copy=False))):
            raise InvalidInputError(
                f"approach must be None or three finite numbers (a unit vector in the base "
                f"frame), got {approach!r}."
            )
        norm = float(np.linalg.norm(raw))
        if abs(norm - 1.0) > 1e-3:
            raise InvalidInputError(
                f"approach must be a unit vector (length 1), got length {norm:.4f}."
            )
        direction = raw / norm
        tilt = math.acos(max(-1.0, min(1.0, -float(direction[2]))))
        if tilt > MAX_TILT + 1e-9:
            raise InvalidInputError(
                f"approach is tilted {math.degrees(tilt):.1f} deg from straight down; this arm "
                f"takes at most {math.degrees(MAX_TILT):.0f} deg (capabilities.max_tilt)."
            )
        if tilt < 1e-9:
            direction = np.array([0.0, 0.0, -1.0])
        return direction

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
        if seed is not None and (not _is_int(seed) or int(seed) < 0):
            raise InvalidInputError(f"seed must be None or a non-negative integer, got {seed!r}.")
        n = task.num_variations
        if variation is not None and (not _is_int(variation) or not 0 <= int(variation) < n):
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
        draws = 0
        for _ in range(_VIEW_REDRAWS):
            layout = task.sample(rng, var, randomizer) if randomizer else task.sample(rng, var)
            draws += int(layout.info.get(LAYOUT_DRAWS, 1))  # type: ignore[call-overload]
            look = randomizer.scene_look() if randomizer else scene.NOMINAL_LOOK
            try:
                model = scene.build_model(layout, offscreen=(self.width, self.height), look=look)
            except ValueError as exc:
                raise BackendError(f"The layout of {task.name} does not compile: {exc}") from exc
            data = mujoco.MjData(model)
            controller = ArmController(model, data, self.settings, ik=self._ik)
            for joint, value in layout.initial_joints.items():
                data.qpos[model.joint(joint).qposadr[0]] = value
            controller.set_posture(robot.HOME_ARM_QPOS, robot.GRIPPER_OPEN)
            controller.hold(SETTLE_TIME)
            if self._in_view(task, layout, model, data):
                break
        if draws > 1:
            layout = replace(layout, info={**layout.info, LAYOUT_DRAWS: draws})

        self.stop_recording()
        previous = self._episode.rig if self._episode is not None else None
        rig = CameraRig(model, self.width, self.height) if self.render else None
        if previous is not None and (rig is None or not rig.adopt(previous)):
            previous.close()  # the renderer is reused across episodes where it can be
        self._episode = _Episode(
            task,
            layout,
            var,
            drawn_seed,
            model,
            data,
            controller,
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

    def _in_view(
        self, task: Task, layout: Layout, model: mujoco.MjModel, data: mujoco.MjData
    ) -> bool:
        """Whether some camera sees each of the task's ``in_view`` objects (on a copy of
        ``data``: the episode's own state is left as it is)."""
        if not task.in_view:
            return True
        probe = mujoco.MjData(model)
        probe.qpos[:] = data.qpos
        mujoco.mj_kinematics(model, probe)
        mujoco.mj_camlight(model, probe)
        aspect = self.width / self.height
        return all(
            seen(model, probe, layout.objects[role].body, scene.CAMERA_NAMES, aspect)
            for role in task.in_view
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
            observation = self._with_depth_noise(observation, depth_noise)
        if episode.look.rgb_noise > 0.0:
            observation = self._with_rgb_noise(observation, episode.look.rgb_noise)
        return observation

    def _with_depth_noise(self, obs: Observation, relative: float) -> Observation:
        """``obs`` with relative Gaussian depth noise and the points recomputed from it."""
        depth = obs.depth.copy()
        valid = depth > 0.0
        noise = self._noise_rng.standard_normal(int(valid.sum())) * relative
        depth[valid] *= (1.0 + noise).astype(np.float32)
        points = depth_to_points(depth, obs.intrinsics, obs.T_base_camera)
        return replace(obs, depth=depth, points=points)

    def _with_rgb_noise(self, obs: Observation, sigma: float) -> Observation:
        """``obs`` with Gaussian RGB noise of ``sigma`` 8-bit levels (clipped to 0-255)."""
        noise = self._noise_rng.standard_normal(obs.rgb.shape) * sigma
        rgb = np.clip(obs.rgb.astype(np.float64) + noise, 0.0, 255.0).round().astype(np.uint8)
        return replace(obs, rgb=rgb)

    def _validate_target(
        self, position: object, yaw: object, speed: object, *, check_bounds: bool = True
    ) -> tuple[NDArray[np.float64], float | None, float]:
        try:
            raw = np.asarray(position)
        except (TypeError, ValueError):
            raw = np.asarray(None)
        if raw.shape != (3,) or raw.dtype.kind not in "iuf":
            raise InvalidInputError(
                f"position must be three numbers (x, y, z) in metres in the base frame, "
                f"got {position!r}."
            )
        target = raw.astype(float)
        if not np.all(np.isfinite(target)):
            raise InvalidInputError(
                f"position must be finite (no NaN or infinity), got {target.tolist()}."
            )
        yaw_value = _real(yaw)
        if yaw is not None and (yaw_value is None or not math.isfinite(yaw_value)):
            raise InvalidInputError(f"yaw must be None or a finite angle in radians, got {yaw!r}.")
        speed_value = self._check_speed(self.default_speed if speed is None else speed)
        problems = self.workspace.violations(target) if check_bounds else []
        if problems:
            raise WorkspaceError(
                f"Target {np.round(target, 4).tolist()} m is outside the reachable workspace: "
                f"{'; '.join(problems)}. The workspace is {self.workspace.describe()}."
            )
        return target, yaw_value, speed_value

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
        along the arm's self-motion are checked too (:meth:`_ArmIK.plan`); when one reaches,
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
        direction = self._validate_approach(approach)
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
            answer, plan = self._probe(target, yaw_value, direction, swivel=True)
            if not answer.reachable:
                bounds = f" ({'; '.join(problems)})" if problems else ""
                raise WorkspaceError(
                    f"Target {np.round(target, 4).tolist()} m with approach "
                    f"{np.round(direction, 3).tolist()} is out of reach{bounds}: "
                    f"{answer.reason}. The top-down workspace is {self.workspace.describe()}."
                )
        elif self._searched(target, direction):  # straight down, near the inner bound
            found = self._probe(target, yaw_value, direction, swivel=True)[1]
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

    @staticmethod
    def _success(episode: _Episode) -> bool:
        return bool(episode.task.success(episode.world, episode.layout))

    # --- evaluation interface (not part of RobotBackend) --------------------------------
    def task_success(self) -> bool:
        """Whether the loaded task's success condition holds now (ground truth; the
        :class:`~hammr.backend.Scorer` of this simulator, for evaluation only)."""
        return self._success(self._require_episode("task_success"))

    @property
    def scorer(self) -> Scorer:
        """This simulator's :class:`~hammr.backend.Scorer` (for the evaluation, never for
        agents): it judges the episode loaded at the time it is asked."""
        return _SimScorer(self)

    @property
    def loaded_task(self) -> Task:
        """The task of the current episode (its layout, success check and oracle). For
        evaluation only."""
        return self._require_episode("loaded_task").task

    @property
    def world(self) -> SimWorld:
        """The simulated world (world frame, ground truth). For evaluation only."""
        return self._require_episode("world").world

    @property
    def controller(self) -> ArmController:
        """The arm controller of the current episode (world frame). For evaluation only."""
        return self._require_episode("controller").controller

    @property
    def camera_rig(self) -> CameraRig:
        """The current episode's camera renderer (raises BackendError when rendering is off)."""
        rig = self._require_episode("camera_rig").rig
        if rig is None:
            raise BackendError("This backend renders nothing: create MujocoBackend(render=True).")
        return rig

    @property
    def model(self) -> mujoco.MjModel:
        """The current episode's MuJoCo model."""
        return self._require_episode("model").model

    @property
    def data(self) -> mujoco.MjData:
        """The current episode's MuJoCo data."""
        return self._require_episode("data").data

    def ground_truth(self) -> GroundTruth:
        """Task name, variation, seed, object poses (base frame), layout info and success."""
        episode = self._require_episode("ground_truth")
        objects = {}
        for role, obj in episode.layout.objects.items():
            rotation = episode.world.body_rotation(obj.body)
            objects[role] = ObjectTruth(
                body=obj.body,
                kind=obj.kind,
                color=obj.color,
                size=obj.size,
                position=episode.world.body_position(obj.body) - scene.ROBOT_BASE_POS,
                rotation=rotation,
                yaw=float(math.atan2(rotation[1, 0], rotation[0, 0])),
                rgb=obj.rgb,
            )
        return GroundTruth(
            task=episode.task.name,
            variation=episode.variation,
            seed=episode.seed,
            objects=objects,
            info=dict(episode.layout.info),
            success=self._success(episode),
            layout_draws=int(episode.layout.info.get(LAYOUT_DRAWS, 1)),  # type: ignore[call-overload]
            randomized=episode.randomized,
            look=episode.look,
        )

    def wait(self, seconds: float) -> int:
        """Step physics for ``seconds`` (simulated, 0 to ``MAX_WAIT``) with the arm holding
        still; returns the physics steps taken."""
        value = _real(seconds)
        if value is None or not 0 <= value <= MAX_WAIT:
            raise InvalidInputError(
                f"seconds must be a number from 0 to {MAX_WAIT}, got {seconds!r}."
            )
        episode = self._require_episode("wait")
        return episode.controller.hold(value)

    def start_recording(self, camera: str = "front", fps: float = 25.0) -> None:
        """Render ``camera`` every ``1/fps`` simulated seconds during moves, grips and waits.

        Frames are ``(H, W, 3)`` uint8; collect them with :meth:`stop_recording`.
        """
        if not isinstance(camera, str) or camera not in scene.CAMERA_NAMES:
            raise InvalidInputError(
                f"Unknown camera {camera!r}; the cameras are {', '.join(scene.CAMERA_NAMES)}."
            )
        rate = _real(fps)
        if rate is None or not 1 <= rate <= 100:
            raise InvalidInputError(f"fps must be a number from 1 to 100, got {fps!r}.")
        episode = self._require_episode("start_recording")
        if episode.rig is None:
            raise BackendError("Recording needs rendering: create MujocoBackend(render=True).")
        self.stop_recording()
        self._recorder = _Recorder(episode, camera, rate)
        episode.controller.tick_callbacks.append(self._recorder)

    def stop_recording(self) -> list[NDArray[np.uint8]]:
        """Stop recording; the frames recorded since :meth:`start_recording` (empty if none)."""
        recorder, self._recorder = self._recorder, None
        if recorder is None:
            return []
        if self._episode is not None and recorder in self._episode.controller.tick_callbacks:
            self._episode.controller.tick_callbacks.remove(recorder)
        return recorder.frames

    def close(self) -> None:
        """Release rendering resources."""
        self.stop_recording()
        if self._episode is not None and self._episode.rig is not None:
            self._episode.rig.close()
