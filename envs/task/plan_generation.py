"""Random curved-walking problems and the plan sets planned for them (what ``scripts/make_plans.py`` writes).

Goals lie 1-2.5 m away in directions within +-1 rad, with final headings within +-pi/2 (left and right turns);
each layout has 0-4 rotated box obstacles near the straight line to the goal. Layouts the planner cannot solve
within its budget are redrawn (and counted). The output is deterministic: the same arguments give the same set.
"""

from __future__ import annotations

import dataclasses
import json

import numpy as np

from envs.task.planner import Grid, PlannerConfig, plan
from envs.task.plans import PlanSet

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
    """An occupancy grid with the (M, 5) boxes (cx, cy, length, width, yaw) as obstacles."""
    grid = Grid.empty()
    for cx, cy, length, width, yaw in boxes:
        grid.add_box((cx, cy), (length, width), yaw)
    return grid


def planner_settings(cfg: PlannerConfig) -> dict:
    """The search settings of ``cfg`` a plan set records: everything but the robot's foot size and stance."""
    settings = dataclasses.asdict(cfg)
    for key in ("foot_size", "stance_half_width"):
        del settings[key]
    return settings


def generate(num: int, seed: int, cfg: PlannerConfig) -> tuple[PlanSet, dict]:
    """``num`` solved problems drawn with ``seed``, as a plan set, and the generation statistics."""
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
        # the robot's feet are its folder's (the set lives there); the search settings are recorded
        "planner": json.loads(json.dumps(planner_settings(cfg))),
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
