# Shortest wall-clock to a walking policy on 2 CPU cores (see docs/results/README.md for the evidence):
# 256 envs x 24 steps per iteration, 8 minibatches of 768 x 3 epochs, a fixed lr of 3e-4 (the adaptive
# KL schedule collapsed to its 1e-5 floor with the fixed 0.223 std over 12 joints), torch.compile.
runner:
  num_envs: 256
  num_steps_per_env: 24
  max_iterations: 3000
  save_interval: 50
  torch_compile_mode: default
algorithm:
  learning_rate: 3.0e-4
  schedule: fixed
  desired_kl: 0.01
  num_learning_epochs: 3
  num_mini_batches: 8
  clip_param: 0.2
  gamma: 0.99
  lam: 0.95
  entropy_coef: 0.0
  value_loss_coef: 1.0
  max_grad_norm: 1.0
  symmetry: "off"
