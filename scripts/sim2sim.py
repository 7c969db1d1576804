"""Sim-to-sim report: exported policies on variants of the robot description, each adapted as a user's MJCF is.

Every model (our own, each variant of ``humam_legged.evaluation.sim2sim.VARIANTS``, and any ``--extra-model`` file) goes
through ``envs.model_adapter`` and is evaluated deterministically, randomization off, on every task: targets
reached against what the gait clock allows, falls, walking speed and pelvis pitch. Writes ``report.md`` and
``sim2sim.csv`` into ``--output`` (the variant files go into ``<output>/models/``).

Examples:
    python scripts/sim2sim.py --output docs/results/sim2sim_shipped_mixed
    python scripts/sim2sim.py --variants pgs_50 --extra-model my_jvrc1.xml --tasks jvrc_forward --steps 2000
"""

from __future__ import annotations

import argparse
import csv
import sys
from pathlib import Path

import envs
from envs.model_adapter import ModelFileError
from humam_legged.evaluation.evaluate import EVAL_TASKS, check_tasks, evaluate_policy
from humam_legged.evaluation.sim2sim import VARIANTS, write_variant
from humam_legged.rl.training import TrainingError

ROOT = Path(__file__).resolve().parent.parent
SHIPPED = [ROOT / "resources" / "policies" / name / "policy.onnx" for name in ("mamba", "mlp")]
COLUMNS = ("model", "policy", "task", "episodes", "falls", "fall_rate", "targets_per_episode", "reachable_per_episode",
           "reached_fraction", "speed_m_per_s", "pitch_mean_deg", "pitch_abs_max_deg")  # fmt: skip


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--policies", nargs="+", default=[str(s) for s in SHIPPED], help="ONNX files (default: shipped)")
    p.add_argument("--variants", nargs="+", default=list(VARIANTS), help=f"of: {', '.join(VARIANTS)}")
    p.add_argument("--extra-model", nargs="+", default=[], metavar="PATH.xml", help="other MJCF files to include")
    p.add_argument("--tasks", nargs="+", default=list(EVAL_TASKS), help=f"of: {', '.join(envs.TASKS)}")
    p.add_argument("--steps", type=int, default=4000, help="control steps per task, model and policy")
    p.add_argument("--num-envs", type=int, default=10)
    p.add_argument("--output", default="sim2sim", help="report directory (default: sim2sim)")
    args = p.parse_args(argv)
    command = "python scripts/sim2sim.py " + " ".join(sys.argv[1:] if argv is None else argv)
    try:
        return run(args, command)
    except (ModelFileError, TrainingError, ValueError, FileNotFoundError) as err:
        p.exit(2, f"{p.prog}: error: {err}\n")


def run(args: argparse.Namespace, command: str) -> int:
    check_tasks(args.tasks)
    unknown = [v for v in args.variants if v not in VARIANTS]
    if unknown:
        raise ValueError(f"unknown model variant {unknown[0]!r}; valid choices: {', '.join(VARIANTS)}")
    for path in [*args.policies, *args.extra_model]:
        if not Path(path).is_file():
            raise FileNotFoundError(f"file not found: {path}")
    if args.steps < 1 or args.num_envs < 1:
        raise ValueError(f"--steps and --num-envs must be >= 1, got {args.steps} and {args.num_envs}")
    out = Path(args.output)
    models: dict[str, tuple[str, str]] = {"ours": ("", "our model, not adapted (the reference)")}
    for name in args.variants:
        models[name] = (str(write_variant(name, out / "models")), VARIANTS[name][0])
    for path in args.extra_model:
        models[Path(path).stem] = (path, f"user file `{path}`")
    rows = []
    for model_name, (model_file, _) in models.items():
        for policy in args.policies:
            label = Path(policy).parent.name if Path(policy).stem == "policy" else Path(policy).stem
            print(f"{model_name}: {label}", flush=True)
            results, _ = evaluate_policy(policy, tuple(args.tasks), args.steps, args.num_envs, model_file=model_file)
            for task, r in results.items():
                s, e, posture = r["success"], r["energy"], r["posture"]
                rows.append(
                    {
                        "model": model_name,
                        "policy": label,
                        "task": task,
                        "episodes": s["episodes"],
                        "falls": s["falls"],
                        "fall_rate": s["fall_rate"],
                        "targets_per_episode": s["targets_per_episode"],
                        "reachable_per_episode": s["reachable_per_episode"],
                        "reached_fraction": s["reached_fraction"],
                        "speed_m_per_s": e["speed_m_per_s"],
                        **posture,
                    }  # fmt: skip
                )
                print(
                    f"  {task:14s} falls {s['falls']:3.0f} of {s['episodes']:3.0f}  targets "
                    f"{s['targets_per_episode']:4.1f} of {s['reachable_per_episode']:4.1f}  "
                    f"speed {e['speed_m_per_s']:.2f} m/s  "
                    f"pitch {posture['pitch_mean_deg']:+.1f} deg",
                    flush=True,
                )
    out.mkdir(parents=True, exist_ok=True)
    with (out / "sim2sim.csv").open("w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=COLUMNS)
        writer.writeheader()
        for row in rows:
            writer.writerow({k: f"{v:.6g}" if isinstance(v, float) else v for k, v in row.items()})
    (out / "report.md").write_text(report(rows, models, args, command))
    print(f"report: {out / 'report.md'}")
    return 0


def _number(value: float, fmt: str) -> str:
    return fmt.format(value) if value == value else "–"  # NaN (e.g. the speed of standing) as a dash


def summary(rows: list[dict]) -> list[str]:
    """One table row per model: each policy's falls over all tasks and mean reached fraction over walking tasks."""
    lines = []
    for model in dict.fromkeys(r["model"] for r in rows):
        cells = []
        for policy in dict.fromkeys(r["policy"] for r in rows):
            mine = [r for r in rows if r["model"] == model and r["policy"] == policy]
            reach = [r["reached_fraction"] for r in mine if r["reached_fraction"] == r["reached_fraction"]]
            falls, episodes = sum(r["falls"] for r in mine), sum(r["episodes"] for r in mine)
            cells.append(f"{falls:.0f} of {episodes:.0f}, {sum(reach) / len(reach):.2f}" if reach else "–")
        lines.append(f"| {model} | " + " | ".join(cells) + " |")
    return lines


def report(rows: list[dict], models: dict[str, tuple[str, str]], args: argparse.Namespace, command: str) -> str:
    per_env = -(-args.steps // args.num_envs)
    lines = [
        "# Sim-to-sim: the shipped policies on other descriptions of JVRC-1",
        "",
        f"Command: `{command}`",
        "",
        f"Each model is adapted by `envs.model_adapter` (the leg joints matched by name, every other joint locked, "
        f"the policy's PD servos at 1 kHz, sole sites, sensors and a floor added where missing) and evaluated "
        f"deterministically with randomization off: {per_env * args.num_envs} control steps per task "
        f"({per_env} in each of {args.num_envs} envs), seed 0. *Reached* is targets reached over what the gait "
        "clock allows in each episode; speed is the pelvis path length over time; pitch is the pelvis pitch, "
        "positive leaning forward.",
        "",
        "| model | what differs |",
        "|---|---|",
        *(f"| {name} | {what} |" for name, (_, what) in models.items()),
        "",
        "In short (falls over every task's episodes; reached: the mean over the walking tasks):",
        "",
        "| model | " + " | ".join(f"{p}: falls, reached" for p in dict.fromkeys(r["policy"] for r in rows)) + " |",
        "|---" * (1 + len(dict.fromkeys(r["policy"] for r in rows))) + "|",
        *summary(rows),
        "",
        "| model | policy | task | falls | targets / episode | reached | speed (m/s) | pitch mean (deg) "
        "| pitch max abs (deg) |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        lines.append(
            f"| {r['model']} | {r['policy']} | {r['task']} | {r['falls']:.0f} of {r['episodes']:.0f} | "
            f"{r['targets_per_episode']:.1f} of {r['reachable_per_episode']:.1f} | "
            f"{_number(r['reached_fraction'], '{:.2f}')} | {_number(r['speed_m_per_s'], '{:.2f}')} | "
            f"{r['pitch_mean_deg']:+.1f} | {r['pitch_abs_max_deg']:.1f} |"
        )
    return "\n".join(lines) + "\n"


if __name__ == "__main__":
    sys.exit(main())
