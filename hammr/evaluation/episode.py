"""Run one :class:`~hammr.evaluation.records.EpisodeSpec` in this process.

Each process keeps one simulated backend (and its renderer) for all the episodes it runs; an
episode's outcome depends only on its spec, never on what ran before in the process.
"""

from __future__ import annotations

import logging
import time
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

from hammr.errors import HammrError
from hammr.evaluation.records import EpisodeRecord, EpisodeSpec

if TYPE_CHECKING:
    from hammr.perception.detector import Detector
    from hammr.pipeline import EpisodeResult
    from hammr.progress import RunEvent
    from hammr.sim import MujocoBackend

__all__ = ["EpisodeOptions", "failure_cause", "run_episode"]

log = logging.getLogger(__name__)


@dataclass(frozen=True)
class EpisodeOptions:
    """What every episode of one evaluation shares (picklable: sent to each worker once).

    Attributes:
        depth_noise: relative depth noise of the simulated cameras.
        detector: the 2D detector, or ``None`` for the embedded colour detector.
        randomize: lay each episode out in a randomised world (the simulator's
            ``MujocoBackend(randomize=True)``: lights, sizes, shades, cameras, noise).
        video_dir: record each episode's front camera to ``video_dir/<task>-<episode>.mp4``,
            or ``None``.
        fps: frame rate of those videos, frames per simulated second.
    """

    depth_noise: float = 0.0
    detector: Detector | None = None
    randomize: bool = False
    video_dir: str | None = None
    fps: float = 25.0


_BACKENDS: dict[tuple[float, bool], MujocoBackend] = {}
"""This process's backends, one per (depth noise, randomised)."""


def _backend(options: EpisodeOptions) -> MujocoBackend:
    from hammr.sim import MujocoBackend

    key = (options.depth_noise, options.randomize)
    backend = _BACKENDS.get(key)
    if backend is None:
        backend = MujocoBackend(depth_noise=options.depth_noise, randomize=options.randomize)
        _BACKENDS[key] = backend
    return backend


def failure_cause(result: EpisodeResult) -> str | None:
    """A short cause for a table: which stage or step failed; ``None`` on success."""
    if result.success:
        return None
    if result.scene is None:
        return "perception"
    execution = result.execution
    if execution is not None and execution.failed_step is not None:
        failed = execution.outcomes[-1]
        return f"{failed.primitive.value} failed"
    if result.error is not None and (execution is None or not execution.outcomes):
        # grounding (no way in, a goal out of reach), the approval or the scene check
        # refused the plan: nothing moved
        return "refused before motion"
    return "not solved"


def run_episode(spec: EpisodeSpec, options: EpisodeOptions) -> EpisodeRecord:
    """Plan, approve (the named benchmark approver), sense, perceive and move; then score.

    A command the planner refuses or any other hammr error counts as a failed episode; the
    record says why. Never raises a HammrError.
    """
    from hammr.approval import always_approve
    from hammr.pipeline import run
    from hammr.planner import Planner

    backend = _backend(options)
    started = time.perf_counter()
    video = _video_path(spec, options)
    recording: list[Any] = []

    def on_loaded(task: object) -> None:
        if video is not None:
            from hammr.video import EpisodeVideo

            recording.append(EpisodeVideo(backend, video, fps=options.fps).start())

    def on_progress(event: RunEvent) -> None:
        for rec in recording:
            rec.on_event(event)  # the step and the detections drawn in the video

    risk = cause = None
    draws = None
    executed, solved = False, None
    try:
        result = run(
            spec.command,
            approve=always_approve,
            backend=backend,
            planner=Planner(),
            detector=options.detector,
            seed=spec.seed,
            variation=spec.variation,
            scorer=backend.scorer,  # the evaluation holds the scorer, never the agents
            on_task_loaded=on_loaded,
            progress=on_progress if video is not None else None,
            **_run_extras(options),
        )
        if result.interrupted:  # Ctrl-C stopped the arm: the evaluation stops, not the episode
            raise KeyboardInterrupt
        success, error = result.success, result.error
        executed, solved = result.executed, result.solved
        timings, sim_time = dict(result.timings), result.sim_time
        risk, cause = result.plan.risk.name, failure_cause(result)
        draws = _layout_draws(backend) if result.task is not None else None
    except HammrError as exc:  # a command the planner refused counts as a failure
        success, error, timings, sim_time = False, str(exc), {}, 0.0
        cause = type(exc).__name__
    finally:
        for rec in recording:
            rec.close()
    record = EpisodeRecord(
        task=spec.task,
        episode=spec.episode,
        variation=spec.variation,
        seed=spec.seed,
        command=spec.command,
        success=success,
        error=error,
        wall_time=time.perf_counter() - started,
        planning_time=timings.get("planning", 0.0),
        perception_time=timings.get("perception", 0.0),
        sim_time=sim_time,
        risk=risk,
        cause=cause,
        video=None if video is None else str(video),
        layout_draws=draws,
        executed=executed,
        solved=solved,
    )
    log.info(
        "%s %s #%d v%d: %r%s",
        "ok  " if success else "FAIL",
        spec.task,
        spec.episode,
        spec.variation,
        spec.command,
        "" if success else f" - {error}",
    )
    return record


def _run_extras(options: EpisodeOptions) -> dict[str, Any]:
    """Keyword arguments of run() that only some options need."""
    extras: dict[str, Any] = {}
    return extras


def _video_path(spec: EpisodeSpec, options: EpisodeOptions) -> Path | None:
    if options.video_dir is None:
        return None
    return Path(options.video_dir) / f"{spec.task}-{spec.episode:03d}.mp4"


def _layout_draws(backend: MujocoBackend) -> int | None:
    """Layouts drawn for this episode's scene (the simulator's evaluation interface)."""
    try:
        value = backend.ground_truth().info.get("layout_draws")
    except HammrError:
        return None
    return int(value) if isinstance(value, int) and not isinstance(value, bool) else None
