"""A hammr RobotBackend (protocol version 2) over robosuite's Lift and Stack tasks.

Written as a third party would write it, from docs/backends.md and robosuite's own API, and kept
outside the hammr package (hammr never imports it; robosuite is not a hammr dependency). It is a
measurement of how hammr carries over to a simulator it was never tuned on: robosuite's Panda,
renderer, lighting, textured cubes and cameras.

What it maps (everything is read from robosuite's model, none of it from hammr's simulator):

* task names: hammr's ``pick_and_lift`` runs robosuite's ``Lift`` (one red cube, 4.0-4.4 cm);
  hammr's ``place_on`` runs robosuite's ``Stack`` (a 4 cm red cube onto a 5 cm green cube).
  robosuite has no reach, button or bin task that maps onto hammr's other tasks. hammr's
  pick-and-lift carries the block to a lift target; robosuite's Lift has none, so this backend
  adds one marker (a non-colliding visual sphere, 6 cm, 0.15-0.25 m above the table near the
  cube) to robosuite's scene. It changes nothing of robosuite's task: success is still robosuite's
  own ``_check_success`` (the cube's centre more than 4 cm above the table top).
* frames: the base frame is robosuite's ``robot0_base`` body (x forward, y left, z up); every
  position, pose and point cloud is given in it.
* cameras: robosuite's own (``agentview``, ``frontview``, ``birdview``, ``sideview``,
  ``robot0_robotview``, ``robot0_eye_in_hand``) at robosuite's default 256 x 256. ``K`` is built
  from MuJoCo's vertical field of view with **pixel centres at integer coordinates**: the
  principal point is ``((W - 1) / 2, (H - 1) / 2)``. (robosuite's own helper
  ``get_camera_intrinsic_matrix`` puts it at ``(W / 2, H / 2)``, half a pixel off in that
  convention; its points would then have to be made with that K.) Images are flipped from
  OpenGL's bottom-up rows; depth is converted from the normalised buffer to metres along the
  optical axis (robosuite's ``get_real_depth_map`` formula); nothing-hit pixels are 0.
* ``robot_mask``: a segmentation render, True on geoms of the arm, the gripper and the mount.
* gripper geometry: from the Panda gripper's collision geoms (pads, fingers, hand) with the
  finger joints at their limits, in the tool frame (robosuite's ``grip_site``, whose x axis is
  the finger-opening axis and z axis the approach direction, as hammr's tool frame).
* moves: robosuite's operational-space controller (``OSC_POSE``, absolute goals in the base
  frame) fed a min-jerk straight line at 20 Hz, then held at the goal (with a small integral
  correction of the controller's steady-state offset) until the tool is within the declared
  tolerance. ``reachable`` solves the arm's inverse kinematics (damped least squares on a copy
  of MuJoCo's data, joint limits enforced) from the current posture and refuses tool centre
  points that would put the fingertips into the table.
* holding: from the finger joints alone (commanded closed, the pads stopped at least 2 mm apart,
  the finger actuators still pushing with at least 1 N); contacts are never read for it.
* scoring: :class:`RobosuiteScorer` wraps the environment's own ``_check_success``; it is held by
  the evaluation and never reaches hammr's agents.
"""

from __future__ import annotations

import math
import threading
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import mujoco
import numpy as np
import robosuite
from robosuite.controllers import load_composite_controller_config
from robosuite.environments.manipulation.lift import Lift
from robosuite.environments.manipulation.stack import Stack
from robosuite.models.objects import BallObject
from robosuite.utils.binding_utils import MjRenderContextOffscreen

from hammr.backend import (
    Capabilities,
    GripperGeometry,
    GripperResult,
    MoveResult,
    ObjectDescription,
    Observation,
    Reachability,
    RobotState,
    TaskInfo,
)
from hammr.errors import BackendError, InvalidInputError, WorkspaceError

__all__ = ["CAMERAS", "TASKS", "RobosuiteBackend", "RobosuiteScorer"]

TASKS: dict[str, str] = {"pick_and_lift": "Lift", "place_on": "Stack"}
"""hammr task name -> the robosuite environment it runs."""

CAMERAS: tuple[str, ...] = (
    "agentview",
    "frontview",
    "birdview",
    "sideview",
    "robot0_robotview",
    "robot0_eye_in_hand",
)
"""robosuite's own camera names for a single Panda."""

CONTROL_FREQ = 20
"""Controller rate, Hz (robosuite's default)."""
MAX_TURN_RATE = 0.6
"""Peak wrist turning rate of a move, rad/s (the rotation is spread over the move)."""
SETTLE_TIME = 4.0
"""Longest hold at the goal after the line has been run, s, before the move is judged."""
ZONE_DIAMETER = 0.06
"""The lift-target marker's diameter, m (this backend's choice; robosuite's Lift has none)."""
ROBOT_PREFIXES = ("robot0_", "gripper0_", "fixed_mount0_", "mount0_")
"""Body-name prefixes of the robot (arm, gripper, mount) in robosuite's single-arm scenes."""
HOLD_MIN_OPENING = 0.002
"""Pads closer than this (m) count as closed on nothing."""
HOLD_MIN_FORCE = 1.0
"""Finger actuator force (N) that counts as still pushing."""


class LiftWithTarget(Lift):
    """robosuite's Lift with a visual lift-target sphere placed near the cube at each reset.

    The marker does not collide and does not change the task: success is Lift's own check.
    """

    zone_alpha: float = 1.0

    def _load_model(self) -> None:
        super()._load_model()
        self.lift_target = BallObject(
            name="lift_target",
            size=[ZONE_DIAMETER / 2.0],
            rgba=[0.95, 0.95, 0.95, self.zone_alpha],
            obj_type="visual",
            joints=None,
        )
        self.model.merge_objects([self.lift_target])

    def _reset_internal(self) -> None:
        super()._reset_internal()
        cube = self.sim.data.get_joint_qpos(self.cube.joints[0])[:3]
        angle = self.rng.uniform(-math.pi, math.pi)
        reach = self.rng.uniform(0.05, 0.12)
        top = float(self.model.mujoco_arena.table_offset[2])
        centre = np.array(
            [
                cube[0] + reach * math.cos(angle),
                cube[1] + reach * math.sin(angle),
                top + self.rng.uniform(0.15, 0.25),
            ]
        )
        body = self.sim.model.body_name2id(self.lift_target.root_body)
        self.sim.model.body_pos[body] = centre
        for site in self.lift_target.sites:  # BallObject's default site: a red dot, hidden
            self.sim.model.site_rgba[self.sim.model.site_name2id(site)][3] = 0.0
        self.sim.forward()


@dataclass
class RobosuiteScorer:
    """The evaluation's judge: robosuite's own success check of the loaded task."""

    backend: RobosuiteBackend

    def task_success(self) -> bool:
        """Whether ``env._check_success()`` holds now (moves nothing)."""
        env = self.backend._env
        if env is None:
            return False
        return bool(env._check_success())


class RobosuiteBackend:
    """hammr's RobotBackend protocol (version 2) over a robosuite single-Panda environment.

    Args:
        cameras: camera names to offer (robosuite's names); ``None``: all of :data:`CAMERAS`.
        size: ``(width, height)`` of every camera image, pixels.
        robot_mask: render a segmentation mask of the robot into each observation.
        zone_alpha: opacity of the lift-target marker (1.0 opaque; < 1 translucent).
    """

    def __init__(
        self,
        cameras: Sequence[str] | None = None,
        *,
        size: tuple[int, int] = (256, 256),
        robot_mask: bool = True,
        zone_alpha: float = 1.0,
    ) -> None:
        self._cameras = tuple(cameras) if cameras is not None else CAMERAS
        unknown = [c for c in self._cameras if c not in CAMERAS]
        if unknown:
            raise InvalidInputError(f"unknown robosuite cameras {unknown}; choose from {CAMERAS}")
        self._size = (int(size[0]), int(size[1]))
        self._robot_mask = bool(robot_mask)
        self._zone_alpha = float(zone_alpha)
        self._envs: dict[str, Any] = {}
        self._env: Any = None
        self._task: str | None = None
        self._stop = threading.Event()
        self._grip = -1.0  # robosuite's gripper command: -1 open, +1 closed
        self._goal_pos: np.ndarray | None = None
        self._goal_rot: np.ndarray | None = None
        self._time = 0.0
        self._gripper_geometry: GripperGeometry | None = None
        self._pad_depth = 0.0
        self.scorer = RobosuiteScorer(self)

    # ---------------------------------------------------------------- what the robot is
    @property
    def protocol_version(self) -> int:
        return 2

    @property
    def gripper(self) -> GripperGeometry:
        if self._gripper_geometry is None:
            env = self._env if self._env is not None else self._environment("pick_and_lift")
            self._gripper_geometry, self._pad_depth = self._measure_gripper(env)
        return self._gripper_geometry

    @property
    def capabilities(self) -> Capabilities:
        return Capabilities(
            approach="down",
            max_tilt=0.0,
            yaw_range=(-math.pi, math.pi),
            default_speed=0.2,
            max_speed=0.5,
            position_tolerance=0.004,
        )

    def task_variations(self, name: str) -> tuple[Mapping[str, object], ...]:
        self._task_name(name)
        if name == "place_on":
            return ({"color": "red", "destination": "green cube"},)
        return ({"color": "red"},)

    # ---------------------------------------------------------------- the episode
    def load_task(
        self, name: str, *, seed: int | None = None, variation: int | None = None
    ) -> TaskInfo:
        self._task_name(name)
        if variation is not None and variation != 0:
            raise InvalidInputError(
                f"robosuite's {TASKS[name]} has one variation (0), not {variation!r}."
            )
        env = self._environment(name)
        env.rng = np.random.default_rng(seed)
        sampler = env.placement_initializer
        if sampler is not None:
            sampler.rng = env.rng
            for sub in getattr(sampler, "samplers", {}).values():
                sub.rng = env.rng
        _reset(env)
        self._env, self._task = env, name
        self._grip, self._goal_pos, self._goal_rot, self._time = -1.0, None, None, 0.0
        self._stop.clear()
        self._hold(int(0.5 * CONTROL_FREQ))  # objects dropped by robosuite's sampler settle
        return TaskInfo(
            name=name,
            variation=0,
            num_variations=1,
            parameters=dict(self.task_variations(name)[0]),
            descriptions=self._descriptions(name),
            seed=seed,
            objects=self._objects(name, env),
        )

    def cameras(self) -> tuple[str, ...]:
        return self._cameras

    def get_camera_observation(self, camera: str) -> Observation:
        env = self._loaded()
        if not isinstance(camera, str) or camera not in self._cameras:
            raise InvalidInputError(f"unknown camera {camera!r}; this robot has {self._cameras}")
        width, height = self._size
        rgb, raw = _render(env, camera, width, height, depth=True)
        if not _depth_ok(raw):  # a context freed behind our back: build a new one, once
            _new_render_context(env)
            rgb, raw = _render(env, camera, width, height, depth=True)
        if not _depth_ok(raw):
            raise BackendError(f"robosuite's depth buffer for {camera!r} is not in [0, 1].")
        rgb = np.ascontiguousarray(rgb[::-1])
        model = env.sim.model._model
        extent = model.stat.extent
        near, far = model.vis.map.znear * extent, model.vis.map.zfar * extent
        raw = np.asarray(raw[::-1], dtype=np.float64)
        depth = near / (1.0 - raw * (1.0 - near / far))
        depth[raw >= 1.0 - 1e-7] = 0.0
        depth = depth.astype(np.float32)
        K = self._intrinsics(env, camera)
        T = self._base_from_camera(env, camera)
        points = _points(depth, K, T)
        mask = self._mask(env, camera) if self._robot_mask else None
        return Observation(camera, rgb, depth, points, K, T, mask)

    # ---------------------------------------------------------------- motion
    def reachable(self, position: Any, *, yaw: float | None = None, approach: Any = None):
        goal = _position(position)
        yaw = _yaw(yaw)
        self._approach(approach)
        self._loaded()
        reason = self._why_unreachable(goal, yaw)
        return Reachability(reason is None, reason)

    def move_to_position(
        self,
        position: Any,
        *,
        yaw: float | None = None,
        speed: float | None = None,
        approach: Any = None,
    ) -> MoveResult:
        goal = _position(position)
        yaw = _yaw(yaw)
        speed = self._speed(speed)
        self._approach(approach)
        env = self._loaded()
        reason = self._why_unreachable(goal, yaw)
        if reason is not None:
            raise WorkspaceError(reason)
        self._stop.clear()
        start_pos, start_rot = self._tool()
        goal_rot = _down_rotation(self._nearest_yaw(yaw))
        distance = float(np.linalg.norm(goal - start_pos))
        angle = _angle_between(start_rot, goal_rot)
        duration = max(1.875 * distance / speed, angle / MAX_TURN_RATE, 2.0 / CONTROL_FREQ)
        steps_planned = math.ceil(duration * CONTROL_FREQ)
        steps, still, previous = 0, 0, start_pos
        t0 = self._time
        for k in range(1, steps_planned + 1):
            if self._stop.is_set():
                return self._moved(goal, steps, t0, "stopped by stop()", stopped=True)
            s = _min_jerk(k / steps_planned)
            waypoint = start_pos + s * (goal - start_pos)
            self._step(waypoint, _slerp(start_rot, goal_rot, s))
            steps += 1
            now, _ = self._tool()
            moved = float(np.linalg.norm(now - previous)) * CONTROL_FREQ
            previous = now
            lag = float(np.linalg.norm(waypoint - now))
            still = still + 1 if (moved < 0.005 and lag >= 0.004 and k > 2) else 0
            if still >= 4:
                return self._moved(goal, steps, t0, "blocked: the tool stopped short", blocked=True)
        # hold the goal, correcting the controller's steady-state offset, until within tolerance
        correction = np.zeros(3)
        tolerance = self.capabilities.position_tolerance
        for _ in range(int(SETTLE_TIME * CONTROL_FREQ)):
            if self._stop.is_set():
                return self._moved(goal, steps, t0, "stopped by stop()", stopped=True)
            now, rot = self._tool()
            error = goal - now
            settled = _angle_between(rot, goal_rot) < 0.02 and self._tool_speed(env) < 0.01
            if np.linalg.norm(error) <= tolerance * 0.5 and settled:
                break
            correction = np.clip(correction + 0.3 * error, -0.02, 0.02)
            self._step(goal + correction, goal_rot)
            steps += 1
        self._goal_pos, self._goal_rot = goal + correction, goal_rot
        return self._moved(goal, steps, t0, None)

    def control_gripper(self, action: str) -> GripperResult:
        if not isinstance(action, str) or action not in ("open", "close"):
            raise InvalidInputError(
                f"gripper action must be exactly 'open' or 'close', not {action!r}"
            )
        env = self._loaded()
        self._grip = 1.0 if action == "close" else -1.0
        # robosuite ramps the finger command by ``gripper.speed`` per control step
        ramp = math.ceil(2.0 / float(env.robots[0].gripper["right"].speed))
        t0, steps, settled = self._time, 0, 0
        for _ in range(int(2.0 * CONTROL_FREQ)):
            self._hold(1)
            steps += 1
            speed = float(np.max(np.abs(env.sim.data.qvel[self._finger_dofs(env)])))
            settled = settled + 1 if speed < 0.005 else 0
            if settled >= 3 and steps >= ramp:
                break
        return GripperResult(
            action,  # type: ignore[arg-type]
            self._opening(env),
            self._holding(env),
            steps * self._substeps(env),
            self._time - t0,
        )

    def get_state(self) -> RobotState:
        env = self._loaded()
        position, rotation = self._tool()
        x = rotation[:, 0]
        joints = env.sim.data.qpos[env.robots[0]._ref_joint_pos_indexes]
        return RobotState(
            tool_position=position,
            tool_rotation=rotation,
            tool_yaw=float(math.atan2(x[1], x[0])),
            joint_positions=np.array(joints, dtype=float),
            gripper_opening=self._opening(env),
            holding=self._holding(env),
            time=self._time,
        )

    def stop(self) -> None:
        self._stop.set()

    # ---------------------------------------------------------------- evaluation only
    def ground_truth(self) -> dict[str, Any]:
        """Object positions (base frame, m) and sizes: for the evaluation's records, never the
        agents."""
        env = self._loaded()
        base_p, base_r = self._base_pose(env)
        out: dict[str, Any] = {}
        names = {"Lift": ["cube"], "Stack": ["cubeA", "cubeB"]}[TASKS[self._task or ""]]
        for n in names:
            obj = getattr(env, n)
            world = env.sim.data.body_xpos[env.sim.model.body_name2id(obj.root_body)]
            out[n] = {
                "position": (base_r.T @ (world - base_p)).round(4).tolist(),
                "size": (2 * np.asarray(obj.size)).round(4).tolist(),
            }
        if TASKS[self._task or ""] == "Lift":
            zone = env.sim.model.body_pos[env.sim.model.body_name2id(env.lift_target.root_body)]
            out["lift_target"] = {"position": (base_r.T @ (zone - base_p)).round(4).tolist()}
        return out

    # ---------------------------------------------------------------- internals
    def _task_name(self, name: object) -> str:
        if not isinstance(name, str) or name not in TASKS:
            raise InvalidInputError(
                f"robosuite maps only {sorted(TASKS)} onto hammr's tasks, not {name!r}."
            )
        return name

    def _environment(self, name: str) -> Any:
        kind = TASKS[name]
        if kind not in self._envs:
            config = load_composite_controller_config(controller="BASIC", robot="Panda")
            arm = config["body_parts"]["right"]
            arm["input_type"], arm["input_ref_frame"] = "absolute", "base"
            cls = LiftWithTarget if kind == "Lift" else Stack
            if cls is LiftWithTarget:
                LiftWithTarget.zone_alpha = self._zone_alpha
            self._envs[kind] = cls(
                robots="Panda",
                controller_configs=config,
                has_renderer=False,
                has_offscreen_renderer=True,
                use_camera_obs=False,
                use_object_obs=False,
                ignore_done=True,
                horizon=10**9,
                control_freq=CONTROL_FREQ,
                camera_names=list(self._cameras),
                camera_heights=self._size[1],
                camera_widths=self._size[0],
            )
            _reset(self._envs[kind])
        return self._envs[kind]

    def _loaded(self) -> Any:
        if self._env is None:
            raise BackendError("No task is loaded: call load_task(name) first.")
        return self._env

    @staticmethod
    def _descriptions(name: str) -> tuple[str, ...]:
        if name == "place_on":
            return ("stack the red cube on the green cube", "put the red block on the green block")
        return ("lift the red cube", "pick up the red block and lift it to the target")

    @staticmethod
    def _objects(name: str, env: Any) -> tuple[ObjectDescription, ...]:
        """Nominal descriptions, from the task's definition (size ranges), not this episode."""
        if name == "place_on":
            return (
                ObjectDescription("red cube", "cube", "red", (0.04, 0.04, 0.04)),
                ObjectDescription("green cube", "cube", "green", (0.05, 0.05, 0.05)),
            )
        nominal = 2 * (0.020 + 0.022) / 2  # Lift samples half-sizes in [0.020, 0.022]
        return (
            ObjectDescription("red cube", "cube", "red", (nominal,) * 3),
            ObjectDescription("lift target", "zone", None, (ZONE_DIAMETER,) * 3),
        )

    @staticmethod
    def _base_pose(env: Any) -> tuple[np.ndarray, np.ndarray]:
        data = env.sim.data
        return (
            np.array(data.get_body_xpos("robot0_base"), dtype=float),
            np.array(data.get_body_xmat("robot0_base"), dtype=float).reshape(3, 3),
        )

    def _tool(self) -> tuple[np.ndarray, np.ndarray]:
        env = self._loaded()
        base_p, base_r = self._base_pose(env)
        site = env.robots[0].gripper["right"].important_sites["grip_site"]
        p = np.array(env.sim.data.get_site_xpos(site), dtype=float)
        r = np.array(env.sim.data.get_site_xmat(site), dtype=float).reshape(3, 3)
        return base_r.T @ (p - base_p), base_r.T @ r

    def _tool_speed(self, env: Any) -> float:
        site = env.robots[0].gripper["right"].important_sites["grip_site"]
        sid = env.sim.model.site_name2id(site)
        velocity = np.zeros(6)
        mujoco.mj_objectVelocity(
            env.sim.model._model, env.sim.data._data, mujoco.mjtObj.mjOBJ_SITE, sid, velocity, 0
        )
        return float(np.linalg.norm(velocity[3:]))

    def _substeps(self, env: Any) -> int:
        return round(env.control_timestep / env.model_timestep)

    def _step(self, position: np.ndarray, rotation: np.ndarray) -> None:
        env = self._loaded()
        rotvec = _rotvec(rotation)
        action = np.concatenate([position, rotvec, [self._grip]])
        env.step(action)
        self._time += env.control_timestep

    def _hold(self, steps: int) -> None:
        if self._goal_pos is None or self._goal_rot is None:
            self._goal_pos, self._goal_rot = self._tool()
        for _ in range(steps):
            self._step(self._goal_pos, self._goal_rot)

    def _moved(
        self,
        goal: np.ndarray,
        steps: int,
        t0: float,
        reason: str | None,
        *,
        blocked: bool = False,
        stopped: bool = False,
    ) -> MoveResult:
        now, rot = self._tool()
        if blocked or stopped:
            self._goal_pos, self._goal_rot = now, rot
        error = float(np.linalg.norm(goal - now))
        tolerance = self.capabilities.position_tolerance
        success = reason is None and error <= tolerance
        if reason is None and not success:
            reason = (
                f"the tool ended {error * 1000:.1f} mm from the goal "
                f"(tolerance {tolerance * 1000:.0f} mm)"
            )
        env = self._loaded()
        return MoveResult(
            success,
            now,
            error,
            steps * self._substeps(env),
            self._time - t0,
            reason,
            blocked,
            stopped,
        )

    def _speed(self, speed: Any) -> float:
        caps = self.capabilities
        if speed is None:
            return caps.default_speed
        if isinstance(speed, bool) or not isinstance(speed, (int, float, np.floating)):
            raise InvalidInputError(f"speed must be a number of m/s, not {speed!r}")
        value = float(speed)
        if not math.isfinite(value) or value <= 0 or value > caps.max_speed:
            raise InvalidInputError(f"speed must be in (0, {caps.max_speed}] m/s, not {speed!r}")
        return value

    @staticmethod
    def _approach(approach: Any) -> None:
        if approach is None:
            return
        try:
            a = np.asarray(approach, dtype=float)
        except (TypeError, ValueError):
            raise InvalidInputError(f"approach must be three numbers, not {approach!r}") from None
        if a.shape != (3,) or not np.all(np.isfinite(a)):
            raise InvalidInputError(f"approach must be three finite numbers, not {approach!r}")
        n = float(np.linalg.norm(a))
        if n == 0 or not np.allclose(a / n, (0.0, 0.0, -1.0), atol=1e-6):
            raise InvalidInputError(
                "this robot's tool only points straight down (capabilities.approach 'down'); "
                f"approach {approach!r} is refused"
            )

    def _nearest_yaw(self, yaw: float | None) -> float:
        """The requested yaw or yaw + pi, whichever is nearer the wrist's current yaw."""
        _, rotation = self._tool()
        current = math.atan2(rotation[1, 0], rotation[0, 0])
        if yaw is None:
            return current
        options = [yaw, yaw + math.pi]
        return min(options, key=lambda y: abs(_wrap(y - current)))

    def _why_unreachable(self, goal: np.ndarray, yaw: float | None) -> str | None:
        env = self._env
        tip = self.gripper.tip_offset
        top = float(env.model.mujoco_arena.table_offset[2]) - self._base_pose(env)[0][2]
        if goal[2] - tip < top + 0.002:
            return (
                f"the fingertips would reach z = {goal[2] - tip:.3f} m, below the table top at "
                f"{top:.3f} m (base frame)"
            )
        return self._ik(goal, _down_rotation(self._nearest_yaw(yaw)))

    def _ik(self, goal: np.ndarray, rotation: np.ndarray) -> str | None:
        """Damped least-squares IK from the current posture on a copy of the data."""
        env = self._env
        model = env.sim.model._model
        data = mujoco.MjData(model)
        data.qpos[:] = env.sim.data.qpos
        robot = env.robots[0]
        qadr = np.array(robot._ref_joint_pos_indexes)
        dadr = np.array(robot._ref_joint_vel_indexes)
        site = model.site(robot.gripper["right"].important_sites["grip_site"]).id
        base_p, base_r = self._base_pose(env)
        goal_w, rot_w = base_p + base_r @ goal, base_r @ rotation
        low, high = model.jnt_range[robot._ref_joint_indexes].T
        jacp, jacr = np.zeros((3, model.nv)), np.zeros((3, model.nv))
        pos_err = rot_err = np.inf
        for _ in range(150):
            mujoco.mj_kinematics(model, data)
            mujoco.mj_comPos(model, data)
            e_p = goal_w - data.site_xpos[site]
            e_r = _rotvec(rot_w @ data.site_xmat[site].reshape(3, 3).T)
            pos_err, rot_err = float(np.linalg.norm(e_p)), float(np.linalg.norm(e_r))
            if pos_err < 1e-3 and rot_err < 0.01:
                break
            mujoco.mj_jacSite(model, data, jacp, jacr, site)
            J = np.vstack([jacp[:, dadr], jacr[:, dadr]])
            e = np.concatenate([e_p, 0.5 * e_r])
            dq = J.T @ np.linalg.solve(J @ J.T + 1e-4 * np.eye(6), e)
            step = np.clip(dq, -0.2, 0.2)
            data.qpos[qadr] = np.clip(data.qpos[qadr] + step, low, high)
        if pos_err < 1.5e-3 and rot_err < 0.02:
            return None
        at_limit = [
            model.joint(j).name
            for j, q, lo, hi in zip(
                robot._ref_joint_indexes, data.qpos[qadr], low, high, strict=True
            )
            if q <= lo + 1e-3 or q >= hi - 1e-3
        ]
        why = f" (joints at their limits: {', '.join(at_limit)})" if at_limit else ""
        return (
            f"the arm cannot put the tool at {np.round(goal, 3).tolist()} m pointing down: "
            f"inverse kinematics ends {pos_err * 1000:.1f} mm / {rot_err:.2f} rad away{why}"
        )

    @staticmethod
    def _finger_dofs(env: Any) -> list[int]:
        return list(env.robots[0]._ref_gripper_joint_vel_indexes["right"])

    def _pads(self, env: Any, data: Any = None) -> tuple[np.ndarray, np.ndarray]:
        data = data if data is not None else env.sim.data._data
        geoms = env.robots[0].gripper["right"].important_geoms
        model = env.sim.model._model
        left = model.geom(geoms["left_fingerpad"][0]).id
        right = model.geom(geoms["right_fingerpad"][0]).id
        return data.geom_xpos[left].copy(), data.geom_xpos[right].copy()

    def _opening(self, env: Any) -> float:
        """Distance between the pads' inner faces along the finger axis, m."""
        left, right = self._pads(env)
        _, rotation = self._tool()
        base_r = self._base_pose(env)[1]
        axis = base_r @ rotation[:, 0]
        _ = self.gripper  # measured once, with the pads' thickness
        depth = self._pad_depth
        return max(0.0, float(abs(np.dot(left - right, axis))) - depth)

    def _holding(self, env: Any) -> bool:
        if self._grip <= 0:
            return False
        dofs = self._finger_dofs(env)
        still = float(np.max(np.abs(env.sim.data.qvel[dofs]))) < 0.01
        actuators = env.robots[0]._ref_joint_gripper_actuator_indexes["right"]
        force = float(np.min(np.abs(env.sim.data.actuator_force[actuators])))
        return still and self._opening(env) >= HOLD_MIN_OPENING and force >= HOLD_MIN_FORCE

    def _measure_gripper(self, env: Any) -> tuple[GripperGeometry, float]:
        """Gripper sizes from the model's collision geoms, fingers fully open, tool frame."""
        model = env.sim.model._model
        data = mujoco.MjData(model)
        data.qpos[:] = env.sim.data.qpos
        for j in env.robots[0]._ref_gripper_joint_pos_indexes["right"]:
            joint = int(np.flatnonzero(model.jnt_qposadr == j)[0])
            lo, hi = model.jnt_range[joint]
            data.qpos[j] = hi if abs(hi) > abs(lo) else lo
        mujoco.mj_kinematics(model, data)
        site = model.site(env.robots[0].gripper["right"].important_sites["grip_site"]).id
        origin, frame = data.site_xpos[site].copy(), data.site_xmat[site].reshape(3, 3).copy()

        def corners(name: str) -> np.ndarray:
            g = model.geom(name).id
            centre, half = model.geom_aabb[g, :3], model.geom_aabb[g, 3:]
            signs = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)])
            local = centre + signs * half
            world = data.geom_xpos[g] + local @ data.geom_xmat[g].reshape(3, 3).T
            return (world - origin) @ frame  # tool-frame coordinates

        prefix = env.robots[0].gripper["right"].naming_prefix
        geoms = env.robots[0].gripper["right"].important_geoms
        pad_l, pad_r = corners(geoms["left_fingerpad"][0]), corners(geoms["right_fingerpad"][0])
        sides = ("left_finger", "right_finger")
        fingers = np.vstack([corners(n) for side in sides for n in geoms[side]])
        hand = corners(f"{prefix}hand_collision")
        pad_depth = float(np.ptp(pad_l[:, 0]))
        inner = min(abs(pad_l[:, 0]).min(), abs(pad_r[:, 0]).min()) * 2
        geometry = GripperGeometry(
            max_opening=float(inner),
            finger_width=float(np.ptp(fingers[:, 1])),
            finger_depth=float(max(np.ptp(corners(n)[:, 0]) for n in geoms["left_finger"])),
            tip_offset=float(fingers[:, 2].max()),
            hand_half_length=float(np.abs(hand[:, 0]).max()),
            hand_half_width=float(np.abs(hand[:, 1]).max()),
            hand_clearance=float(-hand[:, 2].max()),
        )
        return geometry, pad_depth

    @staticmethod
    def _intrinsics(env: Any, camera: str) -> np.ndarray:
        width, height = env.camera_widths[0], env.camera_heights[0]
        return _pinhole(env.sim.model.cam_fovy[env.sim.model.camera_name2id(camera)], width, height)

    def _base_from_camera(self, env: Any, camera: str) -> np.ndarray:
        cid = env.sim.model.camera_name2id(camera)
        p = np.array(env.sim.data.cam_xpos[cid], dtype=float)
        r = np.array(env.sim.data.cam_xmat[cid], dtype=float).reshape(3, 3)
        r_cv = r @ np.diag([1.0, -1.0, -1.0])  # MuJoCo looks along -z with y up: to OpenCV axes
        base_p, base_r = self._base_pose(env)
        T = np.eye(4)
        T[:3, :3] = base_r.T @ r_cv
        T[:3, 3] = base_r.T @ (p - base_p)
        return T

    def _mask(self, env: Any, camera: str) -> np.ndarray:
        width, height = self._size
        seg = _render(env, camera, width, height, segmentation=True)
        seg = np.asarray(seg[::-1])
        objtype, objid = seg[..., 0], seg[..., 1]
        model = env.sim.model._model
        robot_geoms = np.zeros(model.ngeom + 1, dtype=bool)
        for g in range(model.ngeom):
            body = model.body(model.geom_bodyid[g]).name
            robot_geoms[g] = body.startswith(ROBOT_PREFIXES)
        is_geom = objtype == int(mujoco.mjtObj.mjOBJ_GEOM)
        ids = np.where(is_geom & (objid >= 0), objid, model.ngeom)
        return robot_geoms[ids] & is_geom


def _free_render_context(env: Any) -> None:
    """Free the sim's render context in the right order, with its own GL context current.

    Left to robosuite, an old context is freed whenever it is garbage-collected: its MuJoCo
    context then deletes GL objects of whichever context is current (the new sim's) and its
    EGL context releases the thread's current context; later reads return uninitialised
    memory. Freed here, robosuite's own later frees find nothing left to free."""
    ctx = getattr(env.sim, "_render_context_offscreen", None) if env.sim is not None else None
    if ctx is None or getattr(ctx.gl_ctx, "_context", None) is None:
        return
    ctx.gl_ctx.make_current()
    ctx.con.free()
    ctx.gl_ctx.free()


def _reset(env: Any) -> None:
    """robosuite's reset; a hard reset replaces the sim and its render context, so the old
    context is freed first, properly."""
    _free_render_context(env)
    env.reset()


def _new_render_context(env: Any) -> None:
    """Replace the sim's render context with a fresh one (the old one freed properly)."""
    _free_render_context(env)
    env.sim._render_context_offscreen = None
    MjRenderContextOffscreen(env.sim, device_id=env.render_gpu_device_id)


def _depth_ok(raw: np.ndarray) -> bool:
    return bool(np.all(np.isfinite(raw)) and raw.min() >= 0.0 and raw.max() <= 1.0)


def _render(env: Any, camera: str, width: int, height: int, **what: bool) -> Any:
    """robosuite's offscreen render, with its GL context made current first (robosuite does
    not; the other task's environment has a context of its own)."""
    env.sim._render_context_offscreen.gl_ctx.make_current()
    return env.sim.render(camera_name=camera, width=width, height=height, **what)


def _pinhole(fovy_deg: float, width: int, height: int) -> np.ndarray:
    """MuJoCo's camera as a pinhole: square pixels, focal length from the vertical field of
    view, principal point at the image centre with pixel centres at integer coordinates."""
    f = 0.5 * height / math.tan(math.radians(fovy_deg) / 2.0)
    return np.array([[f, 0.0, (width - 1) / 2.0], [0.0, f, (height - 1) / 2.0], [0.0, 0.0, 1.0]])


def _points(depth: np.ndarray, K: np.ndarray, T: np.ndarray) -> np.ndarray:
    h, w = depth.shape
    u, v = np.meshgrid(np.arange(w, dtype=np.float64), np.arange(h, dtype=np.float64))
    z = depth.astype(np.float64)
    x = (u - K[0, 2]) / K[0, 0] * z
    y = (v - K[1, 2]) / K[1, 1] * z
    cam = np.stack([x, y, z], axis=-1)
    base = cam @ T[:3, :3].T + T[:3, 3]
    base[depth <= 0] = np.nan
    return base.astype(np.float32)


def _position(position: Any) -> np.ndarray:
    if isinstance(position, (str, bytes)):
        raise InvalidInputError(f"position must be three numbers in metres, not {position!r}")
    try:
        p = np.asarray(position, dtype=float)
    except (TypeError, ValueError):
        raise InvalidInputError(
            f"position must be three numbers in metres, not {position!r}"
        ) from None
    if p.shape != (3,) or not np.all(np.isfinite(p)):
        raise InvalidInputError(f"position must be three finite numbers, not {position!r}")
    return p


def _yaw(yaw: Any) -> float | None:
    if yaw is None:
        return None
    if isinstance(yaw, bool) or not isinstance(yaw, (int, float, np.floating, np.integer)):
        raise InvalidInputError(f"yaw must be a number of radians, not {yaw!r}")
    if not math.isfinite(float(yaw)):
        raise InvalidInputError(f"yaw must be finite, not {yaw!r}")
    return float(yaw)


def _wrap(angle: float) -> float:
    return (angle + math.pi) % (2 * math.pi) - math.pi


def _down_rotation(yaw: float) -> np.ndarray:
    """Tool rotation pointing straight down with the finger axis at ``yaw`` (base frame)."""
    x = np.array([math.cos(yaw), math.sin(yaw), 0.0])
    z = np.array([0.0, 0.0, -1.0])
    return np.column_stack([x, np.cross(z, x), z])


def _rotvec(r: np.ndarray) -> np.ndarray:
    """Axis-angle vector of a rotation matrix."""
    quat = np.zeros(4)
    mujoco.mju_mat2Quat(quat, np.ascontiguousarray(r, dtype=float).reshape(9))
    vec = np.zeros(3)
    mujoco.mju_quat2Vel(vec, quat, 1.0)
    return vec


def _angle_between(a: np.ndarray, b: np.ndarray) -> float:
    return float(np.linalg.norm(_rotvec(b @ a.T)))


def _slerp(a: np.ndarray, b: np.ndarray, s: float) -> np.ndarray:
    delta = _rotvec(b @ a.T) * s
    quat = np.zeros(4)
    angle = float(np.linalg.norm(delta))
    if angle < 1e-12:
        return a
    mujoco.mju_axisAngle2Quat(quat, delta / angle, angle)
    m = np.zeros(9)
    mujoco.mju_quat2Mat(m, quat)
    return m.reshape(3, 3) @ a


def _min_jerk(s: float) -> float:
    return 10 * s**3 - 15 * s**4 + 6 * s**5


def make(**options: Any) -> RobosuiteBackend:
    """A factory (for ``python -m hammr.mcp --backend`` and the like)."""
    return RobosuiteBackend(**options)


_ = robosuite  # robosuite is imported first so that its environments are registered
