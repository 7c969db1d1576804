"""Deployment checks: what a policy must survive before it goes on a real robot (issue #29's goals).

Two conditions, each measured on the exported ONNX policy, deterministic, with fixed seeds:

* **disturbances** (``GOALS``), one at a time as the robustness sweep runs them (``robustness.run_point``), on
  forward and curved walking: 20 ms action latency, 30 N·s impulses from the side and from the front, friction
  0.3. A goal is met when at least ``robustness.SURVIVAL`` (90 %) of the episodes succeed at the goal and at every
  sweep point between the nominal value and it, ``DISTURBANCE_EPISODES`` episodes per point (at 20, a policy that
  succeeds in 94 % of episodes shows 100 % three times in ten, one at 87 % passes half the time);
* **randomized**: the reference randomization, the same for every policy whatever it was trained with (the
  ``fast`` preset's, ``DomainRandConfig``'s defaults: pushes up to 8 N·s, friction 0.6–1.2, masses ±5 %, gains
  ±10 %, observation noise, the start pose ±0.05 rad), one episode per env on every task: falls in at most
  ``MAX_FALL_RATE`` of the episodes, and at least ``MIN_TARGETS`` of the nominal targets per episode.
"""

from __future__ import annotations

from dataclasses import asdict
from pathlib import Path

import numpy as np

from envs.config import EVAL_TASKS, DomainRandConfig
from humam_legged.evaluation.acceptance import Check, checks_table, condition_table, randomized_checks
from humam_legged.evaluation.evaluate import OnnxActor, evaluate_policy
from humam_legged.evaluation.robustness import SLIDE_DISTANCE, SLIDE_WINDOW, SURVIVAL, SWEEPS, run_point

GOALS: dict[str, float] = {"latency_ms": 20.0, "push_side": 30.0, "push_front": 30.0, "friction": 0.3}
GOAL_TASKS = ("jvrc_forward", "jvrc_curved")
REFERENCE_RANDOMIZATION = {f"domain_rand.{k}": v for k, v in asdict(DomainRandConfig()).items()}
MAX_FALL_RATE = 0.01
MIN_TARGETS = 0.90  # of the nominal targets per episode
DISTURBANCE_EPISODES = 100  # per disturbance point


def points_to(name: str, goal: float) -> list[float]:
    """The sweep points of ``name`` from its nominal value to ``goal``, easiest first, ``goal`` included.

    Raises:
        ValueError: ``goal`` lies on the easier side of the nominal value.
    """
    sweep = SWEEPS[name]
    sign = 1.0 if sweep.harder == "up" else -1.0
    if sign * (goal - sweep.nominal) < 0:
        raise ValueError(f"goal {goal:g} of {name} is easier than its nominal value {sweep.nominal:g}")
    between = [float(v) for v in sweep.values if 0 <= sign * (v - sweep.nominal) < sign * (goal - sweep.nominal)]
    return sorted(between, key=lambda v: sign * v) + [float(goal)]


def run_checks(
    onnx_path: str | Path,
    episodes: int = DISTURBANCE_EPISODES,
    randomized_episodes: int = 100,
    seed: int = 0,
    goals: dict[str, float] | None = None,
    tasks: tuple[str, ...] = GOAL_TASKS,
    log=print,
) -> tuple[list[Check], dict[str, dict]]:
    """Measure ``onnx_path`` under both conditions; returns the checks and the raw results (``disturbances``:
    {(task, name): [(value, point), ...]}; ``nominal``, ``randomized``: {task: metrics})."""
    import tempfile

    goals = GOALS if goals is None else goals
    actor = OnnxActor(onnx_path)
    checks: list[Check] = []
    curves: dict[tuple[str, str], list[tuple[float, dict]]] = {}
    with tempfile.TemporaryDirectory() as tmp:
        for task in tasks:
            cfg = actor.env_config(task)
            for name, goal in goals.items():
                curve = curves.setdefault((task, name), [])
                for value in points_to(name, goal):
                    point = run_point(actor, cfg, name, value, episodes, seed, Path(tmp))
                    curve.append((value, point))
                    log(f"{task} {name}={value:g}: success {point['success_rate']:.2f}")
                    if point["success_rate"] < SURVIVAL:
                        break  # the goal is missed here; harder points cannot change that
                worst = min(p["success_rate"] for _, p in curve)
                label = f"{SWEEPS[name].label} at {goal:g}: lowest success up to it"
                checks.append(Check("disturbance", task, label, worst, f">= {SURVIVAL}", worst >= SURVIVAL))
    steps = randomized_episodes * actor.env_config(EVAL_TASKS[0]).episode_length
    nominal, _ = evaluate_policy(onnx_path, EVAL_TASKS, steps, randomized_episodes, seed)
    randomized, _ = evaluate_policy(
        onnx_path, EVAL_TASKS, steps, randomized_episodes, seed, domain_rand=True, overrides=REFERENCE_RANDOMIZATION
    )
    checks += randomized_checks(randomized, nominal, MAX_FALL_RATE, MIN_TARGETS)
    for check in checks:  # a NaN (nothing measured) never passes
        check.passed = bool(check.passed and np.isfinite(check.value))
    return checks, {"disturbances": curves, "nominal": nominal, "randomized": randomized}


def deployment_report(label: str, checks: list[Check], results: dict[str, dict], command: str) -> str:
    """``deployment_<label>.md``: the checks, each disturbance's points, and the randomized condition's table."""
    met = sum(c.passed for c in checks)
    per_point = {int(p["episodes"]) for curve in results["disturbances"].values() for _, p in curve}
    lines = [
        f"# {label}: deployment checks",
        "",
        f"{met} of {len(checks)} goals met. Command: `{command}`. Deterministic policy, fixed seeds "
        "(`humam_legged/evaluation/deployment.py`).",
        "",
        checks_table(checks),
        "",
        "## Disturbances, one at a time",
        "",
        f"Each point up to the goal: {', '.join(map(str, sorted(per_point)))} episodes; success, falls, targets per "
        f"episode, and the share of touchdowns that slid more than {SLIDE_DISTANCE * 100:g} cm in the "
        f"{SLIDE_WINDOW} control steps after landing (`robustness.touchdown_slides`).",
        "",
        "| task | disturbance | points |",
        "|---|---|---|",
    ]
    for (task, name), curve in results["disturbances"].items():
        cells = "; ".join(
            f"{value:g}: {p['success_rate']:.0%}, {p['fall_rate']:.0%}, {p['targets_per_episode']:.1f}, "
            f"{p['slid_share']:.0%} slid"
            for value, p in curve
        )
        lines.append(f"| {task} | {name} | {cells} |")
    lines += [
        "",
        "## The reference randomization (the `fast` preset's, start pose ±0.05 rad)",
        "",
        condition_table(results["randomized"]),
        "",
        "## Randomization off (the reference for targets / nominal)",
        "",
        condition_table(results["nominal"]),
        "",
    ]
    return "\n".join(lines)
