"""Footstep plan sets: our versioned ``.npz`` format, the plain-text format of existing tools, and loading.

Text format: blocks of lines ``x,y,theta`` (metres, radians), blocks separated by lines ``---``; the last block
may lack a trailing separator. Blank lines and lines starting with ``#`` are ignored.

Our format (``save_plan_set``): ``steps`` (S, 4) float64 (x, y, z, yaw) of all plans concatenated, ``offsets``
(P + 1,), ``goals`` (P, 3), obstacle boxes ``obstacles`` (M, 5) as (cx, cy, length, width, yaw) with
``obstacle_offsets`` (P + 1,), and ``meta`` (JSON). Each plan starts with the robot's two standing feet.

``load_plans`` returns plans in the env's convention: the start frame (origin at the midpoint of the standing
soles), entry 0 the stance foot (the first target, already under a foot), entry 1 the first step.
"""

from __future__ import annotations

import io
import json
import zipfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from envs.robot.spec import RobotSpec

PLAN_SET_VERSION = 1


@dataclass
class PlanSet:
    steps: np.ndarray
    offsets: np.ndarray
    goals: np.ndarray
    obstacles: np.ndarray
    obstacle_offsets: np.ndarray
    meta: dict

    def __len__(self) -> int:
        return len(self.offsets) - 1

    def plan(self, i: int) -> np.ndarray:
        return self.steps[self.offsets[i] : self.offsets[i + 1]]

    def boxes(self, i: int) -> np.ndarray:
        return self.obstacles[self.obstacle_offsets[i] : self.obstacle_offsets[i + 1]]


def save_plan_set(plan_set: PlanSet, path: str | Path) -> None:
    """Write ``plan_set`` as ``.npz`` with fixed zip timestamps, so the same plans give the same bytes."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    arrays = {
        "steps": plan_set.steps,
        "offsets": plan_set.offsets,
        "goals": plan_set.goals,
        "obstacles": plan_set.obstacles,
        "obstacle_offsets": plan_set.obstacle_offsets,
        "meta": np.array(json.dumps({"version": PLAN_SET_VERSION, **plan_set.meta}, sort_keys=True)),
    }
    with zipfile.ZipFile(path, "w", compression=zipfile.ZIP_DEFLATED) as archive:
        for name, array in arrays.items():
            info = zipfile.ZipInfo(f"{name}.npy", date_time=(1980, 1, 1, 0, 0, 0))
            info.compress_type = zipfile.ZIP_DEFLATED
            buffer = io.BytesIO()
            np.lib.format.write_array(buffer, np.asarray(array), allow_pickle=False)
            archive.writestr(info, buffer.getvalue())


def load_plan_set(path: str | Path) -> PlanSet:
    """Read our ``.npz`` plan set; raises ``ValueError`` naming the file when it is not one."""
    if not zipfile.is_zipfile(path):  # numpy would read other bytes as a pickle and suggest allow_pickle
        raise ValueError(f"{path}: not a plan-set .npz of this project (not a zip archive)")
    try:
        with np.load(path, allow_pickle=False) as data:
            meta = json.loads(str(data["meta"]))
            if meta.get("version") != PLAN_SET_VERSION:
                raise ValueError(f"{path}: plan-set version {meta.get('version')!r}, expected {PLAN_SET_VERSION}")
            fields = ("steps", "offsets", "goals", "obstacles", "obstacle_offsets")
            return PlanSet(*(data[k] for k in fields), meta)
    except (OSError, KeyError, zipfile.BadZipFile, json.JSONDecodeError, EOFError) as err:
        raise ValueError(f"{path}: not a plan-set .npz of this project ({type(err).__name__}: {err})") from None
    except ValueError as err:
        if str(err).startswith(str(path)):
            raise
        raise ValueError(f"{path}: not a plan-set .npz of this project ({err})") from None


def load_text_plans(path: str | Path) -> list[np.ndarray]:
    """Plans of a text file as (K, 4) arrays (x, y, 0, theta); raises ``ValueError`` naming a malformed line."""
    plans: list[np.ndarray] = []
    block: list[list[float]] = []
    text = Path(path).read_text()
    for number, raw in enumerate(text.splitlines(), start=1):
        line = raw.strip()
        if not line or line.startswith("#"):
            continue
        if line == "---":
            if block:
                plans.append(np.array(block))
            block = []
            continue
        fields = line.split(",")
        try:
            if len(fields) != 3:
                raise ValueError
            x, y, theta = (float(v) for v in fields)
        except ValueError:
            raise ValueError(f"{path}:{number}: expected 'x,y,theta' or '---', got {raw!r}") from None
        if not all(np.isfinite([x, y, theta])):
            raise ValueError(f"{path}:{number}: non-finite value in {raw!r}")
        block.append([x, y, 0.0, theta])
    if block:
        plans.append(np.array(block))  # the last block may lack a trailing separator
    if not plans:
        raise ValueError(f"{path}: no plans found")
    return plans


def save_text_plans(plans: list[np.ndarray], path: str | Path, header: str = "") -> None:
    """Write (K, >= 3) plans (x, y, [z,] theta: the last column is the heading) in the text format."""
    lines = [f"# {line}" for line in header.splitlines()] if header else []
    for i, plan in enumerate(plans):
        if i:
            lines.append("---")
        lines += [f"{x:.4f},{y:.4f},{theta:.4f}" for x, y, theta in np.asarray(plan)[:, [0, 1, -1]]]
    Path(path).write_text("\n".join(lines) + "\n")


def arc_plans(curvatures: list[tuple[float, float]], robot: RobotSpec, num_steps: int = 12) -> list[np.ndarray]:
    """Footsteps along constant-curvature arcs, built analytically (no planner): a plan source of another kind.

    Args:
        curvatures: per plan, (curvature of the first half, of the second half) in 1/m (positive turns left);
            equal values give an arc, opposite signs an S-curve.
        robot: Its ``steps.step_length`` is the arc length between consecutive footsteps along the walking line,
            ``steps.spread`` each footstep's lateral offset from it, ``stance_half_width`` the stance foot's |y|
            at the start (m).
        num_steps: entries per plan, the stance foot included.

    Returns:
        (num_steps, 4) plans (x, y, 0, yaw) in the start frame, entry 0 the right stance foot for even plans and
        the left one for odd plans.
    """
    step_length, spread, stance_half_width = robot.steps.step_length, robot.steps.spread, robot.stance_half_width
    plans = []
    for index, (first, second) in enumerate(curvatures):
        stance_side = -1.0 if index % 2 == 0 else 1.0
        x = y = heading = 0.0
        rows = [[0.0, stance_side * stance_half_width, 0.0, 0.0]]
        for k in range(1, num_steps):
            curvature = first if k <= num_steps // 2 else second
            # exact integration of the walking line over one step of constant curvature
            turn = curvature * step_length
            if abs(turn) < 1e-9:
                x, y = x + step_length * np.cos(heading), y + step_length * np.sin(heading)
            else:
                x += (np.sin(heading + turn) - np.sin(heading)) / curvature
                y -= (np.cos(heading + turn) - np.cos(heading)) / curvature
            heading += turn
            side = stance_side * (-1.0 if k % 2 == 1 else 1.0)  # the first step is the other foot's
            rows.append([x - side * spread * np.sin(heading), y + side * spread * np.cos(heading), 0.0, heading])
        plans.append(np.array(rows))
    return plans


def load_plans(path: str | Path) -> list[np.ndarray]:
    """Plans for the env (entry 0 = the stance foot) from our ``.npz`` or a text file (e.g. a robot's
    ``RobotSpec.plan_file("curved")``)."""
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"plan file not found: {path}")
    if path.suffix == ".npz":
        plan_set = load_plan_set(path)
        # drop the first standing foot: the other one is the stance target while the first foot swings
        return [plan_set.plan(i)[1:].astype(np.float64) for i in range(len(plan_set))]
    return load_text_plans(path)


def plan_statistics(plans: list[np.ndarray]) -> dict[str, float]:
    """Steps per plan, distance between consecutive steps, heading change per step, final distance and heading."""
    lengths = np.array([len(p) for p in plans])
    gaps = np.concatenate([np.linalg.norm(np.diff(p[:, :2], axis=0), axis=1) for p in plans])
    turns = np.concatenate([np.abs(np.diff(np.unwrap(p[:, 3]))) for p in plans])
    final = np.array([np.linalg.norm(p[-2:, :2].mean(axis=0)) for p in plans])
    heading = np.array([p[-1, 3] for p in plans])
    return {
        "plans": len(plans),
        "steps_min": int(lengths.min()),
        "steps_mean": float(lengths.mean()),
        "steps_max": int(lengths.max()),
        "step_gap_min": float(gaps.min()),
        "step_gap_mean": float(gaps.mean()),
        "step_gap_max": float(gaps.max()),
        "heading_change_mean": float(turns.mean()),
        "heading_change_max": float(turns.max()),
        "final_distance_mean": float(final.mean()),
        "final_abs_heading_mean": float(np.abs(heading).mean()),
        "left_turns": int((heading > 0).sum()),
        "right_turns": int((heading < 0).sum()),
    }
