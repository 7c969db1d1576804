# HuMam as the paper specifies it, with the paper's silences filled from its first author's own PPO
# (allenwang-git/mamba_quad, the LocoTransformer/LocoMamba code whose `ppo` block is the paper's Table 2) where
# `paper` fills them from LearningHumanoidWalking. Everything else is paper.yaml; the audit, item by item with the
# author's file and line: docs/results/study_paper_author_20M_mixed/README.md.
base: paper
algorithm:
  optimizers: per_network   # torchrl/algo/on_policy/a2c.py: one Adam (eps 1e-5) over pf, one over vf; the shared
                            # encoder sits in both. ppo.py: per minibatch the critic steps first, then the actor
  schedule: linear          # ppo.py update_per_epoch: update_linear_schedule, lr0 (1 - iteration / iterations)
  normalize_advantage_per_mini_batch: true  # ppo.py update: advs normalized in each minibatch
model:
  mamba:
    learn_std: true         # continuous_policy.py: a learned, state-independent log-std ...
    init_std: 0.125         # ... starting at log_init 0.125 ...
    std_range: [0.006737947, 7.389056099]  # ... clamped to [-5, 2] in log space: (exp(-5), exp(2))
    obs_normalization: running  # env/base_wrapper.py NormObs: running mean and variance, clipped at 10
  mlp:
    learn_std: true
    init_std: 0.125
    std_range: [0.006737947, 7.389056099]
    obs_normalization: running
