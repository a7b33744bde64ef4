"""hammr.shutdown: every ending signal acts as Ctrl-C once; every later one is a note."""

from __future__ import annotations

import signal

import pytest

from hammr.shutdown import ENDING, EXIT_STATUS, Shutdown

OTHERS = [s for s in ENDING if s != signal.SIGINT]


@pytest.mark.parametrize("signum", ENDING, ids=lambda s: s.name)
def test_the_first_signal_interrupts_and_every_later_one_is_noted(signum: int) -> None:
    before = {s: signal.getsignal(s) for s in ENDING}
    with Shutdown() as ending:
        with pytest.raises(KeyboardInterrupt):
            signal.raise_signal(signum)
        for later in ENDING:  # a double Ctrl-C, a SIGTERM then a Ctrl-C: nothing is raised
            signal.raise_signal(later)
    assert ending.signum == signum and ending.later == list(ENDING)
    assert {s: signal.getsignal(s) for s in ENDING} == before


def test_exit_statuses() -> None:
    assert EXIT_STATUS[signal.SIGINT] == 130
    assert EXIT_STATUS[signal.SIGTERM] == EXIT_STATUS[signal.SIGHUP] == 0
    for signum in (signal.SIGQUIT, signal.SIGUSR1, signal.SIGUSR2):
        with Shutdown() as ending, pytest.raises(KeyboardInterrupt):
            signal.raise_signal(signum)
        assert ending.exit_status == 128 + signum


def test_while_waking_a_signal_calls_the_transport_instead_of_raising() -> None:
    calls: list[bool] = []
    with Shutdown() as ending:
        with ending.waking(calls.append):
            signal.raise_signal(signal.SIGTERM)
            signal.raise_signal(signal.SIGINT)
        ending.hold()
        signal.raise_signal(signal.SIGINT)  # held: nothing is called, nothing raised
    assert calls == [True, False] and ending.name == "SIGTERM"
    assert ending.later == [signal.SIGINT, signal.SIGINT]


def test_a_nested_shutdown_hands_its_signal_to_the_outer_one() -> None:
    with Shutdown() as outer:
        with Shutdown() as inner, pytest.raises(KeyboardInterrupt):
            signal.raise_signal(signal.SIGHUP)
        signal.raise_signal(signal.SIGINT)  # the outer one is ending too: a note, not a raise
    assert inner.name == "SIGHUP" and outer.name == "SIGHUP"
    assert outer.later == [signal.SIGINT]


def test_a_signal_before_waking_is_handed_to_the_transport_at_once() -> None:
    calls: list[bool] = []
    with Shutdown() as ending:
        with pytest.raises(KeyboardInterrupt):
            signal.raise_signal(signal.SIGUSR1)
        with ending.waking(calls.append):
            pass
    assert calls == [True]
