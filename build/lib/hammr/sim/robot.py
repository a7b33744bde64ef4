"""The simulated Franka-Panda-like arm, built as data into a ``mujoco.MjSpec``.

Kinematics, joint ranges, masses and gains follow the Franka Panda (MuJoCo Menagerie's model);
the geometry is our own capsules and boxes. Every geom is rendered: the arm's visual capsules
in group 1, the hand's and fingers' collision boxes (which are also what the cameras show of
the hand) in group 2, both shown by MuJoCo's default render options. The arm is
gravity-compensated and driven by joint position servos; the two fingers are coupled by a
fixed tendon and driven by one position servo on it (kp 800, strong enough to hold a 1 kg
block by friction).

Frames: the robot's own frame is the base frame (x forward, y left, z up, metres). Every hinge
axis is its link's local z. The tool-centre-point site ``tcp`` sits on the hand between the
finger-pad centres, 0.1034 m from the hand origin along hand +z; the finger-opening axis is
hand +y, and at the home posture the hand points straight down with the opening axis along
base +x (tool yaw 0).

Names are prefixed with ``panda_`` so that task layouts cannot clash with them.
"""

from __future__ import annotations

from typing import Any

import mujoco
import numpy as np
from numpy.typing import NDArray

from hammr.backend import GripperGeometry

__all__ = [
    "ARM_JOINTS",
    "FINGER_BODIES",
    "FINGER_JOINTS",
    "GRIPPER_ACTUATOR",
    "GRIPPER_CLOSED",
    "GRIPPER_GEOMETRY",
    "GRIPPER_OPEN",
    "HAND_BODY",
    "HAND_COLLISION_GEOMS",
    "HOME_ARM_QPOS",
    "JOINT_LOWER",
    "JOINT_UPPER",
    "LEFT_FINGER_BODY",
    "LEFT_PAD_GEOM",
    "RIGHT_FINGER_BODY",
    "RIGHT_PAD_GEOM",
    "ROBOT_BODIES",
    "ROOT_BODY",
    "TCP_OFFSET",
    "TCP_SITE",
    "TIP_OFFSET",
    "VELOCITY_LIMITS",
    "add_panda",
]

ARM_JOINTS: tuple[str, ...] = tuple(f"panda_joint{i}" for i in range(1, 8))
"""The seven arm hinges, base to wrist."""
FINGER_JOINTS: tuple[str, str] = ("panda_finger_joint1", "panda_finger_joint2")
"""The two finger slides (m); each opens 0 to 0.04, so the pad opening is their sum."""

JOINT_LOWER = np.array([-2.8973, -1.7628, -2.8973, -3.0718, -2.8973, -0.0175, -2.8973])
"""Arm joint lower limits, radians."""
JOINT_UPPER = np.array([2.8973, 1.7628, 2.8973, -0.0698, 2.8973, 3.7525, 2.8973])
"""Arm joint upper limits, radians."""
VELOCITY_LIMITS = np.array([2.175, 2.175, 2.175, 2.175, 2.61, 2.61, 2.61])
"""Arm joint speed limits, rad/s (Franka's figures)."""
HOME_ARM_QPOS = np.array([0.0, 0.0, 0.0, -1.57079, 0.0, 1.57079, -0.7853])
"""Home posture of the arm, radians: the hand points down, opening axis along base +x."""

GRIPPER_OPEN = 0.04
"""Finger-slide (and tendon) target when open, m: a pad opening of 0.08 m."""
GRIPPER_CLOSED = 0.0
"""Finger-slide target when closed, m."""

TCP_SITE = "panda_tcp"
TCP_OFFSET = 0.1034
"""Distance of the tool centre point from the hand origin along hand +z, metres."""
TIP_OFFSET = 0.0584 + 0.045 + 0.009 - TCP_OFFSET
"""How far the fingertips (finger origin 0.0584 + tip geom centre 0.045 + its half height
0.009 along hand +z) reach below the tool centre point, metres."""
GRIPPER_GEOMETRY = GripperGeometry(
    max_opening=2 * GRIPPER_OPEN,
    finger_width=0.021,
    finger_depth=0.020,
    tip_offset=TIP_OFFSET,
    hand_half_length=0.095,
    hand_half_width=0.025,
    hand_clearance=0.045,
)
"""The simulated hand as the RobotBackend protocol describes it (m)."""
HAND_BODY = "panda_hand"
LEFT_FINGER_BODY = "panda_left_finger"
RIGHT_FINGER_BODY = "panda_right_finger"
FINGER_BODIES: tuple[str, str] = (LEFT_FINGER_BODY, RIGHT_FINGER_BODY)
LEFT_PAD_GEOM = "panda_left_pad"
RIGHT_PAD_GEOM = "panda_right_pad"
GRIPPER_ACTUATOR = "panda_gripper"
HAND_COLLISION_GEOMS: tuple[str, ...] = (
    "panda_hand_col",
    "panda_left_finger_col",
    "panda_left_tip_col",
    LEFT_PAD_GEOM,
    "panda_right_finger_col",
    "panda_right_tip_col",
    RIGHT_PAD_GEOM,
)
"""Geoms of the hand and fingers that collide with the world (and that IK keeps off the table)."""
ROOT_BODY = "panda_link0"
"""The robot's root body: every robot geom hangs under it (cameras' robot masks use it)."""
ROBOT_BODIES: tuple[str, ...] = (
    *(f"panda_link{i}" for i in range(8)),
    HAND_BODY,
    LEFT_FINGER_BODY,
    RIGHT_FINGER_BODY,
)

# (kp, kv, force limit) per arm joint, as on the Franka Panda.
_ARM_GAINS = [(4500, 450, 87), (4500, 450, 87), (3500, 350, 87), (3500, 350, 87)] + [
    (2000, 200, 12)
] * 3


_BOX = mujoco.mjtGeom.mjGEOM_BOX
_CAPSULE = mujoco.mjtGeom.mjGEOM_CAPSULE
_CYLINDER = mujoco.mjtGeom.mjGEOM_CYLINDER
_CONTACT: dict[str, Any] = {
    "condim": 4,
    "solref": [0.01, 1.0],
    "solimp": [0.95, 0.99, 0.001, 0.5, 2.0],
    "density": 0.0,
}
_VISUAL: dict[str, Any] = {"contype": 0, "conaffinity": 0, "group": 1, "density": 0.0}
"""The arm's visual shapes (group 1): they collide with nothing and carry no mass."""
_COLLISION: dict[str, Any] = {
    "contype": 2,
    "conaffinity": 1,
    "group": 2,
    "friction": [1.0, 0.005, 0.0001],
    "material": "panda_dark",
    **_CONTACT,
}
"""The hand's and fingers' collision boxes, rendered too (group 2)."""
_PAD: dict[str, Any] = {
    "contype": 2,
    "conaffinity": 1,
    "group": 2,
    "friction": [1.5, 0.005, 0.0001],
    "priority": 1,
    "material": "panda_pad",
    **_CONTACT,
}
"""The finger pads: the grasp's friction (1.5) wins over the object's (priority 1)."""
_MATERIALS = {
    "panda_white": (0.92, 0.92, 0.92, 1.0),
    "panda_dark": (0.22, 0.22, 0.24, 1.0),
    "panda_pad": (0.1, 0.1, 0.1, 1.0),
}

Vec3 = tuple[float, float, float]
_Shape = tuple[mujoco.mjtGeom, tuple[float, float, float, float, float, float], float, str]
"""A visual shape: (type, fromto in the link frame, radius, material)."""
_LINKS: tuple[tuple[Vec3, tuple[float, float, float, float], Vec3, Vec3, tuple[_Shape, ...]], ...]
_LINKS = (
    (
        (0, 0, 0.333),
        (1, 0, 0, 0),
        (0, -0.032, -0.068),
        (0.70337, 0.70661, 0.0091170),
        (
            (_CAPSULE, (0, 0, -0.19, 0, 0, -0.03), 0.06, "panda_white"),
            (_CYLINDER, (0, -0.065, 0, 0, 0.065, 0), 0.06, "panda_white"),
        ),
    ),
    (
        (0, 0, 0),
        (1, -1, 0, 0),
        (0, -0.07, 0.032),
        (0.0079620, 0.028110, 0.025995),
        ((_CAPSULE, (0, 0, 0, 0, -0.2, 0), 0.06, "panda_white"),),
    ),
    (
        (0, -0.316, 0),
        (1, 1, 0, 0),
        (0.044, 0.025, -0.038),
        (0.037242, 0.036155, 0.010830),
        (
            (_CAPSULE, (0, 0, -0.12, 0, 0, 0), 0.057, "panda_white"),
            (_CAPSULE, (0, 0, 0, 0.0825, 0, 0), 0.055, "panda_white"),
        ),
    ),
    (
        (0.0825, 0, 0),
        (1, 1, 0, 0),
        (-0.039, 0.073, 0.028),
        (0.025853, 0.019552, 0.028323),
        (
            (_CYLINDER, (0, 0, -0.06, 0, 0, 0.06), 0.056, "panda_dark"),
            (_CAPSULE, (0, 0, 0, -0.0825, 0.12, 0), 0.055, "panda_white"),
        ),
    ),
    (
        (-0.0825, 0.384, 0),
        (1, -1, 0, 0),
        (0, 0.038, -0.11),
        (0.035549, 0.029474, 0.008627),
        (
            (_CAPSULE, (0, 0, -0.26, 0, 0, -0.06), 0.05, "panda_white"),
            (_CYLINDER, (0, -0.05, 0, 0, 0.05, 0), 0.052, "panda_white"),
        ),
    ),
    (
        (0, 0, 0),
        (1, 1, 0, 0),
        (0.051, 0.009, 0.011),
        (0.001964, 0.004354, 0.005433),
        (
            (_CYLINDER, (0, 0, -0.05, 0, 0, 0.05), 0.05, "panda_white"),
            (_CAPSULE, (0, 0, 0, 0.088, 0, 0), 0.045, "panda_white"),
        ),
    ),
    (
        (0.088, 0, 0),
        (1, 1, 0, 0),
        (0, 0, 0.079),
        (0.012516, 0.010027, 0.004815),
        ((_CYLINDER, (0, 0, -0.03, 0, 0, 0.1), 0.045, "panda_dark"),),
    ),
)
"""Links 1-7: (pos and quat in the parent link, inertial pos, diagonal inertia, shapes)."""
_LINK_MASSES = (0.629769, 4.970684, 0.646926, 3.228604, 3.587895, 1.225946, 1.666555, 0.735522)
"""Masses of links 0-7, kg."""


def _unit_quat(q: tuple[float, float, float, float]) -> list[float]:
    n = float(np.linalg.norm(q))
    return [float(v) / n for v in q]


def _inertial(body: mujoco.MjsBody, mass: float, ipos: Vec3, inertia: Vec3) -> None:
    body.explicitinertial = True
    body.mass = mass
    body.ipos = list(ipos)
    body.inertia = list(inertia)


def _add_finger(hand: mujoco.MjsBody, side: str, sign: int) -> None:
    """One finger body; the right one is the left one turned 180 degrees about hand z.

    Finger frame: it slides along +y (outwards); the pad's inner face is at y = 0, so the pad
    opening equals the sum of the two slide positions."""
    finger = hand.add_body(
        name=f"panda_{side}_finger",
        pos=[0.0, 0.0, 0.0584],
        quat=[1.0, 0.0, 0.0, 0.0] if sign > 0 else [0.0, 0.0, 0.0, 1.0],
        gravcomp=1.0,
    )
    _inertial(finger, 0.015, (0.0, 0.012, 0.03), (2.4e-6, 2.4e-6, 1.0e-6))
    finger.add_joint(
        name=FINGER_JOINTS[0] if sign > 0 else FINGER_JOINTS[1],
        type=mujoco.mjtJoint.mjJNT_SLIDE,
        axis=[0.0, 1.0, 0.0],
        range=[0.0, 0.04],
        armature=0.01,
        damping=20.0,
    )
    boxes = (
        (f"panda_{side}_finger_col", (0.0105, 0.008, 0.018), (0.0, 0.012, 0.018), _COLLISION),
        (f"panda_{side}_tip_col", (0.0095, 0.005, 0.009), (0.0, 0.013, 0.045), _COLLISION),
        (f"panda_{side}_pad", (0.0085, 0.004, 0.009), (0.0, 0.004, 0.045), _PAD),
    )
    for name, size, pos, kind in boxes:
        finger.add_geom(name=name, type=_BOX, size=list(size), pos=list(pos), **kind)


def _add_hand(link7: mujoco.MjsBody) -> None:
    hand = link7.add_body(
        name=HAND_BODY, pos=[0.0, 0.0, 0.107], quat=[0.9238795, 0.0, 0.0, -0.3826834], gravcomp=1.0
    )
    _inertial(hand, 0.73, (0.0, 0.0, 0.03), (0.0025, 0.0023, 0.00072))
    hand.add_geom(
        name="panda_hand_col",
        type=_BOX,
        size=[0.025, 0.095, 0.028],
        pos=[0.0, 0.0, 0.03],
        **{**_COLLISION, "material": "panda_white"},
    )
    hand.add_geom(
        type=_CYLINDER,
        size=[0.04, 0.006, 0.0],
        pos=[0.0, 0.0, 0.004],
        **{**_VISUAL, "material": "panda_dark"},
    )
    hand.add_site(
        name=TCP_SITE,
        pos=[0.0, 0.0, TCP_OFFSET],
        size=[0.004, 0.005, 0.005],
        group=4,
        rgba=[1.0, 0.0, 0.0, 1.0],
    )
    # The wrist camera looks along the fingers: image right = hand +y, image up mostly hand +x.
    x = np.array([0.0, 1.0, 0.0])
    y = np.array([0.985, 0.0, 0.174])
    y /= np.linalg.norm(y)
    quat = np.zeros(4)
    mujoco.mju_mat2Quat(quat, np.column_stack([x, y, np.cross(x, y)]).reshape(9))
    hand.add_camera(name="wrist", pos=[0.065, 0.0, 0.02], quat=list(quat), fovy=70.0)
    _add_finger(hand, "left", 1)
    _add_finger(hand, "right", -1)


def add_panda(spec: mujoco.MjSpec, base_pos: NDArray[np.float64] | Vec3) -> None:
    """Add the robot to ``spec``: its materials, the arm with its base at ``base_pos`` (world
    frame, metres; the base axes are the world's), the finger coupling (a fixed tendon and a
    joint equality) and the actuators: 7 joint servos then the gripper servo on the tendon.

    Angles in ``spec`` must be radians (``spec.compiler.degree = False``)."""
    for name, rgba in _MATERIALS.items():
        spec.add_material(name=name, rgba=list(rgba))
    link = spec.worldbody.add_body(name=ROOT_BODY, pos=[float(v) for v in base_pos])
    _inertial(link, _LINK_MASSES[0], (-0.041, 0.0, 0.05), (0.00315, 0.00388, 0.00429))
    link.add_geom(
        type=_CYLINDER,
        size=[0.075, 0.07, 0.0],
        pos=[0.0, 0.0, 0.07],
        **{**_VISUAL, "material": "panda_dark"},
    )
    for i, (pos, quat, ipos, inertia, shapes) in enumerate(_LINKS, start=1):
        link = link.add_body(
            name=f"panda_link{i}", pos=list(pos), quat=_unit_quat(quat), gravcomp=1.0
        )
        _inertial(link, _LINK_MASSES[i], ipos, inertia)
        link.add_joint(
            name=ARM_JOINTS[i - 1],
            type=mujoco.mjtJoint.mjJNT_HINGE,
            axis=[0.0, 0.0, 1.0],
            range=[float(JOINT_LOWER[i - 1]), float(JOINT_UPPER[i - 1])],
            armature=0.1,
            damping=1.0,
        )
        for kind, fromto, radius, material in shapes:
            link.add_geom(
                type=kind,
                fromto=list(fromto),
                size=[radius, 0.0, 0.0],
                **{**_VISUAL, "material": material},
            )
    _add_hand(link)

    tendon = spec.add_tendon(name="panda_split")
    for joint in FINGER_JOINTS:
        tendon.wrap_joint(joint, 0.5)
    spec.add_equality(
        type=mujoco.mjtEq.mjEQ_JOINT,
        name1=FINGER_JOINTS[0],
        name2=FINGER_JOINTS[1],
        solimp=[0.95, 0.99, 0.001, 0.5, 2.0],
        solref=[0.005, 1.0],
    )
    for joint, (kp, kv, force), lo, hi in zip(
        ARM_JOINTS, _ARM_GAINS, JOINT_LOWER, JOINT_UPPER, strict=True
    ):
        _servo(spec, f"{joint}_servo", joint, mujoco.mjtTrn.mjTRN_JOINT, kp, kv, force, (lo, hi))
    _servo(
        spec,
        GRIPPER_ACTUATOR,
        "panda_split",
        mujoco.mjtTrn.mjTRN_TENDON,
        800.0,
        20.0,
        100.0,
        (GRIPPER_CLOSED, GRIPPER_OPEN),
    )


def _servo(
    spec: mujoco.MjSpec,
    name: str,
    target: str,
    transmission: mujoco.mjtTrn,
    kp: float,
    kv: float,
    force: float,
    ctrl: tuple[float, float],
) -> None:
    """A position servo on ``target``: force ``kp (ctrl - q) - kv qdot``, within ``+-force``."""
    gain = np.zeros(10)
    gain[0] = kp
    bias = np.zeros(10)
    bias[1:3] = (-kp, -kv)
    spec.add_actuator(
        name=name,
        target=target,
        trntype=transmission,
        gainprm=list(gain),
        biasprm=list(bias),
        biastype=mujoco.mjtBias.mjBIAS_AFFINE,
        ctrlrange=[float(ctrl[0]), float(ctrl[1])],
        ctrllimited=mujoco.mjtLimited.mjLIMITED_TRUE,
        forcerange=[-float(force), float(force)],
        forcelimited=mujoco.mjtLimited.mjLIMITED_TRUE,
    )
