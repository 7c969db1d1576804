"""Generate the curved-walking plan set: random goals and obstacle layouts, planned by ``envs.planner``.

Goals lie 1-2.5 m away in directions within +-1 rad, with final headings within +-pi/2 (left and right turns);
each layout has 0-4 rotated box obstacles near the straight line to the goal. Layouts the planner cannot solve
within its budget are redrawn (and counted). The output is deterministic: the same arguments give the same file.

With ``--arcs`` it writes instead a plan set of another kind, in the text format of other tools: footsteps along
constant-curvature arcs and S-curves built analytically (``envs.plans.arc_plans``), no planner involved; the
evaluation uses it to test walking on plans from outside the training distribution.

Usage:
    python scripts/make_plans.py --num 1000 --seed 0 [--output resources/plans/curved_v1.npz]
    python scripts/make_plans.py --num 100 --seed 1 --output resources/plans/curved_heldout_seed1.npz
    python scripts/make_plans.py --arcs --output resources/plans/arcs_v1.txt
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import os
import sys
import time

import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(__file__), ".."))

from envs.planner import Grid, PlannerConfig, plan  # noqa: E402
from envs.plans import (  # noqa: E402
    DEFAULT_PLANS,
    PlanSet,
    arc_plans,
    load_plans,
    plan_statistics,
    save_plan_set,
    save_text_plans,
)

ARC_CURVATURES = (0.3, -0.3, 0.6, -0.6, 0.9, -0.9)  # 1/m: turning radii of 3.3, 1.7 and 1.1 m, both ways


def sample_problem(rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    """A goal (x, y, yaw) and obstacle boxes (M, 5) as (cx, cy, length, width, yaw)."""
    distance = rng.uniform(1.0, 2.5)
    direction = rng.uniform(-1.0, 1.0)
    heading = float(np.clip(1.4 * direction + rng.uniform(-0.35, 0.35), -np.pi / 2, np.pi / 2))
    goal = np.array([distance * np.cos(direction), distance * np.sin(direction), heading])
    boxes = []
    for _ in range(rng.integers(0, 5)):
        t = rng.uniform(0.25, 0.8)
        normal = np.array([-np.sin(direction), np.cos(direction)])
        center = t * goal[:2] + rng.uniform(-0.6, 0.6) * normal
        boxes.append([*center, rng.uniform(0.15, 0.5), rng.uniform(0.15, 0.5), rng.uniform(0, np.pi)])
    return goal, np.array(boxes).reshape(-1, 5)


def make_grid(boxes: np.ndarray) -> Grid:
    grid = Grid.empty()
    for cx, cy, length, width, yaw in boxes:
        grid.add_box((cx, cy), (length, width), yaw)
    return grid


def generate(num: int, seed: int, cfg: PlannerConfig) -> tuple[PlanSet, dict]:
    rng = np.random.default_rng(seed)
    plans, goals, obstacles, expansions, failures = [], [], [], [], 0
    while len(plans) < num:
        goal, boxes = sample_problem(rng)
        result = plan(np.zeros(3), goal, make_grid(boxes), cfg)
        if not result.found:
            failures += 1
            continue
        plans.append(result.steps)
        goals.append(goal)
        obstacles.append(boxes)
        expansions.append(result.expansions)
    meta = {
        "seed": seed,
        "num": num,
        "planner": json.loads(json.dumps(dataclasses.asdict(cfg))),
        "goals": "distance U(1, 2.5) m, direction U(-1, 1) rad, heading clip(1.4 dir + U(-0.35, 0.35), +-pi/2)",
        "obstacles": "0-4 boxes, 0.15-0.5 m sides, near the straight line to the goal",
    }
    plan_set = PlanSet(
        steps=np.concatenate(plans),
        offsets=np.cumsum([0] + [len(p) for p in plans]),
        goals=np.array(goals),
        obstacles=np.concatenate(obstacles) if obstacles else np.zeros((0, 5)),
        obstacle_offsets=np.cumsum([0] + [len(b) for b in obstacles]),
        meta=meta,
    )
    return plan_set, {"redrawn_unsolved": failures, "mean_expansions": float(np.mean(expansions))}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--num", type=int, default=1000)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--output", default=str(DEFAULT_PLANS))
    parser.add_argument("--arcs", action="store_true", help="write the analytic arc and S-curve set (text format)")
    args = parser.parse_args()
    if args.arcs:
        curvatures = [(k, k) for k in ARC_CURVATURES] + [(k, -k) for k in ARC_CURVATURES]
        plans = arc_plans([c for c in curvatures for _ in range(2)])  # each with either stance foot
        header = "envs.plans.arc_plans: constant-curvature arcs and S-curves, curvatures (1/m) " + str(curvatures)
        save_text_plans(plans, args.output, header=header)
        print(f"wrote {args.output}: {len(plans)} plans")
        for key, value in plan_statistics(load_plans(args.output)).items():
            print(f"  {key:>24}: {value:.3f}" if isinstance(value, float) else f"  {key:>24}: {value}")
        return
    if args.num < 1:
        parser.exit(2, f"{parser.prog}: error: --num must be >= 1, got {args.num}\n")
    start = time.perf_counter()
    plan_set, info = generate(args.num, args.seed, PlannerConfig())
    save_plan_set(plan_set, args.output)
    elapsed = time.perf_counter() - start
    stats = plan_statistics(load_plans(args.output))
    print(f"wrote {args.output}: {len(plan_set)} plans in {elapsed:.1f} s ({info})")
    for key, value in stats.items():
        print(f"  {key:>24}: {value:.3f}" if isinstance(value, float) else f"  {key:>24}: {value}")


if __name__ == "__main__":
    main()
