"""Training entry points shared by ``scripts/train.py``, the benchmarks and the tests."""

from __future__ import annotations

import contextlib
import copy
import io
import os
import random
import shutil
import socket
from pathlib import Path
from typing import Any

import numpy as np
import torch
import yaml

from envs.batched.step_env import StepEnv
from envs.config import apply_overrides
from humam_legged.rl.checkpoints import checkpoint_iteration
from humam_legged.rl.config import TrainConfig, from_yaml, resolve, save_yaml, validate
from humam_legged.rl.errors import TrainingError
from humam_legged.rl.runner import HumamRunner


def parse_set(items: list[str]) -> dict[str, Any]:
    """``["a.b=1", "c=x"]`` -> ``{"a.b": 1, "c": "x"}``; values are parsed as YAML scalars."""
    out: dict[str, Any] = {}
    for item in items:
        key, sep, value = item.partition("=")
        if not sep or not key:
            raise TrainingError(f"--set expects KEY=VALUE, got {item!r}")
        out[key.strip()] = yaml.safe_load(value) if value.strip() else ""
    return out


def find_run(task_dir: Path, load_run: str | None) -> Path:
    """The run directory to resume or replay: ``load_run`` (name or path) or the newest run under ``task_dir``."""
    if load_run:
        path = Path(load_run)
        path = path if path.is_dir() else task_dir / load_run
        if not path.is_dir():
            raise TrainingError(f"run {load_run!r} not found (looked in {task_dir})")
        return path
    if not task_dir.is_dir():
        raise TrainingError(f"no runs: {task_dir} ({task_dir.absolute()}) does not exist; train one or pass --log-dir")
    runs = sorted(p for p in task_dir.glob("*") if p.is_dir() and list(p.glob("model_*.pt")))
    if not runs:
        raise TrainingError(f"no run with checkpoints under {task_dir} ({task_dir.absolute()})")
    return runs[-1]


def find_checkpoint(run_dir: Path, checkpoint: str | None) -> Path:
    """``checkpoint`` as a file name, path or iteration number, or the newest ``model_<it>.pt`` of ``run_dir``."""
    if checkpoint:
        candidates = [Path(checkpoint), run_dir / checkpoint, run_dir / f"model_{checkpoint}.pt"]
        for c in candidates:
            if c.is_file():
                return c
        available = ", ".join(p.name for p in sorted(run_dir.glob("model_*.pt"), key=checkpoint_iteration))
        raise TrainingError(f"checkpoint {checkpoint!r} not found in {run_dir}; available: {available or 'none'}")
    models = sorted(run_dir.glob("model_*.pt"), key=checkpoint_iteration)
    if not models:
        raise TrainingError(f"no checkpoint (model_*.pt) in {run_dir}")
    return models[-1]


MAX_AUTO_RANKS = 8  # beyond this, each rank's share of the envs gets small; pass --ranks to go further


def usable_cores() -> int:
    """Cores this process may run on (a container's CPU set, not the host's count)."""
    return len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else (os.cpu_count() or 1)


def auto_ranks() -> int:
    """Training processes of a plain command on this CPU machine: one per usable core, at most MAX_AUTO_RANKS."""
    return max(1, min(usable_cores(), MAX_AUTO_RANKS))


def free_port() -> int:
    """A free local TCP port for a gloo rendezvous."""
    with socket.socket() as sock:
        sock.bind(("127.0.0.1", 0))
        return sock.getsockname()[1]


def seed_everything(seed: int) -> None:
    random.seed(seed)
    np.random.seed(seed)
    torch.manual_seed(seed)


def make_runner(cfg: TrainConfig, log_dir: str | Path | None, rank: int = 0, quiet: bool = False) -> HumamRunner:
    """Build the env and the runner of ``cfg``; rank ``r`` of a multi-process run uses seed ``seed + 1000 r``.

    ``quiet`` hides rsl-rl's printout of the model structure (for replay and export).
    """
    seed_everything(cfg.seed + 1000 * rank)
    # "0 threads" means all cores; the ranks of one machine split them instead of each taking all of them
    cores = max(1, (os.cpu_count() or 1) // int(os.getenv("LOCAL_WORLD_SIZE", "1")))
    torch.set_num_threads(cfg.runner.torch_threads or cores)
    env_cfg = copy.deepcopy(cfg.env)
    env_cfg.sim.nthread = env_cfg.sim.nthread or cores
    env = StepEnv(env_cfg, num_envs=cfg.runner.num_envs, seed=cfg.seed + 1000 * rank, device="cpu")
    with contextlib.redirect_stdout(io.StringIO()) if quiet else contextlib.nullcontext():
        return HumamRunner(env, cfg.rsl_rl_cfg(), log_dir=str(log_dir) if log_dir else None, device=cfg.device)


def train(
    task: str = "jvrc_forward",
    policy: str = "mamba",
    preset: str = "fast",
    seed: int = 0,
    device: str = "cpu",
    overrides: dict[str, Any] | None = None,
    run_dir: str | Path | None = None,
    resume_from: str | Path | None = None,
    verbose: bool = False,
    trust_checkpoint: bool = False,
) -> HumamRunner:
    """Train until ``runner.max_iterations`` total iterations (a resumed run continues its numbering).

    Writes ``config.yaml``, ``progress.csv``, tensorboard events and ``model_<it>.pt`` into ``run_dir``; a new run
    directory is removed again when the launch fails before its first checkpoint. ``verbose`` prints rsl-rl's
    model summary. ``resume_from`` is read with torch's safe loader unless ``trust_checkpoint``.
    """
    rank = int(os.getenv("RANK", "0"))
    overrides = dict(overrides or {})
    if resume_from is not None:
        run_dir = Path(resume_from).parent if run_dir is None else Path(run_dir)
        saved = from_yaml(Path(run_dir) / "config.yaml")
        if saved.task != task or saved.policy != policy:
            raise TrainingError(
                f"run {run_dir} was trained with --task {saved.task} --policy {saved.policy}, not {task}/{policy}"
            )
        cfg = validate(apply_overrides(saved, overrides))
    else:
        cfg = resolve(task, policy, preset, {"seed": seed, "device": device, **overrides})
    cfg.runner.num_ranks = int(os.getenv("WORLD_SIZE", "1"))
    log_dir = Path(run_dir) if (run_dir is not None and rank == 0) else None
    created = None  # the outermost directory this launch creates, removed again if the launch fails
    if log_dir is not None and not log_dir.exists():
        created = log_dir
        while not created.parent.exists():
            created = created.parent
    if log_dir is not None:
        log_dir.mkdir(parents=True, exist_ok=True)
        save_yaml(cfg, log_dir / "config.yaml")
    try:
        return _train(cfg, log_dir, rank, resume_from, overrides, verbose, trust_checkpoint)
    except BaseException:
        if created is not None and not list(log_dir.glob("model_*.pt")):  # a failed launch leaves nothing behind
            shutil.rmtree(log_dir, ignore_errors=True)
            parent = log_dir.parent
            while created in (parent, *parent.parents):  # the parents it made, while empty (another run's stay)
                try:
                    parent.rmdir()
                except OSError:
                    break
                parent = parent.parent
        raise


def start_lines(cfg: TrainConfig, log_dir: Path | None, resume_from: str | Path | None) -> str:
    """What the run is, in a few lines: printed before anything else."""
    world = cfg.runner.num_ranks
    per_iteration = cfg.runner.num_envs * world * cfg.runner.num_steps_per_env
    ranks = f"{world} ranks x {cfg.runner.num_envs} envs" if world > 1 else f"1 process, {cfg.runner.num_envs} envs"
    lines = [
        f"humam-legged: {cfg.policy} policy on {cfg.task}, preset {cfg.preset}, seed {cfg.seed}, device {cfg.device}",
        f"  {ranks}, {cfg.runner.num_steps_per_env} steps per iteration ({per_iteration:,} samples), "
        f"{cfg.runner.max_iterations} iterations in all",
    ]
    if log_dir is not None:
        lines.append(f"  run directory: {log_dir} (config.yaml, progress.csv, model_<it>.pt, tensorboard events)")
    if resume_from is not None:
        lines.append(f"  resuming from {resume_from}")
    return "\n".join(lines)


def _train(
    cfg: TrainConfig,
    log_dir: Path | None,
    rank: int,
    resume_from: str | Path | None,
    overrides: dict[str, Any],
    verbose: bool,
    trust_checkpoint: bool,
) -> HumamRunner:
    if rank == 0:
        print(start_lines(cfg, log_dir, resume_from), flush=True)
    runner = make_runner(cfg, log_dir, rank, quiet=not verbose)
    if resume_from is None and cfg.runner.init_checkpoint:
        runner.init_from(cfg.runner.init_checkpoint, trust=trust_checkpoint)
        if rank == 0:
            print(f"Starting from the actor, critic and optimizer of {cfg.runner.init_checkpoint} (iteration 0)")
    if resume_from is not None:
        runner.load(str(resume_from), trust=trust_checkpoint, envs=True)
        if "algorithm.learning_rate" in overrides:
            # rsl-rl restores the checkpoint's optimizer learning rate; an explicit override wins
            runner.alg.initial_learning_rate = cfg.algorithm.learning_rate
            runner.alg.set_learning_rate(cfg.algorithm.learning_rate)
        restored = len(runner.episode_windows)
        if rank == 0 and runner.env_restored:
            print(f"Resuming {resume_from} at iteration {runner.next_iteration}: the envs go on where they stopped")
        elif rank == 0:
            print(
                f"Resuming {resume_from} at iteration {runner.next_iteration}: the checkpoint holds no state of these "
                f"envs, so every env restarts; {restored} episodes' statistics restored from it and held for "
                f"{runner.held_iterations} iterations (an episode length; the first episodes to end after a restart "
                "are the falls), episode starts staggered"
            )
    remaining = cfg.runner.max_iterations - runner.next_iteration
    if remaining <= 0:
        if rank == 0:
            print(f"Nothing to do: the run has {runner.next_iteration} of {cfg.runner.max_iterations} iterations")
        return runner
    # A resume without the envs' state staggers its episode starts too (all envs restart at step 0), which keeps
    # time-outs spread over iterations as before the stop; the checkpoint's episode statistics bridge the restart.
    runner.learn(remaining, init_at_random_ep_len=cfg.runner.init_at_random_ep_len)
    return runner
