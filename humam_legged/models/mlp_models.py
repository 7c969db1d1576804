"""Feed-forward baseline (reference ``Gaussian_FF_Actor`` / ``FF_V``: 2 x 256 ReLU) as rsl-rl ``MLPModel``s."""

from __future__ import annotations

from tensordict import TensorDict

from .heads import HeadModel, Role
from .normalization import resolve_obs_normalization


class NormalizedMLPModel(HeadModel):
    """MLPModel with the selectable HuMam obs normalization and head init: normalized obs (B, obs_dim) -> MLP.

    Args (cfg keys): ``hidden_dims`` (default: the role's, (256, 256)), ``activation`` "relu",
    ``obs_normalization`` "fixed" | "empirical" | "running" | "none", ``distribution_cfg`` (actor only; None ->
    Gaussian, std 0.223, fixed), ``head_init`` "lhw" | "torch", ``output_init_scale`` (default: 0.01 actor, 1.0 critic),
    ``robot`` (whose layout the fixed normalization takes; "": the default robot).
    """

    def __init__(
        self,
        obs: TensorDict,
        obs_groups: dict[str, list[str]],
        obs_set: str,
        output_dim: int,
        hidden_dims: tuple[int, ...] | list[int] | None = None,
        activation: str = "relu",
        obs_normalization: str | bool = "fixed",
        distribution_cfg: dict | None = None,
        head_init: str = "lhw",
        output_init_scale: float | None = None,
        robot: str = "",
    ) -> None:
        resolve_obs_normalization(obs_normalization)  # a bad mode is refused before anything is built
        self._build_head(
            obs, obs_groups, obs_set, output_dim, hidden_dims, activation, distribution_cfg, head_init,
            output_init_scale,
        )  # fmt: skip
        self._build_obs_normalizer(obs_normalization, robot)


class MLPActor(NormalizedMLPModel):
    """Baseline actor: normalized obs -> 2 x 256 ReLU -> 12 action means, Gaussian std 0.223 fixed."""

    role = Role(stochastic=True, hidden_dims=(256, 256), output_init_scale=0.01)


class MLPCritic(NormalizedMLPModel):
    """Baseline critic: normalized obs -> 2 x 256 ReLU -> 1 value (no noise)."""

    role = Role(stochastic=False, hidden_dims=(256, 256), output_init_scale=1.0)
