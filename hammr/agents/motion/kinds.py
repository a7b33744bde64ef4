"""What the motion agent needs to know of a task beyond its steps, decided in one place.

A step's geometry follows from its primitive and the plan's parameters; three things follow
from the kind of task, and this module is the only one of the agent that reads a plan's
category to know them (compared with ``==``: a category is a name, not an identity).
"""

from __future__ import annotations

from dataclasses import dataclass

from hammr.plan import Category, Plan


@dataclass(frozen=True)
class TaskKind:
    """How a plan's kind of task shapes its motion.

    Attributes:
        stacks: the plan builds a stack: its blocks are interchangeable (each cycle takes its
            own instance, one reached straight down before one that needs a tilt), a block put
            down rests on the measured top of the stack, and the agent may look again between
            cycles.
        presses: its approach comes down onto an object to press it (a button): the
            fingertips touch the top and push along the approach.
        carries_to_centre: a held object is carried to the destination's centre (a target in
            space to lift into), not above its top.
    """

    stacks: bool = False
    presses: bool = False
    carries_to_centre: bool = False


def kind_of(plan: Plan) -> TaskKind:
    """The :class:`TaskKind` of ``plan``'s category."""
    category = plan.category
    return TaskKind(
        stacks=category == Category.STACK,
        presses=category == Category.PUSH,
        carries_to_centre=category == Category.PICK_AND_LIFT,
    )
