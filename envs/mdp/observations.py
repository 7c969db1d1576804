"""Observation layout (one table per robot) and the frame conversions it needs, vectorized over envs.

``observation_table(robot)`` is the one home of the layout: each ``ObsBlock`` is a run of values with its token,
fixed normalization, noise and left-right mirror, the joint blocks sized and named from the robot's spec.
``observation_layout(robot)`` derives everything else from it, once per spec: the names, the dims and token
split, the noise, the normalization constants of ``humam_legged.models.normalization``, the mirror permutation
of ``humam_legged.rl.symmetry``, the policy observation itself and the documented tables (``markdown_table``).
Nothing is built at import.

The ``policy`` group holds 15 + 2 J values per env for J leg joints (JVRC-1: 39, H1: 35): the robot token
(roll, pitch, angular velocity, joint positions and velocities) then the external token (10: two footstep
targets in the pelvis frame and the gait clock). With ``critic_privileged`` the ``critic`` group appends 9
privileged values.
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from typing import Literal

import numpy as np

from envs.config import GaitConfig, SimConfig
from envs.robot.spec import (
    DEFAULT_ROBOT,
    QPOS_PELVIS_POS,
    QPOS_PELVIS_QUAT,
    QVEL_PELVIS_ANG,
    RobotSpec,
    load_robot,
)
from envs.task.gait import cycle_length

Token = Literal["robot", "external", "privileged"]
TOKENS: tuple[Token, ...] = ("robot", "external", "privileged")


@dataclass(frozen=True)
class ObsBlock:
    """A run of consecutive observation values with one meaning: one row of the README table.

    Attributes:
        key: Identifier, used by ``policy_observation`` to place its part and by ``OBS_SLICES``.
        names: Value names, in layout order.
        token: ``"robot"`` or ``"external"`` (the policy observation) or ``"privileged"`` (critic extras).
        meaning: README description.
        units: README units of the raw values.
        mean: Per value, the fixed normalization mean (raw units); the network sees ``(x - mean) / std``.
        std: Fixed normalization std (raw units), the same for every value of the block.
        noise_std: Std of the Gaussian observation noise at ``obs_noise_scale = 1`` (raw units); 0 = exact.
        mirror_sign: Per value, +1 or -1: the left-right mirror of value ``i`` is
            ``mirror_sign[i] * value[mirror_of[i]]``.
        mirror_of: Per value, the name of the value it is mirrored from (its own name unless left and right
            swap). The relation must be symmetric so that the mirror is an involution.
        label: README name cell; empty lists the names.
        mean_text: README mean cell where the mean differs between the values of the block.
    """

    key: str
    names: tuple[str, ...]
    token: Token
    meaning: str
    units: str
    mean: tuple[float, ...]
    std: float
    noise_std: float
    mirror_sign: tuple[float, ...]
    mirror_of: tuple[str, ...]
    label: str = ""
    mean_text: str = ""

    def __post_init__(self) -> None:
        n = len(self.names)
        if not (len(self.mean) == len(self.mirror_sign) == len(self.mirror_of) == n):
            raise ValueError(f"block {self.key!r}: mean, mirror_sign and mirror_of need {n} entries each")
        if self.token not in TOKENS or self.std <= 0 or self.noise_std < 0:
            raise ValueError(f"block {self.key!r}: bad token, std or noise_std")
        if any(s not in (1.0, -1.0) for s in self.mirror_sign):
            raise ValueError(f"block {self.key!r}: mirror signs must be +1 or -1")

    @property
    def size(self) -> int:
        """Number of values in the block."""
        return len(self.names)


def _block(
    key: str,
    names: tuple[str, ...],
    token: Token,
    meaning: str,
    units: str,
    *,
    std: float,
    mean: float | tuple[float, ...] = 0.0,
    noise_std: float = 0.0,
    negate: tuple[str, ...] = (),
    mirror_of: tuple[str, ...] | None = None,
    label: str = "",
    mean_text: str = "",
) -> ObsBlock:
    """``ObsBlock`` with a scalar mean broadcast and the mirror given as the names it negates."""
    return ObsBlock(
        key=key,
        names=names,
        token=token,
        meaning=meaning,
        units=units,
        mean=(float(mean),) * len(names) if isinstance(mean, (int, float)) else tuple(float(m) for m in mean),
        std=std,
        noise_std=noise_std,
        mirror_sign=tuple(-1.0 if n in negate else 1.0 for n in names),
        mirror_of=names if mirror_of is None else mirror_of,
        label=label,
        mean_text=mean_text,
    )


def _target_block(key: str, prefix: str, meaning: str) -> ObsBlock:
    names = tuple(f"{prefix}_{c}" for c in ("x", "y", "z", "yaw"))
    return _block(key, names, "external", meaning, "m, rad", std=1.0, negate=(f"{prefix}_y", f"{prefix}_yaw"))


def _joint_block(
    robot: RobotSpec, key: str, prefix: str, meaning: str, units: str, **kwargs: float | tuple[float, ...] | str
) -> ObsBlock:
    """The block of one value per leg joint: the sagittal (x-z) mirror swaps the legs and flips every joint whose
    axis lies in the mirror plane (the spec's mirror)."""
    joints = robot.leg_joints
    lateral = tuple(j for j, sign in zip(joints, robot.mirror_sign, strict=True) if sign < 0)
    return _block(
        key,
        tuple(f"{prefix}_{j}" for j in joints),
        "robot",
        meaning,
        units,
        negate=tuple(f"{prefix}_{j}" for j in lateral),
        mirror_of=tuple(f"{prefix}_{joints[i]}" for i in robot.mirror_index),
        label=f"`{prefix}_<joint>`",
        **kwargs,
    )


def observation_table(robot: RobotSpec) -> tuple[ObsBlock, ...]:
    """The observation table of ``robot``: its joints name the q / qd values, its spec gives their mirror and the
    nominal pose (the joint-position mean) and its standing height (the privileged height's mean).

    Normalization constants are the reference's (LearningHumanoidWalking); targets and clock are already O(1).
    """
    cycle = cycle_length(GaitConfig(), SimConfig().control_dt)
    clock_meaning = (
        f"sin, cos of 2π·phase/{cycle} ({cycle}-step gait cycle, {cycle * SimConfig().control_dt:g} s); "
        "the mirror moves it half a period on"
    )
    # Each entry: key, names, token, meaning, units; then normalization, noise and mirror.
    return (
        _block("orientation", ("roll", "pitch"), "robot",
               "pelvis orientation (static xyz Euler; yaw dropped)", "rad",
               std=0.2, noise_std=0.01, negate=("roll",)),
        _block("ang_vel", ("ang_vel_x", "ang_vel_y", "ang_vel_z"), "robot",
               "pelvis angular velocity in the pelvis frame", "rad/s",
               std=1.0, noise_std=0.05, negate=("ang_vel_x", "ang_vel_z")),
        _joint_block(robot, "joint_pos", "q",
                     f"joint positions, order {', '.join(robot.legs[0])}, then the left leg's", "rad",
                     mean=tuple(robot.nominal_pose), mean_text="nominal pose", std=0.5, noise_std=0.005),
        _joint_block(robot, "joint_vel", "qd",
                     "joint velocities, same order", "rad/s",
                     std=4.0, noise_std=0.1),
        _target_block("target_1", "t1", "current footstep target in the pelvis frame (full 3-D pelvis pose)"),
        _target_block("target_2", "t2", "next footstep target in the pelvis frame"),
        # the mirror swaps which foot swings first: half a period on, which negates sin and cos
        _block("clock", ("clock_sin", "clock_cos"), "external",
               clock_meaning, "–",
               std=1.0, negate=("clock_sin", "clock_cos")),
        _block("lin_vel", ("lin_vel_x", "lin_vel_y", "lin_vel_z"), "privileged",
               "pelvis linear velocity in the pelvis frame", "m/s",
               std=0.5, negate=("lin_vel_y",)),
        # the robot's standing height (JVRC-1: 0.80 m at half-sitting)
        _block("pelvis_height", ("pelvis_height",), "privileged",
               "pelvis height above the lower sole", "m",
               mean=robot.standing_height, std=0.05),
        # half the weight on each foot in double support
        _block("grf", ("grf_right", "grf_left"), "privileged",
               "ground-reaction force of each foot over m·g", "–",
               mean=0.5, std=0.5, mirror_of=("grf_left", "grf_right")),
        # randomized in 0.6-1.2
        _block("friction", ("friction",), "privileged",
               "ground friction coefficient", "–",
               mean=0.9, std=0.2),
        # at most 40 N (``domain_rand.push_force``)
        _block("push", ("push_x", "push_y"), "privileged",
               "push force on the pelvis in the world frame over 100 N", "–",
               std=0.2, negate=("push_y",)),
    )  # fmt: skip


def _frozen(values: list[float] | list[int]) -> np.ndarray:
    out = np.array(values)
    out.setflags(write=False)  # shared constants: an in-place edit would change every user
    return out


@dataclass(frozen=True, eq=False)
class ObservationLayout:
    """Everything derived from one robot's observation table, built once per robot (``observation_layout``).

    Attributes:
        robot: The robot's spec.
        table: Its ``ObsBlock`` rows, in layout order.
        all_names: Every value in layout order: the policy observation then the privileged critic extras
            (JVRC-1: 48).
        obs_names: The policy observation (JVRC-1: 39; 15 + 2 per leg joint), also the critic's without
            ``critic_privileged``.
        privileged_names: Critic extras appended with ``critic_privileged`` (9).
        block_slices, token_slices: Index range of each block (by ``key``) and of each token in ``all_names``
            (JVRC-1: robot 0:29, external 29:39).
        normalization_mean, normalization_std: Fixed normalization over ``all_names``; the network sees
            ``(x - mean) / std``.
        noise_std: Per policy value, the observation-noise std at ``obs_noise_scale = 1`` (raw units).
        mirror_index, mirror_sign: The left-right mirror of ``x`` over ``all_names`` is
            ``mirror_sign * x[..., mirror_index]``.
    """

    robot: RobotSpec
    table: tuple[ObsBlock, ...]
    all_names: tuple[str, ...]
    obs_names: tuple[str, ...]
    privileged_names: tuple[str, ...]
    block_slices: dict[str, slice]
    token_slices: dict[Token, slice]
    normalization_mean: np.ndarray
    normalization_std: np.ndarray
    noise_std: np.ndarray
    mirror_index: np.ndarray
    mirror_sign: np.ndarray

    @property
    def num_obs(self) -> int:
        """Width of the policy observation."""
        return len(self.obs_names)

    @property
    def num_privileged(self) -> int:
        """Width of the privileged critic extras."""
        return len(self.privileged_names)

    @property
    def robot_state_dim(self) -> int:
        """Width of the robot token (5 + 2 per leg joint)."""
        return self.token_slices["robot"].stop - self.token_slices["robot"].start

    @property
    def external_state_dim(self) -> int:
        """Width of the external token (10)."""
        return self.token_slices["external"].stop - self.token_slices["external"].start

    def in_table_order(self, parts: dict[str, np.ndarray], tokens: tuple[Token, ...]) -> np.ndarray:
        """Concatenate per-block values ``{block key: (n, size)}`` of ``tokens`` in table order: the table fixes
        the order, so env, deployment and the normalization constants cannot disagree."""
        return np.concatenate([parts[b.key] for b in self.table if b.token in tokens], axis=1)

    def policy_observation(
        self,
        qpos: np.ndarray,
        qvel: np.ndarray,
        targets: np.ndarray,
        phase: np.ndarray,
        cycle: int,
        standing: np.ndarray,
    ) -> np.ndarray:
        """The policy observation (without noise), the one definition shared by env and deployment.

        Args:
            qpos: (n, 7 + J) MuJoCo qpos (free joint then the J leg joints).
            qvel: (n, 6 + J) MuJoCo qvel (free-joint angular velocity qvel[3:6] is in the pelvis frame).
            targets: (n, 2, 4) world targets 1 and 2 (x, y, z, yaw).
            phase: (n,) integer gait phase in [0, cycle).
            cycle: Control steps per gait cycle.
            standing: (n,) standing episodes see T1 = T2 = 0.

        Returns:
            (n, num_obs) in the order of ``obs_names``.
        """
        quat = qpos[:, QPOS_PELVIS_QUAT]
        rel = targets_in_frame(qpos[:, QPOS_PELVIS_POS], quat_to_mat(quat), targets)
        rel[standing] = 0.0  # the paper's degenerate standing plan
        angle = 2.0 * np.pi * phase / cycle
        parts = {
            "orientation": roll_pitch(quat),
            "ang_vel": qvel[:, QVEL_PELVIS_ANG],
            "joint_pos": qpos[:, self.robot.qpos_joints],
            "joint_vel": qvel[:, self.robot.qvel_joints],
            "target_1": rel[:, 0],
            "target_2": rel[:, 1],
            "clock": np.stack([np.sin(angle), np.cos(angle)], axis=1),
        }
        return self.in_table_order(parts, ("robot", "external"))

    def markdown_table(self, tokens: tuple[Token, ...] = ("robot", "external")) -> str:
        """The README's observation table for the blocks of ``tokens`` (markdown, one row per block).

        Indices count from the start of ``all_names``; the mirror cell says what the left-right mirror does to
        the block (names without their shared prefix).
        """
        lines = [
            "| index | name | meaning | units | token | mean | std | noise std | mirror |",
            "|---|---|---|---|---|---|---|---|---|",
        ]
        for b in self.table:
            if b.token not in tokens:
                continue
            s = self.block_slices[b.key]
            index = str(s.start) if b.size == 1 else f"{s.start}–{s.stop - 1}"
            name = b.label or ", ".join(f"`{n}`" for n in b.names)
            cells = [index, name, b.meaning, b.units, b.token, _cell_number(b.mean, b.mean_text)]
            cells += [_cell_number((b.std,)), _cell_number((b.noise_std,)), _mirror_cell(b)]
            lines.append("| " + " | ".join(cells) + " |")
        return "\n".join(lines) + "\n"


def _slices(table: tuple[ObsBlock, ...]) -> tuple[dict[str, slice], dict[Token, slice]]:
    blocks, tokens, start = {}, {}, 0
    for b in table:
        blocks[b.key] = slice(start, start + b.size)
        first = tokens.get(b.token, slice(start, start))
        if first.stop != start:
            raise ValueError(f"token {b.token!r} is not contiguous in the observation table")  # the encoder splits
        tokens[b.token] = slice(first.start, start + b.size)
        start += b.size
    if list(tokens) != list(TOKENS):
        raise ValueError(f"observation table tokens must come in the order {TOKENS}")
    return blocks, tokens


def _mirror(table: tuple[ObsBlock, ...], all_names: tuple[str, ...], num_obs: int) -> tuple[np.ndarray, np.ndarray]:
    position = {n: i for i, n in enumerate(all_names)}
    index = np.array([position[m] for b in table for m in b.mirror_of])
    sign = np.array([s for b in table for s in b.mirror_sign])
    if not (np.array_equal(index[index], np.arange(len(index))) and np.array_equal(sign[index], sign)):
        raise ValueError("the observation table's mirror is not an involution")
    if (index[:num_obs] >= num_obs).any():
        raise ValueError("the mirror must keep the policy observation to itself")
    return index, sign


def build_layout(robot: RobotSpec) -> ObservationLayout:
    """The ``ObservationLayout`` of ``robot`` (uncached; ``observation_layout`` caches it)."""
    table = observation_table(robot)

    def names(tokens: tuple[Token, ...]) -> tuple[str, ...]:
        return tuple(n for b in table if b.token in tokens for n in b.names)

    all_names, obs_names = names(TOKENS), names(("robot", "external"))
    block_slices, token_slices = _slices(table)
    index, sign = _mirror(table, all_names, len(obs_names))
    return ObservationLayout(
        robot=robot,
        table=table,
        all_names=all_names,
        obs_names=obs_names,
        privileged_names=names(("privileged",)),
        block_slices=block_slices,
        token_slices=token_slices,
        normalization_mean=_frozen([m for b in table for m in b.mean]),
        normalization_std=_frozen([b.std for b in table for _ in b.names]),
        noise_std=_frozen([b.noise_std for b in table if b.token != "privileged" for _ in b.names]),
        mirror_index=_frozen(index.tolist()),
        mirror_sign=_frozen(sign.tolist()),
    )


_LAYOUTS: dict[int, ObservationLayout] = {}


def observation_layout(robot: RobotSpec | str | os.PathLike | None = None) -> ObservationLayout:
    """The observation layout of ``robot`` (a spec, or a name / folder / spec file for ``load_robot``; None: the
    default robot), built once per spec."""
    spec = robot if isinstance(robot, RobotSpec) else load_robot(robot if robot is not None else DEFAULT_ROBOT)
    layout = _LAYOUTS.get(id(spec))
    if layout is None or layout.robot is not spec:  # the layout holds its spec, so the id cannot be reused
        layout = _LAYOUTS[id(spec)] = build_layout(spec)
    return layout


def _cell_number(values: tuple[float, ...] | list[float], text: str = "") -> str:
    if len(set(values)) > 1:
        return text or ", ".join(f"{v:.4g}" for v in values)
    return f"{values[0]:g}".replace("-", "−")


def _short_names(names: tuple[str, ...]) -> list[str]:
    """Names without the prefix they share up to an underscore (``ang_vel_x`` -> ``x``)."""
    prefix = os.path.commonprefix(names) if len(names) > 1 else ""
    return [n[prefix.rfind("_") + 1 :] for n in names]


def _mirror_cell(block: ObsBlock) -> str:
    n, half = block.size, block.size // 2
    swaps_sides = n % 2 == 0 and all(
        block.mirror_of[i] == block.names[(i + half) % n] and block.mirror_sign[i] == block.mirror_sign[(i + half) % n]
        for i in range(n)
    )
    if swaps_sides:  # right half <-> left half with the same signs: describe one side
        names, signs, words = block.names[:half], block.mirror_sign[:half], ["swap sides"]
    elif block.mirror_of == block.names:
        names, signs, words = block.names, block.mirror_sign, []
    else:  # any other signed permutation: the image of each value
        image = [
            ("−" if s < 0 else "") + m for s, m in zip(block.mirror_sign, _short_names(block.mirror_of), strict=True)
        ]
        return ", ".join(image)
    negated = [m for s, m in zip(signs, _short_names(names), strict=True) if s < 0]
    if negated:
        words.append("negate " + ", ".join(negated))
    return "; ".join(words) or "unchanged"


def roll_pitch(quat: np.ndarray) -> np.ndarray:
    """Roll and pitch (rad) of (w, x, y, z) quaternions, static-xyz Euler convention. (n, 4) -> (n, 2)."""
    w, x, y, z = quat.T
    roll = np.arctan2(2.0 * (w * x + y * z), 1.0 - 2.0 * (x * x + y * y))
    pitch = np.arcsin(np.clip(2.0 * (w * y - z * x), -1.0, 1.0))
    return np.stack([roll, pitch], axis=1)


def quat_to_mat(quat: np.ndarray) -> np.ndarray:
    """Rotation matrices of (w, x, y, z) unit quaternions. (n, 4) -> (n, 3, 3), body-to-world."""
    w, x, y, z = quat.T
    return np.stack(
        [
            np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)], axis=1),
            np.stack([2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)], axis=1),
            np.stack([2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)], axis=1),
        ],
        axis=1,
    )


def targets_in_frame(pelvis_pos: np.ndarray, pelvis_rot: np.ndarray, targets: np.ndarray) -> np.ndarray:
    """World targets (x, y, z, yaw) relative to the full 3-D pelvis pose: T_pelvis^-1 · T_target.

    Args:
        pelvis_pos: (n, 3) world position.
        pelvis_rot: (n, 3, 3) body-to-world rotation.
        targets: (n, m, 4) world targets with yaw-only orientation.

    Returns:
        (n, m, 4): position in the pelvis frame and the yaw of the relative rotation.
    """
    delta = targets[..., :3] - pelvis_pos[:, None, :]
    local = np.einsum("nji,nmj->nmi", pelvis_rot, delta)
    heading = np.stack([np.cos(targets[..., 3]), np.sin(targets[..., 3])], axis=-1)  # target x axis (xy)
    # relative rotation M = R^T Rz(yaw); its yaw is atan2(M[1, 0], M[0, 0])
    m00 = np.einsum("nj,nmj->nm", pelvis_rot[:, :2, 0], heading)
    m10 = np.einsum("nj,nmj->nm", pelvis_rot[:, :2, 1], heading)
    return np.concatenate([local, np.arctan2(m10, m00)[..., None]], axis=-1)
