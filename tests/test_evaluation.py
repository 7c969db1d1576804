"""Evaluation on a real exported policy: substep recording, metrics from real rollouts, the report and the CLI."""

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import torch
from in_process import refusal

import envs
from envs.batched.step_env import StepEnv
from envs.config import EVAL_TASKS
from humam_legged.evaluation.acceptance import PLAN_END_TASKS, WALKING_TASKS
from humam_legged.evaluation.evaluate import evaluate_policy, resolve_policy
from humam_legged.evaluation.report import EvaluationResults, task_label, write_report

ROOT = Path(__file__).resolve().parent.parent
TASKS = ("jvrc_forward", "jvrc_standing")


def test_the_task_lists_derived_from_the_registry():
    assert EVAL_TASKS == ("jvrc_forward", "jvrc_backward", "jvrc_lateral", "jvrc_curved", "jvrc_standing")
    assert WALKING_TASKS == ("jvrc_forward", "jvrc_backward", "jvrc_lateral", "jvrc_curved")
    assert PLAN_END_TASKS == ("jvrc_forward", "jvrc_backward", "jvrc_lateral")
    assert [task_label(t) for t in (*envs.TASKS, "average")] == [
        "Forward", "Backward", "Lateral", "Curved", "Standing", "Mixed", "Average"
    ]  # fmt: skip


def test_recording_substeps_keeps_the_trajectory_and_records_the_physics():
    cfg = envs.make_config("jvrc_forward")
    finals = []
    for record in (False, True):
        env = StepEnv(cfg, num_envs=4, seed=1, record_substeps=record)
        g = torch.Generator().manual_seed(0)
        for _ in range(20):
            _, _, done, _ = env.step(0.2 * torch.randn(4, 12, generator=g))
        finals.append(env.qpos)
    np.testing.assert_array_equal(finals[0], finals[1])  # the same physics, one substep at a time
    assert env.substep_torque.shape == (25, 4, 12)
    alive = ~done.numpy()
    np.testing.assert_array_equal(env.substep_joint_vel[-1][alive], env.joint_vel[alive])
    assert np.abs(env.substep_torque).max() > 1.0  # the PD servos are working against gravity
    assert len(np.unique(env.substep_torque[:, 0, 3])) > 1  # a new torque every physics step


@pytest.fixture(scope="module")
def exported(tiny_run):
    run_dir = tiny_run("mlp")
    onnx_path = resolve_policy(run_dir, run_dir / "export", "mlp")
    return run_dir, onnx_path


def test_evaluation_metrics_of_a_real_policy(exported):
    _, onnx_path = exported
    results, traces = evaluate_policy(onnx_path, TASKS, total_steps=120, num_envs=4)
    assert set(results) == set(TASKS)
    forward, trace = results["jvrc_forward"], traces["jvrc_forward"]
    assert trace.torque.shape == (30 * 25, 4, 12) and trace.terms.shape == (30, 4, 6)
    assert 0.0 < forward["reward"]["total"] <= 0.9
    assert forward["energy"]["power_w"] > 0.0 and forward["energy"]["distance_m"] > 0.0
    assert forward["energy"]["j_per_m"] == pytest.approx(
        forward["energy"]["energy_j"] / forward["energy"]["distance_m"]
    )
    assert np.isnan(results["jvrc_standing"]["energy"]["j_per_m"])  # no distance for standing
    assert forward["torque"]["total"]["peak"] >= forward["torque"]["R_KNEE"]["mean"] > 0.0
    # the same seed gives the same numbers
    again, _ = evaluate_policy(onnx_path, ("jvrc_forward",), total_steps=120, num_envs=4)
    assert again["jvrc_forward"]["energy"]["energy_j"] == forward["energy"]["energy_j"]


def test_success_counts_whole_episodes(exported):
    _, onnx_path = exported
    results, traces = evaluate_policy(onnx_path, ("jvrc_forward",), total_steps=800, num_envs=2)  # 400 steps each
    success, trace = results["jvrc_forward"]["success"], traces["jvrc_forward"]
    assert trace.done.shape == (400, 2)
    assert success["episodes"] == trace.done.sum() >= 2  # every env ends at least one episode in 400 steps
    assert success["falls"] == trace.terminated.sum() <= success["episodes"]
    assert 0.0 <= success["fall_rate"] <= 1.0 and np.isfinite(success["targets_per_episode"])


def test_report_contains_every_table(exported, tmp_path):
    _, onnx_path = exported
    results, traces = evaluate_policy(onnx_path, TASKS, total_steps=60, num_envs=2)
    groups = {"a": [results], "b": [results]}
    evaluation = EvaluationResults(groups, {"a": ["a"], "b": ["b"]}, {"a": traces, "b": traces}, list(TASKS))
    path = write_report(tmp_path, "T", evaluation)
    text = path.read_text()
    for heading in ("Reward decomposition (Table 4)", "Joint torques, forward walking (Table 5)", "Energy (Table 6)",
                    "Task success", "Foot trajectories"):  # fmt: skip
        assert f"## {heading}" in text
    assert "| L_ANKLE_P |" in text and "+0.0%" in text  # a policy against itself changes nothing
    for name in ("reward.csv", "torque.csv", "energy.csv", "success.csv", "torque_forward.png", "feet_forward.png"):
        assert (tmp_path / name).stat().st_size > 0


def test_evaluate_cli_writes_a_report_and_rejects_bad_input(exported, tmp_path, capsys):
    _, onnx_path = exported
    script = [sys.executable, str(ROOT / "scripts" / "evaluate.py")]
    args = ["--tasks", "jvrc_lateral", "--steps", "40", "--num-envs", "2", "--output", str(tmp_path)]
    ok = subprocess.run([*script, str(onnx_path), *args], capture_output=True, text=True, timeout=300)
    assert ok.returncode == 0, ok.stderr
    assert "reward/step" in ok.stdout and (tmp_path / "report.md").is_file()
    bad = refusal("evaluate", [onnx_path, "--tasks", "jvrc_flying"], capsys)
    assert "unknown task 'jvrc_flying'" in bad and "jvrc_forward" in bad
    assert "nope.onnx" in refusal("evaluate", [tmp_path / "nope.onnx"], capsys)


def test_evaluate_and_play_take_a_fixed_latency_in_whole_physics_steps(exported, tmp_path, capsys):
    _, onnx_path = exported
    evaluate = [sys.executable, str(ROOT / "scripts" / "evaluate.py"), str(onnx_path), "--tasks", "jvrc_standing"]
    args = ["--steps", "40", "--num-envs", "2", "--output", str(tmp_path), "--latency-ms", "20"]
    ok = subprocess.run([*evaluate, *args], capture_output=True, text=True, timeout=300)
    assert ok.returncode == 0, ok.stderr
    assert "action latency 20 ms" in (tmp_path / "report.md").read_text()
    play = [sys.executable, str(ROOT / "scripts" / "play.py"), "--onnx", str(onnx_path), "--steps", "5"]
    out = ["--out-dir", str(tmp_path / "p")]
    played = subprocess.run([*play, "--latency-ms", "12", *out], capture_output=True, text=True, timeout=300)
    assert played.returncode == 0, played.stderr
    assert "action latency: 12 ms (12 physics steps)" in played.stdout
    for script, value in ((evaluate, "2.5"), (play, "-3")):
        name, argv = Path(script[1]).stem, [*script[2:], "--latency-ms", value]
        assert f"latency {value} ms is not a whole" in refusal(name, argv, capsys)


def _section_text(report: str, title: str) -> str:
    """The text of the report's section whose heading starts with ``title`` (empty if it has none)."""
    sections = [s for s in report.split("\n#") if s.lstrip("# ").startswith(title)]
    return sections[0] if sections else ""


def test_an_evaluation_in_which_no_episode_ends_says_so(exported, tmp_path, capsys):
    from humam_legged.evaluation.command import EvaluateSettings, evaluate

    _, onnx_path = exported
    short = EvaluateSettings(
        [str(onnx_path)], tasks=["jvrc_standing"], steps=40, num_envs=2, output=str(tmp_path / "a")
    )
    report = evaluate(short, "test").read_text()
    out, err = capsys.readouterr()
    assert "warning: mlp on jvrc_standing: no episode ended within the 20 steps each of the 2 envs ran" in err
    assert "targets/episode    – of    – reachable  ep len     –" in out and "nan" not in out
    assert "**No episode ended** within the 20 steps per env in: jvrc_standing (mlp)" in report
    assert "| Standing |" not in _section_text(report, "Beside the paper")  # start-up figures are not the paper's
    # 10-step episodes end inside the same window: figures, no warning, no note
    ended = EvaluateSettings(**{**vars(short), "episode_length": 10, "output": str(tmp_path / "b")})
    report = evaluate(ended, "test").read_text()
    out, err = capsys.readouterr()
    assert "warning" not in err and "No episode ended" not in report
    assert "| Standing |" in _section_text(report, "Beside the paper")
    assert "ep len  10.0" in out
