"""A robot's MuJoCo model: compilation with our rates, and what is read from the compiled model (its mass).

The robot's facts are its ``envs.robot_spec.RobotSpec``. The module constants below are the default robot's
(``DEFAULT_ROBOT``), for the modules whose layout is fixed at import: the observation table and what it feeds.
"""

from __future__ import annotations

from pathlib import Path

import mujoco

from envs.config import SimConfig
from envs.robot_spec import DEFAULT_ROBOT, RobotSpec, load_robot

_DEFAULT = load_robot(DEFAULT_ROBOT)
MJCF_PATH = _DEFAULT.mjcf
LEG_JOINTS: tuple[str, ...] = _DEFAULT.leg_joints
NUM_JOINTS = _DEFAULT.num_joints  # the action size and the q / qd blocks of the observation
HALF_SITTING = _DEFAULT.nominal_pose  # rad, LEG_JOINTS order
KP = _DEFAULT.kp  # N·m/rad
KD = _DEFAULT.kd  # N·m·s/rad

# Layout of qpos and qvel: the pelvis free joint (position and (w, x, y, z) quaternion; linear then angular
# velocity), then the leg joints in ``leg_joints`` order (``RobotSpec.qpos_joints`` / ``qvel_joints``).
QPOS_PELVIS_POS = slice(0, 3)
QPOS_PELVIS_QUAT = slice(3, 7)
QPOS_JOINTS = _DEFAULT.qpos_joints
QVEL_PELVIS_LIN = slice(0, 3)
QVEL_PELVIS_ANG = slice(3, 6)  # in the pelvis frame (MuJoCo free joint)
QVEL_JOINTS = _DEFAULT.qvel_joints


def robot_of(sim: SimConfig | None = None) -> RobotSpec:
    """The spec of the robot ``sim`` simulates (``sim.robot``, default the default robot)."""
    return load_robot((sim or SimConfig()).robot)


def load_model(sim: SimConfig | None = None, path: Path | str | None = None) -> mujoco.MjModel:
    """Compile the robot's MJCF (``path``, default the spec's) with the rates and solver caps of ``sim``, or
    ``sim.model_file`` adapted to the robot's spec.

    Returns:
        An ``MjModel`` with ``opt.timestep = sim.physics_dt``; raises ``ValueError`` if the control period is
        not an integer multiple of it, ``envs.model_adapter.ModelFileError`` for a model file it cannot adapt.
    """
    sim = sim or SimConfig()
    sim.substeps  # noqa: B018 - validates the rate ratio before compiling
    robot = robot_of(sim)
    if sim.model_file:
        from envs.model_adapter import adapt_spec

        return adapt_spec(sim.model_file, robot, sim.physics_dt, sim.keep_actuators, log=_note_once).compile()
    model = mujoco.MjModel.from_xml_path(str(path or robot.mjcf))
    model.opt.timestep = sim.physics_dt
    model.opt.iterations = sim.solver_iterations
    model.opt.ls_iterations = sim.ls_iterations
    return model


_NOTES: set[str] = set()


def _note_once(message: str) -> None:
    if message not in _NOTES:  # an env, an evaluation and a replay may load one file many times
        _NOTES.add(message)
        print(message, flush=True)


def robot_mass(model: mujoco.MjModel, robot: RobotSpec | None = None) -> float:
    """Mass of the robot subtree (kg), excluding the world and any terrain, to the milligram.

    Rounded so that the sum's floating-point error (JVRC-1: 62.400000000000034) does not reach the rewards, which
    normalize foot forces by it.
    """
    return round(float(model.body_subtreemass[model.body((robot or _DEFAULT).pelvis).id]), 6)
