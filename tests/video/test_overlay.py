"""Annotations projected into any camera: boxes around objects, the goal, the step."""

from __future__ import annotations

import numpy as np

from hammr.video.overlay import Detection3D, FrameAnnotations, box_corners, draw, project

K = np.array([[100.0, 0.0, 49.5], [0.0, 100.0, 39.5], [0.0, 0.0, 1.0]])
# A camera 1 m above the base origin looking straight down (OpenCV axes: z forward = -z base).
T = np.array(
    [[0.0, -1.0, 0.0, 0.0], [-1.0, 0.0, 0.0, 0.0], [0.0, 0.0, -1.0, 1.0], [0.0, 0.0, 0.0, 1.0]]
)


def test_a_point_below_the_camera_projects_to_the_principal_point() -> None:
    uv, front = project(np.array([[0.0, 0.0, 0.0], [0.0, 0.0, 2.0]]), K, T)
    assert front.tolist() == [True, False]
    np.testing.assert_allclose(uv[0], [49.5, 39.5])


def test_box_corners_follow_yaw() -> None:
    corners = box_corners(Detection3D("c", (0.0, 0.0, 0.0), (0.2, 0.1, 0.1), np.pi / 2))
    np.testing.assert_allclose(np.abs(corners[:, 0]).max(), 0.05, atol=1e-9)
    np.testing.assert_allclose(np.abs(corners[:, 1]).max(), 0.1, atol=1e-9)


def test_boxes_goal_and_title_are_drawn_where_they_belong() -> None:
    frame = np.zeros((80, 100, 3), np.uint8)
    notes = FrameAnnotations(
        title="step 2/6: approach",
        detections=(Detection3D("red cube", (0.1, 0.0, 0.0), (0.1, 0.1, 0.1)),),
        goal=(0.0, 0.2, 0.0),
    )
    draw(frame, notes, K, T)
    assert frame[:10].any()  # the title banner
    # The box around (0.1, 0, 0): rows near v = 39.5 - 100 * 0.1 / 1 m, columns around 49.5.
    assert frame[22:36, 40:60].any()
    # The goal at (0, 0.2, 0): column 49.5 - 100 * 0.2 = 29.5, row 39.5.
    assert frame[36:44, 26:34].any()
    assert not frame[60:80, 80:100].any()  # nothing elsewhere


def _extent(mask: np.ndarray) -> tuple[int, int, int, int]:
    rows, cols = np.flatnonzero(mask.any(axis=1)), np.flatnonzero(mask.any(axis=0))
    return int(rows.min()), int(rows.max()), int(cols.min()), int(cols.max())


def test_a_label_and_its_outline_share_their_extent() -> None:
    # opencv 5 lays text drawn 2 px thick out wider than at 1 px: an outline drawn that way
    # drifts off its text ("lift targett1.000"); the outline must hug the text it outlines.
    frame = np.full((480, 640, 3), 128, np.uint8)
    K_vga = np.array([[500.0, 0.0, 319.5], [0.0, 500.0, 239.5], [0.0, 0.0, 1.0]])
    cube = Detection3D("lift target 1.00 red cube#1", (0.0, 0.0, 0.0), (0.05, 0.05, 0.05))
    draw(frame, FrameAnnotations(detections=(cube,)), K_vga, T)
    uv, _ = project(box_corners(cube), K_vga, T)
    label = frame[: int(np.floor(uv[:, 1].min())) - 1]  # the rows above the box: the label
    signed = label.astype(int)
    text = signed[..., 1] - signed[..., 0] > 40  # greener than the grey background
    outline = label.max(axis=2) < 90  # darker than it, and not green
    assert text.any() and outline.any()
    t_top, t_bottom, t_left, t_right = _extent(text)
    o_top, o_bottom, o_left, o_right = _extent(outline)
    assert t_left - 2 <= o_left <= t_left and t_right <= o_right <= t_right + 2
    assert t_top - 2 <= o_top <= t_top and o_bottom <= t_bottom + 2


def test_labels_of_neighbouring_boxes_do_not_cover_each_other() -> None:
    # Two cubes side by side, each labelled with more than its width: one label moves away.
    frame = np.full((480, 640, 3), 128, np.uint8)
    K_vga = np.array([[500.0, 0.0, 319.5], [0.0, 500.0, 239.5], [0.0, 0.0, 1.0]])
    cubes = tuple(
        Detection3D(f"red cube#{i + 1} 0.95, seen at 0.30 s", (0.0, y, 0.0), (0.05,) * 3)
        for i, y in enumerate((0.0, -0.07))
    )
    draw(frame, FrameAnnotations(detections=cubes), K_vga, T)
    rows = np.flatnonzero((frame.max(axis=2) < 90).any(axis=1))  # the labels' dark outlines
    bands = 1 + int(np.count_nonzero(np.diff(rows) > 1))
    assert bands == 2
