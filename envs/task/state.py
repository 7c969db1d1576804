"""Per-step task logic shared by the batched env and the torch-free deployment loop (numpy and mujoco only).

Everything works on arrays with a leading env dimension n, so a single ``MjData`` is the case n = 1.
"""

from __future__ import annotations

import mujoco
import numpy as np

from envs.mdp import rewards
from envs.robot.spec import QPOS_PELVIS_POS, QPOS_PELVIS_QUAT, RobotSpec


def sensor_slices(model: mujoco.MjModel) -> dict[str, slice]:
    """Name -> slice of ``sensordata`` for every sensor of the model."""
    return {
        model.sensor(i).name: slice(model.sensor_adr[i], model.sensor_adr[i] + model.sensor_dim[i])
        for i in range(model.nsensor)
    }


def read_state(
    qpos: np.ndarray, sensordata: np.ndarray, s: dict[str, slice], robot: RobotSpec
) -> dict[str, np.ndarray]:
    """Task-relevant quantities from (n, nq) qpos and (n, nsensordata) sensor readings.

    Args:
        s: ``sensor_slices`` of the model; robot: its spec, whose ``sensors`` names what is read.

    Returns arrays: pelvis_pos (n, 3), pelvis_quat (n, 4), sole (n, 2, 3) right/left sole centres, ankle_speed
    (n, 2) m/s, grf (n, 2) net ground-reaction force magnitude (N), contact (n, 2), head (n, 3), leg_leg (n,).
    """
    names = robot.sensors
    grf_r, grf_l = (sensordata[:, s[name]] for name in names.foot_grf)
    return {
        "pelvis_pos": qpos[:, QPOS_PELVIS_POS],
        "pelvis_quat": qpos[:, QPOS_PELVIS_QUAT],
        "sole": np.stack([sensordata[:, s[name]] for name in names.sole_pos], axis=1),
        "ankle_speed": np.stack([np.linalg.norm(sensordata[:, s[name]], axis=1) for name in names.foot_vel], axis=1),
        "grf": np.stack([np.linalg.norm(grf_r[:, 1:], axis=1), np.linalg.norm(grf_l[:, 1:], axis=1)], axis=1),
        "contact": np.stack([grf_r[:, 0] > 0, grf_l[:, 0] > 0], axis=1),
        "head": sensordata[:, s[names.head_pos]],
        "leg_leg": sensordata[:, s[names.leg_leg]][:, 0] > 0,
    }


def reward_state(
    st: dict[str, np.ndarray],
    t1: np.ndarray,
    t2: np.ndarray,
    distance: np.ndarray,
    hit: np.ndarray,
    force_clock: np.ndarray,
    mass: float,
    *,
    torque: np.ndarray,
    joint_vel: np.ndarray,
    action: np.ndarray,
    previous_action: np.ndarray,
) -> rewards.RewardState:
    """The step's ``RewardState`` from the ``read_state`` output and the footstep window.

    Args:
        st: ``read_state`` output.
        t1, t2: (n, 4) world targets 1 and 2.
        distance: (n,) nearer sole to target 1 (m).
        hit: (n,) a sole is on target 1 this step (and the window does not advance on it).
        force_clock: (n, 2) force clocks; the velocity clocks are their negatives.
        mass: Robot mass (kg).
        torque, joint_vel, action, previous_action: (n, num_joints) the step's actuator torques (N·m), joint
            velocities (rad/s), policy action and the one before it (rad), for the terms that penalize effort.
    """
    robot = {k: st[k] for k in ("pelvis_pos", "pelvis_quat", "sole", "ankle_speed", "grf", "contact", "head")}
    return rewards.RewardState(
        **robot, target_1=t1, target_2=t2, distance=distance, hit=hit, force_clock=force_clock, mass=mass,
        torque=torque, joint_vel=joint_vel, action=action, previous_action=previous_action,
    )  # fmt: skip


def fallen(st: dict[str, np.ndarray], robot: RobotSpec) -> np.ndarray:
    """(n,) pelvis less than the robot's ``fall_height`` above the lower sole."""
    return st["pelvis_pos"][:, 2] - st["sole"][:, :, 2].min(axis=1) < robot.fall_height
