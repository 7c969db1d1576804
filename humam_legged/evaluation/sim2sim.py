"""Sim-to-sim: variants of a robot's own description (JVRC-1 by default), built with ``MjSpec``, to run exported
policies on.

Each variant is what a user's own MJCF of the robot might differ in: the solver, the foot geometry, the link
masses, joints that our model welds. ``write_variant`` writes one as an MJCF file, which then goes through the
same adapter (``envs.robot.adapter``) as any user-supplied file (``--model PATH.xml``).
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import mujoco
import numpy as np

from envs.robot.spec import DEFAULT_ROBOT, RobotSpec, load_robot

SOLE_NARROWING = 0.84  # the mesh soles are 16 % narrower than our box feet
MASS_CHANGE = 0.10  # ± 10 % on every link


def _pgs_solver(spec: mujoco.MjSpec, robot: RobotSpec) -> None:
    spec.option.solver = mujoco.mjtSolver.mjSOL_PGS
    spec.option.iterations = 50


def _mesh_soles(spec: mujoco.MjSpec, robot: RobotSpec) -> None:
    """Each foot box becomes a convex mesh box 16 % narrower; the sole sites and sensors are removed, so the
    adapter has to find the soles from the geometry."""
    for foot, sole in zip(robot.foot_geoms, robot.sole_sites, strict=True):
        geom = spec.geom(foot)
        half = np.asarray(geom.size, dtype=np.float64) * np.array([1.0, SOLE_NARROWING, 1.0])
        corners = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)]) * half
        spec.add_mesh(name=f"{foot}_sole_mesh", uservert=corners.reshape(-1).tolist())
        geom.type = mujoco.mjtGeom.mjGEOM_MESH
        geom.meshname = f"{foot}_sole_mesh"
        geom.name = f"{foot}_SOLE_MESH"  # the adapter gives the lowest foot geom the spec's name again
        spec.delete(spec.site(sole))
    for sensor in list(spec.sensors):
        spec.delete(sensor)


def scale_link_masses(spec: mujoco.MjSpec, factor: float) -> None:
    """Every link ``factor`` times as heavy, its inertia scaled with it (the same shape, denser), whether the MJCF
    gives it as ``diaginertia`` or ``fullinertia`` (the unused one is NaN and stays NaN)."""
    for body in spec.bodies[1:]:  # every link; the world has none
        body.mass = body.mass * factor
        body.inertia = np.asarray(body.inertia) * factor
        body.fullinertia = np.asarray(body.fullinertia) * factor


def _scale_masses(factor: float) -> Callable[[mujoco.MjSpec, RobotSpec], None]:
    def scale(spec: mujoco.MjSpec, robot: RobotSpec) -> None:
        scale_link_masses(spec, factor)

    return scale


def _extra_joints(spec: mujoco.MjSpec, robot: RobotSpec) -> None:
    """The spec's locked joints (JVRC-1: waist, neck and arms) as a full description has them (motors included):
    a joint locked at a non-zero angle carries that pose (its body's own welded rotation removed), which the
    adapter's default lock pose restores."""
    for joint in robot.locked_joints:
        element = spec.body(joint.body)
        if joint.angle != 0.0:
            element.alt.type = mujoco.mjtOrientation.mjORIENTATION_QUAT  # drop the welded pose; the joint holds it
            element.quat = [1, 0, 0, 0]
        element.add_joint(name=joint.name, type=mujoco.mjtJoint.mjJNT_HINGE, axis=list(joint.axis), range=[-1.5, 1.5])
        spec.add_actuator(name=f"{joint.name}_motor", target=joint.name, trntype=mujoco.mjtTrn.mjTRN_JOINT)


def _no_floor(spec: mujoco.MjSpec, robot: RobotSpec) -> None:
    spec.delete(spec.geom(robot.floor_geom))


VARIANTS: dict[str, tuple[str, Callable[[mujoco.MjSpec, RobotSpec], None]]] = {
    "pgs_50": ("PGS solver, 50 iterations (ours: Newton, 5)", _pgs_solver),
    "mesh_soles": ("convex mesh soles 16 % narrower, sole sites and sensors removed", _mesh_soles),
    "mass_plus_10": ("every link 10 % heavier (mass and inertia)", _scale_masses(1 + MASS_CHANGE)),
    "mass_minus_10": ("every link 10 % lighter (mass and inertia)", _scale_masses(1 - MASS_CHANGE)),
    "extra_joints": ("waist, neck and arm joints with motors, to be locked", _extra_joints),
    "no_floor": ("no ground plane (the adapter adds one)", _no_floor),
}
"""name -> (what differs from our model, the ``MjSpec`` edit that makes it)."""


def variant_spec(name: str, robot: RobotSpec | None = None) -> mujoco.MjSpec:
    """The robot's own model (default the default robot's) with one variant's edit applied."""
    if name not in VARIANTS:
        raise ValueError(f"unknown model variant {name!r}; valid choices: {', '.join(VARIANTS)}")
    robot = robot or load_robot(DEFAULT_ROBOT)
    spec = mujoco.MjSpec.from_file(str(robot.mjcf))
    VARIANTS[name][1](spec, robot)
    return spec


def write_variant(name: str, out_dir: str | Path, robot: RobotSpec | None = None) -> Path:
    """Write variant ``name`` as ``<out_dir>/<name>.xml`` (a self-contained MJCF); returns its path."""
    path = Path(out_dir) / f"{name}.xml"
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(variant_spec(name, robot).to_xml())
    return path
