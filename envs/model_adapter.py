"""Another MJCF description of JVRC-1, adapted with ``MjSpec`` to the interface our env and policies expect.

The user's file is never edited; the adapted copy has, by name, what ``envs.task`` and the env read:

* the pelvis body ``PELVIS_S`` with a free joint (the body holding the model's free joint is renamed if needed);
* the 12 leg joints of ``envs.robot.LEG_JOINTS``, matched by name and in that order in ``qpos``;
* every other joint *locked*: its child body turned by the joint's lock angle about the joint's axis and anchor
  (``UPPER_BODY_POSE`` by default: our half-sitting upper body), the joint then removed, so each link keeps its
  mass and inertia at that pose and the upper body rides on the pelvis as in our own model;
* 12 position servos on the leg joints, in ``LEG_JOINTS`` order, with the policy's PD gains (kp, kd) run at the
  policy's physics rate; with ``keep_actuators`` the file's own actuators on the leg joints instead, which must
  be position servos (the policy sends joint targets);
* the sites ``imu``, ``R_SOLE``, ``L_SOLE`` (the centre of the bottom of each foot's collision geometry at the
  zero pose) and ``head`` (the highest upper-body link), where the file has none;
* the sensors of our own model under their names (the file's sensors are dropped); foot forces count every
  contact of the foot link with the world;
* a ground plane ``floor`` if no plane is attached to the world (a one-line note is printed), geoms ``R_FOOT``
  and ``L_FOOT`` (the lowest collision geom of each foot, for the friction randomization), and the keyframe
  ``half_sitting`` with the soles resting on the ground.

The file's own solver, integrator, contact settings, armature, damping and collision filtering are kept: that is
the point of running a policy on another description. Only the timestep is set to the policy's physics rate.
"""

from __future__ import annotations

from pathlib import Path

import mujoco
import numpy as np

from envs.robot import HALF_SITTING, LEG_JOINTS, NUM_JOINTS

UPPER_BODY_POSE: dict[str, float] = {  # rad; every other non-leg joint is locked at 0
    "R_SHOULDER_P": -0.052, "R_SHOULDER_R": -0.17, "R_ELBOW_P": -0.524,
    "L_SHOULDER_P": -0.052, "L_SHOULDER_R": 0.17, "L_ELBOW_P": -0.524,
}  # fmt: skip
"""The arm pose our own model welds its arms at (the reference's fixed arms), by the reference's joint names."""

PELVIS = "PELVIS_S"
SOLE_SITES = ("R_SOLE", "L_SOLE")
FOOT_GEOMS = ("R_FOOT", "L_FOOT")
SENSOR_NAMES = (
    "imu_quat", "imu_gyro", "R_sole_pos", "L_sole_pos", "R_ankle_vel", "L_ankle_vel", "head_pos",
    "R_foot_grf", "L_foot_grf", "leg_leg",
)  # fmt: skip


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


def _check_leg_joints(path: Path, spec: mujoco.MjSpec) -> None:
    names = {j.name for j in spec.joints}
    missing = [j for j in LEG_JOINTS if j not in names]
    if missing:
        hinges = [j.name for j in spec.joints if j.type == mujoco.mjtJoint.mjJNT_HINGE]
        raise ModelFileError(
            f"model file {path} lacks leg joint(s) {', '.join(missing)} (the policy drives {', '.join(LEG_JOINTS)}; "
            f"the file's hinge joints: {', '.join(hinges) or 'none'})"
        )
    for name in LEG_JOINTS:
        if spec.joint(name).type != mujoco.mjtJoint.mjJNT_HINGE:
            raise ModelFileError(f"model file {path}: leg joint {name} is not a hinge joint")


def _pelvis(path: Path, spec: mujoco.MjSpec) -> mujoco.MjsBody:
    free = [j for j in spec.joints if j.type == mujoco.mjtJoint.mjJNT_FREE]
    if len(free) != 1:
        raise ModelFileError(
            f"model file {path} has {len(free)} free joints; it needs exactly one, on the pelvis (the robot's root)"
        )
    pelvis = free[0].parent
    if pelvis.name != PELVIS and spec.body(PELVIS) is not None:
        raise ModelFileError(f"model file {path}: body {PELVIS} is not the body with the free joint")
    pelvis.name = PELVIS
    return pelvis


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


def _actuators(path: Path, spec: mujoco.MjSpec, kp: np.ndarray, kd: np.ndarray, keep: bool) -> None:
    """Replace every actuator by the 12 leg servos, in ``LEG_JOINTS`` order (the policy's action order)."""
    kept: dict[str, tuple[float, float, np.ndarray, mujoco.mjtLimited]] = {}  # kp, kd, force range, its limit flag
    if keep:
        for actuator in spec.actuators:
            if actuator.target in LEG_JOINTS:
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
        missing = [j for j in LEG_JOINTS if j not in kept]
        if missing:
            raise ModelFileError(f"model file {path}: no actuator to keep on leg joint(s) {', '.join(missing)}")
    for actuator in list(spec.actuators):
        spec.delete(actuator)
    for i, joint in enumerate(LEG_JOINTS):
        servo = spec.add_actuator(name=joint, target=joint, trntype=mujoco.mjtTrn.mjTRN_JOINT)
        gain, damping = kept[joint][:2] if keep else (float(kp[i]), float(kd[i]))
        servo.set_to_position(kp=gain, kv=damping)
        if keep:  # the file's torque limit as it wrote it (autolimits resolve "auto" as for the original)
            servo.forcelimited, servo.forcerange = kept[joint][3], kept[joint][2]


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


def _has_floor(spec: mujoco.MjSpec) -> bool:
    return any(g.type == mujoco.mjtGeom.mjGEOM_PLANE for g in spec.worldbody.geoms)


def adapt_spec(
    path: str | Path,
    kp: np.ndarray,
    kd: np.ndarray,
    physics_dt: float,
    keep_actuators: bool = False,
    lock_pose: dict[str, float] | None = None,
    log=print,
) -> mujoco.MjSpec:
    """The adapted ``MjSpec`` of the MJCF at ``path`` (see the module docstring).

    Args:
        kp, kd: (12,) PD gains (N·m/rad, N·m·s/rad) of the leg servos, in ``LEG_JOINTS`` order.
        physics_dt: Timestep (s) the servos and the physics run at.
        keep_actuators: Keep the file's leg actuators (position servos) instead of the policy's gains.
        lock_pose: Angle (rad) or offset (m) of each other joint, by name (default ``UPPER_BODY_POSE``).
        log: Where the note of an added floor goes.

    Raises:
        ModelFileError: No such file, not MJCF, a leg joint missing, not exactly one free joint, leg joints out of
            order, a foot without collision geometry, an actuator that cannot be kept.
    """
    path = Path(path)
    if not path.is_file():
        raise ModelFileError(f"model file not found: {path}")
    try:
        spec = mujoco.MjSpec.from_file(str(path))
    except Exception as err:  # mujoco raises ValueError with the parser's message for any bad file
        raise ModelFileError(f"model file {path} is not a valid MJCF model ({_first_line(err)})") from None
    _check_leg_joints(path, spec)
    pelvis = _pelvis(path, spec)
    pose = UPPER_BODY_POSE if lock_pose is None else lock_pose
    unknown = sorted(set(pose) - {j.name for j in spec.joints})
    if lock_pose is not None and unknown:
        raise ModelFileError(f"model file {path} has no joint(s) {', '.join(unknown)} to lock")
    for joint in list(spec.joints):
        if joint.name in LEG_JOINTS or joint.type == mujoco.mjtJoint.mjJNT_FREE:
            continue
        _lock_joint(spec, joint.parent, joint, float(pose.get(joint.name, 0.0)))
        spec.delete(joint)
    for group in (spec.equalities, spec.tendons):  # they would refer to locked joints
        for element in list(group):
            spec.delete(element)
    for sensor in list(spec.sensors):
        spec.delete(sensor)
    for key in list(spec.keys):  # the file's poses are of its own joints; ours is set below
        if key.name == "half_sitting":
            key.qpos, key.qvel, key.act, key.ctrl, key.mpos, key.mquat = [], [], [], [], [], []
        else:
            spec.delete(key)
    _actuators(path, spec, np.asarray(kp), np.asarray(kd), keep_actuators)
    spec.option.timestep = physics_dt
    if not _has_floor(spec):
        log(f"note: model file {path} has no ground plane; a floor was added at z = 0")
        spec.worldbody.add_geom(name="floor", type=mujoco.mjtGeom.mjGEOM_PLANE, size=[0, 0, 0.05])
    elif spec.geom("floor") is None:
        next(g for g in spec.worldbody.geoms if g.type == mujoco.mjtGeom.mjGEOM_PLANE).name = "floor"

    # geometry-dependent parts need the compiled model at the zero pose, every link still its own body
    spec.compiler.fusestatic = False
    try:
        model = spec.compile()
    except ValueError as err:  # e.g. a mesh file that is not there
        raise ModelFileError(f"model file {path} does not compile ({_first_line(err)})") from None
    names = [model.joint(i).name for i in range(model.njnt)]
    if names[1:] != list(LEG_JOINTS):
        raise ModelFileError(
            f"model file {path}: the leg joints come in the order {', '.join(names[1:])} in the body tree; the "
            f"policy needs {', '.join(LEG_JOINTS)}"
        )
    data = mujoco.MjData(model)
    mujoco.mj_kinematics(model, data)
    feet = [_body_of(spec, j) for j in ("R_ANKLE_P", "L_ANKLE_P")]
    for foot, site, geom_name in zip(feet, SOLE_SITES, FOOT_GEOMS, strict=True):
        try:
            sole, lowest = _sole_in_body(model, data, model.body(foot.name).id)
        except ValueError:
            raise ModelFileError(f"model file {path}: foot body {foot.name} has no collision geometry") from None
        if spec.site(site) is None:
            foot.add_site(name=site, pos=sole, size=[0.01, 0.01, 0.01])
        if spec.geom(geom_name) is None:
            target = model.geom(lowest).name
            element = spec.geom(target) if target else None
            if element is None:  # an unnamed geom: find it by position in its body
                index = lowest - model.body_geomadr[model.body(foot.name).id]
                element = foot.geoms[index]
            element.name = geom_name
    if spec.site("imu") is None:
        pelvis.add_site(name="imu", size=[0.01, 0.01, 0.01])
    if spec.site("head") is None:
        legs = {model.body(_body_of(spec, j).name).id for j in LEG_JOINTS}
        upper = [
            b for b in range(model.nbody) if b != model.body(PELVIS).id and b != 0 and not _in_subtree(model, b, legs)
        ]
        top = max(upper, key=lambda b: data.xpos[b, 2]) if upper else model.body(PELVIS).id
        spec.body(model.body(top).name).add_site(name="head", size=[0.01, 0.01, 0.01])
    _add_sensors(spec, feet)

    spec.compiler.fusestatic = True  # locked links merge into the bodies they ride on: same dynamics, cheaper
    model = spec.compile()
    data = mujoco.MjData(model)
    qpos = np.zeros(model.nq)
    qpos[3], qpos[7 : 7 + NUM_JOINTS] = 1.0, HALF_SITTING
    data.qpos[:] = qpos
    mujoco.mj_kinematics(model, data)
    sole_z = min(data.site_xpos[model.site(s).id, 2] for s in SOLE_SITES)
    qpos[2] = -sole_z  # soles on the ground (z = 0)
    key = spec.key("half_sitting") or spec.add_key(name="half_sitting")
    key.qpos, key.qvel, key.act, key.ctrl = qpos.tolist(), [], [], HALF_SITTING.tolist()
    key.time = 0.0
    return spec


def _in_subtree(model: mujoco.MjModel, body: int, roots: set[int]) -> bool:
    while body != 0:
        if body in roots:
            return True
        body = int(model.body_parentid[body])
    return False


def _add_sensors(spec: mujoco.MjSpec, feet: list[mujoco.MjsBody]) -> None:
    """Our model's sensors, by name (``SENSOR_NAMES``)."""
    site, xbody, body = mujoco.mjtObj.mjOBJ_SITE, mujoco.mjtObj.mjOBJ_XBODY, mujoco.mjtObj.mjOBJ_BODY
    sensor = mujoco.mjtSensor
    spec.add_sensor(name="imu_quat", type=sensor.mjSENS_FRAMEQUAT, objtype=site, objname="imu")
    spec.add_sensor(name="imu_gyro", type=sensor.mjSENS_GYRO, objtype=site, objname="imu")
    for side in "RL":
        spec.add_sensor(name=f"{side}_sole_pos", type=sensor.mjSENS_FRAMEPOS, objtype=site, objname=f"{side}_SOLE")
    for side, foot in zip("RL", feet, strict=True):
        spec.add_sensor(name=f"{side}_ankle_vel", type=sensor.mjSENS_FRAMELINVEL, objtype=xbody, objname=foot.name)
    spec.add_sensor(name="head_pos", type=sensor.mjSENS_FRAMEPOS, objtype=site, objname="head")
    found, force = (
        (1 << int(mujoco.mjtConDataField.mjCONDATA_FOUND)),
        (1 << int(mujoco.mjtConDataField.mjCONDATA_FORCE)),
    )
    netforce = 3  # the contact sensor's reduce="netforce"
    for side, foot in zip("RL", feet, strict=True):
        spec.add_sensor(
            name=f"{side}_foot_grf",
            type=sensor.mjSENS_CONTACT,
            objtype=body,
            objname=foot.name,
            reftype=body,
            refname="world",
            intprm=[found | force, netforce, 1],
        )
    hips = [_body_of(spec, j).name for j in ("R_HIP_P", "L_HIP_P")]
    spec.add_sensor(
        name="leg_leg",
        type=sensor.mjSENS_CONTACT,
        objtype=mujoco.mjtObj.mjOBJ_XBODY,
        objname=hips[0],
        reftype=mujoco.mjtObj.mjOBJ_XBODY,
        refname=hips[1],
        intprm=[found, 0, 1],
    )
