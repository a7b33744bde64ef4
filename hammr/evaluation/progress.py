"""The evaluation's progress bar: done / total, successes so far, time left (tqdm).

Shown on stderr only when it is a terminal (or when asked); otherwise silent.
"""

from __future__ import annotations

import sys
from collections.abc import Iterable

from hammr.evaluation.records import EpisodeRecord

__all__ = ["Progress"]


class Progress:
    """A tqdm bar over ``total`` episodes.

    Args:
        total: episodes in the evaluation.
        enabled: show it; ``None`` shows it only when stderr is a terminal.
        finished: episodes a resumed journal already holds (counted, not timed).
    """

    def __init__(
        self,
        total: int,
        *,
        enabled: bool | None = None,
        finished: Iterable[EpisodeRecord] = (),
    ) -> None:
        before = list(finished)
        self.total = total
        self.done = len(before)
        self.successes = sum(r.success for r in before)
        show = sys.stderr.isatty() if enabled is None else enabled
        self._bar = None
        if show:
            from tqdm import tqdm

            self._bar = tqdm(
                total=total,
                initial=self.done,
                unit="episode",
                dynamic_ncols=True,
                file=sys.stderr,
                leave=True,
            )
            self._postfix()

    def update(self, record: EpisodeRecord) -> None:
        """One more episode finished."""
        self.done += 1
        self.successes += bool(record.success)
        if self._bar is not None:
            self._bar.update(1)
            self._postfix()
            if not record.success:
                self._bar.write(
                    f"  FAIL {record.task} #{record.episode} v{record.variation}: "
                    f"{record.error or record.cause or 'not solved'}",
                    file=sys.stderr,
                )

    def _postfix(self) -> None:
        assert self._bar is not None
        self._bar.set_postfix_str(f"{self.successes}/{self.done} solved", refresh=True)

    def close(self) -> None:
        """Finish the bar (idempotent)."""
        if self._bar is not None:
            self._bar.close()
            self._bar = None
