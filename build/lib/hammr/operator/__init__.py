"""The operator core: one robot, its plans by digest, the operator's decisions, stop, audit.

The MCP server (:mod:`hammr.mcp`) and the browser console share it. See
:class:`~hammr.operator.core.Operator`.
"""

from hammr.operator.control import ControlError, ControlLease
from hammr.operator.core import UNGATED_APPROVER, Operator
from hammr.operator.manual import Bounds, ManualSession
from hammr.operator.plans import PlanBook, PlanRecord, PlanStatus
from hammr.operator.robot import RobotThread

__all__ = [
    "UNGATED_APPROVER",
    "Bounds",
    "ControlError",
    "ControlLease",
    "ManualSession",
    "Operator",
    "PlanBook",
    "PlanRecord",
    "PlanStatus",
    "RobotThread",
]
