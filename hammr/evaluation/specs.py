"""Which episodes an evaluation has: each one's task, variation, seed and instruction.

One function, :func:`plan_episodes`, makes them from the tasks, the number per task and the
evaluation's seed; the runner runs what it makes, and the journal checks every line it reads
against what it makes.
"""

from __future__ import annotations

from collections.abc import Sequence

from hammr.errors import InvalidInputError
from hammr.evaluation.records import EpisodeSpec

__all__ = ["SEED_STRIDE", "plan_episodes"]

SEED_STRIDE = 100_003
"""Episode ``i`` of an evaluation with seed ``s`` is laid out from seed ``s * SEED_STRIDE + i``."""


def plan_episodes(
    tasks: Sequence[str] | None = None,
    *,
    episodes: int = 15,
    seed: int = 0,
    variation: int | None = None,
) -> list[EpisodeSpec]:
    """Every episode of an evaluation, in task order.

    Episode ``i`` of a task uses variation ``i`` modulo the task's variations (or ``variation``
    for all), the task's phrasing ``i`` modulo its phrasings, and seed
    ``seed * SEED_STRIDE + i``.

    Raises:
        InvalidInputError: a bad number of episodes, seed, variation or task name.
    """
    from hammr.sim.tasks import get_task, task_names

    if isinstance(episodes, bool) or not isinstance(episodes, int) or episodes < 1:
        raise InvalidInputError("episodes must be a positive integer.")
    if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
        raise InvalidInputError("seed must be a non-negative integer.")
    names = list(dict.fromkeys(get_task(t).name for t in (tasks or task_names())))
    specs = []
    for name in names:
        task = get_task(name)
        if variation is not None and not (
            isinstance(variation, int) and 0 <= variation < task.num_variations
        ):
            raise InvalidInputError(
                f"variation must be from 0 to {task.num_variations - 1} for {name}, "
                f"got {variation!r}."
            )
        for episode in range(episodes):
            v = episode % task.num_variations if variation is None else variation
            phrasings = task.descriptions(v)
            command = phrasings[episode % len(phrasings)]
            specs.append(EpisodeSpec(name, episode, v, seed * SEED_STRIDE + episode, command))
    return specs
