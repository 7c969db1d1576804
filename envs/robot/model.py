"""A robot's MuJoCo model: compilation with our rates, and what is read from the compiled model (its mass).

The robot's facts are its ``envs.robot.spec.RobotSpec``; nothing here is sized at import.
"""

from __future__ import annotations

from pathlib import Path

import mujoco

from envs.config import SimConfig
from envs.robot.spec import RobotSpec, load_robot


def robot_of(sim: SimConfig | None = None) -> RobotSpec:
    """The spec of the robot ``sim`` simulates (``sim.robot``, default the default robot)."""
    return load_robot((sim or SimConfig()).robot)


def load_model(sim: SimConfig | None = None, path: Path | str | None = None) -> mujoco.MjModel:
    """Compile the robot's MJCF (``path``, default the spec's) with the rates and solver caps of ``sim``, or
    ``sim.model_file`` adapted to the robot's spec.

    Returns:
        An ``MjModel`` with ``opt.timestep = sim.physics_dt``; raises ``ValueError`` if the control period is
        not an integer multiple of it, ``envs.robot.adapter.ModelFileError`` for a model file it cannot adapt.
    """
    sim = sim or SimConfig()
    sim.substeps  # noqa: B018 - validates the rate ratio before compiling
    robot = robot_of(sim)
    if sim.model_file:
        from envs.robot.adapter import adapt_spec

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


def robot_mass(model: mujoco.MjModel, robot: RobotSpec) -> float:
    """Mass of the robot subtree (kg), excluding the world and any terrain, to the milligram.

    Rounded so that the sum's floating-point error (JVRC-1: 62.400000000000034) does not reach the rewards, which
    normalize foot forces by it.
    """
    return round(float(model.body_subtreemass[model.body(robot.pelvis).id]), 6)
