"""Markdown report, CSV tables and figures of an evaluation (and of a multi-seed study).

Layout follows the paper's Tables 3–6: learning efficiency and stability, reward decomposition per task,
joint torques on the forward task, energy per task, plus task success. A *group* is one policy type
(e.g. ``mamba``) with one member per seed; every table entry is the mean over the group's members (± the
sample standard deviation across members when there are several). With exactly two groups, the first is compared
against the second (the baseline) in percent.
"""

from __future__ import annotations

import csv
import warnings
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from envs.mdp.rewards import MAX_STEP_REWARD, TERMS
from humam_legged.evaluation import paper
from humam_legged.evaluation.metrics import percent_change

LEARNING_ROWS = (  # key, label, lower is better, scale, format
    ("samples_to_240", "Samples to reach 240 returns (M)", True, 1e-6, "{:.2f}"),
    ("samples_to_260", "Samples to reach 260 returns (M)", True, 1e-6, "{:.2f}"),
    ("curve_deviation", "Learning curve deviation", True, 1.0, "{:.2f}"),
    ("late_variance", "Late training variance", True, 1.0, "{:.2f}"),
    ("peak", "Peak performance", False, 1.0, "{:.2f}"),
    ("final", "Final performance (last 10%)", False, 1.0, "{:.2f}"),
)


def task_label(task: str) -> str:
    """``jvrc_forward`` -> ``Forward``: a task's name in the report's tables and plot titles."""
    return task.removeprefix("jvrc_").capitalize()


def _member_values(members: list[dict], task: str, section: str, key: str, field: str | None = None) -> np.ndarray:
    values = []
    for m in members:
        entry = m[task][section].get(key)  # None for a metric that results of older versions lack
        values.append(float("nan") if entry is None else entry[field] if field else entry)
    return np.asarray(values, dtype=np.float64)


def _fmt(values: np.ndarray, fmt: str = "{:.3f}", spread: bool = True) -> str:
    finite = values[np.isfinite(values)]
    if len(finite) == 0:
        return "–"
    text = fmt.format(finite.mean())
    if spread and len(finite) > 1:
        text += " ± " + fmt.format(finite.std(ddof=1))
    return text


def _change(a: np.ndarray, b: np.ndarray) -> str:
    a, b = a[np.isfinite(a)], b[np.isfinite(b)]
    if not len(a) or not len(b):
        return "–"
    return f"{percent_change(a.mean(), b.mean()):+.1f}%"


def reward_table(groups: dict[str, list[dict]], tasks: list[str]) -> str:
    names = list(groups)
    header = "| Task | " + " | ".join(f"{t} ({g})" for t in (*TERMS, "total") for g in names) + " |"
    lines = [header, "|---" * (1 + len(names) * (len(TERMS) + 1)) + "|"]
    for task in [*tasks, "average"]:
        cells = []
        for term in (*TERMS, "total"):
            for g in names:
                if task == "average":
                    v = np.array([_member_values(groups[g], t, "reward", term).mean() for t in tasks])
                    cells.append(f"{v.mean():.3f}")
                else:
                    cells.append(_fmt(_member_values(groups[g], task, "reward", term), spread=term == "total"))
        lines.append(f"| {task_label(task)} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def _joints(groups: dict[str, list[dict]], task: str) -> list[str]:
    """The joints of the torque statistics of ``task`` (the robot's leg joints, in its order), then "total"."""
    first = next(iter(groups.values()))[0][task]["torque"]
    return [*(j for j in first if j != "total"), "total"]


def torque_table(groups: dict[str, list[dict]], task: str) -> str:
    names = list(groups)
    compare = len(names) == 2
    header = ["Joint", *(f"mean ± std ({g})" for g in names), *(f"peak ({g})" for g in names)]
    if compare:
        header += [f"change mean ({names[0]} vs {names[1]})", "change peak"]
    lines = ["| " + " | ".join(header) + " |", "|---" * len(header) + "|"]
    for joint in _joints(groups, task):
        label = "Total (mean of joints, max peak)" if joint == "total" else joint
        means = {g: _member_values(groups[g], task, "torque", joint, "mean") for g in names}
        stds = {g: _member_values(groups[g], task, "torque", joint, "std") for g in names}
        peaks = {g: _member_values(groups[g], task, "torque", joint, "peak") for g in names}
        row = [label, *(f"{means[g].mean():.2f} ± {stds[g].mean():.2f}" for g in names)]
        row += [f"{peaks[g].mean():.2f}" for g in names]
        if compare:
            row += [_change(means[names[0]], means[names[1]]), _change(peaks[names[0]], peaks[names[1]])]
        lines.append("| " + " | ".join(row) + " |")
    return "\n".join(lines)


def energy_table(groups: dict[str, list[dict]], tasks: list[str]) -> str:
    names = list(groups)
    cols = (("j_per_m", "J/m", "{:.0f}"), ("power_w", "W", "{:.1f}"), ("power_w_per_kg", "W/kg", "{:.2f}"))
    header = ["Task", *(f"{label} ({g})" for _, label, _ in cols for g in names)]
    lines = ["| " + " | ".join(header) + " |", "|---" * len(header) + "|"]
    for task in tasks:
        row = [task_label(task)]
        for key, _, fmt in cols:
            row += [_fmt(_member_values(groups[g], task, "energy", key), fmt) for g in names]
        lines.append("| " + " | ".join(row) + " |")
    return "\n".join(lines)


SUCCESS_COLUMNS = (
    ("targets_per_episode", "targets/episode", "{:.1f}"),
    ("reachable_per_episode", "reachable/episode", "{:.1f}"),
    ("reached_fraction", "reached/reachable", "{:.2f}"),
    ("episode_length", "episode length", "{:.1f}"),
    ("fall_rate", "fall rate", "{:.2f}"),
)


def success_table(groups: dict[str, list[dict]], tasks: list[str]) -> str:
    names = list(groups)
    header = ["Task", *(f"{label} ({g})" for _, label, _ in SUCCESS_COLUMNS for g in names)]
    lines = ["| " + " | ".join(header) + " |", "|---" * len(header) + "|"]
    for task in tasks:
        row = [task_label(task)]
        for key, _, fmt in SUCCESS_COLUMNS:
            row += [_fmt(_member_values(groups[g], task, "success", key), fmt) for g in names]
        lines.append("| " + " | ".join(row) + " |")
    return "\n".join(lines)


def paper_table(groups: dict[str, list[dict]], tasks: list[str]) -> str:
    """Reward per step (Table 4) and energy (Table 6) of each group beside the paper's HuMam and MLP figures; with
    all five tasks, a last row of means as the paper averages them (J/m over the four walking tasks). A task in which
    no episode ended is left out."""
    names = list(groups)
    columns = (("reward/step", "reward", "total", "{:.3f}"), ("J/m", "energy", "j_per_m", "{:.0f}"))
    columns += (("W", "energy", "power_w", "{:.1f}"), ("m/s", "energy", "speed_m_per_s", "{:.3f}"))

    def ours(g: str, task: str, section: str, key: str) -> float:
        if task != "mean":
            return float(_member_values(groups[g], task, section, key).mean())
        values = [_member_values(groups[g], t, section, key).mean() for t in paper.REWARD_TERMS]
        return float(np.nanmean(values))

    def theirs(task: str, section: str, key: str) -> tuple[float, float] | None:
        if section == "reward":
            return paper.REWARD_MEAN if task == "mean" else paper.REWARD_TERMS.get(task, {}).get(key)
        if key == "speed_m_per_s":  # not published; implied by its power and cost per metre
            return paper.implied_speed(task) if task in paper.ENERGY else None
        return paper.ENERGY_MEAN.get(key) if task == "mean" else paper.ENERGY.get(task, {}).get(key)

    header = ["Task"]
    for label, *_ in columns:
        header += [*(f"{label} ({g})" for g in names), f"{label} (paper HuMam)", f"{label} (paper MLP)"]
    lines = ["| " + " | ".join(header) + " |", "|---" * len(header) + "|"]
    # a task in which no episode ended holds start-up figures only: they are not the paper's quantities
    tasks = [t for t in tasks if all(_member_values(groups[g], t, "success", "episodes").sum() > 0 for g in names)]
    rows = [*tasks, "mean"] if set(paper.REWARD_TERMS) <= set(tasks) else list(tasks)
    for task in rows:
        row = ["Mean of the five tasks" if task == "mean" else task_label(task)]
        for _, section, key, fmt in columns:
            row += [fmt.format(v) if np.isfinite(v) else "–" for v in (ours(g, task, section, key) for g in names)]
            published = theirs(task, section, key)
            row += [fmt.format(v) for v in published] if published else ["–", "–"]
        lines.append("| " + " | ".join(row) + " |")
    return "\n".join(lines)


def _learning_cell(stats: dict, key: str, scale: float, fmt: str) -> str:
    """``mean ± std [CI]``; a threshold some seeds never reached is a lower bound (``≥``) and says how many."""
    n, censored = len(stats["values"]), stats.get("censored", 0)
    mean = stats["mean"] * scale
    if not np.isfinite(mean):
        return "–"
    if censored == n:
        return f"not reached by {fmt.format(mean)} ({n} of {n} seeds)"
    cell = f"{fmt.format(mean)} ± {fmt.format(stats['std'] * scale)}"
    if np.isfinite(stats["ci_low"]):
        cell += f" [{fmt.format(stats['ci_low'] * scale)}, {fmt.format(stats['ci_high'] * scale)}]"
    if censored:
        cell = f"≥ {cell} ({censored} of {n} not reached, counted at their last sample)"
    elif stats["count"] < n:
        cell += f" ({stats['count']} of {n} seeds)"
    return cell


def _improvement(a: float, b: float, lower_better: bool) -> str:
    """How much better ``a`` is than ``b`` in percent of ``b`` (positive: better)."""
    if not (np.isfinite(a) and np.isfinite(b) and b != 0):
        return "–"
    return f"{(b - a) / abs(b) * 100 if lower_better else (a - b) / abs(b) * 100:+.1f}%"


def learning_table(learning: dict[str, dict], with_paper: bool = False) -> str:
    """Table 3: one row per metric, one column per group (mean ± std [95 % bootstrap CI]), the first group's
    improvement over the second when there are two, and the paper's HuMam and baseline with ``with_paper``."""
    names = list(learning)
    compare = len(names) == 2
    header = ["Metric", *names] + ([f"improvement ({names[0]} vs {names[1]})"] if compare else [])
    header += ["paper HuMam", "paper MLP", "paper improvement (HuMam vs MLP)"] if with_paper else []
    lines = ["| " + " | ".join(header) + " |", "|---" * len(header) + "|"]
    for key, label, lower_better, scale, fmt in LEARNING_ROWS:
        if key not in learning[names[0]]:
            continue
        row, means = [label], []
        for g in names:
            stats = learning[g][key]
            if "value" in stats:
                mean = stats["value"] * scale
                row.append(fmt.format(mean) if np.isfinite(mean) else "–")
            else:
                mean = stats["mean"] * scale
                row.append(_learning_cell(stats, key, scale, fmt))
            means.append(mean)

        if compare:
            censored = any(learning[g][key].get("censored", 0) for g in names)
            row.append("– (censored)" if censored else _improvement(*means, lower_better))
        if with_paper:
            ours, theirs = paper.LEARNING[key]
            row += [fmt.format(ours * scale), fmt.format(theirs * scale), _improvement(ours, theirs, lower_better)]
        lines.append("| " + " | ".join(row) + " |")
    return "\n".join(lines)


def write_csvs(out_dir: Path, groups: dict[str, list[dict]], labels: dict[str, list[str]], tasks: list[str]) -> None:
    """``reward.csv``, ``torque.csv``, ``energy.csv``, ``success.csv``: one row per member (and task/joint)."""
    sections = {
        "reward": [*TERMS, "total"],
        "energy": ["power_w", "power_w_per_kg", "energy_j", "distance_m", "j_per_m", "speed_m_per_s"],
        "success": ["episodes", "unfinished", "falls", "fall_rate", "targets_per_episode", "episode_length"]
        + ["reachable_per_episode", "reached_fraction"],
    }
    for section, keys in sections.items():
        with (out_dir / f"{section}.csv").open("w", newline="") as f:
            w = csv.writer(f)
            w.writerow(["group", "policy", "task", *keys])
            for g, members in groups.items():
                for label, m in zip(labels[g], members, strict=True):
                    for task in tasks:
                        w.writerow([g, label, task, *(f"{m[task][section].get(k, float('nan')):.6g}" for k in keys)])
    with (out_dir / "torque.csv").open("w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["group", "policy", "task", "joint", "mean_abs_nm", "std_abs_nm", "peak_abs_nm"])
        for g, members in groups.items():
            for label, m in zip(labels[g], members, strict=True):
                for task in tasks:
                    for joint in m[task]["torque"]:
                        s = m[task]["torque"][joint]
                        w.writerow([g, label, task, joint, f"{s['mean']:.6g}", f"{s['std']:.6g}", f"{s['peak']:.6g}"])


def write_learning_csv(out_dir: Path, learning: dict[str, dict]) -> None:
    with (out_dir / "learning.csv").open("w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["group", "metric", "mean", "std", "ci_low", "ci_high", "per_seed"])
        for g, stats in learning.items():
            for key, s in stats.items():
                if "value" in s:
                    w.writerow([g, key, f"{s['value']:.6g}", "", "", "", ""])
                else:
                    per_seed = " ".join(f"{v:.6g}" for v in s["values"])
                    w.writerow([g, key, *(f"{s[k]:.6g}" for k in ("mean", "std", "ci_low", "ci_high")), per_seed])


def pyplot():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def mean_and_band(values: np.ndarray, resamples: int = 2000, seed: int = 0) -> tuple[np.ndarray, ...]:
    """Mean over seeds of ``values`` (seeds, points) and its 95 % percentile-bootstrap band (the seeds resampled
    with replacement, one draw for all points); the band is the mean itself with one seed. NaNs are ignored."""
    with warnings.catch_warnings():  # points before any finished episode are NaN in every seed
        warnings.simplefilter("ignore", RuntimeWarning)
        mean = np.nanmean(values, axis=0)
        if len(values) < 2:
            return mean, mean, mean
        picks = np.random.default_rng(seed).integers(len(values), size=(resamples, len(values)))
        means = np.nanmean(values[picks], axis=1)
        return mean, np.nanpercentile(means, 2.5, axis=0), np.nanpercentile(means, 97.5, axis=0)


def plot_learning_curves(
    path: Path, curves: dict[str, list[dict[str, np.ndarray]]], x: str = "env_samples", points: int = 400
) -> Path:
    """Mean training return across seeds with its 95 % bootstrap band, one line per group, against env samples
    (``x="env_samples"``) or training wall-clock (``x="wall_s"``, each seed interpolated onto ``points`` times);
    where seeds differ in length, each point averages the seeds that got there."""
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(7, 4.2))
    for g, runs in curves.items():
        if x == "wall_s":
            grid = np.linspace(0.0, max(float(r["wall_s"][-1]) for r in runs), points)
            ret = np.stack([np.interp(grid, r["wall_s"], r["mean_return"], left=np.nan, right=np.nan) for r in runs])
            axis = grid / 60.0
        else:  # seeds of unequal length (a study in progress): each point averages the seeds that reached it
            longest = max(runs, key=lambda r: len(r["mean_return"]))
            ret = np.full((len(runs), len(longest["mean_return"])), np.nan)
            for i, r in enumerate(runs):
                ret[i, : len(r["mean_return"])] = r["mean_return"]
            axis = longest["env_samples"] / 1e6
        mean, low, high = mean_and_band(ret)
        (line,) = ax.plot(axis, mean, lw=1.5, label=f"{g} ({len(runs)} seed{'s' if len(runs) > 1 else ''})")
        ax.fill_between(axis, low, high, color=line.get_color(), alpha=0.25, lw=0)
    ax.set_xlabel("training wall-clock (min)" if x == "wall_s" else "env samples (M)")
    ax.set_ylabel("mean training return")
    ax.grid(alpha=0.3)
    ax.legend()
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path


def plot_torque_profiles(path: Path, traces: dict[str, object], seconds: float = 2.0) -> Path:
    """Torque of each leg joint over the first ``seconds`` of env 0, one line per group (one column per leg)."""
    plt = pyplot()
    joints = next(iter(traces.values())).joints
    rows = len(joints) // 2
    fig, axes = plt.subplots(rows, 2, figsize=(8, 1.5 * rows + 1.5), sharex=True, squeeze=False)
    for g, trace in traces.items():
        count = min(len(trace.torque), int(round(seconds / trace.physics_dt)))
        time = np.arange(count) * trace.physics_dt
        for j, ax in enumerate(axes.T.reshape(-1)):
            ax.plot(time, trace.torque[:count, 0, j], lw=0.9, label=g)
    for j, ax in enumerate(axes.T.reshape(-1)):
        ax.set_title(joints[j], fontsize=9)
        ax.grid(alpha=0.3)
    for ax in axes[-1]:
        ax.set_xlabel("time (s)")
    for ax in axes[:, 0]:
        ax.set_ylabel("N·m")
    axes[0, 0].legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def plot_foot_trajectories(path: Path, traces: dict[str, object], title: str) -> Path:
    """Top view of both soles over env 0's first episode against its targets, one panel per group."""
    plt = pyplot()
    fig, axes = plt.subplots(1, len(traces), figsize=(5.5 * len(traces), 4.5), squeeze=False)
    for ax, (g, trace) in zip(axes[0], traces.items(), strict=True):
        ends = np.flatnonzero(trace.done[:, 0])
        stop = ends[0] + 1 if len(ends) else len(trace.done)
        for side, color, name in ((0, "tab:red", "right sole"), (1, "tab:blue", "left sole")):
            ax.plot(trace.sole[:stop, 0, side, 0], trace.sole[:stop, 0, side, 1], color=color, lw=1.2, label=name)
        targets = np.unique(np.round(trace.target[:stop, 0, :2], 4), axis=0)
        ax.scatter(targets[:, 0], targets[:, 1], marker="s", s=70, facecolors="none", edgecolors="k", label="targets")
        ax.plot(trace.end_xy[:stop, 0, 0], trace.end_xy[:stop, 0, 1], color="0.5", ls="--", lw=1, label="pelvis")
        ax.set_aspect("equal", adjustable="datalim")
        ax.set_xlabel("x (m)")
        ax.set_ylabel("y (m)")
        ax.set_title(f"{title}: {g}")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7, loc="best")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def _section(title: str, caption: str, body: str) -> list[str]:
    return [f"## {title}", "", caption, "", body, ""]


@dataclass
class EvaluationResults:
    """What the evaluation part of a report (Tables 4–6, success, the figures) reads.

    Attributes:
        groups: ``{group: [member metrics {task: evaluation.trace_metrics(...)}]}``.
        labels: ``{group: [member label]}`` (e.g. run names), same order as ``groups``.
        traces: ``{group: {task: EvalTrace}}`` of one member per group, for the figures.
        tasks: The evaluated tasks, in table order.
    """

    groups: dict[str, list[dict]]
    labels: dict[str, list[str]]
    traces: dict[str, dict[str, object]]
    tasks: list[str]


@dataclass
class LearningResults:
    """What the learning part of a report (Table 3, the learning curves) reads.

    Attributes:
        statistics: ``{group: metrics.learning_statistics(...)}``.
        curves: ``{group: [progress columns]}`` for the learning-curve figures (against samples and wall-clock).
        with_paper: Put the paper's Table 3 figures beside ours.
    """

    statistics: dict[str, dict]
    curves: dict[str, list[dict[str, np.ndarray]]] | None = None
    with_paper: bool = False


def write_report(
    out_dir: str | Path,
    title: str,
    evaluation: EvaluationResults | None = None,
    learning: LearningResults | None = None,
    preamble: str = "",
    after_learning: str = "",
) -> Path:
    """Write ``report.md`` with every table, the CSVs and the PNGs into ``out_dir``; returns the report path.

    Args:
        evaluation: The evaluated policies; None or no groups for a report of the training curves only.
        learning: The training curves, if there are any (Table 3).
        preamble: Markdown placed under the title. after_learning: Markdown placed after Table 3 and the curves.
    """
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    evaluated = evaluation is not None and bool(evaluation.groups)
    learned = learning is not None and bool(learning.statistics)
    parts = [f"# {title}", ""]
    if preamble:
        parts += [preamble.strip(), ""]
    if evaluated:
        members = {g: ", ".join(evaluation.labels[g]) for g in evaluation.groups}
        parts += ["Policies: " + "; ".join(f"**{g}**: {labels}" for g, labels in members.items()), ""]
    if learned:
        parts += _learning_parts(out_dir, learning)
    if after_learning:
        parts += [after_learning.strip(), ""]
    if evaluated:
        parts += _evaluation_parts(out_dir, evaluation)
        csvs = ["reward", "torque", "energy", "success"] + (["learning"] if learned else [])
        parts += ["CSV files: " + ", ".join(f"`{name}.csv`" for name in csvs) + "."]
    path = out_dir / "report.md"
    path.write_text("\n".join(parts) + "\n")
    return path


def _learning_parts(out_dir: Path, learning: LearningResults) -> list[str]:
    """Table 3 (and ``learning.csv``) and the learning-curve figures."""
    write_learning_csv(out_dir, learning.statistics)
    parts = _section(
        "Learning efficiency and stability (Table 3)",
        "Mean ± std across seeds [95% bootstrap CI of the mean]; returns are rsl-rl's training means. "
        "Improvement is positive where the first policy is better (fewer samples, less deviation or variance, "
        "higher return).",
        learning_table(learning.statistics, learning.with_paper),
    )
    if learning.curves:
        plot_learning_curves(out_dir / "learning_curves.png", learning.curves)
        plot_learning_curves(out_dir / "learning_curves_wallclock.png", learning.curves, x="wall_s")
        parts += ["![learning curves](learning_curves.png)", ""]
        parts += ["![learning curves against wall-clock](learning_curves_wallclock.png)", ""]
    return parts


def _evaluation_parts(out_dir: Path, evaluation: EvaluationResults) -> list[str]:
    """Tables 4–6, the paper's figures beside ours, task success and the figures (and their CSVs)."""
    groups, traces, tasks = evaluation.groups, evaluation.traces, evaluation.tasks
    write_csvs(out_dir, groups, evaluation.labels, tasks)
    parts = _section(
        "Reward decomposition (Table 4)",
        f"Mean weighted reward per control step of each term (total in [0, {MAX_STEP_REWARD:g}]).",
        reward_table(groups, tasks),
    )
    if "jvrc_forward" in tasks:
        parts += _section(
            "Joint torques, forward walking (Table 5)",
            "Absolute torque (N·m), every physics step.",
            torque_table(groups, "jvrc_forward"),
        )
        plot_torque_profiles(out_dir / "torque_forward.png", {g: t["jvrc_forward"] for g, t in traces.items()})
        parts += ["![torque profiles](torque_forward.png)", ""]
    parts += _section(
        "Energy (Table 6)",
        "P = Σ_j |τ_j q̇_j| per physics step; J/m is energy over the pelvis path length (– for standing).",
        energy_table(groups, tasks),
    )
    if set(tasks) & set(paper.REWARD_TERMS):
        parts += _section(
            "Beside the paper (Tables 4 and 6)",
            "Our deterministic evaluation next to the paper's published HuMam and MLP figures "
            "(`humam_legged/evaluation/paper.py`). The paper's reward has no energy term and it does not state its "
            "walking speed; its m/s here is implied by its figures (W ÷ J/m). J/m = W / speed, so J/m differences are "
            "as much about pace as about effort.",
            paper_table(groups, tasks),
        )
    parts += _section(
        "Task success",
        "Fall rate per started episode; targets per episode over the episodes that finished inside the window; "
        "reachable: the targets the gait clock's pace allows in each episode's length (one step per half cycle, "
        "30-step holds), so reached/reachable above 1 means stepping faster than the clock.",
        success_table(groups, tasks),
    )
    parts += ["## Foot trajectories", ""]
    for task in tasks:
        name = f"feet_{task.removeprefix('jvrc_')}.png"
        plot_foot_trajectories(out_dir / name, {g: t[task] for g, t in traces.items()}, task_label(task))
        parts += [f"![{task}]({name})", ""]
    return parts


def policy_summary(name: str, results: dict[str, dict], total_steps: int, num_envs: int) -> str:
    """A short Markdown table of one policy's evaluation (reward, success and energy per task)."""
    lines = [
        f"# {name}: evaluation summary",
        "",
        f"{total_steps} control steps per task over {num_envs} envs, seed 0, domain randomization off "
        "(`humam_legged.evaluation.evaluate.evaluate_policy`).",
        "",
        "| task | reward/step | targets/episode | reachable/episode | episode length | fall rate | power (W) "
        "| W/kg | J/m |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for task, r in results.items():
        e, s = r["energy"], r["success"]
        j_per_m = f"{e['j_per_m']:.0f}" if np.isfinite(e["j_per_m"]) else "–"
        lines.append(
            f"| {task} | {r['reward']['total']:.3f} | {s['targets_per_episode']:.1f} | "
            f"{s.get('reachable_per_episode', float('nan')):.1f} | {s.get('episode_length', float('nan')):.1f} | "
            f"{s['fall_rate']:.2f} | {e['power_w']:.1f} | {e['power_w_per_kg']:.2f} | {j_per_m} |"
        )
    return "\n".join(lines) + "\n"
