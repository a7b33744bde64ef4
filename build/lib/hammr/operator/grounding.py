"""The grounded plan an operator sees before approving, and the check that what runs matches it.

:func:`preview` senses and perceives (moving nothing) and binds a plan to the scene: which
located object each step acts on, the tool goals, the speeds, an image with the detections drawn
(:class:`~hammr.grounded.GroundedPlan`). An operator who approved after seeing one approves
*that*: at execution the plan is grounded again, and :func:`differences` must find nothing
farther than the grounded plan's tolerance (objects moved, other goals, other speeds), or the
execution is refused and a new look and approval are needed.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

from hammr.agents import MotionAgent, PerceptionAgent
from hammr.agents.detections import detection_image
from hammr.backend import Observation, RobotBackend
from hammr.grounded import DEFAULT_TOLERANCE, GroundedPlan
from hammr.perception.detector import Detector
from hammr.plan import Plan

__all__ = ["differences", "preview"]


def preview(
    backend: RobotBackend,
    plan: Plan,
    observations: Sequence[Observation],
    *,
    detector: Detector | None = None,
    tolerance: float = DEFAULT_TOLERANCE,
) -> GroundedPlan:
    """``plan`` grounded in ``observations`` (base frame, m), the first camera's image drawn.

    Raises:
        PerceptionError: an object of the plan was not found; nothing moves.
    """
    scene = PerceptionAgent(detector).perceive(observations, plan)
    agent = MotionAgent(backend)
    bare = agent.ground(plan, scene, tolerance=tolerance)
    if not observations:
        return bare
    image = detection_image(observations[0], bare.objects)
    return agent.ground(plan, scene, tolerance=tolerance, image=image)


def differences(shown: GroundedPlan, now: GroundedPlan) -> list[str]:
    """Sentences naming how ``now`` departs from ``shown`` by more than its tolerance."""
    tol = shown.tolerance
    out: list[str] = []
    if now.plan_digest != shown.plan_digest:
        return ["it grounds another plan"]
    before = {o.key: o for o in shown.objects}
    for obj in now.objects:
        old = before.get(obj.key)
        if old is None:
            out.append(f"{obj.key} was not in the plan shown")
        elif math.dist(old.position, obj.position) > tol:
            moved = math.dist(old.position, obj.position)
            out.append(f"{obj.key} moved {moved * 100:.1f} cm (tolerance {tol * 100:.1f} cm)")
    for a, b in zip(shown.steps, now.steps, strict=False):
        if (a.tool_goal is None) != (b.tool_goal is None) or (
            a.tool_goal is not None
            and b.tool_goal is not None
            and math.dist(a.tool_goal, b.tool_goal) > tol
        ):
            out.append(f"step {a.index}'s tool goal changed")
        if a.speed != b.speed or a.gripper != b.gripper or a.object != b.object:
            out.append(f"step {a.index}'s speed, gripper action or object changed")
    if len(shown.steps) != len(now.steps):
        out.append("the number of steps changed")
    return out
