"""Learning efficiency and stability across seeds, from the ``progress.csv`` of each training run.

Per seed: env samples to reach a return threshold (censored at the run's last sample count when it never gets
there: such a seed enters the mean at that count, so the mean is a lower bound, and is counted in ``censored``),
peak return, final return (mean over the last 10 % of
iterations) and late-training variance (variance of the return over those iterations). Across seeds: the
learning-curve deviation, the mean over iterations of the cross-seed standard deviation of the return. The
return is the ``mean_return`` column (rsl-rl's mean over the last 100 finished training episodes); iterations
before the first finished episode (NaN) are skipped. Standard deviations across seeds are sample standard
deviations (``ddof=1``); the late-training variance over iterations uses ``ddof=0``.
"""

from __future__ import annotations

import itertools
import math
from pathlib import Path

import numpy as np

from humam_legged.rl.progress_csv import read_progress_rows


def read_progress(path: str | Path) -> dict[str, np.ndarray]:
    """Columns of a ``progress.csv`` as float arrays (empty cells are NaN).

    Raises:
        FileNotFoundError: ``path`` does not exist. ValueError: it lacks ``env_samples`` or ``mean_return``.
    """
    path = Path(path)
    if not path.exists():
        raise FileNotFoundError(f"no such progress file: {path}")
    rows = read_progress_rows(path)
    if not rows or not {"env_samples", "mean_return"} <= set(rows[0]):
        raise ValueError(f"{path} is not a training progress file (needs env_samples and mean_return columns)")
    return {k: np.array([float(r[k]) if r[k] not in ("", None) else np.nan for r in rows]) for k in rows[0]}


def samples_to_threshold(samples: np.ndarray, returns: np.ndarray, threshold: float) -> float:
    """Env samples at the first iteration whose return is >= ``threshold``; NaN if it is never reached."""
    hit = np.flatnonzero(np.nan_to_num(np.asarray(returns, dtype=np.float64), nan=-np.inf) >= threshold)
    return float(np.asarray(samples)[hit[0]]) if len(hit) else float("nan")


def bootstrap_ci(
    values: np.ndarray, level: float = 0.95, resamples: int = 10_000, seed: int = 0
) -> tuple[float, float]:
    """Percentile bootstrap confidence interval of the mean of ``values`` (NaNs dropped); NaNs if < 2 values."""
    values = np.asarray(values, dtype=np.float64)
    values = values[np.isfinite(values)]
    if len(values) < 2:
        return float("nan"), float("nan")
    rng = np.random.default_rng(seed)
    means = values[rng.integers(len(values), size=(resamples, len(values)))].mean(axis=1)
    tail = 100 * (1 - level) / 2
    return float(np.percentile(means, tail)), float(np.percentile(means, 100 - tail))


def bootstrap_difference_ci(
    a: np.ndarray, b: np.ndarray, level: float = 0.95, resamples: int = 10_000, seed: int = 0
) -> tuple[float, float]:
    """Percentile bootstrap CI of ``mean(a) - mean(b)``, each group resampled on its own (its seeds with
    replacement); NaNs dropped, NaNs if either group has fewer than 2 values. With 3 seeds a group has only
    10 distinct resampled means, so the interval is coarse and, if anything, too narrow."""
    a, b = (np.asarray(v, dtype=np.float64) for v in (a, b))
    a, b = a[np.isfinite(a)], b[np.isfinite(b)]
    if len(a) < 2 or len(b) < 2:
        return float("nan"), float("nan")
    rng = np.random.default_rng(seed)
    diff = a[rng.integers(len(a), size=(resamples, len(a)))].mean(axis=1)
    diff -= b[rng.integers(len(b), size=(resamples, len(b)))].mean(axis=1)
    tail = 100 * (1 - level) / 2
    return float(np.percentile(diff, tail)), float(np.percentile(diff, 100 - tail))


def permutation_p_value(
    a: list[float] | np.ndarray, b: list[float] | np.ndarray, max_splits: int = 20_000, seed: int = 0
) -> float:
    """Two-sided permutation p-value of ``mean(a) - mean(b)``: the share of the ways to split the pooled values
    into groups of ``len(a)`` and ``len(b)`` whose difference of means is at least as far from 0 as the observed one.

    Every split is counted when there are at most ``max_splits`` (exact), else ``max_splits`` random ones and the
    observed one. Non-finite values dropped; NaN if either group has fewer than 2 values. With 3 seeds per group
    there are 20 splits, so the smallest p is 2/20 = 0.1: reached when the two groups do not overlap at all (a
    split and its mirror image tie); with 3 and 2 it is 1/10.
    """
    a, b = (np.asarray(v, dtype=np.float64) for v in (a, b))
    a, b = a[np.isfinite(a)], b[np.isfinite(b)]
    if len(a) < 2 or len(b) < 2:
        return float("nan")
    pooled = np.concatenate([a, b])
    if math.comb(len(pooled), len(a)) <= max_splits:
        in_a = np.zeros((math.comb(len(pooled), len(a)), len(pooled)), dtype=bool)
        for row, chosen in enumerate(itertools.combinations(range(len(pooled)), len(a))):
            in_a[row, list(chosen)] = True
    else:
        order = np.argsort(np.random.default_rng(seed).random((max_splits, len(pooled))), axis=1)
        in_a = np.zeros((max_splits + 1, len(pooled)), dtype=bool)
        np.put_along_axis(in_a[:-1], order[:, : len(a)], True, axis=1)
        in_a[-1, : len(a)] = True  # the observed split
    diff = (in_a * pooled).sum(axis=1) / len(a) - (~in_a * pooled).sum(axis=1) / len(b)
    # a tolerance on the scale of the values, so that float rounding cannot split a tie of equal differences
    tolerance = 1e-9 * max(1.0, float(np.abs(pooled).max()))
    return float(np.mean(np.abs(diff) >= abs(a.mean() - b.mean()) - tolerance))


def seed_statistics(values: list[float] | np.ndarray) -> dict[str, float | list[float] | int]:
    """Mean, std, 95 % bootstrap CI and count of the finite per-seed ``values`` (which are kept as a list)."""
    values = np.asarray(values, dtype=np.float64)
    finite = values[np.isfinite(values)]
    low, high = bootstrap_ci(finite)
    return {
        "values": values.tolist(),
        "count": int(len(finite)),
        "mean": float(finite.mean()) if len(finite) else float("nan"),
        "std": float(finite.std(ddof=1)) if len(finite) > 1 else (0.0 if len(finite) else float("nan")),
        "ci_low": low,
        "ci_high": high,
    }


def learning_statistics(
    curves: list[dict[str, np.ndarray]], thresholds: tuple[float, ...] = (240.0, 260.0), late_fraction: float = 0.1
) -> dict[str, dict]:
    """Paper Table 3 for one policy over seeds.

    Args:
        curves: One ``read_progress`` result per seed (``env_samples`` and ``mean_return`` are used).
        thresholds: Returns whose first crossing is reported in env samples.
        late_fraction: Share of the last iterations that counts as late training / final performance.

    Returns:
        ``{"samples_to_<thr>": stats, "peak": stats, "final": stats, "late_variance": stats,
        "curve_deviation": {"value": float}, "collapsed": {"value": float, "seeds": int}}`` with ``stats`` from
        ``seed_statistics``; ``samples_to_<thr>`` also has ``censored``, the number of seeds that never reached it
        (entered at their last sample count); ``collapsed`` counts the seeds that ``training_course`` calls
        collapsed.
        The curves are aligned on iteration index and cut to the shortest for the cross-seed deviation.
    """
    if not curves:
        raise ValueError("learning_statistics needs at least one curve")
    if not 0 < late_fraction <= 1:
        raise ValueError(f"late_fraction must be in (0, 1], got {late_fraction}")
    out: dict[str, dict] = {}
    for thr in thresholds:
        reached = np.array([samples_to_threshold(c["env_samples"], c["mean_return"], thr) for c in curves])
        limits = np.array([float(np.asarray(c["env_samples"])[-1]) for c in curves])
        stats = seed_statistics(np.where(np.isfinite(reached), reached, limits))
        out[f"samples_to_{thr:g}"] = {**stats, "censored": int((~np.isfinite(reached)).sum())}
    peaks, finals, late_vars = [], [], []
    for c in curves:
        ret = np.asarray(c["mean_return"], dtype=np.float64)
        late = ret[-max(1, int(round(late_fraction * len(ret)))) :]
        late = late[np.isfinite(late)]
        peaks.append(float(np.nanmax(ret)) if np.isfinite(ret).any() else float("nan"))
        finals.append(float(late.mean()) if len(late) else float("nan"))
        late_vars.append(float(late.var()) if len(late) else float("nan"))
    out["peak"] = seed_statistics(peaks)
    out["final"] = seed_statistics(finals)
    out["late_variance"] = seed_statistics(late_vars)
    length = min(len(c["mean_return"]) for c in curves)
    stacked = np.stack([np.asarray(c["mean_return"][:length], dtype=np.float64) for c in curves])
    valid = np.isfinite(stacked).all(axis=0)
    deviation = float(stacked[:, valid].std(axis=0, ddof=1).mean()) if valid.any() and len(curves) > 1 else float("nan")
    out["curve_deviation"] = {"value": deviation, "iterations": int(valid.sum())}
    collapsed = sum(training_course(c, late_fraction=late_fraction)["collapsed"] for c in curves)
    out["collapsed"] = {"value": float(collapsed), "seeds": len(curves)}
    return out


def training_course(
    curve: dict[str, np.ndarray], window_samples: float = 0.5e6, drop: float = 0.5, late_fraction: float = 0.1
) -> dict[str, float | bool]:
    """Whether and when one run collapsed: its smoothed peak, where its return fell from it, and how.

    The return is smoothed by a trailing mean over ``window_samples`` env samples (so that one lucky
    iteration is no peak). A run has collapsed when it ends below ``drop`` times that peak: its smoothed return
    at the last iteration (``end``, the same trailing mean as the peak) is below it. It fell at the first
    iteration after the peak whose smoothed return is below ``drop`` times the peak; a run that fell and came back
    above has not collapsed. The end, not the final return (mean over the last ``late_fraction`` of iterations,
    as in ``learning_statistics``), decides, because a fall inside that last fraction can leave the final return
    above ``drop`` times the peak: the last 10 % of a 10 M-sample run is 1 M samples, good ones and fallen ones.

    Args:
        curve: One ``read_progress`` result; ``env_samples`` and ``mean_return`` are used, and
            ``mean_episode_length`` and ``Loss/surrogate`` where present.

    Returns:
        ``peak`` (smoothed return) and ``peak_samples`` (env samples at the end of its window); ``end``
        (smoothed return at the last iteration); ``final``; ``retained`` (final / peak); ``collapsed``;
        ``fell_at_samples`` (NaN if it never fell below ``drop`` times the peak); ``episode_length_at_peak`` and
        ``episode_length_final`` (control steps, smoothed like the return); ``surrogate_to_peak`` and
        ``surrogate_after_peak``, the mean PPO surrogate loss up to and after the peak (NaN where missing).
    """
    if not 0 < drop < 1:
        raise ValueError(f"drop must be in (0, 1), got {drop}")
    samples = np.asarray(curve["env_samples"], dtype=np.float64)
    ret = np.asarray(curve["mean_return"], dtype=np.float64)
    nan = float("nan")
    finite = np.isfinite(ret)
    if not finite.any():
        return {k: nan for k in ("peak", "peak_samples", "end", "final", "retained", "fell_at_samples")} | {
            "collapsed": False,
            "episode_length_at_peak": nan,
            "episode_length_final": nan,
            "surrogate_to_peak": nan,
            "surrogate_after_peak": nan,
        }
    per_iteration = float(np.median(np.diff(samples))) if len(samples) > 1 else float(samples[0])
    width = max(1, int(round(window_samples / per_iteration)))

    def trailing_mean(values: np.ndarray) -> np.ndarray:
        ok = np.isfinite(values)
        sums = np.cumsum(np.where(ok, values, 0.0))
        counts = np.cumsum(ok)
        sums[width:] = sums[width:] - sums[:-width]
        counts[width:] = counts[width:] - counts[:-width]
        with np.errstate(invalid="ignore", divide="ignore"):
            return np.where(counts > 0, sums / np.maximum(counts, 1), np.nan)

    smooth = trailing_mean(ret)
    top = int(np.nanargmax(smooth))
    peak = float(smooth[top])
    late = ret[-max(1, int(round(late_fraction * len(ret)))) :]
    late = late[np.isfinite(late)]
    final = float(late.mean()) if len(late) else nan
    end = float(smooth[-1])
    fell = np.flatnonzero(np.nan_to_num(smooth[top:], nan=np.inf) < drop * peak)
    length = curve.get("mean_episode_length")
    length = trailing_mean(np.asarray(length, dtype=np.float64)) if length is not None else np.full(len(ret), nan)
    surrogate = curve.get("Loss/surrogate")
    surrogate = np.asarray(surrogate, dtype=np.float64) if surrogate is not None else np.full(len(ret), nan)

    def mean_of(values: np.ndarray) -> float:
        values = values[np.isfinite(values)]
        return float(values.mean()) if len(values) else nan

    return {
        "peak": peak,
        "peak_samples": float(samples[top]),
        "end": end,
        "final": final,
        "retained": final / peak if peak > 0 else nan,
        "collapsed": bool(peak > 0 and end < drop * peak),
        "fell_at_samples": float(samples[top + fell[0]]) if len(fell) else nan,
        "episode_length_at_peak": float(length[top]),
        "episode_length_final": float(length[-1]),
        "surrogate_to_peak": mean_of(surrogate[: top + 1]),
        "surrogate_after_peak": mean_of(surrogate[top + 1 :]),
    }


def window_means(
    curve: dict[str, np.ndarray], marks_samples: np.ndarray, window_samples: float, column: str = "mean_return"
) -> np.ndarray:
    """Mean of ``column`` over the iterations whose env samples lie in (mark − window, mark], for each mark.

    Returns:
        One value per mark; NaN for a mark the run has not reached yet (its last sample count is below it), for a
        window with no finite value, and for every mark when the curve lacks ``column``.
    """
    marks = np.asarray(marks_samples, dtype=np.float64)
    if column not in curve:
        return np.full(len(marks), np.nan)
    samples = np.asarray(curve["env_samples"], dtype=np.float64)
    values = np.asarray(curve[column], dtype=np.float64)
    out = np.full(len(marks), np.nan)
    for i, mark in enumerate(marks):
        inside = (samples > mark - window_samples) & (samples <= mark) & np.isfinite(values)
        if samples[-1] >= mark and inside.any():
            out[i] = values[inside].mean()
    return out
