# HuMam as the paper specifies it (Table 1, Table 2, Sec. III-C and the implementation details), and where the
# paper is silent, what LearningHumanoidWalking (its baseline's code) did. Item by item, with where each is set:
# docs/results/study_paper_20M_mixed/README.md (the audit). Nothing privileged reaches any network: the critic reads the
# policy's observation through the shared encoder (env.critic_privileged stays false).
#
# Only what differs from the defaults (humam_legged/rl/config.py, humam_legged/models/options.py) is written here.
# The defaults already are the paper's for:
#   algorithm.learning_rate, algorithm.schedule: 1e-4 for policy and value alike (Table 2); Adam, no schedule
#   algorithm.num_learning_epochs, algorithm.num_mini_batches: 3 epochs of 75 minibatches of 64
#   algorithm.clip_param, algorithm.gamma, algorithm.lam: Table 2
#   algorithm.entropy_coef: Table 2; the std is fixed (LHW), so this term has no gradient
#   algorithm.value_loss_coef: LHW's MSE(V, R) with coefficient 1
#   algorithm.max_grad_norm: LHW's default, per network
#   algorithm.symmetry: off, the paper's loss has no mirror term
#   model.mamba.shared_encoder: one encoder, "the shared representation for the policy and value networks"
#   model.mamba.critic_model: mamba
#   model.mamba.learn_std, model.mlp.learn_std: the std fixed at 0.223 (LHW; the paper does not say)
runner:
  num_envs: 12            # 12 rollout workers x 400 transitions = 4,800 samples per iteration (LHW num_procs 12)
  num_steps_per_env: 400  # rollouts of length T = 400, the episode horizon; episodes continue across iterations
  init_at_random_ep_len: false  # LHW starts every episode at step 0
  max_iterations: 4167    # 20 M samples; a study sets its own budget
  save_interval: 100
algorithm:
  adam_eps: 1.0e-5        # LHW
env:
  domain_rand:
    push_force: 0.0       # the paper randomizes dynamics, sensors, init state and targets: no pushes
    init_joint_noise_dist: gaussian  # "small Gaussian noise is added to the joint positions"
    init_joint_noise: 0.03  # rad std: the spread of the default +-0.05 rad uniform draw (0.05 / sqrt 3)
model:
  mamba:
    projection: concat    # z_robot, z_ext = f_proj(s_t), s_t the concatenated 39-d state (Sec. III-C)
