"""A policy's description of itself: loading trained runs, the ONNX metadata they are exported with, and what that
metadata restores (``policy_env``, the one reader every consumer of a policy file uses).

Importing this module needs no torch (``deploy`` uses ``policy_env``); loading and exporting runs import it.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

import envs
from envs.choices import check_choice
from envs.config import EnvConfig, to_plain
from envs.mdp.observations import observation_layout
from envs.robot.model import robot_of
from envs.task.episodes import sampled_modes

if TYPE_CHECKING:
    import torch

    from humam_legged.rl.config import TrainConfig
    from humam_legged.rl.runner import HumamRunner

ONNX_TOLERANCE = 1e-5
POLICY_ENV_FIELDS = ("sim", "gait", "rewards", "action_smoothing", "episode_length")
"""Env settings a trained policy depends on; the task (modes, plans, randomization) is the caller's choice."""


@dataclass
class PolicyEnv:
    """What a policy's metadata restores.

    Attributes:
        env: The env to run the policy in: the task's registered config with the policy's ``POLICY_ENV_FIELDS``.
        task: ``env.task``; trained_task: the task the policy was trained on (None if not recorded).
        policy: "mamba" | "mlp" ("?" if not recorded).
        trained_modes: The walking modes it was trained on, as its episodes were drawn (None if not recorded).
    """

    env: EnvConfig
    task: str
    trained_task: str | None
    policy: str
    trained_modes: dict[str, float] | None


def policy_env(metadata: Mapping[str, str], task: str | None = None, source: str = "policy") -> PolicyEnv:
    """Turn a policy's metadata (``onnx_metadata``, as stored in its ONNX file) into the env to run it in.

    Args:
        metadata: The ONNX ``metadata_props`` (JSON strings); files exported before the full env config was stored
            carry only ``rates`` and ``action_smoothing``.
        task: The task to run (default: the policy's own, else ``jvrc_forward``).
        source: The file the metadata comes from, for error messages.

    Raises:
        ValueError: Unknown task, or metadata that is not what ``onnx_metadata`` writes (naming ``source``).
    """
    trained_task = metadata.get("task")
    if task is not None:
        check_choice("task", task, envs.TASKS)
    elif trained_task is not None and trained_task not in envs.TASKS:
        raise ValueError(f"{source}: trained on task {trained_task!r}, which this version does not have; pass a task")
    task = task or trained_task or "jvrc_forward"
    try:
        if "env_config" in metadata:
            trained = json.loads(metadata["env_config"])
            overrides = {key: trained[key] for key in POLICY_ENV_FIELDS}
            # only what decides the modes, so that a file whose other env keys this version lacks still loads
            modes = sampled_modes(EnvConfig.from_dict({k: trained[k] for k in ("modes", "plans_file") if k in trained}))
        else:
            overrides = {
                "sim": json.loads(metadata.get("rates", "{}")),
                "action_smoothing": json.loads(metadata.get("action_smoothing", "true")),
            }
            modes = None
        env = envs.make_config(task, **overrides)
    except (ValueError, TypeError, KeyError) as err:  # json.JSONDecodeError is a ValueError
        raise ValueError(f"{source}: policy metadata this version cannot read ({err})") from None
    return PolicyEnv(env, task, trained_task, metadata.get("policy", "?"), modes)


def load_run(
    run_dir: str | Path, checkpoint: str | None = None, trust_checkpoint: bool = False
) -> tuple[TrainConfig, HumamRunner, Path]:
    """Rebuild a run's runner from its ``config.yaml`` and load a checkpoint (default: the newest), with torch's
    safe loader unless ``trust_checkpoint``.

    Raises:
        TrainingError: Missing run directory, config or checkpoint.
        ValueError: The checkpoint does not fit the run's policy (e.g. an MLP checkpoint in a Mamba run), or the
            safe loader refuses it (``UnsafeCheckpointError``).
    """
    from humam_legged.rl.config import from_yaml
    from humam_legged.rl.errors import TrainingError
    from humam_legged.rl.training import find_checkpoint, make_runner

    run_dir = Path(run_dir)
    if not (run_dir / "config.yaml").is_file():
        raise TrainingError(f"{run_dir} is not a run directory (no config.yaml)")
    cfg = from_yaml(run_dir / "config.yaml")
    path = find_checkpoint(run_dir, checkpoint)
    cfg.runner.num_envs = 1
    runner = make_runner(cfg, None, quiet=True)
    runner.load(str(path), trust=trust_checkpoint)
    return cfg, runner, path


def rollout_observations(cfg: TrainConfig, actor: torch.nn.Module, count: int, seed: int = 0) -> np.ndarray:
    """(>= count, 39) observations from deterministic rollouts of ``actor`` in the run's task (randomization on)."""
    import torch

    from envs.batched.step_env import StepEnv

    env = StepEnv(cfg.env, num_envs=64, seed=seed)
    obs, rows = env.get_observations(), []
    with torch.inference_mode():
        while sum(len(r) for r in rows) < count:
            rows.append(obs["policy"].numpy().copy())
            obs, _, dones, _ = env.step(actor(obs))
            actor.reset(dones)  # a memory actor's new episodes start from a zero state (a no-op without memory)
    return np.concatenate(rows)


def rollout_sequence(
    cfg: TrainConfig, actor: torch.nn.Module, steps: int = 400, num_envs: int = 16, seed: int = 0
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """A memory actor's deterministic rollout in the run's task (randomization on), its state reset at dones:
    (observations (T, N, obs_dim), dones after each step (T, N), its actions (T, N, A))."""
    import torch

    from envs.batched.step_env import StepEnv

    env = StepEnv(cfg.env, num_envs=num_envs, seed=seed)
    obs, rows, done_rows, action_rows = env.get_observations(), [], [], []
    actor.reset()
    with torch.inference_mode():
        for _ in range(steps):
            rows.append(obs["policy"].numpy().copy())
            actions = actor(obs)
            action_rows.append(actions.numpy().copy())
            obs, _, dones, _ = env.step(actions)
            actor.reset(dones)
            done_rows.append(dones.numpy().astype(bool))
    actor.reset()
    return np.stack(rows), np.stack(done_rows), np.stack(action_rows)


def check_recurrent_export(session, cfg: TrainConfig, actor: torch.nn.Module, steps: int = 400) -> dict[str, float]:
    """The ONNX step of a memory actor against torch over a whole ``steps``-step rollout of 16 envs (episodes end
    and restart inside it): onnxruntime carries the state it returns, zeroed at dones, at batch 16 and at batch 1
    (env 0), and every action is compared with the torch actor's. Returns the errors (absolute, and over each
    step's largest torch action, at least 1)."""
    from humam_legged.policy.state import RecurrentState

    obs, dones, reference = rollout_sequence(cfg, actor, steps)
    names = [i.name for i in session.get_inputs()]
    shapes = [(i.shape[0], i.shape[2]) for i in session.get_inputs()[1:]]
    errors = {}
    for label, cols in (("batch1", slice(0, 1)), (f"batch{obs.shape[1]}", slice(None))):
        memory = RecurrentState(names[1:], shapes, "export check")
        memory.reset(obs[0, cols].shape[0])
        worst_abs = worst_scaled = 0.0
        for t in range(steps):
            feed = {names[0]: obs[t, cols], **dict(zip(names[1:], memory.inputs(obs[t, cols].shape[0]), strict=True))}
            actions, *state = session.run(None, feed)
            memory.update(state)
            memory.reset(dones[t, cols])
            err = np.abs(actions - reference[t, cols])
            scale = np.maximum(1.0, np.abs(reference[t, cols]).max(axis=1, keepdims=True))
            worst_abs, worst_scaled = max(worst_abs, float(err.max())), max(worst_scaled, float((err / scale).max()))
        errors[f"max_abs_err_{label}"], errors[f"max_scaled_err_{label}"] = worst_abs, worst_scaled
    return {**errors, "max_scaled_err": max(v for k, v in errors.items() if k.startswith("max_scaled")),
            "steps": steps, "episode_ends": int(dones.sum())}  # fmt: skip


UNRECORDED_DEFAULTS: dict[str, dict[str, object]] = {
    "sim": {"robot": "jvrc1", "model_file": "", "keep_actuators": False, "action_latency": 0},
    "domain_rand": {"action_latency": [0, 0], "init_joint_noise_dist": "uniform"},
}
"""Env fields an ONNX file records only when they differ from these values: where a policy runs and with what
latency are the user's choice (``--model``, ``--latency-ms``), and the training options added after policies were
shipped read back as these defaults, so the files exported before them match."""


def trained_env(cfg: TrainConfig) -> dict:
    """The run's env config as its ONNX file records it (``UNRECORDED_DEFAULTS`` left out at their defaults)."""
    env = to_plain(dataclasses.asdict(cfg.env))
    for section, defaults in UNRECORDED_DEFAULTS.items():
        for key, default in defaults.items():
            if env[section][key] == default:
                del env[section][key]
    return env


CHECKPOINT_DIGEST_KEY = "checkpoint_sha256"
"""The ONNX metadata key of the SHA-256 of the checkpoint an export came from."""


def checkpoint_digest(path: str | Path) -> str:
    """SHA-256 (hex) of a checkpoint file: what identifies the weights an export came from."""
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


def onnx_metadata(
    cfg: TrainConfig, run_dir: Path, iteration: int, checkpoint: Path | None = None, state=None
) -> dict[str, str]:
    """The metadata a run's ONNX file carries: its interface, the env it was trained in, and its origin
    (``checkpoint``, the file the weights were loaded from, adds its ``checkpoint_sha256``; a memory actor's
    ``state``, a ``StateSpec``, adds ``recurrent_state``: the state's parts, their ONNX names and shapes)."""
    robot = robot_of(cfg.env.sim)
    joints = robot.leg_joints
    metadata = {
        "robot": robot.name,
        "observation_layout": json.dumps(list(observation_layout(robot).obs_names)),
        "action": f"{len(joints)} joint-position offsets (rad) from the nominal pose, joints " + ", ".join(joints),
        "action_smoothing": json.dumps(cfg.env.action_smoothing),
        "nominal_pose": json.dumps(dict(zip(joints, robot.nominal_pose.round(6).tolist(), strict=True))),
        "rates": json.dumps({"control_dt": cfg.env.sim.control_dt, "physics_dt": cfg.env.sim.physics_dt}),
        "env_config": json.dumps(trained_env(cfg)),
        "pd_gains": json.dumps({"kp": robot.kp.tolist(), "kd": robot.kd.tolist()}),
        "task": cfg.task,
        "policy": cfg.policy,
        "training_run": str(run_dir.resolve().name),
        "checkpoint_iteration": str(iteration),
    }
    if checkpoint is not None:
        metadata[CHECKPOINT_DIGEST_KEY] = checkpoint_digest(checkpoint)
    if state is not None:
        metadata["recurrent_state"] = json.dumps(state.to_list())
    return metadata


def exported_checkpoint(onnx_path: str | Path) -> str | None:
    """The checkpoint digest an exported policy records (``onnx_metadata``); None without a readable file.

    What decides whether a run must be exported again (``study.report_study``): file times say nothing once a
    study is cloned, and a run retrained under the same name ends at the same iteration.
    """
    import onnx
    from google.protobuf.message import DecodeError

    if not Path(onnx_path).is_file():
        return None
    try:
        model = onnx.load(str(onnx_path), load_external_data=False)
    except (DecodeError, OSError, ValueError):  # a damaged file is exported again
        return None
    return {entry.key: entry.value for entry in model.metadata_props}.get(CHECKPOINT_DIGEST_KEY)


def export_run(
    run_dir: str | Path,
    output: str | Path,
    checkpoint: str | None = None,
    num_obs: int = 1024,
    trust_checkpoint: bool = False,
) -> dict[str, float]:
    """Export a run's actor to ``output`` and check onnxruntime against torch (``trust_checkpoint``: ``load_run``).

    The check runs ``num_obs`` (>= 1,000) observations from real rollouts through both, at batch 1 and batch
    1024, and raises ``RuntimeError`` if any action differs by more than ``ONNX_TOLERANCE`` times the largest
    magnitude of its observation's torch actions (at least 1): float32 rounding grows with the values, and a
    policy whose actions reach tens of radians (a collapsed one) exports as faithfully as one near the pose.

    A memory actor (``mamba_memory``, ``lstm``, ``gru``) is checked over a whole 400-step rollout instead, its state
    carried by onnxruntime (``check_recurrent_export``).

    Returns:
        ``{"max_abs_err_batch1": ..., "max_abs_err_batch1024": ..., "max_scaled_err": ..., "num_obs": ...}``;
        ``max_scaled_err`` is the worst error over that scale, the figure checked against ``ONNX_TOLERANCE``
        (a memory actor: ``check_recurrent_export``'s figures).
    """
    import onnx
    import onnxruntime as ort
    import torch

    from humam_legged.policy.export import export_policy_onnx, onnx_module

    run_dir = Path(run_dir)
    cfg, runner, path = load_run(run_dir, checkpoint, trust_checkpoint)
    actor = runner.get_inference_policy()
    output = Path(output)
    export_policy_onnx(actor, output)
    model = onnx.load(str(output))
    state = actor.state_spec() if getattr(actor, "is_recurrent", False) else None
    for key, value in onnx_metadata(cfg, run_dir, runner.current_learning_iteration, path, state).items():
        entry = model.metadata_props.add()
        entry.key, entry.value = key, value
    onnx.save(model, str(output))
    options = ort.SessionOptions()
    options.intra_op_num_threads = 1
    session = ort.InferenceSession(str(output), options, providers=["CPUExecutionProvider"])
    if getattr(actor, "is_recurrent", False):
        report = check_recurrent_export(session, cfg, actor)
        if not report["max_scaled_err"] <= ONNX_TOLERANCE:
            raise RuntimeError(
                f"ONNX export of {path} differs from torch over a {report['steps']}-step rollout by "
                f"{report['max_scaled_err']:.3g} of the action's size > {ONNX_TOLERANCE:g}"
            )
        return report

    obs = rollout_observations(cfg, actor, max(num_obs, 1024))
    with torch.inference_mode():
        reference = onnx_module(actor)(torch.from_numpy(obs)).numpy()
    single = np.concatenate([session.run(None, {"obs": obs[i : i + 1]})[0] for i in range(num_obs)])
    batched = session.run(None, {"obs": obs[:1024]})[0]
    scale = np.maximum(1.0, np.abs(reference).max(axis=1, keepdims=True))  # (N, 1): each observation's own
    single_err, batched_err = np.abs(single - reference[:num_obs]), np.abs(batched - reference[:1024])
    scaled = max((single_err / scale[:num_obs]).max(), (batched_err / scale[:1024]).max())
    report = {
        "max_abs_err_batch1": float(single_err.max()),
        "max_abs_err_batch1024": float(batched_err.max()),
        "max_scaled_err": float(scaled),
        "num_obs": int(num_obs),
    }
    if not scaled <= ONNX_TOLERANCE:
        raise RuntimeError(
            f"ONNX export of {path} differs from torch by {scaled:.3g} of the action's size > {ONNX_TOLERANCE:g}"
        )
    return report
