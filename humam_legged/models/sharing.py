"""How a Mamba critic shares the actor's encoder without registering it twice.

rsl-rl's ``PPO.__init__`` builds ONE optimizer over ``chain(actor.parameters(), critic.parameters())``; a
module registered in both models would be stepped twice per update (and clipped in both groups). So the
encoder is *registered only in the actor*: the ``MambaActor`` owns it (``actor.encoder``, in
``actor_state_dict`` and ONNX), and the ``MambaCritic`` keeps a plain, unregistered Python reference
(``object.__setattr__``), so it is not in ``critic.parameters()``/``critic.state_dict()`` yet the value loss
back-propagates into it.

The critic finds the actor's encoder through a one-slot hand-off: the actor offers its encoder together with a
weak reference to the ``obs`` TensorDict it was built from, and the critic claims it only if it receives the
very same ``obs`` object. That is exactly what ``PPO.construct_algorithm`` does (actor first, then critic,
same ``obs``), so plain ``"PPO"`` works with no subclass and the cfg stays plain (``resolve_class``
deep-copies it, so passing a module through the cfg would not share it). A critic built any other way raises
instead of silently creating a second encoder. Consequences:

* ``save``/``load``: the encoder (and its normalizer) travels in ``actor_state_dict``; loading the actor
  restores what the critic uses. Loading only the critic (``load_cfg={"critic": True}``) restores just its
  head.
* devices: ``actor.to(device)`` moves the encoder; ``critic.to`` moves the head only (PPO moves both).
* ``copy.deepcopy((actor, critic))`` keeps the sharing (deepcopy memo); deep-copying the critic alone gives it
  a private copy of the encoder.
* gradient clipping: the encoder's gradient (surrogate + value) is clipped with the actor's parameters.

PPO then evaluates the actor and the critic on the same observation tensors; ``SharedLatent`` lets the second
call reuse the first call's encoder output.
"""

from __future__ import annotations

import weakref

import torch
import torch.nn as nn
from tensordict import TensorDict


class _Offer:
    """The latest actor's encoder, tagged with the obs object it was built from (weak references only)."""

    obs_ref: weakref.ref | None = None
    encoder_ref: weakref.ref | None = None


def offer_encoder(obs: TensorDict, encoder: nn.Module) -> None:
    """Offer ``encoder`` to the next critic built from this very ``obs``."""
    _Offer.obs_ref = weakref.ref(obs)
    _Offer.encoder_ref = weakref.ref(encoder)


def claim_encoder(obs: TensorDict) -> nn.Module:
    """Take the encoder an actor offered with this very ``obs`` (the offer is used up).

    Raises:
        RuntimeError: No actor offered an encoder with this ``obs`` (or it is gone).
    """
    obs_ref, enc_ref = _Offer.obs_ref, _Offer.encoder_ref
    encoder = enc_ref() if enc_ref is not None else None
    if obs_ref is None or obs_ref() is not obs or encoder is None:
        raise RuntimeError(
            "MambaCritic(shared_encoder=True) must be built right after a MambaActor(shared_encoder=True) "
            "from the same obs TensorDict (rsl-rl's PPO.construct_algorithm does this). Build the actor "
            "first, or use shared_encoder=False for separate encoders."
        )
    clear_offer()
    return encoder


def clear_offer() -> None:
    """Withdraw any offer, so that a later shared critic cannot pick up an older actor's encoder."""
    _Offer.obs_ref = None
    _Offer.encoder_ref = None


# One latent per shared encoder, kept outside the module so copies and state dicts never see it.
_LATENT_CACHE: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()


def shared_latent(encoder: nn.Module, groups: list[torch.Tensor]) -> torch.Tensor:
    """``encoder(concat(groups))`` (B, obs_dim) -> (B, latent), computed once for the actor and critic calls.

    The second of two calls on the same obs reuses the first call's latent (and its autograd graph). The cache
    holds one entry per encoder, is consumed by the next matching call, and only matches the same tensor
    objects, unmodified, in the same grad mode, with unchanged parameter versions. A fused Adam step (what
    ``HumamPPO`` uses) changes the parameters without bumping their versions, so an update that steps the encoder
    between two calls on the same obs must drop the entry itself (``forget_latents``).
    """
    key = (
        torch.is_grad_enabled(),
        torch.is_inference_mode_enabled(),
        encoder.training,
        tuple(None if t.is_inference() else t._version for t in groups),
        tuple(p._version for p in encoder.parameters()),
    )
    cached = _LATENT_CACHE.pop(encoder, None)
    if cached is not None and cached[1] == key and all(a is b for a, b in zip(cached[0], groups, strict=True)):
        return cached[2]
    latent = encoder(torch.cat(groups, dim=-1))
    _LATENT_CACHE[encoder] = (groups, key, latent)
    return latent


def forget_latents() -> None:
    """Drop every cached latent: the next call runs its encoder. For an update that steps an encoder between
    the critic's and the actor's call on the same obs (a fused Adam step does not bump the parameters' versions,
    so the cache key alone would not see it)."""
    _LATENT_CACHE.clear()
