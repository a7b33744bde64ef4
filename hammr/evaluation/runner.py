"""The one evaluation runner: which episodes, where they run, what is kept as they finish.

``evaluate()`` plans the episodes from the tasks, the number per task and the seed, skips those a
resumed journal already holds, runs the rest in this process, in worker processes or on Ray, and
hands each record to the journal and the progress display as it finishes. Ctrl-C raises
:class:`EvaluationInterrupted`, which carries every record that finished.
"""

from __future__ import annotations

import os
import sys
from collections.abc import Callable, Iterator, Sequence
from typing import TYPE_CHECKING, Any

from hammr.errors import HammrError, InvalidInputError
from hammr.evaluation.episode import EpisodeOptions
from hammr.evaluation.executors import run_in_process, run_on_ray, run_on_workers
from hammr.evaluation.journal import Journal
from hammr.evaluation.progress import Progress
from hammr.evaluation.records import EpisodeRecord, EpisodeSpec
from hammr.evaluation.specs import SEED_STRIDE, plan_episodes

if TYPE_CHECKING:
    from hammr.perception.detector import Detector

__all__ = ["SEED_STRIDE", "EvaluationInterrupted", "evaluate", "plan_episodes"]


class EvaluationInterrupted(HammrError):
    """The evaluation was interrupted (Ctrl-C); ``records`` holds every episode that finished.

    Attributes:
        records: the finished episodes (those of a resumed journal included).
        total: how many episodes the evaluation has in all.
    """

    def __init__(self, records: list[EpisodeRecord], total: int) -> None:
        super().__init__(f"Interrupted after {len(records)} of {total} episodes.")
        self.records = records
        self.total = total


def evaluate(
    tasks: Sequence[str] | None = None,
    *,
    episodes: int = 15,
    seed: int = 0,
    variation: int | None = None,
    detector: Detector | None = None,
    depth_noise: float = 0.0,
    workers: int = 1,
    ray: bool = False,
    ray_address: str | None = None,
    jsonl: str | os.PathLike[str] | None = None,
    resume: bool = False,
    randomize: bool = False,
    video_dir: str | os.PathLike[str] | None = None,
    fps: float = 25.0,
    progress: bool | None = False,
    on_record: Callable[[EpisodeRecord], object] | None = None,
    on_journal_problem: Callable[[str], object] | None = None,
) -> list[EpisodeRecord]:
    """Run ``episodes`` episodes of each task; the records, in task and episode order.

    Args:
        tasks: task names (``None``: all five).
        episodes, seed, variation: which episodes (see :func:`plan_episodes`).
        detector: the 2D detector (``None``: the embedded colour detector); it must pickle
            when ``workers > 1`` or ``ray``.
        depth_noise: Gaussian depth noise of every camera, its standard deviation a fraction of
            the range (0.003: 3 mm at 1 m), added to a randomised world's own (see
            ``MujocoBackend``).
        workers: episodes run in this many processes (1: in this process).
        ray: run the episodes as Ray tasks instead (``ray_address``: the cluster, ``None`` a
            local instance or the one this process already joined).
        jsonl: write one line per finished episode here, flushed as each finishes.
        resume: continue the evaluation ``jsonl`` holds (same options), running only the
            episodes it lacks or holds in lines that fail their checks (see
            :func:`hammr.evaluation.journal.check_journal`).
        randomize: lay every episode out in the simulator's randomised world.
        video_dir: record each episode to ``video_dir/<task>-<episode>.mp4``.
        fps: frame rate of those videos.
        progress: a progress bar on stderr (``None``: only when stderr is a terminal).
        on_record: called with each record as its episode finishes.
        on_journal_problem: called, on ``resume``, with one sentence per journal line that is
            not believed (and so not counted: its episode runs again) and per doubt about the
            whole journal, before any episode runs (``None``: each is printed to stderr as
            ``resume: <sentence>``).

    Every record is the same for any ``workers`` (apart from wall times): an episode depends
    only on its seed.

    Raises:
        InvalidInputError: bad arguments, or a journal of another evaluation.
        EvaluationInterrupted: Ctrl-C; it carries the records that finished.
    """
    specs = plan_episodes(tasks, episodes=episodes, seed=seed, variation=variation)
    if isinstance(workers, bool) or not isinstance(workers, int) or workers < 1:
        raise InvalidInputError("workers must be a positive integer.")
    from hammr.sim.backend import MAX_DEPTH_NOISE

    if (
        isinstance(depth_noise, bool)
        or not isinstance(depth_noise, (int, float))
        or not 0.0 <= depth_noise <= MAX_DEPTH_NOISE
    ):
        raise InvalidInputError(
            f"depth_noise must be a fraction of the range from 0 to {MAX_DEPTH_NOISE}, got "
            f"{depth_noise!r}."
        )
    if resume and jsonl is None:
        raise InvalidInputError("resume needs the journal to continue: give jsonl (--jsonl).")
    options = EpisodeOptions(
        depth_noise=depth_noise,
        detector=detector,
        randomize=randomize,
        video_dir=None if video_dir is None else os.fspath(video_dir),
        fps=float(fps),
    )
    config = {
        "tasks": sorted({s.task for s in specs}),
        "episodes": episodes,
        "seed": seed,
        "variation": variation,
        "depth_noise": depth_noise,
        "detector": None if detector is None else type(detector).__name__,
        "randomize": randomize,
    }
    journal = Journal(jsonl, config, resume=resume, specs=specs) if jsonl is not None else None
    for problem in journal.problems if journal is not None else ():
        _tell(on_journal_problem, problem)
    wanted = {s.key for s in specs}
    finished = [r for r in (journal.finished if journal else []) if r.key in wanted]
    done = {r.key for r in finished}
    todo = [s for s in specs if s.key not in done]
    records = list(finished)
    bar = Progress(len(specs), enabled=progress, finished=finished)
    running = _execute(todo, options, workers, ray, ray_address)
    try:
        for record in running:
            records.append(record)
            if journal is not None:
                journal.append(record)
            bar.update(record)
            if on_record is not None:
                on_record(record)
    except KeyboardInterrupt:
        _close(running)  # stop the workers before anything else is said
        bar.close()
        raise EvaluationInterrupted(_ordered(records, specs), len(specs)) from None
    finally:
        _close(running)  # wherever the loop stopped, its workers stop now, not at exit
        bar.close()
        if journal is not None:
            journal.close()
    return _ordered(records, specs)


def _tell(on_journal_problem: Callable[[str], object] | None, problem: str) -> None:
    if on_journal_problem is None:
        print(f"resume: {problem}", file=sys.stderr)
    else:
        on_journal_problem(problem)


def _execute(
    specs: Sequence[EpisodeSpec],
    options: EpisodeOptions,
    workers: int,
    ray: bool,
    ray_address: str | None,
) -> Iterator[EpisodeRecord]:
    if not specs:
        return iter(())
    if ray:
        return run_on_ray(specs, options, ray_address)
    if workers > 1:
        return run_on_workers(specs, options, min(workers, len(specs)))
    return run_in_process(specs, options)


def _close(running: Iterator[EpisodeRecord]) -> None:
    """Close an executor's generator (its workers stop), a second Ctrl-C meanwhile included."""
    close = getattr(running, "close", None)
    if close is None:
        return
    for _ in range(3):
        try:
            close()
            return
        except KeyboardInterrupt:
            continue


def _ordered(records: Sequence[EpisodeRecord], specs: Sequence[EpisodeSpec]) -> list[EpisodeRecord]:
    rank: dict[Any, int] = {s.key: i for i, s in enumerate(specs)}
    return sorted(records, key=lambda r: rank.get(r.key, len(rank)))
