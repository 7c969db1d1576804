"""Training-iteration benchmark: collection vs learning time for the Mamba and MLP policies under a preset.

Both policies are measured in one run, with the same env, preset and machine. Each row reports the median
over ``--iterations`` timed PPO iterations (after one warm-up iteration).

Usage:
    python scripts/bench_train.py [--preset fast] [--task jvrc_forward] [--iterations 4] [--json]
        [--set KEY=VALUE ...]
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import sys

sys.path.insert(0, os.path.join(os.path.dirname(__file__), ".."))

import envs  # noqa: E402
from humam_legged.config import POLICIES, presets, resolve  # noqa: E402
from humam_legged.training import make_runner, parse_set  # noqa: E402


def measure(task: str, policy: str, preset: str, iterations: int, overrides: dict) -> dict:
    cfg = resolve(task, policy, preset, overrides)
    runner = make_runner(cfg, log_dir=None)
    runner.learn(1 + iterations)
    timings = runner.timings[1:]
    collect = statistics.median(t[0] for t in timings)
    learn = statistics.median(t[1] for t in timings)
    samples = cfg.runner.num_envs * cfg.runner.num_steps_per_env
    return {
        "policy": policy,
        "preset": preset,
        "task": task,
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


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--task", default="jvrc_forward", choices=envs.TASKS)
    parser.add_argument("--preset", default="fast", choices=presets())
    parser.add_argument("--policies", nargs="+", default=list(POLICIES), choices=POLICIES)
    parser.add_argument("--iterations", type=int, default=4, help="timed iterations per policy")
    parser.add_argument("--set", action="append", default=[], metavar="KEY=VALUE")
    parser.add_argument("--json", action="store_true", help="print one line holding a JSON list of rows")
    args = parser.parse_args()
    overrides = parse_set(args.set)
    rows = [measure(args.task, p, args.preset, args.iterations, overrides) for p in args.policies]
    if args.json:
        print(json.dumps(rows))
        return
    print(
        f"{'policy':>7} {'preset':>7} {'samples/it':>10} {'collect s':>9} {'learn s':>8} {'share':>6} {'samples/s':>9}"
    )
    for r in rows:
        print(
            f"{r['policy']:>7} {r['preset']:>7} {r['samples_per_iteration']:>10} {r['collect_s']:>9.2f}"
            f" {r['learn_s']:>8.2f} {r['learn_share']:>6.2f} {r['samples_per_s']:>9.0f}"
        )


if __name__ == "__main__":
    main()
