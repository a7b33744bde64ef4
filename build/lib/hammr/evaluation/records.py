"""What one evaluation episode is (its spec) and what it gave (its record), as plain data.

An :class:`EpisodeSpec` fully determines an episode: the task, its index, the variation, the
seed the scene is laid out from and the instruction. Running the same spec gives the same
record (apart from wall-clock times) in any process, on any worker.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, fields
from typing import Any

__all__ = ["EpisodeRecord", "EpisodeSpec"]


@dataclass(frozen=True)
class EpisodeSpec:
    """One episode to run.

    Attributes:
        task: canonical task name.
        episode: index of the episode within its task (0-based).
        variation: task variation.
        seed: the seed the simulator lays the scene out from.
        command: the instruction given to the planner.
    """

    task: str
    episode: int
    variation: int
    seed: int
    command: str

    @property
    def key(self) -> tuple[str, int]:
        """``(task, episode)``: unique within one evaluation."""
        return (self.task, self.episode)


@dataclass(frozen=True)
class EpisodeRecord:
    """One scored episode (times in seconds; ``sim_time`` is robot time).

    Attributes:
        task, episode, variation, seed, command: the episode's :class:`EpisodeSpec`.
        success: ``EpisodeResult.success``: the plan executed in full and the simulator's
            scorer judged the task solved; ``executed`` and ``solved`` say the two apart.
        error: why the episode failed before or during motion, or ``None``.
        wall_time: wall seconds of the whole episode.
        planning_time, perception_time: wall seconds of those stages.
        sim_time: robot seconds spent moving.
        risk: the plan's risk level (the task's complexity), or ``None`` if nothing was
            planned.
        cause: a short failure cause for tables (``None`` on success), e.g.
            ``"perception"``, ``"close_gripper failed"``, ``"not solved"``.
        video: the episode's video file, or ``None``.
        executed: every step of the plan was carried out and succeeded.
        solved: the scorer judged the task solved (after some action or at the end), or
            ``None`` when nothing was scored.
        layout_draws: how many layouts the simulator drew before it kept this episode's
            (from its evaluation interface, ``Layout.info["layout_draws"]``), or ``None`` where
            the simulator does not say.
    """

    task: str
    episode: int
    variation: int
    seed: int
    command: str
    success: bool
    error: str | None
    wall_time: float
    planning_time: float
    perception_time: float
    sim_time: float
    risk: str | None = None
    cause: str | None = None
    video: str | None = None
    layout_draws: int | None = None
    executed: bool = False
    solved: bool | None = None

    @property
    def key(self) -> tuple[str, int]:
        """``(task, episode)``: unique within one evaluation."""
        return (self.task, self.episode)

    @property
    def spec(self) -> EpisodeSpec:
        """The spec this record answers."""
        return EpisodeSpec(self.task, self.episode, self.variation, self.seed, self.command)

    def to_dict(self) -> dict[str, Any]:
        """Plain JSON-ready data."""
        return asdict(self)

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> EpisodeRecord:
        """The record of :meth:`to_dict`'s data (unknown keys are ignored)."""
        names = {f.name for f in fields(cls)}
        return cls(**{k: v for k, v in data.items() if k in names})

    def outcome(self) -> tuple[object, ...]:
        """Everything the seed determines (no wall times): equal across workers."""
        return (
            self.task,
            self.episode,
            self.variation,
            self.seed,
            self.command,
            self.success,
            self.executed,
            self.solved,
            self.error,
            round(self.sim_time, 6),
            self.risk,
            self.cause,
        )
