"""The multi-seed experiment: train every (policy, seed) pair with identical settings, evaluate, report.

A study lives in one directory::

    <out>/study.yaml                 settings (a rerun with other settings is refused)
    <out>/runs/<policy>_seed<s>/     ordinary training runs (config.yaml, progress.csv, checkpoints, train.log)
    <out>/policies/<member>.onnx     exported final policies
    <out>/report.md, *.csv, *.png    the evaluation report (paper Tables 3–6)

Rerunning the same command skips finished runs and resumes an interrupted one from its newest checkpoint.
Each run trains in its own spawned process, so ``jobs`` runs can go side by side with the cores split.
"""

from __future__ import annotations

import dataclasses
import math
import multiprocessing
import os
import shutil
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import yaml

import envs
from humam_legged import metrics, paper
from humam_legged.config import POLICIES, check_choice, presets, resolve
from humam_legged.training import TrainingError, checkpoint_iteration


@dataclass
class StudySpec:
    """What a study trains: every policy × seed on ``task`` for ``budget_samples`` env samples."""

    task: str
    policies: list[str]
    seeds: list[int]
    budget_samples: int
    preset: str = "fast"
    overrides: dict[str, Any] = field(default_factory=dict)

    def validate(self) -> None:
        check_choice("task", self.task, envs.TASKS)
        if not self.policies:
            raise ValueError(f"a study needs at least one policy; valid choices: {', '.join(POLICIES)}")
        for policy in self.policies:
            check_choice("policy", policy, POLICIES)
        if len(set(self.policies)) != len(self.policies) or len(set(self.seeds)) != len(self.seeds):
            raise ValueError(f"policies and seeds must not repeat, got {self.policies} and {self.seeds}")
        if not self.seeds:
            raise ValueError("a study needs at least one seed")
        fixed = sorted({"seed", "runner.max_iterations"} & set(self.overrides))
        if fixed:
            raise ValueError(f"--set {fixed[0]} is set by the study itself (use --seeds / --budget-samples)")
        check_choice("preset", self.preset, presets())
        per_iteration = self.samples_per_iteration()
        if self.budget_samples < per_iteration:
            raise ValueError(
                f"budget {self.budget_samples} samples is less than one iteration ({per_iteration} samples "
                f"with preset {self.preset!r})"
            )

    def config(self, policy: str, seed: int):
        return resolve(self.task, policy, self.preset, {"seed": seed, **self.overrides})

    def samples_per_iteration(self) -> int:
        cfg = self.config(self.policies[0], self.seeds[0])
        return cfg.runner.num_envs * cfg.runner.num_steps_per_env

    def iterations(self) -> int:
        """PPO iterations of every run: the budget rounded up to whole iterations."""
        return math.ceil(self.budget_samples / self.samples_per_iteration())

    def members(self) -> list[tuple[str, int]]:
        return [(p, s) for p in self.policies for s in self.seeds]


def member_name(policy: str, seed: int) -> str:
    return f"{policy}_seed{seed}"


def run_state(run_dir: Path, iterations: int) -> tuple[str, Path | None]:
    """``("done" | "partial" | "new", newest checkpoint)`` of one study run."""
    models = sorted(run_dir.glob("model_*.pt"), key=checkpoint_iteration)
    if not models:
        return "new", None
    return ("done" if checkpoint_iteration(models[-1]) >= iterations - 1 else "partial"), models[-1]


def prepare(out: Path, spec: StudySpec) -> None:
    """Create the study directory, or check that it holds the same study."""
    spec.validate()
    path = out / "study.yaml"
    settings = dataclasses.asdict(spec)
    if path.exists():
        saved = yaml.safe_load(path.read_text())
        for key in ("task", "budget_samples", "preset", "overrides"):
            if saved.get(key) != settings[key]:
                raise ValueError(
                    f"{out} holds a study with {key}={saved.get(key)!r}, not {settings[key]!r}; use another --out"
                )
    out.mkdir(parents=True, exist_ok=True)
    path.write_text(yaml.safe_dump(settings, sort_keys=False))


def _train_member(run_dir: str, spec: StudySpec, policy: str, seed: int, resume: str | None, threads: int) -> None:
    """Child process: train one run with its output in ``train.log``."""
    from humam_legged.training import train

    log = open(Path(run_dir) / "train.log", "a", buffering=1)  # noqa: SIM115 (lives as long as the process)
    os.dup2(log.fileno(), sys.stdout.fileno())
    os.dup2(log.fileno(), sys.stderr.fileno())
    overrides = {"seed": seed, **spec.overrides, "runner.max_iterations": spec.iterations()}
    if threads > 0:
        overrides.update({"runner.torch_threads": threads, "env.sim.nthread": threads})
    train(spec.task, policy, spec.preset, overrides=overrides, run_dir=run_dir, resume_from=resume)


def _progress_line(name: str, run_dir: Path, iterations: int) -> str:
    path = run_dir / "progress.csv"
    if not path.exists():
        return f"{name}: starting"
    cols = metrics.read_progress(path)
    if not len(cols["iteration"]):
        return f"{name}: starting"
    return (
        f"{name}: it {int(cols['iteration'][-1]) + 1}/{iterations} return {cols['mean_return'][-1]:.1f} "
        f"samples {cols['env_samples'][-1] / 1e6:.2f}M wall {cols['wall_s'][-1] / 60:.1f} min"
    )


def train_all(out: Path, spec: StudySpec, jobs: int = 1, poll_s: float = 30.0, log=print) -> None:
    """Train every unfinished run, ``jobs`` at a time, printing progress every ``poll_s`` seconds.

    A Ctrl-C reaches the children too: each saves a checkpoint; rerun to resume.
    """
    iterations = spec.iterations()
    pending = []
    for policy, seed in spec.members():
        run_dir = out / "runs" / member_name(policy, seed)
        state, checkpoint = run_state(run_dir, iterations)
        if state == "done":
            log(f"{member_name(policy, seed)}: finished, skipped")
            continue
        if state == "new" and run_dir.exists():
            shutil.rmtree(run_dir)  # started but never checkpointed: nothing to keep
        run_dir.mkdir(parents=True, exist_ok=True)
        pending.append((policy, seed, run_dir, str(checkpoint) if checkpoint else None))
    threads = max(1, (os.cpu_count() or 1) // jobs) if jobs > 1 else 0
    ctx = multiprocessing.get_context("spawn")
    active: list[tuple[str, Path, Any]] = []
    try:
        while pending or active:
            while pending and len(active) < jobs:
                policy, seed, run_dir, resume = pending.pop(0)
                name = member_name(policy, seed)
                log(f"{name}: {'resuming ' + Path(resume).name if resume else 'training'} to {iterations} iterations")
                proc = ctx.Process(target=_train_member, args=(str(run_dir), spec, policy, seed, resume, threads))
                proc.start()
                active.append((name, run_dir, proc))
            deadline = time.time() + poll_s
            while time.time() < deadline and all(p.is_alive() for _, _, p in active):
                time.sleep(0.5)
            for name, run_dir, proc in list(active):
                if proc.is_alive():
                    log(_progress_line(name, run_dir, iterations))
                    continue
                active.remove((name, run_dir, proc))
                if proc.exitcode != 0 or run_state(run_dir, iterations)[0] != "done":
                    raise RuntimeError(f"training {name} failed (exit code {proc.exitcode}); see {run_dir}/train.log")
                log(_progress_line(name, run_dir, iterations) + " (finished)")
    except KeyboardInterrupt:
        for _, _, proc in active:
            proc.join()
        raise KeyboardInterrupt("study interrupted: every running run saved a checkpoint; rerun to resume") from None


def evaluate_all(
    out: Path, spec: StudySpec, tasks: tuple[str, ...], total_steps: int, num_envs: int, log=print
) -> Path:
    """Export every finished run, evaluate it, and write the report with Tables 3–6; returns ``report.md``."""
    from humam_legged.evaluation import evaluate_policy, resolve_policy
    from humam_legged.report import write_report

    iterations = spec.iterations()
    groups: dict[str, list[dict]] = {}
    labels: dict[str, list[str]] = {}
    curves: dict[str, list[dict[str, np.ndarray]]] = {}
    best: dict[str, tuple[float, str]] = {}
    per_run: dict[str, tuple[dict[str, np.ndarray], dict]] = {}  # name -> (progress, its learning statistics)
    for policy, seed in spec.members():
        name = member_name(policy, seed)
        run_dir = out / "runs" / name
        if run_state(run_dir, iterations)[0] != "done":
            raise TrainingError(f"run {name} is not finished; train the study first")
        progress = metrics.read_progress(run_dir / "progress.csv")
        curves.setdefault(policy, []).append(progress)
        per_run[name] = (progress, metrics.learning_statistics([progress]))
        final = per_run[name][1]["final"]["mean"]
        if policy not in best or final > best[policy][0]:
            best[policy] = (final, name)
    traces: dict[str, dict] = {}
    for policy, seed in spec.members():
        name = member_name(policy, seed)
        onnx_path = out / "policies" / f"{name}.onnx"
        checkpoint = run_state(out / "runs" / name, iterations)[1]
        if not onnx_path.exists() or onnx_path.stat().st_mtime < checkpoint.stat().st_mtime:
            log(f"{name}: exporting {checkpoint.name}")
            staged = resolve_policy(out / "runs" / name, out / "policies", f".{name}.partial")
            staged.replace(onnx_path)  # a crash mid-export never leaves a file that looks finished
        log(f"{name}: evaluating on {', '.join(tasks)}")
        results, task_traces = evaluate_policy(onnx_path, tasks, total_steps, num_envs)
        groups.setdefault(policy, []).append(results)
        labels.setdefault(policy, []).append(name)
        if best[policy][1] == name:
            traces[policy] = task_traces
    learning = {policy: metrics.learning_statistics(runs) for policy, runs in curves.items()}
    preamble = study_preamble(spec, total_steps, num_envs, best, per_run) + "\n\n" + paper_table(learning, groups)
    title = f"Study: {' vs '.join(spec.policies)} on {spec.task}, {len(spec.seeds)} seeds"
    return write_report(out, groups, labels, traces, list(tasks), title, preamble, learning, curves)


def study_preamble(
    spec: StudySpec,
    total_steps: int,
    num_envs: int,
    best: dict[str, tuple[float, str]],
    per_run: dict[str, tuple[dict[str, np.ndarray], dict]],
) -> str:
    """Command, settings and one row per run (iterations, samples, wall time, final and peak return)."""
    rows = ["| run | iterations | env samples | wall (min) | final return | peak return |", "|---|---|---|---|---|---|"]
    for name, (p, stats) in per_run.items():
        rows.append(
            f"| {name} | {len(p['iteration'])} | {p['env_samples'][-1] / 1e6:.2f} M | {p['wall_s'][-1] / 60:.1f} | "
            f"{stats['final']['mean']:.1f} | {stats['peak']['mean']:.1f} |"
        )
    command = (
        f"python scripts/study.py --task {spec.task} --policies {' '.join(spec.policies)} --seeds "
        f"{' '.join(map(str, spec.seeds))} --budget-samples {spec.budget_samples} --preset {spec.preset}"
        + "".join(f" --set {k}={v}" for k, v in spec.overrides.items())
    )
    return "\n".join(
        [
            f"Command: `{command}`",
            "",
            f"Every run: task `{spec.task}`, preset `{spec.preset}`, {spec.iterations()} PPO iterations "
            f"({spec.budget_samples / 1e6:.2f} M env samples budget). Evaluation: {total_steps} control steps per "
            f"task and policy over {num_envs} envs, seed 0, domain randomization off, the final checkpoint of "
            f"every seed; figures show the seed with the best final return "
            f"({', '.join(n for _, n in best.values())}).",
            "",
            *rows,
        ]
    )


def paper_table(learning: dict[str, dict], groups: dict[str, list[dict]]) -> str:
    """Our headline numbers next to the paper's (HuMam vs baseline)."""

    def ours(policy: str, key: str, scale: float = 1.0) -> str:
        if policy not in learning:
            return "–"
        s = learning[policy][key]
        if not np.isfinite(s["mean"]):
            return "not reached" if key.startswith("samples_to") else "–"
        return f"{s['mean'] * scale:.2f}"

    def number(value: float, fmt: str) -> str:
        return fmt.format(value) if np.isfinite(value) else "–"

    def forward(policy: str, key: str) -> float:
        if policy not in groups or "jvrc_forward" not in groups[policy][0]:
            return float("nan")
        return float(np.mean([m["jvrc_forward"]["energy"][key] for m in groups[policy]]))

    def torque(policy: str) -> float:
        if policy not in groups or "jvrc_forward" not in groups[policy][0]:
            return float("nan")
        return float(np.mean([m["jvrc_forward"]["torque"]["total"]["mean"] for m in groups[policy]]))

    def pub(key: str, scale: float = 1.0) -> str:
        return " | ".join(f"{v * scale:.2f}" if scale == 1.0 else f"{v * scale:.1f}" for v in paper.LEARNING[key])

    change = metrics.percent_change(torque("mamba"), torque("mlp"))
    lines = [
        "## Against the paper",
        "",
        "| metric | paper HuMam | paper baseline | ours mamba | ours mlp |",
        "|---|---|---|---|---|",
        f"| peak return | {pub('peak')} | {ours('mamba', 'peak')} | {ours('mlp', 'peak')} |",
        f"| final return (last 10%) | {pub('final')} | {ours('mamba', 'final')} | {ours('mlp', 'final')} |",
        f"| samples to 240 (M) | {pub('samples_to_240', 1e-6)} | {ours('mamba', 'samples_to_240', 1e-6)} | "
        f"{ours('mlp', 'samples_to_240', 1e-6)} |",
        f"| forward mean torque change | −9.6% | | {number(change, '{:+.1f}%')} (mamba vs mlp) | |",
        f"| forward J/m | {' | '.join(f'{v:.0f}' for v in paper.ENERGY['jvrc_forward']['j_per_m'])} | "
        f"{number(forward('mamba', 'j_per_m'), '{:.0f}')} | {number(forward('mlp', 'j_per_m'), '{:.0f}')} |",
        f"| forward power (W) | {' | '.join(f'{v:.1f}' for v in paper.ENERGY['jvrc_forward']['power_w'])} | "
        f"{number(forward('mamba', 'power_w'), '{:.1f}')} | {number(forward('mlp', 'power_w'), '{:.1f}')} |",
    ]
    return "\n".join(lines)
