"""The grounded plan (hammr.grounded): validation, digest, JSON round trip, text."""

from __future__ import annotations

import struct
import zlib

import pytest
from pydantic import ValidationError

from hammr.grounded import DetectionImage, GroundedObject, GroundedPlan, GroundedStep
from hammr.plan import Primitive


def _png() -> bytes:
    raw = b"\x00\xff\x00\x00"  # one red pixel, filter byte first

    def chunk(tag: bytes, data: bytes) -> bytes:
        return struct.pack(">I", len(data)) + tag + data + struct.pack(">I", zlib.crc32(tag + data))

    ihdr = struct.pack(">IIBBBBB", 1, 1, 8, 2, 0, 0, 0)
    return (
        b"\x89PNG\r\n\x1a\n"
        + chunk(b"IHDR", ihdr)
        + chunk(b"IDAT", zlib.compress(raw))
        + chunk(b"IEND", b"")
    )


def _grounded(**changes: object) -> GroundedPlan:
    cube = GroundedObject(
        key="red cube#1",
        phrase="red cube",
        instance=0,
        position=(0.5, 0.0, 0.025),
        top_z=0.05,
        size=(0.05, 0.05, 0.05),
        yaw=0.1,
        confidence=0.9,
        cameras=("front",),
    )
    data: dict[str, object] = {
        "plan_digest": "a" * 64,
        "task": "reach_target",
        "objects": (cube,),
        "steps": (
            GroundedStep(index=1, primitive=Primitive.OPEN_GRIPPER, gripper="open"),
            GroundedStep(
                index=2,
                primitive=Primitive.APPROACH_ABOVE,
                object="red cube#1",
                tool_goal=(0.5, 0.0, 0.175),
                yaw=0.1,
                speed=0.3,
            ),
        ),
        "tolerance": 0.02,
        "start_tool_position": (0.4, 0.0, 0.4),
        "image": DetectionImage(camera="front", png=_png()),
    }
    data.update(changes)
    return GroundedPlan.model_validate(data)


def test_json_round_trip_keeps_the_digest_and_the_image() -> None:
    g = _grounded()
    again = GroundedPlan.model_validate_json(g.model_dump_json())
    assert again == g and again.digest == g.digest and again.image is not None
    assert again.image.png == _png()
    assert "red cube#1" in g.to_text() and "2 cm" in g.to_text()


def test_any_change_changes_the_digest() -> None:
    g = _grounded()
    assert _grounded(tolerance=0.03).digest != g.digest
    assert _grounded(start_tool_position=(0.4, 0.0, 0.41)).digest != g.digest
    assert _grounded(image=None).digest != g.digest


def test_a_forged_digest_or_image_fails_validation() -> None:
    data = _grounded().model_dump(mode="json")
    data["tolerance"] = 0.05
    with pytest.raises(ValidationError, match="digest"):
        GroundedPlan.model_validate(data)
    with pytest.raises(ValidationError, match="sha256"):
        DetectionImage(camera="front", png=_png(), sha256="0" * 64)
    with pytest.raises(ValidationError, match="PNG"):
        DetectionImage(camera="front", png=b"GIF89a..")


@pytest.mark.parametrize(
    "bad",
    [
        {"tolerance": 0.0},
        {"tolerance": float("nan")},
        {"start_tool_position": (0.0, float("inf"), 0.0)},
        {"steps": ()},
    ],
)
def test_malformed_grounded_plans_are_refused(bad: dict[str, object]) -> None:
    with pytest.raises(ValidationError):
        _grounded(**bad)


def test_steps_must_be_consistent() -> None:
    with pytest.raises(ValidationError, match="not located"):
        _grounded(
            steps=(
                GroundedStep(
                    index=1,
                    primitive=Primitive.MOVE_TO,
                    object="blue cube#1",
                    tool_goal=(0, 0, 0),
                    speed=0.1,
                ),
            )
        )
    with pytest.raises(ValidationError, match="tool goal"):
        GroundedStep(index=1, primitive=Primitive.LIFT, speed=0.1)
    with pytest.raises(ValidationError, match="gripper"):
        GroundedStep(index=1, primitive=Primitive.CLOSE_GRIPPER)
