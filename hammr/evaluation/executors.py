"""Where episodes run: in this process, in N worker processes, or on a Ray cluster.

Each executor yields records as episodes finish (not in order). Workers are started with one
render thread each (Mesa's software renderer, llvmpipe, would otherwise start a thread per core
in every worker) and one math-library thread, and they ignore Ctrl-C: the parent process handles
it, stops the workers and keeps what finished.
"""

from __future__ import annotations

import contextlib
import logging
import multiprocessing
import os
import signal
from collections.abc import Iterator, Sequence
from concurrent.futures import ProcessPoolExecutor, as_completed
from concurrent.futures.process import BrokenProcessPool
from typing import Any

from hammr.errors import BackendError, InvalidInputError
from hammr.evaluation.episode import EpisodeOptions, run_episode
from hammr.evaluation.records import EpisodeRecord, EpisodeSpec

__all__ = ["WORKER_ENVIRONMENT", "run_in_process", "run_on_ray", "run_on_workers"]

WORKER_ENVIRONMENT: dict[str, str] = {
    "LP_NUM_THREADS": "1",  # llvmpipe render threads
    "OMP_NUM_THREADS": "1",
    "OPENBLAS_NUM_THREADS": "1",
    "MKL_NUM_THREADS": "1",
    "MUJOCO_GL": os.environ.get("MUJOCO_GL", "egl"),
    "LITELLM_LOCAL_MODEL_COST_MAP": "True",
}
"""Environment of every worker process (one render thread, one math thread)."""


def run_in_process(
    specs: Sequence[EpisodeSpec], options: EpisodeOptions
) -> Iterator[EpisodeRecord]:
    """One episode after another in this process."""
    for spec in specs:
        yield run_episode(spec, options)


_OPTIONS: EpisodeOptions | None = None


def _init_worker(options: EpisodeOptions) -> None:
    global _OPTIONS
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    _OPTIONS = options


def _worker_episode(spec: EpisodeSpec) -> EpisodeRecord:
    assert _OPTIONS is not None, "worker not initialised"
    return run_episode(spec, _OPTIONS)


@contextlib.contextmanager
def _environment(values: dict[str, str]) -> Iterator[None]:
    """``os.environ`` with ``values`` set, restored afterwards (for starting workers)."""
    saved = {k: os.environ.get(k) for k in values}
    os.environ.update(values)
    try:
        yield
    finally:
        for key, value in saved.items():
            if value is None:
                os.environ.pop(key, None)
            else:
                os.environ[key] = value


def run_on_workers(
    specs: Sequence[EpisodeSpec], options: EpisodeOptions, workers: int
) -> Iterator[EpisodeRecord]:
    """Episodes spread over ``workers`` fresh processes (spawned, so nothing is inherited).

    A worker that dies (a crash in a native library) fails the evaluation with a BackendError
    instead of hanging it.
    """
    context = multiprocessing.get_context("spawn")
    with _environment(WORKER_ENVIRONMENT):
        executor = ProcessPoolExecutor(
            workers, mp_context=context, initializer=_init_worker, initargs=(options,)
        )
    finished = False
    try:
        with _sigint_ignored():  # workers start (on submit) with Ctrl-C ignored from birth
            futures = [executor.submit(_worker_episode, spec) for spec in specs]
        try:
            for future in as_completed(futures):
                yield future.result()
        except BrokenProcessPool as exc:
            raise BackendError(f"An evaluation worker died: {exc}") from None
        finished = True
    finally:
        if not finished:  # interrupted: stop the workers now, keep what finished
            _stop_workers(executor)
        executor.shutdown(wait=True)


@contextlib.contextmanager
def _sigint_ignored() -> Iterator[None]:
    """Ctrl-C ignored while worker processes are started (in the main thread), so that a
    Ctrl-C sent to the whole process group, as a terminal sends it, cannot reach a worker
    before its initializer ignores it (a traceback from a half-started worker); a process
    started meanwhile inherits the ignored signal. Restored afterwards."""
    try:
        previous = signal.signal(signal.SIGINT, signal.SIG_IGN)
    except ValueError:  # not the main thread: signals are the main thread's business
        yield
        return
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, previous)


def _stop_workers(executor: ProcessPoolExecutor, grace: float = 5.0) -> None:
    """Cancel what has not started, end the workers (terminate, then kill what still runs
    after ``grace`` seconds) and wait for them, so that none outlives the evaluation."""
    processes = list((getattr(executor, "_processes", None) or {}).values())
    executor.shutdown(wait=False, cancel_futures=True)
    for process in processes:
        with contextlib.suppress(Exception):
            process.terminate()
    for process in processes:
        with contextlib.suppress(Exception):
            process.join(grace)
            if process.is_alive():
                process.kill()
                process.join(grace)


def run_on_ray(
    specs: Sequence[EpisodeSpec], options: EpisodeOptions, address: str | None
) -> Iterator[EpisodeRecord]:
    """Episodes as Ray tasks (one CPU each) on the cluster at ``address``.

    ``address`` ``None`` starts a local Ray instance (or uses the one this process already
    connected to with ``ray.init``); ``"auto"`` finds a running cluster.
    """
    try:
        import ray
    except ImportError:
        raise InvalidInputError("--ray needs the Ray extra: pip install 'hammr[ray]'.") from None
    started = False
    if not ray.is_initialized():
        kwargs: dict[str, Any] = {
            "include_dashboard": False,
            "log_to_driver": False,
            "logging_level": logging.WARNING,  # no start-up chatter on the evaluation's stderr
        }
        if address is not None:
            kwargs["address"] = address
        ray.init(**kwargs)
        started = True
    try:
        remote = ray.remote(num_cpus=1)(run_episode).options(
            runtime_env={"env_vars": WORKER_ENVIRONMENT}
        )
        shared = ray.put(options)
        pending = [remote.remote(spec, shared) for spec in specs]
        try:
            while pending:
                done, pending = ray.wait(pending, num_returns=1)
                for ref in done:
                    yield ray.get(ref)
        except BaseException:
            # A local instance this call started ends with its workers at ray.shutdown()
            # below; cancelling its tasks first races with their replies (an interrupt reaches
            # the workers too), which Ray's task manager can take for a fatal inconsistency
            # and end this process. Tasks on a cluster that outlives the call are cancelled.
            if not (started and address is None):
                for ref in pending:
                    ray.cancel(ref, force=True)
            raise
    finally:
        if started:
            ray.shutdown()
