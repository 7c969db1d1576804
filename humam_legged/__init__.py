"""humam-legged: an rsl-rl extension for HuMam-style humanoid footstep locomotion (JVRC-1, Unitree H1, any biped
with a spec)."""

__version__ = "0.1.0"
