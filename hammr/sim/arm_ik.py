"""The arm's own inverse kinematics: mink differential IK on a robot + table model.

:class:`ArmIK` follows the controller's path targets tick by tick, and answers without moving
anything whether a straight move reaches (:meth:`ArmIK.probe`), searching the arm's self-motion
near the base where the line falls just short (:meth:`ArmIK.plan`). :class:`ControllerSettings`
is the tuning the IK and the controller share.

Frames: targets are tool-centre-point poses in the **world** frame (metres; the base's axes);
joint angles in radians.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import TYPE_CHECKING

import mujoco
import numpy as np
from numpy.typing import NDArray

from hammr.sim import robot, scene
from hammr.sim.lazy import lazy_module

if TYPE_CHECKING:
    import mink
else:  # imported when the first task's IK is built, not when a server starts
    mink = lazy_module("mink")

__all__ = [
    "PROBE_POSITION_TOLERANCE",
    "PROBE_ROTATION_TOLERANCE",
    "SELF_MOTION_ARCS",
    "SELF_MOTION_STEP",
    "SELF_MOTION_TRIGGER",
    "ArmIK",
    "ControllerSettings",
    "ProbeResult",
]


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
            to their ranges (:meth:`ArmIK.plan`, the last resort near the base), rad.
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


class ArmIK:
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
"""IK position error within which :meth:`ArmIK.probe` counts a pose as reachable, m."""
PROBE_ROTATION_TOLERANCE = 0.02
"""IK orientation error within which :meth:`ArmIK.probe` counts a pose as reachable, rad."""
_PROBE_DT = 0.04
SELF_MOTION_TRIGGER = 0.02
"""A probed line falling short by less than this (m) has the self-motion searched too."""
SELF_MOTION_ARCS = (0.5,)
"""Joint-space lengths (rad) of the self-motions :meth:`ArmIK.plan` tries, in order."""
SELF_MOTION_STEP = 0.05
"""Joint-space step (rad) between the postures of a self-motion path."""


@dataclass(frozen=True, eq=False)
class ProbeResult:
    """What :meth:`ArmIK.probe` found (world frame; nothing simulated moved).

    Attributes:
        reachable: the IK reached the pose within the probe tolerances.
        position_error: remaining TCP position error, m.
        rotation_error: remaining orientation error, rad.
        joints_at_limit: 1-based arm joints that ended at their range (less the margin).
        near_table: the hand ended within 6 mm of the table top.
        arm_q: the IK's arm angles at the end, rad.
        self_motion: ``(k, 7)`` arm postures (rad) the arm goes through first with the tool
            pose held (see :meth:`ArmIK.plan`), from the start posture to the one the line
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
