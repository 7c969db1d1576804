"""The batched JVRC-1 env on a real MuJoCo model: layout, frames, rewards, footsteps, termination, resets."""

import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import mujoco
import numpy as np
import pytest
import torch
import yaml
from rsl_rl.env import VecEnv
from tensordict import TensorDict

import envs
from envs.batched.control import latency_split, push_target, smooth_action
from envs.batched.step_env import StepEnv
from envs.config import EnvConfig, apply_overrides
from envs.mdp import rewards
from envs.mdp.observations import observation_layout
from envs.robot.spec import load_robot
from envs.task.curriculum import PushCurriculum
from envs.task.footsteps import MODE_IDS, scored_spots, update_window
from envs.task.gait import force_clocks
from envs.task.state import read_state, sensor_slices
from humam_legged.rl.config import from_yaml, presets, resolve

JVRC = load_robot("jvrc1")
HALF_SITTING, NUM_JOINTS, QPOS_JOINTS = JVRC.nominal_pose, JVRC.num_joints, JVRC.qpos_joints
OBS_NAMES, PRIVILEGED_NAMES = observation_layout(JVRC).obs_names, observation_layout(JVRC).privileged_names

ROOT = Path(__file__).resolve().parent.parent
CLEAN = {"domain_rand": {"enabled": False}}


def make(task="jvrc_forward", num_envs=4, seed=0, **overrides):
    return envs.make(task, num_envs, seed=seed, **{**CLEAN, **overrides})


def zero(env):
    return torch.zeros(env.num_envs, env.num_actions)


def test_vecenv_interface_and_observation_layout():
    env = make(num_envs=3)
    assert isinstance(env, VecEnv)
    assert env.num_envs == 3 and env.num_actions == 12 and env.max_episode_length == 400
    assert isinstance(env.cfg, EnvConfig)
    obs = env.get_observations()
    assert isinstance(obs, TensorDict)
    assert obs["policy"].shape == (3, 39) and obs["critic"].shape == (3, 39)
    assert len(OBS_NAMES) == 39 and OBS_NAMES[:2] == ("roll", "pitch") and OBS_NAMES[-2:] == ("clock_sin", "clock_cos")
    policy = obs["policy"].numpy()
    np.testing.assert_allclose(policy[:, 5:17], np.tile(HALF_SITTING, (3, 1)), atol=1e-6)  # joint positions
    # target z is the ground seen from a pelvis 0.81 m up
    np.testing.assert_allclose(policy[:, [31, 35]], -0.81, atol=0.01)
    cos = policy[:, 38]
    np.testing.assert_allclose(np.abs(cos), 1.0, atol=1e-6)  # phase starts at 0 or half a cycle
    np.testing.assert_allclose(policy[:, 37], 0.0, atol=1e-6)
    obs, reward, done, extras = env.step(zero(env))
    assert reward.shape == (3,) and done.shape == (3,) and extras["time_outs"].shape == (3,)


def test_privileged_critic_group():
    env = make(num_envs=2, critic_privileged=True)
    obs = env.get_observations()
    assert obs["critic"].shape == (2, 39 + len(PRIVILEGED_NAMES))
    torch.testing.assert_close(obs["critic"][:, :39], obs["policy"])


def test_target_straight_ahead_is_positive_x_zero_y():
    env = make(num_envs=2)
    pelvis = env.pelvis_pos
    plans = np.zeros_like(env.plans)
    plans[:, :, 0] = pelvis[:, :1] + 0.5
    plans[:, :, 1] = pelvis[:, 1:2]
    env.set_state(plans=plans)
    np.testing.assert_array_equal(env.targets, plans[:, :2])
    t1 = env.get_observations()["policy"][:, 29:33].numpy()
    np.testing.assert_allclose(t1[:, 0], 0.5, atol=1e-6)
    np.testing.assert_allclose(t1[:, 1], 0.0, atol=1e-6)
    np.testing.assert_allclose(t1[:, 3], 0.0, atol=1e-6)
    # a target to the left with a heading of +0.3 rad appears at +y with yaw +0.3
    plans[:, :, 1] += 0.2
    plans[:, :, 3] = 0.3
    env.set_state(plans=plans)
    t1 = env.get_observations()["policy"][:, 29:33].numpy()
    np.testing.assert_allclose(t1[:, 1], 0.2, atol=1e-6)
    np.testing.assert_allclose(t1[:, 3], 0.3, atol=1e-6)


def test_roll_and_pitch_signs():
    env = make(num_envs=2)
    angle = 0.2
    qpos = env.qpos
    qpos[0, 3:7] = [np.cos(angle / 2), np.sin(angle / 2), 0, 0]  # +roll about x
    qpos[1, 3:7] = [np.cos(angle / 2), 0, np.sin(angle / 2), 0]  # +pitch about y
    env.set_state([0, 1], qpos=qpos)
    np.testing.assert_array_equal(env.pelvis_quat, qpos[:, 3:7])
    policy = env.get_observations()["policy"].numpy()
    np.testing.assert_allclose(policy[0, :2], [angle, 0.0], atol=1e-6)
    np.testing.assert_allclose(policy[1, :2], [0.0, angle], atol=1e-6)


def test_reward_terms_in_unit_range_and_weighted_sum_at_most_0_9():
    env = envs.make("jvrc_mixed", 16, seed=1)  # randomization on, all modes
    weights = env.reward_weights
    assert weights.sum() == pytest.approx(0.9) and rewards.MAX_STEP_REWARD == 0.9
    gen = torch.Generator().manual_seed(0)
    seen = 0
    for _ in range(60):
        _, reward, _, extras = env.step(0.3 * torch.randn(16, 12, generator=gen))
        assert torch.all(reward >= 0) and torch.all(reward <= 0.9 + 1e-6)
        for i, name in enumerate(rewards.TERMS):
            if f"Reward/{name}" in extras["log"]:
                seen += 1
                assert 0.0 <= float(extras["log"][f"Reward/{name}"]) <= weights[i] + 1e-6
    assert seen > 0
    # the pure functions stay in [0, 1] on extreme inputs
    big = np.array([[1e5, 0.0], [0.0, 1e5]])
    clock = np.array([[1.0, -1.0], [-1.0, 1.0]])
    for value in (rewards.foot_force(big, clock, 62.4), rewards.foot_velocity(big, clock, 0.2)):
        assert np.all((value >= 0) & (value <= 1))


def test_force_normalization_uses_robot_mass():
    env = make(num_envs=1)
    assert env.mass == pytest.approx(62.4)
    half_weight = 62.4 * rewards.GRAVITY / 2
    clock = np.array([[1.0, -1.0]])  # right foot should carry, left should swing
    assert rewards.foot_force(np.array([[half_weight, 0.0]]), clock, 62.4)[0] == pytest.approx(1.0)
    assert rewards.foot_force(np.array([[0.9 * half_weight, 0.0]]), clock, 62.4)[0] < 0.99
    assert rewards.foot_force(np.array([[0.0, half_weight]]), clock, 62.4)[0] == pytest.approx(0.0)


def test_foot_force_nonzero_when_standing():
    env = make("jvrc_standing", num_envs=2)
    for _ in range(5):
        env.step(zero(env))
    grf = env.foot_forces
    assert np.all(grf > 100.0)
    assert grf.sum(axis=1) == pytest.approx(np.full(2, 62.4 * 9.81), rel=0.25)


def test_target_advances_after_30_frames_within_radius():
    env = make(num_envs=2, episode_length=400)
    assert np.all(env.target_idx == 0)
    for step in range(1, 31):
        _, _, done, _ = env.step(zero(env))
        assert not done.any()
        expected = 1 if step == 30 else 0  # step 0 is the stance foot: on target from the start
        assert np.all(env.target_idx == expected), (step, env.target_idx)
    assert np.all(env.targets_reached == 1)
    # a target out of reach is never reached
    far = make(num_envs=1)
    far.plans[:, :, :2] += 1.0
    for _ in range(35):
        far.step(zero(far))
    assert far.target_idx[0] == 0 and far.hold[0] == 0


def test_fall_terminates_without_time_out():
    env = make(num_envs=2)
    qpos = env.qpos[0]
    qpos[2] = 0.3  # lying on its back: pelvis level with the soles
    qpos[3:7] = [np.cos(np.pi / 4), 0.0, -np.sin(np.pi / 4), 0.0]
    env.set_state([0], qpos=qpos)
    _, _, done, extras = env.step(zero(env))
    assert done.tolist() == [True, False]
    assert not extras["time_outs"].any()
    assert float(extras["log"]["Termination/fall"]) == 1.0
    assert not env.last_leg_contact.any()  # a fall, not a leg-on-leg contact


def test_leg_on_leg_contact_terminates():
    env = make(num_envs=1)
    cross = np.zeros(12)
    cross[1], cross[7] = 0.349, -0.349  # hip rolls swing both legs inward until they touch
    qpos = env.qpos
    qpos[0, QPOS_JOINTS] = HALF_SITTING + cross
    env.set_state([0], qpos=qpos)
    np.testing.assert_array_equal(env.joint_pos[0], HALF_SITTING + cross)
    assert env.sensor("leg_leg")[0, 0] > 0
    _, _, done, extras = env.step(torch.from_numpy(cross[None]).float())
    assert done[0] and env.last_leg_contact.tolist() == [True]
    assert float(extras["log"]["Termination/self_collision"]) == 1.0


def test_auto_reset_and_time_outs():
    env = make("jvrc_standing", num_envs=2, episode_length=5)
    env.episode_length_buf = torch.tensor([0, 3])
    dones = []
    for _ in range(5):
        _, _, done, extras = env.step(zero(env))
        dones.append((done.tolist(), extras["time_outs"].tolist()))
    assert dones[1] == ([False, True], [False, True])
    assert dones[4] == ([True, False], [True, False])
    assert env.episode_length_buf.tolist() == [0, 3]
    assert float(extras["log"]["Episode/length"]) == 5.0


@pytest.mark.parametrize("field, index", [("qvel", 6), ("qpos", 0), ("action", 3)])
def test_nan_in_simulation_resets_that_env_and_counts_it(field, index):
    env = make(num_envs=3)
    actions = zero(env)
    if field == "action":
        actions[1, index] = float("nan")
    else:
        state = getattr(env, field)  # a copy of qpos or qvel
        state[1, index] = np.nan
        env.set_state([1], **{field: state[1]})
    obs, reward, done, extras = env.step(actions)
    assert done.tolist() == [False, True, False]
    assert reward[1] == 0.0
    np.testing.assert_allclose(env.joint_pos[1], HALF_SITTING, atol=1e-8)  # back at the keyframe, not qpos0
    assert float(extras["log"]["Episode/nan_resets"]) == 1.0
    assert env.nan_resets == 1
    assert torch.isfinite(obs["policy"]).all()
    env.step(zero(env))
    assert env.nan_resets == 1


def test_same_seed_same_rollout_bit_for_bit():
    def rollout(seed):
        env = envs.make("jvrc_mixed", 6, seed=seed, sim={"nthread": 1})
        gen = torch.Generator().manual_seed(3)
        obs, rews = [env.get_observations()["policy"]], []
        for _ in range(40):
            o, r, _, _ = env.step(0.2 * torch.randn(6, 12, generator=gen))
            obs.append(o["policy"])
            rews.append(r)
        return torch.stack(obs), torch.stack(rews)

    o1, r1 = rollout(7)
    o2, r2 = rollout(7)
    o3, _ = rollout(8)
    assert torch.equal(o1, o2) and torch.equal(r1, r2)
    assert not torch.equal(o1, o3)


@pytest.mark.parametrize("task", envs.TASKS)
def test_every_task_builds_and_steps(task):
    env = envs.make(task, 4, seed=0)
    for _ in range(3):
        obs, reward, done, _ = env.step(0.1 * torch.randn(4, 12))
    assert torch.isfinite(obs["policy"]).all() and torch.isfinite(reward).all()


def test_task_plans_have_the_expected_shape():
    fwd = make("jvrc_forward", 1)
    steps = fwd.plans[0] - fwd.plans[0, :1]
    np.testing.assert_allclose(np.diff(steps[1:, 0]), 0.25, atol=1e-9)  # paper step length
    np.testing.assert_allclose(np.abs(steps[1:, 1] + (fwd.plans[0, 0, 1] - fwd.plans[0, 0, 1])), np.abs(steps[1:, 1]))
    back = make("jvrc_backward", 1)
    assert np.all(np.diff(back.plans[0, :, 0]) < 0)
    lateral = make("jvrc_lateral", 8)
    travel = lateral.plans[:, -1, 1] - lateral.plans[:, 0, 1]
    assert np.all(np.abs(travel) > 0.5) and np.all(np.abs(np.diff(lateral.plans[:, :, 0], axis=1)) < 1e-9)
    assert {np.sign(t) for t in travel} == {-1.0, 1.0}  # both directions
    stand = make("jvrc_standing", 2)
    assert np.all(stand.plan_len == 1)


def test_standing_scores_each_sole_on_its_own_spot_so_narrowing_the_stance_earns_nothing():
    env = make("jvrc_standing", 2)
    for _ in range(10):
        env.step(zero(env))
    step = env.last_terms[:, rewards.TERMS.index("step")] / env.cfg.rewards.step
    assert np.all(step > 0.9)  # standing still on its own spots: hit ~ exp(-mm / 0.25 m)
    sole = env.stance_soles[:1].copy()
    target = np.zeros((1, 4))
    target[0, :3] = sole[0].mean(axis=0)  # the standing plan's T1: the midpoint of the feet
    standing = np.array([True])
    in_place = update_window(sole, scored_spots(target, env.stance_soles[:1], standing), np.zeros(1), 0.2, 30)[0]
    narrowed = sole.copy()
    narrowed[0, 0, :2] = target[0, :2]  # the right sole stepped under the pelvis
    inward = update_window(narrowed, scored_spots(target, env.stance_soles[:1], standing), np.zeros(1), 0.2, 30)[0]
    assert in_place[0] < 1e-9 and inward[0] == pytest.approx(in_place[0])  # the left sole still scores 0 m
    walking = update_window(narrowed, scored_spots(target, env.stance_soles[:1], ~standing), np.zeros(1), 0.2, 30)
    assert walking[0][0] < 1e-9  # a walking target is scored for both soles: the nearer one counts


def test_bad_task_and_override_keys_raise_clear_errors():
    with pytest.raises(ValueError, match=r"unknown task 'jvrc_flying'; valid choices: jvrc_forward"):
        envs.make("jvrc_flying", 2)
    with pytest.raises(ValueError, match=r"unknown config key 'episode_len'; valid keys: task, modes"):
        envs.make("jvrc_forward", 2, episode_len=10)
    with pytest.raises(ValueError, match=r"unknown config key 'domain_rand.frction'.*domain_rand.friction"):
        envs.make("jvrc_forward", 2, domain_rand={"frction": (0.5, 1.0)})
    with pytest.raises(ValueError, match="integer multiple"):
        envs.make("jvrc_forward", 2, sim={"physics_dt": 0.002})


def test_every_walking_target_needs_a_real_step():
    """No target after the first lies within the target radius of where that foot stood before it."""
    radius = envs.make_config("jvrc_forward").footsteps.target_radius
    for task in ("jvrc_forward", "jvrc_backward", "jvrc_lateral"):
        env = make(task, num_envs=8)
        plans = env.plans[:, :, :2]
        # the foot of target i stood at target i - 2 (or at its start position for i = 1)
        moved = np.linalg.norm(plans[:, 3:] - plans[:, 1:-2], axis=2)
        assert np.all(moved > radius), (task, moved.min())


def _frozen_terms(st, t1, t2, distance, hit, force_clock, mass, cfg):
    """The six terms as the task module's ``reward_terms`` computed them before the registry (frozen copy, 5cf10dc)."""
    pelvis_xy = st["pelvis_pos"][:, :2]
    z_contact = np.where(st["contact"], st["sole"][:, :, 2], np.inf).min(axis=1)
    z_contact = np.where(np.isfinite(z_contact), z_contact, 0.0)
    return np.stack(
        [
            rewards.foot_force(st["grf"], force_clock, mass),
            rewards.foot_velocity(st["ankle_speed"], -force_clock, cfg.foot_speed_saturation),
            rewards.step(distance, hit, pelvis_xy, 0.5 * (t1[:, :2] + t2[:, :2])),
            rewards.orientation(st["pelvis_quat"], t1[:, 3]),
            rewards.height(st["pelvis_pos"][:, 2] - z_contact, cfg.target_height, cfg.height_deadzone),
            rewards.upper_body(st["head"][:, :2], pelvis_xy),
        ],
        axis=1,
    )


@pytest.mark.parametrize("weights", [{}, {"step": 0.3, "height": 0.1, "target_height": 0.78}])
def test_registry_rewards_match_the_frozen_formula_bit_for_bit(weights):
    env = envs.make("jvrc_mixed", 8, seed=2, rewards=weights)  # randomization on, every mode
    cfg = env.cfg.rewards
    old_weights = np.array([cfg.foot_force, cfg.foot_velocity, cfg.step, cfg.orientation, cfg.height, cfg.upper_body])
    np.testing.assert_array_equal(env.reward_weights, old_weights)
    assert rewards.TERMS == ("foot_force", "foot_velocity", "step", "orientation", "height", "upper_body")
    model = env.model
    clock = force_clocks(env.cfg.gait, env.step_dt)
    gen = torch.Generator().manual_seed(0)
    compared = 0
    for _ in range(40):
        t1, t2 = env.targets[:, 0], env.targets[:, 1]
        hold, standing, stance = env.hold.copy(), env.mode == MODE_IDS["standing"], env.stance_soles.copy()
        _, reward, done, _ = env.step(0.3 * torch.randn(8, 12, generator=gen))
        # an env that did not reset still holds the state its reward was computed from
        sensordata = np.concatenate([env.sensor(model.sensor(i).name) for i in range(model.nsensor)], axis=1)
        st = read_state(env.qpos, sensordata, sensor_slices(model), JVRC)
        radius, hold_steps = env.cfg.footsteps.target_radius, env.cfg.footsteps.hold_steps
        spots = scored_spots(t1, stance, standing)
        dist, on_target, _, advance = update_window(st["sole"], spots, hold, radius, hold_steps)
        force_clock = clock[env.phase]
        force_clock[standing] = 1.0
        terms = _frozen_terms(st, t1, t2, dist, on_target & ~advance, force_clock, env.mass, cfg)
        alive = ~done.numpy()
        np.testing.assert_array_equal(env.last_terms[alive], (terms * old_weights)[alive])
        np.testing.assert_array_equal(reward.numpy()[alive], (terms @ old_weights).astype(np.float32)[alive])
        compared += int(alive.sum())
    assert compared > 200


def _saved_configs():
    return sorted([*ROOT.glob("docs/results/*/config.yaml"), *ROOT.glob("resources/policies/*/config.yaml")])


@pytest.mark.parametrize("path", _saved_configs(), ids=lambda p: f"{p.parent.parent.name}/{p.parent.name}")
def test_saved_run_configs_load_the_same_reward_values(path):
    saved = yaml.safe_load(path.read_text())["env"]["rewards"]
    cfg = from_yaml(path)
    assert cfg.env.to_dict()["rewards"] == saved  # same keys, in the same order, and values
    assert list(saved) == [*rewards.TERMS, "target_height", "height_deadzone", "foot_speed_saturation"]


def rollout_qpos(env, actions):
    """(T, n, nq) qpos after each control step of ``actions`` (T, n, 12)."""
    out = []
    for a in actions:
        env.step(torch.as_tensor(a, dtype=torch.float32))
        out.append(env.qpos)
    return np.stack(out)


@pytest.mark.parametrize("late, base", [(25, 0), (30, 5)])
def test_a_latency_of_one_more_control_step_is_the_actions_one_step_later(late, base):
    actions = np.random.default_rng(0).normal(0.0, 0.1, size=(30, 4, 12))
    delayed = np.concatenate([np.zeros((1, 4, 12)), actions[:-1]])  # a_{t-1}, and no action before the first
    latent = rollout_qpos(make(sim={"action_latency": late}), actions)
    reference = rollout_qpos(make(sim={"action_latency": base}), delayed)
    assert np.array_equal(latent, reference)
    assert not np.array_equal(latent, rollout_qpos(make(sim={"action_latency": base}), actions))


def test_a_latency_switches_the_servo_targets_at_its_physics_step():
    latency, first, second = 7, np.full((1, 12), 0.0625), np.full((1, 12), -0.03125)  # exact in float32
    env = make(num_envs=1, sim={"action_latency": latency})
    by_hand = make(num_envs=1)
    vel = mujoco.mjtStage.mjSTAGE_VEL
    targets = [HALF_SITTING[None], HALF_SITTING + 0.5 * first, HALF_SITTING + 0.5 * first + 0.5 * second]
    for k, action in enumerate((first, second)):
        env.step(torch.as_tensor(action, dtype=torch.float32))
        by_hand._ctrl[:] = targets[k]  # the previous target holds for the first 7 ms of the control step
        by_hand.batch.step(None, nstep=latency, stage=vel)
        by_hand._ctrl[:] = targets[k + 1]
        by_hand.batch.step(None, nstep=env.substeps - latency, stage=vel)
        assert np.array_equal(env.qpos, by_hand.qpos)
    config = envs.make_config("jvrc_forward", **CLEAN, sim={"action_latency": latency})
    recorded = StepEnv(config, num_envs=1, seed=0, record_substeps=True)
    for action in (first, second):  # stepped one substep at a time, the same trajectory
        recorded.step(torch.as_tensor(action, dtype=torch.float32))
    assert np.array_equal(recorded.qpos, env.qpos)


def test_the_action_path_smooths_keeps_the_history_and_splits_the_latency():
    history = np.zeros((3, 2))
    for k in (1.0, 2.0, 3.0):
        push_target(history, np.full(2, k))
    np.testing.assert_array_equal(history[:, 0], [3.0, 2.0, 1.0])  # newest first
    np.testing.assert_array_equal(smooth_action(np.ones(2), np.full(2, 3.0), True), [2.0, 2.0])
    np.testing.assert_array_equal(smooth_action(np.ones(2), np.full(2, 3.0), False), [1.0, 1.0])
    assert latency_split(32, 25) == (7, 1) and latency_split(25, 25) == (0, 1)  # 25 ms: one whole control step
    switch, due = latency_split(np.array([0, 7, 40]), 25)
    np.testing.assert_array_equal(np.stack([switch, due]), [[0, 7, 15], [0, 0, 1]])


def test_randomized_latency_is_drawn_per_episode_in_its_range():
    env = make(num_envs=64, domain_rand={"enabled": True, "action_latency": (0, 20)})
    first = env.latency.copy()
    assert first.min() >= 0 and first.max() <= 20 and len(np.unique(first)) > 10
    env.reset_ids(np.arange(32))
    assert np.array_equal(env.latency[32:], first[32:]) and not np.array_equal(env.latency[:32], first[:32])
    with pytest.raises(ValueError, match="action latency"):
        make(sim={"action_latency": -1})


@pytest.mark.parametrize("dist", ["uniform", "gaussian"])
def test_the_start_pose_noise_has_the_configured_distribution(dist):
    noise = {"enabled": True, "init_joint_noise": 0.03, "init_joint_noise_dist": dist}
    env = make(num_envs=256, seed=3, domain_rand=noise)
    deviation = env.qpos[:, QPOS_JOINTS] - np.asarray(HALF_SITTING)
    assert abs(deviation.mean()) < 0.003
    if dist == "uniform":  # half-width 0.03: std 0.0173, never beyond 0.03
        assert np.abs(deviation).max() <= 0.03 and abs(deviation.std() - 0.03 / np.sqrt(3)) < 0.002
    else:  # std 0.03: a third of the draws lie beyond one std
        assert abs(deviation.std() - 0.03) < 0.002 and (np.abs(deviation) > 0.03).mean() > 0.25
    with pytest.raises(ValueError, match="init_joint_noise_dist"):
        make(domain_rand={"init_joint_noise_dist": "laplace"})


@pytest.mark.parametrize("preset", presets())
def test_presets_and_set_overrides_reach_the_reward_weights(preset):
    cfg = resolve("jvrc_forward", "mlp", preset)
    defaults = {term.name: term.weight for term in rewards.REGISTRY}
    assert {name: getattr(cfg.env.rewards, name) for name in rewards.TERMS} == defaults
    assert defaults == {
        "foot_force": 0.15, "foot_velocity": 0.15, "step": 0.45, "orientation": 0.05, "height": 0.05, "upper_body": 0.05
    }  # fmt: skip
    cfg = resolve("jvrc_forward", "mlp", preset, {"env.rewards.step": "0.3", "env.rewards.target_height": 0.7})
    assert cfg.env.rewards.step == 0.3 and cfg.env.rewards.target_height == 0.7
    with pytest.raises(ValueError, match=r"unknown config key 'env.rewards.stepp'.*env.rewards.step"):
        resolve("jvrc_forward", "mlp", preset, {"env.rewards.stepp": 0.3})


def test_the_documented_reward_table_is_the_rendered_one():
    """If this fails, paste ``python scripts/readme_tables.py --table rewards`` between the reward-table markers of
    docs/observations_and_rewards.md."""
    text = (Path(__file__).resolve().parents[1] / "docs" / "observations_and_rewards.md").read_text(encoding="utf-8")
    table = re.search(r"<!-- reward-table:start -->\n(.*?)<!-- reward-table:end -->", text, flags=re.S)
    assert table is not None and table.group(1) == envs.reward_table()
    narrow = envs.reward_table(envs.make_config("jvrc_forward", footsteps={"target_radius": 0.15}))
    assert "within 0.15 m of target 1" in narrow and "within 0.2 m of target 1" in envs.reward_table()
    assert "| `height` | 0.05 |" in narrow and "0.80 m\\| outside a 0.01 m dead zone" in narrow


def test_public_state_api_shapes_and_copies():
    env = make(num_envs=3)
    shapes = {
        "qpos": (3, 19), "qvel": (3, 18), "joint_pos": (3, NUM_JOINTS), "joint_vel": (3, NUM_JOINTS),
        "pelvis_pos": (3, 3), "pelvis_quat": (3, 4), "sole_pos": (3, 2, 3), "foot_forces": (3, 2),
        "targets": (3, 2, 4), "reward_weights": (len(rewards.TERMS),), "term_sums": (3, len(rewards.TERMS)),
    }  # fmt: skip
    for name, shape in shapes.items():
        value = getattr(env, name)
        assert value.shape == shape, name
        value[...] = 7.0  # a copy: the env is untouched
        assert not np.any(getattr(env, name) == 7.0), name
    np.testing.assert_array_equal(env.joint_pos, env.qpos[:, QPOS_JOINTS])
    np.testing.assert_array_equal(env.sole_pos[:, 0], env.sensor("R_sole_pos"))
    assert env.sensor("leg_leg").shape == (3, 1)
    with pytest.raises(ValueError, match=r"unknown sensor 'nose'; valid choices: .*R_sole_pos"):
        env.sensor("nose")


def test_a_new_reward_term_is_one_registry_entry(tmp_path):
    """One RewardTerm appended to REGISTRY (in a copy of envs/) gives its weight field, column and log entry."""
    root = Path(__file__).resolve().parent.parent
    shutil.copytree(root / "envs", tmp_path / "envs", ignore=shutil.ignore_patterns("__pycache__"))
    (tmp_path / "resources").symlink_to(root / "resources")
    source = (tmp_path / "envs" / "mdp" / "rewards.py").read_text()
    end = source.index("\n)\n", source.index("REGISTRY: tuple"))  # the closing parenthesis of REGISTRY
    entry = '\n    RewardTerm("alive", lambda s, cfg: np.ones(len(s.distance)), 0.1, "1 while alive"),'
    (tmp_path / "envs" / "mdp" / "rewards.py").write_text(source[:end] + entry + source[end:])
    code = """
import numpy as np
import torch
import envs
from envs.mdp import rewards
assert rewards.TERMS[-1] == "alive" and rewards.MAX_STEP_REWARD == 1.0
assert envs.reward_table().endswith("| `alive` | 0.1 | 1 while alive |\\n")
assert envs.make_config("jvrc_forward").rewards.alive == 0.1
env = envs.make("jvrc_forward", 2, episode_length=3, domain_rand={"enabled": False}, rewards={"alive": 0.2})
for _ in range(3):
    _, reward, _, extras = env.step(torch.zeros(2, 12))
assert env.last_terms.shape == (2, 7) and np.all(env.last_terms[:, 6] == 0.2), env.last_terms
assert abs(float(extras["log"]["Reward/alive"]) - 0.2) < 1e-6 and env.cfg.to_dict()["rewards"]["alive"] == 0.2
"""
    env = {**os.environ, "PYTHONPATH": str(tmp_path)}
    subprocess.run([sys.executable, "-c", code], check=True, cwd=tmp_path, env=env)


def test_a_torque_term_reads_the_torques_the_servos_apply(monkeypatch):
    # The worked example of docs/adding_a_reward_term.md, added as a registry entry would add it. With one physics
    # step per control step, the servos' torque is the PD law at the state before the step, computed here apart.
    import dataclasses

    from envs.config import RewardConfig

    KP, KD, QVEL_JOINTS = JVRC.kp, JVRC.kd, JVRC.qvel_joints

    scale, weight, seen = 50.0, 0.05, []

    def low_torque(state, cfg):
        seen.append(state)
        return np.exp(-np.mean(np.square(state.torque), axis=1) / scale**2)

    term = rewards.RewardTerm("low_torque", low_torque, weight, "low torque")
    monkeypatch.setattr(rewards, "REGISTRY", (*rewards.REGISTRY, term))
    monkeypatch.setattr(rewards, "TERMS", (*rewards.TERMS, "low_torque"))
    with_torque = dataclasses.make_dataclass(
        "WithTorque", [("low_torque", float, dataclasses.field(default=weight))], bases=(RewardConfig,)
    )
    cfg = envs.make_config("jvrc_forward", **CLEAN, sim={"control_dt": 0.001}, action_smoothing=False)
    env = StepEnv(dataclasses.replace(cfg, rewards=with_torque()), num_envs=3, seed=0)
    rng = np.random.default_rng(1)
    for _ in range(3):
        action = rng.uniform(-0.2, 0.2, size=(3, NUM_JOINTS))
        q, qd, previous = env.joint_pos, env.joint_vel, env.prev_action.copy()
        env.step(torch.from_numpy(action))
        state = seen[-1]
        torque = KP * (HALF_SITTING + action - q) - KD * qd
        np.testing.assert_allclose(state.torque, torque, rtol=1e-9, atol=1e-9)
        expected = weight * np.exp(-np.mean(torque**2, axis=1) / scale**2)
        np.testing.assert_allclose(env.last_terms[:, -1], expected, rtol=1e-9)
        assert expected.min() > 0 and expected.max() < weight  # the random actions load the servos
        np.testing.assert_array_equal(state.action, action)
        np.testing.assert_array_equal(state.previous_action, previous)
        np.testing.assert_array_equal(state.joint_vel, env.qvel[:, QVEL_JOINTS])
    assert env.term_sums.shape == (3, len(rewards.TERMS)) and rewards.TERMS[-1] == "low_torque"


def standing_under_pushes(top: float, **rule):
    """The shipped MLP standing (no start noise) under a push every 0.25 s on average, with a curriculum; returns
    the env and the policy (numpy (n, 39) -> (n, 12))."""
    from humam_legged.evaluation.evaluate import OnnxActor

    actor = OnnxActor(ROOT / "resources" / "policies" / "mlp" / "policy.onnx")
    pushes = {"init_joint_noise": 0.0, "push_interval": 0.25, "push_force": top}
    cfg = apply_overrides(
        actor.env_config("jvrc_standing"),
        {"domain_rand": {"enabled": True, **pushes, "push_curriculum": {"enabled": True, "pushes": 8, **rule}}},
    )
    return StepEnv(cfg, 8, seed=0), actor


def step_policy(env: StepEnv, actor) -> tuple[torch.Tensor, dict]:
    action = actor(env.get_observations()["policy"].numpy())
    _, _, done, extras = env.step(torch.from_numpy(action))
    return done & ~extras["time_outs"], extras


def test_the_push_curriculum_raises_the_ceiling_while_the_pushes_are_survived():
    env, actor = standing_under_pushes(200.0, start=20.0, step=20.0)
    assert env.push_curriculum.ceiling == 20.0
    ceilings, falls = [], 0
    for _ in range(300):
        ceiling = env.push_curriculum.ceiling
        fell, extras = step_policy(env, actor)
        falls += int(fell.sum())
        begun = env._push_left == round(0.2 / env.step_dt)  # pushes drawn in this step, under its ceiling
        assert np.all(np.linalg.norm(env._push_force[begun], axis=1) <= ceiling + 1e-9)
        assert float(extras["log"]["Curriculum/push_impulse_max"]) == pytest.approx(env.push_curriculum.ceiling * 0.2)
        ceilings.append(env.push_curriculum.ceiling)
    assert falls == 0 and ceilings[-1] >= 60.0  # 4 N·s, then 8 and 12: the shipped policy stands through them
    assert all(b - a in (0.0, 20.0) for a, b in zip(ceilings[:-1], ceilings[1:], strict=True))  # a step at a time


def test_the_push_curriculum_lowers_a_ceiling_the_policy_cannot_survive_but_not_below_its_start():
    env, actor = standing_under_pushes(4000.0, start=1000.0, step=1000.0)
    env.push_curriculum.load({"push_ceiling": 4000.0, "survived": 0, "failed": 0})  # 400-800 N·s judged pushes
    falls, lowest = 0, 4000.0
    for _ in range(160):
        falls += int(step_policy(env, actor)[0].sum())
        lowest = min(lowest, env.push_curriculum.ceiling)
    assert falls > 8 and lowest == env.push_curriculum.ceiling == 1000.0


def test_the_push_curriculum_judges_each_push_over_its_window_and_drops_what_cannot_be_judged():
    cfg = envs.make_config("jvrc_forward", domain_rand={"push_force": 100.0})
    rule = {"enabled": True, "start": 40.0, "step": 30.0, "pushes": 2, "survive_s": 0.1}  # 4 control steps
    curriculum = PushCurriculum(apply_overrides(cfg, {"domain_rand.push_curriculum": rule}), num_envs=4)
    none = np.zeros(4, dtype=bool)
    curriculum.pushed(np.array([0, 1, 2]), np.array([20.0, 19.9, 35.0]))  # 19.9 N is below half the ceiling
    assert curriculum.age.tolist() == [0, -1, 0, -1]
    for _ in range(3):
        curriculum.step(none)
    curriculum.reset(np.array([2]))  # its episode ended before the window did: nothing judged
    curriculum.step(none)  # env 0's fourth step without a fall: survived
    assert curriculum.state() == {"push_ceiling": 40.0, "survived": 1, "failed": 0}
    curriculum.pushed(np.array([1, 3]), np.array([30.0, 40.0]))
    curriculum.step(none)
    curriculum.pushed(np.array([3]), np.array([25.0]))  # replaces env 3's push being judged
    curriculum.step(np.array([False, False, False, True]))  # a fall in the window: failed, the ceiling stays
    assert curriculum.state() == {"push_ceiling": 40.0, "survived": 0, "failed": 0}
    assert curriculum.age.tolist() == [-1, 2, -1, -1]
    curriculum.step(none)
    curriculum.pushed(np.array([0]), np.array([40.0]))
    curriculum.step(none)  # env 1 survives
    curriculum.pushed(np.array([2]), np.array([40.0]))
    for _ in range(3):
        curriculum.step(none)  # env 0 survives too: 2 of 2, up by 30 N
    assert curriculum.ceiling == 70.0
    assert (curriculum.age == -1).all()  # env 2's push, drawn under 40 N, is not judged against 70
    curriculum.pushed(np.array([0, 1]), np.array([60.0, 70.0]))
    for _ in range(4):
        curriculum.step(none)
    assert curriculum.ceiling == 100.0  # capped at push_force
    with pytest.raises(ValueError, match="not a finite ceiling"):
        curriculum.load({"push_ceiling": float("nan"), "survived": 0, "failed": 0})


def test_a_curriculum_that_cannot_move_is_the_plain_pushes_bit_for_bit():
    def rollout(**rule):
        env = envs.make("jvrc_forward", 4, seed=3, domain_rand={"push_interval": 0.25, **rule})
        return torch.stack([env.step(0.1 * torch.ones(4, 12))[0]["policy"] for _ in range(60)])

    fixed = {"push_curriculum": {"enabled": True, "start": 40.0, "pushes": 1}}  # start = push_force: no room
    assert torch.equal(rollout(), rollout(**fixed))


@pytest.mark.parametrize(
    "rule, message",
    [
        ({"start": 50.0}, "start=50 must be in (0, push_force=40]"),
        ({"step": float("inf")}, "step=inf must be a finite force > 0"),
        ({"lower_below": 0.95}, "lower_below (0.95) <= raise_above (0.9)"),
        ({"survive_s": 0.01}, "survive_s=0.01 must be at least a control step (0.025 s)"),
        ({"survive_s": 11.0}, "and at most an episode (10 s)"),
    ],
)
def test_a_push_curriculum_that_cannot_work_is_refused_naming_the_value(rule, message):
    with pytest.raises(ValueError, match=re.escape(message)) as refused:
        envs.make("jvrc_forward", 1, domain_rand={"push_curriculum": {"enabled": True, **rule}})
    assert str(refused.value).startswith("domain_rand.push_curriculum: ")
    # a training command refuses it before it writes or spawns anything, naming the key it was given as
    overrides = {f"env.domain_rand.push_curriculum.{k}": v for k, v in {"enabled": True, **rule}.items()}
    with pytest.raises(ValueError, match=re.escape(message)) as refused:
        resolve("jvrc_forward", "mlp", "fast", overrides)
    assert str(refused.value).startswith("env.domain_rand.push_curriculum: ")


def test_an_integer_key_refuses_an_infinite_or_nan_value_naming_it():
    for value in ("inf", "nan"):
        with pytest.raises(ValueError, match=re.escape("'domain_rand.push_curriculum.pushes' expects an integer")):
            envs.make_config("jvrc_forward", **{"domain_rand.push_curriculum.pushes": value})


def test_an_env_state_goes_on_bit_for_bit_in_another_env_and_refuses_another_size():
    # randomized robots, pushes, latency and observation noise, with falls and resets after the hand-over
    rand = {"push_interval": 0.1, "action_latency": [0, 20], "obs_noise_scale": 1.0}
    a = envs.make("jvrc_mixed", 4, seed=1, domain_rand=rand)
    actions = torch.Generator().manual_seed(0)
    for _ in range(20):
        a.step(0.3 * torch.randn(4, 12, generator=actions))
    b = envs.make("jvrc_mixed", 4, seed=2, domain_rand=rand)  # another seed: other robots, plans and generator
    b.load_state(a.state())
    before = a.get_observations(), b.get_observations()
    # with observation noise the critic's (clean) observation is not the policy's, and both must come back
    assert not torch.equal(before[0]["policy"], before[0]["critic"])
    assert all(torch.equal(before[0][group], before[1][group]) for group in ("policy", "critic"))
    resets = 0
    for _ in range(40):
        act = 0.3 * torch.randn(4, 12, generator=actions)
        (obs_a, rew_a, done_a, _), (obs_b, rew_b, done_b, _) = a.step(act), b.step(act)
        assert torch.equal(obs_a["policy"], obs_b["policy"]) and torch.equal(obs_a["critic"], obs_b["critic"])
        assert torch.equal(rew_a, rew_b) and torch.equal(done_a, done_b)
        resets += int(done_a.sum())
    assert resets > 0 and np.array_equal(a.qpos, b.qpos) and np.array_equal(a.term_sums, b.term_sums)
    with pytest.raises(ValueError, match=r"env state of shape \(4, \d+\), this env's is \(3, \d+\)"):
        envs.make("jvrc_mixed", 3, seed=0, domain_rand=rand).load_state(a.state())
    with pytest.raises(ValueError, match="lacks randomization"):
        plain = a.state()
        del plain["randomization"]
        envs.make("jvrc_mixed", 4, seed=0, domain_rand=rand).load_state(plain)
