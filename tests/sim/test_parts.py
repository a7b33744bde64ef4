"""Scene objects as data: a Body compiles through MjSpec into what it says."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from hammr.sim import scene
from hammr.sim.parts import Body, Geom, Joint
from hammr.sim.tasks import Layout


def _model(*bodies: Body) -> mujoco.MjModel:
    return scene.build_model(Layout(bodies=bodies), scene_dressing=False)


def test_body_geoms_joints_and_children_compile_as_given() -> None:
    cap = Body(
        "cap",
        (0.0, 0.0, 0.03),
        gravcomp=1.0,
        joints=(Joint("slide", "slide", range=(-0.007, 0.003), stiffness=250.0, damping=3.0),),
        geoms=(Geom("cap_geom", "cylinder", (0.028, 0.01, 0.0), (1, 0, 0, 1), mass=0.02),),
    )
    base = Body(
        "base",
        (0.1, 0.2, 0.8),
        (0.9238795, 0.0, 0.0, 0.3826834),
        geoms=(Geom("base_geom", "box", (0.05, 0.05, 0.01), (0, 0, 1, 1)),),
        children=(cap,),
    )
    marker = Body(
        "marker",
        (0.0, 0.0, 1.0),
        geoms=(Geom("marker_geom", "sphere", (0.04, 0.0, 0.0), (1, 1, 1, 0.3), collide=False),),
    )
    free = Body(
        "cube",
        (0.2, 0.0, 0.78),
        joints=(Joint("cube_free"),),
        geoms=(Geom("cube_geom", "box", (0.02,) * 3, mass=0.1),),
    )
    model = _model(base, marker, free)
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    np.testing.assert_allclose(data.xpos[model.body("base").id], (0.1, 0.2, 0.8))
    assert model.body("cap").parentid == model.body("base").id
    assert model.body_gravcomp[model.body("cap").id] == 1.0
    j = model.joint("slide")
    assert model.jnt_type[j.id] == mujoco.mjtJoint.mjJNT_SLIDE
    assert model.jnt_limited[j.id] and tuple(model.jnt_range[j.id]) == pytest.approx(
        (-0.007, 0.003)
    )
    assert model.jnt_stiffness[j.id] == pytest.approx(250.0)
    assert model.dof_damping[model.jnt_dofadr[j.id]] == pytest.approx(3.0)
    g = model.geom("cap_geom").id
    assert model.geom_type[g] == mujoco.mjtGeom.mjGEOM_CYLINDER
    np.testing.assert_allclose(model.geom_size[g][:2], (0.028, 0.01))
    assert model.body_mass[model.body("cap").id] == pytest.approx(0.02)
    # collidable geoms carry the grasp contact settings; markers collide with nothing
    assert model.geom_condim[g] == 4
    np.testing.assert_allclose(model.geom_solref[g], (0.01, 1.0))
    np.testing.assert_allclose(model.geom_solimp[g][:3], (0.95, 0.99, 0.001))
    np.testing.assert_allclose(model.geom_friction[g], (1.0, 0.005, 0.0001))
    m = model.geom("marker_geom").id
    assert model.geom_contype[m] == 0 and model.geom_conaffinity[m] == 0
    assert model.geom_rgba[m][3] == pytest.approx(0.3)
    assert model.jnt_type[model.joint("cube_free").id] == mujoco.mjtJoint.mjJNT_FREE
    assert model.body_mass[model.body("cube").id] == pytest.approx(0.1)


def test_find_descends_into_children() -> None:
    child = Body("child", (0.0, 0.0, 0.1))
    parent = Body("parent", (0.0, 0.0, 1.0), children=(child,))
    assert parent.find("child") is child and parent.find("parent") is parent
    assert parent.find("nothing") is None


def test_a_layout_that_does_not_compile_raises_value_error() -> None:
    twice = Body("twice", (0.0, 0.0, 1.0))
    with pytest.raises(ValueError):
        _model(twice, twice)
