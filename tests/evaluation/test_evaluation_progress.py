"""The progress bar: done / total and successes so far; silent when stderr is no terminal."""

from __future__ import annotations

from hammr.evaluation import EpisodeRecord
from hammr.evaluation.progress import Progress


def _record(episode: int, success: bool) -> EpisodeRecord:
    return EpisodeRecord(
        "reach_target", episode, 0, episode, "c", success, None, 1.0, 0.0, 0.0, 1.0
    )


def test_counts_include_a_resumed_journal_and_the_bar_shows_them(capsys) -> None:
    bar = Progress(4, enabled=True, finished=[_record(0, True)])
    bar.update(_record(1, False))
    bar.update(_record(2, True))
    bar.close()
    assert (bar.done, bar.successes) == (3, 2)
    err = capsys.readouterr().err
    assert "3/4" in err and "2/3 solved" in err and "FAIL reach_target #1" in err


def test_silent_when_stderr_is_not_a_terminal(capsys) -> None:
    bar = Progress(2)  # pytest's captured stderr is not a terminal
    bar.update(_record(0, True))
    bar.close()
    assert bar.done == 1 and capsys.readouterr().err == ""
