"""Attacks on the evaluation journal that ``--resume`` reads: nothing forged or broken is counted.

Episodes here are made by a stand-in executor (no simulator): even episodes succeed, odd ones
fail, so a test sees at once which episodes were run again and which records were believed.
Three attackers rewrite the journal: one who edits lines in place, one who also recomputes the
chain (but has no key) and the key's holder, who re-signs the lines and the anchor, so that only
the records' own checks stand between the line and the count.
"""

from __future__ import annotations

import json
from collections.abc import Callable, Iterator, Sequence
from pathlib import Path
from typing import Any

import pytest

from hammr.errors import InvalidInputError
from hammr.evaluation import EpisodeRecord, EpisodeSpec, evaluate, runner
from hammr.evaluation import cli as eval_cli

TASK = "reach_target"


def _record(spec: EpisodeSpec) -> EpisodeRecord:
    """What an episode gives: even episodes succeed, odd ones fail at the gripper."""
    ok = spec.episode % 2 == 0
    return EpisodeRecord(
        task=spec.task,
        episode=spec.episode,
        variation=spec.variation,
        seed=spec.seed,
        command=spec.command,
        success=ok,
        error=None if ok else "Step 2 (close_gripper) failed: nothing was grasped.",
        wall_time=1.5,
        planning_time=0.01,
        perception_time=0.2,
        sim_time=2.0,
        risk="LOW",
        cause=None if ok else "close_gripper failed",
        layout_draws=1,
        executed=ok,
        solved=ok,
    )


@pytest.fixture
def ran(monkeypatch: pytest.MonkeyPatch) -> list[int]:
    """The episodes the stand-in executor ran, in order."""
    episodes: list[int] = []

    def run_in_process(specs: Sequence[EpisodeSpec], options: object) -> Iterator[EpisodeRecord]:
        for spec in specs:
            episodes.append(spec.episode)
            yield _record(spec)

    monkeypatch.setattr(runner, "run_in_process", run_in_process)
    return episodes


def _evaluate(journal: Path, *, resume: bool, told: list[str] | None = None) -> list[EpisodeRecord]:
    extra: dict[str, Any] = {} if told is None else {"on_journal_problem": told.append}
    return evaluate([TASK], episodes=4, seed=1, jsonl=journal, resume=resume, **extra)


def _lines(journal: Path) -> list[dict[str, Any]]:
    return [json.loads(line) for line in journal.read_text().splitlines()]


def _hash(entry: dict[str, Any]) -> str:
    from hammr.chain import digest

    return digest(json.dumps({k: v for k, v in entry.items() if k not in ("hash", "mac")},
                             sort_keys=True))  # fmt: skip


def _write(journal: Path, entries: list[dict[str, Any]], attacker: str) -> None:
    """Write ``entries`` back as ``attacker`` can: as they are (``edit``), re-chained without
    the key (``rechain``), or re-chained, re-signed and re-anchored with it (``resign``)."""
    if attacker in ("rechain", "resign"):
        prev = "0" * 64
        for seq, entry in enumerate(entries, start=1):
            entry.update(seq=seq, prev=prev)
            entry["hash"] = prev = _hash(entry)
            if attacker == "resign":
                from hammr.chain import mac

                entry["mac"] = mac(_key(), entry["hash"])
    text = "".join(json.dumps(e, sort_keys=True) + "\n" for e in entries)
    journal.write_text(text)
    if attacker == "resign":
        _anchor(journal, len(entries), entries[-1]["hash"])


def _anchor(journal: Path, lines: int, head: str) -> None:
    """Re-anchor ``journal`` at ``lines`` lines ending at ``head``, as the key's holder can."""
    from hammr.anchor import JOURNAL
    from hammr.evaluation.journal import anchor_path

    JOURNAL.write(anchor_path(journal), JOURNAL.make(journal, lines, head, _key()))


def _key() -> bytes:
    from hammr.installation import installation_key

    key = installation_key(create=False)
    assert key is not None
    return key


def _journal(tmp_path: Path, ran: list[int]) -> Path:
    journal = tmp_path / "eval.jsonl"
    _evaluate(journal, resume=False)
    assert ran == [0, 1, 2, 3]
    ran.clear()
    return journal


def _by_episode(records: list[EpisodeRecord]) -> dict[int, bool]:
    return {r.episode: r.success for r in records}


def test_a_resumed_journal_of_genuine_lines_runs_nothing_again(tmp_path: Path, ran) -> None:
    journal = _journal(tmp_path, ran)
    told: list[str] = []
    records = _evaluate(journal, resume=True, told=told)
    assert ran == [] and told == []
    assert _by_episode(records) == {0: True, 1: False, 2: True, 3: False}


def test_a_genuine_refused_episode_is_believed(tmp_path: Path, monkeypatch, ran) -> None:
    """An episode whose command the planner refused (no plan, no times) is a genuine line."""

    def refused(specs: Sequence[EpisodeSpec], options: object) -> Iterator[EpisodeRecord]:
        for spec in specs:
            ran.append(spec.episode)
            yield EpisodeRecord(
                spec.task, spec.episode, spec.variation, spec.seed, spec.command,
                success=False, error="No task matches.", wall_time=0.01, planning_time=0.0,
                perception_time=0.0, sim_time=0.0, cause="PlanningError",
            )  # fmt: skip

    monkeypatch.setattr(runner, "run_in_process", refused)
    journal = tmp_path / "eval.jsonl"
    _evaluate(journal, resume=False)
    ran.clear()
    _evaluate(journal, resume=True, told=(told := []))
    assert ran == [] and told == []


@pytest.mark.parametrize("attacker", ["edit", "rechain"])
def test_a_failed_episode_rewritten_as_a_success_is_run_again(
    tmp_path: Path, ran, attacker: str
) -> None:
    journal = _journal(tmp_path, ran)
    entries = _lines(journal)
    entries[2].update(success=True, executed=True, solved=True, error=None, cause=None)
    _write(journal, entries, attacker)
    told: list[str] = []
    records = _evaluate(journal, resume=True, told=told)
    assert 1 in ran  # the forged success is not counted: the episode runs again
    assert _by_episode(records)[1] is False
    assert any(t.startswith("line 3:") and f"re-running {TASK} episode 1" in t for t in told)
    assert sum(r.episode == 1 for r in records) == 1


def test_a_journal_stripped_of_its_chain_is_not_believed(tmp_path: Path, ran) -> None:
    journal = _journal(tmp_path, ran)
    entries = [
        {k: v for k, v in e.items() if k not in ("seq", "prev", "hash", "mac")}
        for e in _lines(journal)
    ]
    entries[2].update(success=True, executed=True, solved=True, error=None, cause=None)
    _write(journal, entries, "edit")
    told: list[str] = []
    records = _evaluate(journal, resume=True, told=told)
    assert sorted(ran) == [0, 1, 2, 3]
    assert _by_episode(records) == {0: True, 1: False, 2: True, 3: False}
    assert told[0].startswith("line 1:")


LIES: dict[str, Callable[[dict[str, Any]], None]] = {
    "success with an error, not executed": lambda e: e.update(success=True),
    "success as text": lambda e: e.update(success="false"),
    "success as a number": lambda e: e.update(success=0),
    "executed as text": lambda e: e.update(executed="yes"),
    "a negative wall time": lambda e: e.update(wall_time=-1.0),
    "a negative robot time": lambda e: e.update(sim_time=-0.5),
    "a time as text": lambda e: e.update(planning_time="0.1"),
    "stages longer than the episode": lambda e: e.update(perception_time=9.0),
    "another seed": lambda e: e.update(seed=e["seed"] + 1),
    "another command": lambda e: e.update(command="reach the blue target"),
    "another variation": lambda e: e.update(variation=e["variation"] + 1),
    "another seed and command of another episode": lambda e: e.update(episode=7),
    "another task": lambda e: e.update(task="push_button"),
    "a cause on success": lambda e: e.update(success=True, executed=True, solved=True, error=None),
    "no cause on a failure": lambda e: e.update(cause=None),
    "no error when not executed": lambda e: e.update(error=None),
    "an error when executed": lambda e: e.update(executed=True, solved=False),
    "no layout drawn": lambda e: e.update(layout_draws=0),
    "an unknown risk": lambda e: e.update(risk="NONE"),
    "a field missing": lambda e: e.pop("wall_time"),
    "a field no episode has": lambda e: e.update(counted=True),
    "another episode's video": lambda e: e.update(video="videos/reach_target-000.mp4"),
    "a config line in place of an episode": lambda e: e.update(type="config"),
}


@pytest.mark.parametrize("lie", list(LIES))
def test_a_line_even_the_keys_holder_signed_is_checked(tmp_path: Path, ran, lie: str) -> None:
    journal = _journal(tmp_path, ran)
    entries = _lines(journal)
    LIES[lie](entries[2])  # episode 1, a failure
    _write(journal, entries, "resign")
    told: list[str] = []
    records = _evaluate(journal, resume=True, told=told)
    assert 1 in ran, told
    assert [r.episode for r in records] == [0, 1, 2, 3]
    assert _by_episode(records)[1] is False
    assert all(type(r.success) is bool for r in records)
    assert any(t.startswith("line 3:") for t in told), told


@pytest.mark.parametrize("attacker", ["edit", "resign"])
def test_an_appended_duplicate_saying_success_overrides_nothing(
    tmp_path: Path, ran, attacker: str
) -> None:
    journal = _journal(tmp_path, ran)
    entries = _lines(journal)
    forged = dict(entries[2])
    forged.update(success=True, executed=True, solved=True, error=None, cause=None)
    _write(journal, [*entries, forged], attacker)
    told: list[str] = []
    records = _evaluate(journal, resume=True, told=told)
    assert ran == [1]  # neither line is believed: the episode runs again
    assert _by_episode(records) == {0: True, 1: False, 2: True, 3: False}
    assert any(t.startswith("line 3:") for t in told), told
    assert any(t.startswith("line 6:") for t in told), told


def test_a_line_deleted_from_the_middle_reruns_what_follows(tmp_path: Path, ran) -> None:
    journal = _journal(tmp_path, ran)
    entries = _lines(journal)
    del entries[2]  # episode 1
    _write(journal, entries, "edit")
    told: list[str] = []
    records = _evaluate(journal, resume=True, told=told)
    assert sorted(ran) == [1, 2, 3]
    assert len(records) == 4
    assert any("line 4:" in t and "after the break" in t for t in told), told


def test_a_cut_end_is_seen_against_the_anchor(tmp_path: Path, ran) -> None:
    journal = _journal(tmp_path, ran)
    _write(journal, _lines(journal)[:-1], "edit")  # episode 3 cut at a line's end
    told: list[str] = []
    _evaluate(journal, resume=True, told=told)
    assert ran == [3]
    assert any("cut from its end" in t for t in told), told


def _replace_by_an_older_one(journal: Path, tmp_path: Path) -> None:
    older = journal.read_bytes()
    _evaluate(journal, resume=False)  # the same evaluation again: a new journal at the path
    journal.write_bytes(older)


def _replace_by_a_link_to_another(journal: Path, tmp_path: Path) -> None:
    """The anchor is found by the journal's own path, not by where a link put there leads."""
    other = tmp_path / "elsewhere"
    other.mkdir()
    _evaluate(other / "eval.jsonl", resume=False)  # a genuine journal of its own, anchored
    journal.unlink()
    journal.symlink_to(other / "eval.jsonl")


@pytest.mark.parametrize(
    "replace",
    [_replace_by_an_older_one, _replace_by_a_link_to_another],
    ids=["by an older one", "by a link to another"],
)
def test_a_journal_replaced_is_not_believed(tmp_path: Path, ran, replace) -> None:
    journal = _journal(tmp_path, ran)
    replace(journal, tmp_path)
    ran.clear()
    told: list[str] = []
    _evaluate(journal, resume=True, told=told)
    assert sorted(ran) == [0, 1, 2, 3]
    assert any("replaced" in t for t in told), told


def test_the_anchor_is_private_and_apart_from_the_audit_logs(tmp_path: Path, ran) -> None:
    from hammr.audit import anchor_path as audit_anchor_path
    from hammr.evaluation.journal import anchor_path

    journal = _journal(tmp_path, ran)
    where = anchor_path(journal)
    assert where.stat().st_mode & 0o777 == 0o600
    assert where.parent.stat().st_mode & 0o777 == 0o700
    assert [p.name for p in where.parent.iterdir()] == [where.name]  # no temporary left
    assert audit_anchor_path(journal).parent != where.parent


JUNK: dict[str, bytes] = {
    "success as text": b'{"type": "episode", "success": "false"}',
    "binary junk": bytes(range(256)),
    "invalid UTF-8": b'{"type": "episode", "task": "\xff\xfe"}',
    "a huge line": b'{"type": "episode", "command": "' + b"a" * 300_000 + b'"}',
    "deep nesting": b"[" * 30_000 + b"]" * 30_000,
    "NaN": b'{"type": "episode", "wall_time": NaN}',
    "an infinite time": b'{"type": "episode", "wall_time": 1e999}',
    "a huge integer": b'{"type": "episode", "episode": ' + b"9" * 5000 + b"}",
    "a key twice": b'{"success": false, "success": true}',
    "a line cut short": b'{"type": "episode", "task": "reach_tar',
    "a list": b"[1, 2, 3]",
    "an empty line": b"",
}


@pytest.mark.parametrize("junk", list(JUNK))
def test_junk_in_the_journal_is_one_line_and_a_rerun_never_a_traceback(
    tmp_path: Path, ran, capsys, junk: str
) -> None:
    journal = _journal(tmp_path, ran)
    lines = journal.read_bytes().splitlines(keepends=True)
    lines.insert(3, JUNK[junk] + b"\n")  # between episodes 1 and 2
    journal.write_bytes(b"".join(lines))
    argv = ["--episodes", "4", "--seed", "1", "--tasks", TASK, "--quiet"]
    assert eval_cli.main([*argv, "--jsonl", str(journal), "--resume"]) == 0
    err = capsys.readouterr().err
    assert "Traceback" not in err
    assert "resume: line 4:" in err
    assert sorted(ran) == [2, 3]  # the lines after the break run again
    assert all(len(line) < 1000 for line in err.splitlines())


def test_a_file_that_is_not_a_journal_is_one_line_and_untouched(
    tmp_path: Path, ran, capsys
) -> None:
    journal = tmp_path / "eval.jsonl"
    journal.write_bytes(bytes(range(256)) * 10)
    argv = ["--episodes", "4", "--seed", "1", "--tasks", TASK, "--quiet"]
    assert eval_cli.main([*argv, "--jsonl", str(journal), "--resume"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("error:") and "not an evaluation journal" in err
    assert len(err.strip().splitlines()) == 1
    assert ran == [] and journal.read_bytes() == bytes(range(256)) * 10


def test_the_summary_counts_only_believed_lines_and_reruns(tmp_path: Path, ran, capsys) -> None:
    journal, summary = _journal(tmp_path, ran), tmp_path / "summary.json"
    entries = _lines(journal)
    entries[2].update(success="true")  # episode 1
    entries[4].update(success=True, executed=True, solved=True, error=None, cause=None)  # 3
    _write(journal, entries, "rechain")
    argv = ["--episodes", "4", "--seed", "1", "--tasks", TASK, "--quiet", "--json", str(summary)]
    assert eval_cli.main([*argv, "--jsonl", str(journal), "--resume"]) == 0
    payload = json.loads(summary.read_text())
    assert payload["summary"]["overall"]["episodes"] == 4
    assert payload["summary"]["overall"]["successes"] == 2
    assert sorted(ran) == [1, 2, 3]  # from the first line the chain breaks at
    err = capsys.readouterr().err
    assert "line 3:" in err and "line 5:" in err and "after the break" in err


def test_after_a_resume_the_journal_is_whole_again(tmp_path: Path, ran) -> None:
    from hammr.evaluation.journal import check_journal

    journal = _journal(tmp_path, ran)
    entries = _lines(journal)
    entries[2].update(success="false")
    _write(journal, entries, "resign")
    _evaluate(journal, resume=True, told=[])
    config = _lines(journal)[0]["config"]
    check = check_journal(journal, config, key=_key())
    assert check.intact and check.problems == []
    assert sorted(r.episode for r in check.records) == [0, 1, 2, 3]


def _unkeyed_journal(tmp_path: Path) -> tuple[Path, dict[str, Any], list[EpisodeSpec]]:
    """A journal of two episodes written without the key; its config and episodes."""
    from hammr.evaluation.journal import Journal
    from hammr.evaluation.specs import plan_episodes

    specs = plan_episodes([TASK], episodes=2, seed=0)
    config: dict[str, Any] = {"tasks": [TASK], "episodes": 2, "seed": 0}
    journal = tmp_path / "unkeyed.jsonl"
    writer = Journal(journal, config, resume=False, specs=specs, keyed=False)
    for spec in specs:
        writer.append(_record(spec))
    writer.close()
    return journal, config, specs


def test_unkeyed_the_chain_and_the_records_checks_still_hold(tmp_path: Path) -> None:
    from hammr.evaluation.journal import check_journal

    journal, config, specs = _unkeyed_journal(tmp_path)
    assert "mac" not in journal.read_text()
    assert len(check_journal(journal, config, specs=specs, key=None).records) == 2

    entries = _lines(journal)
    entries[2].update(success=True, executed="true")
    _write(journal, entries, "rechain")
    check = check_journal(journal, config, specs=specs, key=None)
    assert [r.episode for r in check.records] == [0]
    assert check.problems and check.problems[0].startswith("line 3:")

    entries[2].update(executed=True, solved=True, error=None, cause=None)
    _write(journal, entries, "edit")  # a consistent lie, but the chain no longer holds
    check = check_journal(journal, config, specs=specs, key=None)
    assert [r.episode for r in check.records] == [0]


def test_a_journal_of_another_evaluation_is_still_refused(tmp_path: Path, ran) -> None:
    journal = _journal(tmp_path, ran)
    with pytest.raises(InvalidInputError, match="different evaluation"):
        evaluate([TASK], episodes=4, seed=2, jsonl=journal, resume=True)
    assert ran == []


def test_a_line_written_just_before_its_anchor_was_is_believed(tmp_path: Path, ran) -> None:
    """A stop between a line and its anchor leaves one signed line past the anchor: it stands."""
    journal = _journal(tmp_path, ran)
    entries = _lines(journal)
    _anchor(journal, len(entries) - 1, entries[-2]["hash"])
    told: list[str] = []
    _evaluate(journal, resume=True, told=told)
    assert ran == [] and told == []


def test_a_flood_of_bad_lines_is_told_in_a_bounded_number_of_lines(tmp_path: Path, ran) -> None:
    from hammr.evaluation.journal import MAX_PROBLEMS

    journal = _journal(tmp_path, ran)
    journal.write_bytes(journal.read_bytes() + b"junk\n" * 5000)
    told: list[str] = []
    records = _evaluate(journal, resume=True, told=told)
    assert len(told) == MAX_PROBLEMS + 1 and "more lines are not believed" in told[-1]
    assert ran == [] and len(records) == 4  # the lines before the junk stand


def test_unkeyed_a_config_line_rewritten_is_not_believed(tmp_path: Path) -> None:
    from hammr.evaluation.journal import check_journal

    journal, config, specs = _unkeyed_journal(tmp_path)
    entries = _lines(journal)
    entries[0].pop("journal")
    _write(journal, entries, "rechain")
    check = check_journal(journal, config, specs=specs, key=None)
    assert check.records == [] and check.problems[0].startswith("line 1:")


@pytest.mark.parametrize("how", ["emptied", "removed"])
def test_a_journal_emptied_or_removed_is_told_and_run_again(tmp_path: Path, ran, how: str) -> None:
    from hammr.evaluation.journal import anchor_path

    journal = _journal(tmp_path, ran)
    if how == "emptied":
        journal.write_bytes(b"")
    else:
        journal.unlink()
    told: list[str] = []
    _evaluate(journal, resume=True, told=told)
    assert sorted(ran) == [0, 1, 2, 3]
    said = [t for t in told if "emptied or removed" in t]
    assert len(said) == 1, told
    assert str(journal) in said[0] and "records 5 lines" in said[0]
    assert str(anchor_path(journal).parent) in said[0]
    assert "without --resume" in said[0]  # how to start afresh on purpose
    ran.clear()
    told.clear()
    _evaluate(journal, resume=True, told=told)  # whole again: nothing told, nothing run
    assert ran == [] and told == []


def test_a_fresh_journal_on_resume_says_nothing(tmp_path: Path, ran) -> None:
    told: list[str] = []
    _evaluate(tmp_path / "new.jsonl", resume=True, told=told)
    assert told == [] and sorted(ran) == [0, 1, 2, 3]


def _in_time(call):  # type: ignore[no-untyped-def]
    """What ``call()`` returns or raises, or ``"blocked"`` after a generous 30 s."""
    import threading

    out: list[object] = []

    def target() -> None:
        try:
            out.append(call())
        except BaseException as exc:  # handed to the test
            out.append(exc)

    thread = threading.Thread(target=target, daemon=True)
    thread.start()
    thread.join(30)
    return out[0] if out else "blocked"


@pytest.mark.parametrize("resume", [True, False], ids=["resume", "fresh"])
@pytest.mark.parametrize("what", ["a named pipe", "a directory"])
def test_a_journal_that_is_no_regular_file_is_refused_without_blocking(
    tmp_path: Path, ran, what: str, resume: bool
) -> None:
    import os

    journal = tmp_path / "eval.jsonl"
    if what == "a named pipe":
        os.mkfifo(journal)
    else:
        journal.mkdir()
    got = _in_time(lambda: _evaluate(journal, resume=resume))
    if got == "blocked":  # let the blocked open go, then fail
        os.close(os.open(journal, os.O_RDWR | os.O_NONBLOCK))
    assert isinstance(got, InvalidInputError), repr(got)
    assert str(journal) in str(got) and what in str(got)
    assert ran == []


@pytest.mark.parametrize("first", ["fresh", "resumed whole", "resumed and rewritten"])
def test_a_second_evaluation_on_a_journal_being_written_is_refused(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys, first: str
) -> None:
    journal = tmp_path / "eval.jsonl"
    argv = ["--episodes", "4", "--seed", "1", "--tasks", TASK, "--quiet", "--jsonl", str(journal)]
    armed, second, ran = [False], [], []  # type: ignore[var-annotated]

    def run_in_process(specs: Sequence[EpisodeSpec], options: object) -> Iterator[EpisodeRecord]:
        for spec in specs:
            if armed[0]:  # the second evaluation starts while the first writes, once
                armed[0] = False
                second.extend([eval_cli.main(argv), eval_cli.main([*argv, "--resume"])])
            ran.append(spec.episode)
            yield _record(spec)

    monkeypatch.setattr(runner, "run_in_process", run_in_process)
    if first != "fresh":
        _evaluate(journal, resume=False)
        lines = journal.read_bytes().splitlines(keepends=True)
        if first == "resumed whole":
            journal.write_bytes(b"".join(lines[:-1]))  # episode 3 to run again
        else:
            journal.write_bytes(b"".join(lines[:-1]) + b"junk\n")  # rewritten on resume
        ran.clear()
    armed[0] = True
    capsys.readouterr()
    _evaluate(journal, resume=first != "fresh")
    err = capsys.readouterr().err
    assert second == [2, 2], err
    assert err.count("Another evaluation is writing the journal") == 2, err
    assert str(journal) in err and "lock" in err
    told: list[str] = []
    ran.clear()
    _evaluate(journal, resume=True, told=told)  # the first one's journal is whole
    assert told == [] and ran == []
