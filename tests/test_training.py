"""Training on the real env with a real rsl-rl runner: checkpoints, resume, Ctrl-C, CLI errors, symmetry."""

import copy
import csv
import json
import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
import torch
from in_process import refusal
from rsl_rl.runners import OnPolicyRunner
from tiny import TINY, train_tiny

import envs
from humam_legged.rl import config
from humam_legged.rl.config import from_yaml, resolve
from humam_legged.rl.ppo import HumamPPO
from humam_legged.rl.symmetry import mirror_actions, mirror_augmentation, mirror_observations
from humam_legged.rl.training import make_runner, train

ROOT = Path(__file__).resolve().parent.parent


@pytest.mark.parametrize("policy", ["mamba", "mlp"])
def test_real_runner_trains_two_iterations_and_writes_a_checkpoint(tmp_path, policy):
    runner = train_tiny(tmp_path, policy, iterations=2)
    assert (tmp_path / "model_1.pt").is_file() and (tmp_path / "config.yaml").is_file()
    rows = list(csv.DictReader((tmp_path / "progress.csv").open()))
    assert [int(r["iteration"]) for r in rows] == [0, 1]
    assert int(rows[-1]["env_samples"]) == 2 * 8 * 8
    assert {"mean_return", "Reward/step", "targets_reached", "wall_s"} <= set(rows[0])
    assert (
        from_yaml(tmp_path / "config.yaml").to_dict()
        == resolve("jvrc_forward", policy, "fast", {**TINY, "runner.max_iterations": 2}).to_dict()
    )
    # optimizer holds each parameter once
    params = [p for g in runner.alg.optimizer.param_groups for p in g["params"]]
    assert len(params) == len({id(p) for p in params})


def test_privileged_mlp_critic_trains_on_the_real_env(tmp_path):
    overrides = {
        "env.critic_privileged": True,
        "model.shared_encoder": False,
        "model.critic_model": "mlp",
        "model.critic_hidden_dims": [256, 256],
    }
    runner = train_tiny(tmp_path, "mamba", iterations=2, overrides=overrides)
    critic = runner.alg.critic
    critic = getattr(critic, "_orig_mod", critic)
    assert type(critic).__name__ == "MLPCritic" and critic.obs_dim == 48
    assert critic.obs_normalizer.mean.shape == (48,)  # fixed constants for the 9 privileged inputs too
    assert from_yaml(tmp_path / "config.yaml").model.critic_model == "mlp"
    rows = list(csv.DictReader((tmp_path / "progress.csv").open()))
    assert [int(r["iteration"]) for r in rows] == [0, 1] and float(rows[-1]["Loss/value"]) > 0
    with pytest.raises(ValueError, match="cannot share one encoder"):
        resolve("jvrc_forward", "mamba", "paper", {"env.critic_privileged": True})


def test_fast_preset_learns_the_action_std_in_log_space(tmp_path):
    runner = train_tiny(tmp_path, "mlp", iterations=2)
    actor = runner.alg.get_policy()
    ((name, param),) = [(n, p) for n, p in actor.named_parameters() if "std" in n]
    assert name.endswith("log_std_param") and any(
        p is param for g in runner.alg.optimizer.param_groups for p in g["params"]
    )
    std = param.detach().exp()
    assert not torch.allclose(std, torch.full_like(std, 0.223))  # two updates moved it from its initial value


def test_save_load_reproduces_actions_bit_for_bit(tmp_path):
    train_tiny(tmp_path, "mamba")
    cfg = from_yaml(tmp_path / "config.yaml")
    a, b = make_runner(cfg, None), make_runner(cfg, None)
    a.load(str(tmp_path / "model_0.pt"))
    b.load(str(tmp_path / "model_0.pt"))
    obs = envs.make("jvrc_mixed", 16, seed=5).get_observations()
    pa, pb = a.get_inference_policy(), b.get_inference_policy()
    with torch.inference_mode():
        assert torch.equal(pa(obs), pb(obs))
    fresh = make_runner(cfg, None)
    with torch.inference_mode():
        assert not torch.equal(fresh.get_inference_policy()(obs), pa(obs))


def test_resume_continues_numbering_and_progress(tmp_path):
    train_tiny(tmp_path, "mlp", iterations=2)
    runner = train(
        "jvrc_forward",
        "mlp",
        "fast",
        overrides={"runner.max_iterations": 4, "algorithm.learning_rate": 1e-5},
        resume_from=tmp_path / "model_1.pt",
    )
    assert runner.next_iteration == 4
    assert runner.alg.learning_rate == 1e-5  # an explicit override beats the checkpoint's optimizer state
    assert all(g["lr"] == 1e-5 for g in runner.alg.optimizer.param_groups)
    rows = list(csv.DictReader((tmp_path / "progress.csv").open()))
    assert [int(r["iteration"]) for r in rows] == [0, 1, 2, 3]
    assert int(rows[-1]["env_samples"]) == 4 * 64
    assert torch.load(tmp_path / "model_3.pt", weights_only=True)["iter"] == 3


def test_a_checkpoint_falls_due_by_wall_clock_between_save_intervals(tmp_path):
    def saved(run_dir):
        return sorted(int(p.stem.split("_")[1]) for p in run_dir.glob("model_*.pt"))

    train_tiny(tmp_path / "interval", "mlp", iterations=3, overrides={"runner.save_interval": 100})
    assert saved(tmp_path / "interval") == [0, 2]  # the interval's first iteration and the final one
    # a due time saves every iteration it is due at, whatever the interval
    train_tiny(
        tmp_path / "timed",
        "mlp",
        iterations=3,
        overrides={"runner.save_interval": 100, "runner.save_every_minutes": 1e-9},
    )
    assert saved(tmp_path / "timed") == [0, 1, 2]
    # a time not yet due leaves the interval as it was
    train_tiny(
        tmp_path / "not_due",
        "mlp",
        iterations=3,
        overrides={"runner.save_interval": 100, "runner.save_every_minutes": 60},
    )
    assert saved(tmp_path / "not_due") == [0, 2]


def test_init_from_starts_a_new_run_from_another_runs_weights(tmp_path):
    train_tiny(tmp_path / "source", "mlp", iterations=2)
    weights = torch.load(tmp_path / "source" / "model_1.pt", weights_only=True)
    finetune = {**TINY, "runner.max_iterations": 1, "runner.init_checkpoint": str(tmp_path / "source" / "model_1.pt")}
    cfg = resolve("jvrc_forward", "mlp", "robust", finetune)
    runner = make_runner(cfg, None)
    runner.init_from(cfg.runner.init_checkpoint)
    for name in ("actor", "critic"):
        model = getattr(runner.alg, name).state_dict()
        assert all(torch.equal(model[k], v) for k, v in weights[f"{name}_state_dict"].items())
    assert runner.alg.optimizer.state_dict()["state"].keys() == weights["optimizer_state_dict"]["state"].keys()
    assert runner.next_iteration == 0 and len(runner.episode_windows) == 0  # its own count and statistics
    fresh = make_runner(resolve("jvrc_forward", "mlp", "robust", TINY), None)
    assert not torch.equal(next(fresh.alg.actor.parameters()), next(runner.alg.actor.parameters()))
    # through train(): the run records where it started, numbers its iterations from 0 and learns from there
    trained = train("jvrc_forward", "mlp", "robust", overrides=finetune, run_dir=tmp_path / "finetune")
    assert from_yaml(tmp_path / "finetune" / "config.yaml").runner.init_checkpoint.endswith("model_1.pt")
    rows = list(csv.DictReader((tmp_path / "finetune" / "progress.csv").open()))
    assert [int(r["iteration"]) for r in rows] == [0]
    assert trained.next_iteration == 1


def test_the_safe_load_restores_what_rsl_rl_load_does_and_resumes_bit_for_bit(tmp_path):
    short = {**TINY, "runner.max_iterations": 2, "env.episode_length": 6}
    train("jvrc_forward", "mamba", "fast", overrides=short, run_dir=tmp_path)
    path = str(tmp_path / "model_1.pt")
    cfg = from_yaml(tmp_path / "config.yaml")
    ours, theirs = make_runner(cfg, None), make_runner(cfg, None)
    ours.load(path)
    OnPolicyRunner.load(theirs, path)  # rsl-rl's own unpickling loader, on a file this test just wrote
    assert ours.current_learning_iteration == theirs.current_learning_iteration == 1
    saved = torch.load(path, weights_only=True)["infos"]["episode_buffers"]
    assert len(ours.episode_windows) > 0 and ours.episode_windows.state() == saved
    for a, b in ((ours.alg.actor, theirs.alg.actor), (ours.alg.critic, theirs.alg.critic)):
        assert all(torch.equal(x, y) for x, y in zip(a.state_dict().values(), b.state_dict().values(), strict=True))
    for runner in (ours, theirs):
        torch.manual_seed(7)
        runner.learn(1)
    after = [list(r.alg.actor.parameters()) + list(r.alg.critic.parameters()) for r in (ours, theirs)]
    assert all(torch.equal(x, y) for x, y in zip(*after, strict=True))


# What paper.yaml wrote out before it left the values that equal the defaults to them: the paper's settings.
PAPER_SETTINGS_FROM_DEFAULTS = {
    "algorithm.learning_rate": 1.0e-4, "algorithm.schedule": "fixed", "algorithm.num_learning_epochs": 3,
    "algorithm.num_mini_batches": 75, "algorithm.clip_param": 0.2, "algorithm.gamma": 0.99, "algorithm.lam": 0.95,
    "algorithm.entropy_coef": 0.005, "algorithm.value_loss_coef": 1.0, "algorithm.max_grad_norm": 0.5,
    "algorithm.symmetry": "off",
}  # fmt: skip
PAPER_MODEL_FROM_DEFAULTS = {
    "mamba": {"model.shared_encoder": True, "model.critic_model": "mamba", "model.learn_std": False},
    "mlp": {"model.learn_std": False},
}


@pytest.mark.parametrize("policy", ["mamba", "mlp"])
def test_the_paper_preset_resolves_as_when_it_wrote_the_defaults_out(policy):
    for task in envs.TASKS:
        written_out = {**PAPER_SETTINGS_FROM_DEFAULTS, **PAPER_MODEL_FROM_DEFAULTS[policy]}
        assert resolve(task, policy, "paper") == resolve(task, policy, "paper", written_out)
    cfg = resolve("jvrc_forward", policy, "paper")
    assert (cfg.algorithm.learning_rate, cfg.algorithm.adam_eps, cfg.runner.num_envs) == (1.0e-4, 1.0e-5, 12)


@pytest.mark.parametrize("preset", ["paper", "fast"])
def test_the_fused_adam_update_is_rsl_rl_ppo_to_float_rounding(preset, tmp_path):
    runner = make_runner(resolve("jvrc_mixed", "mamba", preset, {**TINY, "algorithm.num_mini_batches": 4}), None)
    runner.learn(1)
    alg = runner.alg
    assert isinstance(alg, HumamPPO) and all(g["fused"] for g in alg.optimizer.param_groups)
    start = copy.deepcopy((alg.actor.state_dict(), alg.critic.state_dict(), alg.optimizer.state_dict()))
    before = [p.detach().clone() for p in [*alg.actor.parameters(), *alg.critic.parameters()]]

    def update(fused: bool) -> tuple[dict, list[torch.Tensor]]:
        alg.actor.load_state_dict(start[0])
        alg.critic.load_state_dict(start[1])
        alg.optimizer.load_state_dict(copy.deepcopy(start[2]))  # it adopts the given tensors and steps them
        for group in alg.optimizer.param_groups:
            group["fused"], group["foreach"] = (True, False) if fused else (None, None)
        torch.manual_seed(3)  # the minibatch order
        losses = alg.update()[0]
        return losses, [p.detach().clone() for p in [*alg.actor.parameters(), *alg.critic.parameters()]]

    (fused_losses, fused), (plain_losses, plain) = update(True), update(False)
    assert fused_losses == pytest.approx(plain_losses, rel=1e-6)
    assert all(torch.allclose(a, b, rtol=1e-5, atol=1e-6) for a, b in zip(fused, plain, strict=True))
    assert not all(torch.equal(a, b) for a, b in zip(fused, before, strict=True))  # the update moved them
    runner.save(str(tmp_path / "model_0.pt"))
    runner.alg.optimizer.param_groups[0]["fused"] = None
    runner.load(str(tmp_path / "model_0.pt"))
    assert all(g["fused"] for g in runner.alg.optimizer.param_groups)


def test_loading_another_policy_type_fails_clearly(tmp_path):
    train_tiny(tmp_path, "mlp")
    runner = make_runner(resolve("jvrc_forward", "mamba", "fast", TINY), None)
    with pytest.raises(ValueError, match="does not match this policy"):
        runner.load(str(tmp_path / "model_0.pt"))
    with pytest.raises(FileNotFoundError):
        runner.load(str(tmp_path / "missing.pt"))


def run_cli(*args, **kwargs):
    return subprocess.run([sys.executable, str(ROOT / "scripts" / "train.py"), *args], capture_output=True, text=True)


@pytest.mark.parametrize(
    "args, message",
    [
        (["--task", "jvrc_moonwalk"], "unknown task 'jvrc_moonwalk'; valid choices: jvrc_forward"),
        (
            ["--policy", "transformer"],
            "unknown policy 'transformer'; valid choices: mamba, mlp, mamba_memory, lstm, gru",
        ),
        (
            ["--preset", "turbo"],
            "unknown preset 'turbo'; valid choices: fast, fast_paper_arch, memory, paper, paper_author, robust",
        ),
        (["--set", "algorithm.learnin_rate=1"], "unknown config key 'algorithm.learnin_rate'"),
        (["--set", "nokey"], "--set expects KEY=VALUE"),
        (["--set", "runner.save_every_minutes=-1"], "runner.save_every_minutes must be >= 0 (0: off), got -1"),
        (
            ["--resume", "--log-dir", "/nonexistent"],
            "no runs: /nonexistent/jvrc_forward (/nonexistent/jvrc_forward) does not exist",
        ),
        (
            ["--set", "env.domain_rand.friction=[1.2,0.6]"],
            "env.domain_rand.friction must be [low, high] with low <= high, got [1.2, 0.6]",
        ),
        (["--set", "algorithm.learning_rate=nan"], "algorithm.learning_rate must be finite, got nan"),
        (["--set", "env.domain_rand.push_duration=-0.2"], "env.domain_rand.push_duration must be >= 0, got -0.2"),
        (["--set", "algorithm.gamma=1.5"], "algorithm.gamma must be <= 1, got 1.5"),
    ],
)
def test_cli_rejects_bad_values_with_exit_code_2(args, message, capsys):
    stderr = refusal("train", args, capsys, max_lines=2)  # usage line + one error line, no traceback
    assert message in stderr


def test_bench_train_prints_the_json_rows_the_issue_asks_for():
    sets = [f"--set={k}={v}" for k, v in TINY.items()]
    cmd = [sys.executable, str(ROOT / "scripts" / "bench_train.py"), "--iterations", "1", "--json", *sets]
    result = subprocess.run(cmd, capture_output=True, text=True, env={**os.environ, "OMP_NUM_THREADS": "1"})
    assert result.returncode == 0, result.stderr
    rows = json.loads(result.stdout.strip().splitlines()[-1])
    assert [r["policy"] for r in rows] == ["mamba", "mlp"]
    for row in rows:
        assert row["preset"] == "fast" and row["samples_per_iteration"] == 8 * 8
        assert row["collect_s"] > 0 and row["learn_s"] > 0
        # collect_s and learn_s are rounded to 1 ms; the share and samples_per_s come from the unrounded times
        c, l, ms = row["collect_s"], row["learn_s"], 5e-4
        assert (l - ms) / (c + l) - 1e-3 <= row["learn_share"] <= (l + ms) / (c + l) + 1e-3
        assert 64 / (c + l + 2 * ms) - 0.1 <= row["samples_per_s"] <= 64 / (c + l - 2 * ms) + 0.1


def interrupt_and_load(
    cmd: list[str], log_dir: Path, after_iteration: int, process_group: bool = False
) -> tuple[str, int]:
    """Run a training command until it logs ``after_iteration``, send SIGINT, check the checkpoint.

    ``process_group`` sends the signal to the whole group, as a terminal's Ctrl-C does.
    Returns the log and the exit code.
    """
    cmd = cmd + ["--log-dir", str(log_dir), "--max-iterations", "1000"]
    cmd += [f"--set={k}={v}" for k, v in {**TINY, "runner.save_interval": 1000}.items()]
    env = {**os.environ, "OMP_NUM_THREADS": "1"}
    proc = subprocess.Popen(
        cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, env=env, start_new_session=process_group
    )
    lines = []
    deadline = time.time() + 300
    for line in proc.stdout:
        lines.append(line)
        if line.startswith(f"it {after_iteration:5d}/"):
            break
        assert time.time() < deadline, "".join(lines)
    if process_group:
        os.killpg(proc.pid, signal.SIGINT)
    else:
        proc.send_signal(signal.SIGINT)
    out, _ = proc.communicate(timeout=120)
    log = "".join(lines) + out
    run_dir = next((log_dir / "jvrc_forward").iterdir())
    last = max(run_dir.glob("model_*.pt"), key=lambda p: int(p.stem.split("_")[1]))
    saved = torch.load(last, weights_only=True)
    assert saved["iter"] >= after_iteration and "Interrupted" in log, log[-3000:]
    runner = make_runner(from_yaml(run_dir / "config.yaml"), None)
    runner.load(str(last))
    assert runner.next_iteration == saved["iter"] + 1
    return log, proc.returncode


def test_sigint_leaves_a_loadable_checkpoint(tmp_path):
    cmd = [sys.executable, str(ROOT / "scripts" / "train.py"), "--task", "jvrc_forward", "--policy", "mlp"]
    log, returncode = interrupt_and_load(cmd + ["--ranks", "1"], tmp_path, after_iteration=2)
    assert returncode == 130, log[-3000:]  # 128 + SIGINT, after the checkpoint
    # the console says what runs and where before anything else, without rsl-rl's model printout or git notes
    run_dir = next((tmp_path / "jvrc_forward").iterdir())
    head = log.splitlines()[:3]
    assert head[0] == "humam-legged: mlp policy on jvrc_forward, preset fast, seed 0, device cpu", log[:2000]
    assert "1 process, 8 envs, 8 steps per iteration (64 samples), 1000 iterations in all" in head[1]
    assert f"run directory: {run_dir}" in head[2]
    assert "MLP(" not in log and "git" not in log.lower()
    iterations = [line for line in log.splitlines() if line.startswith("it ")]
    assert "| ETA after warm-up | " in iterations[0] and re.search(r"\| ETA \d+:\d\d:\d\d \| ", iterations[2])
    # the last field says what the robot does (an untrained one: it falls, or no episode has ended yet)
    assert all(line.endswith(("no episode finished yet", "of their length)")) for line in iterations), iterations


def test_the_plain_command_runs_one_rank_per_core_with_the_envs_split(tmp_path):
    sets = [f"--set={k}={v}" for k, v in TINY.items()]
    result = run_cli("--policy", "mlp", "--ranks", "2", "--max-iterations", "2", "--log-dir", str(tmp_path), *sets)
    assert result.returncode == 0, result.stdout[-2000:] + result.stderr[-2000:]
    assert "2 ranks x 4 envs, 8 steps per iteration (64 samples)" in result.stdout
    assert "OMP_NUM_THREADS" not in result.stderr  # torchrun's warning
    run_dir = next((tmp_path / "jvrc_forward").iterdir())
    cfg = from_yaml(run_dir / "config.yaml")
    assert (cfg.runner.num_ranks, cfg.runner.num_envs) == (2, 4)
    rows = list(csv.DictReader((run_dir / "progress.csv").open()))
    assert [int(r["env_samples"]) for r in rows] == [64, 128]  # the same samples per iteration as one process


def test_a_launch_that_fails_leaves_no_run_directory(tmp_path):
    result = run_cli("--policy", "mlp", "--num-envs", "0", "--log-dir", str(tmp_path))
    assert result.returncode == 2 and "num_envs must be >= 1, got 0" in result.stderr, result.stderr
    assert not list(tmp_path.rglob("*"))


def test_mirror_is_an_involution_and_maps_a_left_step_to_a_right_step():
    obs = torch.randn(64, 39)
    actions = torch.randn(64, 12)
    assert torch.equal(mirror_observations(mirror_observations(obs)), obs)
    assert torch.equal(mirror_actions(mirror_actions(actions)), actions)
    # a real observation: the first target is the stance foot; mirroring moves it to the other side
    env = envs.make("jvrc_forward", 8, seed=0, domain_rand={"enabled": False})
    o = env.get_observations()["policy"]
    m = mirror_observations(o)
    torch.testing.assert_close(m[:, 30], -o[:, 30])  # target 1 y
    torch.testing.assert_close(m[:, 5:11], o[:, 11:17] * torch.tensor([1, -1, -1, 1, -1, 1.0]))  # legs swapped
    torch.testing.assert_close(m[:, 37:39], -o[:, 37:39])  # clock half a period on
    left_first = o[:, 30] > 0  # stance foot left -> right foot swings first
    assert left_first.any() and (~left_first).any()
    # an env whose stance target is on the left mirrors into one whose stance target is on the right
    assert torch.all(m[left_first, 30] < 0)
    # rsl-rl augmentation contract: originals first, then mirrors
    td = env.get_observations()
    aug, act = mirror_augmentation(env=env, obs=td, actions=actions[:8])
    assert aug.batch_size[0] == 16 and torch.equal(aug["policy"][:8], td["policy"])
    assert torch.equal(act[8:], mirror_actions(actions[:8]))


@pytest.mark.slow
def test_torchrun_two_cpu_ranks(tmp_path):
    cmd = [sys.executable, "-m", "torch.distributed.run", "--standalone", "--nproc_per_node=2"]
    cmd += [str(ROOT / "scripts" / "train.py"), "--policy", "mlp", "--log-dir", str(tmp_path), "--max-iterations", "2"]
    cmd += [f"--set={k}={v}" for k, v in TINY.items()]
    env = {**os.environ, "OMP_NUM_THREADS": "1"}
    result = subprocess.run(cmd, capture_output=True, text=True, timeout=600, env=env)
    assert result.returncode == 0, result.stdout[-3000:] + result.stderr[-3000:]
    run_dir = next((tmp_path / "jvrc_forward").iterdir())
    rows = list(csv.DictReader((run_dir / "progress.csv").open()))
    assert int(rows[-1]["env_samples"]) == 2 * 2 * 64  # two ranks' samples per iteration


@pytest.mark.slow
def test_torchrun_ctrl_c_leaves_a_loadable_checkpoint(tmp_path):
    # torchrun forwards its own SIGINT to the ranks, so each rank gets two; the ranks agree to stop together
    cmd = [sys.executable, "-m", "torch.distributed.run", "--standalone", "--nproc_per_node=2"]
    cmd += [str(ROOT / "scripts" / "train.py"), "--policy", "mlp"]
    log, _ = interrupt_and_load(cmd, tmp_path, after_iteration=3, process_group=True)
    assert "KeyboardInterrupt" not in log and "Connection closed" not in log, log[-3000:]


@pytest.mark.slow
def test_plain_command_ctrl_c_stops_its_ranks_and_exits_130(tmp_path):
    cmd = [sys.executable, str(ROOT / "scripts" / "train.py"), "--policy", "mlp", "--ranks", "2"]
    log, returncode = interrupt_and_load(cmd, tmp_path, after_iteration=3, process_group=True)
    assert returncode == 130, log[-3000:]
    assert "ChildFailedError" not in log and "KeyboardInterrupt" not in log, log[-3000:]
    # one Ctrl-C reads as one: one notice for both ranks, and none of rsl-rl's per-rank synchronizing lines
    assert log.count("Ctrl-C: finishing this iteration") == 1 and "Synchronizing parameters" not in log, log[-3000:]


def without_env_state(path: Path) -> None:
    """Rewrite checkpoint ``path`` as a run that saved no env state writes it (an older or multi-process one)."""
    saved = torch.load(path, weights_only=True)
    del saved["infos"]["env_state"], saved["infos"]["torch_rng_state"]
    torch.save(saved, path)


def test_resume_restores_the_episode_statistics_instead_of_dipping(tmp_path):
    short = {**TINY, "runner.max_iterations": 3, "env.episode_length": 6}
    train("jvrc_forward", "mlp", "fast", overrides=short, run_dir=tmp_path)
    without_env_state(tmp_path / "model_2.pt")  # every env restarts
    saved = torch.load(tmp_path / "model_2.pt", weights_only=True)["infos"]["episode_buffers"]
    assert len(saved["Episodes/return"]) > 0 and len(saved["Mode/forward/return"]) == len(saved["Episodes/return"])
    # one env step per iteration: no episode can finish in the resumed iteration, so its mean is the stored one
    runner = train(
        "jvrc_forward",
        "mlp",
        "fast",
        overrides={"runner.max_iterations": 4, "runner.num_steps_per_env": 1},
        resume_from=tmp_path / "model_2.pt",
    )
    restored = list(runner.episode_windows.windows["Episodes/return"])
    assert restored[: len(saved["Episodes/return"])] == saved["Episodes/return"]
    rows = list(csv.DictReader((tmp_path / "progress.csv").open()))
    assert [r["resumed"] for r in rows] == ["0", "0", "0", "1"]
    assert float(rows[3]["mean_return"]) == pytest.approx(float(rows[2]["mean_return"]))
    assert float(rows[3]["mean_return"]) == pytest.approx(sum(saved["Episodes/return"]) / len(saved["Episodes/return"]))


def flat_config(task: str, policy: str, preset: str) -> dict:
    """The resolved config of a preset as ``{"dotted.key": value}``."""

    def flat(data, prefix=""):
        for key, value in data.items():
            yield from flat(value, f"{prefix}{key}.") if isinstance(value, dict) else [(prefix + key, value)]

    return dict(flat(resolve(task, policy, preset).to_dict()))


def test_a_preset_with_a_base_holds_only_what_it_changes(tmp_path, monkeypatch):
    robust = flat_config("jvrc_mixed", "mamba", "robust")
    fast = flat_config("jvrc_mixed", "mamba", "fast")
    changed = {key for key in fast if robust[key] != fast[key]}
    keys = ("action_latency", "friction", "mass_scale", "init_joint_noise")
    assert changed == {f"env.domain_rand.{k}" for k in keys} | {"preset"}
    assert robust["env.domain_rand.action_latency"] == [0, 20] and robust["env.domain_rand.init_joint_noise"] == 0.075
    monkeypatch.setattr(config, "PRESET_DIR", tmp_path)
    (tmp_path / "a.yaml").write_text("base: b\n")
    (tmp_path / "b.yaml").write_text("base: a\n")
    with pytest.raises(ValueError, match="chain of bases comes back to 'a'"):
        config.load_preset("a")


@pytest.mark.parametrize("policy", ["mamba", "mlp"])
def test_fast_paper_arch_is_fast_with_the_papers_networks_and_nothing_else(policy):
    # issue #27's one-factor pair: against fast, only the networks may change, and each to the paper's value
    arch, fast, paper = (flat_config("jvrc_mixed", policy, p) for p in ("fast_paper_arch", "fast", "paper"))
    changed = {key for key in fast if arch[key] != fast[key]} - {"preset"}
    networks = {"env.critic_privileged", "model.learn_std"}
    if policy == "mamba":
        networks |= {"model.projection", "model.shared_encoder", "model.critic_model", "model.critic_hidden_dims"}
    assert changed == networks
    assert {key: arch[key] for key in changed} == {key: paper[key] for key in changed}
    model_keys = {key for key in paper if key.startswith("model.")} | {"env.critic_privileged"}
    assert {key: arch[key] for key in model_keys} == {key: paper[key] for key in model_keys}
    assert arch["algorithm.learning_rate"] == fast["algorithm.learning_rate"] != paper["algorithm.learning_rate"]


def test_a_resumed_curve_holds_while_only_the_short_episodes_can_have_ended(tmp_path):
    # Every env restarts on a resume from a checkpoint without the envs' state, so for an episode length only the
    # short episodes can end: falls, here made frequent by hard pushes. Their mean must not reach the curve until a
    # full-length episode can end as well.
    length, steps = 24, 4
    pushes = {
        "env.domain_rand.enabled": True,
        "env.domain_rand.push_force": 3000.0,
        "env.domain_rand.push_interval": 0.05,
    }
    fresh = {**TINY, **pushes, "runner.max_iterations": 4, "env.episode_length": length}
    train("jvrc_forward", "mlp", "fast", overrides=fresh, run_dir=tmp_path)
    without_env_state(tmp_path / "model_3.pt")
    saved = torch.load(tmp_path / "model_3.pt", weights_only=True)["infos"]["episode_buffers"]["Episodes/return"]
    assert saved
    runner = train(
        "jvrc_forward",
        "mlp",
        "fast",
        overrides={"runner.max_iterations": 4 + length // steps + 2, "runner.num_steps_per_env": steps},
        resume_from=tmp_path / "model_3.pt",
    )
    assert runner.held_iterations == length // steps and not runner.episode_windows.held
    rows = list(csv.DictReader((tmp_path / "progress.csv").open()))[4:]
    held, released = rows[: length // steps], rows[length // steps :]
    assert all(float(r["mean_return"]) == pytest.approx(sum(saved) / len(saved)) for r in held)
    lengths = list(runner.episode_windows.windows["Episodes/length"])
    assert len(lengths) > len(saved) and min(lengths[len(saved) :]) < length  # falls ended all along
    assert float(released[-1]["mean_return"]) != pytest.approx(sum(saved) / len(saved))


def test_a_resumed_run_goes_on_at_its_push_curriculum_level(tmp_path):
    rule = {"enabled": True, "start": 10.0, "step": 10.0, "pushes": 1, "raise_above": 0.0, "lower_below": 0.0}
    rule["survive_s"] = 0.025
    pushes = {"env.domain_rand.push_interval": 0.05, "env.domain_rand.push_curriculum": rule}
    runner = train_tiny(tmp_path, "mlp", iterations=2, overrides=pushes)  # every judged push raises it: 10 -> 40 N
    level = runner.env.unwrapped.push_curriculum.state()
    assert level["push_ceiling"] > 10.0
    saved = torch.load(tmp_path / "model_1.pt", weights_only=True)["infos"]["push_curriculum"]
    assert saved == level
    rows = list(csv.DictReader((tmp_path / "progress.csv").open()))
    assert float(rows[-1]["push_impulse_max"]) > 10.0 * 0.2  # N·s: the iteration's mean ceiling x 0.2 s
    resumed = make_runner(from_yaml(tmp_path / "config.yaml"), None)
    assert resumed.env.unwrapped.push_curriculum.ceiling == 10.0
    resumed.load(str(tmp_path / "model_1.pt"))
    assert resumed.env.unwrapped.push_curriculum.state() == saved


def test_grad_norms_splits_the_shared_encoders_gradient_by_loss_and_changes_no_weight():
    from humam_legged.rl.gradients import gradient_norms

    shared = {"env.critic_privileged": False, "model.critic_model": "mamba", "model.shared_encoder": True}
    runner = make_runner(resolve("jvrc_forward", "mamba", "fast", {**TINY, **shared}), None)
    before = [p.detach().clone() for p in [*runner.alg.actor.parameters(), *runner.alg.critic.parameters()]]
    norms = gradient_norms(runner, minibatches=2)
    # the surrogate trains the policy head and the encoder, never the critic; the value loss the other way round
    assert norms["surrogate"]["policy head"] > 0 and norms["surrogate"]["shared encoder"] > 0
    assert norms["surrogate"]["critic"] == 0 and norms["value"]["policy head"] == 0
    assert norms["value"]["shared encoder"] > 0 and norms["value"]["critic"] > 0
    clip = norms["clip"]
    assert clip["actor norm"] > norms["total"]["policy head"]  # the shared encoder counts in the actor's clip
    assert 0 < clip["actor clip factor"] <= 1 and 0 < clip["policy head share of the actor step"] < 1
    after = [*runner.alg.actor.parameters(), *runner.alg.critic.parameters()]
    assert all(torch.equal(a, b) for a, b in zip(before, after, strict=True))
    separate = gradient_norms(make_runner(resolve("jvrc_forward", "mlp", "fast", TINY), None), minibatches=2)
    assert separate["value"]["shared encoder"] == separate["surrogate"]["shared encoder"] == 0.0


def test_grad_norms_refuses_what_it_cannot_measure_in_one_line(tmp_path, capsys):
    assert "is not a run directory" in refusal("grad_norms", [tmp_path], capsys)
    both = refusal("grad_norms", [tmp_path, "--init", "--checkpoint", "3"], capsys)
    assert "--init measures fresh weights; --checkpoint names trained ones" in both
    assert "--minibatches must be >= 1, got 0" in refusal("grad_norms", [tmp_path, "--minibatches", "0"], capsys)


# progress.csv columns that a resume may change: when and how fast, not what was learned
TIMING_COLUMNS = {"wall_s", "resumed", "fps", "collect_s", "learn_s"}


@pytest.mark.parametrize(("policy", "privileged"), [("mamba", True), ("mlp", False)])
def test_a_resumed_run_goes_on_bit_for_bit_as_one_that_never_stopped(tmp_path, policy, privileged):
    # short episodes with pushes and randomized robots: falls, time-outs and new draws on both sides of the stop;
    # the privileged critic's observation, or the clean one the policy's noise is added to
    settings = {**TINY, "env.episode_length": 10, "env.domain_rand.push_interval": 0.1}
    settings["env.critic_privileged"] = privileged
    train_tiny(tmp_path / "straight", policy, iterations=4, overrides=settings)
    train_tiny(tmp_path / "stopped", policy, iterations=2, overrides=settings)
    resumed = train(
        "jvrc_forward", policy, "fast", overrides={"runner.max_iterations": 4},
        resume_from=tmp_path / "stopped" / "model_1.pt",
    )  # fmt: skip
    assert resumed.next_iteration == 4 and not resumed.episode_windows.held
    straight, stopped = (list(csv.DictReader((tmp_path / d / "progress.csv").open())) for d in ("straight", "stopped"))
    assert [r["resumed"] for r in stopped] == ["0", "0", "1", "0"]
    learned = [key for key in straight[0] if key not in TIMING_COLUMNS]
    assert [[r[k] for k in learned] for r in stopped] == [[r[k] for k in learned] for r in straight]
    assert all(0 < float(r["mean_episode_length"]) <= 10 for r in straight[1:])  # episodes end across the stop
    a, b = (torch.load(tmp_path / d / "model_3.pt", weights_only=True) for d in ("straight", "stopped"))
    for name in ("actor_state_dict", "critic_state_dict"):
        assert all(torch.equal(a[name][k], b[name][k]) for k in a[name])
    env_a, env_b = a["infos"]["env_state"], b["infos"]["env_state"]
    assert env_a["rng"] == env_b["rng"] and torch.equal(env_a["physics"], env_b["physics"])
    assert torch.equal(env_a["randomization"]["mass_scale"], env_b["randomization"]["mass_scale"])


def test_a_two_rank_run_resumes_bit_for_bit_as_one_that_never_stopped(tmp_path):
    # the plain command's two ranks: each rank's envs and generators travel in rank 0's checkpoint
    sets = [f"--set={k}={v}" for k, v in {**TINY, "env.episode_length": 10}.items()]
    common = ["--policy", "mlp", "--ranks", "2", *sets]
    straight = run_cli(*common, "--max-iterations", "4", "--log-dir", str(tmp_path / "straight"))
    stopped = run_cli(*common, "--max-iterations", "2", "--log-dir", str(tmp_path / "stopped"))
    assert straight.returncode == 0 and stopped.returncode == 0, stopped.stderr[-2000:]
    resumed = run_cli(
        "--policy", "mlp", "--ranks", "2", "--resume", "--max-iterations", "4", "--log-dir", str(tmp_path / "stopped")
    )  # fmt: skip
    assert resumed.returncode == 0, resumed.stdout[-2000:] + resumed.stderr[-2000:]
    assert "the envs go on where they stopped" in resumed.stdout
    runs = {d: next((tmp_path / d / "jvrc_forward").iterdir()) for d in ("straight", "stopped")}
    rows = {d: list(csv.DictReader((run / "progress.csv").open())) for d, run in runs.items()}
    learned = [key for key in rows["straight"][0] if key not in TIMING_COLUMNS]
    assert [[r[k] for k in learned] for r in rows["stopped"]] == [[r[k] for k in learned] for r in rows["straight"]]
    assert all(0 < float(r["mean_episode_length"]) <= 10 for r in rows["straight"][1:])  # episodes end across it
    a, b = (torch.load(runs[d] / "model_3.pt", weights_only=True) for d in ("straight", "stopped"))
    for name in ("actor_state_dict", "critic_state_dict"):
        assert all(torch.equal(a[name][k], b[name][k]) for k in a[name])
    assert len(a["infos"]["rank_states"]) == 2


def test_a_bad_value_is_refused_once_before_the_ranks_start_and_writes_nothing(tmp_path):
    # the plain command's two ranks would each print it, after the run directory was made
    result = run_cli("--ranks", "2", "--set", "env.domain_rand.friction=[1.2,0.6]", "--log-dir", str(tmp_path))
    assert result.returncode == 2 and result.stderr.strip().splitlines() == [
        "train.py: error: env.domain_rand.friction must be [low, high] with low <= high, got [1.2, 0.6]"
    ]
    assert not any(tmp_path.iterdir())
    # a resume's --set is checked against the run's config before its ranks start, too
    train_tiny(tmp_path / "jvrc_forward" / "run", "mlp", overrides={"runner.max_iterations": 1})
    result = run_cli("--ranks", "2", "--resume", "--policy", "mlp", "--log-dir", str(tmp_path), "--set", "gamma=x")
    assert result.returncode == 2 and len(result.stderr.strip().splitlines()) == 1, result.stderr
    result = run_cli(
        "--ranks", "2", "--resume", "--policy", "mlp", "--log-dir", str(tmp_path), "--set", "algorithm.lam=-1"
    )  # fmt: skip
    assert result.returncode == 2 and result.stderr.strip().splitlines() == [
        "train.py: error: algorithm.lam must be >= 0, got -1.0"
    ]


def test_the_console_stage_reads_the_episodes_length_and_targets():
    from humam_legged.rl.progress import stage

    assert stage(float("nan"), float("nan"), 400) == "no episode finished yet"
    assert stage(100.0, 0.0, 400) == "falls early (episodes last 25% of their length)"
    assert stage(390.0, 0.4, 400) == "keeps its balance, not yet stepping to its targets"
    assert stage(390.0, 2.0, 400) == "starts stepping to its targets"
    assert stage(390.0, 9.0, 400) == "walks to its targets"
