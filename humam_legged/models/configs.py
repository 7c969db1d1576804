"""rsl-rl ``actor``/``critic`` cfg dicts for the HuMam (Mamba) policy and the feed-forward baseline."""

from __future__ import annotations

from typing import Any

from .heads import gaussian_distribution_cfg
from .options import LSTMPolicyOptions, MambaMemoryOptions, MambaPolicyOptions, MLPPolicyOptions, model_options


def model_cfgs(
    policy: str, options: MLPPolicyOptions | None = None, robot: str = "", **overrides: Any
) -> tuple[dict, dict]:
    """Return ``(actor_cfg, critic_cfg)`` for ``train_cfg["actor"]`` / ``train_cfg["critic"]`` of rsl-rl.

    Args:
        policy: "mamba" (HuMam: shared ``TokenMambaEncoder`` + single 256 ReLU heads), "mlp" (reference
            2 x 256 ReLU actor and critic), or a memory actor ("mamba_memory", "lstm", "gru": a 256 ReLU head on
            the memory's latent) beside the MLP critic. All use the same obs normalization and action noise.
        options: The policy's typed options (default ``model_options(policy)``); see ``MLPPolicyOptions`` and
            ``MambaPolicyOptions`` for every option, its default and its choices.
        robot: The robot (``env.sim.robot``) whose observation layout sizes the models ("": the default robot);
            written into both cfgs when given.
        **overrides: Options to change (on top of ``options``), by name.

    Raises:
        ValueError: unknown ``policy`` or an option value outside its choices.
        TypeError: an option that ``policy`` does not have.
    """
    base = options.to_dict() if options is not None else {}
    o = model_options(policy, **{**base, **overrides})
    dist = gaussian_distribution_cfg(o.init_std, o.learn_std, tuple(o.std_range))
    common = dict(activation=o.activation, obs_normalization=o.obs_normalization, head_init=o.head_init)
    if robot:
        common["robot"] = robot
    mlp_critic = dict(class_name="humam_legged.models:MLPCritic", hidden_dims=list(o.critic_hidden_dims), **common)
    if isinstance(o, MambaMemoryOptions):  # a memory actor beside the feed-forward critic
        memory = dict(d_model=o.d_model, d_state=o.d_state, d_conv=o.d_conv, expand=o.expand)
        actor = dict(class_name="humam_legged.models:MambaMemoryActor", hidden_dims=list(o.actor_hidden_dims))
        return {**actor, **common, **memory, "distribution_cfg": dist}, mlp_critic
    if isinstance(o, LSTMPolicyOptions):
        rnn = dict(rnn_type=o.policy, rnn_hidden_dim=o.rnn_hidden_dim, rnn_num_layers=o.rnn_num_layers)
        actor = dict(class_name="humam_legged.models:RNNActor", hidden_dims=list(o.actor_hidden_dims))
        return {**actor, **common, **rnn, "distribution_cfg": dist}, mlp_critic
    if not isinstance(o, MambaPolicyOptions):
        actor = dict(class_name="humam_legged.models:MLPActor", hidden_dims=list(o.actor_hidden_dims))
        return {**actor, **common, "distribution_cfg": dist}, mlp_critic

    # obs_normalization is among the common options already
    encoder = {k: v for k, v in o.encoder().to_dict().items() if k != "obs_normalization"}
    # The shared critic repeats the encoder options: they are checked against the actor's encoder, which makes
    # a logged cfg self-describing without allowing the two to disagree.
    shared = dict(shared_encoder=bool(o.shared_encoder))
    actor = dict(class_name="humam_legged.models:MambaActor", hidden_dims=list(o.actor_hidden_dims))
    mamba_critic = dict(class_name="humam_legged.models:MambaCritic", hidden_dims=list(o.critic_hidden_dims))
    trains = {} if o.critic_trains_encoder else {"trains_encoder": False}  # configs of earlier runs keep their keys
    critic = mlp_critic if o.critic_model == "mlp" else {**mamba_critic, **common, **encoder, **shared, **trains}
    return {**actor, **common, **encoder, **shared, "distribution_cfg": dist}, critic
