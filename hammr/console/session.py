"""Console: what the browser console does, on the shared operator core, without HTTP.

The console is one controller of one robot (:class:`~hammr.operator.Operator`); the person at
the page is its operator. It plans a command (loading the plan's task when the scene holds
another), edits by words, grounds a plan for the page, approves exactly the digest the page
shows (and only the newest plan of the session: a stale page cannot approve; a plan approved
once cannot be approved again), rejects with a reason, runs the approved plan on a worker
thread while the :class:`~hammr.console.live.LiveView` paces and streams it, and stops the arm
at once. Every decision is the operator core's, in its audit log, with the approver's name.
"""

from __future__ import annotations

import base64
import contextlib
import json
import threading
import time
from pathlib import Path
from typing import Any

from hammr.audit import AuditLog
from hammr.console.live import LiveView
from hammr.errors import HammrError, InvalidInputError
from hammr.operator import ExecutionClaim, Operator, PlanRecord
from hammr.pipeline import EpisodeResult, matching_variation
from hammr.plan import Plan

__all__ = ["ConflictError", "Console", "WatchedAudit"]


class ConflictError(HammrError):
    """The request names a plan or view the console no longer shows (a stale page)."""


class WatchedAudit(AuditLog):
    """An :class:`AuditLog` that also tells the console which plan step was just carried out."""

    def __init__(self, path: str | Path, **kwargs: Any) -> None:
        super().__init__(path, **kwargs)
        self.first_seq = len(self) + 1
        self.last_action: int = 0

    def record(self, event: str, **data: Any) -> dict[str, Any]:
        """Append the record (see :meth:`AuditLog.record`), noting step progress."""
        rec = super().record(event, **data)
        if event == "execution_started":
            self.last_action = 0
        elif event == "action" and isinstance(data.get("index"), int):
            self.last_action = int(data["index"])
        return rec


class Console:
    """The browser console's side of one robot.

    Args:
        operator: the shared operator core (its audit log must be a :class:`WatchedAudit`).
        backend: the raw backend the operator drives (for the live view's hook only).
        live: the live view (pacing and frames).
        operator_name: the default approver name shown on the page.
        seed: the episode seed of the tasks the console loads.
    """

    holder = "console"

    def __init__(
        self,
        operator: Operator,
        backend: object,
        live: LiveView,
        *,
        operator_name: str,
        seed: int | None = 0,
    ) -> None:
        if not isinstance(operator.audit, WatchedAudit):
            raise InvalidInputError("The console needs its operator core to use a WatchedAudit.")
        self.operator = operator
        self.audit: WatchedAudit = operator.audit
        self.live = live
        self.operator_name = operator_name
        self.seed = seed
        self._backend = backend
        self._task: str | None = None
        self._scene: tuple[str, int | None] | None = None
        self._current: str | None = None
        self._grounded: dict[str, str] = {}
        self._lock = threading.Lock()
        self._deciding = threading.Lock()  # one approval of the page at a time
        self._thread: threading.Thread | None = None
        self._episode: dict[str, Any] = {"status": "idle"}
        self.streams_live = False

    # --------------------------------------------------------------------- scene
    def load(
        self, task: str, seed: int | None = None, variation: int | None = None
    ) -> dict[str, Any]:
        """Load ``task`` (the simulator lays it out; a real robot describes it)."""
        self._refuse_while_running()
        info = self.operator.load_task(
            self.holder, task, seed=self.seed if seed is None else seed, variation=variation
        )
        self._task = info.name
        self._scene = (info.name, info.variation)
        self.streams_live = bool(self.operator.call(lambda: self.live.attach(self._backend)))
        return {"task": info.name, "variation": info.variation, "seed": info.seed}

    # --------------------------------------------------------------------- plans
    def propose(self, command: str) -> dict[str, Any]:
        """Plan ``command``; the plan becomes the one the page shows."""
        record = self.operator.propose(self.holder, command)
        with self._lock:
            self._current = record.plan.digest
        return self._plan_view(record)

    def edit(self, digest: str, text: str) -> dict[str, Any]:
        """A new version of the shown plan ``digest``, edited by ``text``."""
        self._require_current(digest)
        record = self.operator.edit(self.holder, digest, text)
        with self._lock:
            self._current = record.plan.digest
        return self._plan_view(record)

    def ground(self, digest: str) -> dict[str, Any]:
        """The shown plan grounded in the scene (loading the plan's task if another is laid
        out): objects, tool goals, the image with the detections drawn."""
        self._require_current(digest)
        self._lay_out(self.operator.plans.get(digest).plan)
        grounded = self.operator.preview(digest)
        with self._lock:
            self._grounded[digest] = grounded.digest
        image = None
        if grounded.image is not None:
            image = "data:image/png;base64," + base64.b64encode(grounded.image.png).decode()
        return {
            "digest": grounded.digest,
            "plan_digest": grounded.plan_digest,
            "text": grounded.to_text(),
            "objects": [o.model_dump(mode="json") for o in grounded.objects],
            "steps": [s.model_dump(mode="json") for s in grounded.steps],
            "tolerance": grounded.tolerance,
            "camera": None if grounded.image is None else grounded.image.camera,
            "image": image,
        }

    # ------------------------------------------------------- the operator's decisions
    def approve(self, digest: str, approver: str, grounded_digest: str | None) -> dict[str, Any]:
        """Approve exactly the shown plan ``digest`` (and the grounded view the page shows,
        ``grounded_digest``: the operator core refuses an approval that names no view when the
        plan was grounded, or names another than it holds) and start executing it; returns at
        once.

        One step for the page: the approval and the claim of its one execution are taken
        together, one request at a time, so a second approval of the plan (a double click, a
        second tab) is refused (:class:`~hammr.operator.PlanStateError`) and nothing else
        starts.
        """
        with self._deciding:
            self._require_current(digest)
            self.operator.plans.expect(digest, ("awaiting_approval",), "approve")
            self._refuse_while_running()
            with self._lock:
                shown = self._grounded.get(digest)
            if grounded_digest is not None and grounded_digest != shown:
                raise ConflictError(
                    "The grounded view on the page is not the latest one of this plan; look "
                    "again and approve what is shown. Nothing moved."
                )
            self._lay_out(self.operator.plans.get(digest).plan)
            self.operator.lease.claim(self.holder)  # before the approval: it is not left unused
            approved = self.operator.approve(digest, approver, grounded_digest=grounded_digest)
            claim = self.operator.claim_execution(self.holder, digest)
            with self._lock:
                self._episode = {
                    "status": "running",
                    "digest": digest,
                    "steps": len(approved.plan.steps),
                    "approver": approved.approver,
                    "started": time.time(),
                }
                self._thread = threading.Thread(
                    target=self._execute, args=(claim,), name="hammr-console-episode", daemon=True
                )
                self._thread.start()
        return self.episode()

    def reject(self, digest: str, reason: str, approver: str) -> dict[str, Any]:
        """Reject plan ``digest`` with ``reason``; nothing moves."""
        self.operator.plans.get(digest)
        self.operator.reject(digest, reason, approver)
        return self._plan_view(self.operator.plans.get(digest))

    def stop(self, who: str) -> dict[str, Any]:
        """Halt the arm at once (never refused)."""
        name = who.strip() or self.operator_name
        self.operator.stop(name)
        self._scene = None  # the simulator holds a stop until the scene is laid out again
        with self._lock:
            if self._episode["status"] == "running":
                self._episode = {**self._episode, "stopped_by": name}
        return self.episode()

    def close(self) -> None:
        """Stop the arm and end the core (which closes the backend on its own thread)."""
        self.operator.stop("console (closing)")
        self.wait(30.0)
        self.operator.close()

    # ------------------------------------------------------------------ execution
    def _execute(self, claim: ExecutionClaim) -> None:
        try:
            result = self.operator.execute_claimed(claim)
            outcome: dict[str, Any] = _result_view(result)
            if result.execution is not None and result.execution.halted_by is not None:
                self._scene = None  # halted (and stopped): the next plan lays the scene out anew
        except HammrError as exc:
            outcome = {"success": False, "executed": False, "error": str(exc), "actions": []}
        except Exception as exc:  # a backend fault: reported, never a traceback
            outcome = {
                "success": False,
                "executed": False,
                "error": f"{type(exc).__name__}: {exc}",
                "actions": [],
            }
        with contextlib.suppress(Exception):  # the frame after the episode is a courtesy
            self.operator.call(self.live.capture)
        with self._lock:
            outcome["stopped_by"] = self._episode.get("stopped_by")
            self._episode = {**self._episode, "status": "finished", "result": outcome}

    def wait(self, timeout: float) -> bool:
        """Wait for the running episode to end; ``True`` when none is running."""
        thread = self._thread
        if thread is not None:
            thread.join(timeout)
        return thread is None or not thread.is_alive()

    def episode(self) -> dict[str, Any]:
        """The episode's state: ``idle``, ``running`` (with the current step) or ``finished``."""
        with self._lock:
            view = dict(self._episode)
        if view["status"] == "running":
            view["done_steps"] = self.audit.last_action
            view["current_step"] = min(self.audit.last_action + 1, view["steps"])
        return view

    def _refuse_while_running(self) -> None:
        if self.episode()["status"] == "running":
            raise ConflictError("An episode is running; stop it or wait for its end.")

    # ---------------------------------------------------------------------- views
    def status(self) -> dict[str, Any]:
        """Who holds the robot, the task laid out, the shown plan, the episode."""
        return {
            "holder": self.operator.lease.holder,
            "task": self._task,
            "current": self._current,
            "operator": self.operator_name,
            "live": self.streams_live,
            "pace": self.live.pace,
            "episode": self.episode(),
            "audit": self.audit.describe(check=False),
        }

    def audit_trail(self) -> dict[str, Any]:
        """This session's audit records and whether the whole log verifies (with its key and
        against its anchor): its path, record count, head, whether it is keyed and anchored."""
        report = self.audit.verify()
        records = []
        with self.audit.path.open("rb") as f:
            for n, line in enumerate(f, start=1):
                if n < self.audit.first_seq:
                    continue
                rec = json.loads(line)
                records.append(
                    {
                        "seq": rec["seq"],
                        "time": rec["time"],
                        "event": rec["event"],
                        "summary": _summary(rec["event"], rec.get("data") or {}),
                    }
                )
        return {
            "path": str(self.audit.path),
            "verified": report.ok,
            "records": report.records,
            "problem": report.problem,
            "head": report.head,
            "keyed": self.audit.keyed,
            "anchored": report.anchor is not None,
            "anchor": report.anchor,
            "session": records,
        }

    def _lay_out(self, plan: Plan) -> None:
        """Load the scene the plan is about, unless it is the one laid out and no stop or halt
        came since (the simulator's first variation matching the plan's colour, count and
        destination)."""
        variation = self.operator.call(lambda: matching_variation(self.operator.backend, plan))
        if self._scene != (plan.task, variation):
            self.load(plan.task, variation=variation)

    def _require_current(self, digest: str) -> None:
        record = self.operator.plans.get(digest)  # InvalidInputError for an unknown digest
        with self._lock:
            current = self._current
        if record.plan.digest != current:
            shown = "none" if current is None else current[:12]
            raise ConflictError(
                f"Plan {record.plan.digest[:12]} is not the newest plan of this console "
                f"(that is {shown}); reload the page and decide on what it shows. Nothing moved."
            )

    def _plan_view(self, record: PlanRecord) -> dict[str, Any]:
        plan = record.plan
        return {
            **record.to_dict(),
            "command": plan.command,
            "text": plan.to_text(),
            "risk": plan.risk.value,
            "risk_reason": plan.risk_reason,
            "steps": [
                {
                    "index": s.index,
                    "primitive": s.primitive.value,
                    "target": s.target,
                    "justification": s.justification,
                    "parameters": list(s.parameters),
                }
                for s in plan.steps
            ],
            "parameters": [
                {
                    "name": p.name,
                    "value": p.value,
                    "unit": p.unit,
                    "range": p.describe_range(),
                    "description": p.description,
                }
                for p in plan.parameters.values()
            ],
            "history": [
                {"version": r.version, "request": r.request, "changes": list(r.changes)}
                for r in plan.history
            ],
        }


def _result_view(result: EpisodeResult) -> dict[str, Any]:
    execution = result.execution
    actions = [] if execution is None else [o.to_dict() for o in execution.outcomes]
    return {
        "success": result.success,
        "executed": result.executed,
        "solved": result.solved,
        "error": result.error,
        "digest": result.plan.digest,
        "approver": None if result.approved is None else result.approved.approver,
        "sim_time": round(result.sim_time, 3),
        "halted_by": None if execution is None else execution.halted_by,
        "actions": actions,
    }


def _summary(event: str, data: dict[str, Any]) -> str:
    """One line a person reads in the page's audit trail."""
    parts = []
    for key in ("who", "approver", "kind", "digest", "to_digest", "version", "reason", "text"):
        value = data.get(key)
        if value is None:
            continue
        text = str(value)
        if key.endswith("digest") and len(text) == 64:
            text = text[:12]
        parts.append(f"{key}={text}")
    if event == "action":
        parts.append(f"step {data.get('index')} {data.get('primitive')}: ")
        parts.append("ok" if data.get("success") else f"failed ({data.get('detail')})")
    if event.startswith("execution_") and data.get("cause"):
        parts.append(f"cause={data['cause']}")
    return " ".join(parts)
