"""The three agents that carry out an approved plan, each over the RobotBackend protocol only.

Sensing loads the task and captures the cameras; Perception turns the plan's words into objects
in the robot base frame; Motion executes the approved steps, halting on the first failure.
"""

from hammr.agents.motion import ActionRecord, ExecutionResult, MotionAgent, StepOutcome
from hammr.agents.perception import PerceptionAgent, SceneEstimate
from hammr.agents.sensing import SensingAgent, SensingResult

__all__ = [
    "ActionRecord",
    "ExecutionResult",
    "MotionAgent",
    "PerceptionAgent",
    "SceneEstimate",
    "SensingAgent",
    "SensingResult",
    "StepOutcome",
]
