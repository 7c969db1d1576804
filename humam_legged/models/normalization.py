"""The fixed observation normalization of the reference (LearningHumanoidWalking) and the other normalizers.

The layout and its constants live in one table per robot, ``envs.mdp.observations.observation_layout(robot)``
(also rendered in the README): the policy observation (``TensorDict`` group ``"policy"``, same for ``"critic"``)
is the robot token (JVRC-1: indices 0:29: roll, pitch, angular velocity, 12 joint positions, 12 joint velocities)
then the external token (29:39: two footstep targets and the gait clock); the privileged critic adds 9 values.
The fixed normalization is ``(obs - mean) / std``; the joint-position mean is the robot's nominal pose. The
clock is ``(sin, cos)`` of the gait phase, already in [-1, 1], so mean 0 / std 1 is the natural choice.
"""

from __future__ import annotations

import torch
import torch.nn as nn
from rsl_rl.modules import EmpiricalNormalization

from envs.choices import check_choice
from envs.mdp.observations import ObservationLayout, observation_layout

OBS_NORMALIZATION_CHOICES = ("fixed", "empirical", "running", "none")


def obs_mean(layout: ObservationLayout, privileged: bool = False) -> torch.Tensor:
    """Fixed observation mean of ``layout``, shape (num_obs,) or, with the privileged critic extras,
    (num_obs + num_privileged,) (JVRC-1: 39 or 48); float32."""
    width = layout.num_obs + (layout.num_privileged if privileged else 0)
    return torch.tensor(layout.normalization_mean[:width], dtype=torch.float32)


def obs_std(layout: ObservationLayout, privileged: bool = False) -> torch.Tensor:
    """Fixed observation std of ``layout``, shaped as ``obs_mean``; float32."""
    width = layout.num_obs + (layout.num_privileged if privileged else 0)
    return torch.tensor(layout.normalization_std[:width], dtype=torch.float32)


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
        """Constants: nothing to learn (present so all normalizers share one interface)."""


class RunningNormalization(EmpiricalNormalization):
    """The paper author's ``NormObs``: running mean and variance over every training sample, then
    ``clip((x - mean) / (std + 1e-4), -10, 10)`` (``allenwang-git/mamba_quad``, ``torchrl/env/base_wrapper.py``).

    The statistics are rsl-rl's ``EmpiricalNormalization`` (buffers in the state dict, merged over ranks, updated
    in train mode only); rsl-rl's PPO updates them once per iteration from the whole rollout, after the update,
    where the author's wrapper updates them at every env step before normalizing it. Frozen, they are constants
    of the checkpoint and of the ONNX export.

    Forward: (..., D) -> (..., D), each value in [-clip, clip].
    """

    def __init__(self, shape: int, eps: float = 1e-4, clip: float = 10.0) -> None:
        super().__init__(shape, eps=eps)
        self.clip = float(clip)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return torch.clamp((x - self._mean) / (self._std + self.eps), -self.clip, self.clip)


class NoNormalization(nn.Identity):
    """Identity normalizer with the ``update`` interface."""

    @torch.jit.unused
    def update(self, x: torch.Tensor) -> None:
        """Nothing to learn."""


def resolve_obs_normalization(mode: str | bool) -> str:
    """Map the ``obs_normalization`` option to one of ``OBS_NORMALIZATION_CHOICES``.

    rsl-rl's boolean convention is accepted: ``True`` -> ``"empirical"``, ``False`` -> ``"none"``.
    """
    if isinstance(mode, bool):
        return "empirical" if mode else "none"
    check_choice("obs_normalization", mode, OBS_NORMALIZATION_CHOICES)
    return mode


def make_obs_normalizer(mode: str | bool, obs_dim: int, robot: str = "") -> nn.Module:
    """Build the observation normalizer for ``mode`` ("fixed" | "empirical" | "running" | "none") over ``obs_dim``
    inputs of ``robot`` (a name, folder or spec file; "": the default robot).

    "fixed" needs the robot's policy observation or its privileged critic one; "empirical" is rsl-rl's
    running mean/std (updated by ``update``, in train mode only); "running" is the paper author's (the same
    statistics, clipped at 10 std); "none" is the identity. Every returned module
    has ``forward`` and ``update(x)``.
    """
    mode = resolve_obs_normalization(mode)
    if mode == "fixed":
        layout = observation_layout(robot or None)
        policy, critic = layout.num_obs, layout.num_obs + layout.num_privileged
        if obs_dim not in (policy, critic):
            raise ValueError(
                f"obs_normalization='fixed' needs {layout.robot.name}'s {policy}-dim HuMam observation or its "
                f"{critic}-dim privileged critic one, got {obs_dim}"
            )
        privileged = obs_dim != policy
        return FixedNormalization(obs_mean(layout, privileged), obs_std(layout, privileged))
    if mode == "empirical":
        return EmpiricalNormalization(obs_dim)
    if mode == "running":
        return RunningNormalization(obs_dim)
    return NoNormalization()
