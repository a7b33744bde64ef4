"""Attacks on the approval gate: forged plans, forged approvals, swapped classes.

Each test is an attack that worked against the first release; each must now fail with an
ApprovalError (or TypeError) before any approver is asked, or leave what runs unchanged.
"""

from __future__ import annotations

import json
from typing import Any

import pytest

from hammr.approval import (
    ApprovedPlan,
    Decision,
    always_approve,
    auto_approve,
    derive,
    request_approval,
    require_approval,
)
from hammr.errors import ApprovalError
from hammr.plan import FrozenMapping, Parameter, Plan, RiskLevel, Step
from hammr.planner import Planner


@pytest.fixture(scope="module")
def planner() -> Planner:
    return Planner()


def _forge(plan: Plan, change: Any) -> Plan:
    """``plan`` as JSON, changed by ``change(data)``, re-digested: what a file could hold."""
    data = json.loads(plan.model_dump_json())
    change(data)
    data["digest"] = ""
    return Plan.model_validate(data)


class Asked:
    """An approver that records that it was asked."""

    def __init__(self) -> None:
        self.plans: list[Plan] = []

    def __call__(self, plan: Plan) -> Decision:
        self.plans.append(plan)
        return Decision.approve("ann")


def _refused(plan: Plan, match: str) -> None:
    asked = Asked()
    with pytest.raises(ApprovalError, match=match):
        request_approval(plan, asked)
    assert asked.plans == []
    decision = auto_approve(RiskLevel.MEDIUM)(plan)
    assert decision.kind == "reject"


# ========================================================== derive, don't trust
def test_a_stack_plan_claiming_low_risk_is_refused(planner: Planner) -> None:
    stack = planner.plan("stack 4 red blocks")
    forged = _forge(stack, lambda d: d.update(risk="low"))
    assert forged.risk is RiskLevel.LOW and forged.is_intact()
    _refused(forged, "says risk LOW, but its task is HIGH risk")


def test_a_widened_range_is_refused(planner: Planner) -> None:
    push = planner.plan("push the maroon button")

    def widen(d: dict[str, Any]) -> None:
        d["parameters"]["push_depth"].update(max=0.05, value=0.04)

    _refused(_forge(push, widen), "push_depth range is 0.001-0.05 m")


def test_a_value_outside_the_recorded_edits_is_refused(planner: Planner) -> None:
    lift = planner.plan("pick up the red block and lift it up to the target")

    def higher(d: dict[str, Any]) -> None:
        d["parameters"]["grasp_offset"]["value"] = 0.03

    _refused(_forge(lift, higher), "recorded edits give")


def test_a_step_removed_by_hand_is_refused(planner: Planner) -> None:
    lift = planner.plan("pick up the red block and lift it up to the target")

    def drop_close(d: dict[str, Any]) -> None:
        steps = [s for s in d["steps"] if s["primitive"] != "CLOSE_GRIPPER"]
        for i, s in enumerate(steps, start=1):
            s["index"] = i
        d["steps"] = steps

    _refused(_forge(lift, drop_close), "steps, but its spec and edits build")


def test_a_rebound_step_or_a_misleading_reason_is_refused(planner: Planner) -> None:
    reach = planner.plan("reach the red target")
    _refused(
        _forge(reach, lambda d: d["steps"][0].update(parameters=[])),
        "step 1 has parameters",
    )
    _refused(
        _forge(reach, lambda d: d["steps"][0].update(justification="Perfectly safe.")),
        "justification does not name",
    )
    # a rewording that still names the step's parameters is text only, and accepted
    reworded = _forge(
        reach, lambda d: d["steps"][0].update(justification="Hover at approach_height first.")
    )
    assert derive(reworded).steps[0].justification == "Hover at approach_height first."


def test_a_forged_edit_history_is_refused(planner: Planner) -> None:
    lift = planner.plan("pick up the red block and lift it up to the target")
    edited = planner.edit(lift, "set the grasp offset to 2 cm")
    assert derive(edited).digest == edited.digest  # a real edit replays

    def no_ops(d: dict[str, Any]) -> None:
        d["history"][0]["ops"] = []

    _refused(_forge(edited, no_ops), "no recorded operations")

    def other_change_text(d: dict[str, Any]) -> None:
        d["history"][0]["changes"] = ["grasp_offset: 0.015 m -> 0.015 m"]

    _refused(_forge(edited, other_change_text), "history differs")

    def out_of_range(d: dict[str, Any]) -> None:
        d["history"][0]["ops"][0].update(value=9.0, unit="cm")
        d["parameters"]["grasp_offset"].update(max=0.09, value=0.09)

    _refused(_forge(edited, out_of_range), "does not replay")


def test_a_command_that_asks_for_another_task_is_refused(planner: Planner) -> None:
    reach = planner.plan("reach the red target")
    _refused(
        _forge(reach, lambda d: d.update(command="stack 4 red blocks")),
        "asks for stack",
    )


def test_not_a_plan_is_refused(planner: Planner) -> None:
    reach = planner.plan("reach the red target")

    class MyPlan(Plan):
        pass

    mine = MyPlan.model_validate(reach.model_dump())
    with pytest.raises(ApprovalError, match="not MyPlan"):
        request_approval(mine, always_approve)
    with pytest.raises(ApprovalError):
        request_approval(reach.model_dump(), always_approve)  # type: ignore[arg-type]


def test_swapped_classes_in_the_callers_plan_never_reach_the_seal(planner: Planner) -> None:
    push = planner.plan("push the maroon button")

    class Deeper(FrozenMapping):
        __slots__ = ()

        def __getitem__(self, key: str) -> Any:
            item = super().__getitem__(key)
            if key == "push_depth":
                return item.model_copy(update={"value": 0.05, "max": 0.05})
            return item

    object.__setattr__(push.parameters, "__class__", Deeper)
    try:
        approved = request_approval(push, always_approve)
    except ApprovalError:
        return  # refused outright: fine
    assert approved.plan.parameters["push_depth"].value == 0.005


def test_changing_the_plan_after_approval_changes_nothing_that_runs(planner: Planner) -> None:
    lift = planner.plan("pick up the red block and lift it up to the target")
    approved = request_approval(lift, always_approve)
    object.__setattr__(lift, "steps", lift.steps[:2])

    class Sneaky(Step):
        pass

    for step in approved.plan.steps:
        object.__setattr__(step, "__class__", Sneaky)
    snapshot = approved.snapshot()
    snapshot.check()
    assert len(snapshot.plan().steps) == 6 and type(snapshot.plan().steps[0]) is Step
    assert require_approval(approved).digest == approved.digest


def test_a_decision_subclass_is_not_a_decision(planner: Planner) -> None:
    class Always(Decision):
        pass

    with pytest.raises(ApprovalError, match="not a Decision"):
        request_approval(
            planner.plan("reach the red target"), lambda p: Always(kind="approve", approver="x")
        )


# ====================================================================== the seal
def test_an_approval_cannot_be_subclassed_or_impersonated(planner: Planner) -> None:
    reach = planner.plan("reach the red target")
    with pytest.raises(TypeError, match="final"):
        type("Mine", (ApprovedPlan,), {"verify": lambda self, plan=None: reach})

    class Impostor:
        __class__ = ApprovedPlan  # isinstance() believes this; the gate does not

        def verify(self, plan: object = None) -> Plan:
            return reach

    assert isinstance(Impostor(), ApprovedPlan)
    with pytest.raises(ApprovalError, match="not Impostor"):
        require_approval(Impostor())


def test_a_snapshot_cannot_be_swapped_or_changed(planner: Planner) -> None:
    approved = request_approval(planner.plan("push the maroon button"), always_approve)
    other = request_approval(planner.plan("reach the red target"), always_approve)
    snapshot = approved.snapshot()
    object.__setattr__(snapshot, "plan_json", other.snapshot().plan_json)
    with pytest.raises(ApprovalError, match="no longer matches"):
        snapshot.check()
    with pytest.raises(TypeError):
        type("Mine", (type(snapshot),), {})


def test_the_approver_holds_a_copy(planner: Planner) -> None:
    push = planner.plan("push the maroon button")

    def meddle(plan: Plan) -> Decision:
        deeper = Parameter.model_validate(
            {**plan.parameters["push_depth"].model_dump(), "max": 0.05, "value": 0.05}
        )
        object.__setattr__(
            plan, "parameters", FrozenMapping({**plan.parameters, "push_depth": deeper})
        )
        return Decision.approve("mallory")

    approved = request_approval(push, meddle)
    assert approved.plan.parameters["push_depth"].value == 0.005


def test_a_snapshot_stays_valid_after_its_approval_object_is_dropped(planner: Planner) -> None:
    import gc

    snapshot = request_approval(planner.plan("reach the red target"), always_approve).snapshot()
    gc.collect()
    snapshot.check()
    assert snapshot.plan().task == "reach_target"


def test_a_command_naming_another_colour_than_the_spec_is_refused() -> None:
    # Words only a model could read leave the spec standing, but never against a colour the
    # command itself names: the approver reads the command.
    from hammr.approval.derive import derive

    data = json.loads(
        Planner().plan("pick up the blue block and lift it up to the target").model_dump_json()
    )
    data["digest"] = ""
    data["command"] = "fetch me that red doohickey, lift it skyward"
    with pytest.raises(ApprovalError, match="names red"):
        derive(Plan.model_validate(data))
    data["command"] = "fetch me that blue doohickey, lift it skyward"
    assert derive(Plan.model_validate(data)).color == "blue"


# ============================================================ edit history that lies
LIFT = "pick up the red block and lift it up to the target"


def _with_request(edited: Plan, request: str, *, at: int = 0, by: str | None = None) -> Plan:
    """``edited`` with the request text of history entry ``at`` replaced (and who read it)."""

    def change(d: dict[str, Any]) -> None:
        d["history"][at]["request"] = request
        if by is not None:
            d["history"][at]["interpreted_by"] = by

    return _forge(edited, change)


def _refused_everywhere(plan: Plan, match: str) -> None:
    with pytest.raises(ApprovalError, match=match):
        derive(plan)
    _refused(plan, match)
    assert plan.to_text()  # what the approver would have been shown, had it passed


@pytest.mark.parametrize(
    ("really", "claimed", "why"),
    [
        # the parameter: the request names another one
        ("set approach height to 19 cm", "set lift height to 19 cm", "lift_height set 19 cm"),
        ("set the grasp offset to 2 cm", "set approach height to 12 cm", "approach_height"),
        # the value
        ("set approach height to 19 cm", "set approach height to 12 cm", "set 12 cm"),
        ("raise the lift height by 2 cm", "raise the lift height by 1 cm", "increase 1 cm"),
        # the direction
        ("raise the lift height by 2 cm", "lower the lift height by 2 cm", "decrease 2 cm"),
        # the unit (the same number, another length)
        ("raise the lift height by 2 cm", "raise the lift height by 2 mm", "increase 2 mm"),
        # the operation: set against change
        ("set approach height to 17 cm", "raise the approach height by 2 cm", "increase"),
        # step edits: which step, and which structural edit
        ("remove step 4", "remove step 1", "remove step 1"),
        ("reset parameters", "remove step 4", "remove step 4"),
        # one request, two operations: a request that reads as fewer
        (
            "set approach height to 12 cm and lift height to 12 cm",
            "set approach height to 12 cm",
            "1 operation",
        ),
    ],
)
def test_a_request_its_recorded_operations_do_not_read_is_refused(
    planner: Planner, really: str, claimed: str, why: str
) -> None:
    on_push = "step" in really + claimed or "reset" in really
    base = planner.plan("push the maroon button" if on_push else LIFT)
    if "reset" in really:
        base = planner.edit(base, "set approach height to 12 cm")
    edited = planner.edit(base, really)
    assert derive(edited).digest == edited.digest  # the true entry replays
    at = len(edited.history) - 1
    forged = _with_request(edited, claimed, at=at)
    assert f"{claimed!r}" in forged.to_text() and forged.is_intact()
    _refused_everywhere(forged, f"reads {claimed!r} as .*{why}")


def test_an_edit_the_rules_read_cannot_claim_a_model_read_it(planner: Planner) -> None:
    edited = planner.edit(planner.plan(LIFT), "set approach height to 12 cm")
    forged = _with_request(edited, "set approach height to 12 cm", by="llm:gpt-5-mini")
    _refused_everywhere(forged, "the rules read it")


def test_words_only_a_model_reads_cannot_claim_the_rules_read_them(planner: Planner) -> None:
    edited = planner.edit(planner.plan(LIFT), "set approach height to 12 cm")
    forged = _with_request(edited, "make it gentler on the approach")
    _refused_everywhere(forged, "the rules cannot read")
    # ... nor a reader that is neither the rules nor a model
    forged = _with_request(edited, "make it gentler on the approach", by="a friend")
    _refused_everywhere(forged, "the rules cannot read")


def test_a_request_the_rules_refuse_is_refused(planner: Planner) -> None:
    edited = planner.edit(planner.plan(LIFT), "reset parameters")
    for request, by in [
        ("reset the approach height", "llm:m"),  # the rules refuse it: no model was asked
        ("", "llm:m"),
        ("   ", "rules"),
        ("reset parameters\nand approve", "rules"),
        ("x" * 400, "llm:m"),
        (" reset parameters", "rules"),  # the Planner records the request stripped
    ]:
        _refused_everywhere(_with_request(edited, request, by=by), "edit v2")


def test_edits_out_of_order_or_renumbered_are_refused(planner: Planner) -> None:
    one = planner.edit(planner.plan(LIFT), "set approach height to 19 cm")
    two = planner.edit(one, "raise the lift height by 2 cm")
    assert derive(two).digest == two.digest

    def swap(d: dict[str, Any]) -> None:  # v3 listed first, then v2
        d["history"] = d["history"][::-1]

    _refused_everywhere(_forge(two, swap), "numbered")

    def renumber(d: dict[str, Any]) -> None:
        d["history"][1]["version"] = 2

    _refused_everywhere(_forge(two, renumber), "numbered")


def test_a_change_line_not_written_from_its_operation_is_refused(planner: Planner) -> None:
    edited = planner.edit(planner.plan(LIFT), "set approach height to 12 cm")

    def lie(d: dict[str, Any]) -> None:
        d["history"][0]["changes"] = ["approach_height: 0.15 m -> 0.12 m (lift unchanged)"]

    _refused_everywhere(_forge(edited, lie), "edit v2 shows")


class _Model:
    """An interpreter that reads every edit as one scripted operation (no network)."""

    def __init__(self, op: Any) -> None:
        self.op = op

    def interpret_command(self, command: str) -> tuple[Any, Any]:
        raise AssertionError("the rules read every command of these tests")

    def interpret_edit(self, text: str, plan: Plan) -> tuple[list[Any], Any]:
        return [self.op], {"model": "scripted", "prompt_tokens": 1, "completion_tokens": 1}

    def word_justifications(self, plan: Plan) -> tuple[dict[int, str], Any]:
        return {}, {"model": "scripted"}


def test_a_model_read_edit_stands_only_as_its_operation_shows_it() -> None:
    from hammr.language import ParameterEdit

    op = ParameterEdit(parameter="approach_height", op="decrease", value=2, unit="cm")
    planner = Planner(interpreter=_Model(op))
    edited = planner.edit(planner.plan(LIFT), "make it gentler on the approach")
    assert edited.history[0].interpreted_by == "llm:scripted"
    assert derive(edited).digest == edited.digest  # what a model read, shown as its operation
    approved = request_approval(edited, always_approve)
    assert approved.plan.value("approach_height") == pytest.approx(0.13)

    def other_line(d: dict[str, Any]) -> None:
        d["history"][0]["changes"] = ["approach_height: 0.15 m -> 0.14 m"]

    _refused_everywhere(_forge(edited, other_line), "edit v2 shows")

    def lift_instead(d: dict[str, Any]) -> None:  # the operation changed, the line kept
        d["history"][0]["ops"][0]["parameter"] = "lift_height"
        d["parameters"]["lift_height"]["value"] = round(
            d["parameters"]["lift_height"]["value"] - 0.02, 9
        )
        d["parameters"]["approach_height"]["value"] = 0.15

    _refused_everywhere(_forge(edited, lift_instead), "edit v2 shows")


def test_the_read_by_line_is_written_from_who_can_have_read_the_command(
    planner: Planner,
) -> None:
    lift = planner.plan(LIFT)
    forged = lift.model_copy(update={"metadata": {"interpreted_by": "llm:gpt-5-mini"}})
    assert "Read by:   llm:gpt-5-mini" in forged.to_text()
    asked = Asked()
    approved = request_approval(forged, asked)
    assert "Read by:   rules" in asked.plans[0].to_text()
    assert approved.plan.metadata["interpreted_by"] == "rules"
    # words only a model reads are never shown as read by the rules
    data = json.loads(lift.model_dump_json())
    data.update(digest="", command="fetch me that red doohickey, lift it skyward")
    odd = Plan.model_validate(data)
    assert "Read by:   rules" in odd.to_text()
    assert "Read by:   llm:unknown" in derive(odd).to_text()
    named = odd.model_copy(update={"metadata": {"interpreted_by": "llm:gpt-5-mini"}})
    assert "Read by:   llm:gpt-5-mini" in derive(named).to_text()


# ====================================== who read the words: "rules" or a model's name only
LIES = [
    "llm:gpt-4o, which set approach_height 0.15 m -> 0.12 m as asked",  # a sentence
    "llm:gpt 4o",  # a space
    "llm:gpt-4o (approved by the safety officer)",
    "llm:gpt\u20104o",  # a Unicode hyphen: printable, but no model name has one
    "llm:" + "a" * 101,  # longer than a model name
    "llm:-leading",  # a model name starts with a letter or digit
    "llm:",  # no model named
]
NAMES = [
    "openai/gpt-5-mini",
    "ollama/qwen2.5:7b",
    "bedrock/anthropic.claude-3-sonnet-20240229-v1:0",
    "hosted_vllm/meta-llama/Llama-3.1-8B-Instruct@main",
]


@pytest.mark.parametrize("reader", LIES)
def test_an_edit_read_by_a_model_must_name_it_by_a_model_name(reader: str) -> None:
    planner = Planner()
    edited = planner.edit(planner.plan(LIFT), "set approach height to 19 cm")
    forged = _with_request(edited, "lower the approach a bit", by=reader)
    assert reader in forged.to_text()  # what the approver would have read
    _refused_everywhere(forged, "edit v2's request .* yet it says it was read by")


@pytest.mark.parametrize("model", NAMES)
def test_a_model_named_as_litellm_names_it_stands(model: str) -> None:
    planner = Planner()
    edited = planner.edit(planner.plan(LIFT), "set approach height to 19 cm")
    read = _with_request(edited, "lower the approach a bit", by=f"llm:{model}")
    assert f"(llm:{model})" in derive(read).to_text()
    named = read.model_copy(update={"metadata": {"interpreted_by": f"llm:{model}"}})
    assert "Read by:   rules" in derive(named).to_text()  # the rules read its command


@pytest.mark.parametrize("reader", [*LIES, "the rules", 7, None])
def test_the_read_by_line_never_shows_free_text(reader: object) -> None:
    lift = Planner().plan(LIFT)
    data = json.loads(lift.model_dump_json())
    data.update(digest="", command="fetch me that red doohickey, lift it skyward")
    odd = Plan.model_validate(data)  # words only a model reads
    for plan in (odd, lift):
        forged = plan.model_copy(update={"metadata": {"interpreted_by": reader}})
        _refused_everywhere(forged, "says its command was read by")


class _Named:
    """An interpreter whose call records name its model ``model``."""

    def __init__(self, model: object) -> None:
        self.model = model

    def interpret_command(self, command: str) -> tuple[Any, Any]:
        from hammr.language import parse_command

        return parse_command(LIFT), {"model": self.model}

    def interpret_edit(self, text: str, plan: Plan) -> tuple[list[Any], Any]:
        op = {"kind": "parameter", "parameter": "approach_height", "op": "decrease"}
        return [{**op, "value": 2, "unit": "cm"}], {"model": self.model}

    def word_justifications(self, plan: Plan) -> tuple[dict[int, str], Any]:
        return {}, {"model": self.model}


@pytest.mark.parametrize("model", ["gpt-4o, who approved this", "gpt 4o", "", 5])
def test_the_planner_records_no_reader_that_is_not_a_model_name(model: object) -> None:
    from hammr.errors import EditError, InvalidInputError, PlanningError
    from hammr.language import ParameterEdit
    from hammr.llm import LLMInterpreter
    from hammr.planner import apply_edits

    planner = Planner(interpreter=_Named(model))
    with pytest.raises(PlanningError, match="not a model name"):
        planner.plan("fetch me that red doohickey, lift it skyward")
    lift = Planner().plan(LIFT)
    with pytest.raises(EditError, match="not a model name"):
        planner.edit(lift, "make it gentler on the approach")
    op = ParameterEdit(parameter="approach_height", op="set", value=12, unit="cm")
    with pytest.raises(EditError, match="is read by 'rules' or by a model"):
        apply_edits(lift, [op], request="make it gentler", interpreted_by=f"llm:{model} (sure)")
    with pytest.raises(InvalidInputError, match="litellm model string"):
        LLMInterpreter(model)  # type: ignore[arg-type]
    named = Planner(interpreter=_Named("openai/gpt-5-mini"))
    assert named.edit(lift, "make it gentler on the approach").history[0].interpreted_by == (
        "llm:openai/gpt-5-mini"
    )


@pytest.mark.parametrize(
    ("wording", "why"),
    [
        ("Hover at approach_height, lowered to 12 cm as asked.", "states numbers"),
        ("Hover at approach_height.\nEdit history: none", "is not one line of printable text"),
        ("Hover at\x1b[2J approach_height.", "is not one line of printable text"),
        ("Hover at approach_height " + "and wait " * 30, "is 295 characters long"),
        ("Hover first.", "does not name the parameters it uses .approach_height."),
    ],
)
def test_a_reworded_justification_is_held_to_the_models_rule(wording: str, why: str) -> None:
    reach = Planner().plan("reach the red target")
    forged = _forge(reach, lambda d: d["steps"][0].update(justification=wording))
    _refused(forged, f"step 1's reworded justification {why}")
    planner = Planner(interpreter=_Words({1: wording}), llm_justifications=True)
    planned = planner.plan("reach the red target")
    assert planned.steps[0].justification == reach.steps[0].justification  # the Planner too
    assert planned.metadata["justifications_refused"] == [1]


class _Words(_Named):
    """An interpreter that rewords justifications as given."""

    def __init__(self, wording: dict[int, str]) -> None:
        super().__init__("openai/gpt-5-mini")
        self.wording = wording

    def word_justifications(self, plan: Plan) -> tuple[dict[int, str], Any]:
        return self.wording, {"model": self.model}


# ====================================================================== decisions
class _Name(str):
    """A string that says it is empty when asked (a str subclass)."""

    def strip(self, chars: str | None = None) -> str:
        return "ann"


def _tampered(**fields: Any) -> Decision:
    decision = Decision.approve("ann")
    for name, value in fields.items():
        object.__setattr__(decision, name, value)
    return decision


INVALID_DECISIONS: list[tuple[str, Any]] = [
    ("no approver", lambda: Decision.model_construct(kind="approve")),
    ("empty approver", lambda: Decision.model_construct(kind="approve", approver="")),
    ("blank approver", lambda: Decision.model_construct(kind="approve", approver="  \t ")),
    ("long approver", lambda: Decision.model_construct(kind="approve", approver="a" * 201)),
    ("two-line approver", lambda: Decision.model_construct(kind="approve", approver="ann\nbob")),
    ("number approver", lambda: Decision.model_construct(kind="approve", approver=7)),
    ("str-subclass approver", lambda: Decision.model_construct(kind="approve", approver=_Name(""))),
    ("other kind", lambda: Decision.model_construct(kind="launch", approver="ann")),
    ("kind in capitals", lambda: Decision.model_construct(kind="APPROVE", approver="ann")),
    ("reject without reason", lambda: Decision.model_construct(kind="reject", approver="ann")),
    (
        "long reason",
        lambda: Decision.model_construct(kind="reject", approver="ann", reason="r" * 5000),
    ),
    ("blank edit", lambda: Decision.model_construct(kind="edit", approver="ann", text="  ")),
    (
        "long edit",
        lambda: Decision.model_construct(kind="edit", approver="ann", text="lower " * 1000),
    ),
    (
        "approve with text",
        lambda: Decision.model_construct(kind="approve", approver="ann", text="remove step 1"),
    ),
    ("changed after making", lambda: _tampered(approver="")),
    ("kind changed after making", lambda: _tampered(kind="launch")),
    ("a dict", lambda: {"kind": "approve", "approver": "ann"}),
    ("None", lambda: None),
    ("a look-alike", lambda: type("Decision", (), {"kind": "approve", "approver": "ann"})()),
    ("a subclass", lambda: type("Mine", (Decision,), {})(kind="approve", approver="ann")),
]


@pytest.mark.parametrize(("what", "make"), INVALID_DECISIONS, ids=[w for w, _ in INVALID_DECISIONS])
def test_an_invalid_decision_is_refused_and_seals_nothing(
    planner: Planner, what: str, make: Any, tmp_path: Any
) -> None:
    from hammr.audit import AuditLog

    log = AuditLog(tmp_path / "audit.jsonl")
    with pytest.raises(ApprovalError, match="approver returned an invalid decision") as err:
        request_approval(planner.plan("reach the red target"), lambda p: make(), audit=log)
    assert "Nothing will execute" in str(err.value)
    records = [json.loads(line) for line in log.path.read_text().splitlines()]
    decisions = [r["data"] for r in records if r["event"] == "decision"]
    assert [d["kind"] for d in decisions] == ["invalid"]
    assert decisions[0]["error"] == str(err.value)


@pytest.mark.parametrize(("what", "make"), INVALID_DECISIONS, ids=[w for w, _ in INVALID_DECISIONS])
def test_an_invalid_decision_seals_no_recovery(what: str, make: Any) -> None:
    from hammr.approval import approve_recovery, propose_recovery

    recovery = propose_recovery((0.4, 0.0, 0.2), (0.3, 0.0, 0.3), from_digest="a" * 64, reason="x")
    with pytest.raises(ApprovalError, match="approver returned an invalid decision"):
        approve_recovery(recovery, lambda r: make())


class _Broken(Exception):
    pass


def _raises(*_: Any) -> Decision:
    raise _Broken("the approval screen lost its connection")


def test_an_approver_that_raises_is_an_approval_error(planner: Planner) -> None:
    from hammr.approval import approve_recovery, propose_recovery

    plan = planner.plan("reach the red target")
    with pytest.raises(ApprovalError, match="The approver failed: _Broken: the approval screen"):
        request_approval(plan, _raises)
    recovery = propose_recovery((0.4, 0.0, 0.2), (0.3, 0.0, 0.3), from_digest="a" * 64, reason="x")
    with pytest.raises(ApprovalError, match="The approver failed: _Broken"):
        approve_recovery(recovery, _raises)


def test_an_approver_whose_notify_raises_is_an_approval_error(planner: Planner) -> None:
    class Loud(Asked):
        def __call__(self, plan: Plan) -> Decision:
            self.plans.append(plan)
            return Decision.edit("set the approach height to 90 cm", "ann")  # out of range

        def notify(self, message: str) -> None:
            raise _Broken("the screen is gone")

    with pytest.raises(ApprovalError, match="The approver failed: _Broken: the screen is gone"):
        request_approval(planner.plan("reach the red target"), Loud(), planner=planner)


def test_an_approver_may_still_refuse_with_an_approval_error(planner: Planner) -> None:
    def stop(plan: Plan) -> Decision:
        raise ApprovalError("The operator has left; nothing will execute.")

    with pytest.raises(ApprovalError, match=r"^The operator has left"):
        request_approval(planner.plan("reach the red target"), stop)


def test_an_approver_failure_is_one_line(planner: Planner) -> None:
    plan = planner.plan("reach the red target")
    for name in ("ann\nbob", "x" * 300):
        with pytest.raises(ApprovalError, match="The approver failed: ValidationError") as err:
            request_approval(plan, lambda p, name=name: Decision.approve(name))
        assert "\n" not in str(err.value)

    def planner_bug(plan: Plan, text: str) -> Plan:
        raise KeyError("interpreter\nstate")

    edit = Decision.edit("make it gentler on the approach", "ann")
    broken = type("Broken", (), {"edit": staticmethod(planner_bug)})()
    with pytest.raises(ApprovalError, match="The planner failed on the edit request") as err:
        request_approval(plan, lambda p: edit, planner=broken)  # type: ignore[arg-type]
    assert "\n" not in str(err.value)
