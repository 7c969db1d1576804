"""Another MJCF description of a robot, adapted with ``MjSpec`` to the interface our env and policies expect.

The user's file is never edited. What the adapted copy has is named by the robot's ``RobotSpec`` (``robot``,
JVRC-1 by default), which is what ``envs.task.state`` and the env read:

* the pelvis body ``robot.pelvis`` with a free joint (the body holding the model's free joint is renamed if
  needed);
* the leg joints ``robot.leg_joints``, matched by name and in that order in ``qpos``;
* every other joint *locked*: its child body turned by the joint's lock angle about the joint's axis and anchor
  (``robot.locked_pose`` by default: for JVRC-1 our half-sitting upper body), the joint then removed, so each
  link keeps its mass and inertia at that pose and the upper body rides on the pelvis as in our own model;
* position servos on the leg joints, in ``leg_joints`` order, with the spec's PD gains run at the policy's
  physics rate; with ``keep_actuators`` the file's own actuators on the leg joints instead, which must be
  position servos (the policy sends joint targets);
* the IMU, sole and head sites of the spec (a sole is the centre of the bottom of its foot's collision geometry at
  the zero pose, the foot being the body of the leg's last joint; the head is the highest upper-body link), where
  the file has none;
* the spec's sensors under its names (the file's sensors are dropped); foot forces count every contact of the
  foot link with the world, and the leg-leg contact is between the bodies of the legs' first joints;
* the ground plane ``robot.floor_geom`` (added with a one-line note if no plane is attached to the world), the
  foot geoms ``robot.foot_geoms`` (the lowest collision geom of each foot, for the friction randomization), and
  the keyframe ``robot.keyframe``: the nominal pose with the soles resting on the ground.

The file's own solver, integrator, contact settings, armature, damping and collision filtering are kept: that is
the point of running a policy on another description. Only the timestep is set to the policy's physics rate.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import mujoco
import numpy as np

from envs.robot.spec import RobotSpec

_SITE_SIZE = [0.01, 0.01, 0.01]


class ModelFileError(ValueError):
    """A model file that cannot be adapted; the message is one line naming the file and the problem."""


def _first_line(err: BaseException) -> str:
    """MuJoCo's message in one line, without its ``Error:`` prefix."""
    text = str(err).strip()
    return text.splitlines()[0].removeprefix("Error: ") if text else type(err).__name__


def _quat_about(axis: np.ndarray, angle: float) -> np.ndarray:
    axis = np.asarray(axis, dtype=np.float64)
    axis = axis / np.linalg.norm(axis)
    return np.concatenate([[np.cos(angle / 2)], np.sin(angle / 2) * axis])


def _mul(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    out = np.zeros(4)
    mujoco.mju_mulQuat(out, np.asarray(a, dtype=np.float64), np.asarray(b, dtype=np.float64))
    return out


def _rotate(quat: np.ndarray, vec: np.ndarray) -> np.ndarray:
    out = np.zeros(3)
    mujoco.mju_rotVecQuat(out, np.asarray(vec, dtype=np.float64), np.asarray(quat, dtype=np.float64))
    return out


def _body_quat(spec: mujoco.MjSpec, body: mujoco.MjsBody) -> np.ndarray:
    """The body's orientation as a unit quaternion, whichever way the file gives it (quat, euler, axisangle...)."""
    if body.alt.type != mujoco.mjtOrientation.mjORIENTATION_QUAT:
        compiler = spec.compiler
        quat = np.asarray(spec.resolve_orientation(compiler.degree, compiler.eulerseq, body.alt), dtype=np.float64)
        body.alt.type = mujoco.mjtOrientation.mjORIENTATION_QUAT  # from now on ``quat`` is the orientation
        body.quat = quat
    else:
        quat = np.asarray(body.quat, dtype=np.float64)
    return quat / np.linalg.norm(quat)


def _lock_joint(spec: mujoco.MjSpec, body: mujoco.MjsBody, joint: mujoco.MjsJoint, value: float) -> None:
    """Fold ``joint`` at ``value`` into ``body``'s frame: x_child = x_parent * T(pos, quat) * T(anchor) R T(-anchor)."""
    quat = _body_quat(spec, body)
    anchor, axis = np.asarray(joint.pos, dtype=np.float64), np.asarray(joint.axis, dtype=np.float64)
    ref = np.deg2rad(joint.ref) if joint.type == mujoco.mjtJoint.mjJNT_HINGE and spec.compiler.degree else joint.ref
    value -= ref  # the body frame is the pose at the joint's reference value (read in the file's angle unit)
    if joint.type == mujoco.mjtJoint.mjJNT_HINGE:
        turn = _quat_about(axis, value)
        body.pos = np.asarray(body.pos) + _rotate(quat, anchor - _rotate(turn, anchor))
        body.quat = _mul(quat, turn)
    elif joint.type == mujoco.mjtJoint.mjJNT_SLIDE:
        body.pos = np.asarray(body.pos) + _rotate(quat, value * axis / np.linalg.norm(axis))
    # a ball joint is locked at its reference orientation


def _body_of(spec: mujoco.MjSpec, joint_name: str) -> mujoco.MjsBody:
    return spec.joint(joint_name).parent


def _read(path: Path) -> mujoco.MjSpec:
    if not path.is_file():
        raise ModelFileError(f"model file not found: {path}")
    try:
        return mujoco.MjSpec.from_file(str(path))
    except Exception as err:  # mujoco raises ValueError with the parser's message for any bad file
        raise ModelFileError(f"model file {path} is not a valid MJCF model ({_first_line(err)})") from None


def _check_leg_joints(path: Path, spec: mujoco.MjSpec, robot: RobotSpec) -> None:
    names = {j.name for j in spec.joints}
    legs = robot.leg_joints
    missing = [j for j in legs if j not in names]
    if missing:
        hinges = [j.name for j in spec.joints if j.type == mujoco.mjtJoint.mjJNT_HINGE]
        raise ModelFileError(
            f"model file {path} lacks leg joint(s) {', '.join(missing)} (the policy drives {', '.join(legs)}; "
            f"the file's hinge joints: {', '.join(hinges) or 'none'})"
        )
    for name in legs:
        if spec.joint(name).type != mujoco.mjtJoint.mjJNT_HINGE:
            raise ModelFileError(f"model file {path}: leg joint {name} is not a hinge joint")


def _pelvis(path: Path, spec: mujoco.MjSpec, robot: RobotSpec) -> mujoco.MjsBody:
    free = [j for j in spec.joints if j.type == mujoco.mjtJoint.mjJNT_FREE]
    if len(free) != 1:
        raise ModelFileError(
            f"model file {path} has {len(free)} free joints; it needs exactly one, on the pelvis (the robot's root)"
        )
    pelvis = free[0].parent
    if pelvis.name != robot.pelvis and spec.body(robot.pelvis) is not None:
        raise ModelFileError(f"model file {path}: body {robot.pelvis} is not the body with the free joint")
    pelvis.name = robot.pelvis
    return pelvis


def _lock_other_joints(path: Path, spec: mujoco.MjSpec, robot: RobotSpec, lock_pose: dict[str, float] | None) -> None:
    """Lock every joint but the free joint and the legs at its pose (default the spec's ``locked_pose``)."""
    pose = robot.locked_pose if lock_pose is None else lock_pose
    unknown = sorted(set(pose) - {j.name for j in spec.joints})
    if lock_pose is not None and unknown:
        raise ModelFileError(f"model file {path} has no joint(s) {', '.join(unknown)} to lock")
    for joint in list(spec.joints):
        if joint.name in robot.leg_joints or joint.type == mujoco.mjtJoint.mjJNT_FREE:
            continue
        _lock_joint(spec, joint.parent, joint, float(pose.get(joint.name, 0.0)))
        spec.delete(joint)
    for group in (spec.equalities, spec.tendons):  # they would refer to locked joints
        for element in list(group):
            spec.delete(element)


def _drop_sensors_and_poses(spec: mujoco.MjSpec, robot: RobotSpec) -> None:
    """The file's sensors and keyframes go (its poses are of its own joints); ours are added later."""
    for sensor in list(spec.sensors):
        spec.delete(sensor)
    for key in list(spec.keys):
        if key.name == robot.keyframe:
            key.qpos, key.qvel, key.act, key.ctrl, key.mpos, key.mquat = [], [], [], [], [], []
        else:
            spec.delete(key)


def _servo_params(actuator: mujoco.MjsActuator) -> tuple[float, float] | None:
    """(kp, kd) of a position servo (force = kp (ctrl - q) - kd q̇), None for any other actuator."""
    gain, bias = np.asarray(actuator.gainprm), np.asarray(actuator.biasprm)
    if (
        actuator.trntype == mujoco.mjtTrn.mjTRN_JOINT
        and actuator.gaintype == mujoco.mjtGain.mjGAIN_FIXED
        and actuator.biastype == mujoco.mjtBias.mjBIAS_AFFINE
        and actuator.dyntype == mujoco.mjtDyn.mjDYN_NONE
        and gain[0] > 0
        and np.isclose(bias[1], -gain[0])
        and bias[0] == 0
    ):
        return float(gain[0]), float(-bias[2])
    return None


def _actuators(path: Path, spec: mujoco.MjSpec, robot: RobotSpec, keep: bool) -> None:
    """Replace every actuator by the leg servos, in ``leg_joints`` order (the policy's action order)."""
    legs = robot.leg_joints
    kept: dict[str, tuple[float, float, np.ndarray, mujoco.mjtLimited]] = {}  # kp, kd, force range, its limit flag
    if keep:
        for actuator in spec.actuators:
            if actuator.target in legs:
                servo = _servo_params(actuator)
                if servo is None:
                    raise ModelFileError(
                        f"model file {path}: actuator {actuator.name or actuator.target} on {actuator.target} is not "
                        "a position servo, so it cannot be kept (the policy sends joint targets); drop the flag "
                        "to use the policy's PD servos"
                    )
                if actuator.target in kept:
                    raise ModelFileError(f"model file {path}: leg joint {actuator.target} has more than one actuator")
                force = np.asarray(actuator.forcerange, dtype=np.float64).copy()
                kept[actuator.target] = (*servo, force, actuator.forcelimited)
        missing = [j for j in legs if j not in kept]
        if missing:
            raise ModelFileError(f"model file {path}: no actuator to keep on leg joint(s) {', '.join(missing)}")
    # each leg joint's torque limit, as the file wrote it (autolimits resolve "auto" as for the original): a motor's
    # limit stays whoever's gains drive it
    limits = {}
    for actuator in spec.actuators:
        if actuator.target in legs and actuator.target not in limits:
            limits[actuator.target] = (actuator.forcelimited, np.asarray(actuator.forcerange, dtype=np.float64).copy())
    for actuator in list(spec.actuators):
        spec.delete(actuator)
    for i, joint in enumerate(legs):
        servo = spec.add_actuator(name=joint, target=joint, trntype=mujoco.mjtTrn.mjTRN_JOINT)
        gain, damping = kept[joint][:2] if keep else (float(robot.kp[i]), float(robot.kd[i]))
        servo.set_to_position(kp=gain, kv=damping)
        # without a limit of its own, none: a default class's forcelimited would otherwise meet a zero range
        servo.forcelimited, servo.forcerange = limits.get(joint, (mujoco.mjtLimited.mjLIMITED_FALSE, np.zeros(2)))


def _foot_geoms(model: mujoco.MjModel, foot_body: int) -> np.ndarray:
    """Ids of the collision geoms of ``foot_body``."""
    geoms = np.flatnonzero(model.geom_bodyid == foot_body)
    return geoms[(model.geom_contype[geoms] != 0) | (model.geom_conaffinity[geoms] != 0)]


def _sole_in_body(model: mujoco.MjModel, data: mujoco.MjData, foot_body: int) -> tuple[np.ndarray, int]:
    """The centre of the bottom of the foot's collision geoms, in the foot body's frame, and the lowest geom."""
    geoms = _foot_geoms(model, foot_body)
    if not len(geoms):
        raise ValueError("no collision geometry")
    rot, origin = data.xmat[foot_body].reshape(3, 3), data.xpos[foot_body]
    corners, lowest = [], []
    signs = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)])
    for g in geoms:
        centre, half = model.geom_aabb[g, :3], model.geom_aabb[g, 3:]
        world = data.geom_xpos[g] + (signs * half + centre) @ data.geom_xmat[g].reshape(3, 3).T
        local = (world - origin) @ rot
        corners.append(local)
        lowest.append(world[:, 2].min())
    points = np.concatenate(corners)
    low, high = points.min(axis=0), points.max(axis=0)
    return np.array([(low[0] + high[0]) / 2, (low[1] + high[1]) / 2, low[2]]), int(geoms[int(np.argmin(lowest))])


def _floor(path: Path, spec: mujoco.MjSpec, robot: RobotSpec, log: Callable[[str], None]) -> None:
    """Name the world's ground plane ``robot.floor_geom``, adding one at z = 0 if there is none."""
    planes = [g for g in spec.worldbody.geoms if g.type == mujoco.mjtGeom.mjGEOM_PLANE]
    if not planes:
        log(f"note: model file {path} has no ground plane; a floor was added at z = 0")
        spec.worldbody.add_geom(name=robot.floor_geom, type=mujoco.mjtGeom.mjGEOM_PLANE, size=[0, 0, 0.05])
    elif spec.geom(robot.floor_geom) is None:
        planes[0].name = robot.floor_geom


def _compile_unfused(path: Path, spec: mujoco.MjSpec, robot: RobotSpec) -> mujoco.MjModel:
    """The model with every link still its own body (what the geometry-dependent parts measure), legs in order."""
    spec.compiler.fusestatic = False
    try:
        model = spec.compile()
    except ValueError as err:  # e.g. a mesh file that is not there
        raise ModelFileError(f"model file {path} does not compile ({_first_line(err)})") from None
    names = [model.joint(i).name for i in range(model.njnt)]
    if names[1:] != list(robot.leg_joints):
        raise ModelFileError(
            f"model file {path}: the leg joints come in the order {', '.join(names[1:])} in the body tree; the "
            f"policy needs {', '.join(robot.leg_joints)}"
        )
    return model


def _add_soles_and_foot_geoms(
    path: Path, spec: mujoco.MjSpec, model: mujoco.MjModel, data: mujoco.MjData, robot: RobotSpec
) -> list[mujoco.MjsBody]:
    """The sole sites and foot geoms of the spec, where the file has none; returns the (right, left) foot bodies."""
    feet = [_body_of(spec, leg[-1]) for leg in robot.legs]
    for foot, site, geom_name in zip(feet, robot.sole_sites, robot.foot_geoms, strict=True):
        try:
            sole, lowest = _sole_in_body(model, data, model.body(foot.name).id)
        except ValueError:
            raise ModelFileError(f"model file {path}: foot body {foot.name} has no collision geometry") from None
        if spec.site(site) is None:
            foot.add_site(name=site, pos=sole, size=_SITE_SIZE)
        if spec.geom(geom_name) is None:
            target = model.geom(lowest).name
            element = spec.geom(target) if target else None
            if element is None:  # an unnamed geom: find it by position in its body
                index = lowest - model.body_geomadr[model.body(foot.name).id]
                element = foot.geoms[index]
            element.name = geom_name
    return feet


def _add_imu_and_head(
    spec: mujoco.MjSpec, model: mujoco.MjModel, data: mujoco.MjData, robot: RobotSpec, pelvis: mujoco.MjsBody
) -> None:
    """The IMU site on the pelvis and the head site on the highest upper-body link, where the file has none."""
    if spec.site(robot.imu_site) is None:
        pelvis.add_site(name=robot.imu_site, size=_SITE_SIZE)
    if spec.site(robot.head_site) is None:
        root = model.body(robot.pelvis).id
        legs = {model.body(_body_of(spec, j).name).id for j in robot.leg_joints}
        upper = [b for b in range(model.nbody) if b not in (0, root) and not _in_subtree(model, b, legs)]
        top = max(upper, key=lambda b: data.xpos[b, 2]) if upper else root
        spec.body(model.body(top).name).add_site(name=robot.head_site, size=_SITE_SIZE)


def _set_keyframe(spec: mujoco.MjSpec, robot: RobotSpec) -> None:
    """The keyframe ``robot.keyframe``: the nominal pose, its servo targets, the lower sole on the ground."""
    model = spec.compile()
    data = mujoco.MjData(model)
    qpos = np.zeros(model.nq)
    qpos[3], qpos[robot.qpos_joints] = 1.0, robot.nominal_pose
    data.qpos[:] = qpos
    mujoco.mj_kinematics(model, data)
    qpos[2] = -min(data.site_xpos[model.site(s).id, 2] for s in robot.sole_sites)  # soles on the ground (z = 0)
    key = spec.key(robot.keyframe) or spec.add_key(name=robot.keyframe)
    key.qpos, key.qvel, key.act, key.ctrl = qpos.tolist(), [], [], robot.nominal_pose.tolist()
    key.time = 0.0


def adapt_spec(
    path: str | Path,
    robot: RobotSpec,
    physics_dt: float,
    keep_actuators: bool = False,
    lock_pose: dict[str, float] | None = None,
    log: Callable[[str], None] = print,
) -> mujoco.MjSpec:
    """The adapted ``MjSpec`` of the MJCF at ``path``, a description of ``robot`` (see the module docstring).

    Args:
        robot: The robot's spec: its names, leg joints, PD gains (of the leg servos) and poses.
        physics_dt: Timestep (s) the servos and the physics run at.
        keep_actuators: Keep the file's leg actuators (position servos) instead of the spec's gains.
        lock_pose: Angle (rad) or offset (m) of each other joint, by name (default ``robot.locked_pose``).
        log: Where the note of an added floor goes.

    Raises:
        ModelFileError: No such file, not MJCF, a leg joint missing, not exactly one free joint, leg joints out of
            order, a foot without collision geometry, an actuator that cannot be kept.
    """
    path = Path(path)
    spec = _read(path)
    _check_leg_joints(path, spec, robot)
    pelvis = _pelvis(path, spec, robot)
    _lock_other_joints(path, spec, robot, lock_pose)
    _drop_sensors_and_poses(spec, robot)
    _actuators(path, spec, robot, keep_actuators)
    spec.option.timestep = physics_dt
    _floor(path, spec, robot, log)

    model = _compile_unfused(path, spec, robot)
    data = mujoco.MjData(model)
    mujoco.mj_kinematics(model, data)
    feet = _add_soles_and_foot_geoms(path, spec, model, data, robot)
    _add_imu_and_head(spec, model, data, robot, pelvis)
    _add_sensors(spec, robot, feet)

    spec.compiler.fusestatic = True  # locked links merge into the bodies they ride on: same dynamics, cheaper
    _set_keyframe(spec, robot)
    return spec


def _in_subtree(model: mujoco.MjModel, body: int, roots: set[int]) -> bool:
    while body != 0:
        if body in roots:
            return True
        body = int(model.body_parentid[body])
    return False


def _add_sensors(spec: mujoco.MjSpec, robot: RobotSpec, feet: list[mujoco.MjsBody]) -> None:
    """The spec's sensors, by its names (``robot.sensors``), in our model's order."""
    site, xbody, body = mujoco.mjtObj.mjOBJ_SITE, mujoco.mjtObj.mjOBJ_XBODY, mujoco.mjtObj.mjOBJ_BODY
    sensor, names = mujoco.mjtSensor, robot.sensors
    spec.add_sensor(name=names.imu_quat, type=sensor.mjSENS_FRAMEQUAT, objtype=site, objname=robot.imu_site)
    spec.add_sensor(name=names.imu_gyro, type=sensor.mjSENS_GYRO, objtype=site, objname=robot.imu_site)
    for name, sole in zip(names.sole_pos, robot.sole_sites, strict=True):
        spec.add_sensor(name=name, type=sensor.mjSENS_FRAMEPOS, objtype=site, objname=sole)
    for name, foot in zip(names.foot_vel, feet, strict=True):
        spec.add_sensor(name=name, type=sensor.mjSENS_FRAMELINVEL, objtype=xbody, objname=foot.name)
    spec.add_sensor(name=names.head_pos, type=sensor.mjSENS_FRAMEPOS, objtype=site, objname=robot.head_site)
    found, force = (
        (1 << int(mujoco.mjtConDataField.mjCONDATA_FOUND)),
        (1 << int(mujoco.mjtConDataField.mjCONDATA_FORCE)),
    )
    netforce = 3  # the contact sensor's reduce="netforce"
    for name, foot in zip(names.foot_grf, feet, strict=True):
        spec.add_sensor(
            name=name,
            type=sensor.mjSENS_CONTACT,
            objtype=body,
            objname=foot.name,
            reftype=body,
            refname="world",
            intprm=[found | force, netforce, 1],
        )
    hips = [_body_of(spec, leg[0]).name for leg in robot.legs]
    spec.add_sensor(
        name=names.leg_leg,
        type=sensor.mjSENS_CONTACT,
        objtype=mujoco.mjtObj.mjOBJ_XBODY,
        objname=hips[0],
        reftype=mujoco.mjtObj.mjOBJ_XBODY,
        refname=hips[1],
        intprm=[found, 0, 1],
    )
