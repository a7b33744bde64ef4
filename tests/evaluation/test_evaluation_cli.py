"""``hammr eval``: its own help, outputs checked before anything runs, Ctrl-C keeps the rest."""

from __future__ import annotations

import contextlib
import csv
import json
import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from hammr.cli import main


def test_help_names_hammr_eval_and_explains_every_option(capsys) -> None:
    with pytest.raises(SystemExit) as exc:
        main(["eval", "--help"])
    assert exc.value.code == 0
    out = capsys.readouterr().out
    assert out.startswith("usage: hammr eval")
    for option in ("--workers", "--ray", "--jsonl", "--resume", "--plot", "--randomize"):
        assert option in out


def test_files_are_written(tmp_path: Path, capsys) -> None:
    out = {k: tmp_path / f"eval.{k}" for k in ("json", "csv", "jsonl", "png")}
    argv = ["eval", "--episodes", "1", "--tasks", "push_button", "--variation", "3", "--quiet"]
    argv += ["--json", str(out["json"]), "--csv", str(out["csv"])]
    argv += ["--jsonl", str(out["jsonl"]), "--plot", str(out["png"])]
    assert main(argv) == 0
    data = json.loads(out["json"].read_text())
    assert data["summary"]["push_button"]["episodes"] == 1
    assert data["episodes"][0]["variation"] == 3
    assert "layouts_kept" in data
    rows = list(csv.DictReader(out["csv"].open()))
    assert rows[0]["task"] == "push_button"
    lines = out["jsonl"].read_text().splitlines()
    assert [json.loads(x)["type"] for x in lines] == ["config", "episode"]
    assert out["png"].read_bytes()[:4] == b"\x89PNG"
    assert "push_button" in capsys.readouterr().out


@pytest.mark.parametrize("option", ["--json", "--csv", "--jsonl", "--plot", "--videos"])
def test_an_unwritable_output_is_one_line_before_any_episode(
    option: str, tmp_path: Path, capsys
) -> None:
    blocker = tmp_path / "a-file"
    blocker.write_text("")
    journal = tmp_path / "journal.jsonl"
    argv = ["eval", "--episodes", "1", "--tasks", "reach_target", "--quiet"]
    if option != "--jsonl":
        argv += ["--jsonl", str(journal)]
    bad = blocker / ("out.png" if option == "--plot" else "out")
    assert main([*argv, option, str(bad)]) == 2
    captured = capsys.readouterr()
    assert captured.out == ""
    assert len(captured.err.strip().splitlines()) == 1 and str(bad) in captured.err
    assert not journal.exists()  # no episode ran


def test_a_plot_must_be_an_image_file(tmp_path: Path, capsys) -> None:
    assert main(["eval", "--episodes", "1", "--plot", str(tmp_path / "plot.txt")]) == 2
    assert ".png" in capsys.readouterr().err


def test_randomize_lays_episodes_out_in_randomised_worlds(tmp_path: Path) -> None:
    out = tmp_path / "eval.json"
    argv = ["eval", "--episodes", "1", "--tasks", "reach_target", "--seed", "5", "--quiet"]
    assert main([*argv, "--randomize", "--json", str(out)]) in (0, 1)
    (episode,) = json.loads(out.read_text())["episodes"]
    assert episode["task"] == "reach_target"
    from hammr.evaluation.episode import EpisodeOptions, _backend

    assert _backend(EpisodeOptions(randomize=True)).randomize
    assert not _backend(EpisodeOptions()).randomize


def test_ctrl_c_writes_what_finished_exits_130_and_resume_completes(tmp_path: Path) -> None:
    journal, summary = tmp_path / "eval.jsonl", tmp_path / "eval.json"
    argv = [sys.executable, "-m", "hammr.evaluation", "--episodes", "3", "--tasks"]
    argv += ["reach_target", "--jsonl", str(journal), "--json", str(summary)]
    process = subprocess.Popen(
        argv, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=os.environ.copy()
    )
    try:
        while _episodes(journal) < 1 and process.poll() is None:
            time.sleep(0.05)
        process.send_signal(signal.SIGINT)
        _out, err = process.communicate(timeout=120)
    finally:
        process.kill()
    if process.returncode == 0:
        pytest.skip("the evaluation finished before the interrupt arrived")
    assert process.returncode == 130, err
    assert len(err.strip().splitlines()) == 1 and "interrupted" in err and "Traceback" not in err
    finished = json.loads(summary.read_text())["episodes"]
    assert 1 <= len(finished) < 3 and len(finished) == _episodes(journal)

    assert main(["eval", "--episodes", "3", "--tasks", "reach_target", "--quiet", "--resume",
                 "--jsonl", str(journal), "--json", str(summary)]) == 0  # fmt: skip
    assert [e["episode"] for e in json.loads(summary.read_text())["episodes"]] == [0, 1, 2]


def _episodes(journal: Path) -> int:
    if not journal.exists():
        return 0
    return sum('"type": "episode"' in line for line in journal.read_text().splitlines())


def _descendants(pid: int) -> set[int]:
    """Every process below ``pid`` (read from /proc)."""
    children: dict[int, list[int]] = {}
    for entry in Path("/proc").iterdir():
        if entry.name.isdigit():
            try:
                stat = (entry / "stat").read_text()
            except OSError:
                continue
            ppid = int(stat.rsplit(")", 1)[1].split()[1])
            children.setdefault(ppid, []).append(int(entry.name))
    found: set[int] = set()
    todo = [pid]
    while todo:
        for child in children.get(todo.pop(), []):
            if child not in found:
                found.add(child)
                todo.append(child)
    return found


def _alive(pid: int) -> bool:
    try:
        stat = Path(f"/proc/{pid}/stat").read_text()
    except OSError:
        return False
    return stat.rsplit(")", 1)[1].split()[0] != "Z"  # a zombie has ended


_RAY_LOG = re.compile(r"\.cc:\d+|^\s*\*\*\*|^\s*@\s|^\[\d{4}-\d\d-\d\d ")
"""A line of Ray's C++ logging (file.cc:line, its stack-trace banner and frames, its timestamp)."""


@pytest.mark.skipif(not Path("/proc/self/stat").exists(), reason="reads processes from /proc")
@pytest.mark.parametrize("where", [["--workers", "2"], ["--ray"]], ids=["workers", "ray"])
def test_ctrl_c_in_a_terminal_stops_every_worker_and_keeps_the_journal(
    tmp_path: Path, where: list[str]
) -> None:
    if where == ["--ray"]:
        pytest.importorskip("ray")
    journal, summary = tmp_path / "eval.jsonl", tmp_path / "eval.json"
    argv = [sys.executable, "-m", "hammr.evaluation", "--episodes", "4", "--tasks"]
    argv += ["reach_target", "--jsonl", str(journal), "--json", str(summary), *where]
    process = subprocess.Popen(
        argv,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        env=os.environ.copy(),
        start_new_session=True,  # its own process group, as a terminal's job
    )
    try:
        while _episodes(journal) < 1 and process.poll() is None:
            time.sleep(0.05)
        workers = _descendants(process.pid)
        os.killpg(process.pid, signal.SIGINT)  # Ctrl-C: the whole group gets it, as from a tty
        out, err = process.communicate(timeout=120)
    finally:
        with contextlib.suppress(ProcessLookupError):
            os.killpg(process.pid, signal.SIGKILL)
    if process.returncode == 0:
        pytest.skip("the evaluation finished before the interrupt arrived")
    assert process.returncode == 130, err
    ours = err.strip().splitlines()
    if where == ["--ray"]:
        # Ray's own processes share the terminal and, interrupted with the group, may log a
        # C++ check from their task manager; hammr's output is the rest, and it is one line.
        ours = [line for line in ours if not _RAY_LOG.search(line)]
    assert len(ours) == 1 and ours[0].startswith("interrupted: "), err
    assert "Traceback (most recent call last)" not in err + out
    assert "KeyboardInterrupt" not in err + out
    finished = json.loads(summary.read_text())["episodes"]
    assert 1 <= len(finished) < 4 and len(finished) == _episodes(journal)
    assert re.search(rf"^overall\s+\d+/{len(finished)} ", out, re.M)  # the summary table
    assert workers, "the evaluation ran no worker processes"
    deadline = time.monotonic() + 15.0
    while any(_alive(pid) for pid in workers) and time.monotonic() < deadline:
        time.sleep(0.1)
    assert not [pid for pid in workers if _alive(pid)], "worker processes outlived the evaluation"


@pytest.mark.parametrize("bad", ["-0.001", "0.5", "nan", "much"])
def test_a_bad_depth_noise_is_one_line_before_any_episode(bad: str, capsys) -> None:
    with pytest.raises(SystemExit) as exc:
        main(["eval", "--episodes", "1", "--tasks", "reach_target", "--depth-noise", bad])
    assert exc.value.code == 2
    err = capsys.readouterr().err
    assert "--depth-noise" in err and "fraction" in err and "Traceback" not in err


@pytest.mark.parametrize("option", ["--json", "--csv", "--jsonl", "--plot", "--videos"])
def test_an_output_in_a_missing_folder_is_refused_before_any_episode(
    option: str, tmp_path: Path, capsys
) -> None:
    bad = tmp_path / "nonexistent" / ("out.png" if option == "--plot" else "out")
    argv = ["eval", "--episodes", "1", "--tasks", "reach_target", "--quiet", option, str(bad)]
    assert main(argv) == 2
    assert "does not exist" in capsys.readouterr().err
    assert not (tmp_path / "nonexistent").exists()
