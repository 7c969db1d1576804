"""Environment configuration: dataclasses, task registry and override handling.

Every field is a plain value so a config round-trips through YAML (``to_dict`` / ``from_dict``).
"""

from __future__ import annotations

import copy
import dataclasses
import math
from dataclasses import dataclass, field
from typing import Any

from envs.choices import check_choice
from envs.mdp import rewards

WALKING_MODES = ("forward", "backward", "lateral", "standing", "curved")


def _robot_default(attribute: str) -> Any:
    """A field whose default, None, stands for the robot spec's ``attribute`` (see ``with_robot_defaults``)."""
    return field(default=None, metadata={"robot": attribute})


@dataclass
class SimConfig:
    """Simulation rates and solver.

    Attributes:
        physics_dt: MuJoCo timestep (s). 1 kHz as in the reference.
        control_dt: Policy period (s). Must be an integer multiple of ``physics_dt``.
        nthread: Threads of the ``mujoco.batch.Batch`` pool; 0 uses every core.
        solver_iterations: Newton iteration cap (Newton converges in ~1.2 iterations here, see docs).
        ls_iterations: Line-search iteration cap.
        robot: The robot: a name under ``resources/robots``, a robot folder or its ``robot.yaml``
            (``envs.robot.spec``).
        model_file: Another MJCF of the robot to simulate instead of its own ("": its own), adapted by
            ``envs.robot.adapter``; its own solver settings are kept (the two caps above apply to ours only).
        keep_actuators: With ``model_file``, keep its own leg servos instead of the policy's PD gains.
        action_latency: Physics steps (ms at 1 kHz) from an observation to its action reaching the servos; the
            previous target holds until then. 0: at once. ``domain_rand.action_latency`` draws it per episode.
    """

    physics_dt: float = 0.001
    control_dt: float = 0.025
    nthread: int = 0
    solver_iterations: int = 5
    ls_iterations: int = 10
    robot: str = "jvrc1"
    model_file: str = ""
    keep_actuators: bool = False
    action_latency: int = 0

    @property
    def substeps(self) -> int:
        """Physics steps per control step; raises when the ratio is not an integer."""
        ratio = self.control_dt / self.physics_dt
        if self.physics_dt <= 0 or self.control_dt <= 0 or abs(ratio - round(ratio)) > 1e-9 or round(ratio) < 1:
            raise ValueError(
                f"control_dt={self.control_dt} is not an integer multiple of physics_dt={self.physics_dt}; "
                "choose rates whose ratio is a whole number (e.g. 0.025 / 0.001 = 25)"
            )
        return int(round(ratio))


@dataclass
class GaitConfig:
    """Gait clock of the stepping task (reference: 0.75 s swing, 0.35 s double support, 2.2 s cycle)."""

    swing_duration: float = 0.75
    stance_duration: float = 0.35
    clock_inset: float = 0.1  # knots sit 10 % inside each phase window (reference "relaxation")


@dataclass
class FootstepConfig:
    """Footstep plans, target reaching and plan parameters (metres, radians).

    Attributes:
        step_length: Forward distance between consecutive footsteps (paper: 0.25 m).
        spread: Lateral offset of each footstep from the walking line (paper: 0.12 m).
        backward_step_length: Backward distance between consecutive footsteps (JVRC-1: each foot then moves 0.3 m,
            more than the target radius, so a target cannot be reached without stepping; the reference's 0.1 m
            could).
        lateral_step: Sideways move of each foot per lateral step (more than the target radius, so that each
            target needs a real step).
        The four step sizes default (None) to the robot spec's ``steps``.
        num_steps: Footsteps per walking plan (including the first in-place step).
        target_radius: A foot sole within this 3-D distance of target 1 counts as on the target.
        hold_steps: Consecutive control steps on the target before the window advances (one single support).
    """

    step_length: float | None = _robot_default("steps.step_length")
    spread: float | None = _robot_default("steps.spread")
    backward_step_length: float | None = _robot_default("steps.backward_step_length")
    lateral_step: float | None = _robot_default("steps.lateral_step")
    num_steps: int = 20
    target_radius: float = 0.20
    hold_steps: int = 30


# One float field per registered reward term (``env.rewards.<term>`` in YAML and ``--set``), defaulting to the
# registry's weight, so that a new term needs no edit here. They come first, as the weights did when written out
# by hand, so a saved config.yaml keeps its layout.
RewardWeights = dataclasses.make_dataclass(
    "RewardWeights",
    [(term.name, float, field(default=term.weight)) for term in rewards.REGISTRY],
)
RewardWeights.__doc__ = "Weight of each term of ``envs.mdp.rewards.REGISTRY``, one field per term name."


@dataclass
class RewardConfig(RewardWeights):
    """Reward weights (one field per registered term, see ``envs.mdp.rewards.REGISTRY``) and the terms' parameters.

    Each term is in [0, 1] before weighting; the default weights of the six HuMam terms sum to
    ``envs.mdp.rewards.MAX_STEP_REWARD``.

    Attributes:
        target_height: Pelvis height above the lowest foot contact that the ``height`` term asks for (m); None:
            the robot spec's ``standing_height`` (JVRC-1: 0.80).
        height_deadzone: Height error (m) that the ``height`` term ignores.
        foot_speed_saturation: Ankle speed (m/s) that the ``foot_velocity`` term counts as fully moving.
    """

    target_height: float | None = _robot_default("standing_height")
    height_deadzone: float = 0.01
    foot_speed_saturation: float = 0.2


@dataclass
class PushCurriculumConfig:
    """A push ceiling that rises as the policy survives its pushes (``domain_rand.push_curriculum``; off unless
    ``enabled``). Push magnitudes are drawn uniform in [0, ceiling] N instead of [0, ``push_force``].

    The ceiling starts at ``start`` N. A push is judged when its magnitude is in the upper half of the ceiling it
    was drawn under, and counts as survived when the robot has not fallen ``survive_s`` after it began (an episode
    that times out first judges nothing; a new judged push in the same env replaces the one being judged). Once
    ``pushes`` pushes are judged, the ceiling moves by ``step`` N: up, to at most ``push_force``, when at least
    ``raise_above`` of them were survived; down, to at least ``start``, when fewer than ``lower_below`` were. Then
    the count starts over, without the pushes drawn under the old ceiling that are still being judged.
    ``envs.config.check_push_curriculum`` says which rules are refused.
    """

    enabled: bool = False
    start: float = 40.0  # N: the fast preset's pushes (8 N·s over 0.2 s)
    step: float = 10.0  # N (2 N·s over 0.2 s)
    pushes: int = 100
    raise_above: float = 0.9
    lower_below: float = 0.7
    survive_s: float = 1.0


@dataclass
class DomainRandConfig:
    """Per-env domain randomization, resampled at every reset. ``enabled=False`` switches all of it off.

    Ranges are (low, high) of a uniform distribution; ``*_scale`` multiply the nominal value.
    """

    enabled: bool = True
    friction: tuple[float, float] = (0.6, 1.2)
    mass_scale: tuple[float, float] = (0.95, 1.05)
    kp_scale: tuple[float, float] = (0.9, 1.1)
    kd_scale: tuple[float, float] = (0.9, 1.1)
    joint_damping: tuple[float, float] = (0.1, 1.0)  # N·m·s/rad
    obs_noise_scale: float = 1.0  # multiplies the per-block noise std of the observation layout's ``noise_std``
    init_joint_noise: float = 0.05  # rad: the half-width of a uniform draw, or the std of a Gaussian one
    init_joint_noise_dist: str = "uniform"  # "uniform" | "gaussian" (the HuMam paper's words)
    push_force: float = 40.0  # N, max horizontal force on the pelvis
    push_interval: float = 4.0  # s, mean time between pushes
    push_duration: float = 0.2  # s
    target_jitter_xy: float = 0.02  # m, uniform half-width
    target_jitter_yaw: float = 0.05  # rad, uniform half-width
    action_latency: tuple[int, int] = (0, 0)  # physics steps, drawn per episode (inclusive); (0, 0): sim's fixed one
    push_curriculum: PushCurriculumConfig = field(default_factory=PushCurriculumConfig)


INIT_NOISE_DISTRIBUTIONS = ("uniform", "gaussian")


def check_latency(cfg: EnvConfig) -> None:
    """Raise ``ValueError`` unless the fixed latency is >= 0 and the randomized range is 0 <= low <= high."""
    low, high = cfg.domain_rand.action_latency
    if cfg.sim.action_latency < 0 or not 0 <= low <= high:
        raise ValueError(
            "action latency must be >= 0 physics steps with low <= high; got sim.action_latency="
            f"{cfg.sim.action_latency}, domain_rand.action_latency=({low}, {high})"
        )


def check_push_curriculum(cfg: EnvConfig, key: str = "domain_rand.push_curriculum") -> None:
    """Raise ``ValueError`` (naming ``key``, the rule's config path) when an enabled push curriculum cannot work: a
    start outside (0, push_force], a step that is not a finite positive force, fewer than one push per verdict,
    thresholds outside 0 <= lower_below <= raise_above <= 1, or a survival time shorter than a control step or
    longer than an episode."""
    rule, top = cfg.domain_rand.push_curriculum, cfg.domain_rand.push_force
    if not rule.enabled:
        return
    problems = []
    if not 0 < rule.start <= top:
        problems.append(f"start={rule.start:g} must be in (0, push_force={top:g}]")
    if not (math.isfinite(rule.step) and rule.step > 0):
        problems.append(f"step={rule.step:g} must be a finite force > 0")
    if rule.pushes < 1:
        problems.append(f"pushes={rule.pushes} must be >= 1")
    if not 0 <= rule.lower_below <= rule.raise_above <= 1:
        problems.append(f"0 <= lower_below ({rule.lower_below:g}) <= raise_above ({rule.raise_above:g}) <= 1")
    episode_s = cfg.episode_length * cfg.sim.control_dt
    if not cfg.sim.control_dt <= rule.survive_s <= episode_s:
        problems.append(
            f"survive_s={rule.survive_s:g} must be at least a control step ({cfg.sim.control_dt:g} s) and at most "
            f"an episode ({episode_s:g} s)"
        )
    if problems:
        raise ValueError(f"{key}: " + "; ".join(problems))


def latency_steps(latency_ms: float, physics_dt: float) -> int:
    """A latency in ms as whole physics steps (``SimConfig.action_latency``).

    Raises:
        ValueError: A negative latency, or one that is not a whole number of physics steps.
    """
    steps = latency_ms / (physics_dt * 1000.0)
    if latency_ms < 0 or abs(steps - round(steps)) > 1e-9:
        raise ValueError(
            f"latency {latency_ms:g} ms is not a whole, non-negative number of {physics_dt * 1000:g} ms physics steps"
        )
    return int(round(steps))


@dataclass
class EnvConfig:
    """Full configuration of a footstep environment (of the robot ``sim.robot``, JVRC-1 by default).

    Attributes:
        task: Registered task name.
        modes: Probability of each walking mode, sampled per episode (renormalized).
        episode_length: Control steps before truncation (400 = 10 s at 40 Hz).
        action_smoothing: Reference two-tap smoothing ``0.5 a_t + 0.5 a_{t-1}`` of the raw action.
        critic_privileged: Append privileged values to the ``critic`` group (see README).
        plans_file: Plan set of the curved mode: our ``.npz`` or a text file of ``x,y,theta`` blocks; empty for
            the shipped set. Given to a task without curved walking, every walking episode draws from it.
    """

    task: str = "jvrc_forward"
    modes: dict[str, float] = field(default_factory=lambda: {"forward": 1.0}, metadata={"open_keys": True})
    episode_length: int = 400
    action_smoothing: bool = True
    critic_privileged: bool = False
    plans_file: str = ""
    sim: SimConfig = field(default_factory=SimConfig)
    gait: GaitConfig = field(default_factory=GaitConfig)
    footsteps: FootstepConfig = field(default_factory=FootstepConfig)
    rewards: RewardConfig = field(default_factory=RewardConfig)
    domain_rand: DomainRandConfig = field(default_factory=DomainRandConfig)

    def to_dict(self) -> dict[str, Any]:
        """Plain nested dict (tuples become lists) for YAML and loggers."""
        return to_plain(dataclasses.asdict(self))

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> EnvConfig:
        """Build a config from a nested dict, rejecting unknown keys."""
        return apply_overrides(cls(), data)


def with_robot_defaults(cfg: Any, robot: Any) -> Any:
    """A copy of config ``cfg`` (an ``EnvConfig`` or one of its sections) with every robot-default field left at
    None set to the value of ``robot`` (an ``envs.robot.spec.RobotSpec``) that it stands for."""
    changes = {}
    for f in dataclasses.fields(cfg):
        value = getattr(cfg, f.name)
        if value is None and "robot" in f.metadata:
            source = robot
            for part in f.metadata["robot"].split("."):
                source = getattr(source, part)
            changes[f.name] = source
        elif dataclasses.is_dataclass(value):
            changes[f.name] = with_robot_defaults(value, robot)
    return dataclasses.replace(cfg, **changes)


def to_plain(value: Any) -> Any:
    """Nested dicts, lists and tuples of a config as plain dicts and lists (for YAML)."""
    if isinstance(value, dict):
        return {k: to_plain(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [to_plain(v) for v in value]
    return value


def _task(name: str, modes: dict[str, float], **kwargs: Any) -> EnvConfig:
    return EnvConfig(task=name, modes=modes, **kwargs)


def task_configs() -> dict[str, EnvConfig]:
    """Registered tasks. ``jvrc_curved`` draws a planned path per episode from the plan set (``plans_file``,
    default the shipped 1,000 plans); ``jvrc_mixed`` uses the reference mixture."""
    return {
        "jvrc_forward": _task("jvrc_forward", {"forward": 1.0}),
        "jvrc_backward": _task("jvrc_backward", {"backward": 1.0}),
        "jvrc_lateral": _task("jvrc_lateral", {"lateral": 1.0}),
        "jvrc_curved": _task("jvrc_curved", {"curved": 1.0}),
        "jvrc_standing": _task("jvrc_standing", {"standing": 1.0}),
        "jvrc_mixed": _task(
            "jvrc_mixed", {"forward": 0.30, "lateral": 0.30, "backward": 0.20, "curved": 0.15, "standing": 0.05}
        ),
    }


TASKS: tuple[str, ...] = tuple(task_configs())
EVAL_TASKS: tuple[str, ...] = tuple(name for name, cfg in task_configs().items() if len(cfg.modes) == 1)
"""The single-mode tasks, in ``TASKS`` order: what the evaluation runs by default."""


def get_task_config(task: str) -> EnvConfig:
    """Return a fresh config of ``task`` or raise a ``ValueError`` naming the valid tasks."""
    configs = task_configs()
    check_choice("task", task, configs)
    return configs[task]


def apply_overrides(cfg: Any, overrides: dict[str, Any], prefix: str = "") -> Any:
    """Return a copy of dataclass ``cfg`` with ``overrides`` applied.

    Keys may be field names, dotted paths (``"domain_rand.enabled"``) or nested dicts. An unknown key raises
    a ``ValueError`` that names it and lists the valid keys at that level.
    """
    cfg = copy.deepcopy(cfg)
    for key, value in overrides.items():
        head, _, rest = key.partition(".")
        fields = {f.name: f for f in dataclasses.fields(cfg)}
        if head not in fields:
            raise ValueError(
                f"unknown config key {prefix + head!r}; valid keys: {', '.join(prefix + n for n in fields)}"
            )
        current = getattr(cfg, head)
        if rest and isinstance(current, dict) and fields[head].metadata.get("open_keys") is None:
            sub, _, deeper = rest.partition(".")
            if deeper or sub not in current:
                valid = ", ".join(f"{prefix}{head}.{k}" for k in current)
                raise ValueError(f"unknown config key {prefix + key!r}; valid keys: {valid}")
            current = dict(current)
            current[sub] = _coerce(value, current[sub], prefix + key)
            setattr(cfg, head, current)
        elif rest and isinstance(current, dict):  # an open mapping such as ``modes``
            setattr(cfg, head, {**current, rest: _coerce(value, 0.0, prefix + key)})
        elif rest:
            if not dataclasses.is_dataclass(current):
                raise ValueError(f"config key {prefix + head!r} has no sub-keys (got {prefix + key!r})")
            setattr(cfg, head, apply_overrides(current, {rest: value}, prefix + head + "."))
        elif dataclasses.is_dataclass(current) and isinstance(value, dict):
            setattr(cfg, head, apply_overrides(current, value, prefix + head + "."))
        elif dataclasses.is_dataclass(current):
            raise ValueError(f"config key {prefix + head!r} is a section of keys, got {value!r}")
        elif "robot" in fields[head].metadata:  # a number, or None for the robot's
            none = value is None or (isinstance(value, str) and value.lower() in ("none", "null"))
            setattr(cfg, head, None if none else _coerce(value, 0.0, prefix + head))
        else:
            setattr(cfg, head, _coerce(value, current, prefix + head))
    return cfg


def _coerce(value: Any, current: Any, name: str) -> Any:
    """Match the type of the existing value (YAML and ``--set`` give strings, lists and ints)."""
    if isinstance(current, bool):
        if isinstance(value, str):
            if value.lower() in ("true", "1", "yes", "on"):
                return True
            if value.lower() in ("false", "0", "no", "off"):
                return False
            raise ValueError(f"config key {name!r} expects a boolean, got {value!r}")
        return bool(value)
    if isinstance(current, (int, float)) and not isinstance(current, bool):
        try:
            number = float(value)
        except (TypeError, ValueError):
            raise ValueError(f"config key {name!r} expects a number, got {value!r}") from None
        if isinstance(current, int):
            if not math.isfinite(number) or number != int(number):
                raise ValueError(f"config key {name!r} expects an integer, got {value!r}")
            return int(number)
        return number
    if isinstance(current, (tuple, list)):
        if isinstance(value, str):
            value = [v for v in value.strip("()[] ").split(",") if v.strip()]
        if not isinstance(value, (list, tuple)):
            raise ValueError(f"config key {name!r} expects a list, got {value!r}")
        if current and all(isinstance(v, int) for v in current):  # layer sizes: any length, integers
            return tuple(int(v) for v in value)
        if len(value) != len(current):  # (low, high) ranges
            raise ValueError(f"config key {name!r} expects {len(current)} values, got {value!r}")
        return tuple(float(v) for v in value)
    if isinstance(current, dict) and not isinstance(value, dict):
        raise ValueError(f"config key {name!r} expects a mapping, got {value!r}")
    if current is None and isinstance(value, str) and value.lower() in ("none", "null"):
        return None
    if isinstance(current, str) and not isinstance(value, str):
        raise ValueError(f"config key {name!r} expects a string, got {value!r}")
    return value
