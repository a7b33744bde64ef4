"""The console approver: shows a plan (grounded, when it can be) and reads y / n / an edit."""

from __future__ import annotations

import os
import sys
from pathlib import Path
from typing import TextIO

from pydantic import ValidationError

from hammr.approval.decision import Decision
from hammr.errors import InvalidInputError
from hammr.grounded import GroundedPlan
from hammr.plan import Plan

__all__ = ["ConsoleApprover", "write_detection_image"]


def write_detection_image(folder: Path, plan: Plan, grounded: GroundedPlan) -> str:
    """Write ``grounded``'s image (the detections drawn) into ``folder``; the line that says
    where it is, or why there is none."""
    if grounded.image is None:
        return "  (no camera image to draw the detections on)"
    path = folder / f"plan-{plan.digest[:12]}-{grounded.image.camera}.png"
    try:
        path.write_bytes(grounded.image.png)
    except OSError as exc:
        return f"  (the detection image could not be written: {exc})"
    return f"  Detections drawn: {path}"


class ConsoleApprover:
    """Shows the plan on a text stream and reads y / n / an edit request.

    In the grounded order (the default of :func:`hammr.pipeline.run`) it also shows which
    located object each step acts on, where, each step's tool goal and speed, and the tolerance
    the scene is held to; with ``image_dir`` it writes the camera image with the detections
    drawn there and prints its path.

    Args:
        name: who is approving (recorded as the approver).
        input, output: streams; default ``sys.stdin`` / ``sys.stdout`` at call time.
        image_dir: an existing folder for the detection images, or ``None`` to write none.

    Answers: ``y`` / ``yes`` approves; ``n`` / ``no`` rejects (a reason is then asked;
    ``n: reason`` gives it at once); anything else is an edit request. End of input rejects.
    """

    def __init__(
        self,
        name: str = "console user",
        *,
        input: TextIO | None = None,
        output: TextIO | None = None,
        image_dir: str | os.PathLike[str] | None = None,
    ) -> None:
        if not isinstance(name, str) or not name.strip():
            raise InvalidInputError("name must say who approves at this console.")
        if image_dir is not None and not Path(image_dir).is_dir():
            raise InvalidInputError(f"image_dir {image_dir} is not an existing folder.")
        self.name = name.strip()
        self._input = input
        self._output = output
        self._image_dir = None if image_dir is None else Path(image_dir)

    def _io(self) -> tuple[TextIO, TextIO]:
        return (self._input or sys.stdin, self._output or sys.stdout)

    def __call__(self, plan: Plan) -> Decision:
        """Show ``plan`` (words only: the ungrounded order) and read the decision."""
        self._io()[1].write(plan.to_text() + "\n")
        return self._read()

    def review_grounded(self, plan: Plan, grounded: GroundedPlan) -> Decision:
        """Show ``plan`` and what the arm will do in the scene, then read the decision."""
        writer = self._io()[1]
        writer.write(plan.to_text() + "\n\n" + grounded.to_text() + "\n")
        if self._image_dir is not None:
            writer.write(write_detection_image(self._image_dir, plan, grounded) + "\n")
        return self._read()

    def _read(self) -> Decision:
        reader, writer = self._io()
        while True:
            writer.write(
                "Approve this plan? [y]es / [n]o / or type an edit "
                "(e.g. 'lower the approach height by 2 cm'): "
            )
            writer.flush()
            line = reader.readline()
            if not line:
                writer.write("\n")
                return Decision.reject("input ended before a decision", approver=self.name)
            answer = line.strip()
            lowered = answer.lower()
            if not answer:
                continue
            if lowered in {"y", "yes", "approve"}:
                return Decision.approve(approver=self.name)
            reason: str | None
            if lowered in {"n", "no", "reject"}:
                writer.write("Reason for rejecting (optional): ")
                writer.flush()
                reason = reader.readline().strip() or "rejected at the console"
            else:
                reason = next(
                    (
                        answer[len(prefix) :].strip() or "rejected at the console"
                        for prefix in ("n:", "no:", "reject:")
                        if lowered.startswith(prefix)
                    ),
                    None,
                )
            try:
                if reason is not None:
                    return Decision.reject(reason, approver=self.name)
                return Decision.edit(answer, approver=self.name)
            except ValidationError as exc:  # too long, or control characters: ask again
                writer.write(f"That answer cannot be used ({_first_problem(exc)}); try again.\n")

    def notify(self, message: str) -> None:
        """Show a message from the gate (e.g. why an edit was refused)."""
        self._io()[1].write(message + "\n")


def _first_problem(exc: ValidationError) -> str:
    errors = exc.errors()
    return str(errors[0]["msg"]) if errors else "invalid"
