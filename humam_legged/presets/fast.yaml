# The quickest learner we measured on 2 CPU cores (evidence in docs/results/README.md): 256 envs x 24 steps per
# iteration, 8 minibatches of 768 x 3 epochs, a fixed lr of 3e-4, torch.compile (learning share 0.33).
# With the adaptive KL schedule (desired_kl 0.01) the fixed 0.223 std over 12 joints kept the lr at a median
# 7.6e-5, and the return stalled at ~140. Known issue: our 3e-4 run collapsed after ~70 minutes (7M samples);
# we continued from the iteration-1100 checkpoint at 1e-4 (--set algorithm.learning_rate=1e-4).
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
