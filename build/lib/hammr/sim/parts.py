"""Scene objects as data: bodies, geoms and joints that a ``mujoco.MjSpec`` is built from.

A task describes its objects with these frozen values (sizes, colours, poses, physics); the
scene adds them to its ``MjSpec`` with :func:`add_body`. Randomising an object is replacing
values (``dataclasses.replace``), never editing MJCF text.

Frames and units: a body's ``pos`` and ``quat`` are in its parent's frame (the world frame for
a layout's top-level bodies: z up, metres); a geom's or joint's are in its body's frame.
Quaternions are ``(w, x, y, z)``. Geom ``size`` follows MuJoCo: half extents for a box and an
ellipsoid, ``(radius, 0, 0)`` for a sphere, ``(radius, half height, 0)`` for a cylinder.
Masses are kg, stiffness N/m, damping N s/m. Colours are linear RGBA in ``[0, 1]``.

Every collidable geom gets the contact settings seen to give stable friction grasps
(``condim 4``, ``solref 0.01 1``, ``solimp 0.95 0.99 0.001``, sliding friction 1).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import mujoco

__all__ = ["Body", "Geom", "Joint", "add_body"]

GeomType = Literal["box", "sphere", "cylinder", "ellipsoid", "capsule"]
JointType = Literal["free", "slide", "hinge"]

_GEOM_TYPES: dict[str, mujoco.mjtGeom] = {
    "box": mujoco.mjtGeom.mjGEOM_BOX,
    "sphere": mujoco.mjtGeom.mjGEOM_SPHERE,
    "cylinder": mujoco.mjtGeom.mjGEOM_CYLINDER,
    "ellipsoid": mujoco.mjtGeom.mjGEOM_ELLIPSOID,
    "capsule": mujoco.mjtGeom.mjGEOM_CAPSULE,
}
_JOINT_TYPES: dict[str, mujoco.mjtJoint] = {
    "slide": mujoco.mjtJoint.mjJNT_SLIDE,
    "hinge": mujoco.mjtJoint.mjJNT_HINGE,
}
_SOLREF = (0.01, 1.0)
_SOLIMP = (0.95, 0.99, 0.001, 0.5, 2.0)
_FRICTION = (1.0, 0.005, 0.0001)

Vec3 = tuple[float, float, float]
Quat = tuple[float, float, float, float]


@dataclass(frozen=True)
class Geom:
    """One geom of a body.

    Attributes:
        name: geom name (unique in the scene), or ``None``.
        type: ``"box"``, ``"sphere"``, ``"cylinder"``, ``"ellipsoid"`` or ``"capsule"``.
        size: MuJoCo size (half extents / radius / radius and half height), metres.
        rgba: colour and opacity in ``[0, 1]``.
        pos, quat: pose in the body frame.
        mass: kg, or ``None`` for MuJoCo's default density (1000 kg/m^3).
        collide: whether it touches other geoms (with the grasp contact settings).
        group: render group; 0-2 are shown by default, 3 is hidden (collision-only shapes).
    """

    name: str | None
    type: GeomType
    size: Vec3
    rgba: tuple[float, float, float, float] = (1.0, 1.0, 1.0, 1.0)
    pos: Vec3 = (0.0, 0.0, 0.0)
    quat: Quat = (1.0, 0.0, 0.0, 0.0)
    mass: float | None = None
    collide: bool = True
    group: int = 0


@dataclass(frozen=True)
class Joint:
    """One joint of a body.

    Attributes:
        name: joint name (unique in the scene).
        type: ``"free"`` (6-DoF), ``"slide"`` (metres) or ``"hinge"`` (radians).
        axis: joint axis in the body frame (slide and hinge).
        range: ``(low, high)`` limits, or ``None`` for none.
        stiffness: spring stiffness towards ``springref``; damping: joint damping.
    """

    name: str
    type: JointType = "free"
    axis: Vec3 = (0.0, 0.0, 1.0)
    range: tuple[float, float] | None = None
    stiffness: float = 0.0
    springref: float = 0.0
    damping: float = 0.0


@dataclass(frozen=True)
class Body:
    """A body with its geoms, joints and child bodies.

    Attributes:
        name: body name (unique in the scene); its origin is the object's bounding-box centre
            for the tasks' objects.
        pos, quat: pose in the parent's frame.
        geoms, joints, children: what it holds.
        gravcomp: gravity compensation (1 cancels gravity on this body).
    """

    name: str
    pos: Vec3
    quat: Quat = (1.0, 0.0, 0.0, 0.0)
    geoms: tuple[Geom, ...] = ()
    joints: tuple[Joint, ...] = ()
    children: tuple[Body, ...] = ()
    gravcomp: float = 0.0

    def find(self, name: str) -> Body | None:
        """This body or the descendant called ``name``, or ``None``."""
        if self.name == name:
            return self
        for child in self.children:
            found = child.find(name)
            if found is not None:
                return found
        return None


def _add_geom(body: mujoco.MjsBody, geom: Geom) -> None:
    kwargs: dict[str, object] = {
        "type": _GEOM_TYPES[geom.type],
        "size": list(geom.size),
        "rgba": list(geom.rgba),
        "pos": list(geom.pos),
        "quat": list(geom.quat),
        "group": int(geom.group),
    }
    if geom.name is not None:
        kwargs["name"] = geom.name
    if geom.mass is not None:
        kwargs["mass"] = float(geom.mass)
    if geom.collide:
        kwargs.update(
            condim=4, solref=list(_SOLREF), solimp=list(_SOLIMP), friction=list(_FRICTION)
        )
    else:
        kwargs.update(contype=0, conaffinity=0)
    body.add_geom(**kwargs)


def _add_joint(body: mujoco.MjsBody, joint: Joint) -> None:
    if joint.type == "free":
        body.add_freejoint(name=joint.name)
        return
    kwargs: dict[str, object] = {
        "name": joint.name,
        "type": _JOINT_TYPES[joint.type],
        "axis": list(joint.axis),
        "stiffness": float(joint.stiffness),
        "springref": float(joint.springref),
        "damping": float(joint.damping),
    }
    if joint.range is not None:
        kwargs["range"] = list(joint.range)
        kwargs["limited"] = mujoco.mjtLimited.mjLIMITED_TRUE
    body.add_joint(**kwargs)


def add_body(parent: mujoco.MjsBody, body: Body) -> mujoco.MjsBody:
    """Add ``body`` (with its geoms, joints and children) under ``parent``; returns it."""
    added = parent.add_body(
        name=body.name, pos=list(body.pos), quat=list(body.quat), gravcomp=float(body.gravcomp)
    )
    for joint in body.joints:
        _add_joint(added, joint)
    for geom in body.geoms:
        _add_geom(added, geom)
    for child in body.children:
        add_body(added, child)
    return added
