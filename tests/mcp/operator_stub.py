"""An operator's approval callback for the tests (``--approver operator_stub:approver``)."""

from hammr.approval import Decision


def approver():
    """Approves every plan as "test operator" (the operator's side: the server's own program)."""
    return lambda plan: Decision.approve("test operator")
