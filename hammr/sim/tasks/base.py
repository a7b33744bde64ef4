"""What a simulated task is: layout, randomisation, success and instructions.

A task is kept apart from the robot and the scene it is put into (as in dm_control's composer):
it only says which objects to add for an episode, where, and when the episode is solved.

Frames: tasks lay objects out in the **world frame**, relative to the workspace centre on the
table top (``hammr.sim.scene.WORKSPACE_CENTRE``); z is up, metres, radians. The backend converts
to the robot base frame for everything it hands to agents.
"""

from __future__ import annotations

import abc
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import ClassVar, Protocol

import numpy as np
from numpy.typing import NDArray

__all__ = ["Layout", "SceneObject", "Task", "World"]


class World(Protocol):
    """Read-only view of the simulated world that success checks may use (world frame)."""

    @property
    def table_height(self) -> float:
        """Height of the table top above the world origin, metres."""
        ...

    def body_position(self, body: str) -> NDArray[np.float64]:
        """``(3,)`` world position of a body's origin, metres."""
        ...

    def body_rotation(self, body: str) -> NDArray[np.float64]:
        """``(3, 3)`` world orientation of a body."""
        ...

    def joint_position(self, joint: str) -> float:
        """Position of a 1-DoF joint (m for slides, rad for hinges)."""
        ...

    def tool_position(self) -> NDArray[np.float64]:
        """``(3,)`` world position of the tool centre point, metres."""
        ...

    def is_held(self, body: str) -> bool:
        """Whether ``body`` is grasped: touched by both fingers with the gripper closed on it."""
        ...

    def holding_anything(self) -> bool:
        """Whether any object is grasped."""
        ...


@dataclass(frozen=True)
class SceneObject:
    """Ground-truth description of one object a layout adds (for evaluation only).

    Attributes:
        body: MJCF body name; the body origin is the centre of the object's bounding box.
        kind: ``"cube"``, ``"sphere"``, ``"button"``, ``"bin"``, ``"rubbish"``, ``"tomato"``,
            ``"plate"`` or ``"zone"`` (a non-physical marker).
        color: RLBench colour name (``hammr.colors``), or ``None`` where it has none.
        size: ``(3,)`` full extents of the bounding box in the body frame, metres.
        visible: whether cameras see it (a zone marker may be invisible).
    """

    body: str
    kind: str
    color: str | None
    size: tuple[float, float, float]
    visible: bool = True


@dataclass(frozen=True)
class Layout:
    """One episode's objects.

    Attributes:
        xml: MJCF elements to insert inside ``<worldbody>`` (bodies, free joints, geoms, sites).
        assets: MJCF elements to insert inside ``<asset>`` (meshes, materials); may be empty.
        objects: semantic role -> object, e.g. ``{"target": SceneObject("block0", "cube",
            "red", (0.05, 0.05, 0.05)), "distractor0": ...}``; the evaluation interface reports
            ground truth under these roles.
        info: task internals for success checks and oracles (e.g. the lift-zone centre).
        initial_joints: initial positions of non-free joints in the layout (joint -> value).
    """

    xml: str
    assets: str = ""
    objects: Mapping[str, SceneObject] = field(default_factory=dict)
    info: Mapping[str, object] = field(default_factory=dict)
    initial_joints: Mapping[str, float] = field(default_factory=dict)


class Task(abc.ABC):
    """Base class of the five RLBench-style tasks. One subclass per file in this package."""

    name: ClassVar[str]
    """Canonical snake_case name, e.g. ``"pick_and_lift"``."""
    aliases: ClassVar[tuple[str, ...]] = ()
    """Other accepted names, e.g. RLBench's class name ``"PickAndLift"``."""
    num_variations: ClassVar[int]

    @abc.abstractmethod
    def parameters(self, variation: int) -> dict[str, object]:
        """The variation's parameters, e.g. ``{"color": "red"}``."""

    @abc.abstractmethod
    def descriptions(self, variation: int) -> tuple[str, ...]:
        """Natural-language instructions for the variation, several phrasings."""

    @abc.abstractmethod
    def sample(self, rng: np.random.Generator, variation: int) -> Layout:
        """Lay out one episode. Must be a pure function of ``rng``'s state and ``variation``."""

    @abc.abstractmethod
    def success(self, world: World, layout: Layout) -> bool:
        """Whether the episode laid out as ``layout`` is solved in ``world`` now."""
