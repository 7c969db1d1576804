# HuMam as the paper specifies it (Table 1, Table 2, Sec. III-C and the implementation details), and where the
# paper is silent, what LearningHumanoidWalking (its baseline's code) did. Item by item, with where each is set:
# docs/results/study_paper_20M_mixed/README.md (the audit). Nothing privileged reaches any network: the critic reads the
# policy's observation through the shared encoder (env.critic_privileged stays false).
runner:
  num_envs: 12            # 12 rollout workers x 400 transitions = 4,800 samples per iteration (LHW num_procs 12)
  num_steps_per_env: 400  # rollouts of length T = 400, the episode horizon; episodes continue across iterations
  init_at_random_ep_len: false  # LHW starts every episode at step 0
  max_iterations: 4167    # 20 M samples; a study sets its own budget
  save_interval: 100
algorithm:
  learning_rate: 1.0e-4   # policy and value alike (Table 2); Adam, no schedule
  schedule: fixed
  num_learning_epochs: 3
  num_mini_batches: 75    # minibatch 64
  clip_param: 0.2
  gamma: 0.99
  lam: 0.95
  entropy_coef: 0.005     # Table 2; the std is fixed (LHW), so this term has no gradient
  value_loss_coef: 1.0    # LHW's MSE(V, R) with coefficient 1
  max_grad_norm: 0.5      # LHW's default, per network
  adam_eps: 1.0e-5        # LHW
  symmetry: "off"         # the paper's loss has no mirror term
env:
  domain_rand:
    push_force: 0.0       # the paper randomizes dynamics, sensors, init state and targets: no pushes
    init_joint_noise_dist: gaussian  # "small Gaussian noise is added to the joint positions"
    init_joint_noise: 0.03  # rad std: the spread of the default +-0.05 rad uniform draw (0.05 / sqrt 3)
model:
  mamba:
    projection: concat    # z_robot, z_ext = f_proj(s_t), s_t the concatenated 39-d state (Sec. III-C)
    shared_encoder: true  # one encoder, "the shared representation for the policy and value networks"
    critic_model: mamba
    learn_std: false      # std 0.223 fixed (LHW; the paper does not say)
  mlp:
    learn_std: false
