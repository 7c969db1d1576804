"""Actors with memory (issue #44): the Mamba memory's two modes against the reference scan and each other, rsl-rl's
recurrent path training all three memory actors unchanged, and the state carried through export and deployment."""

from __future__ import annotations

import csv
import json

import numpy as np
import pytest
import torch
from in_process import completed, refusal
from rsl_rl.modules import RNN
from rsl_rl.storage import RolloutStorage
from tensordict import TensorDict

import envs
from humam_legged.models import MambaMemoryActor, RNNActor, model_cfgs
from humam_legged.models.memory import MambaMemory, zero_state

MEMORY = ("mamba_memory", "lstm", "gru")


def test_both_modes_of_the_mamba_memory_are_the_reference_scan_of_the_token_sequence():
    """Step mode over 60 steps and sequence mode from a start state taken mid-way both equal the mixer's
    step-by-step reference over the whole token sequence (``MambaMixer.forward_reference``, the oracle of the
    two-token closed form), in float64."""
    torch.manual_seed(0)
    memory = MambaMemory(39).double()
    x = torch.randn(60, 5, 39, dtype=torch.float64)
    token = memory.proj(x)
    mixed = memory.mixer.forward_reference(memory.pre_norm(token).transpose(0, 1)).transpose(0, 1)
    reference = memory.out_norm(token + mixed)

    state, stepped = None, []
    for t in range(60):
        latent, state = memory.step(x[t], state)
        stepped.append(latent)
    assert torch.allclose(torch.stack(stepped), reference, atol=1e-12, rtol=0)

    middle = None
    for t in range(25):
        _, middle = memory.step(x[t], middle)
    tail, end = memory.sequence(x[25:], middle)
    assert torch.allclose(tail, reference[25:], atol=1e-12, rtol=0)
    assert all(torch.allclose(a, b, atol=1e-12, rtol=0) for a, b in zip(end, state, strict=True))
    with torch.no_grad():  # the scan that keeps no states for a backward (the KL replay's) computes the same
        untracked_tail, untracked_end = memory.sequence(x[25:], middle)
    assert torch.equal(untracked_tail, tail) and all(map(torch.equal, untracked_end, end))
    # the state is the scan's: a different start window changes the first steps
    shifted, _ = memory.sequence(x[25:], zero_state(memory.mixer, 5, x))
    assert (shifted[0] - reference[25]).abs().max() > 1e-3


def test_the_written_out_scan_gradient_is_autograd_through_the_loop():
    """``SelectiveScan``'s backward (the reverse recurrence) against torch's gradcheck and against autograd through
    the plain loop of the same recurrence, for every input including the start state and the final state's
    gradient."""
    from humam_legged.models.memory import SelectiveScan

    torch.manual_seed(0)
    steps, batch, inner, state = 9, 3, 5, 4
    delta = torch.rand(steps, batch, inner, dtype=torch.float64)  # a step size is positive
    a = -torch.rand(inner, state, dtype=torch.float64) * 3  # A is negative: each decay lies in (0, 1)
    dx, h0 = (
        torch.randn(steps, batch, inner, dtype=torch.float64),
        torch.randn(batch, inner, state, dtype=torch.float64),
    )
    b, c = torch.randn(2, steps, batch, state, dtype=torch.float64)
    inputs = tuple(x.requires_grad_() for x in (delta, dx, a, b, c, h0))
    assert torch.autograd.gradcheck(SelectiveScan.apply, inputs)

    def loop(delta, dx, a, b, c, h0):
        h, ys = h0, []
        for t in range(delta.shape[0]):
            h = torch.exp(delta[t].unsqueeze(-1) * a) * h + dx[t].unsqueeze(-1) * b[t].unsqueeze(1)
            ys.append((h * c[t].unsqueeze(1)).sum(-1))
        return torch.stack(ys), h

    weights = (
        torch.randn(steps, batch, inner, dtype=torch.float64),
        torch.randn(batch, inner, state, dtype=torch.float64),
    )
    outputs, grads = [], []
    for fn in (SelectiveScan.apply, loop):
        y, last = fn(*inputs)
        outputs.append((y, last))
        grads.append(torch.autograd.grad((y * weights[0]).sum() + (last * weights[1]).sum(), inputs))
    for ours, theirs in zip(outputs[0] + grads[0], outputs[1] + grads[1], strict=True):
        assert torch.allclose(ours, theirs, atol=1e-12, rtol=0)


def _actor(policy: str, env) -> torch.nn.Module:
    """The policy's actor as rsl-rl builds it, with a unit-scale last layer so that its actions are O(1)."""
    from rsl_rl.utils import resolve_class

    cfg, _ = model_cfgs(policy)
    cls, kwargs = resolve_class(cfg)
    kwargs["head_init"] = "torch"
    return cls(env.get_observations(), {"actor": ["policy"]}, "actor", env.num_actions, **kwargs)


@pytest.mark.parametrize("policy", MEMORY)
def test_step_and_sequence_mode_agree_over_a_400_step_rollout_with_resets(policy):
    """The actor steps 6 envs through 400 control steps of a real env, its state zeroed at every done (about 20
    episodes end inside); rsl-rl's RolloutStorage stores the hidden state at each step and its recurrent minibatch
    generator replays the padded trajectories from their stored start states. Every action mean agrees with the
    step-mode one to 1e-6."""
    env = envs.make("jvrc_forward", 6, seed=3, episode_length=60)
    torch.manual_seed(1)
    actor = _actor(policy, env)
    obs = env.get_observations()
    storage = RolloutStorage("rl", 6, 400, obs, [env.num_actions])
    transition = RolloutStorage.Transition()
    means, ends = [], 0
    with torch.inference_mode():
        for _ in range(400):
            transition.hidden_states = (actor.get_hidden_state(), None)
            mean = actor(obs)
            means.append(mean)
            transition.observations, transition.actions = obs, mean
            transition.values, transition.rewards = torch.zeros(6, 1), torch.zeros(6)
            transition.actions_log_prob = torch.zeros(6)
            transition.distribution_params = (mean, torch.ones_like(mean))
            obs, _, dones, _ = env.step(0.3 * torch.tanh(mean))
            transition.dones = dones
            storage.add_transition(transition)
            transition.clear()
            actor.reset(dones)
            ends += int(dones.sum())
    assert ends >= 20
    batch = next(storage.recurrent_mini_batch_generator(1, 1))
    with torch.no_grad():
        replayed = actor(batch.observations, masks=batch.masks, hidden_state=batch.hidden_states[0])
    assert replayed.shape == (400, 6, env.num_actions)
    assert (replayed - torch.stack(means)).abs().max().item() <= 1e-6


@pytest.mark.parametrize("policy", MEMORY)
def test_rsl_rl_trains_each_memory_actor_through_its_recurrent_path(tiny_run, policy):
    """A real OnPolicyRunner trains the actor unchanged: rsl-rl's own RNN module for the LSTM and the GRU, our
    MambaMemory for Mamba; the storage keeps its state per step ([steps, layers, envs, dim] per part); the
    iteration's KL and clip fraction come from the recurrent replay (finite); the critic is the MLP."""
    from humam_legged.policy.metadata import load_run

    run = tiny_run(policy)
    cfg, runner, _ = load_run(run)
    actor, critic = runner.alg._raw_actor, runner.alg._raw_critic
    assert actor.is_recurrent and not critic.is_recurrent
    if policy == "mamba_memory":
        assert isinstance(actor, MambaMemoryActor) and isinstance(actor.memory, MambaMemory)
    else:
        assert isinstance(actor, RNNActor) and isinstance(actor.rnn, RNN)
        assert isinstance(actor.rnn.rnn, torch.nn.LSTM if policy == "lstm" else torch.nn.GRU)
    progress = (run / "progress.csv").read_text().splitlines()
    header, row = progress[0].split(","), progress[-1].split(",")
    for key in ("kl", "clip_fraction"):
        column = next(i for i, name in enumerate(header) if name.endswith(key))
        assert np.isfinite(float(row[column]))
    # reset zeroes the done envs only
    obs = TensorDict({"policy": torch.randn(3, 39)}, batch_size=[3])
    actor.reset()
    with torch.inference_mode():
        actor(obs)
        before = [p.clone() for p in _parts(actor.get_hidden_state())]
        actor.reset(torch.tensor([0, 1, 0]))
    after = _parts(actor.get_hidden_state())
    for old, new in zip(before, after, strict=True):
        assert torch.all(new[:, 1] == 0) and torch.equal(new[:, [0, 2]], old[:, [0, 2]])
        assert old[:, 1].abs().sum() > 0


def _parts(state) -> tuple[torch.Tensor, ...]:
    return state if isinstance(state, tuple) else (state,)


@pytest.mark.parametrize("policy", MEMORY)
def test_the_exported_memory_policy_carries_its_state_and_refuses_a_wrong_one(tiny_run, tmp_path, policy):
    """export_run checks onnxruntime against torch over a whole 400-step rollout (episodes ending inside it); the
    file names its state in its metadata; the deploy policy keeps the state between steps, starts every rollout
    from zero (two rollouts give the same trace), and refuses a missing, wrongly batched or wrongly shaped state
    in one line."""
    import json

    from humam_legged.policy.deploy import OnnxPolicy, rollout
    from humam_legged.policy.metadata import export_run

    report = export_run(tiny_run(policy), tmp_path / "p.onnx")
    assert report["steps"] == 400 and report["episode_ends"] > 0 and report["max_scaled_err"] <= 1e-5
    policy_file = OnnxPolicy(str(tmp_path / "p.onnx"))
    assert policy_file.is_recurrent
    state = json.loads(policy_file.metadata["recurrent_state"])
    assert [s["input"] for s in state] == policy_file.state_inputs
    assert [i.name for i in policy_file.session.get_outputs()][1:] == [s["output"] for s in state]

    obs = np.zeros((2, 39), dtype=np.float32)
    with pytest.raises(ValueError, match=r"memory policy: reset\(batch\) at the episode start"):
        policy_file(obs)
    policy_file.reset(3)
    with pytest.raises(ValueError, match=r"its state holds 3 envs, the observation 2; reset\(2\)"):
        policy_file(obs)
    wrong = [np.zeros((1, 2, 7), dtype=np.float32) for _ in state]
    with pytest.raises(ValueError, match=r"of shapes \[\(1, 2, 7\).*expected"):
        policy_file.step(obs, wrong)
    policy_file.reset(2)
    first = policy_file(obs)
    second = policy_file(obs)
    assert not np.array_equal(first, second)  # the state moved on
    policy_file.reset(np.array([True, False]))
    third = policy_file(obs)
    assert np.array_equal(third[0], first[0]) and not np.array_equal(third[1], first[1])

    plan = np.array([[0.0, -0.1, 0.0, 0.0], [0.25, 0.1, 0.0, 0.0], [0.5, -0.1, 0.0, 0.0]])
    a = rollout(policy_file, plan, steps=30)
    b = rollout(policy_file, plan, steps=30)
    assert np.array_equal(a.action, b.action)


@pytest.mark.parametrize("policy", ["mamba_memory", "gru"])
def test_a_resumed_memory_run_goes_on_bit_for_bit(tmp_path, policy):
    """The checkpoint holds the actor's state with the envs' (episodes go on mid-way): a run stopped after 2 of 4
    iterations and resumed equals the straight run, row for row and weight for weight."""
    from tiny import TINY

    from humam_legged.rl.config import resolve, save_yaml
    from humam_legged.rl.training import make_runner, train

    settings = {**TINY, "runner.max_iterations": 4, "env.episode_length": 50}
    train("jvrc_mixed", policy, "memory", overrides=settings, run_dir=tmp_path / "straight")
    cfg = resolve("jvrc_mixed", policy, "memory", settings)
    (tmp_path / "stopped").mkdir()
    save_yaml(cfg, tmp_path / "stopped" / "config.yaml")
    make_runner(cfg, tmp_path / "stopped").learn(2, init_at_random_ep_len=cfg.runner.init_at_random_ep_len)
    saved = torch.load(tmp_path / "stopped" / "model_1.pt", weights_only=True)["infos"]["actor_hidden_state"]
    assert saved[0].shape[:2] == (1, 8) and any(part.abs().sum() > 0 for part in saved)
    train("jvrc_mixed", policy, "memory", resume_from=tmp_path / "stopped" / "model_1.pt")
    learned = ["mean_return", "action_std", "Loss/value", "Loss/surrogate", "kl", "clip_fraction", "targets_reached"]
    straight, stopped = (list(csv.DictReader((tmp_path / d / "progress.csv").open())) for d in ("straight", "stopped"))
    assert len(straight) == len(stopped) == 4
    assert [[r[k] for k in learned] for r in stopped] == [[r[k] for k in learned] for r in straight]
    a, b = (torch.load(tmp_path / d / "model_3.pt", weights_only=True) for d in ("straight", "stopped"))
    assert all(torch.equal(a["actor_state_dict"][k], b["actor_state_dict"][k]) for k in a["actor_state_dict"])


def test_bench_memory_update_times_each_memory_actor_and_refuses_bad_sizes(capsys):
    """The update benchmark runs every memory actor's padded-minibatch call (forward + backward, and forward alone)
    and prints one row per policy with its ratio to the LSTM; a size below 1 is refused in one line."""
    for extra in ([], ["--no-grad"]):
        out = completed("bench_memory_update", ["--steps", 5, "--envs", 4, "--repeats", 1, "--json", *extra], capsys)
        rows = json.loads(out.strip().splitlines()[-1])
        assert [r["policy"] for r in rows] == list(MEMORY)
        assert all(r["ms"] > 0 for r in rows) and next(r for r in rows if r["policy"] == "lstm")["vs_lstm"] == 1.0
    stderr = refusal("bench_memory_update", ["--envs", 0], capsys, max_lines=None)
    assert "--envs must be >= 1, got 0" in stderr


def test_a_memory_run_without_its_memory_state_in_checkpoints_restarts_its_envs(tmp_path, capsys):
    """Under ``runner.checkpoint_memory_state: false`` (what a study sets) a memory actor's checkpoint holds neither
    its per-env state nor the envs' (an episode cannot go on without its memory), so it is smaller, and the resume
    restarts every env and trains on to the end; an MLP's checkpoint keeps its envs."""
    from tiny import TINY

    from humam_legged.rl.training import train

    settings = {**TINY, "runner.max_iterations": 2, "env.episode_length": 50}
    sizes = {}
    for light in (False, True):
        run = tmp_path / f"light_{light}"
        train(
            "jvrc_mixed",
            "gru",
            "memory",
            overrides={**settings, "runner.checkpoint_memory_state": not light},
            run_dir=run,
        )
        infos = torch.load(run / "model_1.pt", weights_only=True)["infos"]
        assert ("actor_hidden_state" in infos) == ("env_state" in infos) == (not light)
        sizes[light] = (run / "model_1.pt").stat().st_size
    assert sizes[True] < sizes[False]
    capsys.readouterr()
    train(
        "jvrc_mixed",
        "gru",
        "memory",
        overrides={"runner.max_iterations": 3},
        resume_from=tmp_path / "light_True" / "model_1.pt",
    )
    assert "every env restarts" in capsys.readouterr().out
    assert len(list(csv.DictReader((tmp_path / "light_True" / "progress.csv").open()))) == 3
    train(
        "jvrc_mixed",
        "mlp",
        "memory",
        overrides={**settings, "runner.checkpoint_memory_state": False},
        run_dir=tmp_path / "mlp",
    )
    assert "env_state" in torch.load(tmp_path / "mlp" / "model_1.pt", weights_only=True)["infos"]
