"""What every HuMam model shares: the Gaussian action noise, the reference's head init, the actor/critic roles,
deep copies that survive a cached distribution, and the rsl-rl ``MLPModel`` head built from them."""

from __future__ import annotations

import copy
from dataclasses import dataclass
from typing import ClassVar

import torch
import torch.nn as nn
from rsl_rl.models import MLPModel
from tensordict import TensorDict

from envs.choices import check_choice

from .normalization import make_obs_normalizer, resolve_obs_normalization
from .options import DEFAULT_INIT_STD, DEFAULT_STD_RANGE, HEAD_INIT_CHOICES


def gaussian_distribution_cfg(
    init_std: float = DEFAULT_INIT_STD, learn_std: bool = False, std_range: tuple[float, float] = DEFAULT_STD_RANGE
) -> dict:
    """rsl-rl ``distribution_cfg`` for a state-independent Gaussian.

    ``learn_std=False`` (the reference's fixed noise) makes rsl-rl's ``std_param`` a ``requires_grad=False``
    parameter: it never receives a gradient, so Adam never changes it, and it is still saved/loaded.
    A learned std is parameterized in log space: an Adam step then changes it by a fraction of its value, where a
    scalar std of 0.223 could be driven to rsl-rl's 1e-6 floor by a few dozen steps at lr 3e-4. ``std_range``
    clamps the std (in log space for a learned one, so that a clamped std gets no gradient).
    """
    return {
        "class_name": "rsl_rl.modules.distribution:GaussianDistribution",
        "init_std": float(init_std),
        "std_range": [float(std_range[0]), float(std_range[1])],
        "std_type": "log" if learn_std else "scalar",
        "learn_std": bool(learn_std),
    }


def init_head(mlp: nn.Module, head_init: str, output_scale: float) -> None:
    """Initialise a head's Linear layers.

    "lhw": the reference's normc init (each output unit's weight row ~ N(0, 1) rescaled to unit norm, zero
    bias) with the last layer's weights times ``output_scale`` (0.01 for the actor so initial actions stay
    near the half-sitting pose). "torch": keep PyTorch's default init. Runs after rsl-rl's own init (6.x
    initialises distribution-specific rows of ``mlp.output_layer``), so "lhw" replaces all of it.
    """
    check_choice("head_init", head_init, HEAD_INIT_CHOICES)
    if head_init == "torch":
        return
    linears = [m for m in mlp.modules() if isinstance(m, nn.Linear)]
    with torch.no_grad():
        for lin in linears:
            w = torch.randn_like(lin.weight)
            lin.weight.copy_(w / w.norm(dim=1, keepdim=True))
            if lin.bias is not None:
                lin.bias.zero_()
        linears[-1].weight.mul_(output_scale)


@dataclass(frozen=True)
class Role:
    """What makes a model an actor or a critic: its defaults and whether it has action noise.

    Attributes:
        stochastic: An actor (Gaussian noise, ``distribution_cfg`` accepted) or a critic (deterministic value).
        hidden_dims: Default head hidden sizes.
        output_init_scale: Default scale of the last layer's "lhw" init (0.01 actor, 1.0 critic).
    """

    stochastic: bool
    hidden_dims: tuple[int, ...]
    output_init_scale: float

    def head_args(
        self,
        model: str,
        hidden_dims: tuple[int, ...] | list[int] | None,
        distribution_cfg: dict | None,
        output_init_scale: float | None,
    ) -> tuple[tuple[int, ...] | list[int], dict | None, float]:
        """``(hidden_dims, distribution_cfg, output_init_scale)`` with this role's defaults filled in.

        Raises:
            TypeError: A critic given a ``distribution_cfg`` (it has no action noise).
        """
        if not self.stochastic and distribution_cfg is not None:
            raise TypeError(f"{model} is deterministic and takes no distribution_cfg")
        if self.stochastic and distribution_cfg is None:
            distribution_cfg = gaussian_distribution_cfg()
        return (
            self.hidden_dims if hidden_dims is None else hidden_dims,
            distribution_cfg,
            self.output_init_scale if output_init_scale is None else output_init_scale,
        )


class DeepcopySafe(nn.Module):
    """Deep-copies a model without the distribution's cached ``torch.distributions.Normal``.

    rsl-rl's distributions keep the last stochastic forward's ``Normal``; after a forward with grad its
    tensors are non-leaf and ``copy.deepcopy`` of the model raises. The cache is transient (rebuilt by the
    next stochastic forward), so the copy simply starts without it; the original is untouched.
    """

    def __deepcopy__(self, memo: dict) -> nn.Module:
        dist = self._modules.get("distribution")
        cached = getattr(dist, "_distribution", None) if dist is not None else None
        if cached is not None:
            memo[id(cached)] = None  # deepcopy returns memo entries as-is
        new = self.__class__.__new__(self.__class__)
        memo[id(self)] = new
        new.__setstate__(copy.deepcopy(self.__dict__, memo))
        return new


class HeadModel(DeepcopySafe, MLPModel):
    """An rsl-rl ``MLPModel`` whose head takes its defaults from the class's ``role`` and the reference's init.

    Subclasses choose the latent (``_get_latent_dim``/``get_latent``) and call ``_build_head`` as their model's
    ``__init__`` (``base``: the rsl-rl class that builds it, e.g. ``RNNModel``, with its own keywords). rsl-rl's obs
    normalization is switched off; a subclass that normalizes its whole observation itself calls
    ``_build_obs_normalizer``, which ``update_normalization`` then updates.
    """

    role: ClassVar[Role]

    def _build_head(
        self,
        obs: TensorDict,
        obs_groups: dict[str, list[str]],
        obs_set: str,
        output_dim: int,
        hidden_dims: tuple[int, ...] | list[int] | None,
        activation: str,
        distribution_cfg: dict | None,
        head_init: str,
        output_init_scale: float | None,
        base: type[MLPModel] = MLPModel,
        **base_kwargs,
    ) -> None:
        hidden_dims, distribution_cfg, output_init_scale = self.role.head_args(
            type(self).__name__, hidden_dims, distribution_cfg, output_init_scale
        )
        # Keywords: rsl-rl 6 added ``network_cfg`` before ``distribution_cfg``.
        base.__init__(
            self,
            obs,
            obs_groups,
            obs_set,
            output_dim,
            hidden_dims=hidden_dims,
            activation=activation,
            obs_normalization=False,
            distribution_cfg=distribution_cfg,
            **base_kwargs,
        )
        init_head(self.mlp, head_init, output_init_scale)

    def _build_obs_normalizer(self, obs_normalization: str | bool, robot: str) -> None:
        """The HuMam obs normalization of the concatenated observation (``make_obs_normalizer``), as
        ``obs_normalizer``."""
        mode = resolve_obs_normalization(obs_normalization)
        self.obs_normalization_mode = mode
        # MLPModel's flag means "has running statistics"; its JIT/ONNX wrappers deep-copy obs_normalizer, so the
        # fixed constants are baked into exports.
        self.obs_normalization = mode in ("empirical", "running")
        self.obs_normalizer = make_obs_normalizer(mode, self.obs_dim, robot)

    def update_normalization(self, obs: TensorDict) -> None:
        """Update the normalizer's running statistics (no-op for "fixed"/"none")."""
        self.obs_normalizer.update(torch.cat([obs[g] for g in self.obs_groups], dim=-1))  # type: ignore[operator]
