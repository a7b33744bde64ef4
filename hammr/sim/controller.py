"""Arm control: mink differential IK following min-jerk straight-line Cartesian paths.

The controller runs at 100 Hz (five 2 ms physics steps per tick). Each tick it sets the IK
target to the next point of the path, runs at most five mink ``solve_ik`` iterations on its own
kinematic model (robot + table, no task objects), and sends the IK's joint angles to the arm's
position servos. The IK keeps its own arm angles between ticks (it is the command, not the
measurement) and copies the measured finger positions from the simulation, so its collision
avoidance between hand/fingers and the table sees the real finger geometry.

Frames: targets are tool-centre-point poses in the **world** frame (metres); the backend converts
from the base frame (base and world axes are the same). A tool orientation is given by its
**approach** direction (a unit vector from the wrist towards the fingertips; straight down is
``(0, 0, -1)``) and ``yaw``, the rotation about +z of the finger-opening axis measured from +x:
the finger-opening axis is the horizontal direction ``(cos yaw, sin yaw, 0)`` made
perpendicular to the approach (see :func:`tool_frame`).

Two conventions meet here. The protocol's tool frame (:func:`tool_frame`) has x = the
finger-opening axis and z = the approach; the MJCF tool site has y = the finger-opening axis
and z = the approach (:func:`tool_rotation`, :func:`site_to_tool`).
"""

from __future__ import annotations

import math
import threading
from collections.abc import Callable
from dataclasses import dataclass, replace

import mink
import mujoco
import numpy as np
from numpy.typing import NDArray

from hammr.angles import wrap_angle
from hammr.sim import robot, scene

__all__ = [
    "DOWN",
    "ArmController",
    "ControllerSettings",
    "MoveOutcome",
    "ProbeResult",
    "min_jerk",
    "nearest_yaw",
    "site_to_tool",
    "tilt_of",
    "tool_frame",
    "tool_rotation",
    "tool_yaw",
]

DOWN = np.array([0.0, 0.0, -1.0])
"""Straight down, the default approach direction (world = base axes)."""

TickCallback = Callable[[], None]


@dataclass(frozen=True)
class ControllerSettings:
    """Tuning of the arm controller (settings seen to give a stable friction grasp).

    Attributes:
        control_dt: control period, s (physics steps per tick = control_dt / timestep).
        ik_iterations: most mink iterations per tick.
        ik_tolerance: IK position error at which a tick's iterations stop, m.
        position_tolerance: measured TCP error at which a move has arrived, m.
        settle_timeout: longest settling time after the path ends, s.
        settle_speed: TCP speed below which the arm counts as still, m/s.
        blocked_lag: distance between the measured TCP and the IK's TCP beyond which a still
            tool counts as blocked by contact, m.
        blocked_ticks: consecutive still, lagging ticks after which a move stops as blocked.
        max_angular_speed: peak tool rotation speed along a path, rad/s.
        joint_margin: IK keeps every arm joint this far inside its range, rad.
        close_margin: the margin of a move whose line reaches only with its joints that close
            to their ranges (:meth:`_ArmIK.plan`, the last resort near the base), rad.
    """

    control_dt: float = 0.01
    ik_iterations: int = 5
    ik_tolerance: float = 1e-4
    position_tolerance: float = 0.002
    settle_timeout: float = 2.0
    settle_speed: float = 0.005
    blocked_lag: float = 0.004
    blocked_ticks: int = 8
    max_angular_speed: float = 1.5
    joint_margin: float = 0.02
    close_margin: float = 0.005


@dataclass(frozen=True)
class MoveOutcome:
    """What a Cartesian move did (world frame).

    Attributes:
        reached: the measured TCP ended within the position tolerance of the target.
        position: ``(3,)`` measured TCP position at the end, world frame, m.
        error: distance from the target, m.
        ik_error: distance between the IK's own TCP and the target at the end, m.
        steps: physics steps taken.
        sim_time: simulated seconds taken.
        reason: why the move did not arrive, ``None`` when it did.
        blocked: the tool was stopped by contact (it stood still short of where the IK put
            it); the arm then holds where it stopped.
    """

    reached: bool
    position: NDArray[np.float64]
    error: float
    ik_error: float
    steps: int
    sim_time: float
    reason: str | None
    blocked: bool = False


def min_jerk(tau: float) -> float:
    """Minimum-jerk progress ``s(tau) = 10 tau^3 - 15 tau^4 + 6 tau^5`` for ``tau`` in [0, 1].

    Its peak rate is 1.875 at ``tau = 0.5``, so a path of length ``L`` run in ``T`` seconds has
    a peak speed of ``1.875 L / T``.
    """
    t = min(max(tau, 0.0), 1.0)
    return t * t * t * (10.0 + t * (-15.0 + 6.0 * t))


def tool_frame(yaw: float, approach: NDArray[np.float64] | None = None) -> NDArray[np.float64]:
    """``(3, 3)`` tool orientation in the protocol's convention (world/base frame columns).

    Column z is ``approach`` (unit, default straight down); column x, the finger-opening
    axis, is the unit vector perpendicular to the approach whose horizontal projection points
    along ``(cos yaw, sin yaw, 0)`` (so :func:`tool_yaw` returns ``yaw``); y = z x x. Raises
    ValueError when the approach is not a unit vector or is horizontal (no such axis).
    """
    a = DOWN if approach is None else np.asarray(approach, dtype=float)
    norm = float(np.linalg.norm(a))
    if a.shape != (3,) or not math.isfinite(norm) or abs(norm - 1.0) > 1e-6:
        raise ValueError(f"approach must be a unit 3-vector, got {approach!r}")
    if abs(float(a[2])) < 1e-6:
        raise ValueError("the finger-opening axis is undefined for a horizontal approach")
    d = np.array([math.cos(yaw), math.sin(yaw), 0.0])
    x = d - float(d @ a) / float(a[2]) * np.array([0.0, 0.0, 1.0])
    x /= float(np.linalg.norm(x))
    return np.column_stack([x, np.cross(a, x), a])


def tool_rotation(yaw: float, approach: NDArray[np.float64] | None = None) -> NDArray[np.float64]:
    """``(3, 3)`` rotation of the TCP *site* for the given yaw and approach (default down).

    Columns are the site's axes in the world/base frame: y is the finger-opening axis (for a
    downward approach ``(cos yaw, sin yaw, 0)``), z the approach, x completes a right-handed
    frame. This is :func:`tool_frame` with its columns arranged as the MJCF site has them.
    """
    frame = tool_frame(yaw, approach)
    return np.column_stack([-frame[:, 1], frame[:, 0], frame[:, 2]])


def site_to_tool(rotation: NDArray[np.float64]) -> NDArray[np.float64]:
    """The protocol's tool frame (x finger-opening axis, z approach) of a TCP site rotation."""
    r = np.asarray(rotation, dtype=float)
    return np.column_stack([r[:, 1], -r[:, 0], r[:, 2]])


def tool_yaw(rotation: NDArray[np.float64]) -> float:
    """Yaw (rad, in (-pi, pi]) of the finger-opening axis (the site frame's y column) about +z,
    from its horizontal projection."""
    return float(math.atan2(rotation[1, 1], rotation[0, 1]))


def tilt_of(rotation: NDArray[np.float64]) -> float:
    """Angle (rad) between a site rotation's approach (z column) and straight down."""
    return float(math.acos(max(-1.0, min(1.0, -float(rotation[2, 2])))))


def nearest_yaw(target: float, current: float, joint7: float, margin: float = 0.1) -> float:
    """The yaw equivalent to ``target`` modulo pi that is reached by the smallest wrist turn.

    The gripper is symmetric, so ``target`` and ``target + pi`` grasp alike. Of the two, the
    one needing the smaller rotation from ``current`` is taken unless it would drive joint 7
    (currently ``joint7`` rad; a tool yaw increase turns joint 7 the other way) past its
    range, less ``margin``. Returns an angle within pi of ``current`` (not wrapped).
    """
    delta = wrap_angle(target - current)
    candidates = sorted((delta, delta - math.pi, delta + math.pi), key=abs)[:2]
    lo, hi = robot.JOINT_LOWER[6] + margin, robot.JOINT_UPPER[6] - margin
    for d in candidates:
        if lo <= joint7 - d <= hi:
            return current + d
    return current + candidates[0]


class _ArmIK:
    """mink differential IK on a robot + table model (no task objects)."""

    def __init__(self, settings: ControllerSettings) -> None:
        """The IK model; its posture target starts at the home posture."""
        self.model = scene.build_model(None, scene_dressing=False)
        self.configuration = mink.Configuration(self.model)
        self._arm_q = np.array([self.model.joint(j).qposadr[0] for j in robot.ARM_JOINTS])
        self._finger_q = np.array([self.model.joint(j).qposadr[0] for j in robot.FINGER_JOINTS])
        self.frame_task = mink.FrameTask(
            frame_name=robot.TCP_SITE,
            frame_type="site",
            position_cost=1.0,
            orientation_cost=1.0,
            lm_damping=1.0,
        )
        posture_cost = np.zeros(self.model.nv)
        posture_cost[[self.model.joint(j).dofadr[0] for j in robot.ARM_JOINTS]] = 1e-3
        self.posture_task = mink.PostureTask(self.model, cost=posture_cost)
        velocity_limit = mink.VelocityLimit(
            self.model, dict(zip(robot.ARM_JOINTS, robot.VELOCITY_LIMITS, strict=True))
        )
        table_limit = mink.CollisionAvoidanceLimit(
            self.model,
            geom_pairs=[(list(robot.HAND_COLLISION_GEOMS), [scene.TABLE_GEOM])],
            minimum_distance_from_collisions=0.003,
            collision_detection_distance=0.02,
        )
        self._normal_limits: list[mink.Limit] = [
            mink.ConfigurationLimit(self.model, min_distance_from_limits=settings.joint_margin),
            velocity_limit,
            table_limit,
        ]
        self._close_limits: list[mink.Limit] = [
            mink.ConfigurationLimit(self.model, min_distance_from_limits=settings.close_margin),
            velocity_limit,
            table_limit,
        ]
        self.limits = self._normal_limits
        """The limits the IK keeps now (see :meth:`use_close_limits`)."""
        self._site = self.model.site(robot.TCP_SITE).id
        self._arm_dof = np.array([self.model.joint(j).dofadr[0] for j in robot.ARM_JOINTS])
        self._motion_data = mujoco.MjData(self.model)
        self._settings = settings
        self.reset(robot.HOME_ARM_QPOS, np.full(len(self._finger_q), robot.GRIPPER_OPEN))

    def reset(self, arm_q: NDArray[np.float64], finger_q: NDArray[np.float64]) -> None:
        q = self.configuration.q.copy()
        q[self._arm_q] = arm_q
        q[self._finger_q] = finger_q
        self.configuration.update(q)
        self.posture_task.set_target(q)

    def use_close_limits(self, close: bool) -> None:
        """Keep the arm joints ``settings.close_margin`` (``close``) or ``joint_margin`` inside
        their ranges from now on."""
        self.limits = self._close_limits if close else self._normal_limits

    def in_close_band(self, arm_q: NDArray[np.float64]) -> bool:
        """Whether a joint of ``arm_q`` (rad) lies nearer its range than halfway between
        ``joint_margin`` and ``close_margin``: the posture a move with close limits left
        behind, from which a move or probe keeps the close limits (under the normal ones the
        IK would first jerk that joint back inside ``joint_margin``)."""
        s = self._settings
        band = 0.5 * (s.joint_margin + s.close_margin)
        q = np.asarray(arm_q, dtype=float)
        return bool(np.any((q < robot.JOINT_LOWER + band) | (q > robot.JOINT_UPPER - band)))

    def sync(self, arm_q: NDArray[np.float64], finger_q: NDArray[np.float64]) -> None:
        """Set the IK's joint angles, keeping its posture target."""
        q = self.configuration.q.copy()
        q[self._arm_q] = arm_q
        q[self._finger_q] = finger_q
        self.configuration.update(q)

    @property
    def arm_q(self) -> NDArray[np.float64]:
        return np.array(self.configuration.q[self._arm_q])

    def tcp_position(self) -> NDArray[np.float64]:
        return np.array(self.configuration.data.site_xpos[self._site])

    def solve(
        self,
        position: NDArray[np.float64],
        rotation: NDArray[np.float64],
        finger_q: NDArray[np.float64],
    ) -> float:
        """Iterate towards the TCP pose (world); returns the remaining position error, m."""
        self._set_fingers(finger_q)
        return self._iterate(
            position, rotation, self._settings.ik_iterations, self._settings.control_dt
        )[0]

    def _set_fingers(self, finger_q: NDArray[np.float64]) -> None:
        q = self.configuration.q.copy()
        q[self._finger_q] = finger_q
        self.configuration.update(q)

    def _iterate(
        self,
        position: NDArray[np.float64],
        rotation: NDArray[np.float64],
        iterations: int,
        dt: float,
    ) -> tuple[float, float]:
        """At most ``iterations`` IK steps of ``dt`` s towards the pose; (position error m,
        rotation error rad) afterwards."""
        target = mink.SE3.from_rotation_and_translation(mink.SO3.from_matrix(rotation), position)
        self.frame_task.set_target(target)
        error = float(np.linalg.norm(self.tcp_position() - position))
        rot_error = float(np.linalg.norm(self.frame_task.compute_error(self.configuration)[3:]))
        for _ in range(iterations):
            if error < self._settings.ik_tolerance and rot_error < 1e-3:
                break
            velocity = mink.solve_ik(
                self.configuration,
                [self.frame_task, self.posture_task],
                dt,
                solver="daqp",
                damping=1e-3,
                limits=self.limits,
            )
            self.configuration.integrate_inplace(velocity, dt)
            error = float(np.linalg.norm(self.tcp_position() - position))
            rot_error = float(np.linalg.norm(self.frame_task.compute_error(self.configuration)[3:]))
        return error, rot_error

    def tcp_rotation(self) -> NDArray[np.float64]:
        """The IK model's TCP site rotation (world frame)."""
        return np.array(self.configuration.data.site_xmat[self._site]).reshape(3, 3)

    def probe(
        self,
        start_q: NDArray[np.float64],
        finger_q: NDArray[np.float64],
        position: NDArray[np.float64],
        rotation: NDArray[np.float64],
    ) -> ProbeResult:
        """Whether the TCP can go from the posture ``start_q`` to the pose (world frame) along
        a straight line, judged on this kinematic model only (nothing simulated moves).

        The line is followed in steps of at most 4 cm and 0.15 rad, a few IK iterations each
        (joint, speed and table limits as in a move), then the end pose is converged. The pose
        counts as reachable when the IK ends within ``PROBE_POSITION_TOLERANCE`` and
        ``PROBE_ROTATION_TOLERANCE`` of it. From a posture :meth:`in_close_band` the close
        limits are kept, as a move from there keeps them.
        """
        if self.limits is not self._close_limits and self.in_close_band(start_q):
            self.use_close_limits(True)
            try:
                return self.probe(start_q, finger_q, position, rotation)
            finally:
                self.use_close_limits(False)
        self.sync(start_q, finger_q)
        start_pos = self.tcp_position()
        start_rot = mink.SO3.from_matrix(self.tcp_rotation())
        rot_delta = (start_rot.inverse() @ mink.SO3.from_matrix(rotation)).log()
        distance = float(np.linalg.norm(position - start_pos))
        segments = min(
            30, max(1, math.ceil(max(distance / 0.04, np.linalg.norm(rot_delta) / 0.15)))
        )
        dt = _PROBE_DT
        for k in range(1, segments):
            p = k / segments
            target_rot = (start_rot @ mink.SO3.exp(p * rot_delta)).as_matrix()
            self._iterate(start_pos + p * (position - start_pos), target_rot, 4, dt)
        error, rot_error = self._iterate(position, rotation, 60, dt)
        q = self.arm_q
        lower = robot.JOINT_LOWER + self._settings.joint_margin
        upper = robot.JOINT_UPPER - self._settings.joint_margin
        at_limit = tuple(
            i + 1 for i in range(len(q)) if q[i] <= lower[i] + 2e-3 or q[i] >= upper[i] - 2e-3
        )
        near_table = self._table_distance() < 0.006
        reached = error <= PROBE_POSITION_TOLERANCE and rot_error <= PROBE_ROTATION_TOLERANCE
        return ProbeResult(reached, error, rot_error, at_limit, near_table, q)

    def plan(
        self,
        start_q: NDArray[np.float64],
        finger_q: NDArray[np.float64],
        position: NDArray[np.float64],
        rotation: NDArray[np.float64],
    ) -> ProbeResult:
        """:meth:`probe` of the straight line from ``start_q`` to the pose (world frame); when
        that line falls short by less than ``SELF_MOTION_TRIGGER``, the line from postures on
        the arm's self-motion (the joint motions that keep the tool pose fixed: the elbow's
        swivel) too.

        The self-motion is followed from ``start_q`` both ways (joint 1 turning positive
        first) for the arcs ``SELF_MOTION_ARCS`` (rad of joint-space path), and stops where a
        joint would come within ``joint_margin`` + 0.01 rad of its range. The first posture,
        in that order, from which :meth:`probe` reaches the pose is kept: the result then has
        the joint path to it in ``self_motion``. Where none does, the line from ``start_q``
        with the joints allowed ``settings.close_margin`` from their ranges is the last
        resort (``close_limits`` in the result). Deterministic: the same inputs give the same
        answer and path.
        """
        direct = self.probe(start_q, finger_q, position, rotation)
        if direct.reachable or direct.position_error > SELF_MOTION_TRIGGER:
            return direct
        tried: list[NDArray[np.float64]] = []
        for arc in SELF_MOTION_ARCS:
            for sign in (1.0, -1.0):
                path = self.self_motion_path(start_q, finger_q, sign, arc)
                if len(path) < 2 or any(np.allclose(path[-1], t, atol=1e-6) for t in tried):
                    continue
                tried.append(path[-1])
                result = self.probe(path[-1], finger_q, position, rotation)
                if result.reachable:
                    return replace(result, self_motion=path)
        self.use_close_limits(True)
        try:
            close = self.probe(start_q, finger_q, position, rotation)
        finally:
            self.use_close_limits(False)
        return replace(close, close_limits=True) if close.reachable else direct

    def self_motion_path(
        self,
        start_q: NDArray[np.float64],
        finger_q: NDArray[np.float64],
        sign: float,
        arc: float,
    ) -> NDArray[np.float64]:
        """``(k, 7)`` arm postures (rad), from ``start_q``, ``SELF_MOTION_STEP`` rad apart in
        joint space, along which the TCP pose stays that of ``start_q`` (to about 1e-9 m).

        Each step goes along the null space of the TCP's 6 x 7 Jacobian (its direction kept
        continuous; the first step turns joint 1 the way of ``sign``, or joint 3 where joint
        1 barely moves), then two Gauss-Newton corrections restore the pose. The path ends
        after ``arc`` rad, or before a step that would bring a joint within
        ``joint_margin`` + 0.01 rad of its range (or, for a joint already there, any nearer).
        """
        data = self._motion_data
        data.qpos[:] = self.configuration.q
        data.qpos[self._finger_q] = finger_q
        lower = robot.JOINT_LOWER + self._settings.joint_margin + 0.01
        upper = robot.JOINT_UPPER - self._settings.joint_margin - 0.01
        q = np.array(start_q, dtype=float)
        goal_pos, goal_rot = self._site_pose(q)
        path = [q.copy()]
        previous: NDArray[np.float64] | None = None
        for _ in range(round(arc / SELF_MOTION_STEP)):
            self._site_pose(q)
            n = np.linalg.svd(self._site_jacobian())[2][-1]
            if previous is None:
                lead = n[0] if abs(n[0]) > 1e-3 else n[2]
                n = n if lead * sign >= 0 else -n
            elif float(n @ previous) < 0:
                n = -n
            previous = n
            step = q + SELF_MOTION_STEP * n
            for _ in range(2):
                pos, rot = self._site_pose(step)
                error = np.concatenate(
                    [goal_pos - pos, mink.SO3.from_matrix(goal_rot @ rot.T).log()]
                )
                step = step + np.linalg.lstsq(self._site_jacobian(), error, rcond=None)[0]
            # A joint already within the bound may go no further towards its limit.
            if np.any((step < np.minimum(lower, q)) | (step > np.maximum(upper, q))):
                break
            q = step
            path.append(q.copy())
        return np.array(path)

    def _site_pose(
        self, arm_q: NDArray[np.float64]
    ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """TCP position and rotation (world) of the arm posture ``arm_q`` on the self-motion
        data (fingers as last set)."""
        data = self._motion_data
        data.qpos[self._arm_q] = arm_q
        mujoco.mj_kinematics(self.model, data)
        mujoco.mj_comPos(self.model, data)
        rotation = np.array(data.site_xmat[self._site]).reshape(3, 3)
        return np.array(data.site_xpos[self._site]), rotation

    def _site_jacobian(self) -> NDArray[np.float64]:
        """``(6, 7)`` world-frame TCP Jacobian (linear; angular) over the arm joints at the
        self-motion data's posture."""
        jacp = np.zeros((3, self.model.nv))
        jacr = np.zeros((3, self.model.nv))
        mujoco.mj_jacSite(self.model, self._motion_data, jacp, jacr, self._site)
        return np.vstack([jacp, jacr])[:, self._arm_dof]

    def _table_distance(self) -> float:
        """Smallest distance between the hand's collision geoms and the table top, m."""
        data = self.configuration.data
        table = self.model.geom(scene.TABLE_GEOM).id
        best = math.inf
        frame = np.zeros(6)
        for name in robot.HAND_COLLISION_GEOMS:
            gid = self.model.geom(name).id
            best = min(best, mujoco.mj_geomDistance(self.model, data, gid, table, 0.05, frame))
        return best


PROBE_POSITION_TOLERANCE = 0.0015
"""IK position error within which :meth:`_ArmIK.probe` counts a pose as reachable, m."""
PROBE_ROTATION_TOLERANCE = 0.02
"""IK orientation error within which :meth:`_ArmIK.probe` counts a pose as reachable, rad."""
_PROBE_DT = 0.04
SELF_MOTION_TRIGGER = 0.02
"""A probed line falling short by less than this (m) has the self-motion searched too."""
SELF_MOTION_ARCS = (0.5,)
"""Joint-space lengths (rad) of the self-motions :meth:`_ArmIK.plan` tries, in order."""
SELF_MOTION_STEP = 0.05
"""Joint-space step (rad) between the postures of a self-motion path."""
SELF_MOTION_SPEED = 0.8
"""Peak joint speed of :meth:`ArmController.reconfigure`, rad/s."""


@dataclass(frozen=True, eq=False)
class ProbeResult:
    """What :meth:`_ArmIK.probe` found (world frame; nothing simulated moved).

    Attributes:
        reachable: the IK reached the pose within the probe tolerances.
        position_error: remaining TCP position error, m.
        rotation_error: remaining orientation error, rad.
        joints_at_limit: 1-based arm joints that ended at their range (less the margin).
        near_table: the hand ended within 6 mm of the table top.
        arm_q: the IK's arm angles at the end, rad.
        self_motion: ``(k, 7)`` arm postures (rad) the arm goes through first with the tool
            pose held (see :meth:`_ArmIK.plan`), from the start posture to the one the line
            starts from; ``None`` when the line starts from the start posture.
        close_limits: the line reaches only with the joints allowed ``close_margin`` from
            their ranges (the move then keeps that margin).
    """

    reachable: bool
    position_error: float
    rotation_error: float
    joints_at_limit: tuple[int, ...]
    near_table: bool
    arm_q: NDArray[np.float64]
    self_motion: NDArray[np.float64] | None = None
    close_limits: bool = False

    def assist(self) -> str | None:
        """What the move needs beyond the line from the start posture (a phrase), ``None``
        when that line reaches as it is (or the pose is out of reach)."""
        if not self.reachable:
            return None
        if self.self_motion is not None:
            return "after swivelling the elbow with the tool held still"
        if self.close_limits:
            return "with its joints allowed closer to their ranges"
        return None

    def reason(self) -> str | None:
        """Why the pose is out of reach (a sentence), ``None`` when reachable."""
        if self.reachable:
            return None
        causes = []
        if self.joints_at_limit:
            joints = ", ".join(str(j) for j in self.joints_at_limit)
            causes.append(f"joint(s) {joints} at their limits")
        if self.near_table:
            causes.append("the hand against the table")
        why = "; ".join(causes) if causes else "beyond the arm's reach"
        return (
            f"the arm's inverse kinematics stopped {self.position_error * 1000:.1f} mm and "
            f"{math.degrees(self.rotation_error):.1f} deg short of the pose ({why})"
        )


class ArmController:
    """Drives the simulated arm and gripper of one scene (``model``/``data``).

    Positions and rotations are in the world frame. The IK (``ik``) may be shared between
    scenes: it only models the robot and the table.
    """

    def __init__(
        self,
        model: mujoco.MjModel,
        data: mujoco.MjData,
        settings: ControllerSettings | None = None,
        ik: _ArmIK | None = None,
    ) -> None:
        self.settings = settings or ControllerSettings()
        self.model = model
        self.data = data
        self.ik = ik if ik is not None else _ArmIK(self.settings)
        self._arm_qadr = np.array([model.joint(j).qposadr[0] for j in robot.ARM_JOINTS])
        self._arm_dadr = np.array([model.joint(j).dofadr[0] for j in robot.ARM_JOINTS])
        self._finger_qadr = np.array([model.joint(j).qposadr[0] for j in robot.FINGER_JOINTS])
        self._finger_dadr = np.array([model.joint(j).dofadr[0] for j in robot.FINGER_JOINTS])
        self._arm_act = np.array([model.actuator(f"{j}_servo").id for j in robot.ARM_JOINTS])
        self._grip_act = model.actuator(robot.GRIPPER_ACTUATOR).id
        self._site = model.site(robot.TCP_SITE).id
        self.substeps = max(1, round(self.settings.control_dt / model.opt.timestep))
        self.tick_callbacks: list[TickCallback] = []
        """Called after every control tick (e.g. to record video frames or check limits)."""
        self.stop_requested = threading.Event()
        """Set (from any thread) to cut the move in progress short; cleared by each new move."""
        self.move_goal: NDArray[np.float64] | None = None
        """Goal of the latest :meth:`move_linear` (world frame, m), for recordings."""
        self.ik.reset(self.arm_q, self.finger_q)

    # --- measurement -------------------------------------------------------------------
    @property
    def arm_q(self) -> NDArray[np.float64]:
        """Measured arm joint angles, rad."""
        return np.array(self.data.qpos[self._arm_qadr])

    @property
    def finger_q(self) -> NDArray[np.float64]:
        """Measured finger slide positions, m."""
        return np.array(self.data.qpos[self._finger_qadr])

    @property
    def arm_command(self) -> NDArray[np.float64]:
        """Joint angles currently sent to the arm servos, rad."""
        return np.array(self.data.ctrl[self._arm_act])

    def tcp_position(self) -> NDArray[np.float64]:
        """Measured TCP position, world frame, m."""
        return np.array(self.data.site_xpos[self._site])

    def tcp_rotation(self) -> NDArray[np.float64]:
        """Measured TCP orientation, world frame."""
        return np.array(self.data.site_xmat[self._site]).reshape(3, 3)

    # --- set-up --------------------------------------------------------------------------
    def set_posture(self, arm_q: NDArray[np.float64], gripper: float) -> None:
        """Place the arm at ``arm_q`` (rad) with fingers at ``gripper`` (m), at rest, commanded
        to stay there. Does not step physics."""
        self.data.qpos[self._arm_qadr] = arm_q
        self.data.qvel[self._arm_dadr] = 0.0
        self.data.qpos[self._finger_qadr] = gripper
        self.data.qvel[self._finger_dadr] = 0.0
        self.data.ctrl[self._arm_act] = arm_q
        self.data.ctrl[self._grip_act] = gripper
        mujoco.mj_forward(self.model, self.data)
        self.ik.reset(arm_q, self.finger_q)

    # --- stepping ------------------------------------------------------------------------
    def _tick(self) -> None:
        mujoco.mj_step(self.model, self.data, nstep=self.substeps)
        for callback in self.tick_callbacks:
            callback()

    def hold(self, seconds: float) -> int:
        """Step physics for ``seconds`` with the arm servos holding their command; steps taken."""
        ticks = max(0, round(seconds / self.settings.control_dt))
        for _ in range(ticks):
            self._tick()
        return ticks * self.substeps

    def move_linear(
        self,
        position: NDArray[np.float64],
        yaw: float,
        speed: float,
        approach: NDArray[np.float64] | None = None,
        self_motion: NDArray[np.float64] | None = None,
        close_limits: bool = False,
    ) -> MoveOutcome:
        """Move the TCP along a straight line to ``position`` (world, m), the tool's approach
        along ``approach`` (unit vector, default straight down) at ``yaw`` (see
        :func:`tool_frame`).

        The path starts at the IK's current TCP pose, follows a min-jerk profile whose peak
        speed is ``speed`` (m/s) and whose peak rotation rate is at most
        ``settings.max_angular_speed``, then settles until the measured TCP is within the
        position tolerance and still, or ``settings.settle_timeout`` passes.

        ``self_motion`` (``(k, 7)`` arm postures, rad, from :meth:`_ArmIK.plan`) is gone
        through first with the tool held still (:meth:`reconfigure`); the outcome's steps and
        time include it. ``close_limits`` lets the IK take the joints within
        ``settings.close_margin`` of their ranges for this move (``joint_margin`` otherwise),
        as does a move starting from a posture :meth:`_ArmIK.in_close_band` (one a close move
        left behind).
        """
        self.ik.use_close_limits(close_limits or self.ik.in_close_band(self.ik.arm_q))
        try:
            return self._move_linear(position, yaw, speed, approach, self_motion)
        finally:
            self.ik.use_close_limits(False)

    def _move_linear(
        self,
        position: NDArray[np.float64],
        yaw: float,
        speed: float,
        approach: NDArray[np.float64] | None,
        self_motion: NDArray[np.float64] | None,
    ) -> MoveOutcome:
        """:meth:`move_linear` with the IK's limits as they are."""
        s = self.settings
        self.move_goal = np.array(position, dtype=float)
        start_time = self.data.time
        self.stop_requested.clear()
        moved = self_motion is None or len(self_motion) < 2 or self.reconfigure(self_motion)
        if not moved:
            return self._halted(start_time, position)
        start_pos = self.ik.tcp_position()
        start_rot = mink.SO3.from_matrix(self.ik.tcp_rotation())
        final_rot = tool_rotation(yaw, approach)
        end_rot = mink.SO3.from_matrix(final_rot)
        rot_delta = (start_rot.inverse() @ end_rot).log()
        distance = float(np.linalg.norm(position - start_pos))
        duration = max(
            1.875 * distance / speed,
            1.875 * float(np.linalg.norm(rot_delta)) / s.max_angular_speed,
            s.control_dt,
        )
        ticks = math.ceil(duration / s.control_dt)
        ik_error = 0.0
        stuck = 0
        for k in range(1, ticks + 1):
            if self.stop_requested.is_set():
                return self._halted(start_time, position)
            p = min_jerk(k / ticks)
            target_pos = start_pos + p * (position - start_pos)
            target_rot = (start_rot @ mink.SO3.exp(p * rot_delta)).as_matrix()
            ik_error = self.ik.solve(target_pos, target_rot, self.finger_q)
            self.data.ctrl[self._arm_act] = self.ik.arm_q
            previous = self.tcp_position()
            self._tick()
            stuck = stuck + 1 if self._lagging_still(previous) else 0
            if stuck >= s.blocked_ticks:
                return self._blocked(start_time, position)

        settle_ticks = math.ceil(s.settle_timeout / s.control_dt)
        error = float(np.linalg.norm(self.tcp_position() - position))
        for _ in range(settle_ticks):
            if ik_error > s.ik_tolerance * 10:
                ik_error = self.ik.solve(position, final_rot, self.finger_q)
                self.data.ctrl[self._arm_act] = self.ik.arm_q
            previous = self.tcp_position()
            self._tick()
            error = float(np.linalg.norm(self.tcp_position() - position))
            tcp_speed = float(np.linalg.norm(self.tcp_position() - previous)) / s.control_dt
            if error <= s.position_tolerance and tcp_speed <= s.settle_speed:
                break
            stuck = stuck + 1 if self._lagging_still(previous) else 0
            if stuck >= s.blocked_ticks and ik_error <= s.position_tolerance:
                return self._blocked(start_time, position)
        reached = error <= s.position_tolerance
        reason = None
        if not reached:
            if ik_error > s.position_tolerance:
                reason = (
                    f"the arm cannot reach the target: inverse kinematics stopped "
                    f"{ik_error * 1000:.1f} mm short (joint limits or the table in the way)"
                )
            else:
                reason = (
                    f"the tool was blocked {error * 1000:.1f} mm short of the target "
                    f"(contact with an object or the table)"
                )
        steps = round((self.data.time - start_time) / self.model.opt.timestep)
        return MoveOutcome(
            reached=reached,
            position=self.tcp_position(),
            error=error,
            ik_error=ik_error,
            steps=steps,
            sim_time=float(self.data.time - start_time),
            reason=reason,
            blocked=not reached and ik_error <= s.position_tolerance,
        )

    def reconfigure(self, path: NDArray[np.float64]) -> bool:
        """Take the arm through the postures ``path`` (``(k, 7)`` rad, ``path[0]`` the IK's
        current one; consecutive postures close, e.g. a self-motion of
        :meth:`_ArmIK.self_motion_path`, along which the tool pose stays fixed).

        The joints follow the path's joint-space polyline with a min-jerk profile whose peak
        joint speed is ``SELF_MOTION_SPEED`` rad/s; then the arm settles (measured joints
        within 2 mrad of the last posture, at most 0.5 s). The IK ends at ``path[-1]``.
        Returns ``False`` when :attr:`stop_requested` cut it short (the arm then holds where
        it is and the IK restarts from the measured joints).
        """
        s = self.settings
        postures = np.asarray(path, dtype=float)
        lengths = np.max(np.abs(np.diff(postures, axis=0)), axis=1)
        along = np.concatenate([[0.0], np.cumsum(lengths)])
        total = float(along[-1])
        ticks = max(1, math.ceil(1.875 * total / SELF_MOTION_SPEED / s.control_dt))
        finger_q = self.finger_q
        for k in range(1, ticks + 1):
            if self.stop_requested.is_set():
                self.ik.sync(self.arm_q, self.finger_q)
                return False
            at = min_jerk(k / ticks) * total
            i = min(int(np.searchsorted(along, at, side="right")) - 1, len(lengths) - 1)
            frac = 0.0 if lengths[i] <= 0.0 else (at - along[i]) / lengths[i]
            command = postures[i] + min(max(frac, 0.0), 1.0) * (postures[i + 1] - postures[i])
            self.data.ctrl[self._arm_act] = command
            self._tick()
        self.data.ctrl[self._arm_act] = postures[-1]
        self.ik.sync(postures[-1], finger_q)
        for _ in range(math.ceil(0.5 / s.control_dt)):
            if float(np.max(np.abs(self.arm_q - postures[-1]))) <= 2e-3:
                break
            self._tick()
        return True

    def _lagging_still(self, previous: NDArray[np.float64]) -> bool:
        """The TCP stood (almost) still over the last tick while the IK's TCP is ahead of it."""
        s = self.settings
        here = self.tcp_position()
        speed = float(np.linalg.norm(here - previous)) / s.control_dt
        lag = float(np.linalg.norm(here - self.ik.tcp_position()))
        return speed <= s.settle_speed and lag > s.blocked_lag

    def _blocked(self, start_time: float, position: NDArray[np.float64]) -> MoveOutcome:
        """Stop a move whose tool is held back by contact: the servos take the measured joint
        angles as their command (the IK restarts from them), so the arm holds where it is."""
        q = self.arm_q
        self.data.ctrl[self._arm_act] = q
        self.ik.sync(q, self.finger_q)
        self._tick()
        error = float(np.linalg.norm(self.tcp_position() - position))
        steps = round((self.data.time - start_time) / self.model.opt.timestep)
        return MoveOutcome(
            reached=False,
            position=self.tcp_position(),
            error=error,
            ik_error=0.0,
            steps=steps,
            sim_time=float(self.data.time - start_time),
            reason=(
                f"the tool was blocked {error * 1000:.1f} mm short of the target "
                "(contact with an object or the table)"
            ),
            blocked=True,
        )

    def _halted(self, start_time: float, goal: NDArray[np.float64]) -> MoveOutcome:
        """Hold where the arm is now (after :attr:`stop_requested`): the servos take the
        measured joint angles as their command. ``error`` is the distance left to ``goal``
        (world frame, m), as for any other move."""
        self.data.ctrl[self._arm_act] = self.arm_q
        self._tick()
        steps = round((self.data.time - start_time) / self.model.opt.timestep)
        return MoveOutcome(
            reached=False,
            position=self.tcp_position(),
            error=float(np.linalg.norm(self.tcp_position() - goal)),
            ik_error=0.0,
            steps=steps,
            sim_time=float(self.data.time - start_time),
            reason="stopped",
        )

    def actuate_gripper(self, target: float, timeout: float = 2.0) -> int:
        """Drive the fingers towards ``target`` (slide position, m) until they stop; steps taken.

        The fingers count as stopped when their speed stays below 1 mm/s for 5 ticks (after at
        least 0.1 s), e.g. at the target or blocked by a grasped object.
        """
        self.data.ctrl[self._grip_act] = target
        still = 0
        ticks = 0
        max_ticks = math.ceil(timeout / self.settings.control_dt)
        min_ticks = math.ceil(0.1 / self.settings.control_dt)
        while ticks < max_ticks:
            self._tick()
            ticks += 1
            finger_speed = float(np.max(np.abs(self.data.qvel[self._finger_dadr])))
            still = still + 1 if finger_speed < 1e-3 else 0
            if ticks >= min_ticks and still >= 5:
                break
        return ticks * self.substeps
