"""The commanded tool position (base frame, m) and speed (m/s) of each motion step."""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from hammr.agents.motion.approaches import _Approaches, back_along
from hammr.agents.motion.state import _Run, _xy
from hammr.errors import InvalidInputError, MotionError
from hammr.plan import Category, Primitive, Step


class _Goals(_Approaches):
    """Goal computation for motion steps (the geometry is in :mod:`hammr.plan`)."""

    def _rise(self, run: _Run, step: Step, height: float) -> NDArray[np.float64]:
        """How a LIFT or RETRACT moves the tool to rise ``height`` m (base frame, m): back
        along the approach after a grasp descent or a press that came in along it (the
        reverse of the line the arm has just followed), straight up otherwise (after a
        place or a release, whose descent was vertical)."""
        along = self._last_motion(run, step) in (Primitive.DESCEND_TO_GRASP, Primitive.PRESS)
        return back_along(self._approach_vector(run) if along else None, height)

    @staticmethod
    def _last_motion(run: _Run, step: Step) -> Primitive | None:
        """The primitive of the last step before ``step`` that moved the tool."""
        moving = [
            s.primitive
            for s in run.plan.steps
            if s.index < step.index
            and s.primitive not in (Primitive.OPEN_GRIPPER, Primitive.CLOSE_GRIPPER)
        ]
        return moving[-1] if moving else None

    def _goal(self, run: _Run, step: Step) -> tuple[NDArray[np.float64], float | None]:
        """Commanded tool position (base frame, m) and speed for a motion step."""
        plan, p = run.plan, step.primitive
        here = self._here(run)
        values = {name: param.value for name, param in plan.parameters.items()}
        if p is Primitive.LIFT:
            return here + self._rise(run, step, values["lift_height"]), None
        if p is Primitive.RETRACT:
            if run.pressed_to is not None and self._previous(run, step) is Primitive.PRESS:
                # a press the button stopped short: rise from where it was sent (as approved)
                here = run.pressed_to
            return here + self._rise(run, step, values["approach_height"]), None
        if p is Primitive.APPROACH_ABOVE:
            return self._approach(run, step, values), None
        obj = self._object(run, step)
        same = run.target is not None and run.anchor is not None and run.target.phrase == obj.phrase
        if p is Primitive.DESCEND_TO_GRASP:
            if obj.source != "depth":
                raise MotionError(
                    f"Step {step.index}: the {obj.phrase} was located from colour alone "
                    f"({obj.source}: its pixels carry no depth of their own), too uncertain to "
                    "grasp; nothing moved in this step. Give it a depth the cameras measure."
                )
            if same:
                assert run.anchor is not None
                return run.anchor.copy(), self._slow
            run.target = obj
            return _xy(obj, obj.top_z - values["grasp_offset"]), self._slow
        if p is Primitive.MOVE_TO:
            if same:
                assert run.anchor is not None
                return run.anchor.copy(), self._slow
            return np.array(obj.position, dtype=float), self._slow
        if p is Primitive.PRESS:
            depth = max(values.get("press_limit", 0.0), values["push_depth"])
            if same:
                assert run.anchor is not None
                run.pressed_to = run.anchor + depth * self._approach_vector(run)
            else:
                run.pressed_to = _xy(obj, obj.top_z + self._tip - depth)
            return run.pressed_to.copy(), self._slow
        if p is Primitive.TRANSPORT_TO:
            if plan.category is Category.PICK_AND_LIFT:
                return np.array(obj.position, dtype=float), None
            clearance = step.stack_level * values.get("stack_clearance", 0.0)
            return _xy(obj, self._seat(run, obj) + values["approach_height"] + clearance), None
        if p is Primitive.PLACE:
            held = run.held
            if held is None:
                raise InvalidInputError(f"Step {step.index} places an object, but none is held.")
            underside = self._seat(run, obj) + plan.place_height(step)
            height = float(held.size[2])
            return _xy(obj, underside + height - values["grasp_offset"]), self._slow
        raise InvalidInputError(f"Step {step.index}: primitive {p.value} is not executable.")
