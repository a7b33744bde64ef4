"""The console session without a browser: what a stop leaves for the next plan."""

from __future__ import annotations

from pathlib import Path

from conftest import make_console


def test_after_a_stop_the_next_plan_runs_on_the_scene_laid_out_again(tmp_path: Path) -> None:
    # The simulator holds a stop until its scene is laid out again: the next plan must not
    # start on the stopped scene (every move of it would be refused as stopped).
    console = make_console(tmp_path)
    try:
        digest = console.propose("reach the red target")["digest"]
        grounded = console.ground(digest)["digest"]
        console.stop("alice")  # nothing is moving
        console.approve(digest, "alice", grounded)
        assert console.wait(300)
        result = console.episode()["result"]
        assert result["executed"] and result["halted_by"] is None, result
    finally:
        console.close()
