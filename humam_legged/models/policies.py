"""rsl-rl 5.5 actor/critic models for HuMam (Mamba encoder) and the feed-forward baseline.

All four classes subclass ``rsl_rl.models.MLPModel`` so they inherit its distribution, log-prob, KL, entropy
and ``forward(obs, masks, hidden_state, stochastic_output)`` contract, and can be named in a runner cfg as
``"humam_legged.models:MambaActor"`` (or passed as class objects).

Shared encoder (paper default)
------------------------------
rsl-rl's ``PPO.__init__`` builds ONE optimizer over ``chain(actor.parameters(), critic.parameters())``; a
module registered in both models would be stepped twice per update (and clipped in both groups). So the
encoder is *registered only in the actor*: the ``MambaActor`` owns it (``actor.encoder``, in
``actor_state_dict`` and ONNX), and the ``MambaCritic`` keeps a plain, unregistered Python reference
(``object.__setattr__``), so it is not in ``critic.parameters()``/``critic.state_dict()`` yet the value loss
back-propagates into it.

The critic finds the actor's encoder through a one-slot hand-off: ``MambaActor.__init__`` offers its encoder
together with a weak reference to the ``obs`` TensorDict it was built from, and ``MambaCritic.__init__``
claims it only if it receives the very same ``obs`` object. That is exactly what ``PPO.construct_algorithm``
does (actor first, then critic, same ``obs``), so plain ``"PPO"`` works with no subclass and the cfg stays
plain (``resolve_class`` deep-copies it, so passing a module through the cfg would not share it). A critic
built any other way raises instead of silently creating a second encoder. Consequences:

* ``save``/``load``: the encoder (and its normaliser) travels in ``actor_state_dict``; loading the actor
  restores what the critic uses. Loading only the critic (``load_cfg={"critic": True}``) restores just its
  head.
* devices: ``actor.to(device)`` moves the encoder; ``critic.to`` moves the head only (PPO moves both).
* ``copy.deepcopy((actor, critic))`` keeps the sharing (deepcopy memo); deep-copying the critic alone gives it
  a private copy of the encoder.
* gradient clipping: the encoder's gradient (surrogate + value) is clipped with the actor's parameters.
"""

from __future__ import annotations

import copy
import weakref

import torch
import torch.nn as nn
from rsl_rl.models import MLPModel
from rsl_rl.modules import HiddenState
from tensordict import TensorDict

from .encoder import TokenMambaEncoder
from .normalization import ROBOT_OBS_DIM, make_obs_normalizer, resolve_obs_normalization

DEFAULT_INIT_STD = 0.223
"""Action noise std of the reference (LearningHumanoidWalking), rad."""

HEAD_INIT_CHOICES = ("lhw", "torch")

ENCODER_DEFAULTS: dict = dict(
    robot_obs_dim=ROBOT_OBS_DIM,
    d_model=128,
    d_state=16,
    d_conv=4,
    expand=2,
    mixer="mamba",
    norm="prenorm_residual",
    token_order="robot_first",
    obs_normalization="fixed",
)
"""HuMam encoder options; ``None`` in a model's kwargs means this default (shared critic: the actor's)."""


def gaussian_distribution_cfg(init_std: float = DEFAULT_INIT_STD, learn_std: bool = False) -> dict:
    """rsl-rl ``distribution_cfg`` for a state-independent Gaussian.

    ``learn_std=False`` (the reference's fixed noise) makes rsl-rl's ``std_param`` a ``requires_grad=False``
    parameter: it never receives a gradient, so Adam never changes it, and it is still saved/loaded.
    A learned std is parameterized in log space: an Adam step then changes it by a fraction of its value, where a
    scalar std of 0.223 could be driven to rsl-rl's 1e-6 floor by a few dozen steps at lr 3e-4.
    """
    return {
        "class_name": "rsl_rl.modules.distribution:GaussianDistribution",
        "init_std": float(init_std),
        "std_type": "log" if learn_std else "scalar",
        "learn_std": bool(learn_std),
    }


def init_head(mlp: nn.Module, head_init: str, output_scale: float) -> None:
    """Initialise a head's Linear layers.

    "lhw": the reference's normc init (each output unit's weight row ~ N(0, 1) rescaled to unit norm, zero
    bias) with the last layer's weights times ``output_scale`` (0.01 for the actor so initial actions stay
    near the half-sitting pose). "torch": keep PyTorch's default init.
    """
    if head_init not in HEAD_INIT_CHOICES:
        raise ValueError(f"head_init={head_init!r} is not valid; choose one of {HEAD_INIT_CHOICES}")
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


# One latent per shared encoder, kept outside the module so copies and state dicts never see it.
_LATENT_CACHE: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()


class _DeepcopySafe(nn.Module):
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


# --------------------------------------------------------------------------------------------------
# Shared-encoder hand-off (see module docstring)
# --------------------------------------------------------------------------------------------------


class _EncoderOffer:
    """The latest actor's encoder, tagged with the obs object it was built from (weak references only)."""

    obs_ref: weakref.ref | None = None
    encoder_ref: weakref.ref | None = None


def _offer_encoder(obs: TensorDict, encoder: TokenMambaEncoder) -> None:
    _EncoderOffer.obs_ref = weakref.ref(obs)
    _EncoderOffer.encoder_ref = weakref.ref(encoder)


def _claim_encoder(obs: TensorDict) -> TokenMambaEncoder:
    obs_ref, enc_ref = _EncoderOffer.obs_ref, _EncoderOffer.encoder_ref
    encoder = enc_ref() if enc_ref is not None else None
    if obs_ref is None or obs_ref() is not obs or encoder is None:
        raise RuntimeError(
            "MambaCritic(shared_encoder=True) must be built right after a MambaActor(shared_encoder=True) "
            "from the same obs TensorDict (rsl-rl's PPO.construct_algorithm does this). Build the actor "
            "first, or use shared_encoder=False for separate encoders."
        )
    _clear_offer()
    return encoder


def _clear_offer() -> None:
    _EncoderOffer.obs_ref = None
    _EncoderOffer.encoder_ref = None


# --------------------------------------------------------------------------------------------------
# Mamba models
# --------------------------------------------------------------------------------------------------


class _TokenEncoderModel(_DeepcopySafe, MLPModel):
    """MLPModel whose latent is ``TokenMambaEncoder(concat(obs groups))`` instead of the normalised obs."""

    _shared_role: str = "owner"  # "owner": registers and offers its encoder; "borrower": claims the actor's

    def __init__(
        self,
        obs: TensorDict,
        obs_groups: dict[str, list[str]],
        obs_set: str,
        output_dim: int,
        hidden_dims: tuple[int, ...] | list[int],
        activation: str,
        distribution_cfg: dict | None,
        encoder_opts: dict,
        shared_encoder: bool,
        head_init: str,
        output_init_scale: float,
    ) -> None:
        given = {k: v for k, v in encoder_opts.items() if v is not None}
        unknown = set(given) - set(ENCODER_DEFAULTS)
        if unknown:
            raise TypeError(f"unknown encoder options {sorted(unknown)}; valid: {sorted(ENCODER_DEFAULTS)}")
        if "obs_normalization" in given:
            given["obs_normalization"] = resolve_obs_normalization(given["obs_normalization"])

        borrowed: TokenMambaEncoder | None = None
        if shared_encoder and self._shared_role == "borrower":
            borrowed = _claim_encoder(obs)
            # Options given to a shared critic must agree with the actor's encoder (they cannot take effect).
            clash = {k: (v, borrowed.config[k]) for k, v in given.items() if borrowed.config[k] != v}
            if clash:
                raise ValueError(f"shared critic encoder options differ from the actor's (critic, actor): {clash}")
            opts = {k: borrowed.config[k] for k in ENCODER_DEFAULTS}
        else:
            opts = {**ENCODER_DEFAULTS, **given}
        # MLPModel.__init__ calls _get_latent_dim(), so the latent width must be known before it runs.
        self._encoder_latent_dim = 2 * int(opts["d_model"])

        # obs_normalization=False: the normaliser lives inside the (possibly shared) encoder instead.
        super().__init__(obs, obs_groups, obs_set, output_dim, hidden_dims, activation, False, distribution_cfg)
        init_head(self.mlp, head_init, output_init_scale)

        self.shared_encoder = bool(shared_encoder)
        self.obs_normalization_mode: str = opts["obs_normalization"]
        if borrowed is not None:
            if borrowed.obs_dim != self.obs_dim:
                raise ValueError(
                    f"shared encoder expects {borrowed.obs_dim}-dim obs but '{obs_set}' groups "
                    f"{self.obs_groups} give {self.obs_dim}"
                )
            # Unregistered on purpose: keeps the encoder out of critic.parameters() / state_dict() / to().
            object.__setattr__(self, "encoder", borrowed)
            self.owns_encoder = False
        else:
            self.encoder = TokenMambaEncoder(obs_dim=self.obs_dim, **opts)
            self.owns_encoder = True
            if shared_encoder:
                _offer_encoder(obs, self.encoder)
            elif self._shared_role == "owner":
                _clear_offer()  # a later shared critic must not pick up an older actor's encoder

    def _get_latent_dim(self) -> int:
        return self._encoder_latent_dim

    def get_latent(
        self, obs: TensorDict, masks: torch.Tensor | None = None, hidden_state: HiddenState = None
    ) -> torch.Tensor:
        """Encode the concatenated obs groups (B, obs_dim) -> (B, 2 * d_model).

        With a shared encoder, PPO evaluates the actor and then the critic on the same observation tensors, both
        while collecting and in every minibatch. The second call reuses the first call's latent (and its
        autograd graph) instead of running the encoder twice. The cache holds one entry, is consumed by the
        next matching call, and only matches the same tensor objects, unmodified, with unchanged encoder
        parameters and the same grad mode.
        """
        groups = [obs[g] for g in self.obs_groups]
        if not self.shared_encoder:
            return self.encoder(torch.cat(groups, dim=-1))
        key = (
            torch.is_grad_enabled(),
            torch.is_inference_mode_enabled(),
            self.encoder.training,
            tuple(None if t.is_inference() else t._version for t in groups),
            tuple(p._version for p in self.encoder.parameters()),
        )
        cached = _LATENT_CACHE.pop(self.encoder, None)
        if cached is not None and cached[1] == key and all(a is b for a, b in zip(cached[0], groups, strict=True)):
            return cached[2]
        latent = self.encoder(torch.cat(groups, dim=-1))
        _LATENT_CACHE[self.encoder] = (groups, key, latent)
        return latent

    def update_normalization(self, obs: TensorDict) -> None:
        """Update empirical obs statistics; only the encoder's owner does it (a shared one updates once)."""
        if self.owns_encoder:
            self.encoder.update_normalization(torch.cat([obs[g] for g in self.obs_groups], dim=-1))

    def as_onnx(self, verbose: bool = False) -> nn.Module:
        """Deterministic export module: raw obs (B, obs_dim) -> mean action / value, normalisation baked."""
        return _ExportEncoderModel(self)

    def as_jit(self) -> nn.Module:
        """TorchScript-able export module (same computation as ``as_onnx``)."""
        return _ExportEncoderModel(self)

    def extra_repr(self) -> str:
        owns = self.__dict__.get("owns_encoder", True)  # may be unset while a copy is being built
        return "" if owns else "(encoder): shared with the actor, not registered here"


class MambaActor(_TokenEncoderModel):
    """HuMam actor: ``TokenMambaEncoder`` -> ReLU head (256) -> 12 action means, Gaussian noise.

    rsl-rl constructs it as ``MambaActor(obs, obs_groups, "actor", num_actions, **cfg)``.

    Args (cfg keys):
        hidden_dims: Head hidden sizes, default ``(256,)`` (single hidden layer).
        activation: Head activation, default "relu".
        distribution_cfg: rsl-rl distribution cfg; ``None`` -> Gaussian, std 0.223, fixed
            (``gaussian_distribution_cfg``).
        robot_obs_dim, d_model, d_state, d_conv, expand, mixer, norm, token_order, obs_normalization:
            encoder options (``TokenMambaEncoder``); ``None`` -> ``ENCODER_DEFAULTS``.
        shared_encoder: If True (default), offer the encoder to the critic built next (see module docstring).
        head_init: "lhw" (normc, default) or "torch"; ``output_init_scale`` scales the last layer (0.01).
    """

    _shared_role = "owner"

    def __init__(
        self,
        obs: TensorDict,
        obs_groups: dict[str, list[str]],
        obs_set: str,
        output_dim: int,
        hidden_dims: tuple[int, ...] | list[int] = (256,),
        activation: str = "relu",
        distribution_cfg: dict | None = None,
        robot_obs_dim: int | None = None,
        d_model: int | None = None,
        d_state: int | None = None,
        d_conv: int | None = None,
        expand: int | None = None,
        mixer: str | None = None,
        norm: str | None = None,
        token_order: str | None = None,
        obs_normalization: str | bool | None = None,
        shared_encoder: bool = True,
        head_init: str = "lhw",
        output_init_scale: float = 0.01,
    ) -> None:
        encoder_opts = dict(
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
        super().__init__(
            obs,
            obs_groups,
            obs_set,
            output_dim,
            hidden_dims,
            activation,
            distribution_cfg if distribution_cfg is not None else gaussian_distribution_cfg(),
            encoder_opts,
            shared_encoder,
            head_init,
            output_init_scale,
        )


class MambaCritic(_TokenEncoderModel):
    """HuMam critic: (shared or own) ``TokenMambaEncoder`` -> ReLU head (256) -> 1 value.

    rsl-rl constructs it as ``MambaCritic(obs, obs_groups, "critic", 1, **cfg)`` right after the actor.

    Args (cfg keys): as ``MambaActor`` without ``distribution_cfg`` (the critic is deterministic);
    ``output_init_scale`` defaults to 1.0. With ``shared_encoder=True`` (default) the encoder options may be
    omitted; any that are given must equal the actor's.
    """

    _shared_role = "borrower"

    def __init__(
        self,
        obs: TensorDict,
        obs_groups: dict[str, list[str]],
        obs_set: str,
        output_dim: int,
        hidden_dims: tuple[int, ...] | list[int] = (256,),
        activation: str = "relu",
        robot_obs_dim: int | None = None,
        d_model: int | None = None,
        d_state: int | None = None,
        d_conv: int | None = None,
        expand: int | None = None,
        mixer: str | None = None,
        norm: str | None = None,
        token_order: str | None = None,
        obs_normalization: str | bool | None = None,
        shared_encoder: bool = True,
        head_init: str = "lhw",
        output_init_scale: float = 1.0,
    ) -> None:
        encoder_opts = dict(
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
        super().__init__(
            obs,
            obs_groups,
            obs_set,
            output_dim,
            hidden_dims,
            activation,
            None,
            encoder_opts,
            shared_encoder,
            head_init,
            output_init_scale,
        )


class _ExportEncoderModel(nn.Module):
    """Self-contained deterministic copy of a Mamba model for ONNX / TorchScript export.

    Forward: raw obs (B, obs_dim) -> actions (B, A) (actor mean) or values (B, 1) (critic).
    """

    is_recurrent: bool = False
    __jit_unused_properties__ = ["input_names", "output_names"]

    def __init__(self, model: _TokenEncoderModel) -> None:
        super().__init__()
        self.encoder = copy.deepcopy(model.encoder)
        self.mlp = copy.deepcopy(model.mlp)
        if model.distribution is not None:
            self.deterministic_output = model.distribution.as_deterministic_output_module()
        else:
            self.deterministic_output = nn.Identity()
        self.input_size = model.obs_dim
        self.output_name = "actions" if model.distribution is not None else "values"

    def forward(self, obs: torch.Tensor) -> torch.Tensor:
        return self.deterministic_output(self.mlp(self.encoder(obs)))

    @torch.jit.export
    def reset(self) -> None:
        """No recurrent state (the two tokens are built from the current observation only)."""

    @torch.jit.unused
    def get_dummy_inputs(self) -> tuple[torch.Tensor]:
        return (torch.zeros(1, self.input_size),)

    @property
    def input_names(self) -> list[str]:
        return ["obs"]

    @property
    def output_names(self) -> list[str]:
        return [self.output_name]


# --------------------------------------------------------------------------------------------------
# Feed-forward baseline (reference Gaussian_FF_Actor / FF_V: 2 x 256 ReLU)
# --------------------------------------------------------------------------------------------------


class _NormalizedMLPModel(_DeepcopySafe, MLPModel):
    """MLPModel with the selectable HuMam obs normalisation ("fixed" | "empirical" | "none") and head init."""

    def __init__(
        self,
        obs: TensorDict,
        obs_groups: dict[str, list[str]],
        obs_set: str,
        output_dim: int,
        hidden_dims: tuple[int, ...] | list[int],
        activation: str,
        obs_normalization: str | bool,
        distribution_cfg: dict | None,
        head_init: str,
        output_init_scale: float,
    ) -> None:
        mode = resolve_obs_normalization(obs_normalization)
        super().__init__(obs, obs_groups, obs_set, output_dim, hidden_dims, activation, False, distribution_cfg)
        init_head(self.mlp, head_init, output_init_scale)
        self.obs_normalization_mode = mode
        # MLPModel's flag means "has running statistics"; its JIT/ONNX wrappers deep-copy obs_normalizer, so
        # the fixed constants are baked into exports.
        self.obs_normalization = mode == "empirical"
        self.obs_normalizer = make_obs_normalizer(mode, self.obs_dim)

    def update_normalization(self, obs: TensorDict) -> None:
        """Update empirical statistics (no-op for "fixed"/"none")."""
        self.obs_normalizer.update(torch.cat([obs[g] for g in self.obs_groups], dim=-1))  # type: ignore[operator]


class MLPActor(_NormalizedMLPModel):
    """Baseline actor: normalised obs -> 2 x 256 ReLU -> 12 action means, Gaussian std 0.223 fixed.

    Cfg keys: ``hidden_dims`` (256, 256), ``activation`` "relu", ``obs_normalization`` "fixed",
    ``distribution_cfg`` (None -> ``gaussian_distribution_cfg()``), ``head_init`` "lhw",
    ``output_init_scale`` 0.01.
    """

    def __init__(
        self,
        obs: TensorDict,
        obs_groups: dict[str, list[str]],
        obs_set: str,
        output_dim: int,
        hidden_dims: tuple[int, ...] | list[int] = (256, 256),
        activation: str = "relu",
        obs_normalization: str | bool = "fixed",
        distribution_cfg: dict | None = None,
        head_init: str = "lhw",
        output_init_scale: float = 0.01,
    ) -> None:
        super().__init__(
            obs,
            obs_groups,
            obs_set,
            output_dim,
            hidden_dims,
            activation,
            obs_normalization,
            distribution_cfg if distribution_cfg is not None else gaussian_distribution_cfg(),
            head_init,
            output_init_scale,
        )


class MLPCritic(_NormalizedMLPModel):
    """Baseline critic: normalised obs -> 2 x 256 ReLU -> 1 value (cfg keys as ``MLPActor``, no noise)."""

    def __init__(
        self,
        obs: TensorDict,
        obs_groups: dict[str, list[str]],
        obs_set: str,
        output_dim: int,
        hidden_dims: tuple[int, ...] | list[int] = (256, 256),
        activation: str = "relu",
        obs_normalization: str | bool = "fixed",
        head_init: str = "lhw",
        output_init_scale: float = 1.0,
    ) -> None:
        super().__init__(
            obs,
            obs_groups,
            obs_set,
            output_dim,
            hidden_dims,
            activation,
            obs_normalization,
            None,
            head_init,
            output_init_scale,
        )
