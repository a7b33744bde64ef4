"""MotionAgent: execute an approved plan's steps on a robot, halting on the first failure.

It accepts only an :class:`~hammr.approval.ApprovedPlan`, re-checks its digest before the first
motion, and turns each symbolic step into tool positions relative to the perceived objects
(robot base frame, metres, z up; the geometry of each primitive is documented in
:mod:`hammr.plan`). Every action and its measured result is written to the audit log.

How the tool comes at each object is chosen by asking the robot (:mod:`hammr.agents.approach`):
straight down where the arm reaches every point of the step sequence that way, else tilted
(leaning towards the base near it, away from it at the far edge), else with the approach point
brought closer; the choice and its reason go into the audit log (``approach_chosen``) and the
step's outcome, and a grasp, press or reach with no way in fails before anything moves. A
tilted approach is kept until the next approach, so a held object stays level. Pointing down,
approaches are vertical; tilted, they run along the approach axis.

Derive, don't trust, and execute from what was sealed: :meth:`MotionAgent.execute` derives the
sealed plan again (:func:`hammr.approval.derive`), runs from the seal's private snapshot
(:meth:`~hammr.approval.ApprovedPlan.snapshot`), re-checked before every step, and hands
callbacks copies only. Before the first motion it looks for itself (``look``: every camera,
perceived with the caller's detector) and moves nothing when an object the plan acts on, in the
scene it was handed or in the sealed grounded plan, is off what it sees by more than the
tolerance. When a grounded plan was sealed (:meth:`MotionAgent.ground` made it, the person saw
it), every commanded tool position must lie within its tolerance of the goal shown, with the
speeds and yaws shown; otherwise nothing more moves.

Any exception or malformed result (``None``, NaN) from the backend, a move whose reported
arrival the measured tool position contradicts, a cancel token set (watched while each move
runs, so a move still running is stopped at once), or Ctrl-C halts the plan, calls
``backend.stop()`` and ends in a failed :class:`ExecutionResult` that says why
(``halted_by``); the arm stays where it stopped. Every robot motion goes through one drive
(:mod:`~hammr.agents.motion.drive`), which moves nothing without a live seal for the step
being executed.

The agent never sees a scorer: whether the task is solved is not its business. Whoever holds
one (``hammr.pipeline.run``, an evaluation) passes ``after_action``, which is called after every
robot action with its :class:`ActionRecord`, and asks the scorer there.

The agent is composed, not inherited: one module an idea, each handed the services it uses.
:mod:`~hammr.agents.motion.results` (what an execution reports), ``state`` (one run's mutable
state and what it has done so far), ``kinds`` (the one place the agent reads a task's kind),
``faults`` (why a run halts, malformed backend results), ``watch`` (a cancel token watched
while a robot call runs), ``arrival`` (a move that ends at rest, held to the measured tool
position), ``drive`` (the only way to the robot's motion: a live seal for the step being
executed, the token watched, arrival measured), ``arm`` (the drive, the robot's hand and
capabilities, the speeds, the audit log, shared by all), and the services the primitives are
handed: ``targets`` (which located object a step means, stack cycles, re-looks), ``yaw``
(grasp yaw and finger fit), ``approaches`` (the way in to an object), ``routes`` (free moves
kept clear of other objects) and ``moves`` (the tool through waypoints). ``primitives`` and
``gripper`` hold one small object a primitive (its tool goal and how it is carried out);
``step`` is one step's flow and the table of primitives; ``grounding``
(:meth:`MotionAgent.ground`), ``look`` (the agent's own look before its first motion, held to
the scene handed and the sealed grounding), ``recover`` (:meth:`MotionAgent.recover`) and
``agent`` (:meth:`MotionAgent.execute`) use them.
"""

from hammr.agents.motion.agent import MotionAgent
from hammr.agents.motion.results import ActionRecord, CancelToken, ExecutionResult, StepOutcome

__all__ = ["ActionRecord", "CancelToken", "ExecutionResult", "MotionAgent", "StepOutcome"]
