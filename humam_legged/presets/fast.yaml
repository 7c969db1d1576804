# The quickest learner measured on 2 CPU cores: figures and commands in docs/results/README.md, reasons in docs/design.md.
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
  num_learning_epochs: 2
  num_mini_batches: 12
  clip_param: 0.2
  gamma: 0.99
  lam: 0.95
  entropy_coef: 0.0
  value_loss_coef: 1.0
  max_grad_norm: 1.0
  symmetry: "off"
env:
  critic_privileged: true
model:
  mamba:
    learn_std: true
    shared_encoder: false
    critic_model: mlp
    critic_hidden_dims: [256, 256]
  mlp:
    learn_std: true
  mamba_memory:
    learn_std: true
  lstm:
    learn_std: true
  gru:
    learn_std: true
