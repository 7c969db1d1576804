"""The multi-seed study end to end on a tiny budget: training, resume, evaluation, report, bad input."""

import importlib.util
import subprocess
import sys
from pathlib import Path

import pytest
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


def load_script(name: str):
    spec = importlib.util.spec_from_file_location(name, ROOT / "scripts" / f"{name}.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_study_rejects_bad_arguments(tmp_path, capsys):
    main = load_script("study").main
    cases = [
        (["--budget-samples", "lots"], "invalid budget 'lots'"),
        (["--budget-samples", "inf"], "invalid budget 'inf'"),
        (["--budget-samples", "100", "--policies", "transformer"], "unknown policy 'transformer'"),
        (["--budget-samples", "100", "--task", "jvrc_moon"], "unknown task 'jvrc_moon'"),
        (["--budget-samples", "10"], "less than one iteration"),
        (["--budget-samples", "1e6", "--set", "runner.bogus=1"], "bogus"),
        (["--budget-samples", "1e6", "--set", "seed=3"], "--set seed is set by the study itself"),
        (["--budget-samples", "1e6", "--jobs", "0"], "--jobs must be >= 1"),
        ([], "--budget-samples is required"),
        (["--report-only"], "no study in"),
    ]
    for args, message in cases:
        with pytest.raises(SystemExit) as exit_info:
            main(["--out", str(tmp_path / "s"), *args])
        err = capsys.readouterr().err
        assert exit_info.value.code == 2, (args, err)
        assert message in err, (args, err)
    assert not (tmp_path / "s" / "runs").exists()  # nothing was trained
