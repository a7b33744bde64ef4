"""Risk from the task's structure alone, never from the command's words."""

from __future__ import annotations

from hammr.language import TaskSpec
from hammr.plan import Category, RiskLevel

__all__ = ["assess_risk"]


def assess_risk(spec: TaskSpec) -> tuple[RiskLevel, str]:
    """Risk from the task's structure alone (never from the command's words)."""
    if spec.category is Category.REACH:
        return RiskLevel.LOW, "No object is grasped: the arm only moves its tool to a target."
    if spec.category is Category.PUSH:
        return RiskLevel.LOW, "No object is grasped: the arm only presses a button."
    if spec.category is Category.PICK_AND_LIFT:
        return (
            RiskLevel.MEDIUM,
            "One object is grasped by friction and carried: a misaligned grasp can drop it or "
            "knock a neighbour.",
        )
    if spec.category is Category.PICK_AND_PLACE:
        return (
            RiskLevel.MEDIUM,
            "One object is grasped by friction and carried over the bin's rim: a slip can drop "
            "it outside the bin.",
        )
    if spec.category is Category.PLACE_ON:
        return (
            RiskLevel.MEDIUM,
            f"One object is grasped by friction and set down on the {spec.destination}: a "
            "misplaced release can topple it or push the object below aside.",
        )
    return (
        RiskLevel.HIGH,
        f"{spec.count} blocks are grasped and placed in turn, and the stack's state must be "
        "tracked between cycles: one misplaced block can topple every block above it.",
    )
