"""Why an execution halts early: interruption, leaving the sealed grounding, a malformed backend
result (checked here).
"""

from __future__ import annotations

import math

import numpy as np

from hammr.backend import GripperResult, MoveResult
from hammr.errors import MotionError


class _Interrupted(Exception):
    """The cancel token was set (or Ctrl-C was pressed).

    Args:
        sim_time: robot seconds the step ran before it was stopped (0.0: it had not begun).
    """

    def __init__(self, sim_time: float = 0.0) -> None:
        super().__init__("interrupted")
        self.sim_time = float(sim_time)


class _OffPlan(MotionError):
    """The scene or a goal left the sealed grounded plan's tolerance."""


class _Fault(MotionError):
    """The backend returned something malformed."""


def _move_result(result: object) -> MoveResult:
    """``result`` if it is a well-formed MoveResult; else a fault."""
    if not isinstance(result, MoveResult):
        raise _Fault(f"move_to_position returned {type(result).__name__}, not a MoveResult.")
    for name in ("success", "blocked", "stopped"):
        flag = getattr(result, name)
        if not isinstance(flag, (bool, np.bool_)):
            raise _Fault(f"move_to_position reported {name}={flag!r}, not True or False.")
    position = np.asarray(result.position, dtype=float)
    if position.shape != (3,) or not np.all(np.isfinite(position)):
        raise _Fault(f"move_to_position reported the tool at {result.position!r}.")
    if not (isinstance(result.error, (int, float)) and math.isfinite(result.error)):
        raise _Fault(f"move_to_position reported an error of {result.error!r} m.")
    if not (isinstance(result.sim_time, (int, float)) and math.isfinite(result.sim_time)):
        raise _Fault(f"move_to_position reported {result.sim_time!r} s.")
    return result


def _gripper_result(result: object) -> GripperResult:
    """``result`` if it is a well-formed GripperResult; else a fault."""
    if not isinstance(result, GripperResult):
        raise _Fault(f"control_gripper returned {type(result).__name__}, not a GripperResult.")
    if not isinstance(result.holding, (bool, np.bool_)):
        raise _Fault(f"control_gripper reported holding={result.holding!r}, not True or False.")
    if not (isinstance(result.opening, (int, float)) and math.isfinite(result.opening)):
        raise _Fault(f"control_gripper reported a finger gap of {result.opening!r} m.")
    if not (isinstance(result.sim_time, (int, float)) and math.isfinite(result.sim_time)):
        raise _Fault(f"control_gripper reported {result.sim_time!r} s.")
    return result
