"""The sim-to-sim report (``scripts/sim2sim.py``): exported policies on our model, its variants
(``evaluation.sim2sim.VARIANTS``) and user files, each adapted by ``envs.robot.adapter``, evaluated on every task;
``sim2sim.csv`` and ``report.md`` (a summary per model, then one row per model, policy and task).
"""

from __future__ import annotations

import csv
from dataclasses import dataclass, field
from pathlib import Path

from humam_legged.evaluation.evaluate import EVAL_TASKS, check_tasks, evaluate_policy
from humam_legged.evaluation.sim2sim import VARIANTS, write_variant

SHIPPED = [
    Path(__file__).resolve().parents[2] / "resources" / "policies" / name / "policy.onnx" for name in ("mamba", "mlp")
]
COLUMNS = ("model", "policy", "task", "episodes", "falls", "fall_rate", "targets_per_episode", "reachable_per_episode",
           "reached_fraction", "speed_m_per_s", "pitch_mean_deg", "pitch_abs_max_deg")  # fmt: skip


@dataclass
class Sim2SimSettings:
    """The report's policies (ONNX files), model variants, extra MJCF files, tasks, size and output directory."""

    policies: list[str] = field(default_factory=lambda: [str(s) for s in SHIPPED])
    variants: list[str] = field(default_factory=lambda: list(VARIANTS))
    extra_model: list[str] = field(default_factory=list)
    tasks: list[str] = field(default_factory=lambda: list(EVAL_TASKS))
    steps: int = 4000
    num_envs: int = 10
    output: str = "sim2sim"


def sim2sim(args: Sim2SimSettings, command: str) -> Path:
    """Evaluate every policy on every model and task; writes ``sim2sim.csv`` and ``report.md`` into
    ``args.output`` (the variant files into ``<output>/models/``) and returns the report's path.

    Raises:
        ValueError: Unknown task or variant, or non-positive sizes. FileNotFoundError: A missing policy or model.
        ModelFileError: A model file the adapter cannot use.
    """
    check_tasks(args.tasks)
    unknown = [v for v in args.variants if v not in VARIANTS]
    if unknown:
        raise ValueError(f"unknown model variant {unknown[0]!r}; valid choices: {', '.join(VARIANTS)}")
    for path in [*args.policies, *args.extra_model]:
        if not Path(path).is_file():
            raise FileNotFoundError(f"file not found: {path}")
    if args.steps < 1 or args.num_envs < 1:
        raise ValueError(f"--steps and --num-envs must be >= 1, got {args.steps} and {args.num_envs}")
    from humam_legged.policy.deploy import OnnxPolicy

    robots = {spec.name: spec for spec in (OnnxPolicy(path).robot for path in args.policies)}
    if len(robots) != 1:
        raise ValueError(f"sim2sim compares policies of one robot (the variants are its model), got {sorted(robots)}")
    robot = next(iter(robots.values()))
    out = Path(args.output)
    models: dict[str, tuple[str, str]] = {"ours": ("", "our model, not adapted (the reference)")}
    for name in args.variants:
        models[name] = (str(write_variant(name, out / "models", robot)), VARIANTS[name][0])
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
    (out / "report.md").write_text(report(rows, models, args, command, robot.name))
    print(f"report: {out / 'report.md'}")
    return out / "report.md"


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


def report(
    rows: list[dict], models: dict[str, tuple[str, str]], args: Sim2SimSettings, command: str, robot_name: str
) -> str:
    per_env = -(-args.steps // args.num_envs)
    lines = [
        f"# Sim-to-sim: the policies on other descriptions of {robot_name}",
        "",
        f"Command: `{command}`",
        "",
        f"Each model is adapted by `envs.robot.adapter` (the leg joints matched by name, every other joint locked, "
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
