"""Learning curves of one or more runs from their ``progress.csv`` (return, episode length, reward terms).

With ``--modes``, a second row shows the first run's return, episode length and targets reached per walking mode
(the ``Mode/<mode>/...`` columns: means over each mode's last 100 episodes), so a mode that lags in a mixture shows.
With ``--table``, it prints a Markdown table instead, or as well: per run, the mean return (and PPO surrogate loss)
over the ``--window`` of env samples that ends at each mark, so that runs of different studies compare sample
for sample.

Usage:
    python scripts/plot_progress.py RUN_DIR [RUN_DIR ...] --output curves.png [--x wall|samples|iteration]
        [--target 240|none] [--length-target 390] [--modes]
    python scripts/plot_progress.py RUN_DIR [RUN_DIR ...] --table 1 2 5 10 [--window 0.5]   # marks in M samples
"""

from __future__ import annotations

import argparse
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from humam_legged.evaluation.metrics import read_progress, window_means

MODES = ("forward", "backward", "lateral", "curved", "standing")
MODE_PANELS = (("return", "return per mode"), ("episode_length", "episode length per mode"))
MODE_PANELS += (("targets_reached", "targets reached per mode"),)
X_AXES = {"wall": ("wall_s", 1 / 60, "wall-clock (min)"), "samples": ("env_samples", 1e-6, "env samples (M)")}
X_AXES["iteration"] = ("iteration", 1, "iteration")


def _optional_float(text: str) -> float | None:
    return None if text.lower() == "none" else float(text)


def _positive_float(text: str) -> float:
    value = float(text)
    if not value > 0:
        raise argparse.ArgumentTypeError(f"must be positive, got {text}")
    return value


def _brackets(surrogate: float, kl: float) -> str:
    parts = [f"{surrogate:+.3f}"] if np.isfinite(surrogate) else []
    parts += [f"KL {kl:.4f}"] if np.isfinite(kl) else []
    return f" ({'; '.join(parts)})" if parts else ""


def curve_table(runs: list[Path], curves: list[dict[str, np.ndarray]], marks_m: list[float], window_m: float) -> str:
    """Markdown: one row per run, one column per mark (M samples): the mean return over the window ending there,
    with the mean surrogate loss in brackets and, for a run that logs it, the mean KL of its updates after a
    semicolon; ``–`` where the run has not got that far."""
    header = ["run", *(f"{m:g} M" for m in marks_m)]
    lines = ["| " + " | ".join(header) + " |", "|---" * len(header) + "|"]
    marks = np.asarray(marks_m) * 1e6
    for run, curve in zip(runs, curves, strict=True):
        returns = window_means(curve, marks, window_m * 1e6)
        surrogate = window_means(curve, marks, window_m * 1e6, "Loss/surrogate")
        kl = window_means(curve, marks, window_m * 1e6, "kl")
        rows = zip(returns, surrogate, kl, strict=True)
        cells = ["–" if not np.isfinite(r) else f"{r:.0f}" + _brackets(s, k) for r, s, k in rows]
        lines.append("| " + " | ".join([str(run), *cells]) + " |")
    return "\n".join(lines)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("runs", nargs="+", type=Path)
    parser.add_argument("--output", type=Path, help="the figure (needed unless --table is given)")
    parser.add_argument(
        "--table", nargs="+", type=_positive_float, metavar="MARK", help="print the table at these M samples"
    )
    parser.add_argument("--window", type=_positive_float, default=0.5, help="table window in M samples")
    parser.add_argument("--x", choices=tuple(X_AXES), default="wall")
    parser.add_argument(
        "--target", type=_optional_float, default=240.0, help="line on the return plot ('none': no line)"
    )
    parser.add_argument(
        "--length-target", type=_optional_float, default=None, help="line on the episode-length plot (e.g. 390)"
    )
    parser.add_argument("--modes", action="store_true", help="add per-mode curves of the first run")
    args = parser.parse_args()
    if args.output is None and args.table is None:
        parser.error("give --output (the figure), --table (the table), or both")
    curves = []
    for run in args.runs:
        try:
            curves.append(read_progress(run / "progress.csv"))
        except (FileNotFoundError, ValueError) as err:
            parser.error(str(err))
    if args.table:
        print(
            f"Mean training return (PPO surrogate loss; KL) over the {args.window:g} M samples ending at each mark:\n"
        )
        print(curve_table(args.runs, curves, args.table, args.window))
    if args.output is None:
        return
    key, scale, label = X_AXES[args.x]
    fig, grid = plt.subplots(2 if args.modes else 1, 3, figsize=(15, 8.4 if args.modes else 4.2), squeeze=False)
    axes = grid[0]
    styles = ("-", "--", ":", "-.")
    for r, (run, data) in enumerate(zip(args.runs, curves, strict=True)):
        x = [v * scale for v in data[key]]
        axes[0].plot(x, data["mean_return"], label=run.name)
        axes[1].plot(x, data["mean_episode_length"], label=run.name)
        # one Reward/<term> column per registered term (envs.mdp.rewards.TERMS): a colour per term, a line style per run
        for t, term in enumerate(k.removeprefix("Reward/") for k in data if k.startswith("Reward/")):
            axes[2].plot(
                x,
                data[f"Reward/{term}"],
                color=f"C{t}",
                ls=styles[r % len(styles)],
                lw=1,
                label=term if r == 0 else None,
            )
    for ax, target in ((axes[0], args.target), (axes[1], args.length_target)):
        if target is not None:
            ax.axhline(target, color="k", ls=":", lw=1)
    axes[0].set_ylabel("mean return (last 100 episodes)")
    axes[1].set_ylabel("mean episode length (steps)")
    axes[2].set_ylabel("weighted reward per step")
    for ax in axes:
        ax.set_xlabel(label)
        ax.grid(alpha=0.3)
    if args.modes:
        data = curves[0]
        x = [v * scale for v in data[key]]
        for ax, (stat, title) in zip(grid[1], MODE_PANELS, strict=True):
            for mode in MODES:
                if f"Mode/{mode}/{stat}" in data:
                    ax.plot(x, data[f"Mode/{mode}/{stat}"], label=mode, lw=1)
            ax.set_ylabel(title)
            ax.set_xlabel(label)
            ax.grid(alpha=0.3)
            ax.legend(fontsize=7)
        if args.target is not None:
            grid[1][0].axhline(args.target, color="k", ls=":", lw=1)
    axes[0].legend(fontsize=7)
    axes[2].legend(fontsize=7)
    fig.tight_layout()
    args.output.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(args.output, dpi=110)
    print(f"wrote {args.output}")


if __name__ == "__main__":
    main()
