"""Study throughput: ``study.py --jobs K`` for several K on the same machine, one policy and preset per table.

Each K trains the same small study (one policy, ``--seeds``, ``--iterations`` PPO iterations per run) from scratch
in a temporary directory with ``humam_legged.study.runs.train_all``, exactly as ``scripts/study.py --jobs K`` trains.
Two figures per K:

- end to end: every run's env samples over the wall-clock time of the whole study (process start, env build and
  any compilation included);
- steady: the summed samples/s of the runs, each over its iterations after ``--warmup`` (while K runs share the
  machine; for K = 1 the runs' mean).

It then compares each K's curves with K = 1's, run by run, iteration by iteration: the runs differ only in their
thread counts (the cores are split between the jobs), which changes float rounding in torch's kernels, not the
maths. The table gives the first iteration whose training return differs and the largest relative difference of
the iteration-0 losses.

Usage:
    python scripts/bench_study.py --preset paper --policy mamba --iterations 30 [--jobs 1 2] [--seeds 0 1]
        [--set KEY=VALUE ...]
"""

from __future__ import annotations

import argparse
import json
import tempfile
import time
from pathlib import Path

import numpy as np

import envs
from humam_legged.evaluation.metrics import read_progress
from humam_legged.rl.config import POLICIES, presets
from humam_legged.rl.training import parse_set
from humam_legged.study.runs import StudySpec, member_name, prepare, train_all


def steady_rate(progress: dict[str, np.ndarray], warmup: int) -> float:
    """Samples/s over the iterations after ``warmup`` (from the wall clock of the progress rows)."""
    samples, wall = progress["env_samples"], progress["wall_s"]
    return float((samples[-1] - samples[warmup - 1]) / (wall[-1] - wall[warmup - 1]))


def first_difference(a: dict[str, np.ndarray], b: dict[str, np.ndarray], key: str) -> int | None:
    """The first iteration at which column ``key`` differs between two runs (None: never; NaN equals NaN)."""
    n = min(len(a[key]), len(b[key]))
    same = np.isclose(a[key][:n], b[key][:n], rtol=0.0, atol=0.0, equal_nan=True)
    return None if same.all() else int(np.argmin(same))


def measure(args: argparse.Namespace, jobs: int, root: Path) -> dict:
    out = root / f"jobs{jobs}"
    spec = StudySpec(args.task, [args.policy], args.seeds, 1, args.preset, parse_set(args.set))
    spec.budget_samples = args.iterations * spec.samples_per_iteration()
    prepare(out, spec)
    start = time.monotonic()
    train_all(out, spec, jobs=jobs, poll_s=3600.0, log=lambda message: None)
    wall = time.monotonic() - start
    runs = {s: read_progress(out / "runs" / member_name(args.policy, s) / "progress.csv") for s in args.seeds}
    return {"jobs": jobs, "wall_s": wall, "samples": spec.budget_samples * len(args.seeds), "runs": runs}


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--task", default="jvrc_mixed", choices=envs.TASKS)
    p.add_argument("--preset", default="paper", choices=presets())
    p.add_argument("--policy", default="mamba", choices=POLICIES)
    p.add_argument("--seeds", nargs="+", type=int, default=[0, 1], help="runs per study (default 0 1)")
    p.add_argument("--iterations", type=int, default=30, help="PPO iterations per run (default 30)")
    p.add_argument("--warmup", type=int, default=3, help="iterations left out of the steady rate (default 3)")
    p.add_argument("--jobs", nargs="+", type=int, default=[1, 2], help="values of --jobs to compare (default 1 2)")
    p.add_argument("--set", action="append", default=[], metavar="KEY=VALUE", help="config override for every run")
    p.add_argument("--json", action="store_true", help="also print one line holding the rows as JSON")
    args = p.parse_args()
    if args.iterations <= args.warmup or args.warmup < 1:
        p.error(f"--iterations ({args.iterations}) must exceed --warmup ({args.warmup}), which must be >= 1")
    if any(k < 1 for k in args.jobs) or 1 not in args.jobs:
        p.error(f"--jobs must be positive and include 1 (the reference), got {args.jobs}")
    with tempfile.TemporaryDirectory() as tmp:
        results = [measure(args, k, Path(tmp)) for k in args.jobs]
    reference = next(r for r in results if r["jobs"] == 1)
    rows = []
    for r in results:
        rates = [steady_rate(rows_, args.warmup) for rows_ in r["runs"].values()]
        steady = sum(rates) if r["jobs"] > 1 else sum(rates) / len(rates)
        differs = [first_difference(reference["runs"][s], r["runs"][s], "mean_return") for s in args.seeds]
        loss_gap = max(
            abs(r["runs"][s][k][0] - reference["runs"][s][k][0]) / max(abs(reference["runs"][s][k][0]), 1e-12)
            for s in args.seeds
            for k in ("Loss/value", "Loss/surrogate")
        )
        rows.append(
            {
                "policy": args.policy,
                "preset": args.preset,
                "jobs": r["jobs"],
                "runs": len(args.seeds),
                "iterations": args.iterations,
                "end_to_end_samples_per_s": round(r["samples"] / r["wall_s"], 1),
                "steady_samples_per_s": round(steady, 1),
                "first_return_difference": differs,
                "iteration0_loss_rel_gap": float(loss_gap),
            }
        )
    for row in rows:
        row["end_to_end_gain"] = round(row["end_to_end_samples_per_s"] / rows[0]["end_to_end_samples_per_s"], 3)
        row["steady_gain"] = round(row["steady_samples_per_s"] / rows[0]["steady_samples_per_s"], 3)
    print(
        f"{'policy':>7} {'preset':>7} {'jobs':>4} {'end-to-end/s':>12} {'gain':>6} {'steady/s':>9} {'gain':>6} "
        f"{'first return diff':>17} {'it-0 loss gap':>13}"
    )
    for r in rows:
        differs = ",".join("-" if d is None else str(d) for d in r["first_return_difference"])
        print(
            f"{r['policy']:>7} {r['preset']:>7} {r['jobs']:>4} {r['end_to_end_samples_per_s']:>12.0f} "
            f"{r['end_to_end_gain']:>6.3f} {r['steady_samples_per_s']:>9.0f} {r['steady_gain']:>6.3f} "
            f"{differs:>17} {r['iteration0_loss_rel_gap']:>13.1e}"
        )
    if args.json:
        print(json.dumps(rows))


if __name__ == "__main__":
    main()
