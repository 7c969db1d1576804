"""Batched evaluation of exported policies: fixed-seed rollouts per task and the paper's metrics.

A policy is an ONNX file (``scripts/export_onnx.py``) or a training run, which is exported and verified
first, so every number comes from the artifact that would be deployed. Rollouts use the training env
(``StepEnv``) with physics recorded at every substep; domain randomization is off unless asked for.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

import envs
from envs.choices import check_choice
from envs.config import EVAL_TASKS, EnvConfig, apply_overrides, latency_steps
from envs.mdp.observations import roll_pitch
from envs.mdp.rewards import TERMS
from envs.task.gait import swing_steps
from humam_legged.evaluation import metrics
from humam_legged.policy.state import start_episodes


@dataclass
class EvalTrace:
    """One policy on one task: T control steps of N envs (S physics substeps per control step).

    Attributes:
        terms: (T, N, len(TERMS)) weighted reward terms. done / terminated / reached: (T, N) an episode ended, ended
        by a fall (or self-collision, NaN), a target was reached. torque, joint_vel: (T·S, N, J) N·m and rad/s per
        physics step, in the order of ``joints`` (the robot's leg joints). start_xy, end_xy: (T, N, 2) pelvis
        before and after each control step (m, world). sole: (T, N, 2, 3) right/left sole centres after each
        step. target: (T, N, 4) target 1 (x, y, z, yaw) seen at each step. plan_len: (T, N) targets in the plan of
        the episode running at each step. pelvis_pitch: (T, N) rad after each step (positive: leaning forward).
        pace: the footstep pace of the gait clock (``metrics.StepPace``). physics_dt: s. mass: kg.
    """

    joints: tuple[str, ...]
    task: str
    terms: np.ndarray
    done: np.ndarray
    terminated: np.ndarray
    reached: np.ndarray
    torque: np.ndarray
    joint_vel: np.ndarray
    start_xy: np.ndarray
    end_xy: np.ndarray
    sole: np.ndarray
    target: np.ndarray
    plan_len: np.ndarray
    pelvis_pitch: np.ndarray
    pace: metrics.StepPace
    physics_dt: float
    mass: float


class OnnxActor:
    """Batched numpy policy over an ONNX file, with the env settings stored in its metadata."""

    def __init__(self, path: str | Path) -> None:
        from humam_legged.policy.deploy import OnnxPolicy

        self.path = Path(path)
        if not self.path.is_file():
            raise FileNotFoundError(f"ONNX file not found: {self.path}")
        self.policy = OnnxPolicy(str(self.path), threads=1)
        self.metadata = self.policy.metadata

    def __call__(self, obs: np.ndarray) -> np.ndarray:
        return self.policy(obs)

    def reset(self, envs: int | np.ndarray) -> None:
        """Episodes start (a memory policy's state is zeroed): the batch, or a mask of the envs that start."""
        self.policy.reset(envs)

    def env_config(self, task: str) -> EnvConfig:
        """The env to run the policy in on ``task``, from its metadata (``policy_io.policy_env``)."""
        return self.policy.env(task).env


def resolve_policy(
    source: str | Path, work_dir: str | Path, label: str, checkpoint: str | None = None, trust_checkpoint: bool = False
) -> Path:
    """ONNX path of a policy source: an ``.onnx`` file as is, a run directory (its ``checkpoint``, default the
    newest, read as ``load_run`` reads it) exported to ``work_dir``.

    Raises:
        FileNotFoundError: ``source`` is neither an ONNX file nor a run directory.
    """
    source = Path(source)
    if source.suffix == ".onnx":
        if not source.is_file():
            raise FileNotFoundError(f"ONNX file not found: {source}")
        return source
    if not (source / "config.yaml").is_file():
        raise FileNotFoundError(f"{source} is neither an .onnx file nor a run directory (no config.yaml)")
    from humam_legged.policy.metadata import export_run

    out = Path(work_dir) / f"{label}.onnx"
    out.parent.mkdir(parents=True, exist_ok=True)
    export_run(source, out, checkpoint, trust_checkpoint=trust_checkpoint)
    return out


def check_tasks(tasks) -> None:
    """Every task is registered and none repeats (one table row and one figure per task)."""
    for task in tasks:
        check_choice("task", task, envs.TASKS)
    if len(set(tasks)) != len(tasks):
        raise ValueError(f"a task is listed twice: {' '.join(tasks)}")


def task_config(
    task: str,
    actor: OnnxActor,
    domain_rand: bool = False,
    plans_file: str = "",
    episode_length: int | None = None,
    model_file: str = "",
    keep_actuators: bool = False,
    overrides: dict | None = None,
    latency_ms: float = 0.0,
) -> EnvConfig:
    """The evaluation env of ``task`` for ``actor``: its rates, randomization on or off, optional plans and
    episode length (e.g. 1,200 steps, past the end of a 20-step plan, to see the robot stand at its end), a fixed
    action latency (ms, whole physics steps), and optionally another MJCF of the robot (``envs.robot.adapter``)
    and env-config ``overrides`` (e.g. ``{"domain_rand.push_force": 0}``), applied last."""
    cfg = actor.env_config(task)
    changes: dict = {"domain_rand.enabled": domain_rand}
    if latency_ms:
        changes["sim.action_latency"] = latency_steps(latency_ms, cfg.sim.physics_dt)
    if model_file:
        changes.update({"sim.model_file": str(model_file), "sim.keep_actuators": keep_actuators})
    if plans_file and task == "jvrc_curved":
        changes["plans_file"] = plans_file
    if episode_length is not None:
        if episode_length < 1:
            raise ValueError(f"episode_length must be >= 1, got {episode_length}")
        changes["episode_length"] = episode_length
    return apply_overrides(cfg, {**changes, **(overrides or {})})


def step_pace(cfg: EnvConfig, cycle: int) -> metrics.StepPace:
    """The footstep pace the gait clock of ``cfg`` (``cycle`` control steps) allows."""
    return metrics.StepPace(
        swing=swing_steps(cfg.gait, cfg.sim.control_dt), half=cycle // 2, hold=cfg.footsteps.hold_steps
    )


def rollout_batch(actor, cfg: EnvConfig, num_envs: int, steps: int, seed: int = 0) -> EvalTrace:
    """Roll ``actor`` (numpy (N, 39) -> (N, 12)) for ``steps`` control steps in ``num_envs`` envs.

    Envs reset themselves after a fall or time-out, so every env contributes exactly ``steps`` steps; a memory
    policy's state is zeroed at every episode start (``start_episodes``).
    """
    import torch

    from envs.batched.step_env import StepEnv

    env = StepEnv(cfg, num_envs=num_envs, seed=seed, record_substeps=True)
    s, n = env.substeps, num_envs
    out = {
        "terms": np.zeros((steps, n, len(TERMS))),
        "done": np.zeros((steps, n), dtype=bool),
        "terminated": np.zeros((steps, n), dtype=bool),
        "reached": np.zeros((steps, n), dtype=bool),
        "torque": np.zeros((steps * s, n, env.num_actions)),
        "joint_vel": np.zeros((steps * s, n, env.num_actions)),
        "start_xy": np.zeros((steps, n, 2)),
        "end_xy": np.zeros((steps, n, 2)),
        "sole": np.zeros((steps, n, 2, 3)),
        "target": np.zeros((steps, n, 4)),
        "plan_len": np.zeros((steps, n), dtype=np.int64),
        "pelvis_pitch": np.zeros((steps, n)),
    }
    obs = env.get_observations()["policy"].numpy()
    start_episodes(actor, n)
    for t in range(steps):
        out["start_xy"][t] = env.pelvis_pos[:, :2]
        out["target"][t] = env.targets[:, 0]
        out["plan_len"][t] = env.plan_len
        action = np.asarray(actor(obs.astype(np.float32)), dtype=np.float32)
        observations, _, done, extras = env.step(torch.from_numpy(action))
        out["terms"][t] = env.last_terms
        out["done"][t] = done.numpy()
        out["terminated"][t] = done.numpy() & ~extras["time_outs"].numpy()
        out["reached"][t] = env.last_reached
        out["torque"][t * s : (t + 1) * s] = env.substep_torque
        out["joint_vel"][t * s : (t + 1) * s] = env.substep_joint_vel
        out["end_xy"][t] = env.last_pelvis_xy
        out["sole"][t] = env.last_sole
        out["pelvis_pitch"][t] = roll_pitch(env.pelvis_quat)[:, 1]  # after a reset: the new episode's start
        obs = observations["policy"].numpy()
        start_episodes(actor, out["done"][t])  # a new episode starts from a zero state
    return EvalTrace(
        joints=env.robot.leg_joints,
        task=cfg.task,
        pace=step_pace(cfg, env.cycle),
        physics_dt=cfg.sim.physics_dt,
        mass=env.mass,
        **out,
    )


def trace_metrics(trace: EvalTrace) -> dict[str, dict]:
    """Reward decomposition, torque statistics, energy and episode success of one trace."""
    standing = trace.task == "jvrc_standing"
    distance = None if standing else metrics.pelvis_distance(trace.start_xy, trace.end_xy)
    return {
        "reward": metrics.reward_decomposition(trace.terms),
        "torque": metrics.torque_statistics(trace.torque, trace.joints),
        "energy": metrics.energy_statistics(trace.torque, trace.joint_vel, trace.physics_dt, trace.mass, distance),
        "success": metrics.episode_statistics(trace.done, trace.terminated, trace.reached, trace.plan_len, trace.pace),
        "posture": {
            "pitch_mean_deg": float(np.degrees(trace.pelvis_pitch.mean())),
            "pitch_abs_max_deg": float(np.degrees(np.abs(trace.pelvis_pitch).max())),
        },
    }


def evaluate_policy(
    onnx_path: str | Path,
    tasks: tuple[str, ...] = EVAL_TASKS,
    total_steps: int = 10_000,
    num_envs: int = 25,
    seed: int = 0,
    **env_options,
) -> tuple[dict[str, dict], dict[str, EvalTrace]]:
    """Evaluate one ONNX policy on each task over ``total_steps`` control steps (split across ``num_envs``), in the
    env ``task_config(task, actor, **env_options)`` builds (randomization, plans, episode length, another MJCF of
    the robot, config overrides).

    Returns:
        ``({task: trace_metrics}, {task: EvalTrace})``.

    Raises:
        ValueError: Unknown task (naming the valid ones) or non-positive sizes.
    """
    check_tasks(tasks)
    if total_steps < 1 or num_envs < 1:
        raise ValueError(f"total_steps and num_envs must be >= 1, got {total_steps} and {num_envs}")
    actor = OnnxActor(onnx_path)
    steps = -(-total_steps // num_envs)
    results, traces = {}, {}
    for task in tasks:
        cfg = task_config(task, actor, **env_options)
        trace = rollout_batch(actor, cfg, num_envs, steps, seed=seed)
        results[task] = trace_metrics(trace)
        traces[task] = trace
    return results, traces
