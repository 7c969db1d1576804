"""Gait clock of the stepping task.

The cycle is right swing, double support, left swing, double support (reference: 0.75 s, 0.35 s, 2.2 s in
all, 88 control steps at 40 Hz). Each foot has a *force clock* in [-1, 1]: -1 while it should swing (no load),
+1 while it should carry the body. Knots sit ``inset`` of a window inside each window; between knots of
different sign the clock follows a cubic with zero end slopes (what monotone PCHIP gives between flat knots).
The velocity clock is the negative of the force clock.
"""

from __future__ import annotations

import numpy as np

from envs.config import GaitConfig


def cycle_length(gait: GaitConfig, control_dt: float) -> int:
    """Control steps per gait cycle (two swings and two double supports)."""
    return int(np.floor(2.0 * (gait.swing_duration + gait.stance_duration) / control_dt + 1e-9))


def swing_steps(gait: GaitConfig, control_dt: float) -> int:
    """Control steps of one single-support (swing) window."""
    return int(np.floor(gait.swing_duration / control_dt + 1e-9))


def _smooth_periodic(knots: list[tuple[float, float]], period: int) -> np.ndarray:
    """Sample a periodic piecewise curve at integer phases 0..period-1.

    ``knots`` are (phase, value) pairs sorted by phase inside one period; consecutive knots of equal value
    give a flat segment, different values a smoothstep.
    """
    ext = [(p - period, v) for p, v in knots] + knots + [(p + period, v) for p, v in knots]
    phases = np.array([p for p, _ in ext])
    values = np.array([v for _, v in ext])
    out = np.empty(period)
    for phi in range(period):
        i = np.searchsorted(phases, phi, side="right") - 1
        p0, p1, v0, v1 = phases[i], phases[i + 1], values[i], values[i + 1]
        s = (phi - p0) / (p1 - p0)
        out[phi] = v0 + (v1 - v0) * (3.0 * s * s - 2.0 * s * s * s)
    return out


def force_clocks(gait: GaitConfig, control_dt: float) -> np.ndarray:
    """Force clocks of both feet at every integer phase.

    Returns:
        (L, 2) array, column 0 the right foot and column 1 the left, values in [-1, 1].
    """
    length = cycle_length(gait, control_dt)
    swing = swing_steps(gait, control_dt)
    half = length // 2
    ds = half - swing
    a, b = gait.clock_inset * swing, gait.clock_inset * ds
    # windows: right swing [0, swing], DS [swing, half], left swing [half, half+swing], DS [half+swing, L]
    right = [
        (a, -1.0), (swing - a, -1.0),
        (swing + b, 1.0), (half - b, 1.0),
        (half + a, 1.0), (half + swing - a, 1.0),
        (half + swing + b, 1.0), (length - b, 1.0),
    ]  # fmt: skip
    left = [
        (a, 1.0), (swing - a, 1.0),
        (swing + b, 1.0), (half - b, 1.0),
        (half + a, -1.0), (half + swing - a, -1.0),
        (half + swing + b, 1.0), (length - b, 1.0),
    ]  # fmt: skip
    return np.stack([_smooth_periodic(right, length), _smooth_periodic(left, length)], axis=1)
