"""Reinforcement learning: the run config and presets, rsl-rl's runner and PPO as this project extends them.

Modules: ``config`` (dataclasses, YAML presets, rsl-rl's ``train_cfg``), ``runner`` (``HumamRunner``), ``ppo``
(``HumamPPO``), ``training`` (the training entry points), ``launch`` (the ``scripts/train.py`` command and its
ranks), ``progress`` (``progress.csv``), ``checkpoints`` (safe checkpoint reading), ``symmetry`` (the left-right
mirror).
"""
