"""Training configuration: dataclasses, YAML presets, and conversion to rsl-rl's ``train_cfg`` dict."""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml

import envs
from envs.choices import check_choice
from envs.config import (
    INIT_NOISE_DISTRIBUTIONS,
    EnvConfig,
    apply_overrides,
    check_latency,
    check_push_curriculum,
    to_plain,
)
from humam_legged.models import MEMORY_POLICIES, MLPPolicyOptions, model_cfgs, model_options
from humam_legged.models.options import POLICY_CHOICES
from humam_legged.rl.checkpoints import first_line
from humam_legged.rl.ppo import OPTIMIZERS, SCHEDULES

PRESET_DIR = Path(__file__).resolve().parents[1] / "presets"
POLICIES = POLICY_CHOICES
LOG_BACKENDS = ("tensorboard", "csv")  # runner.logger: tensorboard events and progress.csv, or progress.csv only


def presets() -> tuple[str, ...]:
    """Names of the YAML presets shipped under ``humam_legged/presets``."""
    return tuple(sorted(p.stem for p in PRESET_DIR.glob("*.yaml")))


@dataclass
class AlgorithmConfig:
    """PPO settings (rsl-rl ``PPO`` keyword arguments, ``adam_eps`` for ``HumamPPO``) plus the symmetry extension."""

    learning_rate: float = 1e-4
    schedule: str = "fixed"  # "fixed" | "adaptive" | "linear" (to 0 over schedule_iterations)
    # the iterations the linear schedule decays over (0: runner.max_iterations, the run's budget); a screen of a
    # longer study sets the study's, so that its first iterations learn at the study's rates
    schedule_iterations: int = 0
    optimizers: str = "joint"  # "joint" (rsl-rl: one Adam) | "per_network" (the paper author's: one per network)
    desired_kl: float = 0.01
    num_learning_epochs: int = 3
    num_mini_batches: int = 75
    clip_param: float = 0.2
    gamma: float = 0.99
    lam: float = 0.95
    value_loss_coef: float = 1.0
    entropy_coef: float = 0.005
    max_grad_norm: float = 0.5
    adam_eps: float = 1e-8  # Adam's epsilon (torch's default; LearningHumanoidWalking used 1e-5)
    use_clipped_value_loss: bool = False
    normalize_advantage_per_mini_batch: bool = False
    # value targets normalized online by a running mean and std of the returns (IsaacGymEnvs' normalize_value)
    normalize_value: bool = False
    symmetry: str = "off"  # "off" | "augment" (data augmentation) | "mirror_loss"
    mirror_loss_coeff: float = 0.4


@dataclass
class RunnerConfig:
    """Rollout size, iteration budget, checkpoints and logging."""

    num_envs: int = 96  # per process
    num_ranks: int = 1  # processes the run's envs are split over (torchrun ranks); train() records it
    num_steps_per_env: int = 50
    max_iterations: int = 3000
    save_interval: int = 50
    # also save once this many minutes of wall clock have passed since the last checkpoint (0: off), so that a
    # machine shut down mid-run loses at most that much training; a study sets it (its iterations can be slow)
    save_every_minutes: float = 0.0
    keep_checkpoints: int = 0  # 0: keep every model_<it>.pt; N: only the newest N (a study commits its latest)
    # a checkpoint holds the envs and a memory actor's per-env state, so a resume goes on bit for bit; false leaves
    # both out of a memory actor's checkpoints (its resume restarts every env, whose memory starts afresh with it):
    # a study sets it, as 256 envs' Mamba memory is 5 MB, too much to commit at every stop
    checkpoint_memory_state: bool = True
    init_at_random_ep_len: bool = True
    logger: str = "tensorboard"
    check_for_nan: bool = True
    torch_compile_mode: str = "none"  # "none" | "default" | "max-autotune-no-cudagraphs" (rsl-rl's option)
    torch_threads: int = 0  # 0: torch default (all cores); rollouts and updates alternate, so they never compete
    # a checkpoint whose actor, critic and optimizer start this run (a fine-tune: its own iterations from 0, its
    # own episode statistics); "" starts from scratch. A resumed run continues from its own checkpoint instead
    init_checkpoint: str = ""


@dataclass
class TrainConfig:
    """Everything a run needs; written, fully resolved, as ``config.yaml`` next to the checkpoints."""

    task: str = "jvrc_forward"
    policy: str = "mamba"
    preset: str = "fast"
    seed: int = 0
    device: str = "cpu"
    model: MLPPolicyOptions | None = None  # the options of ``policy`` (None: its defaults)
    algorithm: AlgorithmConfig = field(default_factory=AlgorithmConfig)
    runner: RunnerConfig = field(default_factory=RunnerConfig)
    env: EnvConfig = field(default_factory=EnvConfig)

    def __post_init__(self) -> None:
        if self.model is None:
            self.model = model_options(self.policy)

    def to_dict(self) -> dict[str, Any]:
        data = dataclasses.asdict(self)
        data["env"] = self.env.to_dict()
        return to_plain(data)

    def rsl_rl_cfg(self, log_dir: str | None = None) -> dict[str, Any]:
        """The rsl-rl ``train_cfg`` dict for ``OnPolicyRunner``."""
        from humam_legged.rl.symmetry import mirror_augmentation

        actor, critic = model_cfgs(self.policy, self.model, robot=self.env.sim.robot)
        alg = dataclasses.asdict(self.algorithm)
        symmetry, coeff = alg.pop("symmetry"), alg.pop("mirror_loss_coeff")
        alg["class_name"] = "humam_legged.rl.ppo:HumamPPO"
        alg["total_iterations"] = alg.pop("schedule_iterations") or self.runner.max_iterations  # the linear decay's
        if symmetry != "off":
            alg["symmetry_cfg"] = {
                "data_augmentation_func": mirror_augmentation,
                "use_data_augmentation": symmetry == "augment",
                "use_mirror_loss": symmetry == "mirror_loss",
                "mirror_loss_coeff": coeff if symmetry == "mirror_loss" else 0.0,
            }
        return {
            "num_steps_per_env": self.runner.num_steps_per_env,
            "save_interval": self.runner.save_interval,
            "save_every_minutes": self.runner.save_every_minutes,
            "keep_checkpoints": self.runner.keep_checkpoints,
            "checkpoint_memory_state": self.runner.checkpoint_memory_state,
            # the critic sees the policy's observation (the paper's shared representation) unless it is privileged
            "obs_groups": {"actor": ["policy"], "critic": ["critic" if self.env.critic_privileged else "policy"]},
            "algorithm": alg,
            "actor": actor,
            "critic": critic,
            "logger": self.runner.logger,
            "check_for_nan": self.runner.check_for_nan,
            # a memory actor runs eager: its update scans padded trajectories of a new length every iteration, and
            # torch.compile had not finished 3 iterations of 16 envs in 10 minutes (docs/memory.md)
            "torch_compile_mode": None
            if self.runner.torch_compile_mode == "none" or self.policy in MEMORY_POLICIES
            else self.runner.torch_compile_mode,
            "run_name": None,
        }


def load_preset(name: str, _within: tuple[str, ...] = ()) -> dict[str, Any]:
    """Preset dict from ``humam_legged/presets/<name>.yaml``. A preset that names another as its ``base`` holds
    only what it changes: its sections are merged into the base's key by key.

    Raises:
        ValueError: An unknown preset (naming the valid ones), or a chain of bases that comes back to itself.
    """
    check_choice("preset", name, presets())
    data = yaml.safe_load((PRESET_DIR / f"{name}.yaml").read_text()) or {}
    base = data.pop("base", None)
    if base is None:
        return data
    if base in (*_within, name):
        raise ValueError(f"preset {name!r}: its chain of bases comes back to {base!r}")
    return merge_sections(load_preset(base, (*_within, name)), data)


def merge_sections(base: dict[str, Any], changes: dict[str, Any]) -> dict[str, Any]:
    """``base`` with ``changes`` applied: nested mappings merge key by key, anything else is replaced."""
    merged = dict(base)
    for key, value in changes.items():
        both = isinstance(value, dict) and isinstance(merged.get(key), dict)
        merged[key] = merge_sections(merged[key], value) if both else value
    return merged


def resolve(
    task: str = "jvrc_forward",
    policy: str = "mamba",
    preset: str = "fast",
    overrides: dict[str, Any] | None = None,
) -> TrainConfig:
    """Build a fully resolved config: defaults, then the preset, then ``overrides`` (dotted keys allowed).

    Raises:
        ValueError: On an unknown task, policy, preset or config key, naming the valid choices.
    """
    check_choice("task", task, envs.TASKS)
    check_choice("policy", policy, POLICIES)
    cfg = TrainConfig(task=task, policy=policy, preset=preset, model=model_options(policy), env=envs.make_config(task))
    data = load_preset(preset)
    cfg = apply_overrides(cfg, {k: v for k, v in data.items() if k != "model"})
    cfg = apply_overrides(cfg, {f"model.{k}": v for k, v in (data.get("model", {}) or {}).get(policy, {}).items()})
    return validate(apply_overrides(cfg, overrides or {}))


SIGNED_KEYS = ("seed", "env.rewards.")
"""Keys (or key prefixes) whose numbers may be negative: a seed, and reward weights (a penalty term's is)."""
POSITIVE_KEYS = (
    "algorithm.learning_rate",
    "algorithm.clip_param",
    "algorithm.max_grad_norm",
    "algorithm.desired_kl",
    "algorithm.gamma",
    "env.sim.physics_dt",
    "env.sim.control_dt",
    "env.episode_length",
)
AT_MOST_ONE_KEYS = ("algorithm.gamma", "algorithm.lam")


def flat_items(data: dict[str, Any], prefix: str = "") -> list[tuple[str, Any]]:
    """``{"a": {"b": 1}}`` -> ``[("a.b", 1)]``: the dotted key of every leaf."""
    items: list[tuple[str, Any]] = []
    for key, value in data.items():
        items += flat_items(value, f"{prefix}{key}.") if isinstance(value, dict) else [(prefix + key, value)]
    return items


def check_numbers(cfg: TrainConfig) -> None:
    """Refuse, in one line naming the key, a number that is not finite, a negative one (but for a seed or a reward
    weight), a zero one where only a positive one works, a discount above 1, and a randomization range
    ``[low, high]`` with low above high.

    Raises:
        ValueError: Naming the key and the value.
    """
    for key, value in flat_items(cfg.to_dict()):
        numbers = [x for x in (value if isinstance(value, list) else [value]) if type(x) in (int, float)]
        if not numbers:
            continue
        shown = value if isinstance(value, list) else f"{value!r}"
        if not all(math.isfinite(x) for x in numbers):
            raise ValueError(f"{key} must be finite, got {shown}")
        if not key.startswith(SIGNED_KEYS) and min(numbers) < 0:
            raise ValueError(f"{key} must be >= 0, got {shown}")
        if key in POSITIVE_KEYS and min(numbers) <= 0:
            raise ValueError(f"{key} must be > 0, got {shown}")
        if key in AT_MOST_ONE_KEYS and max(numbers) > 1:
            raise ValueError(f"{key} must be <= 1, got {shown}")
        if key.startswith("env.domain_rand.") and len(numbers) == 2 and numbers[0] > numbers[1]:
            raise ValueError(f"{key} must be [low, high] with low <= high, got {shown}")


def validate(cfg: TrainConfig) -> TrainConfig:
    """Check the values that overrides set one by one (``resolve``, ``from_yaml`` and a resume's ``--set``).

    Raises:
        ValueError: Naming the bad key and value.
    """
    cfg.model.check()
    if cfg.env.critic_privileged and getattr(cfg.model, "shared_encoder", False):
        raise ValueError(
            "env.critic_privileged=true gives the critic 48 inputs and the actor 39, so they cannot share one "
            "encoder: set model.shared_encoder=false"
        )
    for key in ("num_envs", "num_steps_per_env", "max_iterations", "save_interval"):
        if getattr(cfg.runner, key) < 1:
            raise ValueError(f"runner.{key} must be >= 1, got {getattr(cfg.runner, key)}")
    if not (math.isfinite(cfg.runner.save_every_minutes) and cfg.runner.save_every_minutes >= 0):
        raise ValueError(f"runner.save_every_minutes must be >= 0 (0: off), got {cfg.runner.save_every_minutes}")
    if cfg.runner.keep_checkpoints < 0:
        raise ValueError(f"runner.keep_checkpoints must be >= 0 (0 keeps all), got {cfg.runner.keep_checkpoints}")
    check_choice("algorithm.schedule", cfg.algorithm.schedule, SCHEDULES)
    check_choice("algorithm.optimizers", cfg.algorithm.optimizers, OPTIMIZERS)
    check_choice("algorithm.symmetry", cfg.algorithm.symmetry, ("off", "augment", "mirror_loss"))
    check_choice("runner.logger", cfg.runner.logger, LOG_BACKENDS)
    check_latency(cfg.env)
    check_push_curriculum(cfg.env, "env.domain_rand.push_curriculum")
    dist = cfg.env.domain_rand.init_joint_noise_dist
    check_choice("env.domain_rand.init_joint_noise_dist", dist, INIT_NOISE_DISTRIBUTIONS)
    if cfg.algorithm.adam_eps <= 0:
        raise ValueError(f"algorithm.adam_eps must be > 0, got {cfg.algorithm.adam_eps}")
    check_numbers(cfg)  # after the checks with their own words
    return cfg


REQUIRED_KEYS = tuple(f.name for f in dataclasses.fields(TrainConfig))
"""Top-level keys every run config has; keys below them that a config lacks (it predates them) take the
defaults, which is how the configs of earlier runs keep loading."""


def from_yaml(path: str | Path) -> TrainConfig:
    """Rebuild a run's config from its ``config.yaml``.

    Raises:
        FileNotFoundError: No such file.
        ValueError: The file is not YAML, lacks a top-level key, or has a key or value this version does not know;
            the message is one line naming the file.
    """
    path = Path(path)
    try:
        data = yaml.safe_load(path.read_text())
    except (yaml.YAMLError, UnicodeDecodeError) as err:
        raise ValueError(f"{path}: not a readable run config ({first_line(err)})") from None
    if not isinstance(data, dict):
        raise ValueError(f"{path}: not a run config (expected a mapping of {', '.join(REQUIRED_KEYS)})")
    missing = [key for key in REQUIRED_KEYS if key not in data]
    if missing:
        raise ValueError(f"{path}: missing key(s) {', '.join(missing)} (a config of another version?)")
    try:
        check_choice("task", data["task"], envs.TASKS)
        check_choice("policy", data["policy"], POLICIES)
        cfg = TrainConfig(
            task=data["task"],
            policy=data["policy"],
            model=model_options(data["policy"]),
            env=envs.make_config(data["task"]),
        )
        cfg = validate(apply_overrides(cfg, data))
    except (ValueError, TypeError, AttributeError) as err:
        raise ValueError(f"{path}: {err}") from None
    return cfg


def save_yaml(cfg: TrainConfig, path: str | Path) -> None:
    Path(path).write_text(yaml.safe_dump(cfg.to_dict(), sort_keys=False))
