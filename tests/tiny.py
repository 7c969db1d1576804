"""Overrides that make a real training run take seconds: 8 envs x 8 steps, 2 minibatches, 1 epoch; and the one
way the tests train such a run (``train_tiny``; ``conftest.tiny_run`` shares one per session)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

TINY = {
    "runner.num_envs": 8,
    "runner.num_steps_per_env": 8,
    "runner.save_interval": 1,
    "algorithm.num_mini_batches": 2,
    "algorithm.num_learning_epochs": 1,
    "runner.torch_compile_mode": "none",  # compiling costs more than these tiny runs
}


def train_tiny(run_dir: Path, policy: str = "mlp", iterations: int = 1, overrides: dict[str, Any] | None = None):
    """Train ``policy`` on ``jvrc_forward`` under the fast preset with ``TINY`` for ``iterations`` PPO iterations
    into ``run_dir`` (``overrides`` on top); returns the runner."""
    from humam_legged.rl.training import train

    settings = {**TINY, "runner.max_iterations": iterations, **(overrides or {})}
    return train("jvrc_forward", policy, "fast", overrides=settings, run_dir=run_dir)
