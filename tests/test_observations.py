"""The observation table: everything derived from it equals the hand-written layout it replaced, and the docs."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest
import torch

from envs.mdp import observations as obs
from envs.robot.spec import load_robot
from humam_legged.models import normalization
from humam_legged.rl import symmetry

TABLES_DOC = Path(__file__).resolve().parent.parent / "docs" / "observations_and_rewards.md"
JVRC = load_robot("jvrc1")
LAYOUT = obs.observation_layout(JVRC)
HALF_SITTING, LEG_JOINTS, NUM_JOINTS = JVRC.nominal_pose, JVRC.leg_joints, JVRC.num_joints

# The hand-written constants the table replaced, kept once here as the reference.
OLD_HALF_SITTING_LEG = (-0.5236, 0.0, 0.0, 0.8727, 0.0, -0.4189)
OLD_OBS_MEAN = (0.0,) * 5 + OLD_HALF_SITTING_LEG * 2 + (0.0,) * 22
OLD_OBS_STD = (0.2, 0.2) + (1.0,) * 3 + (0.5,) * 12 + (4.0,) * 12 + (1.0,) * 10
OLD_PRIVILEGED_MEAN = (0.0, 0.0, 0.0, 0.8, 0.5, 0.5, 0.9, 0.0, 0.0)
OLD_PRIVILEGED_STD = (0.5, 0.5, 0.5, 0.05, 0.5, 0.5, 0.2, 0.2, 0.2)
OLD_NOISE_STD = np.concatenate([np.full(2, 0.01), np.full(3, 0.05), np.full(12, 0.005), np.full(12, 0.1), np.zeros(10)])
OLD_ACTION_INDEX = [6, 7, 8, 9, 10, 11, 0, 1, 2, 3, 4, 5]
OLD_ACTION_SIGN = [1.0, -1.0, -1.0, 1.0, -1.0, 1.0] * 2
OLD_OBS_INDEX = [0, 1, 2, 3, 4, *range(11, 17), *range(5, 11), *range(23, 29), *range(17, 23), *range(29, 39)]
OLD_OBS_SIGN = (
    [-1.0, 1.0, -1.0, 1.0, -1.0]
    + OLD_ACTION_SIGN * 2
    + [1.0, -1.0, 1.0, -1.0, 1.0, -1.0, 1.0, -1.0, -1.0, -1.0]
)  # fmt: skip
OLD_PRIVILEGED_INDEX = OLD_OBS_INDEX + [39, 40, 41, 42, 44, 43, 45, 46, 47]
OLD_PRIVILEGED_SIGN = OLD_OBS_SIGN + [1.0, -1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, -1.0]


def legs_in_order() -> list[str]:
    """The 12 leg joints as the observation, the action and the README order them: right leg, then left, each
    hip pitch, roll, yaw, knee, ankle roll, pitch."""
    return [f"{side}_{joint}" for side in "RL" for joint in ("HIP_P", "HIP_R", "HIP_Y", "KNEE", "ANKLE_R", "ANKLE_P")]


def test_names_dims_and_token_split():
    legs = legs_in_order()
    names = (
        ("roll", "pitch", "ang_vel_x", "ang_vel_y", "ang_vel_z")
        + tuple(f"q_{j}" for j in legs)
        + tuple(f"qd_{j}" for j in legs)
        + ("t1_x", "t1_y", "t1_z", "t1_yaw", "t2_x", "t2_y", "t2_z", "t2_yaw", "clock_sin", "clock_cos")
    )
    privileged = (
        "lin_vel_x", "lin_vel_y", "lin_vel_z", "pelvis_height", "grf_right", "grf_left", "friction", "push_x", "push_y",
    )  # fmt: skip
    assert names == LAYOUT.obs_names and privileged == LAYOUT.privileged_names
    dims = (LAYOUT.num_obs, LAYOUT.robot_state_dim, LAYOUT.external_state_dim, LAYOUT.num_privileged, NUM_JOINTS)
    assert dims == (39, 29, 10, 9, 12)
    tokens = {"robot": slice(0, 29), "external": slice(29, 39), "privileged": slice(39, 48)}
    assert tokens == LAYOUT.token_slices
    assert LAYOUT.block_slices["joint_pos"] == slice(5, 17) and LAYOUT.block_slices["clock"] == slice(37, 39)
    # its vectors have the length of the blocks they normalize
    assert (len(normalization.obs_mean(LAYOUT)), len(normalization.obs_mean(LAYOUT, privileged=True))) == (39, 48)


def test_a_robot_with_ten_leg_joints_gets_its_own_layout():
    h1 = load_robot("h1")
    layout = obs.observation_layout(h1)
    assert obs.observation_layout("h1") is layout and obs.observation_layout() is LAYOUT  # built once per spec
    assert (layout.num_obs, layout.robot_state_dim, layout.external_state_dim, layout.num_privileged) == (35, 25, 10, 9)
    assert layout.obs_names[5:10] == tuple(f"q_{j}" for j in h1.legs[0])
    np.testing.assert_array_equal(layout.normalization_mean[layout.block_slices["joint_pos"]], h1.nominal_pose)
    assert layout.normalization_mean[layout.block_slices["pelvis_height"]][0] == h1.standing_height
    # its mirror swaps the legs and flips hip yaw and roll (H1 has no ankle roll)
    q = layout.block_slices["joint_pos"]
    assert layout.mirror_index[q].tolist() == [10, 11, 12, 13, 14, 5, 6, 7, 8, 9]
    assert layout.mirror_sign[q].tolist() == [-1.0, -1.0, 1.0, 1.0, 1.0] * 2
    x = torch.randn(4, layout.num_obs + layout.num_privileged)
    assert torch.equal(symmetry.mirror_observations(symmetry.mirror_observations(x, layout), layout), x)
    assert torch.equal(symmetry.mirror_actions(torch.tensor(h1.nominal_pose), layout), torch.tensor(h1.nominal_pose))


def test_noise_and_normalization_equal_the_old_constants():
    np.testing.assert_array_equal(LAYOUT.noise_std, OLD_NOISE_STD)
    std, mean = LAYOUT.normalization_std, LAYOUT.normalization_mean
    assert tuple(std[:39]) == OLD_OBS_STD and tuple(std[39:]) == OLD_PRIVILEGED_STD
    assert tuple(mean[39:]) == OLD_PRIVILEGED_MEAN
    # the joint-position mean is now the exact half-sitting pose instead of a 4-decimal copy: hip pitch -30 deg,
    # knee +50 deg, ankle pitch -24 deg (the README's pose)
    pose = np.radians([-30.0, 0.0, 0.0, 50.0, 0.0, -24.0] * 2)
    np.testing.assert_allclose(HALF_SITTING, pose, rtol=0, atol=1e-15)
    np.testing.assert_allclose(mean[LAYOUT.block_slices["joint_pos"]], pose, rtol=0, atol=1e-15)
    np.testing.assert_array_equal(LEG_JOINTS, legs_in_order())
    diff = np.abs(mean[:39] - np.array(OLD_OBS_MEAN))
    assert diff.max() < 5e-5 and diff[5:17].argmax() == 3  # the knee: 0.8727 for 50 deg = 0.872665 rad
    torch.testing.assert_close(
        normalization.obs_mean(LAYOUT, True), torch.tensor(OLD_OBS_MEAN + OLD_PRIVILEGED_MEAN), atol=5e-5, rtol=0
    )
    assert torch.equal(normalization.obs_std(LAYOUT, True), torch.tensor(OLD_OBS_STD + OLD_PRIVILEGED_STD))


def test_mirror_equals_the_old_hand_written_permutation_and_is_an_involution():
    assert JVRC.mirror_index.tolist() == OLD_ACTION_INDEX and JVRC.mirror_sign.tolist() == OLD_ACTION_SIGN
    assert LAYOUT.mirror_index[:39].tolist() == OLD_OBS_INDEX and LAYOUT.mirror_sign[:39].tolist() == OLD_OBS_SIGN
    assert LAYOUT.mirror_index.tolist() == OLD_PRIVILEGED_INDEX
    assert LAYOUT.mirror_sign.tolist() == OLD_PRIVILEGED_SIGN
    x = torch.randn(16, LAYOUT.num_obs + LAYOUT.num_privileged)
    actions = torch.randn(16, NUM_JOINTS)
    assert torch.equal(symmetry.mirror_actions(actions), actions[:, OLD_ACTION_INDEX] * torch.tensor(OLD_ACTION_SIGN))
    for width in (LAYOUT.num_obs, LAYOUT.num_obs + LAYOUT.num_privileged):
        assert torch.equal(symmetry.mirror_observations(symmetry.mirror_observations(x[:, :width])), x[:, :width])
    # actions are offsets from the half-sitting pose, so that pose must be its own mirror
    pose = torch.tensor(HALF_SITTING)
    assert torch.equal(symmetry.mirror_actions(pose), pose)
    with pytest.raises(ValueError, match="width 40; jvrc1's are 39 or 48"):
        symmetry.mirror_observations(x[:, :40])


def test_policy_observation_order_equals_the_old_concatenation():
    rng = np.random.default_rng(0)
    n, cycle = 5, 88
    qpos, qvel = rng.normal(size=(n, 7 + NUM_JOINTS)), rng.normal(size=(n, 6 + NUM_JOINTS))
    qpos[:, 3:7] /= np.linalg.norm(qpos[:, 3:7], axis=1, keepdims=True)
    targets, phase = rng.normal(size=(n, 2, 4)), rng.integers(0, cycle, size=n)
    standing = np.array([False, True, False, False, True])
    got = LAYOUT.policy_observation(qpos, qvel, targets, phase, cycle, standing)
    rel = obs.targets_in_frame(qpos[:, :3], obs.quat_to_mat(qpos[:, 3:7]), targets).reshape(n, 8)
    rel[standing] = 0.0
    angle = 2.0 * np.pi * phase / cycle
    parts = [obs.roll_pitch(qpos[:, 3:7]), qvel[:, 3:6], qpos[:, 7:19], qvel[:, 6:18], rel]
    old = np.concatenate([*parts, np.sin(angle)[:, None], np.cos(angle)[:, None]], axis=1)
    np.testing.assert_array_equal(got, old)


def test_the_env_fills_the_privileged_values_where_the_table_puts_them():
    import envs

    env = envs.make("jvrc_forward", 2, seed=0, domain_rand={"enabled": False}, critic_privileged=True)
    for _ in range(3):  # contact forces exist after the first physics steps
        critic = env.step(torch.zeros(2, NUM_JOINTS))[0]["critic"].numpy()
    at = {name: critic[:, i] for i, name in enumerate(LAYOUT.all_names)}
    np.testing.assert_allclose(at["pelvis_height"], 0.8, atol=0.03)  # near the half-sitting keyframe
    np.testing.assert_allclose(at["friction"], 1.0)  # nominal without randomization
    np.testing.assert_allclose(np.stack([at["push_x"], at["push_y"]]), 0.0)
    assert np.all(at["grf_right"] > 0.2) and np.all(at["grf_left"] > 0.2)  # both feet carry load


def test_constants_are_read_only_and_blocks_are_checked():
    with pytest.raises(ValueError, match="read-only"):
        LAYOUT.noise_std[0] = 1.0
    with pytest.raises(ValueError, match="mirror_of need 2"):
        obs.ObsBlock("bad", ("a", "b"), "robot", "", "", (0.0, 0.0), 1.0, 0.0, (1.0, 1.0), ("a",))


def test_the_documented_tables_are_the_rendered_ones():
    """If this fails, paste ``python scripts/readme_tables.py --table observations --table privileged`` into
    docs/observations_and_rewards.md."""
    text = TABLES_DOC.read_text(encoding="utf-8")
    tables = re.findall(r"^\| index \| name \|.*?\n(?:\|.*\n)+", text, flags=re.M)
    assert tables == [LAYOUT.markdown_table(), LAYOUT.markdown_table(("privileged",))]
