"""GroundingDINO through transformers, end to end with a tiny random-weight model built offline.

Random weights give random boxes and labels, so these tests check the real loading, inference
and post-processing path and the structure of what comes back, not what is found.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from hammr.errors import InvalidInputError, PerceptionError
from hammr.perception import Detection2D, Detector, GroundingDinoDetector, detect_object_3d
from hammr.perception.phrases import parse_prompt


@pytest.fixture(scope="module")
def dino(tiny_dino: Path) -> GroundingDinoDetector:
    det = GroundingDinoDetector(tiny_dino, threshold=0.0, text_threshold=0.0, max_detections=10)
    det.load()
    return det


def test_the_tiny_model_folder_is_complete_and_small(tiny_dino: Path) -> None:
    names = {p.name for p in tiny_dino.iterdir()}
    assert {"config.json", "vocab.txt", "model.safetensors"} <= names
    assert sum(p.stat().st_size for p in tiny_dino.iterdir()) < 10_000_000


def test_detections_have_the_prompt_phrases_and_clipped_boxes(dino, observe) -> None:  # type: ignore[no-untyped-def]
    assert isinstance(dino, Detector)
    (obs,) = observe("pick_and_lift", 1, 0, ("front",))
    prompt = "red cube . lift target"
    dets = dino.detect(obs, prompt)
    assert 1 <= len(dets) <= 10
    phrases = {q.phrase for q in parse_prompt(prompt)}
    for d in dets:
        assert isinstance(d, Detection2D)
        assert d.phrase in phrases
        x0, y0, x1, y1 = d.box
        assert 0 <= x0 < x1 <= obs.width and 0 <= y0 < y1 <= obs.height
        assert 0.0 <= d.score <= 1.0 and d.mask is None
    scores = [d.score for d in dets]
    assert scores == sorted(scores, reverse=True)
    again = dino.detect(obs, prompt)  # deterministic in eval mode
    assert [d.box for d in again] == [d.box for d in dets]


def test_three_dimensional_grounding_through_the_dino_path(dino, observe) -> None:  # type: ignore[no-untyped-def]
    obs = observe("put_rubbish_in_bin", 1, 0, ("front", "overhead"))
    # boxes are random; "bin" has no colour to verify, so every box over something standing
    # on the table is lifted to 3D and located
    det = detect_object_3d(obs, "bin", detector=dino)
    obj = det.objects[0]
    assert obj.phrase == "bin" and obj.kind == "bin"
    assert np.all(np.isfinite(obj.position)) and obj.position.shape == (3,)
    assert obj.top_z >= obj.position[2]
    assert 0.0 <= obj.confidence <= 1.0
    assert set(obj.cameras) <= {"front", "overhead"}


def test_a_colour_the_scene_lacks_is_rejected_by_lab_verification(dino, backend, observe) -> None:  # type: ignore[no-untyped-def]
    obs = observe("pick_and_lift", 1, 0, ("front",))
    assert "lime" not in {o.color for o in backend.ground_truth().objects.values()}
    # no object in this scene is lime (checked above); whatever the random
    # boxes cover, colour verification refuses to call it lime, and nothing is guessed
    with pytest.raises(PerceptionError, match="lime sphere"):
        detect_object_3d(obs, "lime sphere", detector=dino)


def test_bad_settings_and_missing_model_raise(tmp_path: Path) -> None:
    with pytest.raises(InvalidInputError):
        GroundingDinoDetector(tmp_path, threshold=1.5)
    with pytest.raises(InvalidInputError):
        GroundingDinoDetector(tmp_path, device="tpu")
    with pytest.raises(InvalidInputError):
        GroundingDinoDetector(tmp_path, max_detections=0)
    with pytest.raises(PerceptionError, match="Could not load"):
        GroundingDinoDetector(tmp_path / "nowhere").load()
