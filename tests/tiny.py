"""Overrides that make a real training run take seconds: 8 envs x 8 steps, 2 minibatches, 1 epoch."""

TINY = {
    "runner.num_envs": 8,
    "runner.num_steps_per_env": 8,
    "runner.save_interval": 1,
    "algorithm.num_mini_batches": 2,
    "algorithm.num_learning_epochs": 1,
    "runner.torch_compile_mode": "none",  # compiling costs more than these tiny runs
}
