"""HuMam policy models for rsl-rl 5.5: Mamba-1 token encoder, actor/critic classes, the MLP baseline, export.

Use in a runner cfg::

    actor_cfg, critic_cfg = model_cfgs("mamba")        # or "mlp"
    train_cfg["actor"], train_cfg["critic"] = actor_cfg, critic_cfg   # algorithm: plain {"class_name": "PPO"}
"""

from .configs import POLICY_CHOICES, model_cfgs, model_options
from .encoder import MIXER_CHOICES, NORM_CHOICES, TOKEN_ORDER_CHOICES, TokenMambaEncoder
from .export import export_policy_onnx, onnx_module
from .mamba import MambaMixer, PaperGateMixer, mamba_reference_forward, selective_scan_reference
from .normalization import (
    EXTERNAL_OBS_DIM,
    HALF_SITTING_POSE,
    OBS_DIM,
    OBS_MEAN,
    OBS_NAMES,
    OBS_NORMALIZATION_CHOICES,
    OBS_STD,
    ROBOT_OBS_DIM,
    FixedNormalization,
    make_obs_normalizer,
    obs_mean,
    obs_std,
)
from .policies import (
    DEFAULT_INIT_STD,
    ENCODER_DEFAULTS,
    MambaActor,
    MambaCritic,
    MLPActor,
    MLPCritic,
    gaussian_distribution_cfg,
)

__all__ = [
    "DEFAULT_INIT_STD",
    "ENCODER_DEFAULTS",
    "EXTERNAL_OBS_DIM",
    "HALF_SITTING_POSE",
    "MIXER_CHOICES",
    "NORM_CHOICES",
    "OBS_DIM",
    "OBS_MEAN",
    "OBS_NAMES",
    "OBS_NORMALIZATION_CHOICES",
    "OBS_STD",
    "POLICY_CHOICES",
    "ROBOT_OBS_DIM",
    "TOKEN_ORDER_CHOICES",
    "FixedNormalization",
    "MLPActor",
    "MLPCritic",
    "MambaActor",
    "MambaCritic",
    "MambaMixer",
    "PaperGateMixer",
    "TokenMambaEncoder",
    "export_policy_onnx",
    "onnx_module",
    "gaussian_distribution_cfg",
    "make_obs_normalizer",
    "mamba_reference_forward",
    "model_cfgs",
    "model_options",
    "obs_mean",
    "obs_std",
    "selective_scan_reference",
]
