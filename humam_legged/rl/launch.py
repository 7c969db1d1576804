"""The training command (``scripts/train.py``): its flags turned into overrides and a run directory, the ranks of a
plain command on CPU spawned as one gloo group on this machine (what ``torchrun --standalone`` does, without its
agent), and the training itself.
"""

from __future__ import annotations

import datetime
import os
import signal
import subprocess
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path

from envs.config import apply_overrides
from humam_legged.rl.checkpoints import read_checkpoint
from humam_legged.rl.config import from_yaml, resolve, validate
from humam_legged.rl.training import (
    TrainingError,
    auto_ranks,
    find_checkpoint,
    find_run,
    free_port,
    parse_set,
    train,
    usable_cores,
)


@dataclass
class TrainSettings:
    """The fields of ``scripts/train.py``'s flags (see its ``--help``); None: the preset's, or the resumed run's."""

    task: str = "jvrc_forward"
    policy: str = "mamba"
    preset: str = "fast"
    num_envs: int | None = None
    max_iterations: int | None = None
    seed: int | None = None
    device: str | None = None
    log_dir: str = "logs"
    run_name: str = ""
    resume: bool = False
    load_run: str | None = None
    checkpoint: str | None = None
    trust_checkpoint: bool = False
    init_from: str | None = None
    set: list[str] = field(default_factory=list)
    verbose: bool = False
    ranks: int | None = None


def launch_ranks(args: TrainSettings, overrides: dict, run_dir: Path | None) -> tuple[int, int | None]:
    """How many processes to train with and the envs each gets (None: as configured) for a plain command."""
    if args.resume:
        saved = validate(apply_overrides(from_yaml(run_dir / "config.yaml"), overrides))  # before any spawn
        if args.ranks and args.ranks != saved.runner.num_ranks and args.num_envs is None:
            print(
                f"warning: {run_dir} was trained as {saved.runner.num_ranks} rank(s) x {saved.runner.num_envs} envs; "
                f"--ranks {args.ranks} changes the samples per iteration (pass --num-envs to keep them)",
                file=sys.stderr,
            )
        return (args.ranks or saved.runner.num_ranks), None  # num_envs in the saved config is per process already
    cfg = resolve(args.task, args.policy, args.preset, overrides)  # also validates the command before any spawn
    if not cfg.device.startswith("cpu"):
        return 1, None
    ranks = args.ranks or auto_ranks()
    if args.num_envs is not None or ranks == 1:
        return ranks, None
    if cfg.runner.num_envs % ranks:
        raise TrainingError(f"{cfg.runner.num_envs} envs do not split over {ranks} ranks; pass --ranks or --num-envs")
    return ranks, cfg.runner.num_envs // ranks


def spawn_ranks(script: str | Path, argv: list[str], ranks: int, envs_per_rank: int | None) -> int:
    """Run ``script`` with ``argv`` as ``ranks`` processes of one gloo group on this machine (what ``torchrun
    --standalone`` does, without its agent); returns the exit code, 130 after a Ctrl-C.

    A terminal's Ctrl-C reaches every process: the ranks finish the iteration, agree to stop, save and exit, while
    this process waits for them (a SIGINT sent to this process alone is passed on). When a rank fails, the others
    are stopped instead of waiting in a collective for it.
    """
    port = free_port()
    cmd = [sys.executable, str(script), *argv, *(["--num-envs", str(envs_per_rank)] if envs_per_rank else [])]
    base = {
        **os.environ,
        "WORLD_SIZE": str(ranks),
        "LOCAL_WORLD_SIZE": str(ranks),
        "MASTER_ADDR": "127.0.0.1",
        "MASTER_PORT": str(port),
        "OMP_NUM_THREADS": os.getenv("OMP_NUM_THREADS", str(max(1, usable_cores() // ranks))),
    }
    procs = [subprocess.Popen(cmd, env={**base, "RANK": str(r), "LOCAL_RANK": str(r)}) for r in range(ranks)]
    interrupted = []

    def forward(signum, frame) -> None:
        interrupted.append(True)
        for proc in procs:
            if proc.poll() is None:
                proc.send_signal(signal.SIGINT)

    previous = signal.signal(signal.SIGINT, forward)
    try:
        while any(proc.poll() is None for proc in procs):
            if any(proc.returncode not in (None, 0) for proc in procs):
                for proc in procs:
                    if proc.poll() is None:
                        proc.terminate()
            time.sleep(0.2)
    finally:
        signal.signal(signal.SIGINT, previous)
    failed = [proc.returncode for proc in procs if proc.returncode != 0]
    return failed[0] if failed else (130 if interrupted else 0)


def run_training(args: TrainSettings, script: str | Path, argv: list[str]) -> int:
    """Train as ``args`` say: in this process, or (a plain command on CPU with more than one rank) as ranks that
    rerun ``script`` with ``argv``. Returns the exit code: 0, or 130 after a Ctrl-C (a rank under a launcher
    returns 0 and leaves it to the launcher).

    Raises:
        TrainingError, ValueError, FileNotFoundError: Bad flags, run, checkpoint or ``--set`` value.
    """
    overrides = parse_set(args.set)
    if args.num_envs is not None:
        overrides["runner.num_envs"] = args.num_envs
    if args.max_iterations is not None:
        overrides["runner.max_iterations"] = args.max_iterations
    for key in ("seed", "device"):
        if getattr(args, key) is not None:
            overrides[key] = getattr(args, key)
    if args.init_from is not None:
        if args.resume:
            raise TrainingError("--init-from starts a new run; --resume continues one: pass one of them")
        if not Path(args.init_from).is_file():
            raise FileNotFoundError(f"--init-from: checkpoint not found: {args.init_from}")
        read_checkpoint(args.init_from, trust=args.trust_checkpoint)  # refused here once, not in every rank
        overrides["runner.init_checkpoint"] = str(args.init_from)
    resume_from = None
    run_dir = None
    if args.resume or args.load_run or args.checkpoint:
        if not args.resume:
            raise TrainingError("--load-run/--checkpoint need --resume (to replay a policy use scripts/play.py)")
        run_dir = find_run(Path(args.log_dir) / args.task, args.load_run)
        resume_from = find_checkpoint(run_dir, args.checkpoint)
        read_checkpoint(resume_from, trust=args.trust_checkpoint)  # refused here once, not in every rank
    if args.ranks is not None and args.ranks < 1:
        raise TrainingError(f"--ranks must be >= 1, got {args.ranks}")
    if "WORLD_SIZE" not in os.environ:
        ranks, envs_per_rank = launch_ranks(args, overrides, run_dir)
        if ranks > 1:
            return spawn_ranks(script, argv, ranks, envs_per_rank)
    if resume_from is None:
        stamp = datetime.datetime.now().strftime("%Y-%m-%d_%H-%M-%S")
        name = f"{stamp}_{args.run_name}" if args.run_name else stamp
        run_dir = Path(args.log_dir) / args.task / name
    runner = train(
        task=args.task,
        policy=args.policy,
        preset=args.preset,
        overrides=overrides,
        run_dir=run_dir,
        resume_from=resume_from,
        verbose=args.verbose,
        trust_checkpoint=args.trust_checkpoint,
    )
    if runner.interrupted and "WORLD_SIZE" not in os.environ:
        return 130  # 128 + SIGINT, as a shell reports a Ctrl-C (ranks exit 0 and leave it to their launcher)
    return 0
