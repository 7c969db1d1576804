"""Our JVRC-1 MJCF: mass, joint order and figures, keyframe, contact with the floor, PD actuators, rates."""

import mujoco
import numpy as np
import pytest

from envs.config import SimConfig
from envs.robot.model import load_model, robot_mass
from envs.robot.spec import load_robot

JVRC = load_robot("jvrc1")
HALF_SITTING, KP, KD, LEG_JOINTS = JVRC.nominal_pose, JVRC.kp, JVRC.kd, JVRC.leg_joints


@pytest.fixture(scope="module")
def model():
    return load_model()


def test_mass_is_62_4_kg(model):
    assert mujoco.mj_getTotalmass(model) == pytest.approx(62.4, abs=1e-6)
    assert robot_mass(model, JVRC) == pytest.approx(62.4, abs=1e-6)


def test_joint_and_actuator_order(model):
    hinge_names = [model.joint(i).name for i in range(1, model.njnt)]
    assert hinge_names == list(LEG_JOINTS)
    assert [model.actuator(i).name for i in range(model.nu)] == list(LEG_JOINTS)
    assert model.nq == 19 and model.nv == 18 and model.nu == 12
    assert model.jnt_type[0] == mujoco.mjtJoint.mjJNT_FREE


@pytest.mark.parametrize(
    "joint, low, high, armature",
    [
        ("R_HIP_P", -2.0944, 0.785398, 0.1925),
        ("R_HIP_R", -0.785398, 0.349066, 0.1813),
        ("L_HIP_R", -0.349066, 0.785398, 0.1813),
        ("L_HIP_Y", -0.785398, 0.523599, 0.1237),
        ("R_KNEE", 0.0, 2.61799, 0.1305),
        ("L_ANKLE_R", -0.785398, 0.610865, 0.0653),
        ("R_ANKLE_P", -1.48353, 0.959931, 0.1337),
    ],
)
def test_joint_figures(model, joint, low, high, armature):
    j = model.joint(joint)
    np.testing.assert_allclose(j.range, [low, high], atol=1e-6)
    assert model.dof_armature[j.dofadr[0]] == pytest.approx(armature)
    assert model.dof_damping[j.dofadr[0]] == pytest.approx(0.2)


def test_pd_gains(model):
    np.testing.assert_allclose(model.actuator_gainprm[:, 0], KP)
    np.testing.assert_allclose(model.actuator_biasprm[:, 1], -KP)
    np.testing.assert_allclose(model.actuator_biasprm[:, 2], -KD)


def test_half_sitting_keyframe_puts_feet_on_the_ground(model):
    key = model.key("half_sitting")
    assert key.qpos[2] == pytest.approx(load_robot().nominal_height)
    np.testing.assert_allclose(key.qpos[7:], HALF_SITTING, atol=1e-6)
    np.testing.assert_allclose(key.ctrl, HALF_SITTING, atol=1e-6)
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, key.id)
    mujoco.mj_forward(model, data)
    for site in ("R_SOLE", "L_SOLE"):
        assert 0.0 <= data.site(site).xpos[2] < 0.01  # soles start within 1 cm of the floor
    mujoco.mj_step(model, data, 150)
    grf = [np.linalg.norm(data.sensor(s).data[1:]) for s in ("R_foot_grf", "L_foot_grf")]
    assert all(data.sensor(s).data[0] > 0 for s in ("R_foot_grf", "L_foot_grf"))
    assert sum(grf) == pytest.approx(62.4 * 9.81, rel=0.2)
    assert data.sensor("leg_leg").data[0] == 0


def test_position_actuators_reach_targets(model):
    model = load_model()
    model.opt.gravity[:] = 0.0
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, 0)
    data.qpos[2] = 2.0  # float free of the floor
    target = HALF_SITTING + np.array([0.1, -0.05, 0.05, 0.2, 0.05, 0.1] * 2)
    data.ctrl[:] = target
    mujoco.mj_step(model, data, 3000)
    np.testing.assert_allclose(data.qpos[7:], target, atol=5e-3)


def test_upper_body_does_not_collide(model):
    for g in range(model.ngeom):
        name = model.geom(g).name
        colliding = model.geom_contype[g] or model.geom_conaffinity[g]
        if colliding:
            assert name in {"floor", "R_FOOT", "L_FOOT", "R_THIGH", "L_THIGH", "R_SHANK", "L_SHANK"}, name


def test_rates_must_have_an_integer_ratio():
    assert load_model(SimConfig(physics_dt=0.0025, control_dt=0.025)).opt.timestep == 0.0025
    with pytest.raises(ValueError, match="integer multiple"):
        load_model(SimConfig(physics_dt=0.002, control_dt=0.025))
