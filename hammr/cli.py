"""The ``hammr`` command.

Subcommands:

* ``hammr run "COMMAND"``: plan the command, show the plan and ask for approval at the console
  (y / n / an edit in words), then sense, perceive and move the robot (the simulated Panda by
  default). ``--yes`` approves with the explicit always-approve approver (named in the audit
  log); ``--auto-approve-low`` runs LOW-risk plans without asking and asks about the rest.
* ``hammr plan "COMMAND" [--edit TEXT ...]``: only plan (and edit), print the plan.
* ``hammr eval``: many episodes of the simulated tasks through the whole pipeline (workers,
  Ray, a JSONL journal with resume, a table in the form of the paper's Table 1, a plot).
* ``hammr serve [--host 127.0.0.1] [--port 8765]``: the operator's console in the browser
  (extra ``hammr[console]``): prints its address with a random access token.
* ``hammr tasks``: the simulated tasks, their variations and example commands.
* ``hammr demo [--out DIR] [--seed S]``: a scripted PickAndLift episode on the simulated
  robot (the ground-truth oracle, no language or perception), recorded from the front camera
  into ``DIR/demo.mp4`` (H.264) with a still of the end in ``DIR/front.png``.

``hammr run`` prints each stage and each plan step as it starts and ends; ``--video`` writes an
annotated H.264 video as the robot moves, ``--rerun`` a Rerun recording.
"""

from __future__ import annotations

import os

# Before anything can import litellm (it would fetch a price list over the network) or MuJoCo.
os.environ.setdefault("LITELLM_LOCAL_MODEL_COST_MAP", "True")
os.environ.setdefault("MUJOCO_GL", "egl")

import argparse
import contextlib
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

from hammr.argtypes import non_negative, positive
from hammr.errors import HammrError, InvalidInputError

if TYPE_CHECKING:
    from hammr.approval import Approver, Decision
    from hammr.backend import TaskInfo
    from hammr.grounded import GroundedPlan
    from hammr.plan import Plan
    from hammr.planner import Planner

__all__ = ["build_parser", "main", "run_demo", "tasks_listing"]


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of the ``hammr`` command (subcommands are added here)."""
    from hammr import __version__

    parser = argparse.ArgumentParser(
        prog="hammr",
        description="Language-guided robot manipulation with a human approval gate.",
    )
    parser.add_argument("--version", action="version", version=f"hammr {__version__}")
    parser.add_argument(
        "-v",
        "--verbose",
        action="store_true",
        help="log what the library does (the standard logging module) to stderr",
    )
    commands = parser.add_subparsers(dest="command", metavar="COMMAND")
    commands.required = True
    tasks = commands.add_parser(
        "tasks",
        help="list the simulated tasks, their variations and example commands",
        description="List the simulated tasks with their variations and example commands.",
    )
    tasks.set_defaults(handler=_tasks_command)

    demo = commands.add_parser(
        "demo",
        help="run a scripted PickAndLift episode and record the front camera",
        description=(
            "Run a scripted PickAndLift episode on the simulated robot and write "
            "DIR/demo.mp4 and DIR/front.png from the front camera."
        ),
    )
    demo.add_argument("--out", default="hammr-demo", help="output folder (default: hammr-demo)")
    demo.add_argument("--seed", type=non_negative, default=0, help="episode seed (default: 0)")
    demo.add_argument("--variation", type=int, default=0, help="task variation (default: 0)")
    demo.add_argument("--width", type=positive, default=640, help="image width, pixels")
    demo.add_argument("--height", type=positive, default=480, help="image height, pixels")
    demo.add_argument("--fps", type=positive, default=25, help="video frames per second")
    demo.set_defaults(handler=_demo_command)

    run = commands.add_parser(
        "run",
        help="plan a command, ask for approval, then execute it on the robot",
        description=(
            "Plan COMMAND, show the plan and ask for approval (y / n / an edit in words), then "
            "sense, perceive and move the simulated robot. Nothing moves without approval."
        ),
    )
    run.add_argument("text", metavar="COMMAND", help="the instruction, in quotes")
    approval = run.add_mutually_exclusive_group()
    approval.add_argument(
        "--yes",
        action="store_true",
        help="approve without asking (the audit log names the always-approve approver)",
    )
    approval.add_argument(
        "--auto-approve-low",
        action="store_true",
        help="run LOW-risk plans without asking; ask about MEDIUM and HIGH",
    )
    run.add_argument("--seed", type=non_negative, default=None, help="episode seed")
    run.add_argument(
        "--variation",
        type=int,
        default=None,
        help="task variation (default: one matching the command)",
    )
    run.add_argument("--audit", default=None, help="append the audit log to this JSONL file")
    run.add_argument(
        "--images",
        default=None,
        help="write the camera image with the detections drawn, as the approver sees it, into "
        "this existing folder",
    )
    run.add_argument(
        "--ungrounded",
        action="store_true",
        help="approve the plan's words before looking (default: look first, moving nothing, "
        "and approve the grounded plan: objects, tool goals, speeds, tolerance)",
    )
    run.add_argument(
        "--video",
        default=None,
        metavar="FILE.mp4",
        help="record the episode (H.264, with the step, detections and tool goal drawn)",
    )
    run.add_argument(
        "--cameras",
        nargs="+",
        default=["front"],
        metavar="CAMERA",
        help="cameras shown side by side in --video (default: front; also overhead, wrist)",
    )
    run.add_argument(
        "--fps", type=positive, default=25, help="frames per second of --video (default 25)"
    )
    run.add_argument(
        "--rerun",
        nargs="?",
        const="",
        default=None,
        metavar="FILE.rrd",
        help="record cameras, depth, point clouds, detections, the tool path and the plan's "
        "steps to a Rerun file, or open the viewer when no file is given (hammr[rerun])",
    )
    run.add_argument(
        "--rerun-fps",
        type=non_negative,
        default=None,
        metavar="FPS",
        help="camera frames per simulated second that --rerun streams while the arm moves "
        "(default 2: each frame renders every camera, about 0.1 s a camera on a small CPU; "
        "0: only the looks)",
    )
    run.add_argument(
        "--viewer",
        action="store_true",
        help="watch the simulated scene in MuJoCo's own viewer (a window; needs a display) "
        "from when the task is loaded until the run ends, motions at their real speed",
    )
    _add_llm(run)
    _add_detector(run)
    run.set_defaults(handler=_run_command)

    plan = commands.add_parser(
        "plan",
        help="plan a command and print the plan (nothing moves)",
        description="Plan COMMAND, apply any --edit requests in order, and print the plan.",
    )
    plan.add_argument("text", metavar="COMMAND", help="the instruction, in quotes")
    plan.add_argument(
        "--edit",
        action="append",
        default=[],
        metavar="TEXT",
        help="an edit in words, e.g. 'increase grasp offset to 0.02m' (repeatable)",
    )
    plan.add_argument(
        "--format",
        choices=("text", "markdown", "json"),
        default="text",
        help="how to print the plan (default: text)",
    )
    _add_llm(plan)
    plan.set_defaults(handler=_plan_command)

    from hammr.evaluation.cli import DESCRIPTION, add_arguments

    evaluate = commands.add_parser(
        "eval",
        help="many episodes of the simulated tasks through the whole pipeline",
        description=DESCRIPTION,
    )
    add_arguments(evaluate)
    evaluate.set_defaults(handler=_eval_command)

    from hammr.console.server import DESCRIPTION as SERVE_DESCRIPTION
    from hammr.console.server import add_arguments as add_serve_arguments

    serve = commands.add_parser(
        "serve",
        help="the operator's console in the browser (extra hammr[console])",
        description=SERVE_DESCRIPTION,
    )
    add_serve_arguments(serve)
    serve.set_defaults(handler=_serve_command)
    return parser


def _add_llm(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--llm",
        default=None,
        metavar="MODEL",
        help="a litellm model string (e.g. openai/gpt-5-mini, ollama/qwen2.5) to read commands "
        "and edits the rules do not understand",
    )
    parser.add_argument("--llm-api-base", default=None, help="server address for --llm")
    parser.add_argument("--llm-timeout", type=float, default=None, help="seconds per request")


def _add_detector(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--detector",
        choices=("color", "dino"),
        default="color",
        help="2D detector: the embedded colour detector, or GroundingDINO (hammr[vision])",
    )
    parser.add_argument(
        "--dino-model",
        default="IDEA-Research/grounding-dino-tiny",
        help="GroundingDINO model id or local folder (with --detector dino)",
    )


def _planner(args: argparse.Namespace) -> Planner:
    from hammr.planner import Planner

    if args.llm is None:
        return Planner()
    options: dict[str, object] = {}
    if args.llm_api_base:
        options["api_base"] = args.llm_api_base
    if args.llm_timeout is not None:
        options["timeout"] = args.llm_timeout
    return Planner(llm=args.llm, llm_options=options)


def _plan_command(args: argparse.Namespace) -> int:
    planner = _planner(args)
    plan = planner.plan(args.text)
    for text in args.edit:
        plan = planner.edit(plan, text)
    if args.format == "json":
        print(plan.model_dump_json(indent=2))
    elif args.format == "markdown":
        print(plan.to_markdown())
    else:
        print(plan.to_text())
    return 0


class _ShowAndApprove:
    """``--yes``: print the plan (grounded when it is), then approve it with the named
    always-approve approver; with ``image_dir``, write the detection image there as the
    console approver does."""

    def __init__(self, image_dir: str | None = None) -> None:
        self.image_dir = None if image_dir is None else Path(image_dir)

    def __call__(self, plan: Plan) -> Decision:
        from hammr.approval import always_approve

        print(plan.to_text())
        print("Approved with --yes (approver: always_approve).")
        return always_approve(plan)

    def review_grounded(self, plan: Plan, grounded: GroundedPlan) -> Decision:
        from hammr.approval.console import write_detection_image

        print(grounded.to_text())
        if self.image_dir is not None:
            print(write_detection_image(self.image_dir, plan, grounded))
        return self(plan)


def _check_run_outputs(args: argparse.Namespace) -> None:
    """Every output path of ``hammr run``, before anything is planned, asked or moved."""
    from hammr.outputs import check_output_dir, check_output_file

    if args.images is not None:  # an existing folder, as its help says
        if not Path(args.images).is_dir():
            raise InvalidInputError(
                f"--images {args.images}: the folder does not exist; make it first or give "
                "another folder."
            )
        check_output_dir(args.images, "--images")
    if args.video:
        check_output_file(args.video, "--video", suffixes=(".mp4",))
    if args.audit:
        check_output_file(args.audit, "--audit")
    if args.rerun:
        check_output_file(args.rerun, "--rerun", suffixes=(".rrd",))


def _rerun_fps(args: argparse.Namespace) -> int:
    """The camera rate of ``--rerun`` (frames per simulated second), checked before anything
    runs: ``--rerun-fps`` without ``--rerun`` would change nothing, so it is refused."""
    from hammr.errors import InvalidInputError
    from hammr.video.rerun_log import DEFAULT_FPS, MAX_FPS

    if args.rerun_fps is None:
        return DEFAULT_FPS
    if args.rerun is None:
        raise InvalidInputError(
            "--rerun-fps sets how often --rerun records the cameras; give --rerun FILE.rrd too, "
            "or leave --rerun-fps out."
        )
    if args.rerun_fps > MAX_FPS:
        raise InvalidInputError(
            f"--rerun-fps {args.rerun_fps} is more than {MAX_FPS} frames per simulated second; "
            "each frame renders every camera: choose a lower rate."
        )
    return int(args.rerun_fps)


def _run_command(args: argparse.Namespace) -> int:
    from hammr.approval import ConsoleApprover, auto_approve
    from hammr.pipeline import run
    from hammr.plan import RiskLevel
    from hammr.progress import RunEvent, format_event
    from hammr.sim.backend import MujocoBackend

    _check_run_outputs(args)
    rerun_fps = _rerun_fps(args)
    if args.viewer:
        from hammr.sim.viewer import check_viewer

        check_viewer()  # no display: said before anything is planned, asked or moved
    console = ConsoleApprover("console user", image_dir=args.images)
    approve: Approver
    if args.yes:
        approve = _ShowAndApprove(args.images)
    elif args.auto_approve_low:
        approve = auto_approve(RiskLevel.LOW, person=console)
    else:
        approve = console
    detector = None
    if args.detector == "dino":
        from hammr.perception.grounding_dino import GroundingDinoDetector

        # Load before planning, so a missing model fails before anyone is asked to approve.
        print(f"Loading GroundingDINO from {args.dino_model!r} ...", file=sys.stderr)
        detector = GroundingDinoDetector(args.dino_model)
        detector.load()
    planner = _planner(args)
    seed, drawn = (args.seed, False) if args.seed is not None else (_draw_seed(), True)
    backend = MujocoBackend()
    unknown = [c for c in args.cameras if c not in backend.cameras()]
    if unknown:  # said before anything is planned, asked or moved
        backend.close()
        raise InvalidInputError(
            f"--cameras: unknown camera(s) {', '.join(unknown)}; the cameras are "
            f"{', '.join(backend.cameras())}."
        )
    listeners: list[Any] = []
    if args.rerun is not None:
        from hammr.video.rerun_log import RerunRecording

        listeners.append(RerunRecording(backend, args.rerun or None, fps=rerun_fps))

    def on_loaded(task: TaskInfo) -> None:
        again = f" (drawn; --seed {seed} lays this scene out again)" if drawn else ""
        print(f"task {task.name}, variation {task.variation}, seed {seed}{again}", flush=True)
        if args.viewer:
            from hammr.sim.viewer import SimViewer

            listeners.append(SimViewer(backend))
        if args.video:
            from hammr.video import EpisodeVideo

            video = EpisodeVideo(backend, args.video, cameras=args.cameras, fps=args.fps)
            listeners.append(video.start())

    def on_progress(event: RunEvent) -> None:
        line = format_event(event)
        if line is not None:
            print(line, flush=True)
        for listener in listeners:
            listener.on_event(event)

    try:
        result = run(
            args.text,
            approve=approve,
            backend=backend,
            scorer=backend.scorer,
            planner=planner,
            detector=detector,
            audit=args.audit,
            seed=seed,
            variation=args.variation,
            on_task_loaded=on_loaded,
            grounded=not args.ungrounded,
            progress=on_progress,
        )
    finally:
        for listener in listeners:
            listener.close()
        backend.close()
    print(result.summary())
    if args.video and any(getattr(x, "frames", 0) for x in listeners):
        print(f"video: {args.video}")
    if args.rerun:
        print(f"rerun: {args.rerun}")
    if result.interrupted:
        print("hammr run: interrupted; the arm was stopped where it was.", file=sys.stderr)
        return 130
    return 0 if result.success else 1


def _draw_seed() -> int:
    """A fresh episode seed, short enough to type back after ``--seed``."""
    import secrets

    return secrets.randbelow(1_000_000)


def run_demo(
    out: str | Path,
    *,
    seed: int = 0,
    variation: int = 0,
    width: int = 640,
    height: int = 480,
    fps: int = 25,
) -> tuple[Path, Path, bool, str]:
    """Record a scripted PickAndLift episode.

    Returns ``(video path, image path, task succeeded, instruction)``.

    Raises:
        InvalidInputError: bad size, fps, seed or variation (from the backend).
        OSError: the video or image could not be written.
    """
    import cv2

    from hammr.outputs import check_output_dir
    from hammr.sim.backend import MujocoBackend
    from hammr.sim.oracle import solve

    folder = check_output_dir(out, "--out")
    video_path = folder / "demo.mp4"
    image_path = folder / "front.png"

    from hammr.video import EpisodeVideo

    backend = MujocoBackend(width=width, height=height, render=True)
    try:
        info = backend.load_task("pick_and_lift", seed=seed, variation=variation)
        with EpisodeVideo(backend, video_path, fps=fps, annotate=False) as video:
            video.start()
            success, _, _ = solve(backend)
            video.writer.write(backend.get_camera_observation("front").rgb)
        last = backend.get_camera_observation("front").rgb
    finally:
        backend.close()

    if not cv2.imwrite(str(image_path), cv2.cvtColor(last, cv2.COLOR_RGB2BGR)):
        raise OSError(f"Could not write {image_path}.")
    return video_path, image_path, success, info.descriptions[0]


def tasks_listing() -> str:
    """Every registered task: its kind, its simulated variations (each parameter's values,
    once) and example commands; a task the simulator does not offer is listed as such."""
    from hammr.sim.tasks import TASKS
    from hammr.tasks import registry

    blocks = []
    for planning in registry.all_tasks():
        task = TASKS.get(planning.name)
        if task is None:
            lines = [f"{planning.name}: kind {planning.category.value}, not simulated here"]
            lines += [f'  hammr plan "{phrase}"' for phrase in planning.examples[:2]]
            blocks.append("\n".join(lines))
            continue
        n = task.num_variations
        aliases = ", ".join(task.aliases)
        lines = [
            f"{task.name} ({aliases}): {n} variation{'' if n == 1 else 's'}, "
            f"kind {planning.category.value}"
        ]
        lines += [f"  {key}: {', '.join(values)}" for key, values in _variation_values(task)]
        lines += [f'  hammr run --yes "{phrase}"' for phrase in task.descriptions(0)[:2]]
        blocks.append("\n".join(lines))
    blocks.append("Evaluate: hammr eval --tasks TASK --episodes N (see hammr eval --help).")
    return "\n\n".join(blocks)


def _variation_values(task: Any) -> list[tuple[str, list[str]]]:
    """Each variation parameter of a simulated task and its values, in first-seen order."""
    values: dict[str, dict[str, None]] = {}
    for variation in range(task.num_variations):
        for key, value in task.parameters(variation).items():
            values.setdefault(key, {})[str(value)] = None
    return [(key, list(seen)) for key, seen in values.items()]


def _tasks_command(args: argparse.Namespace) -> int:
    print(tasks_listing())
    return 0


def _eval_command(args: argparse.Namespace) -> int:
    from hammr.evaluation.cli import run_from_args

    return run_from_args(args)


def _serve_command(args: argparse.Namespace) -> int:
    from hammr.console.server import run_from_args

    return run_from_args(args)


def _demo_command(args: argparse.Namespace) -> int:
    video, image, success, instruction = run_demo(
        args.out,
        seed=args.seed,
        variation=args.variation,
        width=args.width,
        height=args.height,
        fps=args.fps,
    )
    print(f"task: {instruction!r} (pick_and_lift, seed {args.seed}, variation {args.variation})")
    print(f"video: {video}")
    print(f"image: {image}")
    print(f"success: {'yes' if success else 'no'}")
    return 0 if success else 1


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``hammr`` console script; returns the exit status."""
    argv = list(sys.argv[1:] if argv is None else argv)
    parser = build_parser()
    args = parser.parse_args(argv)
    if args.verbose:
        from hammr.logs import enable_logging

        enable_logging()
    try:
        return int(args.handler(args))
    except HammrError as exc:
        print(f"hammr {args.command}: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"hammr {args.command}: interrupted; nothing more moves.", file=sys.stderr)
        return 130
    except BrokenPipeError:  # the reader went away (``hammr plan ... | head``): end quietly
        with contextlib.suppress(OSError, ValueError):  # the final flush must not fail again
            os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 141


if __name__ == "__main__":
    sys.exit(main())
