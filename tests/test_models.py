"""Tests of humam_legged.models: Mamba closed form vs scan, encoder options, rsl-rl integration, export."""

from __future__ import annotations

import copy
import math
import os
from dataclasses import dataclass
from pathlib import Path

import pytest
import rsl_rl
import torch
from rsl_rl.env import VecEnv
from rsl_rl.runners import OnPolicyRunner
from tensordict import TensorDict

from envs.mdp.observations import observation_layout
from humam_legged.models import (
    MambaActor,
    MambaCritic,
    MambaMixer,
    MLPActor,
    PaperGateMixer,
    TokenMambaEncoder,
    model_cfgs,
    selective_scan_reference,
)
from humam_legged.models import obs_mean as layout_mean
from humam_legged.models import obs_std as layout_std
from humam_legged.policy.export import export_policy_onnx, strip_source_traces

LAYOUT = observation_layout("jvrc1")
OBS_DIM = LAYOUT.num_obs
HALF_SITTING_POSE = tuple(LAYOUT.robot.nominal_pose.tolist())


def obs_mean(privileged: bool = False) -> torch.Tensor:
    return layout_mean(LAYOUT, privileged)


def obs_std(privileged: bool = False) -> torch.Tensor:
    return layout_std(LAYOUT, privileged)


NUM_ENVS = 8
NUM_ACTIONS = 12


# --------------------------------------------------------------------------------------------------
# Mamba mixer: closed form (L = 2) vs step-by-step reference scan
# --------------------------------------------------------------------------------------------------


def _trained_like(mixer: MambaMixer, seed: int = 1) -> MambaMixer:
    """Move parameters away from init: Δ = softplus(bias) ≈ 1, spread A, random D / conv bias."""
    g = torch.Generator().manual_seed(seed)
    with torch.no_grad():
        mixer.dt_proj.bias.copy_(math.log(math.e - 1.0) + 0.3 * torch.randn(mixer.d_inner, generator=g))
        mixer.A_log.copy_(torch.empty_like(mixer.A_log).uniform_(-3.0, 0.7, generator=g))  # A in [-2, -0.05]
        mixer.D.copy_(torch.randn(mixer.d_inner, generator=g))
        mixer.conv1d.bias.copy_(0.5 * torch.randn(mixer.d_inner, generator=g))
        mixer.in_proj.weight.mul_(2.0)
    return mixer


@pytest.mark.parametrize("trained", [False, True])
def test_closed_form_forward_matches_scan(trained: bool) -> None:
    torch.manual_seed(0)
    mixer = MambaMixer(128)
    if trained:
        _trained_like(mixer)
    u = torch.randn(32, 2, 128)
    y_closed = mixer(u)
    y_scan = mixer.forward_reference(u)
    assert y_closed.shape == (32, 2, 128)
    assert y_closed.abs().max() > 1e-2  # not trivially zero
    assert (y_closed - y_scan).abs().max().item() <= 1e-6


@pytest.mark.parametrize("dtype", [torch.float32, torch.float64])
@pytest.mark.parametrize("trained", [False, True])
def test_closed_form_gradients_match_scan(trained: bool, dtype: torch.dtype) -> None:
    torch.manual_seed(0)
    mixer = MambaMixer(128).to(dtype)
    if trained:
        _trained_like(mixer)
    u = torch.randn(16, 2, 128, dtype=dtype)
    weight = torch.randn(16, 2, 128, dtype=dtype)

    def grads(fn) -> dict[str, torch.Tensor]:
        mixer.zero_grad()
        x = u.clone().requires_grad_(True)
        (fn(x) * weight).sum().backward()
        out = {n: p.grad.clone() for n, p in mixer.named_parameters()}
        out["input"] = x.grad.clone()
        return out

    g_closed = grads(mixer)
    g_scan = grads(mixer.forward_reference)
    assert set(g_closed) == set(g_scan)
    for name, g in g_closed.items():
        scale = max(1.0, g_scan[name].abs().max().item())
        err = (g - g_scan[name]).abs().max().item()
        # fp32: 1e-6 relative to the gradient scale; fp64 shows the two are the same function
        assert err <= (1e-6 if dtype == torch.float32 else 1e-12) * scale, (name, err, scale)
        if name != "conv1d.weight":
            assert g.abs().max() > 0, name
    # With two tokens the first two conv taps only ever multiply the causal zero padding.
    assert g_closed["conv1d.weight"][..., :2].abs().max() == 0
    assert g_closed["conv1d.weight"][..., 2:].abs().max() > 0


def test_reference_scan_general_length_and_causality() -> None:
    torch.manual_seed(0)
    mixer = _trained_like(MambaMixer(32, d_state=8))
    u = torch.randn(4, 5, 32)
    y = mixer(u)  # L = 5 goes through the reference scan
    # Causal: a prefix gives the same outputs; the 2-token closed form agrees with the L = 5 scan's prefix.
    assert (mixer.forward_reference(u[:, :3]) - y[:, :3]).abs().max() <= 1e-6
    assert (mixer(u[:, :2]) - y[:, :2]).abs().max() <= 1e-6
    # Perturbing token 1 leaves output 0 unchanged in the closed form.
    u2 = u[:, :2].clone()
    u2[:, 1] += 1.0
    assert torch.equal(mixer(u2)[:, 0], mixer(u[:, :2])[:, 0])


def test_selective_scan_reference_first_steps_by_hand() -> None:
    torch.manual_seed(0)
    x, delta = torch.randn(2, 2, 3), torch.rand(2, 2, 3) + 0.1
    a, b, c, d = -torch.rand(3, 4), torch.randn(2, 2, 4), torch.randn(2, 2, 4), torch.randn(3)
    y = selective_scan_reference(x, delta, a, b, c, d)
    h0 = (delta[:, 0] * x[:, 0]).unsqueeze(-1) * b[:, 0].unsqueeze(1)
    decay = torch.exp(delta[:, 1].unsqueeze(-1) * a)
    h1 = decay * h0 + (delta[:, 1] * x[:, 1]).unsqueeze(-1) * b[:, 1].unsqueeze(1)
    assert torch.allclose(y[:, 0], (h0 * c[:, 0].unsqueeze(1)).sum(-1) + d * x[:, 0], atol=1e-6)
    assert torch.allclose(y[:, 1], (h1 * c[:, 1].unsqueeze(1)).sum(-1) + d * x[:, 1], atol=1e-6)


def test_mixer_parameters_match_mamba_simple() -> None:
    torch.manual_seed(0)
    m = MambaMixer(128)
    shapes = {n: tuple(p.shape) for n, p in m.named_parameters()}
    assert shapes == {
        "A_log": (256, 16),
        "D": (256,),
        "in_proj.weight": (512, 128),
        "conv1d.weight": (256, 1, 4),
        "conv1d.bias": (256,),
        "x_proj.weight": (8 + 32, 256),
        "dt_proj.weight": (256, 8),
        "dt_proj.bias": (256,),
        "out_proj.weight": (128, 256),
    }
    assert sum(p.numel() for p in m.parameters()) == 116_480
    dt = torch.nn.functional.softplus(m.dt_proj.bias)
    assert dt.min() >= 1e-3 - 1e-7 and dt.max() <= 0.1 + 1e-6
    assert m.dt_proj.weight.abs().max() <= 8**-0.5
    assert torch.allclose(m.A_log, torch.log(torch.arange(1, 17.0)).expand(256, 16))
    assert torch.equal(m.D, torch.ones(256))


def test_paper_gate_matches_eq15_and_differs_from_mamba() -> None:
    torch.manual_seed(0)
    gate = PaperGateMixer(16)
    u = torch.randn(5, 2, 16)
    g = torch.sigmoid(gate.gates(u)).chunk(4, dim=-1)  # σ(W_A u), σ(W_B u), σ(W_C u), σ(W_D u)
    x1 = g[1][:, 0] * u[:, 0]  # x_1 = σ(W_A u_0) x_0 + σ(W_B u_0) u_0 with x_0 = 0
    expected = torch.stack([g[3][:, 0] * u[:, 0], g[2][:, 1] * x1 + g[3][:, 1] * u[:, 1]], dim=1)
    assert torch.allclose(gate(u), expected, atol=1e-7)

    obs = torch.randn(6, OBS_DIM)
    torch.manual_seed(1)
    enc_gate = TokenMambaEncoder(mixer="paper_gate")
    torch.manual_seed(1)
    enc_mamba = TokenMambaEncoder(mixer="mamba")
    z_gate, z_mamba = enc_gate(obs), enc_mamba(obs)
    assert z_gate.shape == z_mamba.shape == (6, 256)
    assert torch.isfinite(z_gate).all()
    assert (z_gate - z_mamba).abs().max() > 1e-3
    z_gate.sum().backward()
    assert enc_gate.mixer.gates.weight.grad.abs().max() > 0


@pytest.mark.parametrize("mixer", ["mamba", "paper_gate"])
@pytest.mark.parametrize("norm", ["prenorm_residual", "post_ln"])
@pytest.mark.parametrize("order", ["robot_first", "external_first"])
def test_encoder_options_and_causality(mixer: str, norm: str, order: str) -> None:
    torch.manual_seed(0)
    enc = TokenMambaEncoder(d_model=32, mixer=mixer, norm=norm, token_order=order)
    obs = torch.randn(4, OBS_DIM)
    z = enc(obs)
    assert z.shape == (4, 64)
    # The first token's output sees only the first token's input (causal scan).
    first = slice(0, 29) if order == "robot_first" else slice(29, 39)
    second = slice(29, 39) if order == "robot_first" else slice(0, 29)
    obs2 = obs.clone()
    obs2[:, second] += 1.0
    z2 = enc(obs2)
    assert torch.equal(z[:, :32], z2[:, :32])
    assert (z[:, 32:] - z2[:, 32:]).abs().max() > 1e-4
    obs3 = obs.clone()
    obs3[:, first] += 1.0
    assert (enc(obs3)[:, 32:] - z[:, 32:]).abs().max() > 1e-4  # the second output sees both tokens


def test_concat_projection_builds_both_tokens_from_the_whole_state() -> None:
    torch.manual_seed(0)
    obs = torch.randn(4, OBS_DIM)
    external_changed = obs.clone()
    external_changed[:, 29:] += 1.0
    for projection, first_token_moves in (("split", False), ("concat", True)):
        enc = TokenMambaEncoder(d_model=32, projection=projection)
        assert enc.robot_proj[0].in_features == (29 if projection == "split" else OBS_DIM)
        assert enc.external_proj[0].in_features == (10 if projection == "split" else OBS_DIM)
        # the robot token's output (first, causal) sees the footsteps and clock only through a concat projection
        moved = (enc(obs)[:, :32] - enc(external_changed)[:, :32]).abs().max() > 1e-4
        assert bool(moved) == first_token_moves
    with pytest.raises(ValueError, match="projection"):
        TokenMambaEncoder(projection="late")


def test_fixed_normalization_constants_and_modes() -> None:
    mean, std = obs_mean(), obs_std()
    assert mean.shape == std.shape == (OBS_DIM,)
    assert torch.allclose(mean[5:17], torch.tensor(HALF_SITTING_POSE))
    assert torch.allclose(mean[5:8], torch.tensor([-0.5236, 0.0, 0.0]), atol=5e-5)  # hip pitch -30 deg
    assert mean[[0, 1, 2, 3, 4]].abs().max() == 0 and mean[17:].abs().max() == 0
    assert torch.equal(std[:2], torch.full((2,), 0.2)) and torch.equal(std[2:5], torch.ones(3))
    assert torch.equal(std[5:17], torch.full((12,), 0.5)) and torch.equal(std[17:29], torch.full((12,), 4.0))
    assert torch.equal(std[29:], torch.ones(10))

    enc = TokenMambaEncoder(obs_normalization="fixed")
    assert torch.equal(enc.obs_normalizer(mean.unsqueeze(0)), torch.zeros(1, OBS_DIM))
    assert "obs_normalizer.mean" in enc.state_dict()  # baked in as buffers
    with pytest.raises(ValueError, match="unknown obs_normalization 'bogus'; valid choices: fixed"):
        TokenMambaEncoder(obs_normalization="bogus")
    with pytest.raises(ValueError, match="unknown mixer 's4'; valid choices: mamba, paper_gate"):
        TokenMambaEncoder(mixer="s4")


def test_fixed_normalization_covers_the_privileged_critic_inputs() -> None:
    from humam_legged.models.normalization import make_obs_normalizer

    privileged_dim = LAYOUT.num_privileged
    assert privileged_dim == 9
    norm = make_obs_normalizer("fixed", OBS_DIM + privileged_dim)
    assert torch.equal(norm.mean[:OBS_DIM], obs_mean()) and torch.equal(norm.std[:OBS_DIM], obs_std())
    assert torch.equal(norm.mean[OBS_DIM:], torch.tensor(LAYOUT.normalization_mean[OBS_DIM:], dtype=torch.float32))
    # a standing robot (pelvis 0.80 m above the soles, half its weight on each foot, nominal friction) maps to 0
    standing = torch.cat([obs_mean(), torch.tensor([0.0, 0.0, 0.0, 0.8, 0.5, 0.5, 0.9, 0.0, 0.0])])
    assert norm(standing).abs().max() < 1e-6
    with pytest.raises(ValueError, match="jvrc1's 39-dim.*48-dim.*got 40"):
        make_obs_normalizer("fixed", OBS_DIM + 1)
    h1 = make_obs_normalizer("fixed", 35, "h1")  # a robot of 10 leg joints: its own constants
    assert torch.equal(h1.mean[5:15], torch.tensor(observation_layout("h1").robot.nominal_pose, dtype=torch.float32))


def test_empirical_normalization_shared_encoder_updates_once() -> None:
    torch.manual_seed(0)
    obs = TensorDict({"policy": torch.randn(NUM_ENVS, OBS_DIM) * 3 + 1}, batch_size=[NUM_ENVS])
    groups = {"actor": ["policy"], "critic": ["policy"]}
    actor = MambaActor(obs, groups, "actor", NUM_ACTIONS, d_model=16, obs_normalization="empirical")
    critic = MambaCritic(obs, groups, "critic", 1, obs_normalization="empirical")
    actor.train()
    critic.train()
    actor.update_normalization(obs)
    critic.update_normalization(obs)
    norm = actor.encoder.obs_normalizer
    assert norm.count.item() == NUM_ENVS  # updated once, by the owner only
    assert torch.allclose(norm.mean, obs["policy"].mean(0), atol=1e-5)


# --------------------------------------------------------------------------------------------------
# Shared encoder mechanics (no runner)
# --------------------------------------------------------------------------------------------------


def _obs(n: int = NUM_ENVS) -> TensorDict:
    x = torch.randn(n, OBS_DIM)
    return TensorDict({"policy": x, "critic": x.clone()}, batch_size=[n])


GROUPS = {"actor": ["policy"], "critic": ["critic"]}


def test_shared_encoder_is_registered_once_and_deepcopies_together() -> None:
    obs = _obs()
    actor = MambaActor(obs, GROUPS, "actor", NUM_ACTIONS)
    critic = MambaCritic(obs, GROUPS, "critic", 1)
    assert critic.encoder is actor.encoder and not critic.owns_encoder
    enc_ids = {id(p) for p in actor.encoder.parameters()}
    assert enc_ids <= {id(p) for p in actor.parameters()}
    assert not enc_ids & {id(p) for p in critic.parameters()}
    assert not any(k.startswith("encoder.") for k in critic.state_dict())
    assert sum(p.numel() for p in critic.parameters()) == 256 * 256 + 256 + 256 + 1
    assert "shared with the actor" in repr(critic)

    actor(obs, stochastic_output=True).sum()  # leaves a non-leaf cached Normal (rsl-rl caches it)
    a2, c2 = copy.deepcopy((actor, critic))
    assert c2.encoder is a2.encoder and a2.encoder is not actor.encoder
    assert torch.equal(c2(obs), critic(obs)) and torch.equal(a2(obs), actor(obs))
    assert actor.distribution._distribution is not None  # the original keeps its cache
    c3 = copy.deepcopy(critic)  # alone: gets a private copy of the encoder
    assert c3.encoder is not actor.encoder and torch.equal(c3(obs), critic(obs))


def test_shared_critic_needs_actor_and_matching_options() -> None:
    obs = _obs()
    with pytest.raises(RuntimeError, match="built right after a MambaActor"):
        MambaCritic(obs, GROUPS, "critic", 1)
    actor = MambaActor(obs, GROUPS, "actor", NUM_ACTIONS, d_model=64)  # keep alive: the offer is a weakref
    with pytest.raises(ValueError, match="d_model"):
        MambaCritic(obs, GROUPS, "critic", 1, d_model=128)
    actor = MambaActor(obs, GROUPS, "actor", NUM_ACTIONS)
    assert MambaCritic(obs, GROUPS, "critic", 1, d_model=128).encoder is actor.encoder
    actor = MambaActor(obs, GROUPS, "actor", NUM_ACTIONS)
    with pytest.raises(RuntimeError):
        MambaCritic(_obs(), GROUPS, "critic", 1)  # a different obs object: not the actor's runner


def test_separate_encoders() -> None:
    obs = _obs()
    actor = MambaActor(obs, GROUPS, "actor", NUM_ACTIONS, shared_encoder=False)
    critic = MambaCritic(obs, GROUPS, "critic", 1, shared_encoder=False)
    assert critic.owns_encoder and critic.encoder is not actor.encoder
    assert any(k.startswith("encoder.") for k in critic.state_dict())


# --------------------------------------------------------------------------------------------------
# Model cfgs
# --------------------------------------------------------------------------------------------------


def test_model_cfgs() -> None:
    actor, critic = model_cfgs("mamba")
    assert actor["class_name"] == "humam_legged.models:MambaActor"
    assert critic["class_name"] == "humam_legged.models:MambaCritic"
    assert actor["hidden_dims"] == [256] and critic["hidden_dims"] == [256]
    assert actor["d_model"] == 128 and actor["shared_encoder"] and critic["shared_encoder"]
    assert actor["distribution_cfg"]["init_std"] == pytest.approx(0.223)
    assert actor["distribution_cfg"]["learn_std"] is False
    assert "distribution_cfg" not in critic
    mlp_actor, mlp_critic = model_cfgs("mlp", learn_std=True)
    assert mlp_actor["hidden_dims"] == [256, 256] and mlp_critic["hidden_dims"] == [256, 256]
    assert mlp_actor["obs_normalization"] == "fixed" and mlp_actor["distribution_cfg"]["learn_std"] is True
    with pytest.raises(ValueError, match="unknown policy 'rnn'; valid choices: mamba, mlp, mamba_memory, lstm, gru"):
        model_cfgs("rnn")
    with pytest.raises(ValueError, match="unknown norm 'layer'"):
        model_cfgs("mamba", norm="layer")
    with pytest.raises(TypeError, match="d_model"):
        model_cfgs("mlp", d_model=64)
    actor, critic = model_cfgs("mamba", shared_encoder=False, critic_model="mlp", critic_hidden_dims=(256, 256))
    assert actor["class_name"] == "humam_legged.models:MambaActor" and not actor["shared_encoder"]
    assert critic["class_name"] == "humam_legged.models:MLPCritic" and critic["hidden_dims"] == [256, 256]
    assert "d_model" not in critic and "shared_encoder" not in critic
    with pytest.raises(ValueError, match="critic_model='mlp'.*shared_encoder=False"):
        model_cfgs("mamba", critic_model="mlp")
    with pytest.raises(ValueError, match="unknown critic_model 'lstm'"):
        model_cfgs("mamba", shared_encoder=False, critic_model="lstm")


def test_param_counts() -> None:
    obs = _obs()
    actor = MambaActor(obs, GROUPS, "actor", NUM_ACTIONS)
    MambaCritic(obs, GROUPS, "critic", 1)
    mlp = MLPActor(obs, GROUPS, "actor", NUM_ACTIONS)
    # + 12 for the action std (present, but not trained by default)
    assert sum(p.numel() for p in actor.parameters()) == 190_860 + NUM_ACTIONS
    assert sum(p.numel() for p in mlp.parameters()) == 79_116 + NUM_ACTIONS
    assert not actor.distribution.std_param.requires_grad


# --------------------------------------------------------------------------------------------------
# rsl-rl integration with a fake VecEnv
# --------------------------------------------------------------------------------------------------


@dataclass
class FakeEnvCfg:
    num_envs: int = NUM_ENVS
    episode_length: int = 12


class FakeVecEnv(VecEnv):
    """Random linear dynamics with HuMam's obs/action sizes; auto-resets inside step()."""

    def __init__(self, seed: int = 0) -> None:
        self.cfg = FakeEnvCfg()
        self.num_envs = NUM_ENVS
        self.num_actions = NUM_ACTIONS
        self.max_episode_length = self.cfg.episode_length
        self.device = "cpu"
        self.gen = torch.Generator().manual_seed(seed)
        self.mix = 0.2 * torch.randn(NUM_ACTIONS, OBS_DIM, generator=self.gen)
        self.state = obs_mean() + obs_std() * torch.randn(NUM_ENVS, OBS_DIM, generator=self.gen)
        self.episode_length_buf = torch.zeros(NUM_ENVS, dtype=torch.long)

    def get_observations(self) -> TensorDict:
        return TensorDict({"policy": self.state.clone(), "critic": self.state.clone()}, batch_size=[NUM_ENVS])

    def step(self, actions: torch.Tensor) -> tuple[TensorDict, torch.Tensor, torch.Tensor, dict]:
        noise = torch.randn(NUM_ENVS, OBS_DIM, generator=self.gen)
        self.state = 0.9 * self.state + 0.1 * (obs_mean() + obs_std() * noise) + actions @ self.mix
        rewards = 1.0 - (actions**2).sum(-1) - 0.1 * self.state[:, :2].abs().sum(-1)
        self.episode_length_buf += 1
        time_outs = self.episode_length_buf >= self.max_episode_length
        terminated = torch.rand(NUM_ENVS, generator=self.gen) < 0.05
        dones = time_outs | terminated
        if dones.any():
            fresh = obs_mean() + obs_std() * torch.randn(NUM_ENVS, OBS_DIM, generator=self.gen)
            self.state = torch.where(dones.unsqueeze(-1), fresh, self.state)
            self.episode_length_buf = torch.where(dones, 0, self.episode_length_buf)
        extras = {"time_outs": time_outs, "log": {"Metrics/fake": rewards.mean()}}
        return self.get_observations(), rewards, dones.long(), extras


def _train_cfg(policy: str) -> dict:
    actor, critic = model_cfgs(policy)
    return {
        "num_steps_per_env": 8,
        "save_interval": 50,
        "obs_groups": {"actor": ["policy"], "critic": ["critic"]},
        "algorithm": {
            "class_name": "PPO",
            "num_learning_epochs": 2,
            "num_mini_batches": 2,
            "learning_rate": 3e-4,
            "entropy_coef": 0.0,
            "schedule": "fixed",
        },
        "actor": actor,
        "critic": critic,
    }


@pytest.fixture(scope="module", params=["mamba", "mlp"])
def trained(request) -> dict:
    """A runner per policy trained for 2 PPO iterations, with the encoder parameters before training."""
    policy = request.param
    torch.manual_seed(0)
    env = FakeVecEnv(seed=0)
    cfg = _train_cfg(policy)
    runner = OnPolicyRunner(env, cfg, log_dir=None, device="cpu")
    before = {n: p.detach().clone() for n, p in runner.alg.actor.named_parameters()}
    runner.learn(num_learning_iterations=2)
    return dict(policy=policy, env=env, cfg=cfg, runner=runner, before=before)


def test_runner_trains_and_optimizer_has_no_duplicates(trained: dict) -> None:
    alg = trained["runner"].alg
    assert trained["runner"].current_learning_iteration == 1
    opt_params = [p for group in alg.optimizer.param_groups for p in group["params"]]
    opt_ids = [id(p) for p in opt_params]
    unique_model_ids = {id(p) for p in list(alg.actor.parameters()) + list(alg.critic.parameters())}
    assert len(opt_ids) == len(set(opt_ids)) == len(unique_model_ids)
    # parameters moved during the update (std is fixed, so it must not)
    after = dict(alg.actor.named_parameters())
    moved = [n for n, p in after.items() if not torch.equal(p, trained["before"][n])]
    assert "mlp.0.weight" in moved and "distribution.std_param" not in moved
    assert torch.allclose(alg.actor.distribution.std_param, torch.full((NUM_ACTIONS,), 0.223))
    if trained["policy"] == "mamba":
        assert alg.critic.encoder is alg.actor.encoder
        for p in alg.actor.encoder.parameters():
            assert opt_ids.count(id(p)) == 1
        assert "encoder.mixer.in_proj.weight" in moved and "encoder.robot_proj.0.weight" in moved


@pytest.mark.parametrize("trained", ["mamba"], indirect=True)
def test_value_and_surrogate_gradients_reach_shared_encoder(trained: dict) -> None:
    runner, env = trained["runner"], trained["env"]
    actor, critic = runner.alg.actor, runner.alg.critic
    actor.train()
    critic.train()
    obs = env.get_observations()
    probes = ["robot_proj.0.weight", "external_proj.0.weight", "mixer.in_proj.weight", "mixer.A_log"]
    probes += ["mixer.D", "mixer.out_proj.weight", "out_norm.weight"]

    def encoder_grads() -> dict[str, torch.Tensor | None]:
        named = dict(actor.encoder.named_parameters())
        return {n: named[n].grad for n in probes}

    # pure value loss
    actor.zero_grad(set_to_none=True)
    critic.zero_grad(set_to_none=True)
    value_loss = (critic(obs) - torch.randn(NUM_ENVS, 1)).pow(2).mean()
    value_loss.backward()
    for name, g in encoder_grads().items():
        assert g is not None and g.abs().max() > 0, f"value loss does not reach encoder.{name}"
    assert actor.mlp[0].weight.grad is None  # value loss touches no actor-head parameter

    # pure surrogate loss
    actor.zero_grad(set_to_none=True)
    critic.zero_grad(set_to_none=True)
    actions = actor(obs, stochastic_output=True).detach()
    log_prob = actor.get_output_log_prob(actions)
    advantages = torch.randn(NUM_ENVS)
    surrogate = -(advantages * torch.exp(log_prob - log_prob.detach())).mean()
    surrogate.backward()
    for name, g in encoder_grads().items():
        assert g is not None and g.abs().max() > 0, f"surrogate does not reach encoder.{name}"
    assert critic.mlp[0].weight.grad is None
    actor.zero_grad(set_to_none=True)


def test_save_load_reproduces_actions_bitwise(trained: dict, tmp_path: Path) -> None:
    runner, env = trained["runner"], trained["env"]
    path = tmp_path / "model.pt"
    runner.save(str(path))
    torch.manual_seed(123)  # different init in the fresh runner
    fresh = OnPolicyRunner(FakeVecEnv(seed=1), trained["cfg"], log_dir=None, device="cpu")
    obs = env.get_observations()
    policy = runner.get_inference_policy()
    assert not torch.equal(fresh.get_inference_policy()(obs), policy(obs))
    fresh.load(str(path))
    assert fresh.current_learning_iteration == runner.current_learning_iteration
    new_policy = fresh.get_inference_policy()
    assert torch.equal(new_policy(obs), policy(obs))
    assert torch.equal(fresh.alg.critic(obs), runner.alg.critic(obs))
    if trained["policy"] == "mamba":
        assert fresh.alg.critic.encoder is fresh.alg.actor.encoder
    torch.manual_seed(7)
    a1 = policy(obs, stochastic_output=True)
    torch.manual_seed(7)
    a2 = new_policy(obs, stochastic_output=True)
    assert torch.equal(a1, a2)


def test_onnx_export_matches_torch(trained: dict, tmp_path: Path) -> None:
    ort = pytest.importorskip("onnxruntime")
    actor = copy.deepcopy(trained["runner"].alg.actor).eval()
    with torch.no_grad():
        actor.mlp[-1].weight.mul_(100.0)  # undo the 0.01 output init so the check sees O(1) actions
    exporters = [True, False] if trained["policy"] == "mamba" else [True]
    for dynamo in exporters:
        path = export_policy_onnx(actor, tmp_path / f"policy_{dynamo}.onnx", dynamo=dynamo)
        assert not (tmp_path / f"policy_{dynamo}.onnx.data").exists()  # weights inside the file
        exported = Path(path).read_bytes()
        for directory in (ROOT, Path(rsl_rl.__file__).parent):  # no source trace: the file is the same from any clone
            assert os.fspath(directory).encode() not in exported, (dynamo, directory)
        session = ort.InferenceSession(path, providers=["CPUExecutionProvider"])
        for batch in (1, 7):
            x = obs_mean() + obs_std() * torch.randn(batch, OBS_DIM)
            (onnx_out,) = session.run(None, {"obs": x.numpy()})
            with torch.no_grad():
                torch_out = actor(TensorDict({"policy": x}, batch_size=[batch])).numpy()
            assert onnx_out.shape == (batch, NUM_ACTIONS)
            assert abs(torch_out).max() > 1e-2
            assert abs(onnx_out - torch_out).max() <= 1e-5, (dynamo, batch)


def test_strip_source_traces_reaches_nodes_nested_in_functions(tmp_path: Path) -> None:
    onnx = pytest.importorskip("onnx")
    from onnx import helper

    def traced(node):  # a node as torch's exporter leaves it: its stack trace and a doc string
        node.doc_string = 'File "/home/builder/checkout/model.py", line 1'
        node.metadata_props.add(key="pkg.torch.onnx.stack_trace", value='File "/home/builder/checkout/model.py"')
        node.metadata_props.add(key="namespace", value="kept")
        return node

    branch = helper.make_graph([traced(helper.make_node("Identity", ["x"], ["y"]))], "branch", [], [])
    conditional = traced(helper.make_node("If", ["c"], ["y"], then_branch=branch, else_branch=branch))
    function = helper.make_function("local", "f", ["c", "x"], ["y"], [conditional], [helper.make_opsetid("", 18)])
    call = traced(helper.make_node("f", ["c", "x"], ["y"], domain="local"))
    graph = helper.make_graph([call], "g", [], [])
    model = helper.make_model(graph, functions=[function], opset_imports=[helper.make_opsetid("", 18)])
    path = tmp_path / "traced.onnx"
    onnx.save(model, str(path))
    strip_source_traces(path)
    assert b"/home/builder" not in path.read_bytes()
    stripped = onnx.load(str(path))
    inner = stripped.functions[0].node[0].attribute[0].g.node[0]
    for node in (stripped.graph.node[0], stripped.functions[0].node[0], inner):
        assert [entry.key for entry in node.metadata_props] == ["namespace"] and node.doc_string == ""


def test_jit_export(trained: dict, tmp_path: Path) -> None:
    runner, env = trained["runner"], trained["env"]
    runner.export_policy_to_jit(str(tmp_path))
    scripted = torch.jit.load(str(tmp_path / "policy.pt"))
    obs = env.get_observations()
    with torch.no_grad():
        assert torch.allclose(scripted(obs["policy"]), runner.get_inference_policy()(obs), atol=1e-6)


# --------------------------------------------------------------------------------------------------
# Shipped checkpoints: same module names, same state_dict keys, same actions as when they were trained
# --------------------------------------------------------------------------------------------------

ROOT = Path(__file__).resolve().parents[1]
SHIPPED = {
    "mamba": "resources/policies/mamba/model_979.pt",
    "mlp": "resources/policies/mlp/model_489.pt",
    "mamba_s6": "docs/results/mamba_fast_s6_mixed/model_3305.pt",
    "mlp_s6": "docs/results/mlp_fast_s6_mixed/model_3305.pt",
}


@pytest.mark.parametrize("name", sorted(SHIPPED))
def test_shipped_checkpoints_load_strictly_and_act_as_recorded(name: str) -> None:
    """The actions in tests/data/shipped_actions.npz were recorded with the models before they were split (the split
    itself was checked bitwise: same actions, values, state_dict keys and module reprs); those of the checkpoints
    shipped after the split (the MLP `s6` one, and the `robust` policies in resources/policies since 2026-12-22) were
    recorded with the split models when they were shipped."""
    import numpy as np
    from rsl_rl.utils import resolve_class

    from humam_legged.rl.config import from_yaml

    path = ROOT / SHIPPED[name]
    cfg = from_yaml(path.parent / "config.yaml")
    actor_cfg, critic_cfg = model_cfgs(cfg.policy, cfg.model)
    critic_dim = 48 if cfg.env.critic_privileged else OBS_DIM
    obs = TensorDict({"policy": torch.zeros(1, OBS_DIM), "critic": torch.zeros(1, critic_dim)}, batch_size=[1])
    groups = {"actor": ["policy"], "critic": ["critic"]}
    models = {}
    for role, model_cfg, out in (("actor", actor_cfg, NUM_ACTIONS), ("critic", critic_cfg, 1)):
        cls, kwargs = resolve_class(model_cfg)
        models[role] = cls(obs, groups, role, out, **kwargs)
    saved = torch.load(path, weights_only=True, map_location="cpu")
    models["actor"].load_state_dict(saved["actor_state_dict"], strict=True)
    models["critic"].load_state_dict(saved["critic_state_dict"], strict=True)
    recorded = np.load(ROOT / "tests" / "data" / "shipped_actions.npz")
    x = torch.from_numpy(recorded["obs"])
    with torch.no_grad():
        actions = models["actor"].eval()(TensorDict({"policy": x}, batch_size=[len(x)])).numpy()
    # recorded at batch 64 by the compiled runner on an Intel Xeon: other batch sizes and CPUs round float32
    # differently by a few ulps (an AMD EPYC: 1.4e-6 on an action of 7.35), so the check is relative as well
    np.testing.assert_allclose(actions, recorded[f"{name}_actions"], rtol=1e-6, atol=1e-6)
