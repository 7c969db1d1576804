"""The six HuMam reward terms, vectorized over envs. Each returns values in [0, 1] before weighting.

Definitions follow the LearningHumanoidWalking stepping task, with two changes: the clock scores, which the
reference keeps in [-1, 1], are mapped to [0, 1] by ``(1 + score) / 2`` so every term shares one range; and
the foot-force normalizer uses the robot's own mass (the reference counted static terrain bodies).
"""

from __future__ import annotations

import numpy as np

GRAVITY = 9.81  # m/s²
TERMS: tuple[str, ...] = ("foot_force", "foot_velocity", "step", "orientation", "height", "upper_body")


def _clock_score(clock: np.ndarray, signal: np.ndarray) -> np.ndarray:
    """Mean over both feet of tan(pi/4 · c · s), mapped from [-1, 1] to [0, 1]. Shapes (n, 2) -> (n,)."""
    score = np.tan(np.pi / 4.0 * clock * signal).mean(axis=1)
    return 0.5 * (1.0 + score)


def foot_force(force: np.ndarray, clock: np.ndarray, mass: float) -> np.ndarray:
    """Contact quality: no load on a swinging foot, at least half the body weight on a standing one.

    Args:
        force: (n, 2) magnitude of the net ground-reaction force per foot (N), right then left.
        clock: (n, 2) force clocks in [-1, 1].
        mass: Robot mass (kg).
    """
    half_weight = mass * GRAVITY / 2.0
    normalized = 2.0 * np.minimum(force, half_weight) / half_weight - 1.0
    return _clock_score(clock, normalized)


def foot_velocity(speed: np.ndarray, clock: np.ndarray, saturation: float) -> np.ndarray:
    """Swing smoothness: feet move (>= saturation m/s) when swinging, stay still when standing.

    Args:
        speed: (n, 2) linear speed of each ankle (m/s).
        clock: (n, 2) velocity clocks (the negated force clocks).
        saturation: Speed (m/s) that counts as fully moving.
    """
    normalized = 2.0 * np.minimum(speed, saturation) / saturation - 1.0
    return _clock_score(clock, normalized)


def step(hit_distance: np.ndarray, on_target: np.ndarray, pelvis_xy: np.ndarray, mid_xy: np.ndarray) -> np.ndarray:
    """Foot placement: 0.8 · exp(-d/0.25) while a foot is on target 1, plus 0.2 · exp(-|pelvis - m| / 2).

    Args:
        hit_distance: (n,) 3-D distance of the nearer sole to target 1 (m).
        on_target: (n,) whether that distance is within the target radius on this step.
        pelvis_xy: (n, 2) pelvis position (m).
        mid_xy: (n, 2) midpoint of targets 1 and 2 (m).
    """
    hit = np.where(on_target, np.exp(-hit_distance / 0.25), 0.0)
    progress = np.exp(-np.linalg.norm(pelvis_xy - mid_xy, axis=1) / 2.0)
    return 0.8 * hit + 0.2 * progress


def orientation(pelvis_quat: np.ndarray, target_yaw: np.ndarray) -> np.ndarray:
    """Pelvis upright and facing target 1: exp(-10 (1 - <q_target, q>^2)), q as (w, x, y, z)."""
    # <q_yaw, q> for a yaw-only q_yaw = (cos(y/2), 0, 0, sin(y/2))
    dot = np.cos(target_yaw / 2.0) * pelvis_quat[:, 0] + np.sin(target_yaw / 2.0) * pelvis_quat[:, 3]
    return np.exp(-10.0 * (1.0 - dot**2))


def height(pelvis_height: np.ndarray, target: float, deadzone: float) -> np.ndarray:
    """Body height: exp(-40 err^2), err = |h - target| outside a dead zone. ``pelvis_height`` (n,) in m."""
    err = np.abs(pelvis_height - target)
    err = np.where(err < deadzone, 0.0, err)
    return np.exp(-40.0 * err**2)


def upper_body(head_xy: np.ndarray, pelvis_xy: np.ndarray) -> np.ndarray:
    """Upper-body stability: exp(-10 |head_xy - pelvis_xy|^2)."""
    return np.exp(-10.0 * np.sum((head_xy - pelvis_xy) ** 2, axis=1))
