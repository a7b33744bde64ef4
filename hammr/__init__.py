"""hammr: language-guided robot manipulation with explainable plans and a human approval gate.

The public API. Names are imported lazily, so ``from hammr import Planner`` does not load the
simulator, and the simulator does not load the language models.
"""

from __future__ import annotations

import importlib
import logging
from typing import Any

__version__ = "0.1.0"

# A library is quiet unless its application asks (see hammr.logs.enable_logging).
logging.getLogger("hammr").addHandler(logging.NullHandler())

_EXPORTS: dict[str, str] = {
    # errors
    "HammrError": "hammr.errors",
    "InvalidInputError": "hammr.errors",
    "WorkspaceError": "hammr.errors",
    "PlanningError": "hammr.errors",
    "EditError": "hammr.errors",
    "ApprovalError": "hammr.errors",
    "PerceptionError": "hammr.errors",
    "MotionError": "hammr.errors",
    "BackendError": "hammr.errors",
    "VariationError": "hammr.errors",
    # the robot protocol
    "RobotBackend": "hammr.backend",
    "TaskInfo": "hammr.backend",
    "Observation": "hammr.backend",
    "MoveResult": "hammr.backend",
    "GripperResult": "hammr.backend",
    "RobotState": "hammr.backend",
    "GripperGeometry": "hammr.backend",
    "Capabilities": "hammr.backend",
    "Reachability": "hammr.backend",
    "Scorer": "hammr.backend",
    "PROTOCOL_VERSION": "hammr.backend",
    "adapt": "hammr.backend_compat",
    "check_backend": "hammr.testing",
    # plans, the planner, the approval gate and the audit log
    "Plan": "hammr.plan",
    "Step": "hammr.plan",
    "Parameter": "hammr.plan",
    "Revision": "hammr.plan",
    "RiskLevel": "hammr.plan",
    "Category": "hammr.plan",
    "Primitive": "hammr.plan",
    "PlanningTask": "hammr.tasks",
    "TaskSpec": "hammr.language",
    "ParameterEdit": "hammr.language",
    "StepEdit": "hammr.language",
    "EditOp": "hammr.language",
    "parse_command": "hammr.language",
    "parse_edits": "hammr.language",
    "Planner": "hammr.planner",
    "LLMInterpreter": "hammr.llm",
    "LLMCall": "hammr.llm",
    "Decision": "hammr.approval",
    "ApprovedPlan": "hammr.approval",
    "GroundedPlan": "hammr.grounded",
    "request_approval": "hammr.approval",
    "require_approval": "hammr.approval",
    "ConsoleApprover": "hammr.approval",
    "auto_approve": "hammr.approval",
    "always_approve": "hammr.approval",
    "AuditLog": "hammr.audit",
    "AuditReport": "hammr.audit",
    "verify_audit_log": "hammr.audit",
    # perception: words to 3D positions
    "detect_object_3d": "hammr.perception",
    "detect_objects_3d": "hammr.perception",
    "ColorDetector": "hammr.perception",
    "GroundingDinoDetector": "hammr.perception",
    # the default robot
    "MujocoBackend": "hammr.sim",
    # the agents and the pipeline
    "SensingAgent": "hammr.agents",
    "PerceptionAgent": "hammr.agents",
    "MotionAgent": "hammr.agents",
    "SceneEstimate": "hammr.agents",
    "ExecutionResult": "hammr.agents",
    "ActionRecord": "hammr.agents",
    "run": "hammr.pipeline",
    "EpisodeResult": "hammr.pipeline",
    # the simulated tasks
    "get_task": "hammr.sim.tasks",
    "task_names": "hammr.sim.tasks",
}

__all__ = ["__version__", *_EXPORTS]


def __getattr__(name: str) -> Any:
    module = _EXPORTS.get(name)
    if module is None:
        raise AttributeError(f"module 'hammr' has no attribute {name!r}")
    value = getattr(importlib.import_module(module), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(__all__)
