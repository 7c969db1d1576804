task: jvrc_mixed
policy: mamba
preset: paper_author
seed: 0
device: cpu
model:
  obs_normalization: running
  init_std: 0.125
  learn_std: true
  std_range:
  - 0.006737947
  - 7.389056099
  head_init: lhw
  activation: relu
  actor_hidden_dims:
  - 256
  critic_hidden_dims:
  - 256
  d_model: 128
  d_state: 16
  d_conv: 4
  expand: 2
  mixer: mamba
  norm: prenorm_residual
  token_order: robot_first
  robot_obs_dim: 29
  projection: concat
  shared_encoder: true
  critic_model: mamba
  critic_trains_encoder: true
algorithm:
  learning_rate: 0.0001
  schedule: linear
  schedule_iterations: 0
  optimizers: per_network
  desired_kl: 0.01
  num_learning_epochs: 3
  num_mini_batches: 75
  clip_param: 0.2
  gamma: 0.99
  lam: 0.95
  value_loss_coef: 1.0
  entropy_coef: 0.005
  max_grad_norm: 0.5
  adam_eps: 1.0e-05
  use_clipped_value_loss: false
  normalize_advantage_per_mini_batch: true
  normalize_value: false
  symmetry: 'off'
  mirror_loss_coeff: 0.4
runner:
  num_envs: 12
  num_ranks: 1
  num_steps_per_env: 400
  max_iterations: 4167
  save_interval: 100
  save_every_minutes: 5.0
  keep_checkpoints: 1
  checkpoint_memory_state: false
  init_at_random_ep_len: false
  logger: csv
  check_for_nan: true
  torch_compile_mode: none
  torch_threads: 1
  init_checkpoint: ''
env:
  task: jvrc_mixed
  modes:
    forward: 0.3
    lateral: 0.3
    backward: 0.2
    curved: 0.15
    standing: 0.05
  episode_length: 400
  action_smoothing: true
  critic_privileged: false
  plans_file: ''
  sim:
    physics_dt: 0.001
    control_dt: 0.025
    nthread: 1
    solver_iterations: 5
    ls_iterations: 10
    robot: jvrc1
    model_file: ''
    keep_actuators: false
    action_latency: 0
  gait:
    swing_duration: 0.75
    stance_duration: 0.35
    clock_inset: 0.1
  footsteps:
    step_length: null
    spread: null
    backward_step_length: null
    lateral_step: null
    num_steps: 20
    target_radius: 0.2
    hold_steps: 30
  rewards:
    foot_force: 0.15
    foot_velocity: 0.15
    step: 0.45
    orientation: 0.05
    height: 0.05
    upper_body: 0.05
    target_height: null
    height_deadzone: 0.01
    foot_speed_saturation: 0.2
  domain_rand:
    enabled: true
    friction:
    - 0.6
    - 1.2
    mass_scale:
    - 0.95
    - 1.05
    kp_scale:
    - 0.9
    - 1.1
    kd_scale:
    - 0.9
    - 1.1
    joint_damping:
    - 0.1
    - 1.0
    obs_noise_scale: 1.0
    init_joint_noise: 0.03
    init_joint_noise_dist: gaussian
    push_force: 0.0
    push_interval: 4.0
    push_duration: 0.2
    target_jitter_xy: 0.02
    target_jitter_yaw: 0.05
    action_latency:
    - 0
    - 0
    push_curriculum:
      enabled: false
      start: 40.0
      step: 10.0
      pushes: 100
      raise_above: 0.9
      lower_below: 0.7
      survive_s: 1.0
