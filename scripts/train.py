"""Train a HuMam (Mamba) or MLP policy on a JVRC-1 stepping task with rsl-rl's PPO.

Examples:
    python scripts/train.py --task jvrc_forward
    python scripts/train.py --task jvrc_mixed --policy mlp --preset paper --seed 1
    python scripts/train.py --task jvrc_forward --set algorithm.learning_rate=3e-4 --set env.domain_rand.enabled=false
    python scripts/train.py --task jvrc_forward --resume                # newest run of the task, newest checkpoint
    torchrun --nproc_per_node=2 scripts/train.py --task jvrc_forward   # one batched env per rank, gloo on CPU
"""

from __future__ import annotations

import argparse
import datetime
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import envs
from humam_legged.rl.checkpoints import add_trust_argument, read_checkpoint
from humam_legged.rl.config import POLICIES, from_yaml, presets, resolve
from humam_legged.rl.training import (
    MAX_AUTO_RANKS,
    TrainingError,
    auto_ranks,
    find_checkpoint,
    find_run,
    free_port,
    parse_set,
    train,
    usable_cores,
)


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--task", default="jvrc_forward", help=f"one of: {', '.join(envs.TASKS)}")
    p.add_argument("--policy", default="mamba", help=f"one of: {', '.join(POLICIES)}")
    p.add_argument("--preset", default="fast", help=f"one of: {', '.join(presets())}")
    p.add_argument("--num-envs", type=int, help="envs per process (overrides the preset)")
    p.add_argument("--max-iterations", type=int, help="total PPO iterations of the run; a resumed run continues to it")
    p.add_argument("--seed", type=int, help="seed of env and learner (default 0; a resumed run keeps its own)")
    p.add_argument("--device", help="torch device of the learner, e.g. cpu or cuda:0 (default cpu)")
    p.add_argument("--log-dir", default="logs", help="root of the run directories (logs/<task>/<time>_<name>)")
    p.add_argument("--run-name", default="", help="suffix of the run directory")
    p.add_argument("--resume", action="store_true", help="continue a run (in its own directory)")
    p.add_argument("--load-run", help="run directory name or path to resume (default: newest of the task)")
    p.add_argument("--checkpoint", help="checkpoint file name or iteration (default: newest)")
    add_trust_argument(p)
    p.add_argument("--set", action="append", default=[], metavar="KEY=VALUE", help="override any config field")
    p.add_argument("--verbose", action="store_true", help="print rsl-rl's summary of the actor and critic models")
    p.add_argument(
        "--ranks", type=int, help=f"training processes on CPU, the envs split between them (default: one per core, "
        f"at most {MAX_AUTO_RANKS}; a resumed run keeps its own; 1: train in this process). Under torchrun, ignored"
    )  # fmt: skip
    return p


def launch_ranks(args: argparse.Namespace, overrides: dict, run_dir: Path | None) -> tuple[int, int | None]:
    """How many processes to train with and the envs each gets (None: as configured) for a plain command."""
    if args.resume:
        saved = from_yaml(run_dir / "config.yaml")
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


def spawn_ranks(argv: list[str], ranks: int, envs_per_rank: int | None) -> int:
    """Run this command as ``ranks`` processes of one gloo group on this machine (what ``torchrun --standalone``
    does, without its agent); returns the exit code, 130 after a Ctrl-C.

    A terminal's Ctrl-C reaches every process: the ranks finish the iteration, agree to stop, save and exit, while
    this process waits for them (a SIGINT sent to this process alone is passed on). When a rank fails, the others
    are stopped instead of waiting in a collective for it.
    """
    port = free_port()
    cmd = [sys.executable, __file__, *argv, *(["--num-envs", str(envs_per_rank)] if envs_per_rank else [])]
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


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        overrides = parse_set(args.set)
        if args.num_envs is not None:
            overrides["runner.num_envs"] = args.num_envs
        if args.max_iterations is not None:
            overrides["runner.max_iterations"] = args.max_iterations
        for key in ("seed", "device"):
            if getattr(args, key) is not None:
                overrides[key] = getattr(args, key)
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
                return spawn_ranks(sys.argv[1:] if argv is None else argv, ranks, envs_per_rank)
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
    except (TrainingError, ValueError, FileNotFoundError) as err:
        parser.exit(2, f"{parser.prog}: error: {err}\n")
    if runner.interrupted and "WORLD_SIZE" not in os.environ:
        return 130  # 128 + SIGINT, as a shell reports a Ctrl-C (ranks exit 0 and leave it to their launcher)
    return 0


if __name__ == "__main__":
    sys.exit(main())
