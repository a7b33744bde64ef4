"""An operator's approval callback for the tests (``--approver operator_stub:approver``)."""

from hammr.approval import Decision


def approver():
    """Approves every plan as "test operator" (the operator's side: the server's own program)."""
    return lambda plan: Decision.approve("test operator")


def robot():
    """A robot with no simulator behind it, for transport tests (``--backend``)."""
    import numpy as np

    from hammr.backend import PROTOCOL_VERSION, Capabilities, GripperGeometry, RobotState
    from hammr.errors import BackendError

    class StillRobot:
        protocol_version = PROTOCOL_VERSION
        gripper = GripperGeometry(0.08, 0.02, 0.01, 0.009, 0.1, 0.03, 0.06)
        capabilities = Capabilities()

        def cameras(self):
            return ("front",)

        def get_state(self):
            return RobotState(np.zeros(3), np.eye(3), 0.0, np.zeros(7), 0.08, False)

        def stop(self):
            pass

        # A still robot: it says what it is, and refuses anything that would move or look.
        def _refuse(self, *args, **kwargs):
            raise BackendError("This test robot stands still.")

        load_task = get_camera_observation = move_to_position = control_gripper = _refuse
        task_variations = reachable = _refuse

    return StillRobot()
