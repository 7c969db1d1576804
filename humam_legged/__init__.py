"""humam-legged: an rsl-rl extension for HuMam-style humanoid locomotion on JVRC-1."""

__version__ = "0.1.0"
