"""Observation layout and the fixed observation normalisation of the reference (LearningHumanoidWalking).

The policy observation is 39-dimensional (``TensorDict`` group ``"policy"``, same for ``"critic"``)::

    0:2    roll, pitch                      rad
    2:5    base angular velocity wx, wy, wz rad/s
    5:17   joint positions q (12)           rad
    17:29  joint velocities qd (12)         rad/s
    29:33  target footstep 1 x, y, z, yaw   m, m, m, rad
    33:37  target footstep 2 x, y, z, yaw   m, m, m, rad
    37:39  clock sin(phase), cos(phase)     -

Indices 0:29 form the robot token, 29:39 the external token. The fixed normalisation is ``(obs - mean) / std``
with the reference's constants; the joint-position mean is the JVRC-1 half-sitting pose. Our clock is
``(sin, cos)`` of the gait phase, already in [-1, 1], so mean 0 / std 1 is the natural choice.
"""

from __future__ import annotations

import torch
import torch.nn as nn
from rsl_rl.modules import EmpiricalNormalization

ROBOT_OBS_DIM = 29
"""Robot-state part of the observation (roll, pitch, angular velocity, q, qd)."""
EXTERNAL_OBS_DIM = 10
"""External part of the observation (two footsteps + clock)."""
OBS_DIM = ROBOT_OBS_DIM + EXTERNAL_OBS_DIM

HALF_SITTING_LEG = (-0.5236, 0.0, 0.0, 0.8727, 0.0, -0.4189)
"""Half-sitting pose of one leg (hip pitch, hip roll, hip yaw, knee, ankle roll, ankle pitch), rad."""
HALF_SITTING_POSE = HALF_SITTING_LEG * 2
"""Half-sitting pose of both legs (right then left, 12 joints), rad."""

OBS_NAMES: tuple[str, ...] = (
    ("roll", "pitch", "wx", "wy", "wz")
    + tuple(f"q{i}" for i in range(12))
    + tuple(f"qd{i}" for i in range(12))
    + ("t1x", "t1y", "t1z", "t1yaw", "t2x", "t2y", "t2z", "t2yaw", "clock_sin", "clock_cos")
)

# Immutable tuples so no caller can modify the constants in place; use obs_mean()/obs_std() for tensors.
OBS_MEAN: tuple[float, ...] = (0.0, 0.0) + (0.0,) * 3 + HALF_SITTING_POSE + (0.0,) * 12 + (0.0,) * 8 + (0.0,) * 2
OBS_STD: tuple[float, ...] = (0.2, 0.2) + (1.0,) * 3 + (0.5,) * 12 + (4.0,) * 12 + (1.0,) * 8 + (1.0,) * 2

OBS_NORMALIZATION_CHOICES = ("fixed", "empirical", "none")

PRIVILEGED_OBS_DIM = 9
"""Extra critic inputs with ``env.critic_privileged`` (``envs.observations.PRIVILEGED_NAMES``)."""
# Scales of the privileged extras: pelvis linear velocity (m/s), pelvis height above the lower sole (m, 0.80 at
# half-sitting), each foot's ground-reaction force over m*g (0.5 each in double support), friction (0.6-1.2) and
# the push force / 100 N (at most 0.4).
PRIVILEGED_MEAN: tuple[float, ...] = (0.0, 0.0, 0.0, 0.8, 0.5, 0.5, 0.9, 0.0, 0.0)
PRIVILEGED_STD: tuple[float, ...] = (0.5, 0.5, 0.5, 0.05, 0.5, 0.5, 0.2, 0.2, 0.2)

assert len(OBS_NAMES) == len(OBS_MEAN) == len(OBS_STD) == OBS_DIM
assert len(PRIVILEGED_MEAN) == len(PRIVILEGED_STD) == PRIVILEGED_OBS_DIM


def obs_mean(privileged: bool = False) -> torch.Tensor:
    """Fixed observation mean, shape (39,) or, with the privileged critic extras, (48,); float32."""
    return torch.tensor(OBS_MEAN + (PRIVILEGED_MEAN if privileged else ()), dtype=torch.float32)


def obs_std(privileged: bool = False) -> torch.Tensor:
    """Fixed observation std, shape (39,) or, with the privileged critic extras, (48,); float32."""
    return torch.tensor(OBS_STD + (PRIVILEGED_STD if privileged else ()), dtype=torch.float32)


class FixedNormalization(nn.Module):
    """``(x - mean) / std`` with constant buffers (saved in the state dict and baked into exports).

    Args:
        mean: (D,) mean.
        std: (D,) positive std.
    Forward: (..., D) -> (..., D).
    """

    def __init__(self, mean: torch.Tensor, std: torch.Tensor) -> None:
        super().__init__()
        if mean.shape != std.shape or mean.dim() != 1:
            raise ValueError(f"mean and std must be 1-D of equal shape, got {tuple(mean.shape)}, {tuple(std.shape)}")
        if bool((std <= 0).any()):
            raise ValueError("std must be positive")
        self.register_buffer("mean", mean.clone().float())
        self.register_buffer("std", std.clone().float())

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return (x - self.mean) / self.std

    @torch.jit.unused
    def update(self, x: torch.Tensor) -> None:
        """Constants: nothing to learn (present so all normalisers share one interface)."""


class NoNormalization(nn.Identity):
    """Identity normaliser with the ``update`` interface."""

    @torch.jit.unused
    def update(self, x: torch.Tensor) -> None:
        """Nothing to learn."""


def resolve_obs_normalization(mode: str | bool) -> str:
    """Map the ``obs_normalization`` option to one of ``OBS_NORMALIZATION_CHOICES``.

    rsl-rl's boolean convention is accepted: ``True`` -> ``"empirical"``, ``False`` -> ``"none"``.
    """
    if isinstance(mode, bool):
        return "empirical" if mode else "none"
    if mode not in OBS_NORMALIZATION_CHOICES:
        raise ValueError(f"obs_normalization={mode!r} is not valid; choose one of {OBS_NORMALIZATION_CHOICES}")
    return mode


def make_obs_normalizer(mode: str | bool, obs_dim: int) -> nn.Module:
    """Build the observation normaliser for ``mode`` ("fixed" | "empirical" | "none") over ``obs_dim`` inputs.

    "fixed" needs the 39-dim HuMam layout or the 48-dim privileged critic layout; "empirical" is rsl-rl's
    running mean/std (updated by ``update``, in train mode only); "none" is the identity. Every returned module
    has ``forward`` and ``update(x)``.
    """
    mode = resolve_obs_normalization(mode)
    if mode == "fixed":
        if obs_dim not in (OBS_DIM, OBS_DIM + PRIVILEGED_OBS_DIM):
            raise ValueError(
                f"obs_normalization='fixed' needs the {OBS_DIM}-dim HuMam observation or the "
                f"{OBS_DIM + PRIVILEGED_OBS_DIM}-dim privileged critic one, got {obs_dim}"
            )
        privileged = obs_dim != OBS_DIM
        return FixedNormalization(obs_mean(privileged), obs_std(privileged))
    if mode == "empirical":
        return EmpiricalNormalization(obs_dim)
    return NoNormalization()
