"""The multi-seed experiment: train every (policy, seed) pair with identical settings, evaluate, report.

A study lives in one directory::

    <out>/study.yaml                 settings (a rerun with other settings is refused)
    <out>/runs/<policy>_seed<s>/     ordinary training runs (config.yaml, progress.csv, checkpoints, train.log)
    <out>/policies/<member>.onnx     exported final policies
    <out>/report.md, *.csv, *.png    the evaluation report (paper Tables 3–6)

Rerunning the same command skips finished runs and resumes an interrupted one from its newest checkpoint.
Each run trains in its own spawned process, so ``jobs`` runs can go side by side with the cores split.

A study is meant to be carried across stops in git: each run keeps only its newest checkpoint and writes no
tensorboard events (``RUN_SETTINGS``), and ``<out>/.gitignore`` leaves out the logs, so committing ``<out>``
commits exactly the resumable state. ``train_all(..., stop_after_s=...)`` stops every running run at a time
limit, each with a checkpoint of its last iteration.
"""

from __future__ import annotations

import dataclasses
import math
import multiprocessing
import os
import shutil
import signal
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import yaml

import envs
from humam_legged.evaluation import metrics, paper
from humam_legged.policy.metadata import checkpoint_digest, exported_checkpoint
from humam_legged.rl.checkpoints import checkpoint_iteration
from humam_legged.rl.config import POLICIES, check_choice, presets, resolve
from humam_legged.rl.errors import TrainingError

RUN_SETTINGS: dict[str, Any] = {
    "runner.keep_checkpoints": 1,
    "runner.save_every_minutes": 5.0,
    "runner.logger": "csv",
    "runner.checkpoint_memory_state": False,
}
"""Set by the study for every run: the newest checkpoint only, no event files and no memory actor's per-env state
(5 MB for 256 envs' Mamba memory; such a run restarts its envs at each stop), so ``<out>`` can be committed, and a
checkpoint at least every 5 minutes, so a machine shut down mid-stop costs at most that much training."""
STUDY_GITIGNORE = "# written by the study: logs stay local, the resumable state is committed\n" + "\n".join(
    ("train.log", "*.partial", "git/", "events.out.tfevents.*", "policies/.*")
)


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
        fixed = sorted({"seed", "runner.max_iterations", *RUN_SETTINGS} & set(self.overrides))
        if fixed:
            raise ValueError(f"--set {fixed[0]} is set by the study itself (use --seeds / --budget-samples)")
        check_choice("preset", self.preset, presets())
        per_iteration = self.samples_per_iteration()
        if self.budget_samples < per_iteration:
            raise ValueError(
                f"budget {self.budget_samples} samples is less than one iteration ({per_iteration} samples "
                f"with preset {self.preset!r})"
            )

    def run_overrides(self, seed: int) -> dict[str, Any]:
        """The config overrides of one run, as the study trains it."""
        return {"seed": seed, **self.overrides, **RUN_SETTINGS, "runner.max_iterations": self.iterations()}

    def samples_per_iteration(self) -> int:
        cfg = resolve(self.task, self.policies[0], self.preset, {"seed": self.seeds[0], **self.overrides})
        return cfg.runner.num_envs * cfg.runner.num_steps_per_env

    def iterations(self) -> int:
        """PPO iterations of every run: the budget rounded up to whole iterations."""
        return math.ceil(self.budget_samples / self.samples_per_iteration())

    def members(self) -> list[tuple[str, int]]:
        """Every (policy, seed), seed by seed, so a study stopped part-way has trained the policies alike."""
        return [(p, s) for s in self.seeds for p in self.policies]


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
    (out / ".gitignore").write_text(STUDY_GITIGNORE + "\n")


def _train_member(run_dir: str, spec: StudySpec, policy: str, seed: int, resume: str | None, threads: int) -> None:
    """Child process: train one run with its output in ``train.log``."""
    from humam_legged.rl.training import train

    log = open(Path(run_dir) / "train.log", "a", buffering=1)  # noqa: SIM115 (lives as long as the process)
    os.dup2(log.fileno(), sys.stdout.fileno())
    os.dup2(log.fileno(), sys.stderr.fileno())
    overrides = spec.run_overrides(seed)
    if threads > 0:
        overrides.update({"runner.torch_threads": threads, "env.sim.nthread": threads})
    train(spec.task, policy, spec.preset, overrides=overrides, run_dir=run_dir, resume_from=resume)


def _progress_rows(run_dir: Path) -> dict[str, np.ndarray] | None:
    path = run_dir / "progress.csv"
    if not path.exists():
        return None
    cols = metrics.read_progress(path)
    return cols if len(cols["iteration"]) else None


def _progress_line(name: str, run_dir: Path, iterations: int, budget_samples: int) -> str:
    """``name: it 812/3256, 4.99 M of 20.00 M samples, return 231.4, 3,850 samples/s, ETA 1:06:20``."""
    cols = _progress_rows(run_dir)
    if cols is None:
        return f"{name}: starting"
    samples, wall = cols["env_samples"], cols["wall_s"]
    recent = slice(max(0, len(samples) - 21), len(samples))  # the rate of the last 20 iterations
    elapsed = wall[recent][-1] - wall[recent][0]
    rate = (samples[recent][-1] - samples[recent][0]) / elapsed if elapsed > 0 else float("nan")
    left = max(0.0, budget_samples - samples[-1])
    eta = time.strftime("%H:%M:%S", time.gmtime(left / rate)) if np.isfinite(rate) and rate > 0 else "–"
    return (
        f"{name}: it {int(cols['iteration'][-1]) + 1}/{iterations}, {samples[-1] / 1e6:.2f} M of "
        f"{budget_samples / 1e6:.2f} M samples, return {cols['mean_return'][-1]:.1f}, "
        f"{rate:,.0f} samples/s, ETA {eta}"
    )


def _logged_since(run_dir: Path, since: float) -> bool:
    """Whether the run has written ``progress.csv`` since the wall-clock time ``since`` (it is in its loop)."""
    path = run_dir / "progress.csv"
    return path.exists() and path.stat().st_mtime > since


Active = list[tuple[str, Path, Any, float]]
"""The running runs: name, run directory, its process, its start (wall-clock time)."""


def train_all(
    out: Path,
    spec: StudySpec,
    jobs: int = 1,
    threads: int | None = None,
    poll_s: float = 30.0,
    log=print,
    stop_after_s: float | None = None,
) -> bool:
    """Train every unfinished run, ``jobs`` at a time, printing one progress line per run every ``poll_s`` s.

    Each run uses ``threads`` torch and MuJoCo threads; by default the cores split between the jobs (with one job,
    the config's own setting).

    With ``stop_after_s``, once that much time has passed, no further run starts and every running run is
    stopped as a Ctrl-C stops it (it finishes its iteration and saves a checkpoint; a run still setting up is
    stopped at its first iteration). A Ctrl-C, or a SIGINT sent to this process alone, stops the runs the same
    way. Either way, rerunning resumes.

    Returns:
        True when every run has reached the budget, False when the time limit stopped the study first.
    """
    started = time.monotonic()
    iterations = spec.iterations()
    pending = _pending_runs(out, spec, iterations, log)
    if threads is None:
        threads = max(1, (os.cpu_count() or 1) // jobs) if jobs > 1 else 0
    ctx = multiprocessing.get_context("spawn")
    active: Active = []
    stopping = False
    stop_sent: set[str] = set()

    def time_is_up() -> bool:
        return stop_after_s is not None and time.monotonic() - started >= stop_after_s

    # A process started in the background by a non-interactive shell (``nohup study.py ... &`` inside a script)
    # inherits SIGINT ignored: without a handler of its own, ``kill -INT`` would not stop it
    previous_handler = signal.signal(signal.SIGINT, signal.default_int_handler)
    try:
        while pending or active:
            if time_is_up() and not stopping:
                stopping = True
                log(f"time limit ({stop_after_s / 60:.1f} min): stopping the running runs at their next checkpoint")
            while pending and len(active) < jobs and not stopping:
                policy, seed, run_dir, resume = pending.pop(0)
                name = member_name(policy, seed)
                log(f"{name}: {'resuming ' + Path(resume).name if resume else 'training'} to {iterations} iterations")
                proc = ctx.Process(target=_train_member, args=(str(run_dir), spec, policy, seed, resume, threads))
                active.append((name, run_dir, proc, time.time()))
                proc.start()
            if stopping:
                pending.clear()
                _send_stops(active, stop_sent)
            deadline = time.monotonic() + (1.0 if stopping else poll_s)
            while time.monotonic() < deadline and all(p.is_alive() for _, _, p, _ in active):
                if not stopping and time_is_up():
                    break
                time.sleep(0.5)
            _collect_ended(active, spec, iterations, stopping, stop_sent, log)
    except KeyboardInterrupt:
        # A terminal's Ctrl-C has reached the runs already (the runner ignores a second one within a second); a
        # SIGINT sent to this process alone (``kill -INT``, a scheduler) has not: pass it on, or they train on
        for _, _, proc, _ in active:
            if proc.is_alive():
                os.kill(proc.pid, signal.SIGINT)
        for _, _, proc, _ in active:
            proc.join()
        raise KeyboardInterrupt("study interrupted: every running run saved a checkpoint; rerun to resume") from None
    finally:
        signal.signal(signal.SIGINT, previous_handler)
    return all(run_state(out / "runs" / member_name(p, s), iterations)[0] == "done" for p, s in spec.members())


def _pending_runs(out: Path, spec: StudySpec, iterations: int, log) -> list[tuple[str, int, Path, str | None]]:
    """(policy, seed, run directory, checkpoint to resume from) of every unfinished run, its directory ready."""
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
    return pending


def _send_stops(active: Active, stop_sent: set[str]) -> None:
    """Ask every running run that is in its loop to stop (once each); ``stop_sent`` collects their names."""
    for name, run_dir, proc, since in active:
        # SIGINT is the runner's stop request once it is in its loop (it logs each iteration); one that
        # comes before costs nothing either: the run has done nothing since its last checkpoint
        if proc.is_alive() and name not in stop_sent and _logged_since(run_dir, since):
            os.kill(proc.pid, signal.SIGINT)
            stop_sent.add(name)


def _collect_ended(active: Active, spec: StudySpec, iterations: int, stopping: bool, stop_sent: set[str], log) -> None:
    """Log a progress line per running run (unless stopping), remove the ended ones from ``active`` and say how
    each ended.

    Raises:
        RuntimeError: A run failed (it neither finished nor was stopped).
    """
    for entry in list(active):
        name, run_dir, proc, _ = entry
        if proc.is_alive():
            if not stopping:
                log(_progress_line(name, run_dir, iterations, spec.budget_samples))
            continue
        active.remove(entry)
        state = run_state(run_dir, iterations)[0]
        line = _progress_line(name, run_dir, iterations, spec.budget_samples)
        if state == "done":  # a stop that came after the last iteration changes nothing
            log(line + " (finished)")
        elif name in stop_sent:
            log(line + " (stopped at the time limit; rerun to resume)")
        else:
            raise RuntimeError(f"training {name} failed (exit code {proc.exitcode}); see {run_dir}/train.log")


def report_study(
    out: Path, spec: StudySpec, tasks: tuple[str, ...], total_steps: int, num_envs: int, log=print
) -> Path:
    """Write ``<out>/report.md`` from what the study holds now; returns its path.

    Table 3, the collapses, the claims and the curves cover every run that has logged an iteration (a run short of
    the budget is marked as such, and its threshold figures are censored at its current samples). Tables 4–6
    evaluate the final checkpoint of every finished run (exported to ``policies/<run>.onnx`` once), deterministic,
    randomization off.
    """
    from humam_legged.evaluation.evaluate import evaluate_policy, resolve_policy
    from humam_legged.evaluation.report import EvaluationResults, LearningResults, write_report

    iterations = spec.iterations()
    curves: dict[str, list[dict[str, np.ndarray]]] = {}
    per_run: dict[str, tuple[dict[str, np.ndarray], dict, str]] = {}  # name -> (progress, statistics, state)
    finished: list[tuple[str, str]] = []
    for policy, seed in spec.members():
        name = member_name(policy, seed)
        run_dir = out / "runs" / name
        progress = _progress_rows(run_dir)
        if progress is None:
            continue
        state = run_state(run_dir, iterations)[0]
        curves.setdefault(policy, []).append(progress)
        per_run[name] = (progress, metrics.learning_statistics([progress]), state)
        if state == "done":
            finished.append((policy, name))
    if not per_run:
        raise TrainingError(f"no run of {out} has logged an iteration yet; train the study first")
    best: dict[str, tuple[float, str]] = {}
    for policy, name in finished:
        final = per_run[name][1]["final"]["mean"]
        if policy not in best or final > best[policy][0]:
            best[policy] = (final, name)
    groups: dict[str, list[dict]] = {}
    labels: dict[str, list[str]] = {}
    traces: dict[str, dict] = {}
    for policy, name in finished:
        onnx_path = out / "policies" / f"{name}.onnx"
        checkpoint = run_state(out / "runs" / name, iterations)[1]
        if exported_checkpoint(onnx_path) != checkpoint_digest(checkpoint):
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
    finished_curves: dict[str, list[dict[str, np.ndarray]]] = {}
    for policy, name in finished:
        finished_curves.setdefault(policy, []).append(per_run[name][0])
    finished_learning = {policy: metrics.learning_statistics(runs) for policy, runs in finished_curves.items()}
    done = sum(state == "done" for _, _, state in per_run.values())
    seeds = f"{len(spec.seeds)} seed{'s' if len(spec.seeds) > 1 else ''}"
    title = f"Study: {' vs '.join(spec.policies)} on {spec.task}, {seeds}"
    if done < len(spec.members()):
        title += f" (in progress: {done} of {len(spec.members())} runs finished)"
    preamble = study_preamble(out, spec, total_steps, num_envs, best, per_run)
    claims = course_section(per_run) + "\n\n" + claims_section(finished_learning, groups)
    evaluation = EvaluationResults(groups, labels, traces, list(tasks))
    learned = LearningResults(learning, curves, with_paper=True)
    return write_report(out, title, evaluation, learned, preamble=preamble, after_learning=claims)


def study_preamble(
    out: Path,
    spec: StudySpec,
    total_steps: int,
    num_envs: int,
    best: dict[str, tuple[float, str]],
    per_run: dict[str, tuple[dict[str, np.ndarray], dict, str]],
) -> str:
    """Command, settings, and one row per run: status, samples, what it cost, final and peak return."""
    rows = [
        "| run | status | iterations | env samples | training wall-clock (min) | samples/s | final return "
        "| peak return |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for name in (member_name(p, s) for p, s in spec.members()):
        if name not in per_run:
            rows.append(f"| {name} | not started | 0 | 0 | – | – | – | – |")
            continue
        p, stats, state = per_run[name]
        samples, wall = p["env_samples"][-1], p["wall_s"][-1]
        status = "finished" if state == "done" else f"in progress ({samples / spec.budget_samples:.0%} of budget)"
        rows.append(
            f"| {name} | {status} | {len(p['iteration'])} | {samples / 1e6:.2f} M | {wall / 60:.1f} | "
            f"{samples / wall:,.0f} | {stats['final']['mean']:.1f} | {stats['peak']['mean']:.1f} |"
        )
    command = (
        f"python scripts/study.py --out {out} --task {spec.task} --policies {' '.join(spec.policies)} --seeds "
        f"{' '.join(map(str, spec.seeds))} --budget-samples {spec.budget_samples} --preset {spec.preset}"
        + "".join(f" --set {k}={v}" for k, v in spec.overrides.items())
    )
    evaluated = (
        f"the seed with the best final return ({', '.join(n for _, n in best.values())})"
        if best
        else "no run has finished yet, so Tables 4–6 are not in this report"
    )
    return "\n".join(
        [
            f"Command: `{command}` (the same command resumes it; `--report-only` rewrites this report).",
            "",
            f"Every run: task `{spec.task}`, preset `{spec.preset}`, {spec.iterations()} PPO iterations "
            f"({spec.budget_samples / 1e6:.2f} M env samples budget). Evaluation: {total_steps} control steps per "
            f"task and policy over {num_envs} envs, seed 0, domain randomization off, the final checkpoint of "
            f"every finished run; figures show {evaluated}. Wall-clock is training time (iterations only, "
            "not set-up), summed over the stops and resumes.",
            "",
            *rows,
            *(
                [
                    "",
                    "Table 3 and the learning curves include the runs in progress: their late variance, peak and "
                    "final return cover only the iterations trained so far, and a threshold they have not reached "
                    "is entered at their current samples (≥). The claims are tested on finished runs only.",
                ]
                if any(state != "done" for _, _, state in per_run.values())
                else []
            ),
        ]
    )


CLAIMS = (  # metric, what the paper claims of HuMam against the MLP, lower is better
    ("samples_to_240", "reaches a return of 240 with fewer samples", True),
    ("samples_to_260", "reaches 260 with fewer samples", True),
    ("late_variance", "varies less late in training", True),
    ("peak", "peaks higher", False),
    ("final", "ends higher (last 10 % of training)", False),
)


def _verdict(low: float, high: float, lower_better: bool, censored: tuple[int, int] = (0, 0)) -> str:
    """``holds`` / ``contradicted`` when the interval of HuMam − baseline excludes 0 in the claim's / the other
    direction.

    ``censored``: (HuMam, baseline) seeds that never reached a threshold (entered at their budget, a lower bound).
    Those of the side the verdict favours make it unsafe: HuMam's for *holds*, the baseline's for *contradicted*.
    """
    humam, baseline = paper.POLICIES.values()
    if not (np.isfinite(low) and np.isfinite(high)):
        return "not testable (fewer than 2 finished seeds per policy)"
    if (high < 0) if lower_better else (low > 0):
        return "holds" if not censored[0] else f"not resolved ({humam} seeds censored at the budget)"
    if (low > 0) if lower_better else (high < 0):
        return "contradicted" if not censored[1] else f"not resolved ({baseline} seeds censored at the budget)"
    return "not resolved (the interval contains 0)"


def _p_floor(humam_seeds: int, baseline_seeds: int) -> str:
    """What the permutation test can say with these seed counts: its smallest two-sided p.

    With equal counts a split and its mirror image give the same |difference|, so the smallest p is 2 / C(n, k),
    the value of two groups that do not overlap; with unequal counts it is 1 / C(n, k).
    """
    if min(humam_seeds, baseline_seeds) < 2:
        return "it needs 2 finished seeds per policy."
    equal = humam_seeds == baseline_seeds
    floor = (2 if equal else 1) / math.comb(humam_seeds + baseline_seeds, humam_seeds)
    where = ", reached only when the two policies' seeds do not overlap at all" if equal else ""
    verdict = ", so no claim can pass a 5 % test here" if floor > 0.05 else ""
    return f"with {humam_seeds} and {baseline_seeds} seeds its smallest value is {floor:.2f}{where}{verdict}."


@dataclass(frozen=True)
class ClaimTest:
    """One of the paper's claims against our runs: differences are HuMam − baseline (``paper.POLICIES``).

    Attributes:
        claim: What the paper claims of HuMam. paper: The paper's difference, ``paper_format`` its text.
        ours: Our difference of the means over seeds (NaN: none). unit: Its unit suffix (" M": million samples).
        interval: 95 % percentile-bootstrap interval of ``ours`` (NaN: none). p_value: Exact permutation p (NaN:
            none, e.g. a seed entered at its budget). verdict: What the interval says. relative: ``ours`` as a
            percent change of the baseline's mean (None: not given). note: Said after ``ours``.
    """

    claim: str
    paper: float
    paper_format: str
    ours: float
    unit: str = ""
    interval: tuple[float, float] = (float("nan"), float("nan"))
    p_value: float = float("nan")
    verdict: str = ""
    relative: float | None = None
    note: str = ""


def _learning_claims(learning: dict[str, dict]) -> list[ClaimTest]:
    humam, baseline = (learning[g] for g in paper.POLICIES)
    tests = []
    for key, claim, lower_better in CLAIMS:
        a, b = (np.asarray(stats[key]["values"], dtype=np.float64) for stats in (humam, baseline))
        scale = 1e-6 if key.startswith("samples_to") else 1.0
        low, high = metrics.bootstrap_difference_ci(a * scale, b * scale)
        censored = (humam[key].get("censored", 0), baseline[key].get("censored", 0))
        verdict = _verdict(low, high, lower_better, censored)
        if sum(censored) and not verdict.startswith("not testable"):
            verdict += f"; {sum(censored)} seed(s) never reached it, entered at the budget"
        if key == "late_variance":  # a collapsed return stays low and flat: its small variance is no stability
            for name, stats in zip(paper.POLICIES.values(), (humam, baseline), strict=True):
                if stats["collapsed"]["value"]:
                    verdict += (
                        f"; {stats['collapsed']['value']:.0f} of {stats['collapsed']['seeds']} {name} seeds "
                        "collapsed (see Collapses): this is the variance of their collapsed return"
                    )
        with np.errstate(all="ignore"):
            ours = (
                np.nanmean(a * scale) - np.nanmean(b * scale)
                if np.isfinite(a).any() and np.isfinite(b).any()
                else np.nan
            )
        unit = " M" if scale != 1.0 else ""
        theirs = (paper.LEARNING[key][0] - paper.LEARNING[key][1]) * scale
        p_value = metrics.permutation_p_value(a, b) if not sum(censored) else float("nan")
        tests.append(ClaimTest(claim, theirs, "{:+.2f}" + unit, ours, unit, (low, high), p_value, verdict))
    gap = humam["curve_deviation"]["value"] - baseline["curve_deviation"]["value"]
    theirs = paper.LEARNING["curve_deviation"][0] - paper.LEARNING["curve_deviation"][1]
    claim = "deviates less across seeds (learning-curve deviation)"
    if np.isfinite(gap):
        verdict = f"{'lower' if gap < 0 else 'higher'} for {next(iter(paper.POLICIES.values()))}"
        note = " (one value per policy: no interval)"
        tests.append(ClaimTest(claim, theirs, "{:+.2f}", gap, verdict=verdict, note=note))
    else:
        tests.append(ClaimTest(claim, theirs, "{:+.2f}", gap, verdict="not testable (fewer than 2 seeds per policy)"))
    return tests


WALKING_MAX_FALL_RATE = 0.1
"""The torque and energy claims compare policies that walk: a seed that falls in more than this share of its
forward episodes spends its effort falling and getting up, not walking, so the claim gets no verdict."""


def _forward_claims(groups: dict[str, list[dict]]) -> list[ClaimTest]:
    j_per_m = paper.ENERGY["jvrc_forward"]["j_per_m"]
    forward = (  # claim, the paper's difference and its format, the per-run value
        (
            "uses less torque walking forward (mean abs torque, N·m)",
            paper.TORQUE_FORWARD_MEAN_CHANGE,
            "{:+.1f} %",
            lambda m: m["torque"]["total"]["mean"],
        ),
        (
            "uses less energy walking forward (J/m)",
            j_per_m[0] - j_per_m[1],
            "{:+.0f}",
            lambda m: m["energy"]["j_per_m"],
        ),
    )
    falls = {g: max(m["jvrc_forward"]["success"]["fall_rate"] for m in groups[g]) for g in paper.POLICIES}
    fallers = [
        f"{g}'s worst seed falls in {rate * 100:.0f} %"
        for g, rate in falls.items()
        if not rate <= WALKING_MAX_FALL_RATE
    ]
    tests = []
    for claim, theirs, paper_format, value in forward:
        a, b = (np.array([value(m["jvrc_forward"]) for m in groups[g]]) for g in paper.POLICIES)
        low, high = metrics.bootstrap_difference_ci(a, b)
        relative = metrics.percent_change(float(np.mean(a)), float(np.mean(b)))
        ours, p_value = np.mean(a) - np.mean(b), metrics.permutation_p_value(a, b)
        verdict = _verdict(low, high, True)
        if fallers:  # the effort of falling down is no figure of walking
            verdict = f"not comparable ({' and '.join(fallers)} of its forward episodes)"
        tests.append(ClaimTest(claim, theirs, paper_format, ours, "", (low, high), p_value, verdict, relative))
    return tests


def claim_tests(learning: dict[str, dict], groups: dict[str, list[dict]]) -> list[ClaimTest] | None:
    """Every claim of the paper that the study can test: the learning claims on ``learning`` (of the finished runs),
    the forward-walking ones on the evaluation ``groups`` (no verdict unless every seed of both policies walks
    forward: ``WALKING_MAX_FALL_RATE``). None until both of
    ``paper.POLICIES`` have finished runs."""
    if not set(paper.POLICIES) <= set(learning):
        return None
    tests = _learning_claims(learning)
    humam = next(iter(paper.POLICIES))
    if set(paper.POLICIES) <= set(groups) and "jvrc_forward" in groups[humam][0]:
        tests += _forward_claims(groups)
    return tests


def _claim_row(test: ClaimTest) -> str:
    interval = f" [{test.interval[0]:+.2f}, {test.interval[1]:+.2f}]" if np.isfinite(test.interval[0]) else ""
    relative = f" ({test.relative:+.1f} %)" if test.relative is not None else ""
    ours = f"{test.ours:+.2f}{test.unit}{interval}{relative}{test.note}" if np.isfinite(test.ours) else "–"
    p_value = f"{test.p_value:.2f}" if np.isfinite(test.p_value) else "–"
    return f"| {test.claim} | {test.paper_format.format(test.paper)} | {ours} | {p_value} | {test.verdict} |"


def course_section(per_run: dict[str, tuple[dict[str, np.ndarray], dict, str]]) -> str:
    """One row per run of ``metrics.training_course``: its smoothed peak, its end and final return, whether it
    collapsed (ends below half that peak), where it fell, and its episode length and PPO surrogate loss before and
    after the peak."""

    def number(value: float, fmt: str) -> str:
        return fmt.format(value) if np.isfinite(value) else "–"

    rows = []
    for name, (progress, _, state) in per_run.items():
        c = metrics.training_course(progress)
        verdict = "**collapsed**" if c["collapsed"] else "no"
        rows.append(
            f"| {name}{'' if state == 'done' else ' (in progress)'} | {number(c['peak'], '{:.1f}')} at "
            f"{number(c['peak_samples'] / 1e6, '{:.2f}')} M | {number(c['end'], '{:.1f}')} "
            f"({number(100 * c['end'] / c['peak'] if c['peak'] > 0 else np.nan, '{:.0f}')} %) "
            f"| {number(c['final'], '{:.1f}')} "
            f"({number(100 * c['retained'], '{:.0f}')} %) | {verdict} "
            f"| {number(c['fell_at_samples'] / 1e6, '{:.2f} M')} "
            f"| {number(c['episode_length_at_peak'], '{:.0f}')} → {number(c['episode_length_final'], '{:.0f}')} "
            f"| {number(c['surrogate_to_peak'], '{:+.3f}')} / {number(c['surrogate_after_peak'], '{:+.3f}')} |"
        )
    return "\n".join(
        [
            "## Collapses",
            "",
            "Per run: the peak of the return averaged over 0.5 M samples (and the samples at the end of that window), "
            "the end (the same average over the last 0.5 M samples) and the final return (last 10 % of iterations, "
            "as in Table 3), each with its share of the peak. A run has *collapsed* when its end is below half its "
            "peak; *fell below half* is the first 0.5 M window after the peak that was (a run that came back above "
            "half has not collapsed). Episode "
            "length is in control steps (400 is a full episode); the surrogate loss is PPO's clipped objective, "
            "negated, averaged up to and after the peak (positive: on average the updates did not improve "
            "the objective they optimize).",
            "",
            "| run | peak return at | end (of peak) | final return (of peak) | collapsed | fell below half "
            "| episode length, peak → last | surrogate loss to / after peak |",
            "|---|---|---|---|---|---|---|---|",
            *rows,
        ]
    )


def claims_section(learning: dict[str, dict], groups: dict[str, list[dict]]) -> str:
    """The paper's claims (``claim_tests``), each with our HuMam − baseline difference, its 95 % bootstrap CI, a
    permutation p and a verdict, as the report's Markdown section; until both policies have finished runs, it
    says so."""
    tests = claim_tests(learning, groups)
    if tests is None:
        return "## The paper's claims, tested\n\nNot yet: the claims are tested on finished runs of both policies."
    humam, baseline = paper.POLICIES.values()
    sizes = [int(np.isfinite(learning[g]["final"]["values"]).sum()) for g in paper.POLICIES]
    return "\n".join(
        [
            "## The paper's claims, tested",
            "",
            f"Finished runs only. Each row: the difference of the means over seeds ({humam} − {baseline}), with a 95 % "
            "percentile-bootstrap interval that resamples each policy's seeds on its own. *Holds* and "
            "*contradicted* mean the interval excludes 0; with at most three seeds per policy a bootstrap interval is "
            "coarse and tends to be too narrow, so read a verdict as a strong hint, not a test at the 5 % level. "
            "*Permutation p* is the exact two-sided permutation test of the same difference over every split of the "
            f"pooled seeds (none where a seed never reached the threshold); {_p_floor(*sizes)}",
            "",
            f"| the paper: HuMam ... | paper {humam} − {baseline} | ours {humam} − {baseline} [95 % CI] "
            "| permutation p | here |",
            "|---|---|---|---|---|",
            *(_claim_row(test) for test in tests),
        ]
    )
