"""The multi-seed study end to end on a tiny budget: training, resume, evaluation, report, bad input."""

import subprocess
import sys
from pathlib import Path

from tiny import TINY

from humam_legged.metrics import read_progress

ROOT = Path(__file__).resolve().parent.parent
SETS = [arg for key, value in TINY.items() for arg in ("--set", f"{key}={value}")]


def study(out: Path, *extra: str, budget: str = "128") -> subprocess.CompletedProcess:
    command = [sys.executable, str(ROOT / "scripts" / "study.py"), "--out", str(out), "--task", "jvrc_forward"]
    command += ["--seeds", "0", "--budget-samples", budget, *SETS]
    command += ["--eval-tasks", "jvrc_forward", "--eval-steps", "40", "--eval-envs", "2", *extra]
    return subprocess.run(command, capture_output=True, text=True, timeout=600)


def test_study_trains_resumes_and_reports(tmp_path):
    first = study(tmp_path)
    assert first.returncode == 0, first.stdout + first.stderr
    assert "mamba_seed0: training to 2 iterations" in first.stdout
    report = (tmp_path / "report.md").read_text()
    for heading in ("Against the paper", "Learning efficiency and stability (Table 3)", "Reward decomposition",
                    "Joint torques", "Energy (Table 6)", "Task success"):  # fmt: skip
        assert f"## {heading}" in report
    assert "| mamba_seed0 | 2 | " in report and "| mlp_seed0 | 2 | " in report
    assert (tmp_path / "learning_curves.png").stat().st_size > 0
    assert (tmp_path / "policies" / "mlp_seed0.onnx").is_file()

    # an interrupted run: only its first checkpoint is left
    (tmp_path / "runs" / "mlp_seed0" / "model_1.pt").unlink()
    second = study(tmp_path)
    assert second.returncode == 0, second.stdout + second.stderr
    assert "mamba_seed0: finished, skipped" in second.stdout
    assert "mlp_seed0: resuming model_0.pt" in second.stdout
    assert "mlp_seed0: exporting model_1.pt" in second.stdout  # the retrained run is evaluated anew
    assert "mamba_seed0: exporting" not in second.stdout
    progress = read_progress(tmp_path / "runs" / "mlp_seed0" / "progress.csv")
    assert progress["iteration"].tolist() == [0.0, 1.0]  # iteration 1 re-run once, numbering continued

    changed = study(tmp_path, budget="256")
    assert changed.returncode == 2 and "budget_samples=128" in changed.stderr


def test_study_rejects_bad_arguments(tmp_path):
    script = [sys.executable, str(ROOT / "scripts" / "study.py"), "--out", str(tmp_path)]
    cases = [
        (["--budget-samples", "lots"], "invalid budget 'lots'"),
        (["--budget-samples", "100", "--policies", "transformer"], "unknown policy 'transformer'"),
        (["--budget-samples", "100", "--task", "jvrc_moon"], "unknown task 'jvrc_moon'"),
        (["--budget-samples", "10"], "less than one iteration"),
        (["--budget-samples", "1e6", "--set", "runner.bogus=1"], "bogus"),
        (["--budget-samples", "1e6", "--set", "seed=3"], "--set seed is set by the study itself"),
        (["--budget-samples", "inf"], "invalid budget 'inf'"),
        ([], "--budget-samples is required"),
    ]
    for args, message in cases:
        result = subprocess.run([*script, *args], capture_output=True, text=True, timeout=120)
        assert result.returncode == 2, (args, result.stderr)
        assert message in result.stderr, (args, result.stderr)
