"""The operator core: one robot, its plans by digest, the operator's decisions, stop, audit.

The MCP server (:mod:`hammr.mcp`) and the browser console share it. See
:class:`~hammr.operator.core.Operator`.
"""

from hammr.operator.control import ControlError, ControlLease
from hammr.operator.core import UNGATED_APPROVER, ExecutionClaim, Operator
from hammr.operator.manual import Bounds, ManualSession
from hammr.operator.plans import PlanBook, PlanRecord, PlanStateError, PlanStatus
from hammr.operator.robot import RobotThread

__all__ = [
    "UNGATED_APPROVER",
    "Bounds",
    "ControlError",
    "ControlLease",
    "ExecutionClaim",
    "ManualSession",
    "Operator",
    "PlanBook",
    "PlanRecord",
    "PlanStateError",
    "PlanStatus",
    "RobotThread",
]
