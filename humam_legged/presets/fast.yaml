# Shortest wall-clock to a walking policy on 2 CPU cores (see docs/results/README.md for the evidence).
# More envs per iteration, few large minibatches, adaptive learning rate.
runner:
  num_envs: 256
  num_steps_per_env: 24
  max_iterations: 3000
  save_interval: 50
  torch_compile_mode: default
algorithm:
  learning_rate: 1.0e-3
  schedule: adaptive
  desired_kl: 0.01
  num_learning_epochs: 3
  num_mini_batches: 4
  clip_param: 0.2
  gamma: 0.99
  lam: 0.95
  entropy_coef: 0.0
  value_loss_coef: 1.0
  max_grad_norm: 1.0
  symmetry: "off"
