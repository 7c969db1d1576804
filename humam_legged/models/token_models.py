"""HuMam actor and critic: rsl-rl ``MLPModel`` heads on the two-token Mamba encoder.

Both subclass ``rsl_rl.models.MLPModel`` so they inherit its distribution, log-prob, KL, entropy and
``forward(obs, masks, hidden_state, stochastic_output)`` contract, and can be named in a runner cfg as
``"humam_legged.models:MambaActor"``. With ``shared_encoder=True`` (paper default) the critic uses the actor's
encoder without registering it (``sharing`` explains how and what follows for save/load, devices and copies).
"""

from __future__ import annotations

import copy
from typing import Any

import torch
import torch.nn as nn
from rsl_rl.modules import HiddenState
from tensordict import TensorDict

from .encoder import TokenMambaEncoder
from .heads import HeadModel, Role
from .normalization import resolve_obs_normalization
from .options import EncoderConfig
from .sharing import claim_encoder, clear_offer, offer_encoder, shared_latent


class ExportEncoderModel(nn.Module):
    """Self-contained deterministic copy of a Mamba model (``TokenEncoderModel``) for ONNX / TorchScript export.

    Forward: raw obs (B, obs_dim) -> actions (B, A) (actor mean) or values (B, 1) (critic); the obs normalization
    is inside the copied encoder.
    """

    is_recurrent: bool = False
    __jit_unused_properties__ = ["input_names", "output_names"]

    def __init__(self, model: nn.Module) -> None:
        super().__init__()
        self.encoder = copy.deepcopy(model.encoder)
        self.mlp = copy.deepcopy(model.mlp)
        if model.distribution is not None:
            self.deterministic_output = model.distribution.as_deterministic_output_module()
        else:
            self.deterministic_output = nn.Identity()
        self.input_size = model.obs_dim
        self.output_name = "actions" if model.distribution is not None else "values"

    def forward(self, obs: torch.Tensor) -> torch.Tensor:
        return self.deterministic_output(self.mlp(self.encoder(obs)))

    @torch.jit.export
    def reset(self) -> None:
        """No recurrent state (the two tokens are built from the current observation only)."""

    @torch.jit.unused
    def get_dummy_inputs(self) -> tuple[torch.Tensor]:
        return (torch.zeros(1, self.input_size),)

    @property
    def input_names(self) -> list[str]:
        return ["obs"]

    @property
    def output_names(self) -> list[str]:
        return [self.output_name]


class TokenEncoderModel(HeadModel):
    """MLPModel whose latent is ``TokenMambaEncoder(concat(obs groups))`` (B, 2 d_model) instead of the obs.

    rsl-rl constructs it as ``cls(obs, obs_groups, obs_set, output_dim, **cfg)``.

    Args (cfg keys):
        hidden_dims: Head hidden sizes (default: the role's, ``(256,)``).
        activation: Head activation, default "relu".
        distribution_cfg: Actor only; ``None`` -> Gaussian, std 0.223, fixed (``gaussian_distribution_cfg``).
        shared_encoder: True (default): the actor offers its encoder, the critic built next uses it.
        head_init: "lhw" (normc, default) or "torch"; ``output_init_scale`` scales the last layer (default:
            the role's, 0.01 actor, 1.0 critic).
        **encoder_options: ``EncoderConfig`` fields (robot_obs_dim, d_model, d_state, d_conv, expand, mixer,
            norm, token_order, obs_normalization); ``None`` or absent means the default. A shared critic may
            omit them; any it is given must equal the actor's.
    """

    def __init__(
        self,
        obs: TensorDict,
        obs_groups: dict[str, list[str]],
        obs_set: str,
        output_dim: int,
        hidden_dims: tuple[int, ...] | list[int] | None = None,
        activation: str = "relu",
        distribution_cfg: dict | None = None,
        shared_encoder: bool = True,
        head_init: str = "lhw",
        output_init_scale: float | None = None,
        trains_encoder: bool = True,
        robot: str = "",
        **encoder_options: Any,
    ) -> None:
        given = {k: v for k, v in encoder_options.items() if v is not None}
        unknown = sorted(set(given) - set(EncoderConfig.names()))
        if unknown:
            raise TypeError(f"unknown encoder options {unknown}; valid: {sorted(EncoderConfig.names())}")
        if "obs_normalization" in given:
            given["obs_normalization"] = resolve_obs_normalization(given["obs_normalization"])

        # The actor owns a shared encoder; the critic borrows it.
        owner = self.role.stochastic
        borrowed: TokenMambaEncoder | None = None
        if shared_encoder and not owner:
            borrowed = claim_encoder(obs)
            # Options given to a shared critic must agree with the actor's encoder (they cannot take effect).
            clash = {k: (v, borrowed.config[k]) for k, v in given.items() if borrowed.config[k] != v}
            if clash:
                raise ValueError(f"shared critic encoder options differ from the actor's (critic, actor): {clash}")
            config = EncoderConfig(**{k: borrowed.config[k] for k in EncoderConfig.names()})
        else:
            config = EncoderConfig(**given)
        # MLPModel.__init__ calls _get_latent_dim(), so the latent width must be known before it runs.
        self._encoder_latent_dim = 2 * config.d_model

        # The normalizer lives inside the (possibly shared) encoder.
        self._build_head(
            obs,
            obs_groups,
            obs_set,
            output_dim,
            hidden_dims,
            activation,
            distribution_cfg,
            head_init,
            output_init_scale,
        )

        self.shared_encoder = bool(shared_encoder)
        # a critic that borrows the encoder and does not train it: its value loss stops at the encoder's output
        self.trains_encoder = bool(trains_encoder) or borrowed is None
        self.obs_normalization_mode: str = config.obs_normalization
        if borrowed is not None:
            if borrowed.obs_dim != self.obs_dim:
                raise ValueError(
                    f"shared encoder expects {borrowed.obs_dim}-dim obs but '{obs_set}' groups "
                    f"{self.obs_groups} give {self.obs_dim}"
                )
            # Unregistered on purpose: keeps the encoder out of critic.parameters() / state_dict() / to().
            object.__setattr__(self, "encoder", borrowed)
            self.owns_encoder = False
        else:
            self.encoder = TokenMambaEncoder(obs_dim=self.obs_dim, config=config, robot=robot)
            self.owns_encoder = True
            if shared_encoder:
                offer_encoder(obs, self.encoder)
            elif owner:
                clear_offer()  # a later shared critic must not pick up an older actor's encoder

    def _get_latent_dim(self) -> int:
        return self._encoder_latent_dim

    def get_latent(
        self, obs: TensorDict, masks: torch.Tensor | None = None, hidden_state: HiddenState = None
    ) -> torch.Tensor:
        """Encode the concatenated obs groups (B, obs_dim) -> (B, 2 * d_model).

        With a shared encoder, PPO evaluates the actor and then the critic on the same observation tensors, both
        while collecting and in every minibatch; the second call reuses the first call's latent
        (``sharing.shared_latent``) instead of running the encoder twice.
        """
        groups = [obs[g] for g in self.obs_groups]
        if not self.shared_encoder:
            return self.encoder(torch.cat(groups, dim=-1))
        latent = shared_latent(self.encoder, groups)
        return latent if self.trains_encoder else latent.detach()

    def update_normalization(self, obs: TensorDict) -> None:
        """Update empirical obs statistics; only the encoder's owner does it (a shared one updates once)."""
        if self.owns_encoder:
            self.encoder.update_normalization(torch.cat([obs[g] for g in self.obs_groups], dim=-1))

    def as_onnx(self, verbose: bool = False) -> nn.Module:
        """Deterministic export module: raw obs (B, obs_dim) -> mean action / value, normalization baked."""
        return ExportEncoderModel(self)

    def as_jit(self) -> nn.Module:
        """TorchScript-able export module (same computation as ``as_onnx``)."""
        return ExportEncoderModel(self)

    def extra_repr(self) -> str:
        owns = self.__dict__.get("owns_encoder", True)  # may be unset while a copy is being built
        return "" if owns else "(encoder): shared with the actor, not registered here"


class MambaActor(TokenEncoderModel):
    """HuMam actor: ``TokenMambaEncoder`` -> ReLU head (256) -> 12 action means, Gaussian noise (cfg keys:
    ``TokenEncoderModel``). With ``shared_encoder=True`` it offers its encoder to the critic built next."""

    role = Role(stochastic=True, hidden_dims=(256,), output_init_scale=0.01)


class MambaCritic(TokenEncoderModel):
    """HuMam critic: (shared or own) ``TokenMambaEncoder`` -> ReLU head (256) -> 1 value, built right after the
    actor (cfg keys: ``TokenEncoderModel`` without ``distribution_cfg``)."""

    role = Role(stochastic=False, hidden_dims=(256,), output_init_scale=1.0)
