"""Batched MuJoCo environments for JVRC-1 footstep following (rsl-rl ``VecEnv``).

Example:
    >>> import envs
    >>> env = envs.make("jvrc_forward", num_envs=64)
    >>> obs = env.get_observations()  # TensorDict: "policy" (64, 39), "critic" (64, 39)

The submodules ``robot``, ``gait``, ``footsteps``, ``observations`` and ``rewards`` use only numpy and mujoco;
torch and rsl-rl are imported on first use of ``make`` or ``JvrcStepEnv``, so the torch-free deployment loop
(``humam_legged.policy.deploy``) can share the observation code.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

from envs.config import TASKS, EnvConfig, apply_overrides, get_task_config
from envs.observations import NUM_OBS, OBS_NAMES

if TYPE_CHECKING:
    from envs.jvrc_env import JvrcStepEnv

__all__ = ["TASKS", "EnvConfig", "JvrcStepEnv", "NUM_OBS", "OBS_NAMES", "make", "make_config"]


def __getattr__(name: str) -> Any:
    if name == "JvrcStepEnv":
        from envs.jvrc_env import JvrcStepEnv

        return JvrcStepEnv
    raise AttributeError(f"module 'envs' has no attribute {name!r}")


def make_config(task: str, **overrides: Any) -> EnvConfig:
    """Resolved config of ``task`` with ``overrides`` (field names, dotted paths or nested dicts)."""
    return apply_overrides(get_task_config(task), overrides)


def make(task: str, num_envs: int, seed: int = 0, device: str = "cpu", **overrides: Any) -> JvrcStepEnv:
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
    from envs.jvrc_env import JvrcStepEnv

    return JvrcStepEnv(make_config(task, **overrides), num_envs=num_envs, seed=seed, device=device)
