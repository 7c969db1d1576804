"""A robot as data: ``RobotSpec``, every fact of one humanoid that the env, the adapter and the tools use.

A robot is a folder ``resources/robots/<name>/`` holding its MJCF and a ``robot.yaml`` with the spec's fields
(see ``resources/robots/jvrc1/robot.yaml`` and docs/adding_a_robot.md). Nothing outside a spec names a joint,
body, site, geom or sensor of a robot. numpy and yaml only: the planner and the deployment loop import it.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass, fields
from pathlib import Path
from typing import Any

import numpy as np
import yaml

ROBOTS_DIR = Path(__file__).resolve().parents[2] / "resources" / "robots"
SPEC_FILE = "robot.yaml"
DEFAULT_ROBOT = "jvrc1"

# Layout of qpos and qvel, the same for every robot: the pelvis free joint (position and (w, x, y, z) quaternion;
# linear then angular velocity), then the leg joints in ``leg_joints`` order (``RobotSpec.qpos_joints`` /
# ``qvel_joints``).
QPOS_PELVIS_POS = slice(0, 3)
QPOS_PELVIS_QUAT = slice(3, 7)
QVEL_PELVIS_LIN = slice(0, 3)
QVEL_PELVIS_ANG = slice(3, 6)  # in the pelvis frame (MuJoCo free joint)


@dataclass(frozen=True)
class LockedJoint:
    """A joint that a full description has and the robot's MJCF welds: the body it moves, its axis and the
    angle (rad) it is locked at."""

    name: str
    body: str
    axis: tuple[float, float, float]
    angle: float


@dataclass(frozen=True)
class SensorNames:
    """Sensor names by role; pairs are (right, left)."""

    imu_quat: str
    imu_gyro: str
    sole_pos: tuple[str, str]  # framepos of the sole sites (m)
    foot_vel: tuple[str, str]  # framelinvel of the foot bodies (m/s)
    foot_grf: tuple[str, str]  # contact sensors: found, then the net force (N)
    head_pos: str  # framepos of the head site (m)
    leg_leg: str  # contact between the two legs (> 0 on contact)


@dataclass(frozen=True)
class StepGeometry:
    """Footstep sizes (m) of the built-in plans (``envs.task.footsteps.build_plans``); see ``FootstepConfig``."""

    step_length: float
    spread: float
    backward_step_length: float
    lateral_step: float


@dataclass(frozen=True)
class RobotSpec:
    """One humanoid: model file, leg joints, gains, poses, names of what the task reads, and geometry.

    Arrays are read-only; per-joint ones are (num_joints,) in ``leg_joints`` order. Lengths in m, angles in rad.

    Attributes:
        name: The robot's name (its folder's).
        mjcf: Path of its MJCF.
        keyframe: The MJCF keyframe the env resets to (``nominal_pose`` on the legs, soles on the ground).
        leg_joints: Actuated leg joints in action order: the right leg hip to ankle, then the left leg.
        kp, kd: PD gains of the leg servos (N·m/rad, N·m·s/rad).
        nominal_pose: Leg pose the actions are offsets from.
        mirror_index, mirror_sign: The left-right mirror of the joints: joint ``i`` mirrors to
            ``mirror_sign[i] * q[mirror_index[i]]``.
        locked_joints: Joints a full description has and this MJCF welds, locked by the model adapter.
        pelvis: The root body (free joint); it and every later body are the robot's links.
        imu_site, head_site: Sites on the pelvis and the head.
        sole_sites, foot_geoms: (right, left) sole-centre sites and foot collision geoms.
        floor_geom: The ground plane.
        sensors: Sensor names by role.
        nominal_height: Pelvis root height in the keyframe.
        standing_height: Pelvis above the lower sole in the nominal pose (the height reward's default target).
        fall_height: Pelvis above the lower sole below which an episode ends.
        stance_half_width: |y| of each sole centre when standing.
        steps: Footstep sizes of the built-in plans (the defaults of ``FootstepConfig``).
        foot_size: (length, width) of a sole, for the footstep planner.
        plans: The robot's footstep plan sets by role, each made for its feet by ``scripts/make_plans.py
            --robot NAME``: ``curved`` (the curved task's training set), ``heldout`` and ``arcs`` (the
            acceptance checks' unseen plans); a role without a file is missing from the dict.
    """

    name: str
    mjcf: Path
    keyframe: str
    leg_joints: tuple[str, ...]
    kp: np.ndarray
    kd: np.ndarray
    nominal_pose: np.ndarray
    mirror_index: np.ndarray
    mirror_sign: np.ndarray
    locked_joints: tuple[LockedJoint, ...]
    pelvis: str
    imu_site: str
    head_site: str
    sole_sites: tuple[str, str]
    foot_geoms: tuple[str, str]
    floor_geom: str
    sensors: SensorNames
    nominal_height: float
    standing_height: float
    fall_height: float
    stance_half_width: float
    steps: StepGeometry
    foot_size: tuple[float, float]
    plans: dict[str, Path]

    @property
    def num_joints(self) -> int:
        """Actuated leg joints: the action size."""
        return len(self.leg_joints)

    @property
    def legs(self) -> tuple[tuple[str, ...], tuple[str, ...]]:
        """(right, left) leg joints, each hip to ankle."""
        half = self.num_joints // 2
        return self.leg_joints[:half], self.leg_joints[half:]

    @property
    def qpos_joints(self) -> slice:
        """The leg joints in ``qpos``: after the pelvis free joint's 7 values."""
        return slice(7, 7 + self.num_joints)

    @property
    def qvel_joints(self) -> slice:
        """The leg joints in ``qvel``: after the free joint's 6 values."""
        return slice(6, 6 + self.num_joints)

    def plan_file(self, role: str) -> Path:
        """The plan set of ``role`` (``PLAN_ROLES``).

        Raises:
            RobotSpecError: The spec names no such file, or the file is missing; the message says how to make it.
        """
        path = self.plans.get(role)
        if path is None or not path.is_file():
            where = f"its file {path} is missing" if path else f"its robot.yaml names no plans.{role}"
            raise RobotSpecError(
                f"robot {self.name} has no {role} footstep plans ({where}); make them with "
                f"scripts/make_plans.py --robot {self.name} --role {role}"
            )
        return path

    @property
    def locked_pose(self) -> dict[str, float]:
        """Lock angle of each locked joint, by name."""
        return {j.name: j.angle for j in self.locked_joints}


class RobotSpecError(ValueError):
    """A robot spec that cannot be read; the message is one line naming the file and the problem."""


def spec_path(robot: str | Path) -> Path:
    """The spec file of ``robot``: a robot name (a folder of ``resources/robots``), a robot folder or a YAML file."""
    path = Path(robot)
    if path.suffix in (".yaml", ".yml"):
        return path
    if path.is_dir():
        return path / SPEC_FILE
    return ROBOTS_DIR / str(robot) / SPEC_FILE


def _array(values: list[float], n: int, key: str, path: Path) -> np.ndarray:
    out = np.array(values, dtype=np.float64)
    if out.shape != (n,):
        raise RobotSpecError(f"robot spec {path}: {key} needs {n} values (one per leg joint), got {len(values)}")
    out.flags.writeable = False
    return out


def _mirror(joints: tuple[str, ...], mirror_of: list[str], signs: list[float], path: Path):
    if sorted(mirror_of) != sorted(joints):
        raise RobotSpecError(f"robot spec {path}: mirror_joints must be the leg joints in mirrored order")
    index = np.array([joints.index(j) for j in mirror_of])
    sign = _array(signs, len(joints), "mirror_signs", path)
    if not (np.array_equal(index[index], np.arange(len(index))) and np.array_equal(sign[index], sign)):
        raise RobotSpecError(f"robot spec {path}: the joint mirror is not an involution (pairs and signs must match)")
    if not np.all(np.abs(sign) == 1):
        raise RobotSpecError(f"robot spec {path}: mirror_signs must be +1 or -1")
    index.flags.writeable = False
    return index, sign


PLAN_ROLES = ("curved", "heldout", "arcs")


def _plans(entries: dict[str, str], path: Path) -> dict[str, Path]:
    unknown = sorted(set(entries) - set(PLAN_ROLES))
    if unknown:
        raise RobotSpecError(f"robot spec {path}: unknown plan roles {unknown}; valid: {', '.join(PLAN_ROLES)}")
    return {role: (path.parent / entries[role]).resolve() for role in PLAN_ROLES if role in entries}


def _from_dict(data: dict[str, Any], path: Path) -> RobotSpec:
    joints = tuple(data["leg_joints"])
    if len(joints) % 2 or len(set(joints)) != len(joints):
        raise RobotSpecError(f"robot spec {path}: leg_joints must be distinct, right leg then left leg")
    n = len(joints)
    index, sign = _mirror(joints, data["mirror_joints"], data["mirror_signs"], path)
    locked = tuple(
        LockedJoint(name, j["body"], tuple(float(a) for a in j["axis"]), float(j["angle"]))
        for name, j in (data.get("locked_joints") or {}).items()
    )
    s = data["sensors"]
    sensors = SensorNames(
        imu_quat=s["imu_quat"], imu_gyro=s["imu_gyro"], sole_pos=tuple(s["sole_pos"]), foot_vel=tuple(s["foot_vel"]),
        foot_grf=tuple(s["foot_grf"]), head_pos=s["head_pos"], leg_leg=s["leg_leg"],
    )  # fmt: skip
    return RobotSpec(
        name=str(data["name"]),
        mjcf=(path.parent / data["mjcf"]).resolve(),
        keyframe=data["keyframe"],
        leg_joints=joints,
        kp=_array(data["kp"], n, "kp", path),
        kd=_array(data["kd"], n, "kd", path),
        nominal_pose=_array(np.deg2rad(np.array(data["nominal_pose_deg"], dtype=np.float64)), n, "nominal_pose", path),
        mirror_index=index,
        mirror_sign=sign,
        locked_joints=locked,
        pelvis=data["pelvis"],
        imu_site=data["imu_site"],
        head_site=data["head_site"],
        sole_sites=tuple(data["sole_sites"]),
        foot_geoms=tuple(data["foot_geoms"]),
        floor_geom=data["floor_geom"],
        sensors=sensors,
        nominal_height=float(data["nominal_height"]),
        standing_height=float(data["standing_height"]),
        fall_height=float(data["fall_height"]),
        stance_half_width=float(data["stance_half_width"]),
        steps=StepGeometry(**{k: float(v) for k, v in data["steps"].items()}),
        foot_size=tuple(float(v) for v in data["foot_size"]),
        plans=_plans(data.get("plans") or {}, path),
    )


_KEYS = {f.name for f in fields(RobotSpec)} - {"mirror_index", "mirror_sign", "nominal_pose"} | {
    "mirror_joints", "mirror_signs", "nominal_pose_deg"
}  # fmt: skip
_OPTIONAL = {"locked_joints", "plans"}


@functools.cache
def _load(path: Path) -> RobotSpec:
    if not path.is_file():
        known = sorted(p.name for p in ROBOTS_DIR.iterdir() if (p / SPEC_FILE).is_file())
        raise RobotSpecError(f"robot spec not found: {path} (known robots: {', '.join(known)})")
    try:
        data = yaml.safe_load(path.read_text())
    except yaml.YAMLError as err:
        raise RobotSpecError(f"robot spec {path} is not valid YAML ({str(err).splitlines()[0]})") from None
    if not isinstance(data, dict):
        raise RobotSpecError(f"robot spec {path} is not a mapping of the RobotSpec fields")
    missing, unknown = sorted(_KEYS - _OPTIONAL - set(data)), sorted(set(data) - _KEYS)
    if missing or unknown:
        raise RobotSpecError(f"robot spec {path}: missing keys {missing or 'none'}, unknown keys {unknown or 'none'}")
    try:
        return _from_dict(data, path)
    except (KeyError, TypeError, ValueError) as err:
        if isinstance(err, RobotSpecError):
            raise
        raise RobotSpecError(f"robot spec {path}: bad entry ({type(err).__name__}: {err})") from None


def load_robot(robot: str | Path = DEFAULT_ROBOT) -> RobotSpec:
    """The spec of ``robot`` (a name, a robot folder or a spec file), read once per file.

    Raises:
        RobotSpecError: No such spec, not YAML, missing or unknown keys, per-joint lists of the wrong length, a
            mirror that is not an involution.
    """
    return _load(spec_path(robot).resolve())
