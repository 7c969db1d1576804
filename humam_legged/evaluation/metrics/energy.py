"""Energy use: mechanical power of the leg actuators, average power, power per mass and cost per distance.

Power is the absolute mechanical power summed over joints, P = Σ_j |τ_j · q̇_j|, evaluated at every physics
step (1 kHz) with the torque applied during the step and the joint velocity at its end (MuJoCo's
semi-implicit Euler moves the joints with that velocity). Negative work is counted as a cost, not a refund,
since the robot's motors do not recover it; this is why P uses the absolute value per joint.
"""

from __future__ import annotations

import numpy as np


def mechanical_power(torque: np.ndarray, joint_vel: np.ndarray) -> np.ndarray:
    """P = Σ_j |τ_j q̇_j| in W: (..., 12) torques (N·m) and joint velocities (rad/s) -> (...)."""
    torque, joint_vel = np.asarray(torque, dtype=np.float64), np.asarray(joint_vel, dtype=np.float64)
    if torque.shape != joint_vel.shape:
        raise ValueError(f"torque {torque.shape} and joint_vel {joint_vel.shape} must have the same shape")
    return np.abs(torque * joint_vel).sum(axis=-1)


def pelvis_distance(start_xy: np.ndarray, end_xy: np.ndarray) -> float:
    """Horizontal path length (m) of the pelvis: Σ |end − start| over control steps, (..., 2) each.

    Sampled at the control rate (25 ms), so sway within a step does not count as distance, and a reset
    between episodes (start of the next step) is never a jump.
    """
    return float(np.linalg.norm(np.asarray(end_xy) - np.asarray(start_xy), axis=-1).sum())


def energy_statistics(
    torque: np.ndarray, joint_vel: np.ndarray, physics_dt: float, mass: float, distance: float | None = None
) -> dict[str, float]:
    """Average power, power per mass, total energy and energy per distance.

    Args:
        torque, joint_vel: (S, ..., 12) per physics step; every sample lasts ``physics_dt`` seconds.
        physics_dt: Physics step (s).
        mass: Robot mass (kg) for the power per mass.
        distance: Pelvis distance travelled (m); None (e.g. standing) leaves ``j_per_m`` NaN.

    Returns:
        ``power_w`` (mean P, W), ``power_w_per_kg``, ``energy_j`` (Σ P · dt over all samples, J),
        ``distance_m``, ``j_per_m`` (energy / distance, J/m) and ``speed_m_per_s`` (distance over the time of all
        samples; J/m = W / speed, so a faster gait at the same power costs less per metre).
    """
    power = mechanical_power(torque, joint_vel)
    if power.size == 0:
        raise ValueError("energy_statistics needs at least one physics step")
    energy = float(power.sum() * physics_dt)
    dist = float("nan") if distance is None else float(distance)
    return {
        "power_w": float(power.mean()),
        "power_w_per_kg": float(power.mean() / mass),
        "energy_j": energy,
        "distance_m": dist,
        "j_per_m": energy / dist if distance is not None and dist > 0 else float("nan"),
        "speed_m_per_s": dist / (power.size * physics_dt),
    }
