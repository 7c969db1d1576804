"""The action path of one control step, shared by the batched env (``envs.batched.step_env``) and the torch-free
deployment loop (``humam_legged.policy.deploy``), so that both hand the servos the same targets at the same
substeps: the reference's two-tap smoothing, the history of issued targets, and where a latency switches them.
Numpy only."""

from __future__ import annotations

import numpy as np


def smooth_action(action: np.ndarray, previous: np.ndarray, enabled: bool) -> np.ndarray:
    """The action the servos get (rad offsets, any shape): ``0.5 a_t + 0.5 a_{t-1}`` if ``enabled``, else ``a_t``."""
    return 0.5 * action + 0.5 * previous if enabled else action


def push_target(history: np.ndarray, target: np.ndarray) -> None:
    """Shift the issued PD targets ``history`` (H, ...) one control step back, in place, and put ``target`` first
    (newest first: ``history[k]`` was issued ``k`` control steps ago)."""
    history[1:] = history[:-1]
    history[0] = target


def latency_split(latency: np.ndarray | int, substeps: int) -> tuple[np.ndarray | int, np.ndarray | int]:
    """Where a latency of ``latency`` physics steps (an int or (n,) ints) falls in a control step of ``substeps``.

    Returns:
        ``(switch, due)``: from substep ``switch`` on, the servos hold the target issued ``due`` control steps ago,
        before it the one issued a control step earlier (``history[due + 1]``); ``switch == 0``: no switch.
    """
    return latency % substeps, latency // substeps
