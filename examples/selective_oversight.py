"""Selective oversight: routine LOW-risk plans run on their own, anything riskier asks a person.

    python examples/selective_oversight.py

The "person" here answers from a script so the example runs unattended; use
hammr.ConsoleApprover() to be asked at the terminal.
"""

from hammr import Decision, auto_approve
from hammr.errors import ApprovalError
from hammr.pipeline import run
from hammr.sim import MujocoBackend


def person(plan):
    print(f"-> asked a person about a {plan.risk.name} plan: {plan.command!r}")
    if plan.category.value == "stack":
        return Decision.reject("no stacking during the shift change", approver="supervisor")
    return Decision.approve(approver="supervisor")


approver = auto_approve(person=person)  # LOW risk (reach, push) needs nobody
backend = MujocoBackend()
for command in [
    "reach the blue target",
    "push the button",
    "pick up the red block and lift it",
    "stack 2 green blocks",
]:
    try:
        result = run(command, approve=approver, backend=backend, seed=1)
        print(
            f"{command!r}: approved by {result.approved.approver}, "
            f"{'success' if result.success else 'failed: ' + str(result.error)}"
        )
    except ApprovalError as exc:
        print(f"{command!r}: not executed ({exc})")
