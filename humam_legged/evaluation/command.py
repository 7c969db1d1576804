"""The evaluation command (``scripts/evaluate.py``): its settings checked, each policy evaluated on each task with a
console line per task, the report (``report.md``, CSVs, PNGs), the acceptance checks, the robustness sweep, or the
deployment checks.

A task in which no episode ended inside the window (``--steps`` too short for the episode length) has no success
figures: its console line shows "–" for them and a warning says why, and the report's preamble names it, since
its reward and energy then describe the start of an episode only.
"""

from __future__ import annotations

import sys
from dataclasses import dataclass, field
from pathlib import Path

from humam_legged.evaluation.evaluate import EVAL_TASKS, check_tasks, evaluate_policy, resolve_policy
from humam_legged.evaluation.robustness import SWEEPS

SWEEP_EPISODES = 20  # per sweep point, unless --sweep-episodes says otherwise


@dataclass
class EvaluateSettings:
    """What to evaluate and how (the fields of ``scripts/evaluate.py``'s flags).

    Attributes:
        policies: ``.onnx`` files or run directories. labels: one name each (default: ``default_label``).
        checkpoint, trust_checkpoint: The run directories' checkpoint, and whether to read it with torch's full
            unpickler.
        tasks, steps, num_envs, seed: Tasks; control steps per task and policy, split over ``num_envs`` envs.
        domain_rand, plans_file, episode_length, set, latency_ms, model, keep_actuators: Env options (see
            ``evaluation.evaluate.task_config``); ``set`` holds ``KEY=VALUE`` overrides.
        acceptance: Also run the acceptance checks. sweep: instead, the robustness sweep of these disturbances
            (empty: all), on ``sweep_task`` with ``sweep_episodes`` episodes per point (default
            ``SWEEP_EPISODES``), drawn beside the policies of the earlier sweeps' ``robustness.csv`` files in
            ``sweep_with``. deployment: instead, the deployment checks, ``sweep_episodes`` episodes per
            disturbance point (default ``deployment.DISTURBANCE_EPISODES``) and ``randomized_episodes`` under the
            reference randomization (``evaluation.deployment``).
        output: Report directory.
    """

    policies: list[str]
    checkpoint: str | None = None
    trust_checkpoint: bool = False
    labels: list[str] | None = None
    tasks: list[str] = field(default_factory=lambda: list(EVAL_TASKS))
    steps: int = 10_000
    num_envs: int = 25
    seed: int = 0
    domain_rand: bool = False
    plans_file: str = ""
    episode_length: int | None = None
    set: list[str] = field(default_factory=list)
    latency_ms: float = 0.0
    model: str = ""
    keep_actuators: bool = False
    acceptance: bool = False
    sweep: list[str] | None = None
    sweep_task: str = "jvrc_forward"
    sweep_episodes: int | None = None  # None: SWEEP_EPISODES, or DISTURBANCE_EPISODES for the deployment checks
    sweep_with: list[str] = field(default_factory=list)
    deployment: bool = False
    randomized_episodes: int = 100
    output: str = "eval"


def default_label(source: str) -> str:
    """A policy's name: the file's stem, or its folder's name for a generic ``policy.onnx`` (as shipped)."""
    path = Path(source).resolve()
    if path.suffix != ".onnx":
        return path.name
    return path.parent.name if path.stem == "policy" else path.stem


def _number(value: float, spec: str) -> str:
    """``value`` formatted, or "–" (right-aligned to the same width) where it is NaN."""
    text = format(value, spec)
    return text if value == value else "–".rjust(len(text))


def task_line(task: str, r: dict) -> str:
    """The console line of one task's metrics; "–" where a figure is undefined (no finished episode, standing)."""
    s, e = r["success"], r["energy"]
    return (
        f"  {task:14s} reward/step {r['reward']['total']:.3f}  power {e['power_w']:6.1f} W  "
        f"J/m {_number(e['j_per_m'], '7.1f')}  targets/episode {_number(s['targets_per_episode'], '4.1f')} "
        f"of {_number(s['reachable_per_episode'], '4.1f')} reachable  "
        f"ep len {_number(s['episode_length'], '5.1f')}  fall rate {s['fall_rate']:.2f}"
    )


TASK_LINE_LEGEND = (
    "  (targets/episode: footstep targets reached per finished episode; reachable: how many the gait clock's pace "
    "allows in the same episode length, which a policy stepping faster than its clock can exceed)"
)


def unfinished_tasks(results: dict[str, dict]) -> list[str]:
    """Tasks of ``{task: trace_metrics}`` in which no episode ended inside the evaluation window."""
    return [task for task, r in results.items() if r["success"]["episodes"] == 0]


def check_settings(s: EvaluateSettings) -> list[str]:
    """Refuse settings that do not go together, before any export; returns the policies' labels.

    Raises:
        ValueError: Naming the flags and values.
        FileNotFoundError: A missing plans file.
    """
    check_tasks(s.tasks)
    if s.labels and len(s.labels) != len(s.policies):
        raise ValueError(f"--labels has {len(s.labels)} names for {len(s.policies)} policies")
    if s.steps < 1 or s.num_envs < 1:
        raise ValueError(f"--steps and --num-envs must be >= 1, got {s.steps} and {s.num_envs}")
    if s.plans_file and "jvrc_curved" not in s.tasks:
        raise ValueError("--plans-file applies to jvrc_curved, which is not in --tasks")
    if s.keep_actuators and not s.model:
        raise ValueError("--keep-actuators applies to --model")
    if s.acceptance and s.model:
        raise ValueError("--acceptance runs on our own model; drop --model")
    if s.plans_file and not Path(s.plans_file).is_file():
        raise FileNotFoundError(f"plans file not found: {s.plans_file}")
    labels = s.labels or [default_label(p) for p in s.policies]
    if len(set(labels)) != len(labels):
        raise ValueError(f"policy labels must be unique, got {labels}; pass --labels")
    if s.set and s.acceptance:
        raise ValueError("--acceptance uses its own env settings; drop --set")
    return labels


def unique_labels(s: EvaluateSettings) -> list[str]:
    """One unique name per policy: ``s.labels``, or ``default_label`` of each.

    Raises:
        ValueError: Not one label per policy, or a label twice.
    """
    labels = s.labels or [default_label(p) for p in s.policies]
    if len(labels) != len(s.policies) or len(set(labels)) != len(labels):
        raise ValueError(f"need one unique label per policy, got {labels}; pass --labels")
    return labels


def evaluate(s: EvaluateSettings, command: str) -> Path:
    """Run the command: the robustness sweep with ``s.sweep``, else the evaluation report (and the acceptance
    checks with ``s.acceptance``); returns the report's path.

    Raises:
        TrainingError: A run directory without a usable checkpoint.
        ValueError, FileNotFoundError: Bad settings or files (one line naming them).
    """
    from humam_legged.evaluation.report import EvaluationResults, write_report
    from humam_legged.rl.training import parse_set

    if s.latency_ms and (s.sweep is not None or s.acceptance or s.deployment):
        raise ValueError(
            "--latency-ms applies to the evaluation, not to --sweep, --acceptance or --deployment (their own settings)"
        )
    if s.sweep_with and s.sweep is None:
        raise ValueError("--sweep-with draws earlier sweeps beside a new one: it needs --sweep")
    if s.sweep is not None and s.deployment:
        raise ValueError("--sweep and --deployment are two reports: run them one at a time")
    if s.sweep is not None:
        return sweep(s, command)
    if s.deployment:
        return deployment(s, command)
    labels = check_settings(s)
    overrides = parse_set(s.set)
    out = Path(s.output)
    per_env = -(-s.steps // s.num_envs)
    groups, traces, unfinished = {}, {}, {}
    for label, source in zip(labels, s.policies, strict=True):
        onnx_path = resolve_policy(source, out / "policies", label, s.checkpoint, s.trust_checkpoint)
        print(f"evaluating {label} ({onnx_path}) on {', '.join(s.tasks)}", flush=True)
        results, task_traces = evaluate_policy(
            onnx_path, tuple(s.tasks), s.steps, s.num_envs, s.seed, domain_rand=s.domain_rand,
            plans_file=s.plans_file, episode_length=s.episode_length, model_file=s.model,
            keep_actuators=s.keep_actuators, overrides=overrides, latency_ms=s.latency_ms,
        )  # fmt: skip
        for task, r in results.items():
            print(task_line(task, r))
        print(TASK_LINE_LEGEND)
        for task in unfinished_tasks(results):
            unfinished.setdefault(task, []).append(label)
            print(
                f"warning: {label} on {task}: no episode ended within the {per_env} steps each of the {s.num_envs} "
                "envs ran, so there are no success figures and reward and energy cover the start of an episode "
                "only; raise --steps or lower --num-envs",
                file=sys.stderr,
            )
        groups[label], traces[label] = [results], task_traces
    intro = preamble(s, command) + unfinished_note(unfinished, per_env)
    evaluation = EvaluationResults(groups, {g: [g] for g in groups}, traces, list(s.tasks))
    path = write_report(out, "Policy evaluation", evaluation, preamble=intro)
    print(f"report: {path}")
    if s.acceptance:
        run_acceptance(s, labels, command)
    return path


def preamble(s: EvaluateSettings, command: str) -> str:
    """The report's first paragraph: the evaluation's size and settings, and the command."""
    per_env = -(-s.steps // s.num_envs)
    return (
        f"{per_env * s.num_envs} control steps per task and policy ({per_env} in each of {s.num_envs} envs), "
        f"seed {s.seed}, domain randomization {'on' if s.domain_rand else 'off'}"
        + (f", curved plans from `{s.plans_file}`" if s.plans_file else "")
        + (f", {s.episode_length}-step episodes" if s.episode_length else "")
        + (f", action latency {s.latency_ms:g} ms" if s.latency_ms else "")
        + (f", env overrides {', '.join(s.set)}" if s.set else "")
        + (f", model `{s.model}` (adapted{', its own servos' if s.keep_actuators else ''})" if s.model else "")
        + f". Command: `{command}`"
    )


def unfinished_note(unfinished: dict[str, list[str]], per_env: int) -> str:
    """A paragraph naming the tasks in which no episode ended ("" when every task has finished episodes)."""
    if not unfinished:
        return ""
    which = "; ".join(f"{task} ({', '.join(labels)})" for task, labels in unfinished.items())
    return (
        f"\n\n**No episode ended** within the {per_env} steps per env in: {which}. Those tasks have no success "
        "figures (–), and their reward and energy describe the start of an episode only: do not compare them with "
        "the paper's."
    )


def run_acceptance(s: EvaluateSettings, labels: list[str], command: str) -> None:
    """The acceptance checks of each policy, ``acceptance_<label>.md`` each, and a line per unmet criterion."""
    from humam_legged.evaluation.acceptance import acceptance_report, run_checks

    out = Path(s.output)
    for label, source in zip(labels, s.policies, strict=True):
        onnx_path = resolve_policy(source, out / "policies", label, s.checkpoint, s.trust_checkpoint)
        print(f"acceptance checks of {label}", flush=True)
        checks, results = run_checks(onnx_path, s.steps, s.num_envs, s.seed)
        report = out / f"acceptance_{label}.md"
        report.write_text(acceptance_report(label, checks, results, command) + "\n")
        print(f"  {sum(c.passed for c in checks)} of {len(checks)} criteria met: {report}")
        for c in checks:
            if not c.passed:
                print(f"  not met: {c.group} {c.task} {c.criterion} = {c.value:.3f} (bound {c.bound})")


def sweep(s: EvaluateSettings, command: str) -> Path:
    """The robustness report: each disturbance of ``s.sweep`` (empty: all) on its own, every policy."""
    from humam_legged.evaluation.robustness import read_rows
    from humam_legged.evaluation.robustness import sweep as run_sweep
    from humam_legged.evaluation.robustness import write_report as write_robustness

    names = s.sweep or list(SWEEPS)
    for name in names:
        if name not in SWEEPS:
            raise ValueError(f"unknown disturbance {name!r}; valid choices: {', '.join(SWEEPS)}")
    check_tasks([s.sweep_task])
    episodes = SWEEP_EPISODES if s.sweep_episodes is None else s.sweep_episodes
    if episodes < 1:
        raise ValueError(f"--sweep-episodes must be >= 1, got {episodes}")
    labels = unique_labels(s)
    out = Path(s.output)
    policies = {
        label: str(resolve_policy(source, out / "policies", label, s.checkpoint, s.trust_checkpoint))
        for label, source in zip(labels, s.policies, strict=True)
    }
    earlier = [r for path in s.sweep_with for r in read_rows(Path(path), s.sweep_task, episodes, names)]
    baseline = tuple(dict.fromkeys(r["policy"] for r in earlier))
    if set(baseline) & set(labels):
        raise ValueError(f"a label of --sweep-with's policies is used again: {sorted(set(baseline) & set(labels))}")
    rows = run_sweep(policies, s.sweep_task, names, episodes, s.seed, log=lambda m: print(m, flush=True))
    path = write_robustness(out, earlier + rows, s.sweep_task, episodes, command, baseline)
    print(f"report: {path}")
    return path


def deployment(s: EvaluateSettings, command: str) -> Path:
    """The deployment checks of every policy, ``deployment_<label>.md`` each, a line per unmet goal; returns the
    last report's path."""
    from humam_legged.evaluation.deployment import DISTURBANCE_EPISODES, deployment_report, run_checks

    episodes = DISTURBANCE_EPISODES if s.sweep_episodes is None else s.sweep_episodes
    for name, value in (("--sweep-episodes", episodes), ("--randomized-episodes", s.randomized_episodes)):
        if value < 1:
            raise ValueError(f"{name} must be >= 1, got {value}")
    labels = unique_labels(s)
    out = Path(s.output)
    out.mkdir(parents=True, exist_ok=True)
    for label, source in zip(labels, s.policies, strict=True):
        onnx_path = resolve_policy(source, out / "policies", label, s.checkpoint, s.trust_checkpoint)
        print(f"deployment checks of {label}", flush=True)
        checks, results = run_checks(
            onnx_path, episodes, s.randomized_episodes, s.seed, log=lambda m: print(f"  {m}", flush=True)
        )
        report = out / f"deployment_{label}.md"
        report.write_text(deployment_report(label, checks, results, command))
        print(f"  {sum(c.passed for c in checks)} of {len(checks)} goals met: {report}")
        for c in checks:
            if not c.passed:
                print(f"  not met: {c.group} {c.task} {c.criterion} = {c.value:.3f} (bound {c.bound})")
    return report
