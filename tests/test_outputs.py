"""Output paths are checked before anything runs, and missing folders are never made."""

from __future__ import annotations

from pathlib import Path

import pytest

from hammr.errors import InvalidInputError
from hammr.outputs import check_output_dir, check_output_file


def test_a_file_in_a_missing_folder_is_refused_and_no_folder_is_made(tmp_path: Path) -> None:
    missing = tmp_path / "no" / "such"
    with pytest.raises(InvalidInputError, match="does not exist"):
        check_output_file(missing / "x.mp4", "--video", suffixes=(".mp4",))
    assert not (tmp_path / "no").exists()


def test_a_file_in_an_existing_folder_is_accepted(tmp_path: Path) -> None:
    assert check_output_file(tmp_path / "x.json", "--json") == tmp_path / "x.json"


def test_a_new_output_folder_must_go_into_an_existing_one(tmp_path: Path) -> None:
    with pytest.raises(InvalidInputError, match="does not exist"):
        check_output_dir(tmp_path / "no" / "videos", "--videos")
    assert not (tmp_path / "no").exists()
    assert check_output_dir(tmp_path / "videos", "--videos").is_dir()  # one new level is fine
