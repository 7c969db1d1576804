"""``ProgressWriter``: the rsl-rl log writer of a humam-legged run.

rsl-rl's ``Logger`` averages what the env and PPO report and hands every scalar of an iteration to its writer
(``cfg["logger"] = {"class_name": "humam_legged.rl.progress:ProgressWriter", ...}``). This writer passes them on to
tensorboard and turns each iteration into one row of ``progress.csv`` and one console line. The CSV continues
across resumes: samples and wall-clock add up from the last row, and rows of iterations a resume will redo are
dropped.
"""

from __future__ import annotations

import csv
import datetime
import os
import statistics
from collections import deque
from pathlib import Path

from rsl_rl.utils.log_writer import LogWriter

from envs.batched.episode_stats import mode_keys
from envs.choices import check_choice
from envs.config import WALKING_MODES
from envs.mdp.rewards import TERMS
from humam_legged.rl.config import LOG_BACKENDS
from humam_legged.rl.progress_csv import read_progress_rows

MODE_KEYS = mode_keys(WALKING_MODES)
# progress.csv columns in order, each with the scalar tag (rsl-rl's or the env's) it is read from; None: the
# writer's own bookkeeping
COLUMNS: tuple[tuple[str, str | None], ...] = (
    ("iteration", None),
    ("env_samples", None),
    ("wall_s", None),
    ("resumed", None),
    ("mean_return", "Episodes/return"),
    ("mean_episode_length", "Episodes/length"),
    *((f"Reward/{t}", f"Reward/{t}") for t in TERMS),
    ("targets_reached", "Episode/targets_reached"),
    ("fps", None),
    ("collect_s", "Performance/collection_time"),
    ("learn_s", "Performance/learning_time"),
    ("learning_rate", "Optimizer/learning_rate"),
    ("action_std", "Model/mean_policy_std"),
    ("Loss/value", "Loss/value"),
    ("Loss/surrogate", "Loss/surrogate"),
    ("Loss/entropy", None),  # rsl-rl 6 logs the entropy loss (minus the entropy); the column keeps the entropy
    ("kl", "Policy/kl"),  # KL(rollout policy || updated policy), mean over the rollout's samples
    ("clip_fraction", "Policy/clip_fraction"),  # share of those samples whose ratio left [1 - clip, 1 + clip]
    ("nan_resets", "Episode/nan_resets"),
    ("push_impulse_max", "Curriculum/push_impulse_max"),  # N·s, with a push curriculum
    *((k, k) for k in MODE_KEYS),
)
PROGRESS_FIELDS = [column for column, _ in COLUMNS]
ETA_WINDOW = 100  # iterations behind the ETA: their median, so that a slow spell (a save, a busy core) moves it little
WARMUP_ITERATIONS = 2  # the first iterations of a session compile and allocate: kept out of the ETA
WALKING_TARGETS = 4.0
"""Targets per episode from which the console calls the robot walking: about half of the 9 that a 400-step
forward episode's gait clock allows (``evaluation.metrics.success.StepPace``)."""


def stage(mean_episode_length: float, targets_per_episode: float, episode_length: int) -> str:
    """What the robot does, in words, from the episodes' mean length and targets reached: for a reader who does not
    know the curve (at a return of 100 a policy may still be stepping in place)."""
    if not (mean_episode_length == mean_episode_length and targets_per_episode == targets_per_episode):
        return "no episode finished yet"
    if episode_length and mean_episode_length < 0.5 * episode_length:
        return f"falls early (episodes last {mean_episode_length / episode_length:.0%} of their length)"
    if targets_per_episode < 1.0:
        return "keeps its balance, not yet stepping to its targets"
    if targets_per_episode < WALKING_TARGETS:
        return "starts stepping to its targets"
    return "walks to its targets"


def write_progress_rows(path: Path, rows: list[dict]) -> None:
    """Write ``rows`` with the current columns (missing ones empty, unknown and ragged ones dropped), whole and then
    renamed into place, so that an interruption never leaves a run without its history."""
    partial = path.with_name(path.name + ".partial")
    with partial.open("w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=PROGRESS_FIELDS, extrasaction="ignore")
        writer.writeheader()
        writer.writerows({k: v for k, v in r.items() if k is not None} for r in rows)
    os.replace(partial, path)


def _header(path: Path) -> list[str]:
    with path.open() as f:
        return next(csv.reader(f), [])


class ProgressWriter(LogWriter):
    """Tensorboard events, ``progress.csv`` and one console line per iteration.

    Args:
        log_dir: Run directory.
        samples_per_iteration: Env samples one iteration collects over all ranks.
        start_iteration: First iteration this session trains; rows at or after it are dropped (a resume from an
            older checkpoint redoes them) and the totals continue from the last row kept.
        total_iterations: Iterations of the whole run, for the ETA.
        backend: ``"tensorboard"`` (events next to the CSV) or ``"csv"`` (``progress.csv`` only).
        episode_length: The env's episode length in control steps (for the console's stage; 0: unknown).
    """

    def __init__(
        self,
        log_dir: str,
        samples_per_iteration: int,
        start_iteration: int = 0,
        total_iterations: int = 0,
        backend: str = "tensorboard",
        episode_length: int = 0,
    ) -> None:
        check_choice("runner.logger", backend, LOG_BACKENDS)
        self.episode_length = episode_length
        self.path = Path(log_dir) / "progress.csv"
        self.samples_per_iteration = samples_per_iteration
        self.total_iterations = total_iterations
        self.start_iteration = start_iteration
        rows = read_progress_rows(self.path)
        kept = [r for r in rows if int(r["iteration"]) < start_iteration]
        if self.path.exists() and (len(kept) != len(rows) or _header(self.path) != PROGRESS_FIELDS):
            write_progress_rows(self.path, kept)  # a resume from an older checkpoint, or a file of an older version
        self.samples = int(kept[-1]["env_samples"]) if kept else 0
        self.wall = float(kept[-1]["wall_s"]) if kept else 0.0
        self.resumed = start_iteration > 0
        self.events = None
        if backend == "tensorboard":
            from torch.utils.tensorboard import SummaryWriter

            self.events = SummaryWriter(log_dir=log_dir, flush_secs=10)
        self._iteration: int | None = None
        self._scalars: dict[str, float] = {}
        self._iteration_s: deque[float] = deque(maxlen=ETA_WINDOW)

    def add_scalar(self, tag: str, scalar_value: float, global_step: int) -> None:
        if self._iteration is not None and global_step != self._iteration:
            self.flush()
        self._iteration = global_step
        self._scalars[tag] = float(scalar_value)
        if self.events is not None:
            self.events.add_scalar(tag, scalar_value, global_step)

    def add_image(self, tag: str, img_tensor, global_step: int, dataformats: str = "HWC") -> None:
        if self.events is not None:
            self.events.add_image(tag, img_tensor, global_step, dataformats=dataformats)

    def save_model(self, model_path: str, it: int) -> None:
        self.flush()  # a checkpoint's iteration always has its row

    def stop(self) -> None:
        self.flush()
        if self.events is not None:
            self.events.close()

    def flush(self) -> None:
        """Write the pending iteration's row and console line."""
        if self._iteration is None:
            return
        it, s = self._iteration, self._scalars
        self._iteration, self._scalars = None, {}
        iteration_s = s.get("Performance/collection_time", 0.0) + s.get("Performance/learning_time", 0.0)
        self.samples += self.samples_per_iteration
        self.wall += iteration_s
        if it - self.start_iteration >= WARMUP_ITERATIONS:
            self._iteration_s.append(iteration_s)
        row = {col: s.get(tag, float("nan")) for col, tag in COLUMNS if tag is not None}
        row.update(
            iteration=it,
            env_samples=self.samples,
            wall_s=round(self.wall, 3),
            resumed=int(self.resumed),
            fps=round(self.samples_per_iteration / max(iteration_s, 1e-9), 1),
            collect_s=round(row["collect_s"], 4),
            learn_s=round(row["learn_s"], 4),
            nan_resets=s.get("Episode/nan_resets", 0.0),
            **{"Loss/entropy": -s.get("Loss/entropy", float("nan"))},
        )
        new = not self.path.exists()
        with self.path.open("a", newline="") as f:
            writer = csv.DictWriter(f, fieldnames=PROGRESS_FIELDS)
            if new:
                writer.writeheader()
            writer.writerow(row)
        print(self._console_line(it, row, s), flush=True)
        self.resumed = False

    def _console_line(self, it: int, row: dict, s: dict[str, float]) -> str:
        if self._iteration_s:
            remaining = max(self.total_iterations - it - 1, 0)
            eta = str(datetime.timedelta(seconds=int(statistics.median(self._iteration_s) * remaining)))
        else:
            eta = "after warm-up"
        modes = [m for m in WALKING_MODES if f"Mode/{m}/return" in s]
        per_mode = " ".join(f"{m} {s[f'Mode/{m}/return']:.0f}" for m in modes)
        return (
            f"it {it:5d}/{self.total_iterations - 1} | return {row['mean_return']:7.2f} | "
            f"ep len {row['mean_episode_length']:6.1f} | targets {row['targets_reached']:5.2f} | "
            f"fps {row['fps']:6.0f} | collect {row['collect_s']:5.2f}s learn {row['learn_s']:5.2f}s | "
            f"samples {self.samples / 1e6:6.2f}M | ETA {eta}"
            + f" | {stage(row['mean_episode_length'], row['targets_reached'], self.episode_length)}"
            + (f" | per mode: {per_mode}" if len(modes) > 1 else "")
            + (" | resumed: episode statistics from the checkpoint" if row["resumed"] else "")
        )
