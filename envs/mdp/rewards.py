"""The HuMam reward terms and their registry, vectorized over envs. Each term is in [0, 1] before weighting.

Definitions follow the LearningHumanoidWalking stepping task, with two changes: the clock scores, which the
reference keeps in [-1, 1], are mapped to [0, 1] by ``(1 + score) / 2`` so every term shares one range; and
the foot-force normalizer uses the robot's own mass (the reference counted static terrain bodies).

``REGISTRY`` is the one list of terms: a term's name, the function that scores it from the step's
``RewardState`` and its default weight. Everything else derives from it: ``TERMS`` (the column order of
``last_terms``, episode sums and the ``Reward/<term>`` logs), the weight fields of ``envs.config.RewardConfig``
(``env.rewards.<term>`` in YAML and ``--set``), the stacking order of ``compute_terms``, the largest step reward
``MAX_STEP_REWARD`` and the README's reward table (``markdown_table``). Adding a term is one ``RewardTerm`` entry
reading the fields of ``RewardState``, which holds the robot's state, the footstep window and the step's torques,
joint velocities and actions (docs/adding_a_reward_term.md works one example through).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:  # envs.config builds RewardConfig's weight fields from REGISTRY, so it imports this module
    from envs.config import EnvConfig, RewardConfig

GRAVITY = 9.81  # m/s²


def _clock_score(clock: np.ndarray, signal: np.ndarray) -> np.ndarray:
    """Mean over both feet of tan(pi/4 · c · s), mapped from [-1, 1] to [0, 1]. Shapes (n, 2) -> (n,)."""
    score = np.tan(np.pi / 4.0 * clock * signal).mean(axis=1)
    return 0.5 * (1.0 + score)


def foot_force(force: np.ndarray, clock: np.ndarray, mass: float) -> np.ndarray:
    """Contact quality: no load on a swinging foot, at least half the body weight on a standing one.

    Args:
        force: (n, 2) magnitude of the net ground-reaction force per foot (N), right then left.
        clock: (n, 2) force clocks in [-1, 1].
        mass: Robot mass (kg).
    """
    half_weight = mass * GRAVITY / 2.0
    normalized = 2.0 * np.minimum(force, half_weight) / half_weight - 1.0
    return _clock_score(clock, normalized)


def foot_velocity(speed: np.ndarray, clock: np.ndarray, saturation: float) -> np.ndarray:
    """Swing smoothness: feet move (>= saturation m/s) when swinging, stay still when standing.

    Args:
        speed: (n, 2) linear speed of each ankle (m/s).
        clock: (n, 2) velocity clocks (the negated force clocks).
        saturation: Speed (m/s) that counts as fully moving.
    """
    normalized = 2.0 * np.minimum(speed, saturation) / saturation - 1.0
    return _clock_score(clock, normalized)


def step(hit_distance: np.ndarray, on_target: np.ndarray, pelvis_xy: np.ndarray, mid_xy: np.ndarray) -> np.ndarray:
    """Foot placement: 0.8 · exp(-d/0.25) while a foot is on target 1, plus 0.2 · exp(-|pelvis - m| / 2).

    Args:
        hit_distance: (n,) 3-D distance of the nearer sole to target 1 (m).
        on_target: (n,) whether that distance is within the target radius on this step.
        pelvis_xy: (n, 2) pelvis position (m).
        mid_xy: (n, 2) midpoint of targets 1 and 2 (m).
    """
    hit = np.where(on_target, np.exp(-hit_distance / 0.25), 0.0)
    progress = np.exp(-np.linalg.norm(pelvis_xy - mid_xy, axis=1) / 2.0)
    return 0.8 * hit + 0.2 * progress


def orientation(pelvis_quat: np.ndarray, target_yaw: np.ndarray) -> np.ndarray:
    """Pelvis upright and facing target 1: exp(-10 (1 - <q_target, q>^2)), q as (w, x, y, z)."""
    # <q_yaw, q> for a yaw-only q_yaw = (cos(y/2), 0, 0, sin(y/2))
    dot = np.cos(target_yaw / 2.0) * pelvis_quat[:, 0] + np.sin(target_yaw / 2.0) * pelvis_quat[:, 3]
    return np.exp(-10.0 * (1.0 - dot**2))


def height(pelvis_height: np.ndarray, target: float, deadzone: float) -> np.ndarray:
    """Body height: exp(-40 err^2), err = |h - target| outside a dead zone. ``pelvis_height`` (n,) in m."""
    err = np.abs(pelvis_height - target)
    err = np.where(err < deadzone, 0.0, err)
    return np.exp(-40.0 * err**2)


def upper_body(head_xy: np.ndarray, pelvis_xy: np.ndarray) -> np.ndarray:
    """Upper-body stability: exp(-10 |head_xy - pelvis_xy|^2)."""
    return np.exp(-10.0 * np.sum((head_xy - pelvis_xy) ** 2, axis=1))


@dataclass(frozen=True)
class RewardState:
    """Everything a reward term may read at one control step: the state after the physics, before any reset.

    Attributes:
        pelvis_pos: (n, 3) pelvis position (m).
        pelvis_quat: (n, 4) pelvis orientation, (w, x, y, z).
        sole: (n, 2, 3) right and left sole centres (m).
        ankle_speed: (n, 2) linear speed of each ankle (m/s).
        grf: (n, 2) magnitude of the net ground-reaction force per foot (N).
        contact: (n, 2) whether each foot touches the ground.
        head: (n, 3) head position (m).
        target_1, target_2: (n, 4) world footstep targets 1 and 2 (x, y, z in m, yaw in rad).
        distance: (n,) 3-D distance of the nearer sole to target 1 (m).
        hit: (n,) a sole is on target 1 this step (and the window does not advance on it).
        force_clock: (n, 2) force clocks in [-1, 1]; the velocity clocks are their negatives.
        mass: Robot mass (kg).
        torque: (n, J) actuator torque of each leg joint (N·m) in the step's last physics step, in the robot
            spec's ``leg_joints`` order.
        joint_vel: (n, J) leg joint velocities (rad/s) at the end of the step.
        action: (n, J) the policy's action of this step (rad, offsets from the nominal pose, before smoothing).
        previous_action: (n, J) its action of the step before (zeros at an episode's first step).

    The last four are filled by the env and by the deploy loop; a ``RewardState`` built by hand may leave them
    None. Arrays may be views of the simulation's buffers, valid while the step's terms are computed.
    """

    pelvis_pos: np.ndarray
    pelvis_quat: np.ndarray
    sole: np.ndarray
    ankle_speed: np.ndarray
    grf: np.ndarray
    contact: np.ndarray
    head: np.ndarray
    target_1: np.ndarray
    target_2: np.ndarray
    distance: np.ndarray
    hit: np.ndarray
    force_clock: np.ndarray
    mass: float
    torque: np.ndarray | None = None
    joint_vel: np.ndarray | None = None
    action: np.ndarray | None = None
    previous_action: np.ndarray | None = None


@dataclass(frozen=True)
class RewardTerm:
    """One registered reward term.

    Attributes:
        name: Identifier: the ``RewardConfig`` weight field, the ``last_terms`` column and ``Reward/<name>``.
        func: ``func(state, cfg) -> (n,)`` unweighted values in [0, 1]; ``cfg`` carries the shared parameters.
        weight: Default weight.
        definition: What the term scores, for the README (see ``markdown_table``).
    """

    name: str
    func: Callable[[RewardState, RewardConfig], np.ndarray]
    weight: float
    definition: str


def _contact_height(s: RewardState) -> np.ndarray:
    """(n,) pelvis height above the lowest sole in contact, or above the ground plane with no contact (m)."""
    z_contact = np.where(s.contact, s.sole[:, :, 2], np.inf).min(axis=1)
    z_contact = np.where(np.isfinite(z_contact), z_contact, 0.0)
    return s.pelvis_pos[:, 2] - z_contact


# The HuMam terms. A definition is the README's text of the term, ``str.format``-ed with the fields of
# ``RewardConfig`` and ``FootstepConfig`` and the robot's ``mass`` (kg) by ``markdown_table``.
REGISTRY: tuple[RewardTerm, ...] = (
    RewardTerm(
        "foot_force",
        lambda s, cfg: foot_force(s.grf, s.force_clock, s.mass),
        0.15,
        "clock score of each foot's ground-reaction force (no load in swing, ≥ m·g/2 in stance), m = {mass:g} kg",
    ),
    RewardTerm(
        "foot_velocity",
        lambda s, cfg: foot_velocity(s.ankle_speed, -s.force_clock, cfg.foot_speed_saturation),
        0.15,
        "clock score of each ankle's speed (≥ {foot_speed_saturation:g} m/s in swing, still in stance)",
    ),
    RewardTerm(
        "step",
        lambda s, cfg: step(s.distance, s.hit, s.pelvis_pos[:, :2], 0.5 * (s.target_1[:, :2] + s.target_2[:, :2])),
        0.45,
        "0.8·exp(−d/0.25) while a sole is within {target_radius:g} m of target 1, "
        "plus 0.2·exp(−‖pelvis − mid(t1, t2)‖/2)",
    ),
    RewardTerm(
        "orientation",
        lambda s, cfg: orientation(s.pelvis_quat, s.target_1[:, 3]),
        0.05,
        "exp(−10 (1 − ⟨q_target, q_pelvis⟩²)), q_target the yaw of target 1",
    ),
    RewardTerm(
        "height",
        lambda s, cfg: height(_contact_height(s), cfg.target_height, cfg.height_deadzone),
        0.05,
        "exp(−40 e²), e = \\|pelvis − lowest foot contact − {target_height:.2f} m\\| outside a {height_deadzone:g} m "
        "dead zone",
    ),
    RewardTerm(
        "upper_body",
        lambda s, cfg: upper_body(s.head[:, :2], s.pelvis_pos[:, :2]),
        0.05,
        "exp(−10 ‖head_xy − pelvis_xy‖²)",
    ),
)
TERMS: tuple[str, ...] = tuple(term.name for term in REGISTRY)
# Every term is at most 1, so with the default weights a step's reward lies in [0, MAX_STEP_REWARD] (0.9). fsum: the
# exactly rounded sum, so that 0.15 + 0.15 + 0.45 + 3 · 0.05 is 0.9 and not 0.9000000000000001.
MAX_STEP_REWARD: float = math.fsum(term.weight for term in REGISTRY)


def compute_terms(state: RewardState, cfg: RewardConfig) -> np.ndarray:
    """Every registered term, unweighted: (n, len(TERMS)) in registry order."""
    return np.stack([term.func(state, cfg) for term in REGISTRY], axis=1)


def weights(cfg: RewardConfig) -> np.ndarray:
    """(len(TERMS),) weights of ``cfg`` in registry order."""
    return np.array([getattr(cfg, name) for name in TERMS], dtype=np.float64)


def markdown_table(cfg: EnvConfig, mass: float) -> str:
    """The README's reward table: one row per registered term, its default weight and its definition with the
    parameters of ``cfg`` (its robot defaults filled in, ``envs.config.with_robot_defaults``) and the robot's
    ``mass`` (kg, ``envs.robot.model.robot_mass`` of its compiled model); ``scripts/readme_tables.py`` prints it."""
    values = {**dataclasses.asdict(cfg.footsteps), **dataclasses.asdict(cfg.rewards), "mass": mass}
    lines = ["| term | weight | definition |", "|---|---|---|"]
    lines += [f"| `{t.name}` | {t.weight:g} | {t.definition.format(**values)} |" for t in REGISTRY]
    return "\n".join(lines) + "\n"
