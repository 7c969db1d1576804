# The paper's Table 2 mapped onto rsl-rl: 4,800 samples per iteration (96 envs x 50 steps), minibatch 64
# (75 minibatches), 3 epochs, gamma 0.99, lambda 0.95, clip 0.2, entropy 0.005, Adam with a fixed lr of 1e-4
# for policy and value, ReLU networks, 400-step episodes, advantage normalization and gradient clipping.
runner:
  num_envs: 96
  num_steps_per_env: 50
  max_iterations: 4000
  save_interval: 100
algorithm:
  learning_rate: 1.0e-4
  schedule: fixed
  num_learning_epochs: 3
  num_mini_batches: 75
  clip_param: 0.2
  gamma: 0.99
  lam: 0.95
  entropy_coef: 0.005
  value_loss_coef: 1.0
  max_grad_norm: 0.5
  symmetry: "off"
