"""``HumamPPO``: rsl-rl's PPO with Adam's fused step, a settable epsilon, the paper author's optional update (one
Adam per network, critic first), a linear learning-rate decay, and the update's KL and clip fraction.

Fused Adam: rsl-rl builds ``torch.optim.Adam(params, lr)``, whose default on the CPU is the single-tensor
implementation: a Python loop over the parameters with about six kernel calls each. With the ``paper`` preset's 225
minibatches of 64 per iteration, that loop is a fifth of the Mamba update (24 parameter tensors: 1.8 ms of about
9 ms per minibatch on the 2-core AMD EPYC). The fused kernel (torch >= 2.4 on CPU and CUDA) does the same update in
one call. It computes the same formula in another order, so parameters agree with the loop's to float rounding,
not bit for bit (``tests/test_training.py`` checks both).

``optimizers="per_network"`` is the PPO of the paper's first author (``allenwang-git/mamba_quad``,
``torchrl/algo/on_policy/ppo.py``): one Adam over the policy network's parameters, one over the value network's.
A shared encoder belongs to both networks, so both step it. Each minibatch first steps the critic on its value
loss (its gradient clipped over the value network), then evaluates the actor through the updated encoder and
steps it on the surrogate and entropy terms (clipped over the policy network). ``"joint"`` is rsl-rl's update: one
Adam over everything, stepped once on the summed loss. With networks that share nothing the two are the same
update (each Adam moment is per parameter), which ``tests/test_author_ppo.py`` checks.

``normalize_value=True`` is a diagnostic of issue #43, as shared-trunk peers train (IsaacGymEnvs'
``normalize_value``): the value loss then compares returns in units of their running std, so its gradient on a
shared encoder no longer scales with the returns.
"""

from __future__ import annotations

import contextlib
from itertools import chain

import torch
import torch.nn as nn
from rsl_rl.algorithms import PPO
from rsl_rl.modules import EmpiricalNormalization
from rsl_rl.utils import reduce_gradients_in_buckets
from tensordict import TensorDict

from humam_legged.models.sharing import forget_latents

SCHEDULES = ("fixed", "adaptive", "linear")
OPTIMIZERS = ("joint", "per_network")


def fuse_adam(optimizer: torch.optim.Optimizer) -> None:
    """Switch an Adam optimizer to its fused kernel where every parameter lives on a device that has it.

    Loading an optimizer state restores the flags it was saved with, so this also runs after ``load``.
    """
    if type(optimizer) is not torch.optim.Adam:
        return
    params = [p for group in optimizer.param_groups for p in group["params"]]
    if not params or any(p.device.type not in ("cpu", "cuda") or not p.is_floating_point() for p in params):
        return
    for group in optimizer.param_groups:
        group["fused"], group["foreach"] = True, False


def value_network_parameters(critic: nn.Module) -> list[nn.Parameter]:
    """The value network's parameters: the critic's own and, where it borrows the actor's encoder (a shared
    encoder is registered in the actor only, ``humam_legged.models.sharing``) and trains it, the encoder's."""
    encoder = getattr(critic, "encoder", None)
    trains = (
        encoder is not None and not getattr(critic, "owns_encoder", True) and getattr(critic, "trains_encoder", True)
    )
    borrowed = encoder.parameters() if trains else ()
    return list(dict.fromkeys(chain(critic.parameters(), borrowed)))


def linear_learning_rate(initial: float, iteration: int, total_iterations: int) -> float:
    """``initial`` decayed linearly to 0 over ``total_iterations``, as at the start of ``iteration`` (the author's
    ``update_linear_schedule``: ``lr0 * (1 - iteration / total)``)."""
    return initial * max(0.0, 1.0 - iteration / max(total_iterations, 1))


VALUE_NORMALIZATION_EPS = 1e-5
"""Added to the running std of the returns (IsaacGymEnvs' ``RunningMeanStd`` epsilon)."""


class _DenormalizedCritic:
    """The critic as rsl-rl's rollout and returns call it, its outputs in return units; (B, 1) -> (B, 1)."""

    def __init__(self, critic: nn.Module, normalizer: EmpiricalNormalization) -> None:
        self.critic, self.normalizer = critic, normalizer

    def __call__(self, *args, **kwargs) -> torch.Tensor:
        return self.normalizer.inverse(self.critic(*args, **kwargs))

    def __getattr__(self, name: str):  # get_hidden_state, reset, ...: the critic's own
        return getattr(self.critic, name)


class HumamPPO(PPO):
    """rsl-rl ``PPO`` with the options above; the rollout, returns, advantages and the joint update are inherited.

    Args (beyond rsl-rl's):
        adam_eps: Adam's epsilon (rsl-rl keeps torch's 1e-8; LearningHumanoidWalking and the author used 1e-5).
        optimizers: "joint" (rsl-rl) or "per_network" (the author's).
        schedule: rsl-rl's "fixed" and "adaptive", or "linear": the learning rate falls from ``learning_rate`` to
            0 over ``total_iterations`` (``set_iteration``, which the runner calls before every update).
        total_iterations: The run's budget in iterations, for "linear".
        normalize_value: Value targets normalized online (IsaacGymEnvs' ``normalize_value``): the critic predicts
            returns in units of a running mean and std of the returns (``value_normalizer``, updated from every
            rollout's returns before its update and saved in the checkpoint); the rollout, the bootstrap on time-outs
            and the returns see its outputs denormalized, the value loss compares normalized returns.

    ``update`` also reports, in its stats, the KL divergence from the rollout's policy to the updated one and the
    fraction of samples whose probability ratio left ``[1 - clip, 1 + clip]`` (``Policy/kl``,
    ``Policy/clip_fraction``), both over the iteration's whole rollout and the same in either update.
    """

    def __init__(
        self,
        *args,
        adam_eps: float = 1e-8,
        optimizers: str = "joint",
        schedule: str = "fixed",
        total_iterations: int = 0,
        normalize_value: bool = False,
        **kwargs,
    ) -> None:
        if schedule not in SCHEDULES:
            raise ValueError(f"schedule must be one of {', '.join(SCHEDULES)}, got {schedule!r}")
        if optimizers not in OPTIMIZERS:
            raise ValueError(f"optimizers must be one of {', '.join(OPTIMIZERS)}, got {optimizers!r}")
        super().__init__(*args, schedule="fixed" if schedule == "linear" else schedule, **kwargs)
        self.schedule = schedule
        self.optimizers = optimizers
        self.initial_learning_rate = self.learning_rate
        self.total_iterations = int(total_iterations)
        self.value_optimizer: torch.optim.Optimizer | None = None
        self.value_normalizer = (
            EmpiricalNormalization(1, eps=VALUE_NORMALIZATION_EPS).to(self.device) if normalize_value else None
        )
        if optimizers == "per_network":
            if self.rnd:
                raise ValueError("optimizers='per_network' does not train an RND module: use 'joint'")
            self.optimizer = torch.optim.Adam(list(self.actor.parameters()), lr=self.learning_rate)
            self.value_optimizer = torch.optim.Adam(value_network_parameters(self.critic), lr=self.learning_rate)
        for optimizer in self._optimizers():
            for group in optimizer.param_groups:
                group["eps"] = adam_eps
            fuse_adam(optimizer)

    def _optimizers(self) -> list[torch.optim.Optimizer]:
        return [self.optimizer] + ([self.value_optimizer] if self.value_optimizer is not None else [])

    def set_learning_rate(self, learning_rate: float) -> None:
        self.learning_rate = learning_rate
        for optimizer in self._optimizers():
            for group in optimizer.param_groups:
                group["lr"] = learning_rate

    def set_iteration(self, iteration: int) -> None:
        """Before the update of ``iteration``: with the linear schedule, set its learning rate."""
        if self.schedule == "linear":
            self.set_learning_rate(linear_learning_rate(self.initial_learning_rate, iteration, self.total_iterations))

    # ------------------------------------------------------------------ value normalization
    def act(self, obs: TensorDict) -> torch.Tensor:
        with self._values_in_return_units():
            return super().act(obs)

    def compute_returns(self, obs: TensorDict) -> None:
        with self._values_in_return_units():
            super().compute_returns(obs)
        if self.value_normalizer is not None:
            self.value_normalizer.update(self.storage.returns.reshape(-1, 1))

    @contextlib.contextmanager
    def _values_in_return_units(self):
        """While rsl-rl's rollout and returns read the critic, its normalized outputs are denormalized."""
        if self.value_normalizer is None:
            yield
            return
        critic = self.critic
        self.critic = _DenormalizedCritic(critic, self.value_normalizer)
        try:
            yield
        finally:
            self.critic = critic

    # ------------------------------------------------------------------ update
    def update(self) -> tuple[dict[str, float], dict[str, float]]:
        if self.value_normalizer is not None:  # the value loss in the critic's units; advantages are computed
            st = self.storage
            st.returns = self.value_normalizer(st.returns)
            st.values = self.value_normalizer(st.values)
        if self.optimizers == "joint":
            loss_dict, stats_dict = super().update()
        else:
            loss_dict, stats_dict = self._update_per_network()
        return loss_dict, {**stats_dict, **self.policy_change()}

    def _update_per_network(self) -> tuple[dict[str, float], dict[str, float]]:
        """The author's minibatch step: the critic on its value loss, then the actor through the updated encoder."""
        totals = {"value": 0.0, "surrogate": 0.0, "entropy": 0.0}
        if self.symmetry:
            totals["symmetry"] = 0.0
        if self.actor.is_recurrent or self.critic.is_recurrent:
            generator = self.storage.recurrent_mini_batch_generator(self.num_mini_batches, self.num_learning_epochs)
        else:
            generator = self.storage.mini_batch_generator(self.num_mini_batches, self.num_learning_epochs)
        value_params = value_network_parameters(self._raw_critic)
        actor_params = list(self._raw_actor.parameters())
        for batch in generator:
            original_batch_size = batch.observations.batch_size[0]
            if self.normalize_advantage_per_mini_batch and batch.advantages.numel() > 1:
                with torch.no_grad():
                    batch.advantages = (batch.advantages - batch.advantages.mean()) / (batch.advantages.std() + 1e-8)
            if self.symmetry:
                self.symmetry.augment_batch(batch, original_batch_size)

            values = self.critic(batch.observations, masks=batch.masks, hidden_state=batch.hidden_states[1])
            if self.use_clipped_value_loss:
                value_clipped = batch.values + (values - batch.values).clamp(-self.clip_param, self.clip_param)
                value_loss = torch.max((values - batch.returns).pow(2), (value_clipped - batch.returns).pow(2)).mean()
            else:
                value_loss = (batch.returns - values).pow(2).mean()
            self._step(self.value_optimizer, self.value_loss_coef * value_loss, value_params)
            forget_latents()  # the actor must see the encoder the critic's step has just changed

            self.actor(
                batch.observations, masks=batch.masks, hidden_state=batch.hidden_states[0], stochastic_output=True
            )
            actions_log_prob = self.actor.get_output_log_prob(batch.actions)
            distribution_params = tuple(p[:original_batch_size] for p in self.actor.output_distribution_params)
            entropy = self.actor.output_entropy[:original_batch_size]
            if self.schedule == "adaptive" and self.desired_kl is not None:
                self._adapt_learning_rate(batch.old_distribution_params, distribution_params)
            ratio = torch.exp(actions_log_prob - batch.old_actions_log_prob.squeeze(-1))
            advantages = batch.advantages.squeeze(-1)
            clipped = torch.clamp(ratio, 1.0 - self.clip_param, 1.0 + self.clip_param)
            surrogate_loss = torch.max(-advantages * ratio, -advantages * clipped).mean()
            entropy_loss = -entropy.mean()
            loss = surrogate_loss + self.entropy_coef * entropy_loss
            if self.symmetry:
                symmetry_loss = self.symmetry.compute_loss(self.actor, batch, original_batch_size)
                if self.symmetry.use_mirror_loss:
                    loss = loss + self.symmetry.mirror_loss_coeff * symmetry_loss
                totals["symmetry"] += symmetry_loss.item()
            self._step(self.optimizer, loss, actor_params)

            totals["value"] += value_loss.item()
            totals["surrogate"] += surrogate_loss.item()
            totals["entropy"] += entropy_loss.item()

        obs = self.storage.observations.flatten(0, 1)
        self.actor.update_normalization(obs)
        self.critic.update_normalization(obs)
        num_updates = self.num_learning_epochs * self.num_mini_batches
        loss_dict = {key: value / num_updates for key, value in totals.items()}
        stats_dict = {
            "Optimizer/learning_rate": self.learning_rate,
            "Model/mean_policy_std": self.actor.output_std.mean().item(),
        }
        self.storage.clear()
        return loss_dict, stats_dict

    def _step(self, optimizer: torch.optim.Optimizer, loss: torch.Tensor, params: list[nn.Parameter]) -> None:
        optimizer.zero_grad()
        loss.backward()
        if self.is_multi_gpu:
            reduce_gradients_in_buckets(params, self.gpu_world_size, self.grad_reduce_bucket_mb)
        nn.utils.clip_grad_norm_(params, self.max_grad_norm)
        optimizer.step()

    def _adapt_learning_rate(self, old_params: tuple[torch.Tensor, ...], new_params: tuple[torch.Tensor, ...]) -> None:
        """rsl-rl's adaptive rule (KL above twice the target: lr / 1.5; below half: lr x 1.5), for both Adams."""
        with torch.inference_mode():
            kl_mean = torch.mean(self.actor.get_kl_divergence(old_params, new_params))
            if self.is_multi_gpu:
                torch.distributed.all_reduce(kl_mean, op=torch.distributed.ReduceOp.SUM)
                kl_mean /= self.gpu_world_size
            learning_rate = self.learning_rate
            if kl_mean > self.desired_kl * 2.0:
                learning_rate = max(1e-5, learning_rate / 1.5)
            elif 0.0 < kl_mean < self.desired_kl / 2.0:
                learning_rate = min(1e-2, learning_rate * 1.5)
            if self.is_multi_gpu:
                lr_tensor = torch.tensor(learning_rate, device=self.device)
                torch.distributed.broadcast(lr_tensor, src=0)
                learning_rate = lr_tensor.item()
        self.set_learning_rate(learning_rate)

    @torch.no_grad()
    def policy_change(self) -> dict[str, float]:
        """``Policy/kl``: mean KL(rollout policy || updated policy) over the rollout's samples;
        ``Policy/clip_fraction``: the share of them whose probability ratio lies outside
        ``[1 - clip_param, 1 + clip_param]``. A recurrent actor replays the rollout as the update does: its padded
        trajectories from their stored start states."""
        storage, actor = self.storage, self._raw_actor
        if actor.is_recurrent:
            batch = next(storage.recurrent_mini_batch_generator(1, 1))  # every trajectory at once
            latent = actor.get_latent(batch.observations, batch.masks, batch.hidden_states[0])
            old_params = tuple(p.flatten(0, 1) for p in batch.old_distribution_params)
            actions, old_log_prob = batch.actions.flatten(0, 1), batch.old_actions_log_prob.flatten(0, 1)
        else:
            latent = actor.get_latent(storage.observations.flatten(0, 1))
            old_params = tuple(p.flatten(0, 1) for p in storage.distribution_params)
            actions, old_log_prob = storage.actions.flatten(0, 1), storage.actions_log_prob.flatten(0, 1)
        # the distribution of the updated policy, without drawing from torch's generator (a resume stays exact)
        actor.distribution.update(actor.mlp(latent.reshape(-1, latent.shape[-1])))
        new_params = tuple(actor.output_distribution_params)
        kl = actor.get_kl_divergence(old_params, new_params).mean()
        log_prob = actor.get_output_log_prob(actions)
        ratio = torch.exp(log_prob - old_log_prob.squeeze(-1))
        clip_fraction = ((ratio - 1.0).abs() > self.clip_param).float().mean()
        if self.is_multi_gpu:
            both = torch.stack([kl, clip_fraction])
            torch.distributed.all_reduce(both, op=torch.distributed.ReduceOp.SUM)
            kl, clip_fraction = both / self.gpu_world_size
        return {"Policy/kl": kl.item(), "Policy/clip_fraction": clip_fraction.item()}

    # ------------------------------------------------------------------ checkpoints
    def save(self) -> dict:
        saved = super().save()
        if self.value_optimizer is not None:
            saved["value_optimizer_state_dict"] = self.value_optimizer.state_dict()
        if self.value_normalizer is not None:
            saved["value_normalizer_state_dict"] = self.value_normalizer.state_dict()
        return saved

    def load(self, loaded_dict: dict, load_cfg: dict | None, strict: bool) -> bool:
        """rsl-rl's ``load``, with the value network's Adam where there is one.

        Raises:
            ValueError: The checkpoint's optimizers are of the other ``algorithm.optimizers`` layout (checked
                before anything is loaded).
        """
        with_optimizer = load_cfg is None or bool(load_cfg.get("optimizer"))
        saved_two = "value_optimizer_state_dict" in loaded_dict
        if with_optimizer and saved_two != (self.value_optimizer is not None):
            saved = "two optimizers" if saved_two else "one optimizer"
            here = "one" if saved_two else "two"
            raise ValueError(f"it holds {saved}, not the {here} of algorithm.optimizers={self.optimizers}")
        if (self.value_normalizer is not None) != ("value_normalizer_state_dict" in loaded_dict):
            here = "normalizes" if self.value_normalizer is not None else "does not normalize"
            raise ValueError(f"it was trained with the other algorithm.normalize_value (this run {here} values)")
        load_iteration = super().load(loaded_dict, load_cfg, strict)
        if self.value_normalizer is not None:
            self.value_normalizer.load_state_dict(loaded_dict["value_normalizer_state_dict"])
        if with_optimizer and self.value_optimizer is not None:
            self.value_optimizer.load_state_dict(loaded_dict["value_optimizer_state_dict"])
        for optimizer in self._optimizers():
            fuse_adam(optimizer)
        return load_iteration
