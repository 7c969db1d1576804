"""Typed model options: the one home of the encoder's and the policies' defaults and valid choices.

``EncoderConfig`` describes a ``TokenMambaEncoder``; ``MLPPolicyOptions`` / ``MambaPolicyOptions`` are the
``model`` section of a run's ``config.yaml`` (``TrainConfig.model``), flat so that ``--set model.d_model=64``
and every stored run config keep their keys. The Mamba options take the encoder's defaults from
``EncoderConfig`` instead of repeating them.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Any, ClassVar

from envs.choices import check_choice

from .normalization import OBS_NORMALIZATION_CHOICES, resolve_obs_normalization

POLICY_CHOICES = ("mamba", "mlp", "mamba_memory", "lstm", "gru")
MEMORY_POLICIES = ("mamba_memory", "lstm", "gru")
"""Policies whose actor carries a state from one control step to the next (``recurrent_models``)."""
MIXER_CHOICES = ("mamba", "paper_gate")
NORM_CHOICES = ("prenorm_residual", "post_ln")
TOKEN_ORDER_CHOICES = ("robot_first", "external_first")
PROJECTION_CHOICES = ("split", "concat")
"""What each token's projection reads: its own part of the observation, or the whole concatenated state (paper
Sec. III-C: ``z_robot, z_ext = f_proj(s_t)`` with ``s_t = [s_robot; s_ext]``)."""
HEAD_INIT_CHOICES = ("lhw", "torch")
CRITIC_MODEL_CHOICES = ("mamba", "mlp")
"""Critic architecture of the Mamba policy: its own (or the shared) Mamba encoder, or the baseline's MLP."""

DEFAULT_INIT_STD = 0.223
"""Action noise std of the reference (LearningHumanoidWalking), rad."""
DEFAULT_STD_RANGE = (1e-6, 1e6)
"""rsl-rl's clamp of the action std, rad: wide enough never to act."""


@dataclass
class EncoderConfig:
    """Options of the HuMam token encoder (``TokenMambaEncoder``); the observation width is the model's.

    Attributes:
        robot_obs_dim: Width of the robot token's input (None: the robot's, JVRC-1 29); the rest of the obs forms
            the external token.
        d_model: Token width (128).
        d_state, d_conv, expand: Mamba-1 sizes (16, 4, 2); ignored by ``mixer="paper_gate"``.
        mixer: "mamba" (Mamba-1, what the authors' code uses) or "paper_gate" (paper Eq. 15).
        norm: "prenorm_residual" (``RMSNorm(tok + mixer(RMSNorm(tok)))``) or "post_ln" (``LayerNorm(mixer(tok))``).
        token_order: "robot_first" or "external_first" (only the second token's output sees both tokens).
        projection: "split" (each token from its own part of the obs) or "concat" (both from the whole obs).
        obs_normalization: "fixed" (reference constants) | "empirical" | "running" | "none"; rsl-rl's booleans
            are accepted and stored as "empirical" / "none".
    """

    robot_obs_dim: int | None = None
    d_model: int = 128
    d_state: int = 16
    d_conv: int = 4
    expand: int = 2
    mixer: str = "mamba"
    norm: str = "prenorm_residual"
    token_order: str = "robot_first"
    obs_normalization: str = "fixed"
    projection: str = "split"

    def __post_init__(self) -> None:
        check_choice("mixer", self.mixer, MIXER_CHOICES)
        check_choice("projection", self.projection, PROJECTION_CHOICES)
        check_choice("norm", self.norm, NORM_CHOICES)
        check_choice("token_order", self.token_order, TOKEN_ORDER_CHOICES)
        self.obs_normalization = resolve_obs_normalization(self.obs_normalization)

    @classmethod
    def from_options(cls, options: dict[str, Any]) -> EncoderConfig:
        """Build from keyword options, where ``None`` means the default.

        Raises:
            TypeError: An option the encoder does not have.
        """
        given = {k: v for k, v in options.items() if v is not None}
        unknown = sorted(set(given) - set(cls.names()))
        if unknown:
            raise TypeError(f"unknown encoder options {unknown}; valid: {sorted(cls.names())}")
        return cls(**given)

    @classmethod
    def names(cls) -> tuple[str, ...]:
        return tuple(f.name for f in dataclasses.fields(cls))

    def to_dict(self) -> dict[str, Any]:
        return dataclasses.asdict(self)


_ENCODER = EncoderConfig()  # the defaults the Mamba policy options refer to


@dataclass
class MLPPolicyOptions:
    """Options of the feed-forward baseline (reference 2 x 256 ReLU actor and critic); common to both policies.

    Attributes:
        obs_normalization: "fixed" | "empirical" | "running" (the paper author's, clipped at 10) | "none".
        init_std, learn_std: Gaussian action noise (0.223 rad, fixed).
        std_range: (min, max) the std is clamped to, rad (rsl-rl's (1e-6, 1e6); the author's log-std clamp
            [-5, 2] is (exp(-5), exp(2))).
        head_init: "lhw" (normc, last actor layer x 0.01) or "torch".
        activation: Head activation ("relu").
        actor_hidden_dims, critic_hidden_dims: Head hidden sizes.
    """

    policy: ClassVar[str] = "mlp"
    obs_normalization: str = "fixed"
    init_std: float = DEFAULT_INIT_STD
    learn_std: bool = False
    std_range: tuple[float, float] = DEFAULT_STD_RANGE
    head_init: str = "lhw"
    activation: str = "relu"
    actor_hidden_dims: tuple[int, ...] = (256, 256)
    critic_hidden_dims: tuple[int, ...] = (256, 256)

    def __post_init__(self) -> None:
        self.check()

    def check(self) -> None:
        """Raise ``ValueError`` on a value outside its choices (also after ``apply_overrides``, which sets fields)."""
        check_choice("obs_normalization", self.obs_normalization, OBS_NORMALIZATION_CHOICES)
        check_choice("head_init", self.head_init, HEAD_INIT_CHOICES)
        low, high = (float(x) for x in self.std_range) if len(self.std_range) == 2 else (math.nan, math.nan)
        if not (0 < low < high and math.isfinite(high)):
            raise ValueError(f"std_range must be [min, max] with 0 < min < max, got {list(self.std_range)}")
        if not low <= self.init_std <= high:
            raise ValueError(f"init_std {self.init_std} lies outside std_range {list(self.std_range)}")

    def to_dict(self) -> dict[str, Any]:
        return dataclasses.asdict(self)


@dataclass
class MambaPolicyOptions(MLPPolicyOptions):
    """Options of the HuMam policy: the common options with single 256 heads, the encoder's, and the critic's.

    Attributes:
        d_model, d_state, d_conv, expand, mixer, norm, token_order, robot_obs_dim, projection: ``EncoderConfig`` options
            (``obs_normalization`` is the common option).
        shared_encoder: The critic uses the actor's encoder (paper default).
        critic_model: "mamba" or "mlp" (a feed-forward critic of ``critic_hidden_dims``; needs
            ``shared_encoder=False``).
        critic_trains_encoder: With a shared encoder, the value loss's gradient reaches it (the paper's shared
            representation); False stops it at the encoder's output, so that the policy loss alone trains the
            encoder (a diagnostic of the collapse, not the paper's model).
    """

    policy: ClassVar[str] = "mamba"
    actor_hidden_dims: tuple[int, ...] = (256,)
    critic_hidden_dims: tuple[int, ...] = (256,)
    d_model: int = _ENCODER.d_model
    d_state: int = _ENCODER.d_state
    d_conv: int = _ENCODER.d_conv
    expand: int = _ENCODER.expand
    mixer: str = _ENCODER.mixer
    norm: str = _ENCODER.norm
    token_order: str = _ENCODER.token_order
    robot_obs_dim: int = _ENCODER.robot_obs_dim
    projection: str = _ENCODER.projection
    shared_encoder: bool = True
    critic_model: str = "mamba"
    critic_trains_encoder: bool = True

    def check(self) -> None:
        super().check()
        self.encoder()  # checks the encoder's choices
        check_choice("critic_model", self.critic_model, CRITIC_MODEL_CHOICES)
        if self.critic_model == "mlp" and self.shared_encoder:
            raise ValueError("critic_model='mlp' has no encoder to share: set shared_encoder=False")
        if not self.critic_trains_encoder and not self.shared_encoder:
            raise ValueError(
                "critic_trains_encoder=False needs shared_encoder=True: a critic's own encoder is its to train"
            )

    def encoder(self) -> EncoderConfig:
        """The actor's encoder."""
        return EncoderConfig(**{name: getattr(self, name) for name in EncoderConfig.names()})


@dataclass
class MambaMemoryOptions(MLPPolicyOptions):
    """Options of the Mamba-memory actor (``MambaMemoryActor``): the common options, a 256 head, and the memory's
    Mamba-1 sizes. The critic is the baseline's feed-forward ``critic_hidden_dims``.

    Attributes:
        d_model: Token width and latent (128); d_state, d_conv, expand: Mamba-1 sizes (16, 4, 2).
    """

    policy: ClassVar[str] = "mamba_memory"
    actor_hidden_dims: tuple[int, ...] = (256,)
    d_model: int = 128
    d_state: int = 16
    d_conv: int = 4
    expand: int = 2

    def check(self) -> None:
        super().check()
        if self.d_conv < 2:
            raise ValueError(f"d_conv must be >= 2 for a memory (a conv window to carry), got {self.d_conv}")


@dataclass
class LSTMPolicyOptions(MLPPolicyOptions):
    """Options of rsl-rl's recurrent actor (``RNNActor``) as an LSTM: the common options, a 256 head, the RNN's
    size. The critic is the baseline's feed-forward ``critic_hidden_dims``.

    Attributes:
        rnn_hidden_dim: Hidden (and cell) state width (128, the Mamba memory's d_model); rnn_num_layers: 1.
    """

    policy: ClassVar[str] = "lstm"
    actor_hidden_dims: tuple[int, ...] = (256,)
    rnn_hidden_dim: int = 128
    rnn_num_layers: int = 1


@dataclass
class GRUPolicyOptions(LSTMPolicyOptions):
    """``LSTMPolicyOptions`` for the GRU."""

    policy: ClassVar[str] = "gru"


PolicyOptions = MLPPolicyOptions | MambaPolicyOptions | MambaMemoryOptions | LSTMPolicyOptions
_OPTIONS: dict[str, type[MLPPolicyOptions]] = {
    "mlp": MLPPolicyOptions,
    "mamba": MambaPolicyOptions,
    "mamba_memory": MambaMemoryOptions,
    "lstm": LSTMPolicyOptions,
    "gru": GRUPolicyOptions,
}


def model_options(policy: str, **overrides: Any) -> MLPPolicyOptions:
    """The typed options of ``policy`` (``POLICY_CHOICES``): defaults, then ``overrides``.

    Raises:
        ValueError: Unknown ``policy`` or an option value outside its choices.
        TypeError: An option that ``policy`` does not have.
    """
    check_choice("policy", policy, POLICY_CHOICES)
    cls = _OPTIONS[policy]
    valid = [f.name for f in dataclasses.fields(cls)]
    unknown = sorted(set(overrides) - set(valid))
    if unknown:
        raise TypeError(f"unknown option(s) {unknown} for policy {policy!r}; valid: {sorted(valid)}")
    return cls(**overrides)
