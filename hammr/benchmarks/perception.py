"""Accuracy, precision and speed of 3D grounding on the simulated tasks' scenes.

Run::

    python -m hammr.benchmarks.perception --scenes 200 --seed 1000 [--randomize]
        [--light nominal|warm|cool|dim|renderer] [--depth-noise SIGMA]
        [--detector color|dino] [--cameras front,overhead,wrist] [--no-hints]
        [--json PATH] [--time-dino] [--dino-model PATH]

Scenes cycle through the five tasks, each with a variation drawn from the seed. For every scene
the phrases a pipeline would ask are formed from the task and its parameters (the instruction's
colour, never ground truth): ``"<colour> sphere"``, ``"<colour> button"``, ``"<colour> cube"``
and ``"lift target"``, ``"rubbish"`` and ``"bin"``, every ``"<colour> cube"`` and the
``"target plane"`` for stacking; and one phrase of a colour the scene does not hold (any answer
to it is a false detection). The nominal object descriptions the backend returns
(``TaskInfo.objects``) go to perception as hints unless ``--no-hints``. Only after detecting are
the answers compared with the simulator's evaluation interface (``MujocoBackend.ground_truth()``).

* **detected**: a true object with a returned instance within ``--match-mm`` of its centre
  (matched one to one, nearest first); **recall** = detected / asked.
* **false detections**: returned instances matched to no true object of that phrase (a
  distractor of another colour, a phantom, an answer to the absent colour); reported per scene,
  per camera frame and per object asked; **precision** = true / all returned instances.
* **first choice**: for phrases naming one object, whether the best-ranked instance (the one a
  pipeline uses) is the true one.
* **causes** (colour detector): every miss put down to segmentation, shape, colour or fusion,
  and every false detection to the true object mistaken for the phrase (or a phantom), with
  each camera's region score and colour name; printed and written to ``--json``.

Objects the layout put inside the robot's base cylinder (within 75 mm of the base axis) are out of
every camera's sight; they are counted apart and reported, not scored.

``--light`` re-renders every colour image as another light or renderer would show it (image
transforms of the simulator's frames; depth is untouched): ``warm`` (about 3200 K against
the nominal light), ``cool`` (about 9000 K), ``dim`` (half the light with more ambient) and
``renderer`` (a gamma-encoding renderer with ambient light, which shows a red cube's top face
near CIELAB (45, 50, 21)). ``--randomize`` asks the backend for its randomised worlds
(``load_task(..., randomize=True)``) and fails clearly when the backend has none.

Latency is the detector's time per camera frame (``detect`` only; rendering excluded) and the
whole grounding's time per scene, each as wall time and as the process's CPU time
(``time.process_time``: on a machine shared with other jobs wall time counts their turns on
the core too). Detector times are given over all calls and over the first call on each frame
(a detector may keep per frame what every phrase shares). Run on one core to reproduce the
one-core figure: ``OMP_NUM_THREADS=1 OPENBLAS_NUM_THREADS=1 MKL_NUM_THREADS=1 taskset -c 0``;
the output says which CPUs, thread settings and load average the run had.

``--time-dino`` also times the GroundingDINO path on the same frames, with a tiny
random-weight model built offline unless ``--dino-model`` names a real one (its accuracy is
then meaningless and not reported). The "cluttered" section repeats the measures on
StackBlocks scenes, asking for all eight blocks.
"""

from __future__ import annotations

import argparse
import inspect
import json
import math
import os
import sys
import tempfile
import time
import weakref
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from hammr.angles import wrap_angle
from hammr.backend import ObjectDescription, Observation
from hammr.colors import COLOR_NAMES
from hammr.errors import PerceptionError
from hammr.perception.colors import srgb_encode
from hammr.perception.detector import Detection2D, Detector

__all__ = ["LIGHTS", "main", "relight", "run_bench"]

TASK_ORDER = ("reach_target", "push_button", "pick_and_lift", "put_rubbish_in_bin", "stack_blocks")

_BASE_RADIUS = 0.075  # m: the robot base cylinder; a block centred inside it is never in view


def _affine(gain: tuple[float, float, float], offset: float) -> Callable[[NDArray], NDArray]:
    g = np.asarray(gain)

    def apply(c: NDArray[np.float64]) -> NDArray[np.float64]:
        return np.asarray(np.clip(c * g + offset, 0.0, 1.0), dtype=np.float64)

    return apply


def _renderer(c: NDArray[np.float64]) -> NDArray[np.float64]:
    """Values taken as linear light, lit dimmer with a bluish ambient, then sRGB-encoded."""
    g = np.array([0.55, 0.55, 0.60])
    o = np.array([0.040, 0.040, 0.055])
    return srgb_encode(c * g + o)


LIGHTS: dict[str, Callable[[NDArray[np.float64]], NDArray[np.float64]]] = {
    "nominal": lambda c: c,
    "warm": _affine((1.0, 0.80, 0.58), 0.0),
    "cool": _affine((0.72, 0.86, 1.0), 0.0),
    "dim": _affine((0.55, 0.55, 0.55), 0.06),
    "renderer": _renderer,
}
"""Image transforms standing for other lights and renderers (RGB in [0, 1] -> RGB in [0, 1])."""


def relight(observation: Observation, light: str) -> Observation:
    """``observation`` with its colour image transformed by ``LIGHTS[light]``."""
    if light == "nominal":
        return observation
    rgb = observation.rgb.astype(np.float64) / 255.0
    out = np.clip(np.round(LIGHTS[light](rgb) * 255.0), 0, 255).astype(np.uint8)
    return replace(observation, rgb=out)


class _TimedDetector:
    """Wraps a detector and records the seconds of every ``detect`` call.

    ``times`` holds wall seconds (``time.perf_counter``), ``cpu`` the process's CPU seconds
    (``time.process_time``) of the same calls, which a loaded machine inflates far less; and
    ``first`` whether the call was the first on its frame (nothing of the frame computed yet:
    a detector may keep what every phrase shares per frame, so later calls can be cheaper).
    """

    def __init__(self, inner: Detector) -> None:
        self.inner = inner
        self.times: list[float] = []
        self.cpu: list[float] = []
        self.first: list[bool] = []
        self._seen: weakref.WeakSet[Observation] = weakref.WeakSet()

    def _timed(
        self, call: Callable[..., Any], observation: Observation, *rest: Any, **kw: Any
    ) -> Any:
        first = observation not in self._seen
        self._seen.add(observation)
        w0, c0 = time.perf_counter(), time.process_time()
        out = call(observation, *rest, **kw)
        self.times.append(time.perf_counter() - w0)
        self.cpu.append(time.process_time() - c0)
        self.first.append(first)
        return out

    def detect(self, observation: Observation, prompt: str) -> list[Detection2D]:
        return list(self._timed(self.inner.detect, observation, prompt))

    def __getattr__(self, name: str) -> Any:
        # context-taking detectors: time the call with context, too
        attr = getattr(self.inner, name)
        if name != "detect_in" or not callable(attr):
            return attr

        def timed(observation: Observation, *args: Any, **kwargs: Any) -> Any:
            return self._timed(attr, observation, *args, **kwargs)

        return timed

    def summary(self) -> dict[str, float]:
        """Median and p95 milliseconds, wall and CPU, of all calls and of first calls."""
        out: dict[str, float] = {}
        wall, cpu = np.asarray(self.times) * 1000.0, np.asarray(self.cpu) * 1000.0
        first = np.asarray(self.first, dtype=bool)
        for tag, sel in (("", slice(None)), ("_first", first)):
            for kind, arr in (("", wall), ("_cpu", cpu)):
                a = arr[sel]
                out[f"median{tag}_latency{kind}_ms"] = float(np.median(a)) if a.size else math.nan
                out[f"p95{tag}_latency{kind}_ms"] = (
                    float(np.percentile(a, 95)) if a.size else math.nan
                )
        return out


_THREAD_VARS = ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS")


def _timing_conditions() -> dict[str, Any]:
    """How the times were taken: thread settings, the CPUs the process may use, the load."""
    try:
        cpus = sorted(os.sched_getaffinity(0))
    except AttributeError:  # pragma: no cover - not Linux
        cpus = list(range(os.cpu_count() or 1))
    env = {v: os.environ.get(v) for v in _THREAD_VARS}
    return {
        "cpus_allowed": cpus,
        "machine_cpus": os.cpu_count(),
        "thread_env": env,
        "one_core": len(cpus) == 1 and all(env[v] == "1" for v in _THREAD_VARS),
        "opencv_threads": 1,
        "load_average_1min": os.getloadavg()[0],
    }


@dataclass
class _Tally:
    hidden: int = 0
    asked: int = 0
    found: int = 0
    returned: int = 0
    false: int = 0
    absent_asks: int = 0
    absent_false: int = 0
    first_asked: int = 0
    first_right: int = 0
    errors_m: list[float] = field(default_factory=list)
    yaw_errors_rad: list[float] = field(default_factory=list)
    missing: list[str] = field(default_factory=list)
    phantoms: list[str] = field(default_factory=list)
    worst: list[tuple[float, str]] = field(default_factory=list)

    def summary(self, scenes: int, frames: int) -> dict[str, Any]:
        e = np.asarray(self.errors_m) * 1000.0
        y = np.degrees(np.asarray(self.yaw_errors_rad))
        total = self.asked + self.hidden
        nan = math.nan
        return {
            "objects": self.asked,
            "detected": self.found,
            "detection_rate": self.found / self.asked if self.asked else nan,
            "returned": self.returned,
            "false_detections": self.false,
            "precision": (self.returned - self.false) / self.returned if self.returned else nan,
            "false_per_scene": self.false / scenes if scenes else nan,
            "false_per_frame": self.false / frames if frames else nan,
            "false_per_object_asked": self.false / self.asked if self.asked else nan,
            "absent_colour_asks": self.absent_asks,
            "absent_colour_false": self.absent_false,
            "first_choice_rate": self.first_right / self.first_asked if self.first_asked else nan,
            "inside_robot_base": self.hidden,
            "detection_rate_including_inside_robot_base": self.found / total if total else nan,
            "median_error_mm": float(np.median(e)) if e.size else nan,
            "p95_error_mm": float(np.percentile(e, 95)) if e.size else nan,
            "max_error_mm": float(e.max()) if e.size else nan,
            "median_yaw_error_deg": float(np.median(y)) if y.size else nan,
            "p95_yaw_error_deg": float(np.percentile(y, 95)) if y.size else nan,
            "worst_mm": [[round(d * 1000.0, 2), what] for d, what in self.worst],
        }


def _yaw_error(estimate: float, truth: float, period: float) -> float:
    return abs(wrap_angle(estimate - truth, period))


def _asks(task: str, params: dict[str, object]) -> list[tuple[str, str]]:
    """``(phrase, role prefix)`` pairs a pipeline would ask for in ``task`` (its module's
    ``asks``)."""
    from hammr.tasks import registry

    return list(registry.get(task).asks(params))


_ABSENT_KIND = {
    "reach_target": "sphere",
    "push_button": "button",
    "pick_and_lift": "cube",
    "put_rubbish_in_bin": "cube",
    "stack_blocks": "cube",
}


def _score(
    tally: _Tally,
    found: list[Any],
    truths: list[Any],
    match_m: float,
    label: str,
    *,
    single: bool,
) -> tuple[list[Any], list[Any]]:
    """Match detections to true objects one to one (nearest first) and record errors.

    Returns the true objects missed and the detections matched to none (false).

    Objects laid out with their centre inside the robot's base cylinder cannot be seen by any
    camera; they are counted apart (``inside_robot_base``), not as misses, and a detection
    near one is not counted false.
    """
    free = list(found)
    missed: list[Any] = []
    tally.returned += len(found)
    if single and found:
        tally.first_asked += 1
        tally.first_right += int(
            any(float(np.linalg.norm(found[0].position - gt.position)) <= match_m for gt in truths)
        )
    for gt in truths:
        if float(np.hypot(gt.position[0], gt.position[1])) < _BASE_RADIUS:
            tally.hidden += 1
            free = [o for o in free if float(np.linalg.norm(o.position - gt.position)) > match_m]
            continue
        tally.asked += 1
        if not free:
            tally.missing.append(label)
            missed.append(gt)
            continue
        dists = [float(np.linalg.norm(o.position - gt.position)) for o in free]
        k = int(np.argmin(dists))
        if dists[k] > match_m:
            tally.missing.append(f"{label} (nearest {dists[k] * 1000:.0f} mm)")
            missed.append(gt)
            continue
        obj = free.pop(k)
        tally.found += 1
        tally.errors_m.append(dists[k])
        tally.worst = sorted([*tally.worst, (dists[k], f"{label} {gt.body}")], reverse=True)[:5]
        if gt.kind == "cube" and obj.yaw is not None:
            tally.yaw_errors_rad.append(_yaw_error(obj.yaw, gt.yaw, math.pi / 2))
    tally.false += len(free)
    for o in free:
        tally.phantoms.append(f"{label} at {np.round(o.position, 3).tolist()}")
    return missed, free


def _noisy(obs: Observation, sigma: float, rng: np.random.Generator) -> Observation:
    """``obs`` with relative Gaussian depth noise, its points recomputed (no-hit stays 0)."""
    from hammr.perception.geometry import points_base_from_depth

    depth = obs.depth.astype(np.float64)
    hit = depth > 0.0
    noisy = np.where(hit, depth * (1.0 + sigma * rng.standard_normal(depth.shape)), 0.0)
    points = points_base_from_depth(noisy, obs.intrinsics, obs.T_base_camera)
    return replace(obs, depth=noisy.astype(np.float32), points=points.astype(np.float32))


def _make_detector(kind: str, dino_model: str | None, tmp: Path) -> Detector:
    if kind == "color":
        from hammr.perception.color_detector import ColorDetector

        return ColorDetector()
    from hammr.perception.grounding_dino import GroundingDinoDetector, build_tiny_grounding_dino

    model = dino_model or str(build_tiny_grounding_dino(tmp / "tiny-grounding-dino"))
    det = GroundingDinoDetector(model, threshold=0.05, text_threshold=0.05)
    det.load()
    return det


def _loader(backend: Any, randomize: bool) -> Callable[..., Any]:
    if not randomize:
        return backend.load_task
    if "randomize" not in inspect.signature(backend.load_task).parameters:
        raise SystemExit(
            "--randomize: this simulator has no randomised worlds yet "
            "(load_task takes no randomize argument)."
        )
    return lambda *a, **k: backend.load_task(*a, randomize=True, **k)


def run_bench(
    scenes: int,
    seed: int,
    *,
    detector: str = "color",
    cameras: Sequence[str] = ("front", "overhead", "wrist"),
    match_mm: float = 25.0,
    time_dino: bool = False,
    dino_model: str | None = None,
    depth_noise: float = 0.0,
    light: str = "nominal",
    randomize: bool = False,
    hints: bool = True,
    progress: bool = False,
) -> dict[str, Any]:
    """Run the benchmark; returns the figures written to ``--json``.

    ``depth_noise`` adds Gaussian noise to every depth pixel with a standard deviation of
    ``depth_noise * depth`` (relative, like a stereo or time-of-flight sensor: 0.001 is 1 mm
    at 1 m) and recomputes the point cloud from it; 0 keeps the simulator's exact depth.
    """
    import cv2

    from hammr.perception.ground import detect_objects_3d
    from hammr.sim import MujocoBackend
    from hammr.sim.tasks import TASKS

    if light not in LIGHTS:
        raise ValueError(f"unknown light {light!r}; use one of {', '.join(LIGHTS)}")
    cv2.setNumThreads(1)
    rng = np.random.default_rng(seed)
    noise_rng = np.random.default_rng(seed + 1)
    backend = MujocoBackend()
    load = _loader(backend, randomize)
    with tempfile.TemporaryDirectory() as tmpdir:
        tmp = Path(tmpdir)
        timed = _TimedDetector(_make_detector(detector, dino_model, tmp))
        dino: _TimedDetector | None = None
        if time_dino and detector != "dino":
            dino = _TimedDetector(_make_detector("dino", dino_model, tmp))
            try:
                import torch

                torch.set_num_threads(1)
            except ImportError:  # pragma: no cover
                pass
        overall, cluttered = _Tally(), _Tally()
        per_task: dict[str, _Tally] = {t: _Tally() for t in TASK_ORDER}
        frames = 0
        scene_times: list[float] = []
        causes: list[dict[str, str]] = []
        scene_cpu: list[float] = []
        conditions = _timing_conditions()
        for i in range(scenes):
            task = TASK_ORDER[i % len(TASK_ORDER)]
            variation = int(rng.integers(TASKS[task].num_variations))
            info = load(task, seed=seed * 100_003 + i, variation=variation)
            obs = [backend.get_camera_observation(c) for c in cameras]
            if depth_noise > 0.0:
                obs = [_noisy(o, depth_noise, noise_rng) for o in obs]
            obs = [relight(o, light) for o in obs]
            frames += len(obs)
            objects: tuple[ObjectDescription, ...] = tuple(info.objects) if hints else ()
            answers: list[tuple[str, list[Any]]] = []
            t0, c0 = time.perf_counter(), time.process_time()
            asks = _asks(task, dict(info.parameters))
            for phrase, _ in asks:
                answers.append((phrase, _detect(detect_objects_3d, obs, phrase, timed, objects)))
            scene_times.append(time.perf_counter() - t0)
            scene_cpu.append(time.process_time() - c0)
            gt = backend.ground_truth()  # read only to score what was detected above
            present = {str(o.color) for o in gt.objects.values() if o.color is not None}
            for (phrase, prefix), (_, found) in zip(asks, answers, strict=True):
                truths = [o for r, o in gt.objects.items() if r.startswith(prefix)]
                single = not (task == "stack_blocks" and prefix == "target")
                label = f"scene {i} {task} v{variation}: {phrase!r}"
                for t in (overall, per_task[task]):
                    missed, false = _score(
                        t, found, truths, match_mm / 1000.0, label, single=single
                    )
                if detector == "color":
                    causes.extend(_causes(label, phrase, missed, false, obs, objects, gt))
            absent = [c for c in COLOR_NAMES if c not in present]
            phrase = f"{absent[int(rng.integers(len(absent)))]} {_ABSENT_KIND[task]}"
            found = _detect(detect_objects_3d, obs, phrase, timed, objects)
            label = f"scene {i} {task} v{variation}: absent {phrase!r}"
            for t in (overall, per_task[task]):
                t.absent_asks += 1
                t.absent_false += len(found)
                _, false = _score(t, found, [], match_mm / 1000.0, label, single=False)
            if detector == "color":
                causes.extend(_causes(label, phrase, [], false, obs, objects, gt))
            if task == "stack_blocks":
                colours = sorted({str(o.color) for o in gt.objects.values() if o.kind == "cube"})
                for colour in colours:
                    phrase = f"{colour} cube"
                    found = _detect(detect_objects_3d, obs, phrase, timed, objects)
                    truths = [o for o in gt.objects.values() if o.color == colour]
                    label = f"scene {i} {phrase!r}"
                    missed, false = _score(
                        cluttered, found, truths, match_mm / 1000.0, label, single=False
                    )
                    if detector == "color":
                        causes.extend(_causes(label, phrase, missed, false, obs, objects, gt))
            if dino is not None:
                prompt = " . ".join(p for p, _ in _asks(task, dict(info.parameters)))
                for o in obs:
                    dino.detect(o, prompt)
            if progress:
                print(f"scene {i + 1}/{scenes} {task} v{variation}", file=sys.stderr)
    backend.close()
    clutter_scenes = len([i for i in range(scenes) if TASK_ORDER[i % 5] == "stack_blocks"])
    result = overall.summary(scenes, frames)
    # detect_objects_3d calls the detector once per frame and phrase: per-frame latency
    result.update(timed.summary())
    result["median_scene_ms"] = float(np.median(scene_times) * 1000.0)
    result["median_scene_cpu_ms"] = float(np.median(scene_cpu) * 1000.0)
    conditions["load_average_1min_end"] = os.getloadavg()[0]
    result["timing"] = conditions
    result.update(
        {
            "detector": detector,
            "scenes": scenes,
            "seed": seed,
            "cameras": list(cameras),
            "frames": frames,
            "match_mm": match_mm,
            "depth_noise": depth_noise,
            "light": light,
            "randomize": randomize,
            "hints": hints,
            "per_task": {
                t: per_task[t].summary(scenes // 5 + (TASK_ORDER.index(t) < scenes % 5), 0)
                for t in TASK_ORDER
            },
            "cluttered_stack_blocks": cluttered.summary(
                clutter_scenes, clutter_scenes * len(cameras)
            ),
            "missing": overall.missing + cluttered.missing,
            "false": overall.phantoms + cluttered.phantoms,
            "causes": causes,
        }
    )
    if dino is not None:
        result["dino_median_latency_ms"] = float(np.median(dino.times) * 1000.0)
        result["dino_median_latency_cpu_ms"] = float(np.median(dino.cpu) * 1000.0)
        result["dino_model"] = dino_model or "tiny random-weight GroundingDINO (timing only)"
    return result


def _causes(
    label: str,
    phrase: str,
    missed: list[Any],
    false: list[Any],
    obs: list[Observation],
    objects: tuple[ObjectDescription, ...],
    gt: Any,
) -> list[dict[str, str]]:
    """Why each miss and false detection of the colour detector happened (read after
    detecting, from the same frames, with the ground truth only to say where to look).

    A miss is put down to ``segmentation`` (no region within 25 mm of the object in any
    camera), ``shape`` (a region there, its form scored below the detector's threshold in every
    camera) or ``colour`` (its form fits in some camera, its colour was not matched); where
    every camera found it, to ``fusion``. A false detection is ``mistaken`` (a true object of
    another colour or kind taken for the phrase; the detail names it) or a ``phantom`` (no
    true object within 25 mm).
    """
    if not missed and not false:
        return []
    from hammr.perception.color_detector import (
        ColorDetector,
        describe_regions,
        frame_lightings,
        hint_for,
        kind_score,
        plane_lab,
    )
    from hammr.perception.colors import match_color, name_color
    from hammr.perception.ground import _contexts
    from hammr.perception.phrases import parse_phrase

    query = parse_phrase(phrase)
    min_score = ColorDetector().min_score
    prefer = tuple(str(d.color) for d in objects if d.color for _ in range(max(1, d.count)))
    out: list[dict[str, str]] = []
    frames: list[tuple[str, list[Any] | None, Any]] = []  # camera, regions, plausible lights
    for o, ctx in zip(obs, _contexts(obs, objects, None), strict=True):
        if ctx.plane is None:
            frames.append((o.camera, None, None))
            continue
        regions = describe_regions(o, plane=ctx.plane, robot=ctx.robot)
        lights = frame_lightings(regions, plane_lab(o, ctx.plane), prefer)
        frames.append((o.camera, regions, lights))
    hint = hint_for(query, objects)
    kind = str(query.kind)
    want = query.color or (hint.color if hint is not None else None)
    for truth in missed:
        notes: list[str] = []
        shape_ok = colour_ok = False
        for camera, found, lights in frames:
            if found is None:
                notes.append(f"{camera}: no plane")
                continue
            near = [
                r
                for r in found
                if float(np.linalg.norm(np.median(r.points, axis=0)[:2] - truth.position[:2]))
                < 0.025
            ]
            if not near:
                notes.append(f"{camera}: no region")
                continue
            best = max(near, key=lambda x: kind_score(x, kind, hint))
            score = kind_score(best, kind, hint)
            # the name under the fitted light, then any other the frame's plausible lights give
            names = [name_color(best.lab, lighting=lt, prefer=prefer)[0] for lt in lights]
            named = "/".join(dict.fromkeys(names))
            shape_ok |= score >= min_score
            cands = [r for r in found if kind_score(r, kind, hint) >= min_score]
            matched = want is None or any(
                cands[i] is best
                for i, _ in match_color(
                    str(want),
                    [r.lab for r in cands],
                    lighting=lights[0],
                    prefer=prefer,
                    alternatives=lights[1:],
                )
            )
            colour_ok |= score >= min_score and matched
            notes.append(f"{camera}: {kind} score {score:.2f}, named {named}")
        cause = (
            "fusion"
            if colour_ok
            else "colour"
            if shape_ok
            else "shape"
            if any("score" in n for n in notes)
            else "segmentation"
        )
        out.append(
            {"what": f"missed {label} {truth.body}", "cause": cause, "detail": "; ".join(notes)}
        )
    for det in false:
        role, obj = min(
            gt.objects.items(),
            key=lambda kv: float(np.linalg.norm(kv[1].position - det.position)),
        )
        d = float(np.linalg.norm(obj.position - det.position))
        what = f"{role} ({obj.color} {obj.kind})"
        out.append(
            {
                "what": f"false {label} at {np.round(det.position, 3).tolist()}",
                "cause": "mistaken" if d < 0.025 else "phantom",
                "detail": f"nearest true object {what} {d * 1000:.0f} mm away",
            }
        )
    return out


def _detect(
    fn: Callable[..., Any],
    obs: list[Observation],
    phrase: str,
    detector: Detector,
    objects: tuple[ObjectDescription, ...],
) -> list[Any]:
    kwargs: dict[str, Any] = {"detector": detector}
    if objects and "objects" in inspect.signature(fn).parameters:
        kwargs["objects"] = objects
    try:
        return list(fn(obs, phrase, **kwargs))
    except PerceptionError:
        return []


def main(argv: Sequence[str] | None = None) -> int:
    """Command-line entry point; prints a table and optionally writes JSON."""
    ap = argparse.ArgumentParser(prog="python -m hammr.benchmarks.perception", description=__doc__)
    ap.add_argument("--scenes", type=int, default=50)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--detector", choices=("color", "dino"), default="color")
    ap.add_argument("--cameras", default="front,overhead,wrist")
    ap.add_argument("--match-mm", type=float, default=25.0)
    ap.add_argument("--time-dino", action="store_true")
    ap.add_argument("--dino-model", default=None)
    ap.add_argument("--depth-noise", type=float, default=0.0)
    ap.add_argument("--light", choices=tuple(LIGHTS), default="nominal")
    ap.add_argument("--randomize", action="store_true")
    ap.add_argument("--no-hints", action="store_true")
    ap.add_argument("--json", default=None)
    ap.add_argument("--progress", action="store_true")
    args = ap.parse_args(argv)
    if args.scenes < 1:
        ap.error("--scenes must be at least 1")
    if not 0.0 <= args.depth_noise < 0.1:
        ap.error("--depth-noise must be a relative standard deviation in [0, 0.1)")
    res = run_bench(
        args.scenes,
        args.seed,
        detector=args.detector,
        cameras=tuple(c for c in args.cameras.split(",") if c),
        match_mm=args.match_mm,
        time_dino=args.time_dino,
        dino_model=args.dino_model,
        depth_noise=args.depth_noise,
        light=args.light,
        randomize=args.randomize,
        hints=not args.no_hints,
        progress=args.progress,
    )
    keys = (
        "objects",
        "detection_rate",
        "precision",
        "false_per_object_asked",
        "median_error_mm",
        "p95_error_mm",
        "max_error_mm",
    )
    print(f"{'':20s}" + "".join(f"{k:>24s}" for k in keys))
    rows = [("all", res), *res["per_task"].items(), ("cluttered", res["cluttered_stack_blocks"])]
    for name, row in rows:
        print(f"{name:20s}" + "".join(f"{row[k]:24.3f}" for k in keys))
    print(
        f"false detections per scene {res['false_per_scene']:.3f}, per camera frame "
        f"{res['false_per_frame']:.3f}; absent-colour asks {res['absent_colour_asks']}, "
        f"answered {res['absent_colour_false']}; first choice right {res['first_choice_rate']:.3f}"
    )
    print(
        f"detector time per frame ({res['detector']}), median (p95): all calls "
        f"{res['median_latency_ms']:.1f} ms wall ({res['p95_latency_ms']:.1f}), "
        f"{res['median_latency_cpu_ms']:.1f} ms CPU ({res['p95_latency_cpu_ms']:.1f}); "
        f"first call on a frame {res['median_first_latency_ms']:.1f} ms wall, "
        f"{res['median_first_latency_cpu_ms']:.1f} ms CPU"
    )
    print(
        f"grounding time per scene, median: {res['median_scene_ms']:.1f} ms wall, "
        f"{res['median_scene_cpu_ms']:.1f} ms CPU"
    )
    t = res["timing"]
    print(
        f"measured on CPUs {t['cpus_allowed']} of {t['machine_cpus']}, thread settings "
        + ", ".join(f"{k}={v}" for k, v in t["thread_env"].items())
        + f", load average {t['load_average_1min']:.1f} -> {t['load_average_1min_end']:.1f}"
        + ("" if t["one_core"] else " (NOT a one-core measurement: use taskset -c 0 and =1)")
    )
    if "dino_median_latency_ms" in res:
        print(f"GroundingDINO latency per frame: {res['dino_median_latency_ms']:.1f} ms")
    for m in res["missing"][:20]:
        print("missed:", m)
    for m in res["false"][:20]:
        print("false:", m)
    for c in res["causes"]:
        print(f"cause {c['cause']}: {c['what']} ({c['detail']})")
    if args.json:
        Path(args.json).write_text(json.dumps(res, indent=2) + "\n", encoding="utf-8")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
