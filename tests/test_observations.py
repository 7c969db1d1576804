"""The observation table: everything derived from it equals the hand-written layout it replaced, and the README."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest
import torch

from envs import observations as obs
from envs.robot import HALF_SITTING, LEG_JOINTS, NUM_JOINTS
from humam_legged.models import normalization
from humam_legged.rl import symmetry

README = Path(__file__).resolve().parent.parent / "README.md"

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
    assert names == obs.OBS_NAMES and privileged == obs.PRIVILEGED_NAMES and names == normalization.OBS_NAMES
    dims = (obs.NUM_OBS, obs.ROBOT_STATE_DIM, obs.EXTERNAL_STATE_DIM, obs.NUM_PRIVILEGED, NUM_JOINTS)
    assert dims == (39, 29, 10, 9, 12)
    tokens = {"robot": slice(0, 29), "external": slice(29, 39), "privileged": slice(39, 48)}
    assert tokens == obs.TOKEN_SLICES
    assert obs.OBS_SLICES["joint_pos"] == slice(5, 17) and obs.OBS_SLICES["clock"] == slice(37, 39)
    m = normalization  # its vectors have the length of the blocks they normalize
    assert (len(m.OBS_MEAN), len(m.OBS_STD), len(m.PRIVILEGED_MEAN), len(m.PRIVILEGED_STD)) == (39, 39, 9, 9)
    assert (m.ROBOT_OBS_DIM, m.EXTERNAL_OBS_DIM, m.OBS_DIM, m.PRIVILEGED_OBS_DIM) == (29, 10, 39, 9)


def test_noise_and_normalization_equal_the_old_constants():
    np.testing.assert_array_equal(obs.NOISE_STD, OLD_NOISE_STD)
    assert normalization.OBS_STD == OLD_OBS_STD and normalization.PRIVILEGED_STD == OLD_PRIVILEGED_STD
    assert normalization.PRIVILEGED_MEAN == OLD_PRIVILEGED_MEAN
    # the joint-position mean is now the exact half-sitting pose instead of a 4-decimal copy: hip pitch -30 deg,
    # knee +50 deg, ankle pitch -24 deg (the README's pose)
    pose = np.radians([-30.0, 0.0, 0.0, 50.0, 0.0, -24.0] * 2)
    np.testing.assert_allclose(normalization.HALF_SITTING_POSE, pose, rtol=0, atol=1e-15)
    np.testing.assert_allclose(np.array(normalization.OBS_MEAN)[obs.OBS_SLICES["joint_pos"]], pose, rtol=0, atol=1e-15)
    np.testing.assert_array_equal(LEG_JOINTS, legs_in_order())
    diff = np.abs(np.array(normalization.OBS_MEAN) - np.array(OLD_OBS_MEAN))
    assert diff.max() < 5e-5 and diff[5:17].argmax() == 3  # the knee: 0.8727 for 50 deg = 0.872665 rad
    torch.testing.assert_close(
        normalization.obs_mean(True), torch.tensor(OLD_OBS_MEAN + OLD_PRIVILEGED_MEAN), atol=5e-5, rtol=0
    )
    assert torch.equal(normalization.obs_std(True), torch.tensor(OLD_OBS_STD + OLD_PRIVILEGED_STD))


def test_mirror_equals_the_old_hand_written_permutation_and_is_an_involution():
    assert symmetry.ACTION_INDEX == OLD_ACTION_INDEX and symmetry.ACTION_SIGN == OLD_ACTION_SIGN
    assert symmetry.OBS_INDEX == OLD_OBS_INDEX and symmetry.OBS_SIGN == OLD_OBS_SIGN
    assert symmetry.PRIVILEGED_INDEX == OLD_PRIVILEGED_INDEX and symmetry.PRIVILEGED_SIGN == OLD_PRIVILEGED_SIGN
    x = torch.randn(16, obs.NUM_OBS + obs.NUM_PRIVILEGED)
    for width in (obs.NUM_OBS, obs.NUM_OBS + obs.NUM_PRIVILEGED):
        assert torch.equal(symmetry.mirror_observations(symmetry.mirror_observations(x[:, :width])), x[:, :width])
    # actions are offsets from the half-sitting pose, so that pose must be its own mirror
    pose = torch.tensor(HALF_SITTING)
    assert torch.equal(symmetry.mirror_actions(pose), pose)
    with pytest.raises(ValueError, match="width 40; expected 39 or 48"):
        symmetry.mirror_observations(x[:, :40])


def test_policy_observation_order_equals_the_old_concatenation():
    rng = np.random.default_rng(0)
    n, cycle = 5, 88
    qpos, qvel = rng.normal(size=(n, 7 + NUM_JOINTS)), rng.normal(size=(n, 6 + NUM_JOINTS))
    qpos[:, 3:7] /= np.linalg.norm(qpos[:, 3:7], axis=1, keepdims=True)
    targets, phase = rng.normal(size=(n, 2, 4)), rng.integers(0, cycle, size=n)
    standing = np.array([False, True, False, False, True])
    got = obs.policy_observation(qpos, qvel, targets, phase, cycle, standing)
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
    at = {name: critic[:, i] for i, name in enumerate(obs.ALL_NAMES)}
    np.testing.assert_allclose(at["pelvis_height"], 0.8, atol=0.03)  # near the half-sitting keyframe
    np.testing.assert_allclose(at["friction"], 1.0)  # nominal without randomization
    np.testing.assert_allclose(np.stack([at["push_x"], at["push_y"]]), 0.0)
    assert np.all(at["grf_right"] > 0.2) and np.all(at["grf_left"] > 0.2)  # both feet carry load


def test_constants_are_read_only_and_blocks_are_checked():
    with pytest.raises(ValueError, match="read-only"):
        obs.NOISE_STD[0] = 1.0
    with pytest.raises(ValueError, match="mirror_of need 2"):
        obs.ObsBlock("bad", ("a", "b"), "robot", "", "", (0.0, 0.0), 1.0, 0.0, (1.0, 1.0), ("a",))


def test_readme_tables_are_the_rendered_ones():
    """If this fails, paste ``python -c 'from envs.observations import markdown_table as t; print(t())'``
    (and ``t(("privileged",))`` for the critic extras) into README.md."""
    text = README.read_text(encoding="utf-8")
    tables = re.findall(r"^\| index \| name \|.*?\n(?:\|.*\n)+", text, flags=re.M)
    assert tables == [obs.markdown_table(), obs.markdown_table(("privileged",))]
