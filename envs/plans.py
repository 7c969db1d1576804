"""Footstep plan sets: our versioned ``.npz`` format, the plain-text format of existing tools, and loading.

Text format: blocks of lines ``x,y,theta`` (metres, radians), blocks separated by lines ``---``; the last block
may lack a trailing separator. Blank lines are ignored.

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

PLAN_SET_VERSION = 1
DEFAULT_PLANS = Path(__file__).resolve().parent.parent / "resources" / "plans" / "curved_v1.npz"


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
    with np.load(path) as data:
        meta = json.loads(str(data["meta"]))
        if meta.get("version") != PLAN_SET_VERSION:
            raise ValueError(f"{path}: plan-set version {meta.get('version')!r}, expected {PLAN_SET_VERSION}")
        return PlanSet(data["steps"], data["offsets"], data["goals"], data["obstacles"], data["obstacle_offsets"], meta)


def load_text_plans(path: str | Path) -> list[np.ndarray]:
    """Plans of a text file as (K, 4) arrays (x, y, 0, theta); raises ``ValueError`` naming a malformed line."""
    plans: list[np.ndarray] = []
    block: list[list[float]] = []
    text = Path(path).read_text()
    for number, raw in enumerate(text.splitlines(), start=1):
        line = raw.strip()
        if not line:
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


def load_plans(path: str | Path | None = None) -> list[np.ndarray]:
    """Plans for the env (entry 0 = the stance foot) from our ``.npz`` or a text file (default: shipped set)."""
    path = Path(path) if path else DEFAULT_PLANS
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
