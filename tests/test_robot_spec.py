"""A robot is its spec: JVRC-1 with every joint, body, site, geom, sensor, actuator and keyframe renamed, and a
spec that says so, runs bit for bit as the original (so no code path names a JVRC-1 element); bad specs fail in
one line."""

import ast
import dataclasses
import re
from pathlib import Path

import mujoco
import numpy as np
import pytest
import torch
import yaml

import envs
from envs.config import SimConfig
from envs.robot.model import load_model
from envs.robot.spec import RobotSpecError, load_robot, spec_path
from envs.task.episodes import EpisodeSampler
from humam_legged.policy.deploy import OnnxPolicy, rollout

ROOT = Path(__file__).resolve().parent.parent
MAMBA = ROOT / "resources" / "policies" / "mamba" / "policy.onnx"
PREFIX = "x_"
RENAMED_TAGS = {
    "body", "joint", "freejoint", "site", "geom", "position", "motor", "key",
    "framequat", "gyro", "framepos", "framelinvel", "contact",
}  # fmt: skip
REFERENCES = {"joint", "objname", "site", "geom1", "geom2", "body1", "body2", "subtree1", "subtree2", "target"}
TAG = re.compile(r"<(\w+)\b([^>]*)>")
ATTRIBUTE = re.compile(r'(\w+)="([^"]*)"')


def _renamed_mjcf(text: str) -> str:
    """The MJCF with ``PREFIX`` before every element name of ``RENAMED_TAGS`` and every reference to one."""
    names = {
        value
        for tag, attributes in TAG.findall(text)
        if tag in RENAMED_TAGS
        for key, value in ATTRIBUTE.findall(attributes)
        if key == "name"
    }

    def attribute(match: re.Match, tag: str) -> str:
        key, value = match.groups()
        renamed = (key == "name" and tag in RENAMED_TAGS) or (key in REFERENCES and value in names)
        return f'{key}="{PREFIX}{value}"' if renamed else match.group(0)

    def element(match: re.Match) -> str:
        tag = match.group(1)
        return f"<{tag}" + ATTRIBUTE.sub(lambda m: attribute(m, tag), match.group(2)) + ">"

    return TAG.sub(element, text)


def _renamed_spec(data: dict) -> dict:
    """The spec file's data with ``PREFIX`` before every name it holds."""

    def x(value):
        return [x(v) for v in value] if isinstance(value, list) else PREFIX + value

    out = dict(data)
    for key in (
        "keyframe", "leg_joints", "mirror_joints", "pelvis", "imu_site", "head_site", "sole_sites", "foot_geoms",
        "floor_geom",
    ):  # fmt: skip
        out[key] = x(data[key])
    out["sensors"] = {role: x(name) for role, name in data["sensors"].items()}
    out["locked_joints"] = {x(name): {**j, "body": x(j["body"])} for name, j in data["locked_joints"].items()}
    out["mjcf"] = "renamed.xml"
    out["plans"] = {role: str(path) for role, path in load_robot("jvrc1").plans.items()}  # the same files
    return out


@pytest.fixture(scope="module")
def renamed(tmp_path_factory) -> Path:
    """A robot folder: JVRC-1's MJCF and spec with every name prefixed."""
    folder = tmp_path_factory.mktemp("renamed_jvrc1")
    original = load_robot("jvrc1")
    (folder / "renamed.xml").write_text(_renamed_mjcf(original.mjcf.read_text()))
    data = _renamed_spec(yaml.safe_load(spec_path("jvrc1").read_text()))
    (folder / "robot.yaml").write_text(yaml.safe_dump(data, sort_keys=False))
    return folder


def _names(model: mujoco.MjModel, kind: str) -> set[str]:
    count = {"body": "nbody", "joint": "njnt", "site": "nsite", "geom": "ngeom", "sensor": "nsensor"}
    count |= {"actuator": "nu", "key": "nkey"}
    return {getattr(model, kind)(i).name for i in range(getattr(model, count[kind]))} - {"world", ""}


def test_the_renamed_copy_shares_no_name_with_jvrc1(renamed):
    ours, theirs = load_model(), load_model(SimConfig(robot=str(renamed)))
    for kind in ("body", "joint", "site", "geom", "sensor", "actuator", "key"):
        old, new = _names(ours, kind), _names(theirs, kind)
        assert old and new == {PREFIX + n for n in old}, kind


@pytest.mark.parametrize(
    ("task", "overrides"),
    [("jvrc_curved", {}), ("jvrc_mixed", {"critic_privileged": True}), ("jvrc_standing", {})],
)
def test_the_renamed_robot_steps_bit_for_bit_as_jvrc1(renamed, task, overrides):
    pair = [envs.make(task, num_envs=4, seed=11, **overrides, **robot) for robot in ({}, {"sim.robot": str(renamed)})]
    assert all(env.cfg.domain_rand.enabled for env in pair)
    generator = torch.Generator().manual_seed(5)
    for _ in range(60):
        action = 0.3 * torch.randn(4, 12, generator=generator)
        (obs_a, rew_a, done_a, _), (obs_b, rew_b, done_b, _) = (env.step(action) for env in pair)
        for group in ("policy", "critic"):
            assert np.array_equal(obs_a[group].numpy(), obs_b[group].numpy())
        assert np.array_equal(rew_a.numpy(), rew_b.numpy()) and np.array_equal(done_a.numpy(), done_b.numpy())
    assert np.array_equal(pair[0].qpos, pair[1].qpos) and pair[0].mass == pair[1].mass


def test_the_renamed_robot_deploys_and_adapts_bit_for_bit(renamed):
    policy = OnnxPolicy(str(MAMBA))
    plan = np.array([[0.0, -0.096, 0.0, 0.0], [0.25, 0.12, 0.0, 0.0], [0.5, -0.12, 0.0, 0.0], [0.75, 0.12, 0, 0]])
    own_env, spec = policy.env().env, load_robot(renamed)
    ours = own_env.sim
    for adapted in (False, True):  # each robot's own model, then its MJCF through the model adapter
        sims = [
            dataclasses.replace(ours, model_file=str(load_robot().mjcf) if adapted else ""),
            dataclasses.replace(ours, robot=str(renamed), model_file=str(spec.mjcf) if adapted else ""),
        ]
        a, b = (rollout(policy, plan, steps=80, env=dataclasses.replace(own_env, sim=sim)) for sim in sims)
        for name in ("qpos", "torque", "action", "sole", "grf", "terms", "reward"):
            assert np.array_equal(getattr(a, name), getattr(b, name)), (adapted, name)
        assert a.fell == b.fell and a.targets_reached == b.targets_reached


def test_a_jvrc1_name_left_in_code_would_break_the_renamed_robot():
    # the renamed test can only catch names that code looks up; this one catches names written anywhere in code
    spec = load_robot()
    text = spec.mjcf.read_text()
    names = {value for _, attrs in TAG.findall(text) for key, value in ATTRIBUTE.findall(attrs) if key == "name"}
    jvrc_names = {n for n in names if any(c.isupper() for c in n)}  # its own naming: PELVIS_S, R_SOLE, L_sole_pos
    assert {"PELVIS_S", "R_HIP_P", "R_SOLE", "R_FOOT", "R_sole_pos"} <= jvrc_names
    found = []
    for path in [*(ROOT / "envs").rglob("*.py"), *(ROOT / "humam_legged").rglob("*.py")]:
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.Constant) and isinstance(node.value, str) and node.value in jvrc_names:
                found.append(f"{path.relative_to(ROOT)}:{node.lineno} {node.value}")
    assert not found, found


def test_bad_specs_fail_in_one_line(tmp_path):
    with pytest.raises(RobotSpecError, match="robot spec not found: .*known robots: h1, jvrc1"):
        load_robot("no_such_robot")
    data = yaml.safe_load(spec_path("jvrc1").read_text())
    cases = {
        "short_kp": ({**data, "kp": data["kp"][:5]}, "kp needs 12 values"),
        "bad_mirror": ({**data, "mirror_signs": [-1] + [1] * 11}, "not an involution"),
        "unknown_key": ({**data, "gains": 1}, r"unknown keys \['gains'\]"),
    }
    for name, (content, message) in cases.items():
        path = tmp_path / f"{name}.yaml"
        path.write_text(yaml.safe_dump(content))
        with pytest.raises(RobotSpecError, match=message) as err:
            load_robot(path)
        assert str(path) in str(err.value) and "\n" not in str(err.value)
    with pytest.raises(RobotSpecError):
        envs.make("jvrc_forward", num_envs=1, **{"sim.robot": str(tmp_path / "short_kp.yaml")})
    assert SimConfig().robot == "jvrc1"


def test_heights_and_step_sizes_default_to_the_robots_and_a_config_value_wins(tmp_path):
    data = yaml.safe_load(spec_path("jvrc1").read_text())
    data = {**data, "mjcf": str(load_robot().mjcf), "standing_height": 0.9, "steps": {**data["steps"], "spread": 0.2}}
    (tmp_path / "robot.yaml").write_text(yaml.safe_dump(data))
    env = envs.make("jvrc_forward", num_envs=2, **{"sim.robot": str(tmp_path)})
    assert env.cfg.rewards.target_height == 0.9 and env.cfg.footsteps.spread == 0.2
    drawn = EpisodeSampler(env.cfg).draw(np.random.default_rng(0), 4)  # plans in the start frame
    assert np.array_equal(np.abs(drawn.plans[:, 1:, 1]), np.full((4, drawn.plans.shape[1] - 1), 0.2))
    assert np.array_equal(np.abs(drawn.plans[:, 0, 1]), np.full(4, 0.096))  # the stance foot
    env = envs.make("jvrc_forward", num_envs=1, **{"sim.robot": str(tmp_path), "rewards.target_height": "0.7"})
    assert env.cfg.rewards.target_height == 0.7 and envs.make_config("jvrc_forward").rewards.target_height is None


def test_jvrc1_and_h1_envs_step_side_by_side_in_one_process():
    """Two robots of 12 and 10 leg joints: each env is sized from its own spec, and neither changes the other."""
    from humam_legged.rl.symmetry import mirror_augmentation

    before = envs.make("jvrc_forward", 3, seed=4, domain_rand={"enabled": False})
    made = {robot: envs.make("jvrc_mixed", 3, seed=4, sim={"robot": robot}) for robot in ("jvrc1", "h1")}
    widths = {robot: (env.get_observations()["policy"].shape[1], env.num_actions) for robot, env in made.items()}
    assert widths == {"jvrc1": (39, 12), "h1": (35, 10)}
    assert (made["jvrc1"].mass, made["h1"].mass) == (62.4, 51.437)
    assert made["h1"].layout.robot.name == "h1" and made["jvrc1"].layout.robot.name == "jvrc1"
    for _ in range(20):  # interleaved
        for env in made.values():
            obs, reward, _, _ = env.step(0.05 * torch.randn(3, env.num_actions))
            assert torch.isfinite(reward).all() and obs["policy"].shape[1] == widths[env.layout.robot.name][0]
    h1 = made["h1"]
    obs_aug, act_aug = mirror_augmentation(h1, h1.get_observations(), torch.zeros(3, 10))
    assert obs_aug["policy"].shape == (6, 35) and act_aug.shape == (6, 10)
    # JVRC-1's env after an H1 env was built steps as one built before it
    after = envs.make("jvrc_forward", 3, seed=4, domain_rand={"enabled": False})
    for _ in range(5):
        a, b = before.step(torch.zeros(3, 12))[0]["policy"], after.step(torch.zeros(3, 12))[0]["policy"]
        assert torch.equal(a, b)


def test_a_third_biped_is_a_folder_and_no_code(tmp_path):
    """A spec in a temporary folder (H1's figures under another name, plans and all) trains, exports and deploys:
    nothing in the code knows it."""
    from tiny import train_tiny

    from humam_legged.policy.metadata import export_run

    h1 = load_robot("h1")
    folder = tmp_path / "biped3"
    folder.mkdir()
    data = yaml.safe_load(spec_path("h1").read_text())
    data.update(name="biped3", mjcf=str(h1.mjcf), plans={role: str(path) for role, path in h1.plans.items()})
    (folder / "robot.yaml").write_text(yaml.safe_dump(data, sort_keys=False))
    robot = load_robot(folder)
    assert robot.name == "biped3" and robot.num_joints == 10
    run = tmp_path / "run"
    train_tiny(run, "mamba", overrides={"env.sim.robot": str(folder)})
    onnx_path = run / "policy.onnx"
    report = export_run(run, onnx_path)
    assert report["max_abs_err_batch1"] <= 1e-5
    policy = OnnxPolicy(str(onnx_path))
    assert policy.robot.name == "biped3" and policy.metadata["robot"] == "biped3"
    assert policy.session.get_inputs()[0].shape[-1] == 35
    trace = rollout(policy, np.array([[0.0, -0.203, 0.0, 0.0], [0.25, 0.2, 0.0, 0.0]]), steps=10)
    assert trace.action.shape == (len(trace.action), 10)
    with pytest.raises(ValueError, match="is a biped3 policy; it cannot run jvrc1"):
        rollout(policy, np.zeros((2, 4)), env=envs.make_config("jvrc_forward"), steps=1)
