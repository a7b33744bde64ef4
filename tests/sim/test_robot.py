"""The Panda MJCF: kinematic chain, limits, gains, gravity compensation, coupled fingers."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from hammr.sim import robot, scene
from hammr.sim.backend import MujocoBackend
from hammr.sim.randomize import Randomizer
from hammr.sim.tasks.pick_and_lift import PickAndLift
from hammr.sim.world import SimWorld


@pytest.fixture()
def sim() -> tuple[mujoco.MjModel, mujoco.MjData]:
    model = scene.build_model(None, scene_dressing=False)
    data = mujoco.MjData(model)
    return model, data


def _home(model: mujoco.MjModel, data: mujoco.MjData) -> None:
    for joint, q in zip(robot.ARM_JOINTS, robot.HOME_ARM_QPOS, strict=True):
        data.qpos[model.joint(joint).qposadr[0]] = q
        data.ctrl[model.actuator(f"{joint}_servo").id] = q
    for joint in robot.FINGER_JOINTS:
        data.qpos[model.joint(joint).qposadr[0]] = robot.GRIPPER_OPEN
    data.ctrl[model.actuator(robot.GRIPPER_ACTUATOR).id] = robot.GRIPPER_OPEN
    mujoco.mj_forward(model, data)


def test_joint_ranges_and_gains(sim: tuple[mujoco.MjModel, mujoco.MjData]) -> None:
    model, _ = sim
    kp = [4500, 4500, 3500, 3500, 2000, 2000, 2000]
    force = [87, 87, 87, 87, 12, 12, 12]
    for i, joint in enumerate(robot.ARM_JOINTS):
        j = model.joint(joint)
        assert model.jnt_type[j.id] == mujoco.mjtJoint.mjJNT_HINGE
        np.testing.assert_allclose(
            model.jnt_range[j.id], [robot.JOINT_LOWER[i], robot.JOINT_UPPER[i]]
        )
        assert model.dof_armature[j.dofadr[0]] == pytest.approx(0.1)
        assert model.dof_damping[j.dofadr[0]] == pytest.approx(1.0)
        a = model.actuator(f"{joint}_servo").id
        assert model.actuator_gainprm[a, 0] == kp[i]
        assert (
            model.actuator_biasprm[a, 1] == -kp[i] and model.actuator_biasprm[a, 2] == -kp[i] / 10
        )
        np.testing.assert_allclose(model.actuator_forcerange[a], [-force[i], force[i]])
    g = model.actuator(robot.GRIPPER_ACTUATOR).id
    assert model.actuator_gainprm[g, 0] == 800
    assert model.actuator_biastype[g] == mujoco.mjtBias.mjBIAS_AFFINE
    for body in robot.ROBOT_BODIES[1:]:
        assert model.body_gravcomp[model.body(body).id] == 1.0
    masses = [model.body_mass[model.body(f"panda_link{i}").id] for i in range(8)]
    np.testing.assert_allclose(
        masses, [0.629769, 4.970684, 0.646926, 3.228604, 3.587895, 1.225946, 1.666555, 0.735522]
    )


def test_home_kinematics(sim: tuple[mujoco.MjModel, mujoco.MjData]) -> None:
    model, data = sim
    _home(model, data)
    hand = data.xpos[model.body(robot.HAND_BODY).id] - scene.ROBOT_BASE_POS
    assert hand[0] == pytest.approx(0.55, abs=0.01) and hand[2] == pytest.approx(0.62, abs=0.01)
    tcp = data.site_xpos[model.site(robot.TCP_SITE).id]
    np.testing.assert_allclose(
        np.linalg.norm(tcp - (hand + scene.ROBOT_BASE_POS)), robot.TCP_OFFSET
    )
    R = data.site_xmat[model.site(robot.TCP_SITE).id].reshape(3, 3)
    np.testing.assert_allclose(R[:, 2], [0, 0, -1], atol=1e-3)  # pointing down
    np.testing.assert_allclose(R[:, 1], [1, 0, 0], atol=1e-3)  # opening axis along base +x
    world = SimWorld(model, data)
    assert world.pad_opening() == pytest.approx(0.08, abs=1e-6)
    # the TCP lies midway between the pads
    pads = [data.geom_xpos[model.geom(g).id] for g in (robot.LEFT_PAD_GEOM, robot.RIGHT_PAD_GEOM)]
    np.testing.assert_allclose((pads[0] + pads[1]) / 2, tcp, atol=1e-9)


def test_gravity_compensation_holds_the_pose(sim: tuple[mujoco.MjModel, mujoco.MjData]) -> None:
    model, data = sim
    _home(model, data)
    site = model.site(robot.TCP_SITE).id
    start = np.array(data.site_xpos[site])
    mujoco.mj_step(model, data, nstep=1000)
    assert np.linalg.norm(data.site_xpos[site] - start) < 5e-4


def test_fingers_are_coupled_and_close(sim: tuple[mujoco.MjModel, mujoco.MjData]) -> None:
    model, data = sim
    _home(model, data)
    data.ctrl[model.actuator(robot.GRIPPER_ACTUATOR).id] = robot.GRIPPER_CLOSED
    adr = [model.joint(j).qposadr[0] for j in robot.FINGER_JOINTS]
    for _ in range(100):
        mujoco.mj_step(model, data, nstep=5)
        assert abs(data.qpos[adr[0]] - data.qpos[adr[1]]) < 1e-3
    assert SimWorld(model, data).pad_opening() < 2e-3
    assert not SimWorld(model, data).holding_anything()


def test_hand_collides_with_world_but_arm_not_with_itself(
    sim: tuple[mujoco.MjModel, mujoco.MjData],
) -> None:
    model, _ = sim
    for name in robot.HAND_COLLISION_GEOMS:
        g = model.geom(name).id
        assert model.geom_conaffinity[g] & 1 and model.geom_contype[g] == 2
    pad = model.geom(robot.LEFT_PAD_GEOM).id
    assert model.geom_friction[pad, 0] == pytest.approx(1.5)
    assert model.geom_condim[pad] == 4
    assert model.opt.cone == mujoco.mjtCone.mjCONE_ELLIPTIC and model.opt.impratio == 10
    assert model.opt.integrator == mujoco.mjtIntegrator.mjINT_IMPLICITFAST


@pytest.mark.parametrize("edge", [0.04, 0.058])
def test_the_hand_holds_still_on_cubes_of_four_to_six_centimetres(edge: float) -> None:
    """Closing on the randomised world's smallest and a large cube: the fingers stop short of
    closed and stay still (a 5.8 cm cube made them chatter before the force limit)."""

    class FixedEdge(Randomizer):
        def cube_size(self, nominal: float) -> float:
            return edge

    class Sized(PickAndLift):
        def sample(self, rng, variation, randomizer=None):  # type: ignore[no-untyped-def]
            return super().sample(rng, variation, FixedEdge(None))

    backend = MujocoBackend(render=False)
    backend.load_task(Sized(), seed=2, variation=0)
    target = backend.ground_truth().objects["target"]
    assert target.size[0] == pytest.approx(edge)
    backend.move_to_position(target.position + np.array([0.0, 0.0, 0.1]), yaw=target.yaw)
    backend.move_to_position(target.position, yaw=target.yaw, speed=0.15)
    result = backend.control_gripper("close")
    assert result.holding
    assert result.opening == pytest.approx(edge, abs=2e-3)
    assert backend.world.gripper_force() <= robot.GRIPPER_FORCE_LIMIT + 1e-6
