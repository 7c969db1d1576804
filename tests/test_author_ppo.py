"""The paper author's PPO as options (``paper_author``): per-network Adams, the linear schedule, the learned and
clamped std, the running normalization, and the KL and clip fraction every run logs; on real runners."""

import csv
import math
from pathlib import Path

import numpy as np
import onnxruntime as ort
import pytest
import torch
from in_process import refusal
from tiny import TINY

from envs.batched.step_env import StepEnv
from humam_legged.models.normalization import RunningNormalization
from humam_legged.policy.metadata import export_run, load_run
from humam_legged.rl.config import from_yaml, presets, resolve, save_yaml
from humam_legged.rl.ppo import HumamPPO, linear_learning_rate
from humam_legged.rl.training import make_runner, train

# the paper's minibatches are 64 samples of 4,800: TINY's 64-sample rollout in 4 keeps several steps per update
SMALL = {**TINY, "algorithm.num_mini_batches": 4, "algorithm.num_learning_epochs": 2, "runner.logger": "csv"}
AUTHOR_KEYS = {
    "algorithm.optimizers": "per_network",
    "algorithm.schedule": "linear",
    "algorithm.normalize_advantage_per_mini_batch": True,
    "model.learn_std": True,
    "model.init_std": 0.125,
    "model.std_range": [math.exp(-5), math.exp(2)],
    "model.obs_normalization": "running",
}


def flat(data: dict, prefix: str = "") -> dict:
    out = {}
    for key, value in data.items():
        out.update(flat(value, f"{prefix}{key}.") if isinstance(value, dict) else {prefix + key: value})
    return out


def weights(runner) -> list[torch.Tensor]:
    return [p.detach().clone() for p in [*runner.alg.actor.parameters(), *runner.alg.critic.parameters()]]


def rows(run_dir: Path) -> list[dict]:
    return list(csv.DictReader((run_dir / "progress.csv").open()))


@pytest.mark.parametrize("policy", ["mamba", "mlp"])
def test_paper_author_is_paper_with_the_authors_ppo_and_nothing_else(policy):
    author, paper = (flat(resolve("jvrc_mixed", policy, p).to_dict()) for p in ("paper_author", "paper"))
    changed = {key: author[key] for key in paper if author[key] != paper[key]}
    assert changed.pop("preset") == "paper_author"
    assert set(changed) == set(AUTHOR_KEYS)
    for key, value in AUTHOR_KEYS.items():
        assert changed[key] == pytest.approx(value, rel=1e-8), key
    cfg = resolve("jvrc_mixed", policy, "paper_author").rsl_rl_cfg()
    assert cfg["algorithm"]["total_iterations"] == 4167  # the linear decay spans the run's budget
    assert cfg["actor"]["distribution_cfg"]["std_type"] == "log"  # the clamp acts on the log-std, as the author's


def test_per_network_is_the_joint_update_where_the_networks_share_nothing_and_not_where_they_share():
    def after_two_iterations(policy: str, optimizers: str) -> list[torch.Tensor]:
        runner = make_runner(
            resolve("jvrc_mixed", policy, "paper_author", {**SMALL, "algorithm.optimizers": optimizers}), None
        )
        runner.learn(2)
        return weights(runner)

    joint, per_network = after_two_iterations("mlp", "joint"), after_two_iterations("mlp", "per_network")
    start = weights(make_runner(resolve("jvrc_mixed", "mlp", "paper_author", SMALL), None))
    assert all(torch.allclose(a, b, rtol=1e-5, atol=1e-7) for a, b in zip(joint, per_network, strict=True))
    assert not all(torch.equal(a, b) for a, b in zip(joint, start, strict=True))  # both moved
    # the Mamba critic reads the actor's encoder: the critic's step moves it before the actor's forward
    joint, per_network = after_two_iterations("mamba", "joint"), after_two_iterations("mamba", "per_network")
    assert max((a - b).abs().max().item() for a, b in zip(joint, per_network, strict=True)) > 1e-4


def test_per_network_gives_the_shared_encoder_to_both_adams_and_each_parameter_once():
    runner = make_runner(resolve("jvrc_mixed", "mamba", "paper_author", SMALL), None)
    alg = runner.alg
    assert isinstance(alg, HumamPPO) and alg.value_optimizer is not None
    policy_params = [p for g in alg.optimizer.param_groups for p in g["params"]]
    value_params = [p for g in alg.value_optimizer.param_groups for p in g["params"]]
    encoder = {id(p) for p in alg.actor.encoder.parameters()}
    assert encoder <= {id(p) for p in policy_params} and encoder <= {id(p) for p in value_params}
    assert {id(p) for p in alg.critic.parameters()} <= {id(p) for p in value_params}
    assert not {id(p) for p in alg.critic.parameters()} & {id(p) for p in policy_params}
    for params in (policy_params, value_params):
        assert len(params) == len({id(p) for p in params})
    for group in [*alg.optimizer.param_groups, *alg.value_optimizer.param_groups]:
        assert group["eps"] == 1e-5 and group["fused"]


def test_the_linear_schedule_decays_to_zero_and_a_resumed_run_goes_on_bit_for_bit(tmp_path):
    settings = {**SMALL, "runner.max_iterations": 4, "env.episode_length": 10}
    train("jvrc_mixed", "mamba", "paper_author", overrides=settings, run_dir=tmp_path / "straight")
    # the same run stopped after 2 of its 4 iterations (as Ctrl-C or a study's --stop-after leaves it), resumed
    cfg = resolve("jvrc_mixed", "mamba", "paper_author", settings)
    (tmp_path / "stopped").mkdir()
    save_yaml(cfg, tmp_path / "stopped" / "config.yaml")
    make_runner(cfg, tmp_path / "stopped").learn(2)
    resumed = train("jvrc_mixed", "mamba", "paper_author", resume_from=tmp_path / "stopped" / "model_1.pt")
    assert resumed.next_iteration == 4
    straight, stopped = rows(tmp_path / "straight"), rows(tmp_path / "stopped")
    assert [float(r["learning_rate"]) for r in straight] == pytest.approx([1e-4, 0.75e-4, 0.5e-4, 0.25e-4])
    learned = ["mean_return", "learning_rate", "action_std", "Loss/value", "Loss/surrogate", "kl", "clip_fraction"]
    assert [[r[k] for k in learned] for r in stopped] == [[r[k] for k in learned] for r in straight]
    a, b = (torch.load(tmp_path / d / "model_3.pt", weights_only=True) for d in ("straight", "stopped"))
    for name in ("actor_state_dict", "critic_state_dict"):
        assert all(torch.equal(a[name][k], b[name][k]) for k in a[name])
    # both Adams travel in the checkpoint
    assert a["value_optimizer_state_dict"]["state"] and a["optimizer_state_dict"]["state"]
    # the learned std moved from the author's 0.125
    assert float(straight[-1]["action_std"]) != pytest.approx(0.125, abs=1e-9)
    assert linear_learning_rate(1e-4, 4, 4) == 0.0 and linear_learning_rate(1e-4, 5, 4) == 0.0


def test_a_checkpoint_of_the_other_optimizer_layout_is_refused_in_one_line(tmp_path):
    train("jvrc_mixed", "mlp", "paper", overrides={**SMALL, "runner.max_iterations": 1}, run_dir=tmp_path)
    runner = make_runner(resolve("jvrc_mixed", "mlp", "paper", {**SMALL, "algorithm.optimizers": "per_network"}), None)
    with pytest.raises(ValueError, match="holds one optimizer, not the two of algorithm.optimizers=per_network"):
        runner.load(str(tmp_path / "model_0.pt"))


def test_running_normalization_clips_at_ten_learns_in_training_only_and_freezes_into_the_onnx_export(tmp_path):
    norm = RunningNormalization(3)
    norm.update(torch.tensor([[0.0, 1.0, 2.0], [2.0, 1.0, 2.0]]))
    assert torch.allclose(norm.mean, torch.tensor([1.0, 1.0, 2.0])) and torch.allclose(norm.std[0], torch.tensor(1.0))
    out = norm(torch.tensor([[2.0, 1.0, 2.0], [1e6, -1e6, 2.0]]))
    assert out[0].tolist() == pytest.approx([1 / (1 + 1e-4), 0.0, 0.0]) and out[1, :2].tolist() == [10.0, -10.0]
    norm.eval()
    norm.update(torch.full((4, 3), 50.0))
    assert torch.allclose(norm.mean, torch.tensor([1.0, 1.0, 2.0]))  # frozen outside training

    settings = {**SMALL, "runner.max_iterations": 2, "model.head_init": "torch"}
    train("jvrc_mixed", "mlp", "paper_author", overrides=settings, run_dir=tmp_path)
    _, runner, _ = load_run(tmp_path)
    normalizer = runner.alg.actor.obs_normalizer
    assert isinstance(normalizer, RunningNormalization) and int(normalizer.count) == 2 * 64
    report = export_run(tmp_path, tmp_path / "policy.onnx")
    assert max(report["max_abs_err_batch1"], report["max_abs_err_batch1024"]) <= 1e-5
    obs = StepEnv(from_yaml(tmp_path / "config.yaml").env, 32, seed=5).get_observations()
    with torch.inference_mode():
        expected = runner.get_inference_policy()(obs).numpy()
    session = ort.InferenceSession(str(tmp_path / "policy.onnx"), providers=["CPUExecutionProvider"])
    got = session.run(None, {"obs": obs["policy"].numpy()})[0]
    np.testing.assert_allclose(got, expected, atol=1e-5, rtol=0)
    normalizer._mean.zero_()
    normalizer._std.fill_(1.0)
    np.testing.assert_allclose(session.run(None, {"obs": obs["policy"].numpy()})[0], got, atol=0, rtol=0)
    with torch.inference_mode():
        assert np.abs(runner.get_inference_policy()(obs).numpy() - got).max() > 1e-4


@pytest.mark.parametrize("preset", presets())
def test_every_preset_logs_the_updates_kl_and_clip_fraction(tmp_path, preset):
    train("jvrc_mixed", "mamba", preset, overrides={**SMALL, "runner.max_iterations": 1}, run_dir=tmp_path)
    [row] = rows(tmp_path)
    assert 0.0 < float(row["kl"]) < 10.0 and 0.0 <= float(row["clip_fraction"]) <= 1.0


@pytest.mark.parametrize(
    ("key", "value", "message"),
    [
        ("algorithm.optimizers", "both", "algorithm.optimizers 'both'"),
        ("algorithm.schedule", "cosine", "algorithm.schedule 'cosine'"),
        ("model.std_range", "[1.0,0.5]", "std_range must be [min, max] with 0 < min < max, got [1.0, 0.5]"),
        ("model.init_std", "9.0", "init_std 9.0 lies outside std_range"),
        ("model.obs_normalization", "online", "obs_normalization 'online'"),
    ],
)
def test_bad_author_options_are_refused_in_one_line(key, value, message, capsys, tmp_path):
    argv = [
        "--task",
        "jvrc_mixed",
        "--preset",
        "paper_author",
        "--set",
        f"{key}={value}",
        "--log-dir",
        tmp_path,
        "--ranks",
        "1",
    ]
    assert message in refusal("train", argv, capsys)


def test_a_critic_that_does_not_train_the_shared_encoder_leaves_it_to_the_policy_loss():
    runner = make_runner(
        resolve("jvrc_mixed", "mamba", "paper_author", {**SMALL, "model.critic_trains_encoder": False}), None
    )
    alg = runner.alg
    encoder = list(alg.actor.encoder.parameters())
    assert not {id(p) for p in encoder} & {id(p) for g in alg.value_optimizer.param_groups for p in g["params"]}
    obs = runner.env.get_observations()
    alg.critic(obs).pow(2).mean().backward()
    assert all(p.grad is None for p in encoder)  # the value loss stops at the encoder's output
    assert any(p.grad is not None and p.grad.abs().sum() > 0 for p in alg.critic.parameters())
    alg.actor(obs).pow(2).mean().backward()
    assert any(p.grad is not None and p.grad.abs().sum() > 0 for p in encoder)
    runner.learn(1)  # and it trains
    with pytest.raises(ValueError, match="critic_trains_encoder=False needs shared_encoder=True"):
        resolve("jvrc_mixed", "mamba", "fast", {"model.critic_trains_encoder": False})


def test_normalized_values_train_the_critic_in_units_of_the_returns_running_std(tmp_path):
    """Diagnostic of issue #43: the critic predicts (R - mean) / std of a running estimate of the returns; the rollout
    and the returns see its outputs in return units; the statistics travel in the checkpoint."""
    settings = {**SMALL, "runner.max_iterations": 2, "algorithm.normalize_value": True}
    runner = train("jvrc_mixed", "mamba", "paper_author", overrides=settings, run_dir=tmp_path / "run")
    alg = runner.alg
    norm = alg.value_normalizer
    assert int(norm.count) == 2 * 8 * 8 and float(norm.std) > 0  # every rollout's returns, before its update
    obs = runner.env.get_observations()
    with torch.inference_mode():  # as rsl-rl's runner collects
        alg.act(obs)  # the rollout stores values in return units
        torch.testing.assert_close(alg.transition.values, norm.inverse(alg.critic(obs)))
        alg.transition.clear()
        # the returns: rsl-rl's GAE on denormalized values; the update then compares normalized targets
        alg.storage.clear()
        for _ in range(alg.storage.num_transitions_per_env):
            alg.act(obs)
            obs, rewards, dones, extras = runner.env.step(alg.transition.actions)
            alg.process_env_step(obs, rewards, dones, extras)
        count = int(norm.count)
        alg.compute_returns(obs)
    assert int(norm.count) == count + 64
    returns = alg.storage.returns.clone()
    alg.update()  # in place: the storage then holds normalized returns
    torch.testing.assert_close(returns, norm.inverse(alg.storage.returns))
    saved = torch.load(tmp_path / "run" / "model_1.pt", weights_only=True)
    assert "value_normalizer_state_dict" in saved
    plain = make_runner(resolve("jvrc_mixed", "mamba", "paper_author", {**SMALL, "runner.max_iterations": 2}), None)
    with pytest.raises(ValueError, match="the other algorithm.normalize_value"):
        plain.load(str(tmp_path / "run" / "model_1.pt"))
