"""HuMam token encoder: normalize obs -> two tokens (robot, external) -> one mixer layer -> (B, 2 d_model)."""

from __future__ import annotations

from typing import Any

import torch
import torch.nn as nn

from envs.mdp.observations import observation_layout

from .mamba import MambaMixer, PaperGateMixer
from .normalization import make_obs_normalizer
from .options import MIXER_CHOICES, NORM_CHOICES, TOKEN_ORDER_CHOICES, EncoderConfig

__all__ = ["MIXER_CHOICES", "NORM_CHOICES", "TOKEN_ORDER_CHOICES", "RMSNorm", "TokenMambaEncoder"]


class RMSNorm(nn.Module):
    """RMS normalization over the last dim: ``x / sqrt(mean(x^2) + eps) * weight`` (as ``nn.RMSNorm``).

    Written out because the TorchScript ONNX exporter has no ``aten::rms_norm`` below opset 23; the parameter
    name ``weight`` matches ``nn.RMSNorm`` and mamba_ssm's RMSNorm. Shape: (..., dim) -> (..., dim).
    A division by ``sqrt`` (not a product with ``rsqrt``) is the pattern onnxruntime fuses into one
    SimplifiedLayerNormalization node: 70 instead of 82 nodes in the Mamba actor, about 3 µs at batch 1.
    """

    def __init__(self, dim: int, eps: float = 1e-5) -> None:
        super().__init__()
        self.eps = eps
        self.weight = nn.Parameter(torch.ones(dim))

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return x / torch.sqrt(x.pow(2).mean(-1, keepdim=True) + self.eps) * self.weight


class TokenMambaEncoder(nn.Module):
    """Two-token single-layer Mamba encoder of HuMam.

    ``obs`` (B, obs_dim) is normalized and split into the robot part ``[:robot_obs_dim]`` and the external
    part; each is projected by ``Linear -> ReLU`` to a ``d_model`` token (``projection="concat"``: both tokens
    are projected from the whole normalized obs, as the paper's ``f_proj(s_t)``), the two tokens are mixed by one
    causal mixer layer, and the output tokens are returned concatenated in sequence order: (B, 2 * d_model).

    Args:
        obs_dim: Observation width (None: the robot's policy observation, JVRC-1 39).
        config: The encoder's options (``EncoderConfig``: robot_obs_dim, d_model, d_state, d_conv, expand, mixer,
            norm, token_order, obs_normalization, projection), or
        robot: The robot whose observation layout sizes the robot token and the fixed normalization (a name,
            folder or spec file; "": the default robot).
        **options: the encoder options by name (the rest default); not both.
    """

    def __init__(
        self, obs_dim: int | None = None, config: EncoderConfig | None = None, robot: str = "", **options: Any
    ) -> None:
        super().__init__()
        if config is not None and options:
            raise TypeError("pass the encoder options as config or by name, not both")
        cfg = config if config is not None else EncoderConfig.from_options(options)
        layout = observation_layout(robot or None)
        obs_dim = layout.num_obs if obs_dim is None else obs_dim
        if cfg.robot_obs_dim is None:
            cfg = EncoderConfig(**{**cfg.to_dict(), "robot_obs_dim": layout.robot_state_dim})
        if not 0 < cfg.robot_obs_dim < obs_dim:
            raise ValueError(f"robot_obs_dim must be in (0, obs_dim={obs_dim}), got {cfg.robot_obs_dim}")
        robot_obs_dim, d_model, mixer = cfg.robot_obs_dim, cfg.d_model, cfg.mixer
        # Everything needed to rebuild an identical encoder (also used to check a shared critic's options).
        self.config: dict = dict(obs_dim=obs_dim, **cfg.to_dict())
        self.robot = robot
        self.obs_dim = obs_dim
        self.robot_obs_dim = robot_obs_dim
        self.d_model = d_model
        self.output_dim = 2 * d_model
        self.robot_first = cfg.token_order == "robot_first"
        self.obs_normalization = cfg.obs_normalization

        self.obs_normalizer = make_obs_normalizer(cfg.obs_normalization, obs_dim, robot)
        # "split" reads obs[:robot_obs_dim] and obs[robot_obs_dim:]; "concat" reads obs[0:] twice
        self.concat = cfg.projection == "concat"
        self.robot_end = obs_dim if self.concat else robot_obs_dim
        self.external_start = 0 if self.concat else robot_obs_dim
        self.robot_proj = nn.Sequential(nn.Linear(self.robot_end, d_model), nn.ReLU())
        self.external_proj = nn.Sequential(nn.Linear(obs_dim - self.external_start, d_model), nn.ReLU())
        if mixer == "mamba":
            self.mixer: nn.Module = MambaMixer(d_model, d_state=cfg.d_state, d_conv=cfg.d_conv, expand=cfg.expand)
        else:
            self.mixer = PaperGateMixer(d_model)
        # Identity pre-norm and a flag keep forward branch-free on module types (TorchScript-friendly).
        self.residual = cfg.norm == "prenorm_residual"
        if self.residual:
            self.pre_norm: nn.Module = RMSNorm(d_model, eps=1e-5)
            self.out_norm: nn.Module = RMSNorm(d_model, eps=1e-5)
        else:
            self.pre_norm = nn.Identity()
            self.out_norm = nn.LayerNorm(d_model)

    def forward(self, obs: torch.Tensor) -> torch.Tensor:
        """Encode raw observations (B, obs_dim) -> latent (B, 2 * d_model)."""
        x = self.obs_normalizer(obs)
        robot = self.robot_proj(x[:, : self.robot_end])
        external = self.external_proj(x[:, self.external_start :])
        pair = [robot, external] if self.robot_first else [external, robot]
        tokens = torch.stack(pair, dim=1)  # (B, 2, d_model)
        mixed = self.mixer(self.pre_norm(tokens))
        h = tokens + mixed if self.residual else mixed
        return self.out_norm(h).flatten(1)

    @torch.jit.unused
    def update_normalization(self, obs: torch.Tensor) -> None:
        """Update empirical statistics from raw obs (N, obs_dim); a no-op for "fixed"/"none"."""
        self.obs_normalizer.update(obs)  # type: ignore[operator]
