"""``hammr eval`` (also ``python -m hammr.evaluation``): the evaluation's command line.

Every output path is checked before the first episode (a bad one: one line, exit 2). Ctrl-C,
and as it SIGTERM, SIGHUP, SIGQUIT, SIGUSR1 or SIGUSR2 (:mod:`hammr.shutdown`), stops the arm,
writes the summary of the episodes that finished and exits 130 with one line; ``--resume``
continues from the ``--jsonl`` journal, telling on stderr each line it does not believe
(:func:`hammr.evaluation.journal.check_journal`) before it runs those episodes again.
"""

from __future__ import annotations

import argparse
import contextlib
import csv
import json
import logging
import sys
from collections.abc import Sequence
from dataclasses import fields
from pathlib import Path

from hammr.argtypes import non_negative, positive
from hammr.errors import HammrError
from hammr.evaluation.plot import PLOT_FORMATS, plot_summary
from hammr.evaluation.records import EpisodeRecord
from hammr.evaluation.runner import EvaluationInterrupted, evaluate
from hammr.evaluation.summary import format_table, layouts_kept, summarize
from hammr.outputs import check_output_dir, check_output_file
from hammr.shutdown import Shutdown

__all__ = ["add_arguments", "build_parser", "main", "run_from_args"]

DESCRIPTION = (
    "Run many episodes of the simulated tasks through the whole pipeline (plan, the named "
    "benchmark approver, sense, perceive, move), score each with the simulator's success check "
    "and print the results in the form of the reference paper's Table 1."
)


def _noise_fraction(text: str) -> float:
    from hammr.sim.backend import MAX_DEPTH_NOISE

    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"expected a fraction such as 0.003, got {text!r}"
        ) from None
    if not 0.0 <= value <= MAX_DEPTH_NOISE:  # NaN fails too
        raise argparse.ArgumentTypeError(
            f"expected a fraction of the range from 0 to {MAX_DEPTH_NOISE}, got {text}"
        )
    return value


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Add the evaluation's options to ``parser``."""
    parser.add_argument(
        "--episodes", type=positive, default=15, help="episodes per task (default: 15)"
    )
    parser.add_argument(
        "--seed",
        type=non_negative,
        default=0,
        help="evaluation seed; episode i is laid out from seed*100003+i (default: 0)",
    )
    parser.add_argument(
        "--tasks", nargs="+", metavar="TASK", help="task names (default: all; see hammr tasks)"
    )
    parser.add_argument(
        "--variation",
        type=non_negative,
        default=None,
        help="use this variation in every episode (default: rotate through them)",
    )
    parser.add_argument(
        "--depth-noise",
        type=_noise_fraction,
        default=0.0,
        metavar="FRACTION",
        help="Gaussian depth noise of every camera as a fraction of the range, e.g. 0.003 = "
        "0.3 %% (3 mm at 1 m); added to a randomised world's own (default: 0, exact depth)",
    )
    parser.add_argument(
        "--workers",
        type=positive,
        default=1,
        help="run episodes in this many processes (default: 1, in this process)",
    )
    parser.add_argument(
        "--ray",
        nargs="?",
        const="",
        default=None,
        metavar="ADDRESS",
        help="run episodes as Ray tasks (hammr[ray]); ADDRESS of a running cluster, or none "
        "for a local instance",
    )
    parser.add_argument(
        "--randomize",
        action="store_true",
        help="randomised worlds (where the simulator offers them)",
    )
    parser.add_argument("--json", metavar="FILE", help="write the summary and every episode")
    parser.add_argument("--csv", metavar="FILE", help="write one row per episode")
    parser.add_argument(
        "--jsonl",
        metavar="FILE",
        help="write one line per episode as each finishes (the journal --resume reads)",
    )
    parser.add_argument(
        "--resume",
        action="store_true",
        help="continue the evaluation in --jsonl FILE, running only the episodes it lacks; "
        "a line that fails its checks (chain, HMAC, fields, seed) is told and run again",
    )
    parser.add_argument(
        "--plot",
        metavar="FILE",
        help=f"draw success and time per task beside the reference ({', '.join(PLOT_FORMATS)})",
    )
    parser.add_argument(
        "--videos", metavar="DIR", help="record each episode's front camera to DIR/TASK-N.mp4"
    )
    parser.add_argument(
        "--fps", type=positive, default=25, help="frame rate of --videos (default: 25)"
    )
    shown = parser.add_mutually_exclusive_group()
    shown.add_argument(
        "--progress",
        action="store_true",
        help="show the progress bar even when stderr is not a terminal",
    )
    shown.add_argument("--quiet", action="store_true", help="no progress bar")
    parser.add_argument(
        "-v", "--verbose", action="store_true", help="log one line per episode to stderr"
    )


def build_parser(prog: str = "python -m hammr.evaluation") -> argparse.ArgumentParser:
    """The evaluation's own parser (``hammr eval`` adds the same options as a subcommand)."""
    parser = argparse.ArgumentParser(prog=prog, description=DESCRIPTION)
    add_arguments(parser)
    return parser


def _check_outputs(args: argparse.Namespace) -> None:
    for option, value in (("--json", args.json), ("--csv", args.csv), ("--jsonl", args.jsonl)):
        if value:
            check_output_file(value, option)
    if args.plot:
        check_output_file(args.plot, "--plot", suffixes=PLOT_FORMATS)
    if args.videos:
        check_output_dir(args.videos, "--videos")


def _write_outputs(args: argparse.Namespace, records: Sequence[EpisodeRecord]) -> None:
    summary = summarize(records)
    if args.json:
        payload = {
            "summary": summary,
            "layouts_kept": layouts_kept(records),
            "episodes": [r.to_dict() for r in records],
        }
        Path(args.json).write_text(json.dumps(payload, indent=2))
    if args.csv:
        with open(args.csv, "w", newline="") as f:
            writer = csv.DictWriter(f, fieldnames=[fl.name for fl in fields(EpisodeRecord)])
            writer.writeheader()
            writer.writerows(r.to_dict() for r in records)
    if args.plot and records:
        plot_summary(summary, args.plot)


def run_from_args(args: argparse.Namespace) -> int:
    """Run the evaluation ``args`` describe; the exit status (0, 2 bad input, 130 Ctrl-C or
    another ending signal)."""
    from hammr.logs import enable_logging

    if args.verbose:
        enable_logging(logging.INFO)
    with Shutdown(ends_process=True) as ending:  # SIGTERM, SIGHUP, ... end it as Ctrl-C does
        return _evaluate(args, ending)


def _evaluate(args: argparse.Namespace, ending: Shutdown) -> int:
    try:
        if args.resume and not args.jsonl:
            raise HammrError("--resume needs --jsonl FILE: the journal to continue.")
        _check_outputs(args)
        records = evaluate(
            args.tasks,
            episodes=args.episodes,
            seed=args.seed,
            variation=args.variation,
            depth_noise=args.depth_noise,
            workers=args.workers,
            ray=args.ray is not None,
            ray_address=args.ray or None,
            jsonl=args.jsonl,
            resume=args.resume,
            randomize=args.randomize,
            video_dir=args.videos,
            fps=args.fps,
            progress=False if args.quiet else True if args.progress else None,
        )
    except EvaluationInterrupted as stop:
        ending.interrupted()
        ending.hold()  # the summary and the outputs are written, whatever signal comes now
        if stop.records:
            print(format_table(summarize(stop.records)))
        with contextlib.suppress(HammrError, OSError):
            _write_outputs(args, stop.records)
        written = [f for f in (args.json, args.csv, args.plot) if f]
        kept = f"; their summary is above and in {', '.join(written)}" if written else ""
        if not written and stop.records:
            kept = "; their summary is above"
        again = f" (continue with --resume --jsonl {args.jsonl})" if args.jsonl else ""
        by = "" if ending.name in (None, "SIGINT") else f"{ending.name}: "
        print(
            f"interrupted: {by}{len(stop.records)} of {stop.total} episodes finished{kept}{again}.",
            file=sys.stderr,
        )
        return 130
    except HammrError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:  # before the first episode began: nothing moved
        ending.interrupted()
        print(f"interrupted: {ending.name}: no episode was run.", file=sys.stderr)
        return 130
    ending.hold()  # every episode finished: the outputs are written whatever signal comes now
    print(format_table(summarize(records)))
    try:
        _write_outputs(args, records)
    except (HammrError, OSError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    if ending.name is not None:
        print(f"interrupted: {ending.name} after every episode finished.", file=sys.stderr)
        return 130
    return 0


def main(argv: Sequence[str] | None = None, *, prog: str = "python -m hammr.evaluation") -> int:
    """Entry point of ``python -m hammr.evaluation``; returns the exit status."""
    return run_from_args(build_parser(prog).parse_args(argv))
