"""Plan a command, read it, edit it in words, approve it, and run it on the simulated arm.

    python examples/quickstart.py

Runs headless on a CPU (MuJoCo renders through EGL); takes a few seconds.
"""

from hammr import Decision, Planner, RiskLevel
from hammr.pipeline import run
from hammr.sim import MujocoBackend

planner = Planner()

# 1. Words -> an explainable plan: steps with reasons, a risk level, adjustable parameters.
plan = planner.plan("grab the crimson cube and raise it to the target")
print(plan)  # ends with "AWAITING APPROVAL": nothing has moved

# 2. Adjust it in plain words; every edit is validated and recorded, and changes the digest.
plan = planner.edit(plan, "increase grasp offset to 2 cm and lower the approach height by 3 cm")
print(plan.history[-1].changes)


# 3. A person approves exactly this plan. Here the "person" is a function that checks the risk;
#    hammr.ConsoleApprover asks at the terminal instead.
def reviewer(p):
    if p.risk > RiskLevel.MEDIUM:
        return Decision.reject("too risky for a demo", approver="reviewer")
    return Decision.approve(approver="reviewer")


# 4. Sensing -> Perception -> Motion on the simulated Panda, all through the RobotBackend
#    protocol; the audit log records the plan, the decision and every action.
result = run(plan, approve=reviewer, backend=MujocoBackend(), seed=3, audit="quickstart.jsonl")
for outcome in result.execution.outcomes if result.execution else ():
    print(f"{outcome.index:>2}. {outcome.primitive.value:<16} {outcome.detail}")
print(result.summary())
