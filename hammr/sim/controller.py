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
perpendicular to the approach (:func:`hammr.tool_frame.tool_frame`; the MJCF tool site's
convention is :mod:`hammr.sim.tool_pose`). The IK itself, and whether a move reaches, is
:mod:`hammr.sim.arm_ik`; the names this module used to hold stay importable from it.
"""

from __future__ import annotations

import math
import threading
from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING

import mujoco
import numpy as np
from numpy.typing import NDArray

from hammr.sim import robot
from hammr.sim.arm_ik import ArmIK, ControllerSettings, ProbeResult
from hammr.sim.lazy import lazy_module
from hammr.sim.tool_pose import nearest_yaw, site_to_tool, tilt_of, tool_rotation, tool_yaw
from hammr.tool_frame import DOWN, tool_frame

if TYPE_CHECKING:
    import mink
else:  # imported when the first task's IK is built, not when a server starts
    mink = lazy_module("mink")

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

TickCallback = Callable[[], None]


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


SELF_MOTION_SPEED = 0.8
"""Peak joint speed of :meth:`ArmController.reconfigure`, rad/s."""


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
        ik: ArmIK | None = None,
    ) -> None:
        self.settings = settings or ControllerSettings()
        self.model = model
        self.data = data
        self.ik = ik if ik is not None else ArmIK(self.settings)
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

        ``self_motion`` (``(k, 7)`` arm postures, rad, from :meth:`ArmIK.plan`) is gone
        through first with the tool held still (:meth:`reconfigure`); the outcome's steps and
        time include it. ``close_limits`` lets the IK take the joints within
        ``settings.close_margin`` of their ranges for this move (``joint_margin`` otherwise),
        as does a move starting from a posture :meth:`ArmIK.in_close_band` (one a close move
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
        :meth:`ArmIK.self_motion_path`, along which the tool pose stays fixed).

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
