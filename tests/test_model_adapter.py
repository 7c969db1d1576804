"""Another MJCF of the robot, adapted with MjSpec: our model through the adapter, the variants of
``humam_legged.evaluation.sim2sim`` with the shipped policy walking on them, and the one-line errors of bad model
files."""

import dataclasses
import subprocess
import sys
from pathlib import Path

import mujoco
import numpy as np
import pytest

from envs.config import SimConfig
from envs.robot.adapter import ModelFileError, adapt_spec
from envs.robot.model import load_model
from envs.robot.spec import load_robot
from envs.task.episodes import EpisodeSampler
from humam_legged.evaluation.sim2sim import VARIANTS, variant_spec, write_variant
from humam_legged.policy.deploy import OnnxPolicy, rollout

JVRC = load_robot("jvrc1")
KP, KD, LEG_JOINTS, MJCF_PATH = JVRC.kp, JVRC.kd, JVRC.leg_joints, JVRC.mjcf

ROOT = Path(__file__).resolve().parent.parent
MAMBA = ROOT / "resources" / "policies" / "mamba" / "policy.onnx"


def adapted(path, **kwargs) -> mujoco.MjModel:
    return adapt_spec(path, load_robot(), 0.001, log=lambda message: None, **kwargs).compile()


def test_our_own_model_passes_through_the_adapter_unchanged():
    ours, theirs = load_model(), adapted(MJCF_PATH)
    assert (theirs.nq, theirs.nv, theirs.nu, theirs.nsensordata) == (ours.nq, ours.nv, ours.nu, ours.nsensordata)
    assert [theirs.sensor(i).name for i in range(theirs.nsensor)] == [ours.sensor(i).name for i in range(ours.nsensor)]
    assert [theirs.joint(i).name for i in range(1, theirs.njnt)] == list(LEG_JOINTS)
    np.testing.assert_allclose(theirs.body_mass, ours.body_mass)
    np.testing.assert_allclose(theirs.body_inertia, ours.body_inertia, rtol=1e-6)
    np.testing.assert_allclose(theirs.actuator_gainprm[:, 0], KP)
    np.testing.assert_allclose(theirs.actuator_biasprm[:, 1:3], np.stack([-KP, -KD], axis=1))
    for site in ("R_SOLE", "L_SOLE", "head", "imu"):
        np.testing.assert_allclose(theirs.site(site).pos, ours.site(site).pos)
    # the start pose rests on the ground (ours starts 8.5 mm above it)
    data = mujoco.MjData(theirs)
    mujoco.mj_resetDataKeyframe(theirs, data, theirs.key("half_sitting").id)
    mujoco.mj_kinematics(theirs, data)
    assert data.site_xpos[theirs.site("R_SOLE").id, 2] == pytest.approx(0.0, abs=1e-9)


def test_h1s_own_model_keeps_its_motor_torque_limits_through_the_adapter():
    """H1's MJCF limits each leg motor's torque (``forcerange``) under a default class with ``forcelimited``: the
    adapter's servos (the spec's gains) keep each joint's limit, so the adapted model, which the robustness sweeps
    and sim2sim run, compiles and is the native model's servos."""
    h1 = load_robot("h1")
    ours = load_model(SimConfig(robot="h1"))
    theirs = adapt_spec(h1.mjcf, h1, 0.001, log=lambda message: None).compile()
    np.testing.assert_allclose(theirs.actuator_forcerange, ours.actuator_forcerange)
    assert theirs.actuator_forcerange[:, 1].tolist() == [200, 200, 200, 300, 40] * 2
    np.testing.assert_allclose(theirs.actuator_gainprm[:, 0], h1.kp)
    np.testing.assert_allclose(theirs.actuator_biasprm[:, 1:3], np.stack([-h1.kp, -h1.kd], axis=1))


def test_locking_folds_each_joint_at_its_pose_into_the_links(tmp_path):
    # the variant's arm bodies lost their welded rotation; locking their joints at the default pose restores it
    variant = write_variant("extra_joints", tmp_path)
    ours, locked = load_model(), adapted(variant)
    assert locked.nq == 19 and locked.nbody == ours.nbody  # every locked link fused into the pelvis, as in ours
    np.testing.assert_allclose(locked.body_ipos, ours.body_ipos, atol=1e-6)
    np.testing.assert_allclose(locked.body_inertia, ours.body_inertia, rtol=1e-5, atol=1e-7)
    unlocked = adapted(variant, lock_pose={})  # every joint locked at zero instead
    assert np.abs(unlocked.body_ipos - ours.body_ipos).max() > 1e-3


def test_soles_come_from_the_foot_geometry_when_the_file_has_no_sole_sites(tmp_path):
    model = adapted(write_variant("mesh_soles", tmp_path))
    for side in ("R", "L"):
        np.testing.assert_allclose(model.site(f"{side}_SOLE").pos, [0.029, 0.0, -0.10778], atol=1e-9)
        assert model.geom(f"{side}_FOOT").type == mujoco.mjtGeom.mjGEOM_MESH
    width = model.geom_aabb[model.geom("R_FOOT").id, 4]
    assert width == pytest.approx(0.05 * 0.84)


@pytest.mark.parametrize("variant", list(VARIANTS))
def test_the_shipped_policy_walks_on_every_variant(tmp_path, variant):
    sim = SimConfig(model_file=str(write_variant(variant, tmp_path)))
    cfg = OnnxPolicy(str(MAMBA)).env("jvrc_forward").env
    drawn = EpisodeSampler(cfg).draw(np.random.default_rng(0), 1)
    plan, phase, env = drawn.plans[0, : drawn.lengths[0]], int(drawn.phase[0]), dataclasses.replace(cfg, sim=sim)
    trace = rollout(OnnxPolicy(str(MAMBA)), plan, env=env, phase=phase, steps=240)
    assert not trace.fell and trace.targets_reached >= 3, (variant, trace.targets_reached)
    if variant == "pgs_50":
        assert load_model(sim).opt.solver == mujoco.mjtSolver.mjSOL_PGS and load_model(sim).opt.iterations == 50


def test_the_files_own_servos_are_kept_on_request(tmp_path):
    spec = variant_spec("pgs_50")
    for actuator in spec.actuators:
        actuator.set_to_position(kp=2 * actuator.gainprm[0], kv=actuator.biasprm[2] * -1)
    path = tmp_path / "stiff.xml"
    path.write_text(spec.to_xml())
    np.testing.assert_allclose(adapted(path).actuator_gainprm[:, 0], KP)  # the policy's gains by default
    np.testing.assert_allclose(adapted(path, keep_actuators=True).actuator_gainprm[:, 0], 2 * KP)
    for actuator in spec.actuators:
        actuator.set_to_motor()
    path.write_text(spec.to_xml())
    with pytest.raises(ModelFileError, match="R_HIP_P is not a position servo"):
        adapted(path, keep_actuators=True)


def _bad(tmp_path: Path, name: str, edit) -> Path:
    spec = mujoco.MjSpec.from_file(str(MJCF_PATH))
    edit(spec)
    for key in spec.keys:  # its pose no longer fits the joints
        key.qpos, key.ctrl = [], []
    path = tmp_path / f"{name}.xml"
    path.write_text(spec.to_xml())
    return path


def _swap_legs(spec: mujoco.MjSpec) -> None:
    for joint in spec.joints:
        if joint.name[:2] in ("R_", "L_"):
            joint.name = ("L_" if joint.name[0] == "R" else "R_") + joint.name[2:] + "_"
    for joint in spec.joints:
        joint.name = joint.name.rstrip("_")
    for actuator in list(spec.actuators):
        spec.delete(actuator)
    for sensor in list(spec.sensors):
        spec.delete(sensor)


def test_bad_model_files_get_one_line_errors(tmp_path):
    def drop_knee(spec):
        spec.delete(spec.actuator("L_KNEE"))
        spec.delete(spec.joint("L_KNEE"))

    def second_root(spec):
        crate = spec.worldbody.add_body(name="crate", pos=[2, 0, 0.2])
        crate.add_freejoint()
        crate.add_geom(type=mujoco.mjtGeom.mjGEOM_BOX, size=[0.1, 0.1, 0.1])

    text = tmp_path / "notes.xml"
    text.write_text("these are not the droids\n")
    cases = [
        (_bad(tmp_path, "no_knee", drop_knee), "lacks leg joint(s) L_KNEE"),
        (_bad(tmp_path, "two_roots", second_root), "has 2 free joints"),
        (_bad(tmp_path, "swapped", _swap_legs), "the leg joints come in the order L_HIP_P"),
        (text, "is not a valid MJCF model"),
        (tmp_path / "missing.xml", "model file not found"),
    ]
    for path, message in cases:
        with pytest.raises(ModelFileError, match=message.replace("(", r"\(").replace(")", r"\)")) as err:
            adapted(path)
        assert "\n" not in str(err.value) and str(path) in str(err.value)
    # from the command line: exit code 2 and one line
    for script in ("play.py", "evaluate.py"):
        command = [sys.executable, str(ROOT / "scripts" / script)]
        command += ["--pretrained"] if script == "play.py" else [str(MAMBA), "--tasks", "jvrc_forward"]
        result = subprocess.run([*command, "--model", str(cases[0][0])], capture_output=True, text=True, timeout=300)
        assert result.returncode == 2, result.stderr
        assert "lacks leg joint(s) L_KNEE" in result.stderr and len(result.stderr.strip().splitlines()) == 1


def test_a_missing_floor_is_added_with_a_note(tmp_path):
    notes = []
    model = adapt_spec(write_variant("no_floor", tmp_path), load_robot(), 0.001, log=notes.append).compile()
    assert model.geom("floor").type == mujoco.mjtGeom.mjGEOM_PLANE
    assert len(notes) == 1 and "no ground plane" in notes[0]


def test_sim2sim_report_and_evaluate_on_a_user_model(tmp_path):
    variant = write_variant("mass_plus_10", tmp_path / "user")
    command = [sys.executable, str(ROOT / "scripts" / "sim2sim.py"), "--policies", str(MAMBA), "--variants", "pgs_50"]
    command += ["--extra-model", str(variant), "--tasks", "jvrc_forward", "--steps", "40", "--num-envs", "2"]
    result = subprocess.run([*command, "--output", str(tmp_path / "s2s")], capture_output=True, text=True, timeout=600)
    assert result.returncode == 0, result.stdout + result.stderr
    report = (tmp_path / "s2s" / "report.md").read_text()
    for model in ("ours", "pgs_50", "mass_plus_10"):
        assert f"| {model} | mamba | jvrc_forward |" in report
    assert (tmp_path / "s2s" / "models" / "pgs_50.xml").is_file()
    command = [sys.executable, str(ROOT / "scripts" / "evaluate.py"), str(MAMBA), "--tasks", "jvrc_forward"]
    command += ["--steps", "40", "--num-envs", "2", "--model", str(variant), "--output", str(tmp_path / "eval")]
    result = subprocess.run(command, capture_output=True, text=True, timeout=600)
    assert result.returncode == 0, result.stdout + result.stderr
    assert f"model `{variant}` (adapted)" in (tmp_path / "eval" / "report.md").read_text()


def test_slide_joints_keep_the_body_frame_and_kept_servos_keep_their_torque_limit(tmp_path):
    # edited as text, so the arm body keeps its euler orientation and the servos their "auto" force limit
    text = MJCF_PATH.read_text()
    body = '<body name="R_SHOULDER_R_S" euler="-0.17 0 0">'
    assert body in text
    text = text.replace(body, body + '<joint name="R_SHOULDER_SLIDE" type="slide" axis="0 0 1" range="-0.1 0.1"/>')
    text = text.replace('kv="20"/>', 'kv="20" forcerange="-150 150"/>')
    path = tmp_path / "slide.xml"
    path.write_text(text)
    ours, locked = load_model(), adapted(path, keep_actuators=True)
    np.testing.assert_allclose(locked.body_ipos, ours.body_ipos, atol=1e-6)  # the rotated arm stays rotated
    np.testing.assert_allclose(locked.body_inertia, ours.body_inertia, rtol=1e-5, atol=1e-7)
    hips = [LEG_JOINTS.index(j) for j in ("R_HIP_P", "R_HIP_R", "R_HIP_Y", "L_HIP_P", "L_HIP_R", "L_HIP_Y")]
    assert locked.actuator_forcelimited[hips].all() and np.allclose(locked.actuator_forcerange[hips], [-150, 150])
