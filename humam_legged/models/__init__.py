"""HuMam policy models for rsl-rl: Mamba-1 token encoder, actor/critic classes, the MLP baseline.

Modules: ``options`` (typed options, defaults and choices), ``configs`` (rsl-rl actor/critic cfgs), ``heads``
(action noise, head init, actor/critic roles), ``sharing`` (the critic's use of the actor's encoder),
``encoder``/``mamba`` (the token encoder), ``token_models`` (``MambaActor``/``MambaCritic``), ``mlp_models``
(the baseline), ``memory``/``recurrent_models`` (actors with memory: Mamba along time, LSTM, GRU),
``normalization`` (observation normalizers). Export lives in ``humam_legged.policy.export``.

Use in a runner cfg::

    actor_cfg, critic_cfg = model_cfgs("mamba")        # or "mlp"
    train_cfg["actor"], train_cfg["critic"] = actor_cfg, critic_cfg   # algorithm: plain {"class_name": "PPO"}
"""

from .configs import model_cfgs
from .encoder import TokenMambaEncoder
from .heads import gaussian_distribution_cfg
from .mamba import MambaMixer, PaperGateMixer, mamba_reference_forward, selective_scan_reference
from .memory import MambaMemory
from .mlp_models import MLPActor, MLPCritic
from .normalization import (
    OBS_NORMALIZATION_CHOICES,
    FixedNormalization,
    make_obs_normalizer,
    obs_mean,
    obs_std,
)
from .options import (
    CRITIC_MODEL_CHOICES,
    DEFAULT_INIT_STD,
    HEAD_INIT_CHOICES,
    MEMORY_POLICIES,
    MIXER_CHOICES,
    NORM_CHOICES,
    POLICY_CHOICES,
    TOKEN_ORDER_CHOICES,
    EncoderConfig,
    GRUPolicyOptions,
    LSTMPolicyOptions,
    MambaMemoryOptions,
    MambaPolicyOptions,
    MLPPolicyOptions,
    PolicyOptions,
    model_options,
)
from .recurrent_models import MambaMemoryActor, RecurrentExport, RNNActor, StateSpec
from .token_models import MambaActor, MambaCritic

__all__ = [
    "CRITIC_MODEL_CHOICES",
    "DEFAULT_INIT_STD",
    "EncoderConfig",
    "HEAD_INIT_CHOICES",
    "MEMORY_POLICIES",
    "MIXER_CHOICES",
    "NORM_CHOICES",
    "OBS_NORMALIZATION_CHOICES",
    "POLICY_CHOICES",
    "TOKEN_ORDER_CHOICES",
    "FixedNormalization",
    "MLPActor",
    "MLPCritic",
    "MambaActor",
    "MambaCritic",
    "MambaMemory",
    "MambaMemoryActor",
    "MambaMemoryOptions",
    "MambaMixer",
    "MambaPolicyOptions",
    "GRUPolicyOptions",
    "LSTMPolicyOptions",
    "MLPPolicyOptions",
    "RNNActor",
    "RecurrentExport",
    "StateSpec",
    "PaperGateMixer",
    "PolicyOptions",
    "TokenMambaEncoder",
    "gaussian_distribution_cfg",
    "make_obs_normalizer",
    "mamba_reference_forward",
    "model_cfgs",
    "model_options",
    "obs_mean",
    "obs_std",
    "selective_scan_reference",
]
