"""MujocoBackend: the RobotBackend contract, typed errors, reproducibility, friction grasp."""

from __future__ import annotations

import math

import numpy as np
import pytest

from hammr.backend import RobotBackend
from hammr.errors import BackendError, InvalidInputError, WorkspaceError
from hammr.sim import MujocoBackend, scene
from hammr.sim.scripted import ScriptedRun, cube_yaws, pick
from hammr.sim.tasks.base import Layout, SceneObject, Task, World


class OneCube(Task):
    """A 5 cm, 0.125 kg cube at a seeded spot in front of the robot (test task)."""

    name = "one_cube"
    num_variations = 2

    def parameters(self, variation: int) -> dict[str, object]:
        return {"color": ("red", "blue")[variation]}

    def descriptions(self, variation: int) -> tuple[str, ...]:
        return (f"lift the {self.parameters(variation)['color']} cube",)

    def sample(self, rng: np.random.Generator, variation: int) -> Layout:
        x, y = rng.uniform(-0.1, 0.1), rng.uniform(-0.15, 0.15)
        yaw = rng.uniform(-math.pi, math.pi)
        z = scene.TABLE_HEIGHT + 0.025
        rgba = ("1 0 0 1", "0 0 1 1")[variation]
        xml = f"""
        <body name="cube" pos="{x} {y} {z}" euler="0 0 {yaw}">
          <freejoint/>
          <geom type="box" size="0.025 0.025 0.025" mass="0.125" rgba="{rgba}" condim="4"
                friction="1 0.005 0.0001" solref="0.01 1" solimp="0.95 0.99 0.001"/>
        </body>"""
        cube = SceneObject("cube", "cube", ("red", "blue")[variation], (0.05, 0.05, 0.05))
        return Layout(xml=xml, objects={"target": cube}, info={"x": x, "y": y})

    def success(self, world: World, layout: Layout) -> bool:
        return world.is_held("cube") and world.body_position("cube")[2] > world.table_height + 0.1

    def solve(self, run: ScriptedRun) -> None:
        if pick(run, "target", cube_yaws(run.truth().objects["target"].yaw), 0.0):
            tool = run.tool()
            run.move(np.array([tool[0], tool[1], tool[2] + 0.1]))


@pytest.fixture(scope="module")
def backend() -> MujocoBackend:
    b = MujocoBackend(width=160, height=120)
    yield b
    b.close()


def _snapshot(b: MujocoBackend) -> tuple[float, np.ndarray, np.ndarray]:
    return float(b.data.time), np.array(b.data.qpos), np.array(b.data.ctrl)


def _assert_unchanged(b: MujocoBackend, before: tuple[float, np.ndarray, np.ndarray]) -> None:
    after = _snapshot(b)
    assert after[0] == before[0]
    np.testing.assert_array_equal(after[1], before[1])
    np.testing.assert_array_equal(after[2], before[2])


def test_satisfies_protocol() -> None:
    assert isinstance(MujocoBackend(render=False), RobotBackend)


def test_calls_before_load_task_raise_backend_error() -> None:
    b = MujocoBackend(render=False)
    calls = [
        lambda: b.get_camera_observation("front"),
        lambda: b.move_to_position([0.4, 0.0, 0.2]),
        lambda: b.control_gripper("open"),
        b.get_state,
        b.task_success,
        b.ground_truth,
        lambda: b.wait(0.1),
    ]
    for call in calls:
        with pytest.raises(BackendError, match="load_task"):
            call()


def test_constructor_rejects_bad_sizes() -> None:
    for kwargs in ({"width": 0}, {"height": 10.5}, {"width": True}, {"speed": -1.0}):
        with pytest.raises(InvalidInputError):
            MujocoBackend(render=False, **kwargs)  # type: ignore[arg-type]


def test_load_task_reports_info_and_validates(backend: MujocoBackend) -> None:
    info = backend.load_task(OneCube(), seed=4, variation=1)
    assert (info.name, info.variation, info.num_variations, info.seed) == ("one_cube", 1, 2, 4)
    assert info.parameters == {"color": "blue"}
    assert info.descriptions == ("lift the blue cube",)
    before = _snapshot(backend)
    for bad in (-1, 2, 1.0, True, "0"):
        with pytest.raises(InvalidInputError, match="variation"):
            backend.load_task(OneCube(), seed=1, variation=bad)  # type: ignore[arg-type]
    for bad_seed in (-3, 2.5, "7"):
        with pytest.raises(InvalidInputError, match="seed"):
            backend.load_task(OneCube(), seed=bad_seed)  # type: ignore[arg-type]
    with pytest.raises(InvalidInputError):
        backend.load_task("no_such_task", seed=0)
    _assert_unchanged(backend, before)
    assert backend.ground_truth().seed == 4


def test_same_seed_same_scene(backend: MujocoBackend) -> None:
    backend.load_task(OneCube(), seed=11)
    first = backend.ground_truth()
    backend.load_task(OneCube(), seed=11)
    second = backend.ground_truth()
    assert first.variation == second.variation
    np.testing.assert_array_equal(
        first.objects["target"].position, second.objects["target"].position
    )
    np.testing.assert_array_equal(
        backend.get_state().joint_positions, backend.get_state().joint_positions
    )
    backend.load_task(OneCube(), seed=12)
    third = backend.ground_truth()
    assert not np.allclose(first.objects["target"].position, third.objects["target"].position)


def test_unseeded_load_draws_a_seed(backend: MujocoBackend) -> None:
    info = backend.load_task(OneCube())
    assert info.seed is None
    drawn = backend.ground_truth().seed
    again = backend.ground_truth()
    backend.load_task(OneCube(), seed=drawn, variation=info.variation)
    np.testing.assert_allclose(
        backend.ground_truth().objects["target"].position, again.objects["target"].position
    )


def test_ground_truth_is_in_base_frame(backend: MujocoBackend) -> None:
    backend.load_task(OneCube(), seed=2, variation=0)
    truth = backend.ground_truth()
    cube = truth.objects["target"]
    world = backend.world.body_position("cube")
    np.testing.assert_allclose(cube.position, world - scene.ROBOT_BASE_POS)
    assert cube.position[2] == pytest.approx(0.025, abs=2e-3)
    assert truth.info["x"] == pytest.approx(world[0], abs=5e-3)
    assert (cube.kind, cube.color, cube.size) == ("cube", "red", (0.05, 0.05, 0.05))
    assert truth.success is False


def test_move_rejects_bad_input_and_leaves_state(backend: MujocoBackend) -> None:
    backend.load_task(OneCube(), seed=0)
    before = _snapshot(backend)
    malformed = [
        [0.4, 0.0],
        [0.4, 0.0, 0.2, 0.0],
        [[0.4, 0.0, 0.2]],
        "0.4 0 0.2",
        ["a", "b", "c"],
        [True, False, True],
        None,
        [math.nan, 0.0, 0.2],
        [0.4, math.inf, 0.2],
    ]
    for position in malformed:
        with pytest.raises(InvalidInputError) as caught:
            backend.move_to_position(position)  # type: ignore[arg-type]
        assert not isinstance(caught.value, WorkspaceError)
    for kwargs in ({"yaw": math.nan}, {"yaw": "left"}, {"speed": 0.0}, {"speed": 5.0}):
        with pytest.raises(InvalidInputError):
            backend.move_to_position([0.4, 0.0, 0.2], **kwargs)  # type: ignore[arg-type]
    for far, bound in (([2.0, 0.0, 0.2], "x = 2.000"), ([0.4, 0.0, -0.05], "z = -0.050")):
        with pytest.raises(WorkspaceError, match=bound) as caught:
            backend.move_to_position(far)
        assert "robot base frame" in str(caught.value)
    with pytest.raises(WorkspaceError, match="closer to the base"):
        backend.move_to_position([0.15, 0.0, 0.2])
    with pytest.raises(WorkspaceError, match="exceeds the reach"):
        backend.move_to_position([0.86, 0.0, 0.45])
    _assert_unchanged(backend, before)
    assert not backend.workspace.contains(np.array([2.0, 0.0, 0.2]))
    assert backend.workspace.contains(np.array([0.4, 0.0, 0.2]))


def test_gripper_accepts_only_open_and_close(backend: MujocoBackend) -> None:
    backend.load_task(OneCube(), seed=0)
    before = _snapshot(backend)
    for action in ("release", "OPEN ", "Open", "closed", "", 1, None, True):
        with pytest.raises(InvalidInputError, match="exactly 'open' or 'close'"):
            backend.control_gripper(action)  # type: ignore[arg-type]
    _assert_unchanged(backend, before)
    closed = backend.control_gripper("close")
    assert closed.action == "close" and closed.opening < 0.002 and not closed.holding
    opened = backend.control_gripper("open")
    assert opened.action == "open" and opened.opening == pytest.approx(0.08, abs=2e-3)
    assert opened.steps > 0 and opened.sim_time > 0


def test_friction_grasp_holds_through_a_lift(backend: MujocoBackend) -> None:
    backend.load_task(OneCube(), seed=5)
    cube = backend.ground_truth().objects["target"]
    above = cube.position + np.array([0.0, 0.0, 0.15])
    assert backend.move_to_position(above, yaw=cube.yaw).success
    assert backend.move_to_position(cube.position, yaw=cube.yaw, speed=0.15).success
    grip = backend.control_gripper("close")
    assert grip.holding
    assert grip.opening == pytest.approx(0.05, abs=3e-3)
    start = backend.ground_truth().objects["target"].position
    lift = backend.move_to_position(cube.position + np.array([0.0, 0.0, 0.2]))
    assert lift.success and backend.scorer.task_success()
    backend.wait(0.5)
    end = backend.ground_truth().objects["target"].position
    slip = 0.2 - (end[2] - start[2])
    assert abs(slip) < 0.005
    state = backend.get_state()
    assert state.holding and backend.task_success()
    opened = backend.control_gripper("open")
    assert not opened.holding
    backend.wait(1.0)
    assert backend.ground_truth().objects["target"].position[2] < 0.03


def test_state_reports_measured_pose_and_yaw(backend: MujocoBackend) -> None:
    backend.load_task(OneCube(), seed=0)
    state = backend.get_state()
    assert state.tool_yaw == pytest.approx(0.0, abs=2e-3)
    assert state.gripper_opening == pytest.approx(0.08, abs=2e-3)
    assert state.joint_positions.shape == (7,)
    result = backend.move_to_position([0.45, 0.1, 0.2], yaw=1.0)
    assert result.success and result.error < 0.002
    state = backend.get_state()
    np.testing.assert_allclose(state.tool_position, [0.45, 0.1, 0.2], atol=0.002)
    np.testing.assert_allclose(result.position, state.tool_position, atol=1e-9)
    assert state.tool_yaw == pytest.approx(1.0, abs=0.01)
    np.testing.assert_allclose(state.tool_rotation[:, 2], [0.0, 0.0, -1.0], atol=0.01)
    # yaw is taken modulo pi: 1.0 + pi needs no turn
    again = backend.move_to_position([0.45, 0.1, 0.25], yaw=1.0 + math.pi)
    assert again.success
    assert backend.get_state().tool_yaw == pytest.approx(1.0, abs=0.01)


def test_a_stop_cuts_the_move_short_and_a_later_move_runs(backend: MujocoBackend) -> None:
    """stop() halts the move in progress; an idle stop changes nothing, and the next move (a
    recovery after a halt) runs: what must not resume is the halted plan, which the operator
    core and the pipeline refuse at their level."""
    backend.load_task(OneCube(), seed=0)
    assert backend.move_to_position([0.45, 0.1, 0.25]).success
    ticks = {"n": 0}

    def stop_after_ten_ticks(*_: object) -> None:
        ticks["n"] += 1
        if ticks["n"] == 10:
            backend.stop()

    backend.controller.tick_callbacks.append(stop_after_ten_ticks)
    try:
        cut = backend.move_to_position([0.55, -0.1, 0.2])
    finally:
        backend.controller.tick_callbacks.remove(stop_after_ten_ticks)
    assert cut.stopped and not cut.success
    backend.stop()  # nothing moves: changes nothing
    assert backend.move_to_position([0.45, 0.1, 0.25]).success


def test_move_into_table_fails_with_reason(backend: MujocoBackend) -> None:
    backend.load_task(OneCube(), seed=0)
    result = backend.move_to_position([0.55, 0.25, 0.0])
    assert not result.success
    assert result.reason and "short" in result.reason
    assert result.position[2] > 0.008  # the fingertips stayed above the table top


def test_observations_and_recording(backend: MujocoBackend) -> None:
    backend.load_task(OneCube(), seed=0)
    assert backend.cameras() == ("front", "overhead", "wrist")
    for camera in backend.cameras():
        obs = backend.get_camera_observation(camera)
        assert obs.camera == camera
        assert obs.rgb.shape == (120, 160, 3) and obs.rgb.dtype == np.uint8
        assert obs.depth.shape == (120, 160) and obs.depth.dtype == np.float32
        assert obs.points.shape == (120, 160, 3) and obs.points.dtype == np.float32
        assert obs.intrinsics.shape == (3, 3) and obs.T_base_camera.shape == (4, 4)
        assert obs.valid.any()
    with pytest.raises(InvalidInputError, match="front"):
        backend.get_camera_observation("side")
    backend.start_recording("front", fps=20)
    result = backend.move_to_position([0.5, 0.0, 0.3])
    frames = backend.stop_recording()
    assert len(frames) == pytest.approx(result.sim_time * 20, abs=2)
    assert frames[0].shape == (120, 160, 3)
    assert backend.stop_recording() == []


def test_render_off_refuses_observations() -> None:
    b = MujocoBackend(render=False)
    b.load_task(OneCube(), seed=0)
    with pytest.raises(BackendError, match="render"):
        b.get_camera_observation()


def test_registered_task_loads_by_alias(backend: MujocoBackend) -> None:
    info = backend.load_task("PickAndLift", seed=0, variation=0)
    assert info.name == "pick_and_lift" and info.descriptions
    truth = backend.ground_truth()
    assert "target" in truth.objects and not truth.success


def test_depth_noise_is_relative_reproducible_and_validated() -> None:
    exact = MujocoBackend(width=64, height=48)
    exact.load_task("reach_target", seed=5, variation=0)
    clean = exact.get_camera_observation("front")
    noisy = []
    for _ in range(2):
        b = MujocoBackend(width=64, height=48, depth_noise=0.002)
        b.load_task("reach_target", seed=5, variation=0)
        noisy.append(b.get_camera_observation("front"))
    valid = clean.depth > 0
    rel = (noisy[0].depth[valid] - clean.depth[valid]) / clean.depth[valid]
    assert 0.001 < float(rel.std()) < 0.003
    assert np.array_equal(noisy[0].depth, noisy[1].depth)  # same seed, same noise
    assert np.array_equal(noisy[0].depth > 0, valid)  # no-hit pixels stay 0
    assert not np.allclose(noisy[0].points[valid], clean.points[valid])
    for bad in (-0.1, 0.5, float("nan"), True, "0.01"):
        with pytest.raises(InvalidInputError):
            MujocoBackend(depth_noise=bad)


def _lean(position: list[float], tilt_deg: float) -> tuple[float, float, float]:
    """Approach tilted by ``tilt_deg`` in the vertical plane through the base and ``position``
    (positive: leaning away from the base)."""
    r = math.hypot(position[0], position[1])
    t = math.radians(tilt_deg)
    return (
        position[0] / r * math.sin(t),
        position[1] / r * math.sin(t),
        -math.cos(t),
    )


def test_capabilities_declare_tilted_approaches(backend: MujocoBackend) -> None:
    caps = backend.capabilities
    assert caps.approach == "any"
    assert 0.0 < caps.max_tilt < math.pi / 2


def test_reachable_answers_from_the_arm_and_moves_nothing(backend: MujocoBackend) -> None:
    backend.load_task(OneCube(), seed=0)
    before = _snapshot(backend)
    far = [0.84, 0.1, 0.08]
    assert backend.reachable([0.45, 0.0, 0.1]).reachable
    down = backend.reachable(far)
    assert not down.reachable and down.reason
    tilted = backend.reachable(far, yaw=0.3, approach=_lean(far, 35.0))
    assert tilted.reachable, tilted.reason
    beyond = backend.reachable([1.2, 0.0, 0.1], approach=_lean([1.2, 0.0, 0.1], 40.0))
    assert not beyond.reachable and "reach" in (beyond.reason or "")
    _assert_unchanged(backend, before)
    for bad in ({"approach": (0.0, 0.0, -2.0)}, {"approach": (1.0, 0.0, 0.0)}, {"yaw": "x"}):
        with pytest.raises(InvalidInputError):
            backend.reachable([0.5, 0.0, 0.1], **bad)  # type: ignore[arg-type]
    _assert_unchanged(backend, before)


def test_tilted_move_takes_the_approach_and_refusals_leave_state(backend: MujocoBackend) -> None:
    backend.load_task(OneCube(), seed=0)
    before = _snapshot(backend)
    with pytest.raises(InvalidInputError, match="tilted"):
        backend.move_to_position([0.5, 0.0, 0.1], approach=_lean([0.5, 0.0, 0.1], 80.0))
    with pytest.raises(WorkspaceError, match="out of reach"):
        backend.move_to_position([1.2, 0.0, 0.1], approach=_lean([1.2, 0.0, 0.1], 40.0))
    _assert_unchanged(backend, before)
    goal = [0.84, 0.1, 0.08]
    approach = _lean(goal, 35.0)
    result = backend.move_to_position(goal, yaw=0.3, approach=approach)
    assert result.success, result.reason
    state = backend.get_state()
    np.testing.assert_allclose(state.tool_rotation[:, 2], approach, atol=0.02)
    finger_axis = state.tool_rotation[:, 0]
    assert abs(finger_axis @ np.array(approach)) < 0.03
    yaw_error = (state.tool_yaw - 0.3 + math.pi / 2) % math.pi - math.pi / 2
    assert abs(yaw_error) < 0.02
    np.testing.assert_allclose(state.tool_position, goal, atol=0.003)


def test_the_ik_library_loads_when_a_task_is_laid_out_not_when_a_backend_is_made() -> None:
    """A server that makes its backend at start answers its first calls without waiting for
    the IK library (mink and its QP solvers), which the first task's controller loads."""
    import subprocess
    import sys

    script = (
        "import sys\n"
        "from hammr.sim import MujocoBackend\n"
        "b = MujocoBackend(render=False)\n"
        "print('mink.solve_ik' in sys.modules)\n"
        "b.load_task('reach_target', seed=1)\n"
        "print('mink.solve_ik' in sys.modules)\n"
    )
    out = subprocess.run(
        [sys.executable, "-c", script], capture_output=True, text=True, check=True, timeout=300
    ).stdout.split()
    assert out == ["False", "True"]
