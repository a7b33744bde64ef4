"""detect_object_3d / detect_objects_3d end to end on rendered scenes with the colour detector.

Ground truth is read only to judge the answers, after detecting.
"""

from __future__ import annotations

import math
import os
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

from hammr.colors import COLOR_NAMES
from hammr.errors import InvalidInputError, PerceptionError
from hammr.perception import ColorDetector, Detection3D, detect_object_3d, detect_objects_3d

ALL = ("front", "overhead", "wrist")


def _near(position: np.ndarray, truth: np.ndarray, tol: float = 0.005) -> bool:
    return float(np.linalg.norm(position - truth)) <= tol


def test_compound_prompt_returns_objects_in_prompt_order(backend, observe) -> None:  # type: ignore[no-untyped-def]
    obs = observe("pick_and_lift", 3, 5, ALL)
    gt = backend.ground_truth().objects
    color = gt["target"].color
    det = detect_object_3d(obs, f"lift target . {color} cube")
    assert isinstance(det, Detection3D)
    assert [o.phrase for o in det.objects] == ["lift target", f"{color} cube"]
    assert _near(det.objects[0].position, gt["zone"].position)
    assert _near(det.objects[1].position, gt["target"].position)
    assert det.position is det.objects[0].position and det.yaw is None  # the zone is round
    flipped = detect_object_3d(obs, f"{color} cube . lift target")
    assert [o.phrase for o in flipped.objects] == [f"{color} cube", "lift target"]
    np.testing.assert_allclose(flipped.objects[0].position, det.objects[1].position)


def test_cube_pose_size_colour_and_confidence(backend, observe) -> None:  # type: ignore[no-untyped-def]
    obs = observe("pick_and_lift", 11, 12, ALL)
    gt = backend.ground_truth().objects
    for role in ("target", "distractor0", "distractor1"):
        truth = gt[role]
        det = detect_object_3d(obs, f"{truth.color} block")
        assert det.color == truth.color
        assert _near(det.position, truth.position)
        assert det.objects[0].top_z == pytest.approx(truth.position[2] + 0.025, abs=0.003)
        assert det.yaw is not None
        err = (det.yaw - truth.yaw + math.pi / 4) % (math.pi / 2) - math.pi / 4
        assert abs(err) < math.radians(3.0)
        np.testing.assert_allclose(det.size, [0.05, 0.05, 0.05], atol=0.005)
        assert 0.0 < det.confidence <= 1.0


def test_reach_targets_and_two_spheres_in_order(backend, observe) -> None:  # type: ignore[no-untyped-def]
    obs = observe("reach_target", 5, 9, ALL)
    gt = backend.ground_truth().objects
    a, b = gt["target"], gt["distractor1"]
    det = detect_object_3d(obs, f"{a.color} target . {b.color} sphere")
    assert [o.color for o in det.objects] == [a.color, b.color]
    assert _near(det.objects[0].position, a.position)
    assert _near(det.objects[1].position, b.position)
    assert det.objects[0].size == pytest.approx([0.05] * 3, abs=0.003)


def test_button_centre_and_cap_top(backend, observe) -> None:  # type: ignore[no-untyped-def]
    obs = observe("push_button", 2, 4, ALL)
    gt = backend.ground_truth()
    det = detect_object_3d(obs, f"{gt.objects['button'].color} button")
    assert _near(det.position, gt.objects["button"].position)
    cap_top = gt.objects["cap"].position[2] + gt.objects["cap"].size[2] / 2
    assert det.objects[0].top_z == pytest.approx(cap_top, abs=0.003)
    plain = detect_object_3d(obs, "button")
    np.testing.assert_allclose(plain.position, det.position)


def test_rubbish_bin_and_both_tomatoes(backend) -> None:  # type: ignore[no-untyped-def]
    info = backend.load_task("put_rubbish_in_bin", seed=4, variation=0)
    obs = [backend.get_camera_observation(c) for c in ALL]
    gt = backend.ground_truth().objects
    det = detect_object_3d(obs, "crumpled silver paper . bin")
    assert _near(det.objects[0].position, gt["rubbish"].position, 0.008)
    assert _near(det.objects[1].position, gt["bin"].position, 0.008)
    # "tomato" names no colour; the task's description (nominal look and size) tells
    tomatoes = detect_objects_3d(obs, "tomato", objects=info.objects)
    assert len(tomatoes) == 2
    for truth in (gt["tomato0"], gt["tomato1"]):
        assert min(np.linalg.norm(t.position - truth.position) for t in tomatoes) < 0.008


def test_every_block_of_a_colour_best_first_and_the_target_plane(backend, observe) -> None:  # type: ignore[no-untyped-def]
    obs = observe("stack_blocks", 8, 10, ALL)
    gt = backend.ground_truth().objects
    color = str(backend.ground_truth().objects["target0"].color)
    blocks = detect_objects_3d(obs, f"{color} cube")
    truths = [o for r, o in gt.items() if r.startswith("target")]
    assert all(t.color == color for t in truths)
    assert len(blocks) == len(truths) == 4
    for truth in truths:
        assert min(np.linalg.norm(b.position - truth.position) for b in blocks) < 0.005
    conf = [b.confidence for b in blocks]
    assert conf == sorted(conf, reverse=True)
    plane = detect_object_3d(obs, "target plane")
    assert _near(plane.position, gt["plane"].position)
    assert detect_object_3d(obs, "green plate").position == pytest.approx(plane.position)


def test_several_cameras_are_fused(backend, observe) -> None:  # type: ignore[no-untyped-def]
    obs = observe("pick_and_lift", 3, 5, ALL)
    gt = backend.ground_truth().objects
    phrase = f"{gt['target'].color} cube"
    fused = detect_objects_3d(obs, phrase)[0]
    assert len(fused.cameras) >= 2
    single = detect_objects_3d(obs[0], phrase)[0]
    assert single.cameras == ("front",)
    assert fused.num_points > single.num_points


def test_missing_objects_raise_and_name_what_is_missing(backend, observe) -> None:  # type: ignore[no-untyped-def]
    obs = observe("pick_and_lift", 8, 0, ALL)
    present = {o.color for o in backend.ground_truth().objects.values()}
    absent = next(c for c in COLOR_NAMES if c not in present)
    with pytest.raises(PerceptionError, match=f"{absent} cube"):
        detect_object_3d(obs, f"{absent} cube")
    with pytest.raises(PerceptionError, match=f"{absent} sphere"):
        detect_object_3d(obs, f"red cube . {absent} sphere")
    with pytest.raises(PerceptionError, match="bin"):
        detect_objects_3d(obs, "bin")


def test_bad_input_raises_invalid_input(observe) -> None:  # type: ignore[no-untyped-def]
    obs = observe("pick_and_lift", 8, 0, ("front",))
    with pytest.raises(InvalidInputError):
        detect_object_3d([], "red cube")
    with pytest.raises(InvalidInputError):
        detect_object_3d(["front"], "red cube")  # type: ignore[list-item]
    with pytest.raises(InvalidInputError):
        detect_object_3d(obs, " . ")
    with pytest.raises(InvalidInputError, match="teapot"):
        detect_object_3d(obs, "teapot", detector=ColorDetector())


def test_perception_does_not_import_torch() -> None:
    code = (
        "import sys, hammr, hammr.perception.ground, hammr.perception.color_detector;"
        "hammr.detect_object_3d; assert 'torch' not in sys.modules and "
        "'transformers' not in sys.modules"
    )
    subprocess.run([sys.executable, "-c", code], check=True)


def test_non_max_suppression_keeps_the_best_of_duplicates() -> None:
    from hammr.perception import Detection2D, non_max_suppression

    a = Detection2D("red cube", (10, 10, 50, 50), 0.9)
    b = Detection2D("red cube", (12, 12, 52, 52), 0.6)  # the same object, boxed again
    c = Detection2D("red cube", (100, 10, 140, 50), 0.5)
    d = Detection2D("lift target", (10, 10, 50, 50), 0.4)  # another phrase: kept
    assert non_max_suppression([b, c, a, d]) == [a, c, d]
    # masks decide when both have one: an object behind another shares its box, not its pixels
    front = np.zeros((60, 60), bool)
    front[20:50, 10:50] = True
    back = np.zeros((60, 60), bool)
    back[10:20, 12:52] = True
    m1 = Detection2D("red cube", (10, 10, 50, 50), 0.9, mask=front)
    m2 = Detection2D("red cube", (12, 10, 52, 50), 0.8, mask=back)
    assert non_max_suppression([m1, m2]) == [m1, m2]
    with pytest.raises(InvalidInputError):
        non_max_suppression([a], iou_threshold=2.0)


def test_frames_worked_on_at_once_give_what_one_by_one_gives(backend, observe, monkeypatch) -> None:  # type: ignore[no-untyped-def]
    from hammr.perception import framecache, ground

    obs = observe("stack_blocks", 4, 0, ALL)
    color = backend.ground_truth().objects["target0"].color
    prompt = f"{color} cube . target plane"
    framecache.clear()
    at_once = detect_objects_3d(obs, f"{color} cube")
    pair = detect_object_3d(obs, prompt)
    monkeypatch.setattr(ground, "_per_frame", lambda work, frames: [work(f) for f in frames])
    framecache.clear()
    one_by_one = detect_objects_3d(obs, f"{color} cube")
    assert [o.position.tolist() for o in at_once] == [o.position.tolist() for o in one_by_one]
    assert len(at_once) >= 2
    again = detect_object_3d(obs, prompt)
    assert [o.position.tolist() for o in again.objects] == [
        o.position.tolist() for o in pair.objects
    ]


@pytest.mark.skipif(not hasattr(os, "fork"), reason="needs fork")
def test_a_forked_process_works_on_frames_with_threads_of_its_own(backend, observe) -> None:  # type: ignore[no-untyped-def]
    from hammr.perception import ground

    obs = observe("pick_and_lift", 3, 5, ALL)
    color = backend.ground_truth().objects["target"].color
    parent = detect_object_3d(obs, f"{color} cube").position.tolist()
    pid = os.fork()
    if pid == 0:  # the child: the parent's pool threads are gone here
        try:
            from hammr.perception import framecache

            framecache.clear()
            same = detect_object_3d(obs, f"{color} cube").position.tolist() == parent
            os._exit(0 if same and ground._pool() is not None else 1)
        except BaseException:
            os._exit(2)
    for _ in range(600):  # a child left waiting on threads it does not have would never end
        done, status = os.waitpid(pid, os.WNOHANG)
        if done:
            break
        time.sleep(0.1)
    else:
        os.kill(pid, signal.SIGKILL)
        os.waitpid(pid, 0)
        pytest.fail("the forked process never finished its look")
    assert os.waitstatus_to_exitcode(status) == 0
