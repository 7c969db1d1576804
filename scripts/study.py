"""The multi-seed Mamba-vs-MLP experiment: train every (policy, seed) pair, evaluate, write the report.

Every run gets identical settings and the same env-sample budget. Rerunning the same command skips finished
runs and resumes an interrupted one; Ctrl-C, or the time limit of ``--stop-after``, leaves a checkpoint in every
running run and a report of how far the study got. Each run keeps only its newest checkpoint, so the study
directory can be committed and resumed from a fresh clone.

Examples:
    python scripts/study.py --task jvrc_mixed --policies mamba mlp --seeds 0 1 2 --budget-samples 2000000
    python scripts/study.py --out studies/forward --task jvrc_forward --seeds 0 1 --budget-samples 5e6 --jobs 2
    python scripts/study.py --out docs/results/study-mixed --task jvrc_mixed --seeds 0 1 2 --budget-samples 20e6 \
        --stop-after 150                                                 # then commit the directory, rerun
    python scripts/study.py --out studies/forward --report-only        # the report of what is there now
"""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

import envs
from humam_legged.evaluation.evaluate import EVAL_TASKS, check_tasks
from humam_legged.rl.config import POLICIES, presets
from humam_legged.rl.errors import TrainingError
from humam_legged.rl.training import parse_set
from humam_legged.study.runs import StudySpec, prepare, report_study, train_all


def budget(text: str) -> int:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"invalid budget {text!r}: expected a number of env samples") from None
    if not (math.isfinite(value) and value >= 1 and value == int(value)):
        raise argparse.ArgumentTypeError(f"invalid budget {text!r}: expected a positive whole number of samples")
    return int(value)


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--task", default="jvrc_mixed", help=f"training task, one of: {', '.join(envs.TASKS)}")
    p.add_argument(
        "--policies", nargs="+", default=["mamba", "mlp"], help=f"of: {', '.join(POLICIES)} (default: the paper's pair)"
    )
    p.add_argument("--seeds", nargs="+", type=int, default=[0, 1, 2])
    p.add_argument("--budget-samples", type=budget, help="env samples per run (e.g. 2e6); required to train")
    p.add_argument("--preset", default="fast", help=f"one of: {', '.join(presets())}")
    p.add_argument("--set", action="append", default=[], metavar="KEY=VALUE", help="config override for every run")
    p.add_argument("--out", default="studies/study", help="study directory (default: studies/study)")
    p.add_argument("--jobs", type=int, default=1, help="runs trained side by side (cores are split between them)")
    p.add_argument(
        "--threads",
        type=int,
        help="torch and MuJoCo threads per run (default: the cores split between the jobs; with --jobs 1, every "
        "core); not part of the study's spec, so a stop may use another",
    )
    p.add_argument("--eval-tasks", nargs="+", default=list(EVAL_TASKS), help="tasks of the evaluation")
    p.add_argument("--eval-steps", type=int, default=10_000, help="control steps per task and policy")
    p.add_argument("--eval-envs", type=int, default=25)
    p.add_argument(
        "--stop-after", type=float, metavar="MINUTES", help="stop every running run (with a checkpoint) after this long"
    )
    p.add_argument("--report-only", action="store_true", help="skip training; report on what the study holds now")
    args = p.parse_args(argv)
    try:
        return run(args)
    except (TrainingError, ValueError, FileNotFoundError, RuntimeError) as err:
        p.exit(2, f"{p.prog}: error: {err}\n")
    except KeyboardInterrupt as err:
        p.exit(130, f"{p.prog}: {err or 'interrupted'}\n")


def run(args: argparse.Namespace) -> int:
    out = Path(args.out)
    if args.jobs < 1:
        raise ValueError(f"--jobs must be >= 1, got {args.jobs}")
    if args.threads is not None and args.threads < 1:
        raise ValueError(f"--threads must be >= 1, got {args.threads}")
    check_tasks(args.eval_tasks)
    if args.stop_after is not None and not (math.isfinite(args.stop_after) and args.stop_after > 0):
        raise ValueError(f"--stop-after must be a positive number of minutes, got {args.stop_after}")
    if args.eval_steps < 1 or args.eval_envs < 1:
        raise ValueError(f"--eval-steps and --eval-envs must be >= 1, got {args.eval_steps} and {args.eval_envs}")
    if args.report_only:
        import yaml

        if not (out / "study.yaml").is_file():
            raise FileNotFoundError(f"no study in {out} (study.yaml missing)")
        spec = StudySpec(**yaml.safe_load((out / "study.yaml").read_text()))
    else:
        if args.budget_samples is None:
            raise ValueError("--budget-samples is required to train (or pass --report-only)")
        spec = StudySpec(args.task, args.policies, args.seeds, args.budget_samples, args.preset, parse_set(args.set))
        prepare(out, spec)
        print(
            f"study {out}: {len(spec.members())} runs of {spec.iterations()} iterations "
            f"({spec.budget_samples / 1e6:.2f} M samples each), {args.jobs} at a time",
            flush=True,
        )
        stop_after_s = None if args.stop_after is None else args.stop_after * 60.0
        finished = train_all(
            out,
            spec,
            jobs=args.jobs,
            threads=args.threads,
            log=lambda m: print(m, flush=True),
            stop_after_s=stop_after_s,
        )
        if not finished:
            print(f"study {out} stopped at its time limit; rerun the same command to resume", flush=True)
    report = report_study(
        out, spec, tuple(args.eval_tasks), args.eval_steps, args.eval_envs, log=lambda m: print(m, flush=True)
    )
    print(f"report: {report}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
