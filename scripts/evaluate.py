"""Evaluate trained policies: reward decomposition, joint torques, energy and task success per task.

Each policy (an ``.onnx`` file or a training run directory, exported and verified first) is rolled out with
fixed seeds and domain randomization off, for ``--steps`` control steps per task spread over ``--num-envs``
envs. Writes ``report.md``, CSVs and PNGs (torque profiles, foot trajectories) into ``--output``.

Examples:
    python scripts/evaluate.py logs/jvrc_forward/<run> --output eval/forward
    python scripts/evaluate.py mamba.onnx mlp.onnx --labels mamba mlp --tasks jvrc_forward jvrc_standing
    python scripts/evaluate.py policy.onnx --tasks jvrc_curved --plans-file my_plans.txt
    python scripts/evaluate.py policy.onnx --model other_jvrc1.xml        # on another MJCF of the robot
    python scripts/evaluate.py mamba.onnx mlp.onnx --sweep push_side friction --output eval/robustness
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import envs
from humam_legged.evaluation.evaluate import EVAL_TASKS, check_tasks, evaluate_policy, resolve_policy
from humam_legged.evaluation.robustness import SWEEPS
from humam_legged.rl.checkpoints import add_trust_argument
from humam_legged.rl.training import TrainingError, parse_set
from humam_legged.study.report import EvaluationResults, write_report


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("policies", nargs="+", help=".onnx files or run directories")
    p.add_argument("--checkpoint", help="checkpoint of the run directories: file name or iteration (default newest)")
    add_trust_argument(p)
    p.add_argument("--labels", nargs="+", help="one name per policy (default: file or run name)")
    p.add_argument("--tasks", nargs="+", default=list(EVAL_TASKS), help=f"of: {', '.join(envs.TASKS)}")
    p.add_argument("--steps", type=int, default=10_000, help="control steps per task and policy (default 10000)")
    p.add_argument("--num-envs", type=int, default=25, help="envs stepped together (default 25)")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--domain-rand", action="store_true", help="evaluate with domain randomization on")
    p.add_argument("--plans-file", default="", help="plan file for jvrc_curved (our .npz or the text format)")
    p.add_argument(
        "--episode-length", type=int, help="control steps per episode (default: the policy's, 400); e.g. 1200 "
        "walks past the end of the 20-step plans and shows whether the robot then stands"
    )  # fmt: skip
    p.add_argument(
        "--set", action="append", default=[], metavar="KEY=VALUE",
        help="env config override for every task, e.g. domain_rand.push_force=0 (with --domain-rand)",
    )  # fmt: skip
    p.add_argument(
        "--latency-ms", type=float, default=0.0, metavar="MS", help="action latency: each action reaches the servos "
        "MS ms (whole 1 ms physics steps) after its observation; the previous target holds until then (default 0)"
    )  # fmt: skip
    p.add_argument("--model", default="", metavar="PATH.xml", help="another MJCF of JVRC-1 to evaluate on (adapted)")
    p.add_argument("--keep-actuators", action="store_true", help="with --model: keep its own leg servos")
    p.add_argument(
        "--acceptance", action="store_true", help="also run the acceptance checks (randomization, unseen plans, "
        "plan end; humam_legged/evaluation/acceptance.py) and write acceptance_<label>.md"
    )  # fmt: skip
    p.add_argument(
        "--sweep", nargs="*", metavar="DISTURBANCE", help="instead: the robustness report, each disturbance on its "
        f"own (default all of: {', '.join(SWEEPS)}); humam_legged/evaluation/robustness.py"
    )  # fmt: skip
    p.add_argument("--sweep-task", default="jvrc_forward", help="task of the sweep (default jvrc_forward)")
    p.add_argument("--sweep-episodes", type=int, default=20, help="episodes per sweep point (default 20)")
    p.add_argument("--output", default="eval", help="report directory (default: eval)")
    args = p.parse_args(argv)
    command = "python scripts/evaluate.py " + " ".join(sys.argv[1:] if argv is None else argv)
    try:
        return run(args, command)
    except (TrainingError, ValueError, FileNotFoundError, RuntimeError) as err:
        p.exit(2, f"{p.prog}: error: {err}\n")


def run(args: argparse.Namespace, command: str) -> int:
    if args.latency_ms and (args.sweep is not None or args.acceptance):
        raise ValueError("--latency-ms applies to the evaluation, not to --sweep or --acceptance (their own settings)")
    if args.sweep is not None:
        return run_sweep(args, command)
    check_tasks(args.tasks)  # before any export
    if args.labels and len(args.labels) != len(args.policies):
        raise ValueError(f"--labels has {len(args.labels)} names for {len(args.policies)} policies")
    if args.steps < 1 or args.num_envs < 1:
        raise ValueError(f"--steps and --num-envs must be >= 1, got {args.steps} and {args.num_envs}")
    if args.plans_file and "jvrc_curved" not in args.tasks:
        raise ValueError("--plans-file applies to jvrc_curved, which is not in --tasks")
    if args.keep_actuators and not args.model:
        raise ValueError("--keep-actuators applies to --model")
    if args.acceptance and args.model:
        raise ValueError("--acceptance runs on our own model; drop --model")
    if args.plans_file and not Path(args.plans_file).is_file():
        raise FileNotFoundError(f"plans file not found: {args.plans_file}")
    labels = args.labels or [default_label(s) for s in args.policies]
    if len(set(labels)) != len(labels):
        raise ValueError(f"policy labels must be unique, got {labels}; pass --labels")
    overrides = parse_set(args.set)
    if args.set and args.acceptance:
        raise ValueError("--acceptance uses its own env settings; drop --set")
    out = Path(args.output)
    groups, traces = {}, {}
    for label, source in zip(labels, args.policies, strict=True):
        onnx_path = resolve_policy(source, out / "policies", label, args.checkpoint, args.trust_checkpoint)
        print(f"evaluating {label} ({onnx_path}) on {', '.join(args.tasks)}", flush=True)
        results, task_traces = evaluate_policy(
            onnx_path, tuple(args.tasks), args.steps, args.num_envs, args.seed, domain_rand=args.domain_rand,
            plans_file=args.plans_file, episode_length=args.episode_length, model_file=args.model,
            keep_actuators=args.keep_actuators, overrides=overrides, latency_ms=args.latency_ms,
        )  # fmt: skip
        for task, r in results.items():
            print(
                f"  {task:14s} reward/step {r['reward']['total']:.3f}  power {r['energy']['power_w']:6.1f} W  "
                f"J/m {r['energy']['j_per_m']:7.1f}  targets/episode {r['success']['targets_per_episode']:4.1f} "
                f"of {r['success']['reachable_per_episode']:4.1f} reachable  "
                f"ep len {r['success']['episode_length']:5.1f}  fall rate {r['success']['fall_rate']:.2f}"
            )
        groups[label], traces[label] = [results], task_traces
    per_env = -(-args.steps // args.num_envs)
    preamble = (
        f"{per_env * args.num_envs} control steps per task and policy ({per_env} in each of {args.num_envs} envs), "
        f"seed {args.seed}, domain randomization {'on' if args.domain_rand else 'off'}"
        + (f", curved plans from `{args.plans_file}`" if args.plans_file else "")
        + (f", {args.episode_length}-step episodes" if args.episode_length else "")
        + (f", action latency {args.latency_ms:g} ms" if args.latency_ms else "")
        + (f", env overrides {', '.join(args.set)}" if args.set else "")
        + (f", model `{args.model}` (adapted{', its own servos' if args.keep_actuators else ''})" if args.model else "")
        + f". Command: `{command}`"
    )
    evaluation = EvaluationResults(groups, {g: [g] for g in groups}, traces, list(args.tasks))
    path = write_report(out, "Policy evaluation", evaluation, preamble=preamble)
    print(f"report: {path}")
    if args.acceptance:
        from humam_legged.evaluation.acceptance import acceptance_report, run_checks

        for label, source in zip(labels, args.policies, strict=True):
            onnx_path = resolve_policy(source, out / "policies", label, args.checkpoint, args.trust_checkpoint)
            print(f"acceptance checks of {label}", flush=True)
            checks, results = run_checks(onnx_path, args.steps, args.num_envs, args.seed)
            report = out / f"acceptance_{label}.md"
            report.write_text(acceptance_report(label, checks, results, command) + "\n")
            print(f"  {sum(c.passed for c in checks)} of {len(checks)} criteria met: {report}")
            for c in checks:
                if not c.passed:
                    print(f"  not met: {c.group} {c.task} {c.criterion} = {c.value:.3f} (bound {c.bound})")
    return 0


def run_sweep(args: argparse.Namespace, command: str) -> int:
    from humam_legged.evaluation.robustness import sweep
    from humam_legged.evaluation.robustness import write_report as write_robustness

    names = args.sweep or list(SWEEPS)
    for name in names:
        if name not in SWEEPS:
            raise ValueError(f"unknown disturbance {name!r}; valid choices: {', '.join(SWEEPS)}")
    check_tasks([args.sweep_task])
    if args.sweep_episodes < 1:
        raise ValueError(f"--sweep-episodes must be >= 1, got {args.sweep_episodes}")
    labels = args.labels or [default_label(s) for s in args.policies]
    if len(labels) != len(args.policies) or len(set(labels)) != len(labels):
        raise ValueError(f"need one unique label per policy, got {labels}; pass --labels")
    out = Path(args.output)
    policies = {
        label: str(resolve_policy(source, out / "policies", label, args.checkpoint, args.trust_checkpoint))
        for label, source in zip(labels, args.policies, strict=True)
    }
    rows = sweep(policies, args.sweep_task, names, args.sweep_episodes, args.seed, log=lambda m: print(m, flush=True))
    print(f"report: {write_robustness(out, rows, args.sweep_task, args.sweep_episodes, command)}")
    return 0


def default_label(source: str) -> str:
    """A policy's name: the file's stem, or its folder's name for a generic ``policy.onnx`` (as shipped)."""
    path = Path(source).resolve()
    if path.suffix != ".onnx":
        return path.name
    return path.parent.name if path.stem == "policy" else path.stem


if __name__ == "__main__":
    sys.exit(main())
