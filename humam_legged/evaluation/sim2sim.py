"""Sim-to-sim: variants of our JVRC-1 description, built with ``MjSpec``, to run exported policies on.

Each variant is what a user's own MJCF of the robot might differ in: the solver, the foot geometry, the link
masses, joints that our model welds. ``write_variant`` writes one as an MJCF file, which then goes through the
same adapter (``envs.model_adapter``) as any user-supplied file (``--model PATH.xml``).
"""

from __future__ import annotations

from collections.abc import Callable
from functools import partial
from pathlib import Path

import mujoco
import numpy as np

from envs.robot import MJCF_PATH

SOLE_NARROWING = 0.84  # the mesh soles are 16 % narrower than our box feet
MASS_CHANGE = 0.10  # ± 10 % on every link


def _pgs_solver(spec: mujoco.MjSpec) -> None:
    spec.option.solver = mujoco.mjtSolver.mjSOL_PGS
    spec.option.iterations = 50


def _mesh_soles(spec: mujoco.MjSpec) -> None:
    """Each foot box becomes a convex mesh box 16 % narrower; the sole sites and sensors are removed, so the
    adapter has to find the soles from the geometry."""
    for side in ("R", "L"):
        geom = spec.geom(f"{side}_FOOT")
        half = np.asarray(geom.size, dtype=np.float64) * np.array([1.0, SOLE_NARROWING, 1.0])
        corners = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)]) * half
        spec.add_mesh(name=f"{side}_sole_mesh", uservert=corners.reshape(-1).tolist())
        geom.type = mujoco.mjtGeom.mjGEOM_MESH
        geom.meshname = f"{side}_sole_mesh"
        geom.name = f"{side}_SOLE_MESH"  # the adapter names the lowest foot geom R_FOOT / L_FOOT again
        spec.delete(spec.site(f"{side}_SOLE"))
    for sensor in list(spec.sensors):
        spec.delete(sensor)


def scale_link_masses(spec: mujoco.MjSpec, factor: float) -> None:
    """Every link ``factor`` times as heavy, its inertia scaled with it (the same shape, denser), whether the MJCF
    gives it as ``diaginertia`` or ``fullinertia`` (the unused one is NaN and stays NaN)."""
    for body in spec.bodies[1:]:  # every link; the world has none
        body.mass = body.mass * factor
        body.inertia = np.asarray(body.inertia) * factor
        body.fullinertia = np.asarray(body.fullinertia) * factor


def _extra_joints(spec: mujoco.MjSpec) -> None:
    """Waist, neck and arm joints as a full description has them (motors included), to be locked: the arm joints
    carry the arm pose (the bodies' own rotation removed) that the adapter's default lock pose restores."""
    for body, joint, axis in (
        ("WAIST_Y_S", "WAIST_Y", (0, 0, 1)),
        ("WAIST_P_S", "WAIST_P", (0, 1, 0)),
        ("NECK_P_S", "NECK_P", (0, 1, 0)),
        ("R_SHOULDER_P_S", "R_SHOULDER_P", (0, 1, 0)),
        ("R_SHOULDER_R_S", "R_SHOULDER_R", (1, 0, 0)),
        ("R_ELBOW_P_S", "R_ELBOW_P", (0, 1, 0)),
        ("L_SHOULDER_P_S", "L_SHOULDER_P", (0, 1, 0)),
        ("L_SHOULDER_R_S", "L_SHOULDER_R", (1, 0, 0)),
        ("L_ELBOW_P_S", "L_ELBOW_P", (0, 1, 0)),
    ):
        element = spec.body(body)
        if joint in ("R_SHOULDER_P", "R_SHOULDER_R", "R_ELBOW_P", "L_SHOULDER_P", "L_SHOULDER_R", "L_ELBOW_P"):
            element.alt.type = mujoco.mjtOrientation.mjORIENTATION_QUAT  # drop the welded pose; the joint holds it
            element.quat = [1, 0, 0, 0]
        element.add_joint(name=joint, type=mujoco.mjtJoint.mjJNT_HINGE, axis=list(axis), range=[-1.5, 1.5])
        spec.add_actuator(name=f"{joint}_motor", target=joint, trntype=mujoco.mjtTrn.mjTRN_JOINT)


def _no_floor(spec: mujoco.MjSpec) -> None:
    spec.delete(spec.geom("floor"))


VARIANTS: dict[str, tuple[str, Callable[[mujoco.MjSpec], None]]] = {
    "pgs_50": ("PGS solver, 50 iterations (ours: Newton, 5)", _pgs_solver),
    "mesh_soles": ("convex mesh soles 16 % narrower, sole sites and sensors removed", _mesh_soles),
    "mass_plus_10": ("every link 10 % heavier (mass and inertia)", partial(scale_link_masses, factor=1 + MASS_CHANGE)),
    "mass_minus_10": ("every link 10 % lighter (mass and inertia)", partial(scale_link_masses, factor=1 - MASS_CHANGE)),
    "extra_joints": ("waist, neck and arm joints with motors, to be locked", _extra_joints),
    "no_floor": ("no ground plane (the adapter adds one)", _no_floor),
}
"""name -> (what differs from our model, the ``MjSpec`` edit that makes it)."""


def variant_spec(name: str) -> mujoco.MjSpec:
    """Our model with one variant's edit applied."""
    if name not in VARIANTS:
        raise ValueError(f"unknown model variant {name!r}; valid choices: {', '.join(VARIANTS)}")
    spec = mujoco.MjSpec.from_file(str(MJCF_PATH))
    VARIANTS[name][1](spec)
    return spec


def write_variant(name: str, out_dir: str | Path) -> Path:
    """Write variant ``name`` as ``<out_dir>/<name>.xml`` (a self-contained MJCF); returns its path."""
    path = Path(out_dir) / f"{name}.xml"
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(variant_spec(name).to_xml())
    return path
