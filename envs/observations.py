"""Observation layout (one table) and the frame conversions it needs, vectorized over envs.

``OBS_TABLE`` is the one home of the layout: each ``ObsBlock`` is a run of values with its token, fixed
normalization, noise and left-right mirror. Everything else is derived from it here: the names, the dims and
token split, ``NOISE_STD``, the normalization constants of ``humam_legged.models.normalization``, the mirror
permutation of ``humam_legged.rl.symmetry`` and the README's observation tables (``markdown_table``).

The ``policy`` group holds 39 values per env: the robot token (29: roll, pitch, angular velocity, joint
positions and velocities) then the external token (10: two footstep targets in the pelvis frame and the gait
clock). With ``critic_privileged`` the ``critic`` group appends 9 privileged values.
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from typing import Literal

import numpy as np

from envs.config import GaitConfig, SimConfig
from envs.gait import cycle_length
from envs.robot import QPOS_JOINTS, QPOS_PELVIS_POS, QPOS_PELVIS_QUAT, QVEL_JOINTS, QVEL_PELVIS_ANG
from envs.robot_spec import DEFAULT_ROBOT, load_robot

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


# The table is the default robot's: its joints name the q / qd values, its spec gives their mirror (the sagittal
# x-z mirror swaps the legs and flips every joint whose axis lies in the mirror plane) and the nominal pose.
_ROBOT = load_robot(DEFAULT_ROBOT)
_JOINTS = _ROBOT.leg_joints
_JOINT_MIRROR = tuple(_JOINTS[i] for i in _ROBOT.mirror_index)
_LATERAL_JOINTS = tuple(j for j, sign in zip(_JOINTS, _ROBOT.mirror_sign, strict=True) if sign < 0)
_CYCLE = cycle_length(GaitConfig(), SimConfig().control_dt)


def _target_block(key: str, prefix: str, meaning: str) -> ObsBlock:
    names = tuple(f"{prefix}_{c}" for c in ("x", "y", "z", "yaw"))
    return _block(key, names, "external", meaning, "m, rad", std=1.0, negate=(f"{prefix}_y", f"{prefix}_yaw"))


def _joint_block(
    key: str, prefix: str, meaning: str, units: str, **kwargs: float | tuple[float, ...] | str
) -> ObsBlock:
    return _block(
        key,
        tuple(f"{prefix}_{j}" for j in _JOINTS),
        "robot",
        meaning,
        units,
        negate=tuple(f"{prefix}_{j}" for j in _LATERAL_JOINTS),
        mirror_of=tuple(f"{prefix}_{j}" for j in _JOINT_MIRROR),
        label=f"`{prefix}_<joint>`",
        **kwargs,
    )


_CLOCK_MEANING = (
    f"sin, cos of 2π·phase/{_CYCLE} ({_CYCLE}-step gait cycle, {_CYCLE * SimConfig().control_dt:g} s); "
    "the mirror moves it half a period on"
)

# Normalization constants are the reference's (LearningHumanoidWalking); targets and clock are already O(1).
# Each entry: key, names, token, meaning, units; then normalization, noise and mirror.
OBS_TABLE: tuple[ObsBlock, ...] = (
    _block("orientation", ("roll", "pitch"), "robot",
           "pelvis orientation (static xyz Euler; yaw dropped)", "rad",
           std=0.2, noise_std=0.01, negate=("roll",)),
    _block("ang_vel", ("ang_vel_x", "ang_vel_y", "ang_vel_z"), "robot",
           "pelvis angular velocity in the pelvis frame", "rad/s",
           std=1.0, noise_std=0.05, negate=("ang_vel_x", "ang_vel_z")),
    _joint_block("joint_pos", "q",
                 f"joint positions, order {', '.join(_ROBOT.legs[0])}, then L_…", "rad",
                 mean=tuple(_ROBOT.nominal_pose), mean_text="half-sitting pose", std=0.5, noise_std=0.005),
    _joint_block("joint_vel", "qd",
                 "joint velocities, same order", "rad/s",
                 std=4.0, noise_std=0.1),
    _target_block("target_1", "t1", "current footstep target in the pelvis frame (full 3-D pelvis pose)"),
    _target_block("target_2", "t2", "next footstep target in the pelvis frame"),
    # the mirror swaps which foot swings first: half a period on, which negates sin and cos
    _block("clock", ("clock_sin", "clock_cos"), "external",
           _CLOCK_MEANING, "–",
           std=1.0, negate=("clock_sin", "clock_cos")),
    _block("lin_vel", ("lin_vel_x", "lin_vel_y", "lin_vel_z"), "privileged",
           "pelvis linear velocity in the pelvis frame", "m/s",
           std=0.5, negate=("lin_vel_y",)),
    # the robot's standing height: 0.80 m at half-sitting
    _block("pelvis_height", ("pelvis_height",), "privileged",
           "pelvis height above the lower sole", "m",
           mean=_ROBOT.standing_height, std=0.05),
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


def _names(tokens: tuple[Token, ...]) -> tuple[str, ...]:
    return tuple(n for b in OBS_TABLE if b.token in tokens for n in b.names)


ALL_NAMES: tuple[str, ...] = _names(TOKENS)
"""Every value in layout order: the policy observation then the privileged critic extras (48)."""
OBS_NAMES: tuple[str, ...] = _names(("robot", "external"))
"""The policy observation (39), also the critic's without ``critic_privileged``."""
PRIVILEGED_NAMES: tuple[str, ...] = _names(("privileged",))
"""Critic extras appended with ``critic_privileged`` (9)."""
NUM_OBS = len(OBS_NAMES)  # 39
NUM_PRIVILEGED = len(PRIVILEGED_NAMES)  # 9
ROBOT_STATE_DIM = len(_names(("robot",)))  # 29
EXTERNAL_STATE_DIM = len(_names(("external",)))  # 10


def _slices() -> tuple[dict[str, slice], dict[Token, slice]]:
    blocks, tokens, start = {}, {}, 0
    for b in OBS_TABLE:
        blocks[b.key] = slice(start, start + b.size)
        first = tokens.get(b.token, slice(start, start))
        if first.stop != start:
            raise ValueError(f"token {b.token!r} is not contiguous in OBS_TABLE")  # the encoder splits by range
        tokens[b.token] = slice(first.start, start + b.size)
        start += b.size
    if list(tokens) != list(TOKENS):
        raise ValueError(f"OBS_TABLE tokens must come in the order {TOKENS}")
    return blocks, tokens


OBS_SLICES, TOKEN_SLICES = _slices()
"""Index range of each block (by ``key``) and of each token in ``ALL_NAMES``: robot 0:29, external 29:39."""

NORMALIZATION_MEAN = np.array([m for b in OBS_TABLE for m in b.mean])
"""(48,) fixed normalization mean over ``ALL_NAMES``; the policy observation uses the first 39."""
NORMALIZATION_STD = np.array([b.std for b in OBS_TABLE for _ in b.names])
"""(48,) fixed normalization std over ``ALL_NAMES``."""
NOISE_STD = np.array([b.noise_std for b in OBS_TABLE if b.token != "privileged" for _ in b.names])
"""(39,) observation-noise std per policy value (rad, rad/s) at ``obs_noise_scale = 1``; targets and clock exact."""


def _mirror() -> tuple[np.ndarray, np.ndarray]:
    position = {n: i for i, n in enumerate(ALL_NAMES)}
    index = np.array([position[m] for b in OBS_TABLE for m in b.mirror_of])
    sign = np.array([s for b in OBS_TABLE for s in b.mirror_sign])
    if not (np.array_equal(index[index], np.arange(len(index))) and np.array_equal(sign[index], sign)):
        raise ValueError("OBS_TABLE's mirror is not an involution")
    if (index[:NUM_OBS] >= NUM_OBS).any():
        raise ValueError("the mirror must keep the policy observation to itself")
    return index, sign


MIRROR_INDEX, MIRROR_SIGN = _mirror()
"""(48,) each: the left-right mirror of ``x`` over ``ALL_NAMES`` is ``MIRROR_SIGN * x[..., MIRROR_INDEX]``."""

for _constant in (NORMALIZATION_MEAN, NORMALIZATION_STD, NOISE_STD, MIRROR_INDEX, MIRROR_SIGN):
    _constant.setflags(write=False)  # shared module constants: an in-place edit would change every user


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


def markdown_table(tokens: tuple[Token, ...] = ("robot", "external")) -> str:
    """The README's observation table for the blocks of ``tokens`` (markdown, one row per block).

    Indices count from the start of ``ALL_NAMES``; the mirror cell says what the left-right mirror does to
    the block (names without their shared prefix).
    """
    lines = [
        "| index | name | meaning | units | token | mean | std | noise std | mirror |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for b in OBS_TABLE:
        if b.token not in tokens:
            continue
        s = OBS_SLICES[b.key]
        index = str(s.start) if b.size == 1 else f"{s.start}–{s.stop - 1}"
        name = b.label or ", ".join(f"`{n}`" for n in b.names)
        cells = [index, name, b.meaning, b.units, b.token, _cell_number(b.mean, b.mean_text)]
        cells += [_cell_number((b.std,)), _cell_number((b.noise_std,)), _mirror_cell(b)]
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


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


def policy_observation(
    qpos: np.ndarray,
    qvel: np.ndarray,
    targets: np.ndarray,
    phase: np.ndarray,
    cycle: int,
    standing: np.ndarray,
) -> np.ndarray:
    """The 39-value policy observation (without noise), the one definition shared by env and deployment.

    Args:
        qpos: (n, 7 + NUM_JOINTS) MuJoCo qpos (free joint then the leg joints).
        qvel: (n, 6 + NUM_JOINTS) MuJoCo qvel (free-joint angular velocity qvel[3:6] is in the pelvis frame).
        targets: (n, 2, 4) world targets 1 and 2 (x, y, z, yaw).
        phase: (n,) integer gait phase in [0, cycle).
        cycle: Control steps per gait cycle.
        standing: (n,) standing episodes see T1 = T2 = 0.

    Returns:
        (n, 39) in the order of ``OBS_NAMES``.
    """
    quat = qpos[:, QPOS_PELVIS_QUAT]
    rel = targets_in_frame(qpos[:, QPOS_PELVIS_POS], quat_to_mat(quat), targets)
    rel[standing] = 0.0  # the paper's degenerate standing plan
    angle = 2.0 * np.pi * phase / cycle
    parts = {
        "orientation": roll_pitch(quat),
        "ang_vel": qvel[:, QVEL_PELVIS_ANG],
        "joint_pos": qpos[:, QPOS_JOINTS],
        "joint_vel": qvel[:, QVEL_JOINTS],
        "target_1": rel[:, 0],
        "target_2": rel[:, 1],
        "clock": np.stack([np.sin(angle), np.cos(angle)], axis=1),
    }
    return in_table_order(parts, ("robot", "external"))


def in_table_order(parts: dict[str, np.ndarray], tokens: tuple[Token, ...]) -> np.ndarray:
    """Concatenate per-block values ``{block key: (n, size)}`` of ``tokens`` in ``OBS_TABLE`` order: the table fixes
    the order, so env, deployment and the normalization constants cannot disagree."""
    return np.concatenate([parts[b.key] for b in OBS_TABLE if b.token in tokens], axis=1)
