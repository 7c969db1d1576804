"""Where a policy falls on curved walking: each episode's footstep plan beside its outcome.

The footstep planner turns a foot at most ``MAX_TURN`` (0.4 rad) a step. ``max_turn_runs`` counts, per
plan, the longest run of consecutive steps that turn that much; ``falls_by_plan`` runs a policy once per plan of
one sweep point (``robustness.run_episodes``: deterministic, randomization off but for the friction) and splits
its falls by that count, with a one-sided Fisher exact test of "plans with back-to-back maximal turns make it
fall more often", and the share of touchdowns that slid (``robustness.touchdown_slides``): over all episodes, in
the ``BEFORE_FALL`` control steps before each fall, and in the episodes without one; and the share of stance
steps in which the loaded foot slipped (``robustness.stance_slips``), before the falls and without one.
"""

from __future__ import annotations

import math
import tempfile
from pathlib import Path

import numpy as np

from envs.task.planner import MAX_TURN
from humam_legged.evaluation.robustness import (
    SLIDE_DISTANCE,
    STANCE_LOAD,
    STANCE_SLIP,
    run_episodes,
    share,
)

TURN_RUNS = ((0, 1), (2, 2), (3, None))  # the table's bins of the longest run, inclusive (None: no upper end)
TIGHT = 2  # a plan with a run of at least this many maximal turns is a tight-turn plan
BEFORE_FALL = 80  # control steps (2 s at 40 Hz) before a fall whose touchdowns are counted apart


def max_turn_runs(plans: np.ndarray, plan_len: np.ndarray, max_turn: float = MAX_TURN) -> np.ndarray:
    """(n,) the longest run of consecutive steps of each plan that turn by ``max_turn`` (rad) or more.

    Args:
        plans: (n, k, 4) world footstep targets (x, y, z in m, yaw in rad); plan_len: (n,) targets in each.
    """
    turn = np.abs((np.diff(plans[..., 3], axis=1) + np.pi) % (2 * np.pi) - np.pi) >= max_turn - 1e-6
    turn &= np.arange(1, plans.shape[1])[None, :] < plan_len[:, None]  # steps inside the plan only
    runs = np.zeros(len(plans), dtype=np.int64)
    current = np.zeros(len(plans), dtype=np.int64)
    for step in turn.T:  # over a plan's steps (k of them), vectorized over the plans
        current = np.where(step, current + 1, 0)
        runs = np.maximum(runs, current)
    return runs


def fisher_greater(hits_a: int, n_a: int, hits_b: int, n_b: int) -> float:
    """One-sided Fisher exact p that group a's rate (``hits_a`` of ``n_a``) exceeds group b's, by chance alone."""
    hits, total = hits_a + hits_b, n_a + n_b
    if hits == 0:
        return 1.0
    tail = sum(math.comb(n_a, k) * math.comb(n_b, hits - k) for k in range(hits_a, min(hits, n_a) + 1))
    return tail / math.comb(total, hits)


def falls_by_plan(policies: dict[str, str], frictions: list[float], episodes: int, seed: int = 0, log=print):
    """Every ONNX policy ``{label: path}`` on ``jvrc_curved`` at each friction, ``episodes`` plans each.

    Returns rows: policy, friction, episodes, falls, the falls that were leg-on-leg contacts, success,
    ``(falls, episodes)`` per ``TURN_RUNS`` bin, the fall counts of tight-turn plans and the others (``TIGHT``),
    the shares of touchdowns that slid (all, those of the ``BEFORE_FALL`` steps before each fall, those of the
    episodes without a fall) and the shares of stance steps that slipped (before a fall, without one).
    """
    from humam_legged.evaluation.evaluate import OnnxActor

    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for label, path in policies.items():
            actor = OnnxActor(path)
            cfg = actor.env_config("jvrc_curved")
            for friction in frictions:
                e = run_episodes(actor, cfg, "friction", float(friction), episodes, seed, Path(tmp))
                runs = max_turn_runs(e.plans, e.plan_len)
                bins = [(lo <= runs) & (runs <= (np.inf if hi is None else hi)) for lo, hi in TURN_RUNS]
                tight = runs >= TIGHT
                before_fall = e.fell[e.slide_env] & (e.slide_step >= e.length[e.slide_env] - BEFORE_FALL)
                stance_before = e.fell[e.stance_env] & (e.stance_step >= e.length[e.stance_env] - BEFORE_FALL)
                stance_no_fall = ~e.fell[e.stance_env]
                slid = e.slides > SLIDE_DISTANCE
                row = {
                    "policy": label,
                    "friction": float(friction),
                    "episodes": len(e.fell),
                    "falls": int(e.fell.sum()),
                    "leg_contact": int(e.leg_contact.sum()),
                    "success": float(e.success.mean()),
                    "bins": [(int(e.fell[b].sum()), int(b.sum())) for b in bins],
                    "tight": (int(e.fell[tight].sum()), int(tight.sum())),
                    "other": (int(e.fell[~tight].sum()), int((~tight).sum())),
                    "slid_share": share(slid),
                    "slid_before_fall": share(slid[before_fall]),
                    "slid_no_fall": share(slid[~e.fell[e.slide_env]]),
                    "slipped_before_fall": share(e.stance_slipped[stance_before]),
                    "slipped_no_fall": share(e.stance_slipped[stance_no_fall]),
                }
                (tf, tn), (of, on) = row["tight"], row["other"]
                log(f"{label} friction {friction:g}: falls {row['falls']} of {len(e.fell)}, tight-turn plans {tf} "
                    f"of {tn}, others {of} of {on}")  # fmt: skip
                rows.append(row)
    return rows


def percent(value: float, decimals: int = 0) -> str:
    """``value`` (a share) as a percentage, "–" where it is NaN (nothing to count)."""
    return f"{value:.{decimals}%}" if value == value else "–"


def falls_report(rows: list[dict], command: str) -> str:
    """``falls_by_plan.md``: a row per policy and friction, then the tight-turn test per friction, pooled."""

    def label(lo, hi):
        return f"{lo}" if lo == hi else (f"{lo}-{hi}" if hi is not None else f">= {lo}")

    lines = [
        "# Curved-walking falls by footstep plan",
        "",
        f"Command: `{command}`",
        "",
        f"One episode per plan, deterministic policy, randomization off but for the friction of the floor and feet "
        f"(`humam_legged/evaluation/falls.py`). Plans binned by their longest run of consecutive steps turning "
        f"{MAX_TURN:g} rad, the planner's maximum per step; slid: touchdowns whose sole travels more "
        f"than {SLIDE_DISTANCE * 100:g} cm in the 75 ms after landing: of all touchdowns, of those in the "
        f"{BEFORE_FALL} control steps before a fall, of those in the episodes without a fall; stance slips: the "
        f"control steps of a foot bearing more than {STANCE_LOAD:.0%} of the weight before and after them in "
        f"which its sole travels more than {STANCE_SLIP * 100:g} cm, in the same two windows.",
        "",
        "| policy | friction | success | falls | of them leg on leg | "
        + " | ".join(f"falls, run {label(lo, hi)}" for lo, hi in TURN_RUNS)
        + " | slid | slid before a fall | slid, no fall | stance slips before a fall | stance slips, no fall |",
        "|---" * (10 + len(TURN_RUNS)) + "|",
    ]
    for r in rows:
        cells = " | ".join(f"{f} of {n}" for f, n in r["bins"])
        lines.append(
            f"| {r['policy']} | {r['friction']:g} | {r['success']:.0%} | {r['falls']} of {r['episodes']} "
            f"| {r['leg_contact']} | {cells} "
            f"| {percent(r['slid_share'])} | {percent(r['slid_before_fall'])} | {percent(r['slid_no_fall'])} "
            f"| {percent(r['slipped_before_fall'], 1)} | {percent(r['slipped_no_fall'], 1)} |"
        )
    lines += [
        "",
        f"Pooled over the policies (plans with a run of >= {TIGHT} maximal turns against the others; one-sided "
        "Fisher exact p that the tight-turn plans fall more often):",
        "",
        "| friction | tight-turn plans: falls | other plans: falls | p |",
        "|---|---|---|---|",
    ]
    for friction in dict.fromkeys(r["friction"] for r in rows):
        group = [r for r in rows if r["friction"] == friction]
        tf, tn = (sum(r["tight"][i] for r in group) for i in (0, 1))
        of, on = (sum(r["other"][i] for r in group) for i in (0, 1))
        p = fisher_greater(tf, tn, of, on)
        lines.append(f"| {friction:g} | {tf} of {tn} ({tf / max(tn, 1):.1%}) | {of} of {on} ({of / max(on, 1):.1%}) "
                     f"| {p:.2g} |")  # fmt: skip
    return "\n".join(lines) + "\n"


def falls_command(
    sources: list[str],
    labels: list[str] | None,
    checkpoint: str | None,
    frictions: list[float],
    episodes: int,
    seed: int,
    output: Path,
    command: str,
) -> Path:
    """``scripts/falls_by_plan.py``: check the arguments, export run directories, run ``falls_by_plan`` and write
    ``falls_by_plan.md`` into ``output``; returns its path.

    Raises:
        ValueError: Naming the bad value. FileNotFoundError: A policy that is neither ONNX nor a run directory.
    """
    from humam_legged.evaluation.command import default_label
    from humam_legged.evaluation.evaluate import resolve_policy

    if episodes < 1:
        raise ValueError(f"--episodes must be >= 1, got {episodes}")
    if bad := [f for f in frictions if f <= 0]:
        raise ValueError(f"--friction must be > 0, got {bad[0]:g}")
    labels = labels or [default_label(source) for source in sources]
    if len(labels) != len(sources) or len(set(labels)) != len(labels):
        raise ValueError(f"--labels must name each of the {len(sources)} policies once, got {labels}")
    with tempfile.TemporaryDirectory() as tmp:
        policies = {
            label: str(resolve_policy(source, tmp, label, checkpoint))
            for label, source in zip(labels, sources, strict=True)
        }
        rows = falls_by_plan(policies, frictions, episodes, seed)
    output.mkdir(parents=True, exist_ok=True)
    path = output / "falls_by_plan.md"
    path.write_text(falls_report(rows, command))
    return path
