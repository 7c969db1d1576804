"""Observation layout and the frame conversions it needs, vectorized over envs.

The ``policy`` group holds 39 values per env (see ``OBS_NAMES``): the robot state (29) then the external state
(10: two footstep targets in the pelvis frame and the gait clock).
"""

from __future__ import annotations

import numpy as np

from envs.robot import LEG_JOINTS

OBS_NAMES: tuple[str, ...] = (
    ("roll", "pitch", "ang_vel_x", "ang_vel_y", "ang_vel_z")
    + tuple(f"q_{j}" for j in LEG_JOINTS)
    + tuple(f"qd_{j}" for j in LEG_JOINTS)
    + ("t1_x", "t1_y", "t1_z", "t1_yaw", "t2_x", "t2_y", "t2_z", "t2_yaw", "clock_sin", "clock_cos")
)
NUM_OBS = len(OBS_NAMES)  # 39
ROBOT_STATE_DIM = 29
PRIVILEGED_NAMES: tuple[str, ...] = (
    "lin_vel_x", "lin_vel_y", "lin_vel_z", "pelvis_height", "grf_right", "grf_left",
    "friction", "push_x", "push_y",
)  # fmt: skip

# Observation-noise std per value (rad, rad/s) at obs_noise_scale = 1; targets and clock are exact.
NOISE_STD = np.concatenate([np.full(2, 0.01), np.full(3, 0.05), np.full(12, 0.005), np.full(12, 0.1), np.zeros(10)])


def roll_pitch(quat: np.ndarray) -> np.ndarray:
    """Roll and pitch (rad) of (w, x, y, z) quaternions, static-xyz Euler convention. (n, 4) -> (n, 2)."""
    w, x, y, z = quat.T
    roll = np.arctan2(2.0 * (w * x + y * z), 1.0 - 2.0 * (x * x + y * y))
    pitch = np.arcsin(np.clip(2.0 * (w * y - z * x), -1.0, 1.0))
    return np.stack([roll, pitch], axis=1)


def quat_to_mat(quat: np.ndarray) -> np.ndarray:
    """Rotation matrices of (w, x, y, z) unit quaternions. (n, 4) -> (n, 3, 3), body-to-world."""
    w, x, y, z = quat.T
    return np.stack(
        [
            np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)], axis=1),
            np.stack([2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)], axis=1),
            np.stack([2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)], axis=1),
        ],
        axis=1,
    )


def yaw_of(quat: np.ndarray) -> np.ndarray:
    """Heading (rad) of (w, x, y, z) quaternions. (n, 4) -> (n,)."""
    w, x, y, z = quat.T
    return np.arctan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))


def targets_in_frame(pelvis_pos: np.ndarray, pelvis_rot: np.ndarray, targets: np.ndarray) -> np.ndarray:
    """World targets (x, y, z, yaw) relative to the full 3-D pelvis pose: T_pelvis^-1 · T_target.

    Args:
        pelvis_pos: (n, 3) world position.
        pelvis_rot: (n, 3, 3) body-to-world rotation.
        targets: (n, m, 4) world targets with yaw-only orientation.

    Returns:
        (n, m, 4): position in the pelvis frame and the yaw of the relative rotation.
    """
    delta = targets[..., :3] - pelvis_pos[:, None, :]
    local = np.einsum("nji,nmj->nmi", pelvis_rot, delta)
    heading = np.stack([np.cos(targets[..., 3]), np.sin(targets[..., 3])], axis=-1)  # target x axis (xy)
    # relative rotation M = R^T Rz(yaw); its yaw is atan2(M[1, 0], M[0, 0])
    m00 = np.einsum("nj,nmj->nm", pelvis_rot[:, :2, 0], heading)
    m10 = np.einsum("nj,nmj->nm", pelvis_rot[:, :2, 1], heading)
    return np.concatenate([local, np.arctan2(m10, m00)[..., None]], axis=-1)


def policy_observation(
    qpos: np.ndarray,
    qvel: np.ndarray,
    targets: np.ndarray,
    phase: np.ndarray,
    cycle: int,
    standing: np.ndarray,
) -> np.ndarray:
    """The 39-value policy observation (without noise), the one definition shared by env and deployment.

    Args:
        qpos: (n, 19) MuJoCo qpos (free joint then the 12 leg joints).
        qvel: (n, 18) MuJoCo qvel (free-joint angular velocity qvel[3:6] is in the pelvis frame).
        targets: (n, 2, 4) world targets 1 and 2 (x, y, z, yaw).
        phase: (n,) integer gait phase in [0, cycle).
        cycle: Control steps per gait cycle.
        standing: (n,) standing episodes see T1 = T2 = 0.

    Returns:
        (n, 39) in the order of ``OBS_NAMES``.
    """
    quat = qpos[:, 3:7]
    rel = targets_in_frame(qpos[:, :3], quat_to_mat(quat), targets).reshape(len(qpos), 8)
    rel[standing] = 0.0  # the paper's degenerate standing plan
    angle = 2.0 * np.pi * phase / cycle
    return np.concatenate(
        [
            roll_pitch(quat),
            qvel[:, 3:6],
            qpos[:, 7:19],
            qvel[:, 6:18],
            rel,
            np.sin(angle)[:, None],
            np.cos(angle)[:, None],
        ],
        axis=1,
    )
