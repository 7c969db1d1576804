"""Batched MuJoCo environments for humanoid footstep following (rsl-rl ``VecEnv``), JVRC-1 by default.

Example:
    >>> import envs
    >>> env = envs.make("jvrc_forward", num_envs=64)
    >>> obs = env.get_observations()  # TensorDict: "policy" (64, 39), "critic" (64, 39)
    >>> h1 = envs.make("jvrc_forward", num_envs=64, sim={"robot": "h1"})  # (64, 35): 10 leg joints

Four parts, by what each is: ``envs.robot`` (the spec, the compiled model, the adapter, model randomization),
``envs.task`` (gait clock, footstep plans and planner, episodes, what ends one), ``envs.mdp`` (the observation
layout built from a robot's spec, the reward terms) and ``envs.batched`` (the ``VecEnv``). Only ``envs.batched``
imports torch and rsl-rl, on first use of ``make`` or ``StepEnv``, so the torch-free deployment loop
(``humam_legged.policy.deploy``) shares everything else.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

from envs.config import TASKS, EnvConfig, apply_overrides, get_task_config
from envs.mdp.observations import ObservationLayout, observation_layout

if TYPE_CHECKING:
    from envs.batched.step_env import StepEnv

__all__ = [
    "TASKS", "EnvConfig", "ObservationLayout", "StepEnv", "make", "make_config", "observation_layout", "reward_table",
]  # fmt: skip


def __getattr__(name: str) -> Any:
    if name == "StepEnv":
        from envs.batched.step_env import StepEnv

        return StepEnv
    raise AttributeError(f"module 'envs' has no attribute {name!r}")


def make_config(task: str, **overrides: Any) -> EnvConfig:
    """Resolved config of ``task`` with ``overrides`` (field names, dotted paths or nested dicts)."""
    return apply_overrides(get_task_config(task), overrides)


def make(task: str, num_envs: int, seed: int = 0, device: str = "cpu", **overrides: Any) -> StepEnv:
    """Build the batched env of a registered task.

    Args:
        task: One of ``envs.TASKS``.
        num_envs: Number of simulations stepped together.
        seed: Seed of every random draw of the env (same seed, same rollouts).
        device: Torch device of the returned tensors.
        **overrides: Config overrides, e.g. ``domain_rand={"enabled": False}`` or ``episode_length=200``.

    Raises:
        ValueError: On an unknown task or override key, naming the valid choices.
    """
    from envs.batched.step_env import StepEnv

    return StepEnv(make_config(task, **overrides), num_envs=num_envs, seed=seed, device=device)


def reward_table(cfg: EnvConfig | None = None) -> str:
    """The README's reward table (``envs.mdp.rewards.markdown_table``) with the parameters of ``cfg`` (default
    ``EnvConfig()``), its robot's defaults and the mass of its compiled model."""
    from envs.config import with_robot_defaults
    from envs.mdp import rewards
    from envs.robot.model import load_model, robot_mass, robot_of

    cfg = cfg or EnvConfig()
    robot = robot_of(cfg.sim)
    return rewards.markdown_table(with_robot_defaults(cfg, robot), robot_mass(load_model(cfg.sim), robot))
