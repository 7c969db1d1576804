# The quickest learner we measured on 2 CPU cores (evidence in docs/results/README.md): 256 envs x 24 steps per
# iteration, 12 minibatches of 512 x 2 epochs, a fixed lr of 3e-4, torch.compile; a learned action std
# (log space, from 0.223) and, for Mamba, separate actor and critic encoders. Fastest as two processes:
#   torchrun --nproc_per_node=2 scripts/train.py --task jvrc_forward --num-envs 128
# Measured: with the paper's shared encoder, lr 3e-4 collapsed after 4-7 M samples (value-loss spike, positive
# surrogate, return to ~5), with a fixed or a learned std; separate encoders gave a return of 184 against ~130
# after 3 M samples and ran 9 M without a collapse (learning share 0.47 instead of 0.33). With the adaptive KL
# schedule (desired_kl 0.01) the fixed 0.223 std kept the lr at a median 7.6e-5 and the return stalled at ~140.
# Mirror augmentation (algorithm.symmetry=augment) was more sample-efficient but no faster per wall-clock minute.
# The critic is privileged (48 inputs: + pelvis velocity, height, foot forces, friction, push) and, for Mamba, a
# 2 x 256 MLP: side by side on one core each it learned as fast per minute as a privileged Mamba critic (180 vs
# 162 at 14.5 min) at 1.28x the samples/s (learning 0.97 s instead of 1.75 s per iteration); both beat the
# unprivileged Mamba critic early (0.5 M samples: 100-145 vs 90). Training-only: the exported actor is unchanged.
# 2 epochs x 12 minibatches of 512 keep the 24 Adam steps per iteration of 3 x 8 x 768 at 2/3 of the learning
# time (0.67 s instead of 0.96 s on one core) and learned as fast per sample and per minute (182 vs 181 at
# 14.5 min; 2 x 8 x 768: 167).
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
