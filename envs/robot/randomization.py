"""Domain randomization of a batch of robot models: per-env physics parameters drawn at reset, pelvis pushes.

Every draw comes from the env's generator in a fixed order, so the same seed gives the same robots and pushes.
"""

from __future__ import annotations

import mujoco
import numpy as np
from mujoco import batch as mj_batch

from envs.config import DomainRandConfig
from envs.robot.spec import RobotSpec

PARAMETERS = ("body_mass", "body_inertia", "actuator_gainprm", "actuator_biasprm")  # scaled from their nominal


class ModelRandomizer:
    """Per-env friction, link masses and inertias, PD gains and joint damping of one ``mujoco.batch.Batch``.

    Args:
        model: The nominal model (its values are the reference the scales apply to).
        batch: The batch whose per-env copies are written.
        robot: The model's spec: its pelvis and every body after it are the robot's links; the floor and foot
            geoms get the drawn friction.
    """

    def __init__(self, model: mujoco.MjModel, batch: mj_batch.Batch, robot: RobotSpec) -> None:
        self.batch = batch
        self.robot_bodies = np.arange(model.body(robot.pelvis).id, model.nbody)
        self.friction_geoms = np.array([model.geom(name).id for name in (robot.floor_geom, *robot.foot_geoms)])
        self.joint_dofs = robot.qvel_joints
        self.nominal = {name: getattr(model, name).copy() for name in PARAMETERS}
        self.per_env = {name: batch.expand(name) for name in (*PARAMETERS, "geom_friction", "dof_damping")}
        self.num_joints = self.joint_dofs.stop - self.joint_dofs.start
        n, joints = batch.nsim, self.num_joints
        # what draw() drew for each env, from which per_env is written (and rewritten by load_state)
        self.draws = {
            "friction": np.ones(n),  # (n,) ground friction
            "mass_scale": np.ones((n, len(self.robot_bodies))),  # (n, bodies) link mass and inertia scales
            "kp_scale": np.ones((n, joints)),  # (n, 12) PD gain scales
            "kd_scale": np.ones((n, joints)),
            "joint_damping": np.tile(model.dof_damping[self.joint_dofs], (n, 1)),  # (n, 12) N·m·s/rad
        }

    @property
    def friction(self) -> np.ndarray:
        """(n,) per-env ground friction, for the privileged critic."""
        return self.draws["friction"]

    def draw(self, ids: np.ndarray, cfg: DomainRandConfig, rng: np.random.Generator) -> None:
        """New parameters for envs ``ids`` (k,), drawn from ``cfg``'s ranges, written to the batch."""
        n, joints, draws = len(ids), self.num_joints, self.draws
        draws["friction"][ids] = rng.uniform(*cfg.friction, size=n)
        draws["mass_scale"][ids] = rng.uniform(*cfg.mass_scale, size=(n, len(self.robot_bodies)))
        draws["kp_scale"][ids] = rng.uniform(*cfg.kp_scale, size=(n, joints))
        draws["kd_scale"][ids] = rng.uniform(*cfg.kd_scale, size=(n, joints))
        draws["joint_damping"][ids] = rng.uniform(*cfg.joint_damping, size=(n, joints))
        self._write(ids)

    def state(self) -> dict[str, np.ndarray]:
        """Every env's draws (copies), for a checkpoint."""
        return {name: value.copy() for name, value in self.draws.items()}

    def load_state(self, state: dict[str, np.ndarray]) -> None:
        """Give every env the robot of ``state()``, exactly.

        Raises:
            ValueError: A state of other names or shapes (another robot or number of envs).
        """
        if set(state) != set(self.draws):
            raise ValueError(f"randomization state has {sorted(state)}, expected {sorted(self.draws)}")
        for name, value in state.items():
            if np.shape(value) != self.draws[name].shape:
                raise ValueError(f"randomization {name} has shape {np.shape(value)}, expected {self.draws[name].shape}")
        for name, value in state.items():
            self.draws[name][:] = value
        self._write(np.arange(self.batch.nsim))

    def _write(self, ids: np.ndarray) -> None:
        """The per-env model fields of envs ``ids`` from their draws, and the constants derived from them."""
        nom, out, draws, bodies = self.nominal, self.per_env, self.draws, self.robot_bodies
        for g in self.friction_geoms:
            out["geom_friction"][ids, g, 0] = draws["friction"][ids]
        scale = draws["mass_scale"][ids]
        out["body_mass"][np.ix_(ids, bodies)] = nom["body_mass"][bodies] * scale
        out["body_inertia"][np.ix_(ids, bodies)] = nom["body_inertia"][bodies] * scale[..., None]
        kp, kd = draws["kp_scale"][ids], draws["kd_scale"][ids]
        out["actuator_gainprm"][ids, :, 0] = nom["actuator_gainprm"][:, 0] * kp
        out["actuator_biasprm"][ids, :, 1] = nom["actuator_biasprm"][:, 1] * kp
        out["actuator_biasprm"][ids, :, 2] = nom["actuator_biasprm"][:, 2] * kd
        out["dof_damping"][ids, self.joint_dofs] = draws["joint_damping"][ids]
        self.batch.set_const(ids)


def update_pushes(
    push_force: np.ndarray,
    push_left: np.ndarray,
    cfg: DomainRandConfig,
    step_dt: float,
    rng: np.random.Generator,
    max_force: float | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """Advance the pelvis pushes by one control step, in place.

    Each env without a push starts one with probability ``step_dt / cfg.push_interval``: a horizontal force of
    uniform direction and magnitude in [0, ``max_force``] N (default ``cfg.push_force``), held for
    ``cfg.push_duration`` s.

    Args:
        push_force: (n, 2) current push (N, world x and y).
        push_left: (n,) control steps the current push still lasts.

    Returns:
        The envs whose push began in this step (k,) and its magnitude (k,) N.
    """
    np.maximum(push_left - 1, 0, out=push_left)
    start = (push_left == 0) & (rng.random(len(push_left)) < step_dt / cfg.push_interval)
    ids = np.flatnonzero(start)
    magnitude = np.zeros(0)
    if len(ids):
        angle = rng.uniform(0, 2 * np.pi, size=len(ids))
        magnitude = rng.uniform(0, cfg.push_force if max_force is None else max_force, size=len(ids))
        push_force[ids] = np.stack([np.cos(angle), np.sin(angle)], axis=1) * magnitude[:, None]
        push_left[ids] = max(1, int(round(cfg.push_duration / step_dt)))
    push_force[push_left == 0] = 0.0
    return ids, magnitude
