"""Loading trained runs and exporting their actor as a verified, self-describing ONNX file."""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path

import numpy as np
import onnx
import torch

from envs.config import to_plain
from envs.jvrc_env import JvrcStepEnv
from envs.observations import OBS_NAMES
from envs.robot import HALF_SITTING, KD, KP, LEG_JOINTS
from humam_legged.config import TrainConfig, from_yaml
from humam_legged.models import export_policy_onnx, onnx_module
from humam_legged.runner import HumamRunner
from humam_legged.training import TrainingError, find_checkpoint, make_runner

ONNX_TOLERANCE = 1e-5


def load_run(run_dir: str | Path, checkpoint: str | None = None) -> tuple[TrainConfig, HumamRunner, Path]:
    """Rebuild a run's runner from its ``config.yaml`` and load a checkpoint (default: the newest).

    Raises:
        TrainingError: Missing run directory, config or checkpoint.
        ValueError: The checkpoint does not fit the run's policy (e.g. an MLP checkpoint in a Mamba run).
    """
    run_dir = Path(run_dir)
    if not (run_dir / "config.yaml").is_file():
        raise TrainingError(f"{run_dir} is not a run directory (no config.yaml)")
    cfg = from_yaml(run_dir / "config.yaml")
    path = find_checkpoint(run_dir, checkpoint)
    cfg.runner.num_envs = 1
    runner = make_runner(cfg, None, quiet=True)
    runner.load(str(path))
    return cfg, runner, path


def rollout_observations(cfg: TrainConfig, actor: torch.nn.Module, count: int, seed: int = 0) -> np.ndarray:
    """(>= count, 39) observations from deterministic rollouts of ``actor`` in the run's task (randomization on)."""
    env = JvrcStepEnv(cfg.env, num_envs=64, seed=seed)
    obs, rows = env.get_observations(), []
    with torch.inference_mode():
        while sum(len(r) for r in rows) < count:
            rows.append(obs["policy"].numpy().copy())
            obs, _, _, _ = env.step(actor(obs))
    return np.concatenate(rows)


def onnx_metadata(cfg: TrainConfig, run_dir: Path, iteration: int) -> dict[str, str]:
    return {
        "observation_layout": json.dumps(list(OBS_NAMES)),
        "action": "12 joint-position offsets (rad) from the half-sitting pose, joints " + ", ".join(LEG_JOINTS),
        "action_smoothing": json.dumps(cfg.env.action_smoothing),
        "nominal_pose": json.dumps(dict(zip(LEG_JOINTS, HALF_SITTING.round(6).tolist(), strict=True))),
        "rates": json.dumps({"control_dt": cfg.env.sim.control_dt, "physics_dt": cfg.env.sim.physics_dt}),
        "env_config": json.dumps(to_plain(dataclasses.asdict(cfg.env))),
        "pd_gains": json.dumps({"kp": KP.tolist(), "kd": KD.tolist()}),
        "task": cfg.task,
        "policy": cfg.policy,
        "training_run": str(run_dir.resolve().name),
        "checkpoint_iteration": str(iteration),
    }


def export_run(
    run_dir: str | Path, output: str | Path, checkpoint: str | None = None, num_obs: int = 1024
) -> dict[str, float]:
    """Export a run's actor to ``output`` and check onnxruntime against torch.

    The check runs ``num_obs`` (>= 1,000) observations from real rollouts through both, at batch 1 and batch
    1024, and raises ``RuntimeError`` if any action differs by more than ``ONNX_TOLERANCE``.

    Returns:
        ``{"max_abs_err_batch1": ..., "max_abs_err_batch1024": ..., "num_obs": ...}``.
    """
    import onnxruntime as ort

    run_dir = Path(run_dir)
    cfg, runner, path = load_run(run_dir, checkpoint)
    actor = runner.get_inference_policy()
    output = Path(output)
    export_policy_onnx(actor, output)
    model = onnx.load(str(output))
    iteration = torch.load(path, weights_only=False, map_location="cpu")["iter"]
    for key, value in onnx_metadata(cfg, run_dir, iteration).items():
        entry = model.metadata_props.add()
        entry.key, entry.value = key, value
    onnx.save(model, str(output))

    obs = rollout_observations(cfg, actor, max(num_obs, 1024))
    with torch.inference_mode():
        reference = onnx_module(actor)(torch.from_numpy(obs)).numpy()
    options = ort.SessionOptions()
    options.intra_op_num_threads = 1
    session = ort.InferenceSession(str(output), options, providers=["CPUExecutionProvider"])
    single = np.concatenate([session.run(None, {"obs": obs[i : i + 1]})[0] for i in range(num_obs)])
    batched = session.run(None, {"obs": obs[:1024]})[0]
    report = {
        "max_abs_err_batch1": float(np.abs(single - reference[:num_obs]).max()),
        "max_abs_err_batch1024": float(np.abs(batched - reference[:1024]).max()),
        "num_obs": int(num_obs),
    }
    worst = max(report["max_abs_err_batch1"], report["max_abs_err_batch1024"])
    if not worst <= ONNX_TOLERANCE:
        raise RuntimeError(f"ONNX export of {path} differs from torch by {worst:.3g} > {ONNX_TOLERANCE:g}")
    return report
