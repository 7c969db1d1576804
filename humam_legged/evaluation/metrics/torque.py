"""Joint torque profiles: mean absolute torque, its spread and its peak, per joint."""

from __future__ import annotations

import numpy as np


def torque_statistics(torque: np.ndarray, joints: tuple[str, ...]) -> dict[str, dict[str, float]]:
    """Per-joint statistics of absolute torque over every sample.

    Args:
        torque: (..., J) actuator torques (N·m) in the order of ``joints``, e.g. (physics steps, envs, J).
        joints: The J joint names (the robot's ``leg_joints``).

    Returns:
        ``{joint: {"mean": mean |τ|, "std": std of |τ|, "peak": max |τ|}}`` for each joint and ``"total"``,
        whose mean and std are the averages over joints and whose peak is the largest joint peak (the layout
        of the paper's Table 5). All in N·m.
    """
    torque = np.asarray(torque, dtype=np.float64)
    if torque.ndim < 1 or torque.shape[-1] != len(joints):
        raise ValueError(f"torque must end in {len(joints)} joints, got shape {torque.shape}")
    flat = np.abs(torque.reshape(-1, len(joints)))
    if len(flat) == 0:
        raise ValueError("torque_statistics needs at least one sample")
    mean, std, peak = flat.mean(axis=0), flat.std(axis=0), flat.max(axis=0)
    out = {
        joint: {"mean": float(mean[j]), "std": float(std[j]), "peak": float(peak[j])} for j, joint in enumerate(joints)
    }
    out["total"] = {"mean": float(mean.mean()), "std": float(std.mean()), "peak": float(peak.max())}
    return out


def percent_change(new: float, reference: float) -> float:
    """100 · (new − reference) / reference; negative means ``new`` is smaller. NaN if reference is 0."""
    return float("nan") if reference == 0 else 100.0 * (new - reference) / reference
