"""Where a PPO update's gradient goes: the surrogate and the value loss backpropagated apart, per parameter group.

rsl-rl clips the actor's and the critic's gradients separately (``max_grad_norm`` each). An encoder shared by both
is registered in the actor only (``humam_legged.models.sharing``), so the value loss's gradient on it counts in
the actor's norm: when it is large, the actor's clip shrinks the policy head's step and the encoder follows the
critic. ``gradient_norms`` measures that on a run's own rollout, without changing its weights.
"""

from __future__ import annotations

import numpy as np
import torch

from humam_legged.rl.ppo import value_network_parameters

GROUPS = ("policy head", "shared encoder", "critic")
LOSSES = ("surrogate", "value", "total")


def _norm(params: list[torch.nn.Parameter]) -> float:
    grads = [p.grad.detach().pow(2).sum() for p in params if p.grad is not None]
    return float(torch.stack(grads).sum().sqrt()) if grads else 0.0


def parameter_groups(actor: torch.nn.Module, critic: torch.nn.Module) -> dict[str, list[torch.nn.Parameter]]:
    """The actor's own parameters, the encoder it shares with the critic (empty when none) and the critic's."""
    shared = getattr(critic, "encoder", None)
    shared_params = (
        list(shared.parameters()) if shared is not None and shared is getattr(actor, "encoder", None) else []
    )
    shared_ids = {id(p) for p in shared_params}
    return {
        "policy head": [p for p in actor.parameters() if id(p) not in shared_ids],
        "shared encoder": shared_params,
        "critic": list(critic.parameters()),
    }


def ppo_losses(alg, batch) -> dict[str, torch.Tensor]:
    """The terms of rsl-rl's PPO loss on one minibatch, as its ``update`` forms them (clipped surrogate, value loss
    clipped or not, per-minibatch advantage normalization if set; no symmetry term): ``surrogate``, ``value``
    (times ``value_loss_coef``) and ``total`` (their sum with the entropy term)."""
    advantages = batch.advantages.squeeze(-1)
    if alg.normalize_advantage_per_mini_batch and advantages.numel() > 1:
        advantages = (advantages - advantages.mean()) / (advantages.std() + 1e-8)
    alg.actor(batch.observations, masks=batch.masks, hidden_state=batch.hidden_states[0], stochastic_output=True)
    log_prob = alg.actor.get_output_log_prob(batch.actions)
    values = alg.critic(batch.observations, masks=batch.masks, hidden_state=batch.hidden_states[1])
    ratio = torch.exp(log_prob - batch.old_actions_log_prob.squeeze(-1))
    clipped = torch.clamp(ratio, 1.0 - alg.clip_param, 1.0 + alg.clip_param)
    surrogate = torch.max(-advantages * ratio, -advantages * clipped).mean()
    value_loss = (values - batch.returns).pow(2)
    if alg.use_clipped_value_loss:
        value_clipped = batch.values + (values - batch.values).clamp(-alg.clip_param, alg.clip_param)
        value_loss = torch.max(value_loss, (value_clipped - batch.returns).pow(2))
    value = alg.value_loss_coef * value_loss.mean()
    entropy = -alg.entropy_coef * alg.actor.output_entropy.mean()
    return {"surrogate": surrogate, "value": value, "total": surrogate + value + entropy}


def gradient_norms(runner, minibatches: int = 20) -> dict[str, dict[str, float]]:
    """Collect one rollout (``num_steps_per_env`` steps of every env) with ``runner``'s policy, then, for the first
    ``minibatches`` minibatches of its first epoch, backpropagate the terms of ``ppo_losses`` one at a time (one
    forward pass each minibatch).

    Returns:
        ``{loss: {group: median gradient L2 norm}}`` over the minibatches, for ``LOSSES`` and ``GROUPS``, and
        ``{"clip": {...}}``: the medians of the actor's and the critic's total-loss norms (what rsl-rl clips),
        their clip factors ``min(1, max_grad_norm / norm)``, and the policy head's share of the actor's clipped
        step (its norm over the actor group's norm).
    """
    alg, env = runner.alg, runner.env
    obs = env.get_observations()
    with torch.inference_mode():
        for _ in range(runner.cfg["num_steps_per_env"]):
            obs, rewards, dones, extras = env.step(alg.act(obs))
            alg.process_env_step(obs, rewards, dones, extras)
        alg.compute_returns(obs)
    groups = parameter_groups(alg.actor, alg.critic)
    actor_params = list(alg.actor.parameters())
    rows: dict[str, list[list[float]]] = {loss: [] for loss in LOSSES}
    clip_rows = []
    for i, batch in enumerate(alg.storage.mini_batch_generator(alg.num_mini_batches, 1)):
        if i >= minibatches:
            break
        losses = ppo_losses(alg, batch)
        for loss_name in LOSSES:
            _zero_grad(alg)
            losses[loss_name].backward(retain_graph=loss_name != LOSSES[-1])
            rows[loss_name].append([_norm(groups[g]) for g in GROUPS])
        clip_rows.append([_norm(actor_params), _norm(groups["critic"]), _norm(groups["policy head"])])
    _zero_grad(alg)
    result = {loss: dict(zip(GROUPS, np.median(np.array(r), axis=0).tolist(), strict=True)) for loss, r in rows.items()}
    actor_norm, critic_norm, head_norm = np.array(clip_rows).T
    limit = alg.max_grad_norm
    result["clip"] = {
        "actor norm": float(np.median(actor_norm)),
        "critic norm": float(np.median(critic_norm)),
        "actor clip factor": float(np.median(np.minimum(1.0, limit / actor_norm))),
        "critic clip factor": float(np.median(np.minimum(1.0, limit / critic_norm))),
        "policy head share of the actor step": float(np.median(head_norm / actor_norm)),
    }
    return result


def _zero_grad(alg) -> None:
    """Clear every gradient of the actor, the critic and a shared encoder (with ``algorithm.optimizers=per_network``
    no one optimizer holds them all)."""
    for param in [*alg.actor.parameters(), *value_network_parameters(alg.critic)]:
        param.grad = None


def gradient_table(norms: dict[str, dict[str, float]], max_grad_norm: float) -> str:
    """``gradient_norms`` as Markdown: one row per loss, one column per group, then the clip figures."""
    lines = ["| loss | " + " | ".join(GROUPS) + " |", "|---|" + "---|" * len(GROUPS)]
    lines += [f"| {loss} | " + " | ".join(f"{norms[loss][g]:.4g}" for g in GROUPS) + " |" for loss in LOSSES]
    clip = norms["clip"]
    lines += ["", f"max_grad_norm {max_grad_norm:g}: " + ", ".join(f"{k} {v:.3g}" for k, v in clip.items())]
    return "\n".join(lines)
