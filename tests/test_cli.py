"""The ``hammr`` command: ``hammr demo`` records a scripted PickAndLift episode."""

from __future__ import annotations

from pathlib import Path

import cv2
import pytest

from hammr.cli import main


def test_demo_writes_video_and_image(tmp_path: Path, capsys) -> None:
    out = tmp_path / "demo"
    code = main(["demo", "--out", str(out), "--seed", "0", "--width", "160", "--height", "120"])
    printed = capsys.readouterr().out
    video, image = out / "demo.mp4", out / "front.png"
    assert code == 0
    assert str(video) in printed and str(image) in printed and "success: yes" in printed
    png = cv2.imread(str(image))
    assert png is not None and png.shape == (120, 160, 3)
    capture = cv2.VideoCapture(str(video))
    try:
        frames = 0
        ok, frame = capture.read()
        while ok:
            assert frame.shape == (120, 160, 3)
            frames += 1
            ok, frame = capture.read()
    finally:
        capture.release()
    assert frames > 25  # several simulated seconds at 25 frames per second


@pytest.mark.parametrize(
    "argv",
    [[], ["fly"], ["demo", "--seed", "-1"], ["demo", "--width", "0"], ["demo", "--seed", "x"]],
)
def test_bad_command_lines_exit_with_usage_error(argv: list[str], capsys) -> None:
    with pytest.raises(SystemExit) as exc:
        main(argv)
    assert exc.value.code == 2
    assert "usage: hammr" in capsys.readouterr().err


def test_demo_reports_a_bad_variation(tmp_path: Path, capsys) -> None:
    code = main(
        ["demo", "--out", str(tmp_path), "--variation", "20", "--width", "64", "--height", "48"]
    )
    assert code == 2
    assert "variation" in capsys.readouterr().err


def test_plan_prints_the_edited_plan(capsys) -> None:
    code = main(["plan", "stack 3 green blocks", "--edit", "set drop height to 2 cm"])
    out = capsys.readouterr().out
    assert code == 0
    assert "HIGH" in out and "AWAITING APPROVAL" in out and "version 2" in out


def test_plan_json_round_trips(capsys) -> None:
    from hammr.plan import Plan

    assert main(["plan", "tap the button", "--format", "json"]) == 0
    plan = Plan.model_validate_json(capsys.readouterr().out)
    assert plan.task == "push_button" and plan.is_intact()


def test_plan_refuses_what_it_does_not_understand(capsys) -> None:
    assert main(["plan", "make me a sandwich"]) == 2
    assert "hammr plan:" in capsys.readouterr().err


def test_run_without_an_answer_moves_nothing(monkeypatch, tmp_path: Path, capsys) -> None:
    import io
    import json

    monkeypatch.setattr("sys.stdin", io.StringIO(""))  # the operator never answers
    log = tmp_path / "audit.jsonl"
    code = main(["run", "reach the red target", "--seed", "1", "--audit", str(log)])
    assert code == 2
    assert "Nothing will execute" in capsys.readouterr().err
    events = [json.loads(line)["event"] for line in log.read_text().splitlines()]
    # the grounded order looks first (moving nothing), then asks; no answer, no motion
    assert events == ["task_loaded", "perceived", "plan", "decision"]


def test_run_with_yes_executes_and_says_who_approved(tmp_path: Path, capsys) -> None:
    code = main(["run", "reach the red target", "--yes", "--seed", "1"])
    out = capsys.readouterr().out
    assert code == 0
    assert "always_approve" in out and "SUCCESS" in out


def test_run_with_a_missing_dino_model_fails_before_approval(tmp_path: Path, capsys) -> None:
    log = tmp_path / "audit.jsonl"
    missing = tmp_path / "no-such-model"
    missing.mkdir()
    argv = ["run", "reach the red target", "--detector", "dino", "--dino-model", str(missing)]
    assert main([*argv, "--audit", str(log)]) == 2
    assert "GroundingDINO" in capsys.readouterr().err
    assert not log.exists()  # nothing was planned, shown or approved


def test_run_with_the_tiny_dino_model_goes_through_the_real_loading_path(
    tmp_path: Path, capsys
) -> None:
    from hammr.perception.grounding_dino import build_tiny_grounding_dino

    folder = build_tiny_grounding_dino(tmp_path / "tiny-dino")
    argv = ["run", "reach the red target", "--yes", "--seed", "1", "--detector", "dino"]
    code = main([*argv, "--dino-model", str(folder)])
    out = capsys.readouterr().out
    # Random weights find nothing real: the episode ends in perception, before anyone is
    # asked (the grounded order looks first) and before any motion.
    assert code == 1
    assert "not approved" in out and "FAILED (executed: no" in out


def test_ctrl_c_exits_130_with_one_line(monkeypatch, capsys) -> None:
    def interrupted(*args: object, **kwargs: object) -> None:
        raise KeyboardInterrupt

    monkeypatch.setattr("hammr.planner.Planner.plan", interrupted)
    assert main(["plan", "reach the red target"]) == 130
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "interrupted" in err and "Traceback" not in err


def test_a_broken_pipe_ends_quietly(monkeypatch, capsys) -> None:
    def broken(*args: object, **kwargs: object) -> None:
        raise BrokenPipeError

    monkeypatch.setattr("hammr.plan.Plan.to_text", broken)
    monkeypatch.setattr("os.dup2", lambda *a: None)  # keep pytest's own stdout
    monkeypatch.setattr("sys.stdout.fileno", lambda: 1, raising=False)
    assert main(["plan", "reach the red target"]) == 141
    assert capsys.readouterr().err == ""


def test_version_and_tasks(capsys) -> None:
    import hammr
    from hammr.sim.tasks import TASKS

    with pytest.raises(SystemExit) as exc:
        main(["--version"])
    assert exc.value.code == 0 and capsys.readouterr().out.strip() == f"hammr {hammr.__version__}"
    assert main(["tasks"]) == 0
    out = capsys.readouterr().out
    for task in TASKS.values():
        n = task.num_variations
        head = f"{task.name} ({', '.join(task.aliases)}): {n} variation{'' if n == 1 else 's'}"
        assert head in out
        assert f'hammr run --yes "{task.descriptions(0)[0]}"' in out


def test_tasks_lists_every_variation_compactly(capsys) -> None:
    from hammr.sim.tasks import TASKS

    assert main(["tasks"]) == 0
    out = capsys.readouterr().out
    assert "1 variations" not in out
    stack = out.split("stack_blocks (")[1].split("\n\n")[0]
    colours = {str(TASKS["stack_blocks"].parameters(v)["color"]) for v in range(60)}
    lines = stack.splitlines()
    assert "  num_blocks: 2, 3, 4" in lines
    listed = next(line for line in lines if line.startswith("  color: "))
    assert set(listed.removeprefix("  color: ").split(", ")) == colours and len(colours) == 20
    assert len(out.splitlines()) < 60  # one line per parameter, not one per variation


def test_every_option_has_help() -> None:
    import argparse

    from hammr.cli import build_parser

    def walk(parser: argparse.ArgumentParser) -> list[tuple[str, str | None]]:
        found = []
        for action in parser._actions:
            if isinstance(action, argparse._SubParsersAction):
                for sub in action.choices.values():
                    found += walk(sub)
            elif action.option_strings or action.dest != "help":
                found.append((f"{parser.prog} {action.dest}", action.help))
        return found

    missing = [name for name, text in walk(build_parser()) if not text]
    assert missing == []


def test_run_prints_each_step_as_it_starts_and_ends(capsys) -> None:
    assert main(["run", "reach the red target", "--yes", "--seed", "1"]) == 0
    lines = capsys.readouterr().out.splitlines()
    started = [i for i, x in enumerate(lines) if x.startswith("  ... ")]
    ended = [i for i, x in enumerate(lines) if x.startswith("  ok   ")]
    assert started and len(started) == len(ended)
    assert all(s < e for s, e in zip(started, ended, strict=True))
    # each step ends before the next starts
    assert all(e < s for e, s in zip(ended, started[1:], strict=False))
    assert lines.index("motion ...") < started[0]
    assert "mm from the goal" in lines[ended[-1]]
    assert any("waiting for approval" in x for x in lines)


@pytest.mark.parametrize("option", ["--video", "--rerun", "--audit"])
def test_an_unwritable_output_is_one_line_before_approval(
    option: str, tmp_path: Path, capsys
) -> None:
    blocker = tmp_path / "a-file"
    blocker.write_text("")
    bad = blocker / {"--video": "v.mp4", "--rerun": "r.rrd", "--audit": "a.jsonl"}[option]
    log = tmp_path / "audit.jsonl"
    argv = ["run", "reach the red target", "--yes", option, str(bad)]
    if option != "--audit":
        argv += ["--audit", str(log)]
    assert main(argv) == 2
    captured = capsys.readouterr()
    assert captured.out == "" and len(captured.err.strip().splitlines()) == 1
    assert str(bad) in captured.err
    assert not log.exists()  # nothing planned, asked or moved


def test_rerun_without_a_file_needs_a_display(monkeypatch, tmp_path: Path, capsys) -> None:
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    log = tmp_path / "audit.jsonl"
    assert main(["run", "reach the red target", "--yes", "--rerun", "--audit", str(log)]) == 2
    assert "display" in capsys.readouterr().err
    assert not log.exists()


def test_run_writes_an_annotated_video_and_a_rerun_recording(tmp_path: Path, capsys) -> None:
    import re
    import subprocess
    import sys

    import imageio_ffmpeg

    video, recording = tmp_path / "run.mp4", tmp_path / "run.rrd"
    argv = ["run", "reach the red target", "--yes", "--seed", "1", "--fps", "2"]
    argv += ["--video", str(video), "--cameras", "front", "wrist", "--rerun", str(recording)]
    assert main(argv) == 0
    out = capsys.readouterr().out
    assert f"video: {video}" in out and f"rerun: {recording}" in out
    reader = imageio_ffmpeg.read_frames(str(video))
    meta = next(reader)
    assert meta["codec"].startswith("h264") and meta["size"] == (1280, 480)
    assert sum(1 for _ in reader) > 3
    printed = subprocess.run(
        [sys.executable, "-m", "rerun", "rrd", "print", str(recording)],
        capture_output=True,
        text=True,
        timeout=120,
    ).stdout
    for entity in (
        "world/cameras/front/rgb",
        "world/cameras/front/depth",
        "world/cameras/front/detections",
        "world/points/front",
        "world/detections",
        "world/tool/path",
        "plan",
    ):
        assert entity in printed
    # the cameras were streamed while the arm moved (2 a simulated second by default), not
    # only at the two looks
    pattern = r"with (\d+) rows \(.*?\) - /world/cameras/front/rgb - "
    assert sum(int(n) for n in re.findall(pattern, printed)) > 4


def test_verbose_logs_what_the_library_does(capsys) -> None:
    import logging

    try:
        assert main(["-v", "run", "reach the red target", "--yes", "--seed", "1"]) == 0
        assert "INFO hammr.pipeline:" in capsys.readouterr().err
    finally:
        root = logging.getLogger("hammr")
        root.handlers = [h for h in root.handlers if not getattr(h, "_hammr", False)]
        root.setLevel(logging.NOTSET)


def test_run_shows_the_grounded_plan_and_writes_the_detection_image(
    monkeypatch, tmp_path: Path, capsys
) -> None:
    import io

    monkeypatch.setattr("sys.stdin", io.StringIO("n: not now\n"))
    code = main(["run", "reach the red target", "--seed", "1", "--images", str(tmp_path)])
    out = capsys.readouterr().out
    assert code == 2
    assert "Grounded in the scene" in out and "red sphere#1" in out and "Tolerance" in out
    (image,) = tmp_path.glob("plan-*.png")
    assert image.read_bytes().startswith(b"\x89PNG")


def test_after_approval_the_motion_agent_looks_once_and_says_so(capsys) -> None:
    assert main(["run", "reach the red target", "--yes", "--seed", "1"]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert sum(x.startswith("perception done") for x in lines) == 1  # before approval
    assert sum(x.startswith("motion ...") for x in lines) == 1
    (looked,) = [x for x in lines if x.startswith("  look done in")]  # the agent's own look
    assert lines.index(looked) > lines.index("motion ...")
    assert main(["run", "reach the red target", "--yes", "--seed", "1", "--ungrounded"]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert not any(x.startswith("perception") for x in lines)  # one look: the agent's
    assert sum(x.startswith("  look done in") for x in lines) == 1


def test_an_option_that_would_change_nothing_is_refused(capsys) -> None:
    with pytest.raises(SystemExit) as exc:
        main(["run", "reach the red target", "--yes", "--full-relook"])
    assert exc.value.code == 2
    err = capsys.readouterr().err
    assert "hammr: error: unrecognized arguments: --full-relook" in err.splitlines()[-1]


@pytest.mark.parametrize(
    ("option", "name"),
    [("--video", "x.mp4"), ("--rerun", "x.rrd"), ("--audit", "x.jsonl"), ("--images", "")],
)
def test_an_output_in_a_missing_folder_is_refused_before_anything_runs(
    option: str, name: str, tmp_path: Path, capsys
) -> None:
    bad = tmp_path / "nonexistent" / "dir" / name if name else tmp_path / "nonexistent"
    log = tmp_path / "audit.jsonl"
    argv = ["run", "reach the red target", "--yes", option, str(bad)]
    if option != "--audit":
        argv += ["--audit", str(log)]
    assert main(argv) == 2
    captured = capsys.readouterr()
    assert captured.out == "" and len(captured.err.strip().splitlines()) == 1
    assert "does not exist" in captured.err
    assert not (tmp_path / "nonexistent").exists() and not log.exists()


def test_demo_refuses_an_output_folder_in_a_missing_folder(tmp_path: Path, capsys) -> None:
    assert main(["demo", "--out", str(tmp_path / "no" / "out")]) == 2
    assert "does not exist" in capsys.readouterr().err
    assert not (tmp_path / "no").exists()


def test_run_without_a_seed_draws_one_prints_it_and_records_it(
    monkeypatch, tmp_path: Path, capsys
) -> None:
    import io
    import json

    monkeypatch.setattr("sys.stdin", io.StringIO(""))  # nothing needs to move for this
    log = tmp_path / "audit.jsonl"
    assert main(["run", "reach the red target", "--audit", str(log)]) == 2
    out = capsys.readouterr().out
    (loaded,) = [
        r for r in map(json.loads, log.read_text().splitlines()) if r["event"] == "task_loaded"
    ]
    seed = loaded["data"]["seed"]
    assert isinstance(seed, int) and seed >= 0
    assert f"--seed {seed}" in out  # the person can lay the same scene out again


def test_no_image_is_announced_unless_one_is_written(monkeypatch, tmp_path: Path, capsys) -> None:
    import io

    monkeypatch.setattr("sys.stdin", io.StringIO("n: not now\n"))
    assert main(["run", "reach the red target", "--seed", "1"]) == 2
    out = capsys.readouterr().out
    assert "Grounded in the scene" in out
    assert "Image:" not in out and "detections drawn" not in out.lower()


def test_yes_with_images_writes_the_image_it_announces(tmp_path: Path, capsys) -> None:
    argv = ["run", "reach the red target", "--yes", "--seed", "1", "--images", str(tmp_path)]
    assert main(argv) == 0
    out = capsys.readouterr().out
    (image,) = tmp_path.glob("plan-*.png")
    assert image.read_bytes().startswith(b"\x89PNG") and f"Detections drawn: {image}" in out


def test_an_unknown_camera_is_refused_before_anything_runs(tmp_path: Path, capsys) -> None:
    log = tmp_path / "audit.jsonl"
    argv = ["run", "reach the red target", "--yes", "--audit", str(log)]
    assert main([*argv, "--video", str(tmp_path / "x.mp4"), "--cameras", "front", "side"]) == 2
    captured = capsys.readouterr()
    assert captured.out == "" and len(captured.err.strip().splitlines()) == 1
    assert "side" in captured.err and "overhead" in captured.err  # what there is instead
    assert not log.exists() and not (tmp_path / "x.mp4").exists()


@pytest.mark.parametrize(
    ("extra", "words"),
    [(["--rerun-fps", "5"], "give --rerun"), (["--rerun", "r.rrd", "--rerun-fps", "31"], "lower")],
)
def test_a_rerun_camera_rate_that_would_do_nothing_or_too_much_is_refused_first(
    tmp_path: Path, capsys, extra: list[str], words: str
) -> None:
    log = tmp_path / "audit.jsonl"
    extra = [str(tmp_path / x) if x.endswith(".rrd") else x for x in extra]
    assert main(["run", "reach the red target", "--yes", "--audit", str(log), *extra]) == 2
    captured = capsys.readouterr()
    assert captured.out == "" and words in captured.err and "--rerun-fps" in captured.err
    assert not log.exists()  # nothing planned, asked or moved
    assert not (tmp_path / "r.rrd").exists()
