"""What a simulated task is: layout, randomisation, success, instructions and its oracle.

A task is kept apart from the robot and the scene it is put into (as in dm_control's composer):
it only says which objects to add for an episode, where, when the episode is solved, and how a
script that reads ground truth solves it (:meth:`Task.solve`).

Frames: tasks lay objects out in the **world frame**, relative to the workspace centre on the
table top (``hammr.sim.scene.WORKSPACE_CENTRE``); z is up, metres, radians. The backend converts
to the robot base frame for everything it hands to agents.
"""

from __future__ import annotations

import abc
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, ClassVar, Protocol

import numpy as np
from numpy.typing import NDArray

from hammr.backend import ObjectDescription
from hammr.sim.parts import Body
from hammr.sim.randomize import Randomizer

if TYPE_CHECKING:
    from hammr.sim.scripted import ScriptedRun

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
        body: body name; the body origin is the centre of the object's bounding box.
        kind: ``"cube"``, ``"sphere"``, ``"button"``, ``"bin"``, ``"rubbish"``, ``"tomato"``,
            ``"plate"`` or ``"zone"`` (a non-physical marker).
        color: RLBench colour name (``hammr.colors``), or ``None`` where it has none.
        size: ``(3,)`` actual full extents of the bounding box in the body frame, metres (the
            randomised values in a randomised world).
        visible: whether cameras see it (a zone marker may be invisible).
        rgb: the actual linear RGB of its main geom (a shade of ``color`` when randomised),
            or ``None`` when not recorded.
    """

    body: str
    kind: str
    color: str | None
    size: tuple[float, float, float]
    visible: bool = True
    rgb: tuple[float, float, float] | None = None


@dataclass(frozen=True)
class Layout:
    """One episode's objects.

    Attributes:
        bodies: the objects as data (:class:`hammr.sim.parts.Body`), added to the scene's
            ``MjSpec`` under the world body (world frame).
        objects: semantic role -> object, e.g. ``{"target": SceneObject("block0", "cube",
            "red", (0.05, 0.05, 0.05)), "distractor0": ...}``; the evaluation interface reports
            ground truth under these roles.
        info: task internals for success checks and oracles (e.g. the lift-zone centre), with
            the actual (possibly randomised) sizes the checks need.
        initial_joints: initial positions of non-free joints in the layout (joint -> value).
        xml, assets: raw MJCF elements for ``<worldbody>`` and ``<asset>``, for a task of one's
            own written as MJCF (hammr's tasks leave them empty).
    """

    bodies: tuple[Body, ...] = ()
    objects: Mapping[str, SceneObject] = field(default_factory=dict)
    info: Mapping[str, object] = field(default_factory=dict)
    initial_joints: Mapping[str, float] = field(default_factory=dict)
    xml: str = ""
    assets: str = ""


class Task(abc.ABC):
    """Base class of a simulated task. One subclass per module, registered by name
    (:func:`hammr.sim.tasks.register`)."""

    name: ClassVar[str]
    """Canonical snake_case name, e.g. ``"pick_and_lift"``."""
    aliases: ClassVar[tuple[str, ...]] = ()
    """Other accepted names, e.g. RLBench's class name ``"PickAndLift"``."""
    num_variations: ClassVar[int]
    in_view: ClassVar[tuple[str, ...]] = ()
    """Roles (keys of ``Layout.objects``) that some camera must see at the start: a layout
    where none does is drawn again (``hammr.sim.visibility``)."""

    @abc.abstractmethod
    def parameters(self, variation: int) -> dict[str, object]:
        """The variation's parameters, e.g. ``{"color": "red"}``."""

    @abc.abstractmethod
    def descriptions(self, variation: int) -> tuple[str, ...]:
        """Natural-language instructions for the variation, several phrasings."""

    def objects(self, variation: int) -> tuple[ObjectDescription, ...]:
        """Nominal descriptions of the variation's objects, as a task description gives them
        (never the randomised actual values); reported in ``TaskInfo.objects``."""
        return ()

    @abc.abstractmethod
    def sample(
        self, rng: np.random.Generator, variation: int, randomizer: Randomizer | None = None
    ) -> Layout:
        """Lay out one episode. Must be a pure function of ``rng``'s state, ``variation`` and
        the randomiser's state. ``randomizer`` draws the actual sizes and colours (``None``:
        the nominal ones); positions come from ``rng`` alone."""

    @abc.abstractmethod
    def success(self, world: World, layout: Layout) -> bool:
        """Whether the episode laid out as ``layout`` is solved in ``world`` now."""

    @abc.abstractmethod
    def solve(self, run: ScriptedRun) -> None:
        """The scripted oracle: solve the loaded episode reading ground truth (``run.truth()``,
        base frame) and moving only through ``run`` (:mod:`hammr.sim.scripted`), which proves
        the task solvable with this robot and physics. It need not check success (the run asks
        the scorer after every action); a step that cannot be carried out is a note in
        ``run.notes`` or a :class:`~hammr.errors.HammrError`, which ends the script."""
