"""The stack's top from measurement (hammr.agents.stacking)."""

from __future__ import annotations

import numpy as np
import pytest

from hammr.agents.stacking import seat_height
from hammr.errors import InvalidInputError
from hammr.perception import Object3D


def _block(top: float, height: float) -> Object3D:
    return Object3D(
        "red cube",
        np.array([0.4, 0.0, top - height / 2]),
        top,
        0.0,
        np.array([height, height, height]),
        0.9,
        "red",
        ("front",),
        "cube",
    )


def test_the_seat_is_the_destination_plus_the_measured_blocks_on_it() -> None:
    plane = _block(0.002, 0.002)
    assert seat_height(plane, []) == pytest.approx(0.002)
    assert seat_height(plane, [_block(0.06, 0.058), _block(0.04, 0.041)]) == pytest.approx(0.101)


def test_a_measured_stack_top_replaces_what_was_there_before() -> None:
    plane = _block(0.002, 0.002)
    assert seat_height(plane, [], measured_top=0.063) == pytest.approx(0.063)
    assert seat_height(plane, [_block(0.04, 0.04)], measured_top=0.063) == pytest.approx(0.103)
    # a top below the destination's is no stack: the destination counts
    assert seat_height(plane, [], measured_top=-0.01) == pytest.approx(0.002)


def test_a_block_without_a_measured_height_is_refused() -> None:
    with pytest.raises(InvalidInputError, match="no measured height"):
        seat_height(_block(0.002, 0.002), [_block(0.05, 0.0)])
