"""Reinforcement learning: the run config and presets, rsl-rl's runner and PPO as this project extends them.

Modules: ``config`` (dataclasses, YAML presets, rsl-rl's ``train_cfg``), ``runner`` (``HumamRunner``), ``ppo``
(``HumamPPO``), ``training`` (the entry points of ``scripts/train.py``), ``progress`` (``progress.csv``),
``checkpoints`` (safe checkpoint reading), ``symmetry`` (the left-right mirror).
"""
