# The fast recipe (PPO, rollouts, randomization) with the paper's networks (issue #27's one-factor regime pair):
# one Mamba encoder shared by actor and critic over the concatenated state, the critic on the policy's observation
# through it, a one-hidden-layer critic head, the action std fixed at 0.223 for both policies. Set against
# `fast` and `paper`, it tells whether the networks or the training settings (PPO, rollouts, randomization) decide
# where the two regimes disagree.
# Only what changes is here; the rest is fast.yaml. The values are paper.yaml's (and the defaults it keeps).
base: fast
env:
  critic_privileged: false  # the critic reads the `policy` group: nothing privileged reaches any network
model:
  mamba:
    projection: concat      # z_robot, z_ext = f_proj(s_t) over the whole 39-d state (fast: split per token)
    shared_encoder: true    # "the shared representation for the policy and value networks"
    critic_model: mamba     # the value head on the shared encoder (fast: a separate MLP critic)
    critic_hidden_dims: [256]
    learn_std: false
  mlp:
    learn_std: false
