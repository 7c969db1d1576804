"""Training-iteration benchmark: collection vs learning time of every policy under a preset.

The policies (default ``mamba`` and ``mlp``; also the memory actors ``mamba_memory``, ``lstm``, ``gru``) are
measured in one run, with the same env, preset and machine. Each row reports the median
over ``--iterations`` timed PPO iterations (after one warm-up iteration). ``--ranks 1 2`` also measures each
policy as K processes (gloo, as ``torchrun --nproc_per_node=K`` runs it) that split the preset's envs and the
cores, so every row collects the same samples per iteration; K-rank rows report rank 0's timings. Every row
runs in fresh processes, so each policy compiles its own graphs.

``--launchers`` instead times the two command lines end to end: the README's plain ``python scripts/train.py``
(which starts one rank per core itself) against ``torchrun --standalone --nproc_per_node=K scripts/train.py
--num-envs <envs / K>``; samples/s is the median over the iterations after warm-up, read from each run's
``progress.csv``.

Usage:
    python scripts/bench_train.py [--preset fast] [--task jvrc_forward] [--iterations 4] [--ranks 1 2] [--json]
        [--set KEY=VALUE ...]
    python scripts/bench_train.py --launchers --iterations 20 [--policies mamba]
"""

from __future__ import annotations

import argparse
import json
import multiprocessing as mp
import os
import statistics
import sys

import envs
from humam_legged.rl.config import POLICIES, presets, resolve
from humam_legged.rl.training import auto_ranks, free_port, make_runner, parse_set, usable_cores


def _timings(task: str, policy: str, preset: str, iterations: int, overrides: dict, rank: int = 0) -> list:
    """(collect s, learn s) of each timed iteration of one process (rank ``rank`` of a multi-process run)."""
    runner = make_runner(resolve(task, policy, preset, overrides), log_dir=None, rank=rank, quiet=rank > 0)
    runner.learn(1 + iterations)
    return runner.timings[1:]


def _rank_main(rank: int, ranks: int, port: int, args: tuple, queue) -> None:
    if ranks > 1:
        os.environ.update(
            RANK=str(rank),
            LOCAL_RANK=str(rank),
            WORLD_SIZE=str(ranks),
            LOCAL_WORLD_SIZE=str(ranks),
            MASTER_ADDR="127.0.0.1",
            MASTER_PORT=str(port),
        )
    queue.put((rank, _timings(*args, rank=rank)))


def _spawned_timings(ranks: int, args: tuple) -> list:
    """Rank 0's timings from ``ranks`` fresh processes; a fresh process also compiles its graphs from scratch
    (in one process, the second policy ran into torch.compile's recompile limit)."""
    port = free_port()
    ctx = mp.get_context("spawn")
    queue = ctx.Queue()
    procs = [ctx.Process(target=_rank_main, args=(r, ranks, port, args, queue)) for r in range(ranks)]
    for p in procs:
        p.start()
    results = dict(queue.get() for _ in procs)
    for p in procs:
        p.join()
        if p.exitcode != 0:
            raise RuntimeError(f"benchmark rank process exited with code {p.exitcode}")
    return results[0]


def measure(task: str, policy: str, preset: str, iterations: int, overrides: dict, ranks: int = 1) -> dict:
    cfg = resolve(task, policy, preset, overrides)
    if ranks > 1:
        per_rank = cfg.runner.num_envs // ranks
        if per_rank * ranks != cfg.runner.num_envs:
            raise SystemExit(f"--ranks {ranks} does not divide num_envs={cfg.runner.num_envs}")
        overrides = {**overrides, "runner.num_envs": per_rank}
    timings = _spawned_timings(ranks, (task, policy, preset, iterations, overrides))
    collect = statistics.median(t[0] for t in timings)
    learn = statistics.median(t[1] for t in timings)
    samples = cfg.runner.num_envs * cfg.runner.num_steps_per_env
    return {
        "policy": policy,
        "preset": preset,
        "task": task,
        "ranks": ranks,
        "num_envs": cfg.runner.num_envs,
        "samples_per_iteration": samples,
        "epochs": cfg.algorithm.num_learning_epochs,
        "minibatch": samples // cfg.algorithm.num_mini_batches,
        "collect_s": round(collect, 3),
        "learn_s": round(learn, 3),
        "iteration_s": round(collect + learn, 3),
        "learn_share": round(learn / (collect + learn), 3),
        "samples_per_s": round(samples / (collect + learn), 1),
    }


def measure_launchers(task: str, policy: str, preset: str, iterations: int, overrides: dict) -> list[dict]:
    """Time the plain train command and the equivalent torchrun command (one after the other, same machine)."""
    import csv
    import subprocess
    import tempfile
    from pathlib import Path

    cfg = resolve(task, policy, preset, overrides)
    ranks = auto_ranks()  # what the plain command starts
    script = os.path.join(os.path.dirname(os.path.abspath(__file__)), "train.py")
    sets = [f"--set={k}={v}" for k, v in overrides.items()]
    common = ["--task", task, "--policy", policy, "--preset", preset, "--max-iterations", str(2 + iterations), *sets]
    torchrun = [sys.executable, "-m", "torch.distributed.run", "--standalone", f"--nproc_per_node={ranks}"]
    launchers = {
        "plain": [sys.executable, script, *common],
        "torchrun": [*torchrun, script, *common, "--num-envs", str(cfg.runner.num_envs // ranks)],
    }
    rows = []
    for name, cmd in launchers.items():
        with tempfile.TemporaryDirectory() as log_dir:
            env = {**os.environ, "OMP_NUM_THREADS": str(max(1, usable_cores() // ranks))}
            subprocess.run([*cmd, "--log-dir", log_dir], check=True, capture_output=True, env=env)
            progress = next(Path(log_dir).rglob("progress.csv"))
            timed = list(csv.DictReader(progress.open()))[2:]  # after the warm-up (compilation) iterations
        rates = [float(r["fps"]) for r in timed]
        rows.append({"launcher": name, "policy": policy, "ranks": ranks, "samples_per_s": statistics.median(rates)})
    return rows


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--task", default="jvrc_forward", choices=envs.TASKS)
    parser.add_argument("--preset", default="fast", choices=presets())
    parser.add_argument("--policies", nargs="+", default=["mamba", "mlp"], choices=POLICIES)
    parser.add_argument("--iterations", type=int, default=4, help="timed iterations per policy")
    parser.add_argument("--ranks", nargs="+", type=int, default=[1], help="process counts to measure (e.g. 1 2)")
    parser.add_argument("--set", action="append", default=[], metavar="KEY=VALUE")
    parser.add_argument("--json", action="store_true", help="print one line holding a JSON list of rows")
    parser.add_argument("--launchers", action="store_true", help="time the plain command against torchrun")
    args = parser.parse_args()
    overrides = parse_set(args.set)
    if args.launchers:
        rows = []
        for policy in args.policies:
            rows += measure_launchers(args.task, policy, args.preset, args.iterations, overrides)
        if args.json:
            print(json.dumps(rows))
            return
        print(f"{'policy':>7} {'launcher':>9} {'ranks':>5} {'samples/s':>9} {'vs torchrun':>11}")
        for r in rows:
            ref = next(o["samples_per_s"] for o in rows if o["policy"] == r["policy"] and o["launcher"] == "torchrun")
            print(
                f"{r['policy']:>7} {r['launcher']:>9} {r['ranks']:>5} {r['samples_per_s']:>9.0f} "
                f"{r['samples_per_s'] / ref:>11.3f}"
            )
        return
    if any(k < 1 for k in args.ranks):
        parser.error(f"--ranks must be positive, got {args.ranks}")
    rows = [
        measure(args.task, policy, args.preset, args.iterations, overrides, ranks)
        for policy in args.policies
        for ranks in args.ranks
    ]
    if args.json:
        print(json.dumps(rows))
        return
    print(
        f"{'policy':>12} {'preset':>7} {'ranks':>5} {'samples/it':>10} {'collect s':>9} {'learn s':>8} {'share':>6}"
        f" {'samples/s':>9}"
    )
    for r in rows:
        print(
            f"{r['policy']:>12} {r['preset']:>7} {r['ranks']:>5} {r['samples_per_iteration']:>10}"
            f" {r['collect_s']:>9.2f} {r['learn_s']:>8.2f} {r['learn_share']:>6.2f} {r['samples_per_s']:>9.0f}"
        )


if __name__ == "__main__":
    main()
