"""A plan's edit history re-read: every request must say what its recorded operations do.

An approver reads a plan's history as its request lines ("v2 <- 'set approach height to
12 cm' (rules)") and change lines ("approach_height: 0.15 m -> 0.12 m"). Both come from
outside when a plan is read from JSON, so neither is believed:

- the change lines are written anew from the recorded operations when
  :func:`hammr.approval.derive.derive` replays them (:func:`check_changes` compares);
- each request the edit rules can read (:func:`hammr.language.parse_edits`, on the plan as
  it stood before the edit: the plan the Planner was given) must read as exactly the
  operations recorded, and say it was read by ``"rules"`` (:func:`check_request`);
- a request the rules cannot read at all is one only a language model interpreted (the
  Planner asks a model about nothing else); it must say so (``"llm:<model>"``), and what
  stands for it is its recorded operations, shown as the change lines they write;
- a request the rules refuse is one no Planner records: refused;
- a model is named by a model name, one token (:mod:`hammr.language.readers`); anything
  else, free text above all, is refused, so that no sentence of a plan's own reaches the
  approver as a model's name.

Entries are numbered 2, 3, ... in order (the version each edit made).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Any

from pydantic import ValidationError

from hammr.errors import ApprovalError, EditError
from hammr.language import EditNotUnderstood, parse_edits
from hammr.language.readers import MAX_MODEL_NAME
from hammr.language.readers import names_a_model as names_a_model
from hammr.language.vocabulary import check_text
from hammr.plan import Plan, RecordedOp, Revision

__all__ = [
    "check_changes",
    "check_number",
    "check_request",
    "describe_ops",
    "names_a_model",
]

Refusal = Callable[[str], ApprovalError]
"""Makes the ApprovalError to raise from a sentence saying why (derive's wording)."""


def check_number(before: Plan, revision: Revision, refuse: Refusal) -> None:
    """Refuse ``revision`` unless it is numbered as the edit of ``before`` it follows.

    Raises:
        ApprovalError: its version is not ``before.version + 1``.
    """
    if revision.version != before.version + 1:
        raise refuse(
            f"its edit history is not numbered 2, 3, ... in order: the entry after "
            f"v{before.version} says v{revision.version}"
        )


def check_request(before: Plan, revision: Revision, refuse: Refusal) -> None:
    """Refuse ``revision`` unless its request reads as its recorded operations.

    Args:
        before: the plan as it stood before this edit (rebuilt by hammr, not given).
        revision: the history entry that made version ``before.version + 1``.
        refuse: makes the ApprovalError to raise from a sentence saying why.

    Raises:
        ApprovalError: its request is not text the
            Planner records; the rules refuse it; the rules read it as other operations
            than those recorded, or it claims a model read it; or the rules cannot read it
            and it does not say a language model did.
    """
    version = before.version + 1
    where = f"edit v{version}"
    try:
        request = check_text(revision.request, "edit request", EditError)
    except EditError as exc:
        raise refuse(
            f"{where}'s request {revision.request!r} is not one the Planner takes ({exc})"
        ) from None
    if request != revision.request:
        raise refuse(
            f"{where}'s request {revision.request!r} is not recorded as the Planner records "
            "a request (without surrounding spaces)"
        )
    reader = revision.interpreted_by
    try:
        read = parse_edits(request, before.parameters)
    except EditNotUnderstood:
        if not names_a_model(reader):
            raise refuse(
                f"{where}'s request {request!r} is one the rules cannot read, yet it says it "
                f"was read by {reader!r}; only a language model ('llm:<model>', the model "
                f"named by a token of letters, digits and . _ - / : @, at most "
                f"{MAX_MODEL_NAME} characters) reads such words"
            ) from None
        return  # a model's reading: what stands is its operations, shown as they write them
    except (EditError, ValidationError) as exc:
        why = str(exc.errors()[0]["msg"]) if isinstance(exc, ValidationError) else str(exc)
        raise refuse(f"{where}'s request {request!r} is one the rules refuse ({why})") from None
    if reader != "rules":
        raise refuse(
            f"{where} says {reader!r} read {request!r}, but the rules read it (a model is "
            "asked only about words the rules cannot read)"
        )
    expected = [RecordedOp.model_validate(op.model_dump()).model_dump() for op in read]
    recorded = [op.model_dump() for op in revision.ops]
    if recorded != expected:
        raise refuse(
            f"{where} reads {request!r} as {describe_ops(expected)}, but records "
            f"{describe_ops(recorded)}"
        )


def check_changes(given: Revision, replayed: Revision, refuse: Refusal) -> None:
    """Refuse ``given`` unless its change lines are those its operations write.

    Raises:
        ApprovalError: a change line differs from what replaying the operations wrote.
    """
    if given.changes != replayed.changes:
        shown, made = "; ".join(given.changes), "; ".join(replayed.changes)
        raise refuse(
            f"its history differs from what its edits make: edit v{given.version} shows "
            f"{shown!r}, but its recorded operations make {made!r}"
        )


def describe_ops(ops: Sequence[dict[str, Any]]) -> str:
    """``"2 operations (approach_height set 12 cm; remove step 4)"``."""
    parts = []
    for op in ops:
        if op["kind"] == "parameter":
            parts.append(f"{op['parameter']} {op['op']} {_number(op['value'])} {op['unit']}")
        elif op["op"] == "remove":
            parts.append(f"remove step {op['step']}")
        else:
            parts.append(
                "reset parameters" + ("" if op["step"] is None else f" of step {op['step']}")
            )
    noun = "operation" if len(parts) == 1 else "operations"
    return f"{len(parts)} {noun} ({'; '.join(parts) or 'none'})"


def _number(value: object) -> str:
    return f"{value:g}" if isinstance(value, float | int) else repr(value)
