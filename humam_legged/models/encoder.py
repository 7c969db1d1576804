"""HuMam token encoder: normalise obs -> two tokens (robot, external) -> one mixer layer -> (B, 2 d_model)."""

from __future__ import annotations

import torch
import torch.nn as nn

from .mamba import MambaMixer, PaperGateMixer
from .normalization import OBS_DIM, ROBOT_OBS_DIM, make_obs_normalizer, resolve_obs_normalization

MIXER_CHOICES = ("mamba", "paper_gate")
NORM_CHOICES = ("prenorm_residual", "post_ln")
TOKEN_ORDER_CHOICES = ("robot_first", "external_first")


class RMSNorm(nn.Module):
    """RMS normalisation over the last dim: ``x / sqrt(mean(x^2) + eps) * weight`` (as ``nn.RMSNorm``).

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


def _check_choice(name: str, value: str, choices: tuple[str, ...]) -> None:
    if value not in choices:
        raise ValueError(f"{name}={value!r} is not valid; choose one of {choices}")


class TokenMambaEncoder(nn.Module):
    """Two-token single-layer Mamba encoder of HuMam.

    ``obs`` (B, obs_dim) is normalised and split into the robot part ``[:robot_obs_dim]`` and the external
    part; each is projected by ``Linear -> ReLU`` to a ``d_model`` token, the two tokens are mixed by one
    causal mixer layer, and the output tokens are returned concatenated in sequence order: (B, 2 * d_model).

    Args:
        obs_dim: Observation width (39).
        robot_obs_dim: Width of the robot token's input (29); the rest forms the external token.
        d_model: Token width (128).
        d_state, d_conv, expand: Mamba-1 sizes (16, 4, 2); ignored by ``mixer="paper_gate"``.
        mixer: "mamba" (Mamba-1, default, what the authors' code uses) or "paper_gate" (paper Eq. 15).
        norm: "prenorm_residual" (default): ``h = RMSNorm(tok + mixer(RMSNorm(tok)))``, as mamba_ssm's Block
            plus its final norm; "post_ln": ``h = LayerNorm(mixer(tok))`` without residual, as in LocoMamba.
        token_order: "robot_first" (default) or "external_first". The scan is causal, so only the second
            token's output sees both tokens; the head sees both outputs either way.
        obs_normalization: "fixed" (reference constants, default) | "empirical" | "none".
    """

    def __init__(
        self,
        obs_dim: int = OBS_DIM,
        robot_obs_dim: int = ROBOT_OBS_DIM,
        d_model: int = 128,
        d_state: int = 16,
        d_conv: int = 4,
        expand: int = 2,
        mixer: str = "mamba",
        norm: str = "prenorm_residual",
        token_order: str = "robot_first",
        obs_normalization: str | bool = "fixed",
    ) -> None:
        super().__init__()
        _check_choice("mixer", mixer, MIXER_CHOICES)
        _check_choice("norm", norm, NORM_CHOICES)
        _check_choice("token_order", token_order, TOKEN_ORDER_CHOICES)
        if not 0 < robot_obs_dim < obs_dim:
            raise ValueError(f"robot_obs_dim must be in (0, obs_dim={obs_dim}), got {robot_obs_dim}")
        obs_normalization = resolve_obs_normalization(obs_normalization)
        # Everything needed to rebuild an identical encoder (also used to check a shared critic's options).
        self.config: dict = dict(
            obs_dim=obs_dim,
            robot_obs_dim=robot_obs_dim,
            d_model=d_model,
            d_state=d_state,
            d_conv=d_conv,
            expand=expand,
            mixer=mixer,
            norm=norm,
            token_order=token_order,
            obs_normalization=obs_normalization,
        )
        self.obs_dim = obs_dim
        self.robot_obs_dim = robot_obs_dim
        self.d_model = d_model
        self.output_dim = 2 * d_model
        self.robot_first = token_order == "robot_first"
        self.obs_normalization = obs_normalization

        self.obs_normalizer = make_obs_normalizer(obs_normalization, obs_dim)
        self.robot_proj = nn.Sequential(nn.Linear(robot_obs_dim, d_model), nn.ReLU())
        self.external_proj = nn.Sequential(nn.Linear(obs_dim - robot_obs_dim, d_model), nn.ReLU())
        if mixer == "mamba":
            self.mixer: nn.Module = MambaMixer(d_model, d_state=d_state, d_conv=d_conv, expand=expand)
        else:
            self.mixer = PaperGateMixer(d_model)
        # Identity pre-norm and a flag keep forward branch-free on module types (TorchScript-friendly).
        self.residual = norm == "prenorm_residual"
        if self.residual:
            self.pre_norm: nn.Module = RMSNorm(d_model, eps=1e-5)
            self.out_norm: nn.Module = RMSNorm(d_model, eps=1e-5)
        else:
            self.pre_norm = nn.Identity()
            self.out_norm = nn.LayerNorm(d_model)

    def forward(self, obs: torch.Tensor) -> torch.Tensor:
        """Encode raw observations (B, obs_dim) -> latent (B, 2 * d_model)."""
        x = self.obs_normalizer(obs)
        robot = self.robot_proj(x[:, : self.robot_obs_dim])
        external = self.external_proj(x[:, self.robot_obs_dim :])
        pair = [robot, external] if self.robot_first else [external, robot]
        tokens = torch.stack(pair, dim=1)  # (B, 2, d_model)
        mixed = self.mixer(self.pre_norm(tokens))
        h = tokens + mixed if self.residual else mixed
        return self.out_norm(h).flatten(1)

    @torch.jit.unused
    def update_normalization(self, obs: torch.Tensor) -> None:
        """Update empirical statistics from raw obs (N, obs_dim); a no-op for "fixed"/"none"."""
        self.obs_normalizer.update(obs)  # type: ignore[operator]
