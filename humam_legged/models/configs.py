"""rsl-rl ``actor``/``critic`` cfg dicts for the HuMam (Mamba) policy and the feed-forward baseline."""

from __future__ import annotations

from .encoder import MIXER_CHOICES, NORM_CHOICES, TOKEN_ORDER_CHOICES
from .normalization import OBS_NORMALIZATION_CHOICES, ROBOT_OBS_DIM
from .policies import DEFAULT_INIT_STD, HEAD_INIT_CHOICES, gaussian_distribution_cfg

POLICY_CHOICES = ("mamba", "mlp")
CRITIC_MODEL_CHOICES = ("mamba", "mlp")
"""Critic architecture of the Mamba policy: its own (or the shared) Mamba encoder, or the baseline's MLP."""

_COMMON_OPTS: dict = dict(
    obs_normalization="fixed",
    init_std=DEFAULT_INIT_STD,
    learn_std=False,
    head_init="lhw",
    activation="relu",
)
_POLICY_OPTS: dict[str, dict] = {
    "mamba": dict(
        _COMMON_OPTS,
        actor_hidden_dims=(256,),
        critic_hidden_dims=(256,),
        d_model=128,
        d_state=16,
        d_conv=4,
        expand=2,
        mixer="mamba",
        norm="prenorm_residual",
        token_order="robot_first",
        robot_obs_dim=ROBOT_OBS_DIM,
        shared_encoder=True,
        critic_model="mamba",
    ),
    "mlp": dict(_COMMON_OPTS, actor_hidden_dims=(256, 256), critic_hidden_dims=(256, 256)),
}
_CHOICES = {
    "obs_normalization": OBS_NORMALIZATION_CHOICES,
    "head_init": HEAD_INIT_CHOICES,
    "mixer": MIXER_CHOICES,
    "norm": NORM_CHOICES,
    "token_order": TOKEN_ORDER_CHOICES,
    "critic_model": CRITIC_MODEL_CHOICES,
}


def model_options(policy: str) -> dict:
    """Default options of ``model_cfgs(policy, ...)`` (a fresh dict)."""
    _check_policy(policy)
    return dict(_POLICY_OPTS[policy])


def _check_policy(policy: str) -> None:
    if policy not in POLICY_CHOICES:
        raise ValueError(f"unknown policy {policy!r}; valid choices: {POLICY_CHOICES}")


def model_cfgs(policy: str, **opts) -> tuple[dict, dict]:
    """Return ``(actor_cfg, critic_cfg)`` for ``train_cfg["actor"]`` / ``train_cfg["critic"]`` of rsl-rl 5.5.

    Args:
        policy: "mamba" (HuMam: shared ``TokenMambaEncoder`` + single 256 ReLU heads) or "mlp" (reference
            2 x 256 ReLU actor and critic). Both use the same obs normalisation and action noise.
        **opts: Overrides of ``model_options(policy)``:
            common: ``obs_normalization`` ("fixed" | "empirical" | "none"), ``init_std`` (0.223),
            ``learn_std`` (False), ``head_init`` ("lhw" | "torch"), ``activation`` ("relu"),
            ``actor_hidden_dims``, ``critic_hidden_dims``;
            mamba only: ``d_model`` (128), ``d_state`` (16), ``d_conv`` (4), ``expand`` (2),
            ``mixer`` ("mamba" | "paper_gate"), ``norm`` ("prenorm_residual" | "post_ln"),
            ``token_order`` ("robot_first" | "external_first"), ``robot_obs_dim`` (29),
            ``shared_encoder`` (True), ``critic_model`` ("mamba" | "mlp": a feed-forward critic of
            ``critic_hidden_dims``; it cannot share the actor's encoder).

    Raises:
        ValueError: unknown ``policy`` or an option value outside its choices.
        TypeError: an option that ``policy`` does not have.
    """
    _check_policy(policy)
    o = dict(_POLICY_OPTS[policy])
    unknown = sorted(set(opts) - set(o))
    if unknown:
        raise TypeError(f"unknown option(s) {unknown} for policy {policy!r}; valid: {sorted(o)}")
    o.update(opts)
    for key, choices in _CHOICES.items():
        if key in o and o[key] not in choices:
            raise ValueError(f"{key}={o[key]!r} is not valid; choose one of {choices}")

    dist = gaussian_distribution_cfg(o["init_std"], o["learn_std"])
    common = dict(activation=o["activation"], obs_normalization=o["obs_normalization"], head_init=o["head_init"])
    mlp_critic = dict(class_name="humam_legged.models:MLPCritic", hidden_dims=list(o["critic_hidden_dims"]), **common)
    if policy == "mlp":
        actor = dict(class_name="humam_legged.models:MLPActor", hidden_dims=list(o["actor_hidden_dims"]))
        return {**actor, **common, "distribution_cfg": dist}, mlp_critic

    if o["critic_model"] == "mlp" and o["shared_encoder"]:
        raise ValueError("critic_model='mlp' has no encoder to share: set shared_encoder=False")
    encoder = {k: o[k] for k in ("robot_obs_dim", "d_model", "d_state", "d_conv", "expand", "mixer", "norm")}
    encoder["token_order"] = o["token_order"]
    # The shared critic repeats the encoder options: they are checked against the actor's encoder, which makes
    # a logged cfg self-describing without allowing the two to disagree.
    shared = dict(shared_encoder=bool(o["shared_encoder"]))
    actor = dict(class_name="humam_legged.models:MambaActor", hidden_dims=list(o["actor_hidden_dims"]))
    mamba_critic = dict(class_name="humam_legged.models:MambaCritic", hidden_dims=list(o["critic_hidden_dims"]))
    critic = mlp_critic if o["critic_model"] == "mlp" else {**mamba_critic, **common, **encoder, **shared}
    return {**actor, **common, **encoder, **shared, "distribution_cfg": dist}, critic
