"""SensingAgent: which cameras it captures."""

from __future__ import annotations

import pytest
from fake_backend import FakeBackend

from hammr.agents import SensingAgent
from hammr.errors import InvalidInputError


class OtherNames(FakeBackend):
    def cameras(self) -> tuple[str, ...]:
        return ("cam_left", "cam_right")

    def get_camera_observation(self, camera: str = "cam_left"):
        return super().get_camera_observation("front")


def test_the_default_names_where_present() -> None:
    assert SensingAgent(FakeBackend()).cameras() == ("front",)


def test_every_camera_of_a_robot_with_names_of_its_own() -> None:
    assert SensingAgent(OtherNames()).cameras() == ("cam_left", "cam_right")
    with pytest.raises(InvalidInputError, match="None of the cameras"):
        SensingAgent(OtherNames(), cameras=["front"]).cameras()  # asked by name: not there
