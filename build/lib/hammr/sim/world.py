"""A read-only view of the simulated world for success checks (the ``World`` protocol).

Everything here is in the **world** frame (z up, metres, radians), as task layouts are.

Two notions of a grasp, kept apart:

* :meth:`SimWorld.fingers_holding` is what the robot *reports* (``RobotState.holding``,
  ``GripperResult.holding``), judged as a real gripper judges it: commanded closed, the fingers
  have stopped short of fully closed, and the actuator still pushes them closed. It reads only
  finger positions, speeds and the actuator force, never contacts.
* :meth:`SimWorld.is_held` / :meth:`SimWorld.held_bodies` are ground truth for **scoring**: a
  body is held when both fingers touch it (any geom of the body or of its child bodies) while
  the gripper is commanded closed.
"""

from __future__ import annotations

from functools import cached_property

import mujoco
import numpy as np
from numpy.typing import NDArray

from hammr.errors import InvalidInputError
from hammr.sim import robot, scene

__all__ = ["HOLD_MAX_FINGER_SPEED", "HOLD_MIN_FORCE", "HOLD_MIN_OPENING", "SimWorld"]

HOLD_MIN_OPENING = 0.002
"""Pads this far apart or more (m) have stopped short of fully closed (closing on nothing
brings them within 1-2 mm)."""
HOLD_MIN_FORCE = 1.5
"""Least closing force of the gripper actuator (N) that counts as still pushing."""
HOLD_MAX_FINGER_SPEED = 0.02
"""Fingers slower than this (m/s, each slide) have stopped."""


class SimWorld:
    """The ``hammr.sim.tasks.base.World`` of one scene (``model``/``data``)."""

    def __init__(self, model: mujoco.MjModel, data: mujoco.MjData) -> None:
        self.model = model
        self.data = data
        self._left = model.body(robot.LEFT_FINGER_BODY).id
        self._right = model.body(robot.RIGHT_FINGER_BODY).id
        self._site = model.site(robot.TCP_SITE).id
        self._grip_act = model.actuator(robot.GRIPPER_ACTUATOR).id
        self._left_pad = model.geom(robot.LEFT_PAD_GEOM).id
        self._right_pad = model.geom(robot.RIGHT_PAD_GEOM).id
        self._finger_dofs = [int(model.joint(j).dofadr[0]) for j in robot.FINGER_JOINTS]
        self._ignored_roots = {0, model.body("panda_link0").id, model.body("table").id}

    @property
    def table_height(self) -> float:
        """Height of the table top above the world origin, metres."""
        return scene.TABLE_HEIGHT

    def _body_id(self, body: str) -> int:
        try:
            return int(self.model.body(body).id)
        except KeyError:
            raise InvalidInputError(
                f"There is no body named {body!r} in the scene; use a body of the task layout."
            ) from None

    def body_position(self, body: str) -> NDArray[np.float64]:
        """``(3,)`` world position of a body's origin, metres."""
        return np.array(self.data.xpos[self._body_id(body)])

    def body_rotation(self, body: str) -> NDArray[np.float64]:
        """``(3, 3)`` world orientation of a body."""
        return np.array(self.data.xmat[self._body_id(body)]).reshape(3, 3)

    def joint_position(self, joint: str) -> float:
        """Position of a 1-DoF joint (m for slides, rad for hinges)."""
        try:
            j = self.model.joint(joint)
        except KeyError:
            raise InvalidInputError(
                f"There is no joint named {joint!r} in the scene; use a joint of the task layout."
            ) from None
        if int(self.model.jnt_type[j.id]) not in (
            int(mujoco.mjtJoint.mjJNT_HINGE),
            int(mujoco.mjtJoint.mjJNT_SLIDE),
        ):
            raise InvalidInputError(
                f"Joint {joint!r} is not a hinge or slide; only 1-DoF joints have one position."
            )
        return float(self.data.qpos[j.qposadr[0]])

    def tool_position(self) -> NDArray[np.float64]:
        """``(3,)`` world position of the tool centre point, metres."""
        return np.array(self.data.site_xpos[self._site])

    def pad_opening(self) -> float:
        """Measured distance between the inner faces of the two finger pads, metres."""
        a = self.data.geom_xpos[self._left_pad]
        b = self.data.geom_xpos[self._right_pad]
        half = float(
            self.model.geom_size[self._left_pad][1] + self.model.geom_size[self._right_pad][1]
        )
        return max(0.0, float(np.linalg.norm(a - b)) - half)

    @cached_property
    def _ancestors(self) -> list[set[int]]:
        parents = self.model.body_parentid
        chains: list[set[int]] = []
        for b in range(self.model.nbody):
            chain = {b}
            while b != 0:
                b = int(parents[b])
                chain.add(b)
            chains.append(chain)
        return chains

    def _finger_contacts(self) -> tuple[set[int], set[int]]:
        """Bodies (ids) in contact with the left and with the right finger."""
        left: set[int] = set()
        right: set[int] = set()
        body_of = self.model.geom_bodyid
        for i in range(self.data.ncon):
            contact = self.data.contact[i]
            if contact.dist > 1e-4:
                continue
            b1, b2 = int(body_of[contact.geom1]), int(body_of[contact.geom2])
            for finger, other in ((b1, b2), (b2, b1)):
                if finger == self._left:
                    left.add(other)
                elif finger == self._right:
                    right.add(other)
        return left, right

    def _closed(self) -> bool:
        return bool(self.data.ctrl[self._grip_act] < robot.GRIPPER_OPEN / 2)

    def gripper_force(self) -> float:
        """Closing force the gripper actuator applies now, N (positive closes)."""
        return -float(self.data.actuator_force[self._grip_act])

    def fingers_holding(self) -> bool:
        """Whether the gripper reports a grasp, as a real one would: commanded closed, fingers
        stopped short of fully closed (pad opening at least :data:`HOLD_MIN_OPENING`), and the
        actuator still pushing (at least :data:`HOLD_MIN_FORCE`). No contacts are read."""
        if not self._closed():
            return False
        speeds = np.abs(self.data.qvel[self._finger_dofs])
        return bool(
            self.pad_opening() >= HOLD_MIN_OPENING
            and self.gripper_force() >= HOLD_MIN_FORCE
            and float(np.max(speeds)) <= HOLD_MAX_FINGER_SPEED
        )

    def is_held(self, body: str) -> bool:
        """Whether ``body`` (or a child of it) is touched by both fingers, gripper closed."""
        target = self._body_id(body)
        if not self._closed():
            return False
        left, right = self._finger_contacts()
        ancestors = self._ancestors
        touches_left = any(target in ancestors[b] for b in left)
        touches_right = any(target in ancestors[b] for b in right)
        return touches_left and touches_right

    def held_bodies(self) -> set[str]:
        """Names of the top-level bodies (children of the world) currently held."""
        if not self._closed():
            return set()
        left, right = self._finger_contacts()
        roots = self.model.body_rootid
        both = {int(roots[b]) for b in left} & {int(roots[b]) for b in right}
        both -= self._ignored_roots
        return {self.model.body(b).name for b in both}

    def holding_anything(self) -> bool:
        """Whether any object is grasped (contacts; ground truth for scoring)."""
        return bool(self.held_bodies())
