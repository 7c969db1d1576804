"""Planner benchmark on the plan-set generator's distribution, and a figure of 20 plans with their obstacles.

Usage:
    python scripts/bench_planner.py [--problems 50] [--seed 1] [--figure docs/figures/plans.png] [--json]
"""

from __future__ import annotations

import argparse
import json
import os
import time

import numpy as np

from envs.robot.spec import DEFAULT_ROBOT, RobotSpec, RobotSpecError, load_robot
from envs.task.plan_generation import make_grid, sample_problem
from envs.task.planner import PlannerConfig, plan
from envs.task.plans import load_plan_set


def bench(problems: int, seed: int, robot: RobotSpec) -> dict:
    rng = np.random.default_rng(seed)
    cfg = PlannerConfig.for_robot(robot)
    times, expansions, found = [], [], 0
    for _ in range(problems):
        goal, boxes = sample_problem(rng)
        grid = make_grid(boxes)
        start = time.perf_counter()
        result = plan(np.zeros(3), goal, grid, cfg)
        times.append(time.perf_counter() - start)
        expansions.append(result.expansions)
        found += result.found
    return {
        "problems": problems,
        "solved": found,
        "plans_per_s": round(problems / sum(times), 2),
        "median_ms": round(1e3 * float(np.median(times)), 1),
        "mean_expansions": round(float(np.mean(expansions)), 1),
        "max_expansions_budget": cfg.max_expansions,
    }


def figure(path: str, robot: RobotSpec, count: int = 20) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.patches import Rectangle

    plan_set = load_plan_set(robot.plan_file("curved"))
    foot_length, foot_width = robot.foot_size
    cols = 5
    fig, axes = plt.subplots(count // cols, cols, figsize=(3.2 * cols, 3.2 * count // cols))
    for i, ax in enumerate(axes.ravel()):
        for cx, cy, length, width, yaw in plan_set.boxes(i):
            ax.add_patch(_rect(cx, cy, length, width, yaw, Rectangle, color="0.35"))
        steps = plan_set.plan(i)
        for k, (x, y, _, yaw) in enumerate(steps):
            right = (np.sign(steps[0, 1]) < 0) == (k % 2 == 0)
            ax.add_patch(_rect(x, y, foot_length, foot_width, yaw, Rectangle, fill=False,
                               color="tab:red" if right else "tab:blue", lw=1))  # fmt: skip
        gx, gy, gyaw = plan_set.goals[i]
        ax.arrow(gx, gy, 0.25 * np.cos(gyaw), 0.25 * np.sin(gyaw), width=0.01, color="k")
        ax.set_xlim(-0.4, 2.8)
        ax.set_ylim(-2.6, 2.6)
        ax.set_aspect("equal")
        ax.set_title(f"plan {i}: {len(steps)} steps", fontsize=8)
        ax.tick_params(labelsize=6)
    fig.tight_layout()
    os.makedirs(os.path.dirname(os.path.abspath(path)), exist_ok=True)
    fig.savefig(path, dpi=90)


def _rect(cx, cy, length, width, yaw, cls, **kwargs):
    c, s = np.cos(yaw), np.sin(yaw)
    corner = (cx - c * length / 2 + s * width / 2, cy - s * length / 2 - c * width / 2)
    return cls(corner, length, width, angle=np.degrees(yaw), **kwargs)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--problems", type=int, default=50)
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--figure", default="docs/figures/plans.png")
    parser.add_argument("--json", action="store_true")
    parser.add_argument("--robot", default=DEFAULT_ROBOT, help="a robot name, folder or robot.yaml")
    args = parser.parse_args()
    try:
        robot = load_robot(args.robot)
    except RobotSpecError as err:
        parser.exit(2, f"{parser.prog}: error: {err}\n")
    row = bench(args.problems, args.seed, robot)
    if args.figure:
        figure(args.figure, robot)
    if args.json:
        print(json.dumps([row]))
        return
    for key, value in row.items():
        print(f"{key:>22}: {value}")
    if args.figure:
        print(f"{'figure':>22}: {args.figure}")


if __name__ == "__main__":
    main()
