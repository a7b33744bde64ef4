"""Whether a straight move of the simulated arm reaches, asked of its IK on a model of its own.

The answers :meth:`hammr.sim.backend.MujocoBackend.reachable` gives and the checks its moves run
first: nothing in the simulation moves. Targets are in the robot base frame, metres; yaws in
radians; approaches unit vectors in the base frame.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from hammr.backend import Reachability
from hammr.errors import InvalidInputError
from hammr.sim import robot, scene
from hammr.sim.arm_ik import ArmIK, ControllerSettings, ProbeResult
from hammr.sim.episode import Episode
from hammr.sim.tool_pose import nearest_yaw, tool_rotation, tool_yaw
from hammr.sim.workspace import TILTED_REACH, Workspace

__all__ = ["NEAR_INNER", "ReachProbe"]

NEAR_INNER = 0.05
"""How far beyond the top-down workspace's inner sphere (m) a downward move, though inside the
workspace, runs the reach search of a tilted one (it is never refused there)."""


class ReachProbe:
    """The arm's inverse kinematics on a model of its own (``settings``: the controller's
    tuning), answering for the posture of an episode's arm (home when none is loaded)."""

    def __init__(self, settings: ControllerSettings) -> None:
        self.ik = ArmIK(settings)
        """The IK the answers come from, on a model of its own."""

    @staticmethod
    def searched(
        target: NDArray[np.float64], direction: NDArray[np.float64], workspace: Workspace
    ) -> bool:
        """Whether a move to ``target`` (base frame, m) along ``direction`` runs the search of
        :meth:`ArmIK.plan`: tilted, outside the top-down ``workspace``, or within
        ``NEAR_INNER`` of its inner sphere (where the arm folds)."""
        if float(direction[2]) > -1.0 + 1e-12 or workspace.violations(target):
            return True
        ws = workspace
        return float(np.linalg.norm(target - ws.inner_centre)) < ws.inner_radius + NEAR_INNER

    def probe(
        self,
        episode: Episode | None,
        target: NDArray[np.float64],
        yaw: float | None,
        approach: NDArray[np.float64],
        *,
        swivel: bool = False,
    ) -> tuple[Reachability, ProbeResult | None]:
        """IK probe of a straight move to ``target`` (base frame) from the current posture,
        and with ``swivel`` the searches of :meth:`ArmIK.plan` too where that line falls just
        short: the answer, and the probe's result (``None`` outside the tilted reach)."""
        outside = TILTED_REACH.violation(target)
        if outside is not None:
            return Reachability(False, f"outside the arm's reach at any tilt: {outside}"), None
        result = self._plan(episode, target, yaw, approach, swivel)
        return Reachability(result.reachable, result.reason(), result.assist()), result

    def _plan(
        self,
        episode: Episode | None,
        target: NDArray[np.float64],
        yaw: float | None,
        approach: NDArray[np.float64],
        swivel: bool,
    ) -> ProbeResult:
        """:meth:`ArmIK.probe` (``swivel`` false) or :meth:`ArmIK.plan` (true) of a straight
        move to ``target`` (base frame, inside ``TILTED_REACH``) from the current posture."""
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
        search = self.ik.plan if swivel else self.ik.probe
        return search(start_q, finger_q, target + scene.ROBOT_BASE_POS, rotation)
