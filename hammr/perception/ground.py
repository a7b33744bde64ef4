"""Words to 3D: ``detect_object_3d(observations, "red cube . red sphere")``.

For every camera frame the detector proposes 2D detections; each is verified by its CIELAB
colour, suppressed when it duplicates a better one (non-maximum suppression), lifted to the
robot base frame through the frame's point cloud (depth and the camera-to-base pose), and
located (:func:`hammr.perception.localize.estimate_pose`). Detections of the same object from
several cameras are fused by pooling their points, which fills in faces one camera cannot see;
where depth noise scatters one camera's points far more sideways than another's (a camera
looking from low down), the footprint comes from the less scattered ones.

Everything is in the robot base frame (x forward, y left, z up), metres and radians. When a
named object is not found, :class:`hammr.errors.PerceptionError` says which; no position is
ever guessed.
"""

from __future__ import annotations

import os
import threading
from collections.abc import Callable, Sequence
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from typing import Literal, TypeVar

import numpy as np
from numpy.typing import NDArray

from hammr.angles import wrap_angle
from hammr.backend import ObjectDescription, Observation
from hammr.errors import InvalidInputError, PerceptionError
from hammr.perception.colors import estimate_lighting, match_color, name_color, region_lab
from hammr.perception.detector import ContextDetector, Detection2D, Detector, FrameContext
from hammr.perception.localize import (
    ROUND_KINDS,
    Pose,
    estimate_pose,
    footprint,
    reject_outliers,
)
from hammr.perception.phrases import Query, parse_phrase, parse_prompt
from hammr.perception.plane import SupportPlane, fit_support_plane
from hammr.perception.segment import depth_edges, label_regions
from hammr.perception.selfmask import ToolPose, robot_pixels
from hammr.perception.stacks import split_layers

__all__ = [
    "Detection3D",
    "Object3D",
    "box_iou",
    "detect_object_3d",
    "detect_objects_3d",
    "non_max_suppression",
]

FloatArray = NDArray[np.float64]
PositionSource = Literal["depth", "rgb-triangulated", "rgb-size"]

_FUSE_SHARE = 0.7
"""Two cameras' detections of one phrase are one object when their centres lie closer than this
share of the two objects' mean width: distinct solid objects side by side stand at least a
mean width apart (centre to centre), one object seen from two sides moves by much less."""

_SPREAD_SHARE = 2.0
_SPREAD_FLOOR = 0.001
"""m: of the cameras fused on one object, those whose depth noise spreads its points sideways
by more than ``_SPREAD_SHARE`` times the least spread one's (and more than ``_SPREAD_FLOOR``)
leave its footprint to the others: a camera looking at the table from low down smears its
points along its rays, mostly sideways, which widens the footprint towards that camera and
shifts the centre with it. With exact depth every camera spreads nothing and all are pooled."""


@dataclass(frozen=True, eq=False)
class Object3D:
    """One object located in the robot base frame.

    Attributes:
        phrase: the prompt phrase it answers, e.g. ``"red cube"``.
        position: ``(3,)`` centre of the object's bounding box, metres. For a button, the
            centre of its base (press at ``top_z``).
        top_z: height of its top face (a button's cap, a bin's rim), metres.
        yaw: rotation of its footprint about +z from +x, radians (a cube's in
            ``[-pi/4, pi/4)``, others' in ``[-pi/2, pi/2)``); ``None`` for round objects.
        size: ``(3,)`` extents along its own x, y and z, metres.
        confidence: in [0, 1]: detector score x colour agreement x support by points.
        color: measured colour name (or the asked one when the measurement confirms it);
            ``None`` where the object has no colour word.
        cameras: the cameras whose detections were fused into it.
        kind: the object kind (``"cube"``, ``"sphere"``, ...), ``None`` if unknown.
        num_points: surface points used.
        source: where the position came from: ``"depth"`` (the object's own points), or, for
            an object seen in colour whose pixels carry no depth of their own (a marker left
            out of the depth image), ``"rgb-triangulated"`` (its outline's rays from two or
            more cameras) or ``"rgb-size"`` (one camera and its nominal size): less certain,
            fit for a goal to reach, not for a grasp (:mod:`hammr.perception.rgb_fallback`).
    """

    phrase: str
    position: FloatArray
    top_z: float
    yaw: float | None
    size: FloatArray
    confidence: float
    color: str | None
    cameras: tuple[str, ...]
    kind: str | None = None
    num_points: int = 0
    source: PositionSource = "depth"


@dataclass(frozen=True, eq=False)
class Detection3D:
    """The objects a prompt names, in prompt order; the properties read the first one."""

    prompt: str
    objects: tuple[Object3D, ...]

    def __post_init__(self) -> None:
        if not self.objects:
            raise InvalidInputError("A Detection3D holds at least one object.")

    @property
    def position(self) -> FloatArray:
        """``(3,)`` base-frame centre of the first object, metres."""
        return self.objects[0].position

    @property
    def yaw(self) -> float | None:
        """Yaw of the first object, radians (``None`` when round)."""
        return self.objects[0].yaw

    @property
    def size(self) -> FloatArray:
        """``(3,)`` extents of the first object, metres."""
        return self.objects[0].size

    @property
    def confidence(self) -> float:
        """Confidence of the first object in [0, 1]."""
        return self.objects[0].confidence

    @property
    def phrase(self) -> str:
        """Phrase of the first object."""
        return self.objects[0].phrase

    @property
    def color(self) -> str | None:
        """Colour of the first object."""
        return self.objects[0].color


def box_iou(a: tuple[int, int, int, int], b: tuple[int, int, int, int]) -> float:
    """Intersection over union of two ``(x0, y0, x1, y1)`` pixel boxes."""
    ix = max(0, min(a[2], b[2]) - max(a[0], b[0]))
    iy = max(0, min(a[3], b[3]) - max(a[1], b[1]))
    inter = ix * iy
    union = (a[2] - a[0]) * (a[3] - a[1]) + (b[2] - b[0]) * (b[3] - b[1]) - inter
    return inter / union if union > 0 else 0.0


def _overlap(a: Detection2D, b: Detection2D) -> float:
    """IoU of two detections: of their masks when both have one, else of their boxes."""
    box_iou_ab = box_iou(a.box, b.box)
    if a.mask is None or b.mask is None or box_iou_ab == 0.0:
        return box_iou_ab
    x0, y0 = min(a.box[0], b.box[0]), min(a.box[1], b.box[1])
    x1, y1 = max(a.box[2], b.box[2]), max(a.box[3], b.box[3])
    ma, mb = a.mask[y0:y1, x0:x1], b.mask[y0:y1, x0:x1]
    union = int(np.count_nonzero(ma | mb))
    return int(np.count_nonzero(ma & mb)) / union if union else 0.0


def non_max_suppression(
    detections: Sequence[Detection2D], iou_threshold: float = 0.5
) -> list[Detection2D]:
    """Keep the best of overlapping detections of the same phrase.

    Two detections overlap when their intersection over union exceeds ``iou_threshold``: of
    their masks where both have one (objects behind one another keep their own pixels), else
    of their boxes.
    """
    if not 0.0 <= iou_threshold <= 1.0:
        raise InvalidInputError("iou_threshold must lie in [0, 1].")
    kept: list[Detection2D] = []
    for det in sorted(detections, key=lambda d: -d.score):
        if all(k.phrase != det.phrase or _overlap(k, det) <= iou_threshold for k in kept):
            kept.append(det)
    return kept


def _as_observations(observations: Observation | Sequence[Observation]) -> list[Observation]:
    obs = [observations] if isinstance(observations, Observation) else list(observations)
    if not obs:
        raise InvalidInputError("Give at least one Observation.")
    for o in obs:
        if not isinstance(o, Observation):
            raise InvalidInputError("observations must be Observation objects.")
        h, w = o.rgb.shape[:2]
        if o.depth.shape != (h, w) or o.points.shape != (h, w, 3):
            raise InvalidInputError(
                f"Observation {o.camera!r}: depth must be (H, W) and points (H, W, 3) like rgb."
            )
    return obs


def _box_mask(obs: Observation, box: tuple[int, int, int, int], ctx: FrameContext) -> NDArray:
    """The object inside a box: its largest depth-continuous region standing above the plane
    (the robot's own pixels left out)."""
    x0, y0, x1, y1 = box
    pts = obs.points[y0:y1, x0:x1]
    plane = ctx.plane
    thr = max(0.004, 3.0 * plane.noise) if plane is not None else 0.004
    with np.errstate(invalid="ignore"):
        above = plane.height(pts) > thr if plane is not None else np.isfinite(pts[..., 2])
    fg = above & ~depth_edges(obs.depth[y0:y1, x0:x1], 0.01)
    if ctx.robot is not None:
        fg &= ~ctx.robot[y0:y1, x0:x1]
    labels, kept = label_regions(fg, min_pixels=10)
    mask = np.zeros(obs.rgb.shape[:2], dtype=bool)
    if kept:
        mask[y0:y1, x0:x1] = labels == kept[0][0]
    return mask


@dataclass
class _Candidate:
    query: Query
    points: FloatArray
    camera: str
    score: float
    color: str | None
    kind: str | None
    lab: FloatArray | None
    spread: float = 0.0
    """m: how far this frame's depth noise moves the object's points sideways (one sigma)."""


def _sideways_noise(obs: Observation, plane: SupportPlane | None, points: FloatArray) -> float:
    """One sigma (m) of the horizontal scatter that ``obs``'s depth noise gives ``points``.

    The plane's residual is the noise across the table (``plane.noise``, m); along a ray
    seen at elevation ``e`` it is ``noise / sin(e)``, of which ``cos(e)`` lies sideways."""
    if plane is None or not plane.noise > 0.0 or points.shape[0] == 0:
        return 0.0
    ray = np.median(points, axis=0) - np.asarray(obs.T_base_camera, dtype=np.float64)[:3, 3]
    elevation = float(np.arctan2(-ray[2], max(float(np.hypot(ray[0], ray[1])), 1e-9)))
    return float(plane.noise / max(np.tan(max(elevation, 1e-3)), 1e-3))


def _candidates(
    obs: Observation, dets: Sequence[Detection2D], query: Query, ctx: FrameContext
) -> list[_Candidate]:
    """Lift one frame's detections of ``query`` to points and verify their colour."""
    cands: list[_Candidate] = []
    for det in non_max_suppression([d for d in dets if d.phrase == query.phrase]):
        mask = det.mask if det.mask is not None else _box_mask(obs, det.box, ctx)
        # the rows and columns the mask spans: the same pixels, in the same order, as over
        # the whole image
        rows, cols = np.flatnonzero(mask.any(axis=1)), np.flatnonzero(mask.any(axis=0))
        if rows.size == 0:
            continue
        window = (slice(rows[0], rows[-1] + 1), slice(cols[0], cols[-1] + 1))
        seen = obs.points[window]
        valid = mask[window] & np.isfinite(seen[..., 2])
        if ctx.robot is not None:
            valid &= ~ctx.robot[window]
        if valid.sum() < 10:
            continue
        lab = region_lab(obs.rgb[window], valid)
        points = np.asarray(seen[valid], dtype=np.float64)
        cands.append(
            _Candidate(
                query=query,
                points=points,
                camera=obs.camera,
                score=det.score,
                color=det.color,
                kind=det.kind if det.kind is not None else query.kind,
                lab=lab,
                spread=_sideways_noise(obs, ctx.plane, points),
            )
        )
    if query.color is None or not cands:
        return cands
    # colour verification: the asked colour must fit, relative to the other candidates
    measured = [c for c in cands if c.color is None]
    if measured:
        labs = [c.lab for c in measured if c.lab is not None]
        light = estimate_lighting(labs)
        matches = dict(match_color(query.color, labs, lighting=light))
        for i, c in enumerate(measured):
            assert c.lab is not None
            c.color = query.color if i in matches else name_color(c.lab, lighting=light)[0]
    return [c for c in cands if c.color == query.color]


def _same_object(a: Pose, b: Pose) -> bool:
    """Whether two cameras' poses of one phrase are one object (see ``_FUSE_SHARE``)."""
    width = (float(np.max(a.size[:2])) + float(np.max(b.size[:2]))) / 2.0
    return float(np.linalg.norm(a.position[:2] - b.position[:2])) < _FUSE_SHARE * width


def _layers(pts: FloatArray, kind: str | None, pose: Pose, table_z: float) -> list[Pose]:
    """A cluster of cubes of one colour standing on one another, one pose per block (top
    first); every other cluster as its one pose (:mod:`hammr.perception.stacks`)."""
    if kind != "cube":
        return [pose]
    layers = split_layers(reject_outliers(pts), pose.top_z, table_z)
    if len(layers) == 1:
        return [pose]
    below = [table_z] + [level for _, level in layers[:-1]]
    try:  # the top block stands on the level below it
        top = estimate_pose(layers[-1][0], kind, below[-1])
    except PerceptionError:
        top = pose
    poses = [top]
    for (chosen, level), low in zip(layers[:-1], below[:-1], strict=True):
        xy, sides, yaw = pose.position[:2], pose.size[:2], pose.yaw
        if chosen.shape[0] >= 10:
            xy_l, sides_l, yaw_l = footprint(chosen[:, :2])
            # side faces seen from one side outline less than the block: keep the top's then
            if float(sides_l.min()) >= 0.8 * float(pose.size[:2].min()):
                xy, sides, yaw = xy_l, sides_l, wrap_angle(yaw_l, np.pi / 2)
        centre = np.array([xy[0], xy[1], (low + level) / 2.0])
        size = np.array([sides[0], sides[1], level - low])
        poses.append(Pose(centre, level, yaw, size, int(chosen.shape[0])))
    return poses


def _fuse(cands: list[_Candidate], table_z: float) -> list[Object3D]:
    """Group one phrase's candidates across cameras by position and locate each group."""
    located = []
    for c in cands:
        try:
            pose = estimate_pose(c.points, c.kind, table_z)
        except PerceptionError:
            continue
        located.append((c, pose))
    located.sort(key=lambda t: -t[0].score)
    groups: list[list[tuple[_Candidate, Pose]]] = []
    for c, pose in located:
        for g in groups:
            if all(gc.camera != c.camera for gc, _ in g) and _same_object(g[0][1], pose):
                g.append((c, pose))
                break
        else:
            groups.append([(c, pose)])
    objects = []
    for g in groups:
        members = [c for c, _ in g]
        pts = np.concatenate([c.points for c in members])
        kind = members[0].kind
        try:
            whole = _pooled_pose(members, pts, kind, table_z)
        except PerceptionError:
            continue
        score = max(c.score for c in members)
        agree = min(1.0, 0.8 + 0.1 * len(members))
        for pose in _layers(pts, kind, whole, table_z):
            support = 1.0 - np.exp(-pose.num_points / 40.0)
            conf = float(np.clip(score * support * agree, 0.0, 1.0))
            objects.append(
                Object3D(
                    phrase=members[0].query.phrase,
                    position=pose.position,
                    top_z=pose.top_z,
                    yaw=None if kind in ROUND_KINDS else pose.yaw,
                    size=pose.size,
                    confidence=conf,
                    color=members[0].color,
                    cameras=tuple(sorted({c.camera for c in members})),
                    kind=kind,
                    num_points=pose.num_points,
                )
            )
    objects.sort(key=lambda o: -o.confidence)
    return objects


def _pooled_pose(
    members: list[_Candidate], pts: FloatArray, kind: str | None, table_z: float
) -> Pose:
    """The pose of one object from its cameras' points ``pts``: every camera's, or, where
    some cameras' depth noise spreads the points far more sideways than the best one's, the
    footprint (centre, sides, yaw) of the less spread ones (see ``_SPREAD_SHARE``), unless
    they outline much less of it (a part hidden from them)."""
    whole = estimate_pose(pts, kind, table_z)
    best = min(c.spread for c in members)
    limit = max(_SPREAD_SHARE * best, _SPREAD_FLOOR)
    kept = [c for c in members if c.spread <= limit]
    if len(kept) == len(members) or kind in ROUND_KINDS:
        return whole
    try:
        tight = estimate_pose(np.concatenate([c.points for c in kept]), kind, table_z)
    except PerceptionError:
        return whole
    if float(tight.size[:2].min()) < 0.8 * float(whole.size[:2].min()):
        return whole
    position = np.array([tight.position[0], tight.position[1], whole.position[2]])
    size = np.array([tight.size[0], tight.size[1], whole.size[2]])
    return Pose(position, whole.top_z, tight.yaw, size, whole.num_points, whole.residual)


def _default_detector() -> Detector:
    from hammr.perception.color_detector import ColorDetector

    return ColorDetector()


def _consensus(planes: list[SupportPlane | None]) -> list[SupportPlane | None]:
    """Cameras whose plane disagrees with the best-seen one (by more than 1.5 cm) take it."""
    seen = [p for p in planes if p is not None]
    if not seen:
        return planes
    best = max(seen, key=lambda p: p.area)
    return [
        best if p is None or abs(p.z - best.z) > max(0.015, 4.0 * best.noise) else p for p in planes
    ]


_A = TypeVar("_A")
_T = TypeVar("_T")
_POOL: tuple[int, ThreadPoolExecutor] | None = None  # (the process it serves, the pool)
_POOL_LOCK = threading.Lock()


def _pool() -> ThreadPoolExecutor:
    """The threads that work on a look's frames at once (one per core, at most four), this
    process's own: a process forked from one that had them gets new ones (threads do not
    survive a fork)."""
    global _POOL
    with _POOL_LOCK:
        if _POOL is None or _POOL[0] != os.getpid():
            workers = max(1, min(4, os.cpu_count() or 1))
            pool = ThreadPoolExecutor(workers, thread_name_prefix="hammr-perception")
            _POOL = (os.getpid(), pool)
        return _POOL[1]


def _per_frame(work: Callable[[_A], _T], frames: Sequence[_A]) -> list[_T]:
    """``work`` on every frame, in order; several frames at once, in threads of this module's
    pool (numpy and OpenCV release the GIL over their large arrays)."""
    if len(frames) < 2:
        return [work(f) for f in frames]
    return list(_pool().map(work, frames))


def _context(
    o: Observation, tool: ToolPose | None
) -> tuple[NDArray[np.bool_], SupportPlane | None]:
    robot = robot_pixels(o, tool)
    try:
        return robot, fit_support_plane(o, exclude=robot)
    except PerceptionError:
        return robot, None


def _contexts(
    obs: list[Observation], objects: Sequence[ObjectDescription], tool: ToolPose | None
) -> list[FrameContext]:
    found = _per_frame(lambda o: _context(o, tool), obs)
    robots = [r for r, _ in found]
    planes = _consensus([p for _, p in found])
    return [
        FrameContext(plane=p, robot=r if r.any() else None, objects=tuple(objects))
        for p, r in zip(planes, robots, strict=True)
    ]


def _locate(
    observations: Observation | Sequence[Observation],
    queries: tuple[Query, ...],
    detector: Detector | None,
    objects: Sequence[ObjectDescription] = (),
    tool: ToolPose | None = None,
) -> dict[str, list[Object3D]]:
    obs = _as_observations(observations)
    det = detector if detector is not None else _default_detector()
    prompt = " . ".join(dict.fromkeys(q.phrase for q in queries))
    per_query: dict[str, list[_Candidate]] = {q.phrase: [] for q in queries}
    contexts = _contexts(obs, objects, tool)
    tables = [c.plane.z for c in contexts if c.plane is not None]
    if not tables:
        return {q.phrase: [] for q in queries}
    from hammr.perception.color_detector import ColorDetector

    def detect(frame: tuple[Observation, FrameContext]) -> list[Detection2D]:
        o, ctx = frame
        if isinstance(det, ContextDetector):
            return det.detect_in(o, prompt, ctx)
        return det.detect(o, prompt)

    seen = [(o, c) for o, c in zip(obs, contexts, strict=True) if c.plane is not None]
    # the embedded detector keeps no state (its frames at once); another may not be thread-safe
    at_once = type(det) is ColorDetector
    all_dets = _per_frame(detect, seen) if at_once else [detect(f) for f in seen]
    for (o, ctx), dets in zip(seen, all_dets, strict=True):
        for q in {q.phrase: q for q in queries}.values():
            per_query[q.phrase].extend(_candidates(o, dets, q, ctx))
    table_z = float(np.median(tables))
    found = {phrase: _fuse(c, table_z) for phrase, c in per_query.items()}
    for q in {q.phrase: q for q in queries}.values():
        if not found[q.phrase]:  # seen in colour only? (a marker absent from depth)
            frames = [(o, c.plane, c.robot) for o, c in zip(obs, contexts, strict=True)]
            found[q.phrase] = _from_rgb(frames, q, objects)
    return found


def _from_rgb(
    frames: list[tuple[Observation, SupportPlane | None, NDArray[np.bool_] | None]],
    query: Query,
    objects: Sequence[ObjectDescription],
) -> list[Object3D]:
    """The query's objects located from colour alone (:mod:`hammr.perception.rgb_fallback`)."""
    from hammr.perception.rgb_fallback import ROUND_MARKER_KINDS, locate_from_rgb
    from hammr.perception.triangulate import TriangulationError

    if query.kind not in ROUND_MARKER_KINDS:
        return []
    try:
        located = locate_from_rgb(frames, query.kind, query.color, objects)
    except TriangulationError:
        return []
    return [
        Object3D(
            phrase=query.phrase,
            position=r.position,
            top_z=float(r.position[2] + r.diameter / 2.0),
            yaw=None,
            size=np.full(3, r.diameter),
            confidence=r.confidence,
            color=r.color,
            cameras=r.cameras,
            kind=query.kind,
            source=r.source,
        )
        for r in located
    ]


def _missing(phrase: str, observations: Observation | Sequence[Observation]) -> PerceptionError:
    obs = [observations] if isinstance(observations, Observation) else list(observations)
    cams = ", ".join(o.camera for o in obs)
    return PerceptionError(
        f"Could not find the {phrase!r} in the camera view(s) {cams}; check the object is in "
        "view and named by its colour and kind (e.g. 'red cube')."
    )


def detect_objects_3d(
    observations: Observation | Sequence[Observation],
    phrase: str,
    *,
    detector: Detector | None = None,
    objects: Sequence[ObjectDescription] = (),
    tool: ToolPose | None = None,
) -> list[Object3D]:
    """Every instance of one ``phrase`` (e.g. all ``"green cube"``\\ s), best first.

    ``objects`` are the task's nominal object descriptions (``TaskInfo.objects``), hints that
    may be empty; ``tool`` the hand's pose, used to remove the robot from views that carry no
    robot mask. Raises :class:`PerceptionError` when there is none.
    """
    query = parse_phrase(phrase)
    found = _locate(observations, (query,), detector, objects, tool)[query.phrase]
    if not found:
        raise _missing(query.phrase, observations)
    return found


def detect_object_3d(
    observations: Observation | Sequence[Observation],
    prompt: str,
    *,
    detector: Detector | None = None,
    objects: Sequence[ObjectDescription] = (),
    tool: ToolPose | None = None,
) -> Detection3D:
    """The best object for each phrase of ``prompt``, in prompt order.

    ``prompt`` is period-separated phrases (``"red cube . red sphere"``); a phrase named twice
    gets two distinct objects. Several observations (front, overhead, wrist) are fused.
    ``objects`` and ``tool`` as in :func:`detect_objects_3d`. Raises :class:`PerceptionError`
    naming the first phrase that could not be found.
    """
    queries = parse_prompt(prompt)
    found = _locate(observations, queries, detector, objects, tool)
    used: dict[str, int] = {}
    chosen: list[Object3D] = []
    for q in queries:
        k = used.get(q.phrase, 0)
        options = found[q.phrase]
        if k >= len(options):
            raise _missing(q.phrase, observations)
        chosen.append(options[k])
        used[q.phrase] = k + 1
    return Detection3D(prompt=" . ".join(q.phrase for q in queries), objects=tuple(chosen))
