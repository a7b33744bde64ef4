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


def test_a_deferred_section_is_not_cut_its_interrupt_comes_at_its_end() -> None:
    from hammr.shutdown import deferred

    done: list[str] = []
    with Shutdown() as ending, pytest.raises(KeyboardInterrupt), deferred():
        signal.raise_signal(signal.SIGTERM)
        done.append("record")  # an audit record and its anchor: written whole
        signal.raise_signal(signal.SIGINT)
        done.append("anchor")
    assert done == ["record", "anchor"] and ending.name == "SIGTERM"
    assert ending.later == [signal.SIGINT]
    with Shutdown(), deferred():  # nothing pending is left behind for the next section
        pass


def test_an_audit_record_cut_by_a_signal_is_still_whole(tmp_path) -> None:
    from hammr.audit import AuditLog, verify

    log = AuditLog(tmp_path / "audit.jsonl")
    log.record("first")
    anchor_written = AuditLog._write_anchor

    def signalled(self: AuditLog) -> None:  # a SIGTERM between a record and its anchor
        signal.raise_signal(signal.SIGTERM)
        anchor_written(self)

    with Shutdown(), pytest.raises(KeyboardInterrupt):
        AuditLog._write_anchor = signalled  # type: ignore[method-assign]
        try:
            log.record("second")
        finally:
            AuditLog._write_anchor = anchor_written  # type: ignore[method-assign]
    assert verify(tmp_path / "audit.jsonl").ok
    log.record("third")  # the next writer takes the log up
    assert verify(tmp_path / "audit.jsonl").ok
