"""The JVRC-1 model: file location, joint order, nominal pose, and compilation with our rates."""

from __future__ import annotations

from pathlib import Path

import mujoco
import numpy as np

from envs.config import SimConfig

MJCF_PATH = Path(__file__).resolve().parent.parent / "resources" / "robots" / "jvrc1" / "jvrc1.xml"

LEG_JOINTS: tuple[str, ...] = (
    "R_HIP_P", "R_HIP_R", "R_HIP_Y", "R_KNEE", "R_ANKLE_R", "R_ANKLE_P",
    "L_HIP_P", "L_HIP_R", "L_HIP_Y", "L_KNEE", "L_ANKLE_R", "L_ANKLE_P",
)  # fmt: skip
NUM_JOINTS = len(LEG_JOINTS)  # 12 actuated leg joints: the action size and the q / qd blocks of the observation

# Half-sitting pose (rad), in LEG_JOINTS order: hip pitch -30 deg, knee +50 deg, ankle pitch -24 deg.
HALF_SITTING = np.deg2rad(np.array([-30.0, 0.0, 0.0, 50.0, 0.0, -24.0] * 2))
PELVIS_HEIGHT = 0.81  # m, root height of the half_sitting keyframe
KP = np.array([200.0, 200.0, 200.0, 250.0, 80.0, 80.0] * 2)  # N·m/rad
KD = np.array([20.0, 20.0, 20.0, 25.0, 8.0, 8.0] * 2)  # N·m·s/rad
ROBOT_MASS = 62.4  # kg, used to normalize foot forces

# Layout of qpos (nq = 19) and qvel (nv = 18): the pelvis free joint (position and (w, x, y, z) quaternion;
# linear then angular velocity, world frame), then the leg joints in LEG_JOINTS order.
QPOS_PELVIS_POS = slice(0, 3)
QPOS_PELVIS_QUAT = slice(3, 7)
QPOS_JOINTS = slice(7, 7 + NUM_JOINTS)
QVEL_PELVIS_LIN = slice(0, 3)
QVEL_PELVIS_ANG = slice(3, 6)  # in the pelvis frame (MuJoCo free joint)
QVEL_JOINTS = slice(6, 6 + NUM_JOINTS)


def load_model(sim: SimConfig | None = None, path: Path | str = MJCF_PATH) -> mujoco.MjModel:
    """Compile the JVRC-1 MJCF with the rates and solver caps of ``sim``, or ``sim.model_file`` adapted.

    Returns:
        An ``MjModel`` with ``opt.timestep = sim.physics_dt``; raises ``ValueError`` if the control period is
        not an integer multiple of it, ``envs.model_adapter.ModelFileError`` for a model file it cannot adapt.
    """
    sim = sim or SimConfig()
    sim.substeps  # noqa: B018 - validates the rate ratio before compiling
    if sim.model_file:
        from envs.model_adapter import adapt_spec

        return adapt_spec(sim.model_file, KP, KD, sim.physics_dt, sim.keep_actuators, log=_note_once).compile()
    model = mujoco.MjModel.from_xml_path(str(path))
    model.opt.timestep = sim.physics_dt
    model.opt.iterations = sim.solver_iterations
    model.opt.ls_iterations = sim.ls_iterations
    return model


_NOTES: set[str] = set()


def _note_once(message: str) -> None:
    if message not in _NOTES:  # an env, an evaluation and a replay may load one file many times
        _NOTES.add(message)
        print(message, flush=True)


def robot_mass(model: mujoco.MjModel) -> float:
    """Mass of the robot subtree (kg), excluding the world and any terrain."""
    return float(model.body_subtreemass[model.body("PELVIS_S").id])
