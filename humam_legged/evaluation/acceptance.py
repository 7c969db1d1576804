"""Acceptance checks of an all-task policy: the criteria a walking policy is shipped on, measured in one go.

Every check is a deterministic evaluation (``evaluation.evaluate_policy``) of the exported ONNX policy:

* nominal (randomization off): no falls and >= 90 % of the targets the clock's pace allows on every walking task,
  standing episodes of at least the episode length - 2 steps (398 of 400);
* randomized (pushes, friction, masses, gains, noise): falls in <= 5 % of episodes and >= 90 % of the nominal
  targets per episode;
* unseen footsteps: curved plans that training never drew (a planner set of another seed, and analytic arcs in
  the text format of other tools) reached within 10 % of the training plans' rate (reached over reachable, since
  the sets have plans of other lengths);
* the end of a plan: 1,200-step episodes on the 20-step walking plans end without a fall (the robot stands at
  the last target).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from envs.config import EVAL_TASKS
from envs.robot.model import robot_of
from humam_legged.evaluation.evaluate import evaluate_policy

WALKING_TASKS = tuple(t for t in EVAL_TASKS if t != "jvrc_standing")
PLAN_END_TASKS = tuple(t for t in WALKING_TASKS if t != "jvrc_curved")  # the 20-step built-in plans

MIN_REACHED_FRACTION = 0.90
STANDING_SLACK = 2  # standing episodes must last at least episode_length - 2 steps (398 of 400)
MAX_RANDOMIZED_FALL_RATE = 0.05
MIN_RANDOMIZED_TARGETS = 0.90  # of the nominal targets per episode
MAX_UNSEEN_DROP = 0.10  # relative, on reached over reachable
PLAN_END_STEPS = 1200


@dataclass
class Check:
    """One criterion: what was measured, its value, the bound and whether it holds."""

    group: str
    task: str
    criterion: str
    value: float
    bound: str
    passed: bool


def ratio(numerator: float, denominator: float) -> float:
    """``numerator / denominator``, NaN where the denominator is 0 or not a number (a check that then fails)."""
    return numerator / denominator if np.isfinite(denominator) and denominator != 0 else float("nan")


def run_checks(
    onnx_path: str | Path, steps: int = 10_000, num_envs: int = 25, seed: int = 0
) -> tuple[list[Check], dict[str, dict]]:
    """Evaluate ``onnx_path`` under every condition above; returns the checks and the raw results per condition
    (``nominal``, ``randomized``: {task: metrics}; ``unseen``: {plan set: metrics}; ``plan_end``: {task: metrics}).

    Raises:
        ValueError: ``steps`` do not give every env one whole episode of the policy's length.
    """
    from humam_legged.policy.deploy import OnnxPolicy

    env_cfg = OnnxPolicy(str(onnx_path)).env().env
    episode_length, robot = env_cfg.episode_length, robot_of(env_cfg.sim)
    if steps < num_envs * episode_length:
        raise ValueError(
            f"the acceptance checks need whole episodes: --steps {steps} over {num_envs} envs is less than one "
            f"{episode_length}-step episode per env (use at least {num_envs * episode_length})"
        )
    min_standing = episode_length - STANDING_SLACK
    nominal, _ = evaluate_policy(onnx_path, EVAL_TASKS, steps, num_envs, seed)
    randomized, _ = evaluate_policy(onnx_path, EVAL_TASKS, steps, num_envs, seed, domain_rand=True)
    unseen = {"training plans": nominal["jvrc_curved"]}
    for name, role in (("planner, seed 1", "heldout"), ("analytic arcs, text", "arcs")):
        path = robot.plan_file(role)
        curved, _ = evaluate_policy(onnx_path, ("jvrc_curved",), steps, num_envs, seed, plans_file=str(path))
        unseen[f"{name} ({path.name})"] = curved["jvrc_curved"]
    plan_end, _ = evaluate_policy(
        onnx_path, PLAN_END_TASKS, PLAN_END_STEPS * num_envs, num_envs, seed, episode_length=PLAN_END_STEPS
    )
    checks: list[Check] = []
    for task in WALKING_TASKS:
        s = nominal[task]["success"]
        checks.append(Check("nominal", task, "falls", s["falls"], "= 0", s["falls"] == 0))
        frac = s["reached_fraction"]
        bound = f">= {MIN_REACHED_FRACTION}"
        checks.append(Check("nominal", task, "reached / reachable", frac, bound, frac >= MIN_REACHED_FRACTION))
    s = nominal["jvrc_standing"]["success"]
    checks.append(Check("nominal", "jvrc_standing", "falls", s["falls"], "= 0", s["falls"] == 0))
    length = s["episode_length"]
    bound = f">= {min_standing}"
    checks.append(Check("nominal", "jvrc_standing", "episode length", length, bound, length >= min_standing))
    checks += randomized_checks(randomized, nominal, MAX_RANDOMIZED_FALL_RATE, MIN_RANDOMIZED_TARGETS)
    base = unseen["training plans"]["success"]["reached_fraction"]
    for name, result in unseen.items():
        if name == "training plans":
            continue
        kept = ratio(result["success"]["reached_fraction"], base)
        bound = f">= {1 - MAX_UNSEEN_DROP:.2f} of the training plans'"
        passed = kept >= 1 - MAX_UNSEEN_DROP
        checks.append(Check("unseen plans", name, "reached/reachable, relative", kept, bound, passed))
        falls = result["success"]["falls"]
        checks.append(Check("unseen plans", name, "falls", falls, "= 0", falls == 0))
    for task in PLAN_END_TASKS:
        s = plan_end[task]["success"]
        checks.append(Check(f"plan end ({PLAN_END_STEPS} steps)", task, "falls", s["falls"], "= 0", s["falls"] == 0))
    for check in checks:  # a NaN (nothing measured) never passes
        check.passed = bool(check.passed and np.isfinite(check.value))
    return checks, {"nominal": nominal, "randomized": randomized, "unseen": unseen, "plan_end": plan_end}


def randomized_checks(
    randomized: dict[str, dict], nominal: dict[str, dict], max_fall_rate: float, min_targets: float
) -> list[Check]:
    """Per task of ``randomized``: its fall rate at most ``max_fall_rate`` and, walking, its targets per episode
    at least ``min_targets`` of the ``nominal`` ones."""
    checks = []
    for task, result in randomized.items():
        s = result["success"]
        rate = s["fall_rate"]
        checks.append(Check("randomized", task, "fall rate", rate, f"<= {max_fall_rate}", rate <= max_fall_rate))
        if task in WALKING_TASKS:
            kept = ratio(s["targets_per_episode"], nominal[task]["success"]["targets_per_episode"])
            bound = f">= {min_targets} of nominal"
            checks.append(Check("randomized", task, "targets / nominal", kept, bound, kept >= min_targets))
    return checks


def checks_table(checks: list[Check]) -> str:
    """Markdown table of the checks, one row each."""
    lines = ["| condition | task | criterion | value | bound | met |", "|---|---|---|---|---|---|"]
    for c in checks:
        value = f"{c.value:.0f}" if c.criterion in ("falls", "episode length") else f"{c.value:.3f}"
        lines.append(
            f"| {c.group} | {c.task} | {c.criterion} | {value} | {c.bound} | {'yes' if c.passed else '**no**'} |"
        )
    return "\n".join(lines)


def condition_table(results: dict[str, dict]) -> str:
    """Targets, reachable targets, episode length and falls per task (or plan set) of one condition."""
    lines = [
        "| task | targets/episode | reachable/episode | reached/reachable | episode length | episodes | falls | "
        "fall rate | reward/step |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for name, r in results.items():
        s = r["success"]
        lines.append(
            f"| {name} | {s['targets_per_episode']:.2f} | {s['reachable_per_episode']:.2f} | "
            f"{s['reached_fraction']:.3f} | {s['episode_length']:.1f} | {s['episodes']:.0f} | {s['falls']:.0f} | "
            f"{s['fall_rate']:.3f} | {r['reward']['total']:.3f} |"
        )
    return "\n".join(lines)


def acceptance_report(label: str, checks: list[Check], results: dict[str, dict], command: str) -> str:
    """``acceptance.md``: the checks, then each condition's table."""
    met = sum(c.passed for c in checks)
    parts = [
        f"# {label}: acceptance checks",
        "",
        f"{met} of {len(checks)} criteria met. Command: `{command}`. Deterministic policy, fixed seeds; "
        "reachable targets are those the gait clock's pace allows in each episode's length "
        "(`humam_legged.evaluation.metrics.StepPace`).",
        "",
        checks_table(checks),
        "",
    ]
    titles = {
        "nominal": "Randomization off",
        "randomized": "Randomization on (pushes, friction, masses, gains, damping, noise)",
        "unseen": "Curved walking on plan sets that training never drew",
        "plan_end": f"{PLAN_END_STEPS}-step episodes on 20-step plans (the robot must stand at the last target)",
    }
    for key, title in titles.items():
        parts += [f"## {title}", "", condition_table(results[key]), ""]
    return "\n".join(parts)
