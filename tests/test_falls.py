"""Falls by footstep plan: the runs of maximal turns are counted inside each plan, the Fisher test gives the
textbook value, the script's report adds up over a real rollout, and bad arguments get one-line errors."""

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from in_process import refusal

from humam_legged.evaluation.falls import fisher_greater, max_turn_runs

ROOT = Path(__file__).resolve().parent.parent
MAMBA = ROOT / "resources" / "policies" / "mamba" / "policy.onnx"


def test_max_turn_runs_count_consecutive_maximal_turns_inside_the_plan():
    yaws = np.array(
        [
            [0.0, 0.4, 0.8, 1.2, 1.2, 1.6, 1.6],  # three maximal turns in a row, then one
            [0.0, 0.2, 0.6, 1.0, 1.4, 1.8, 2.2],  # five in a row, but the plan ends after its fourth target
            [0.0, -0.4, -0.8, -0.6, -1.0, -1.0, -1.0],  # right turns count too
            [3.0, -2.883, 3.0, 3.0, 3.0, 3.0, 3.0],  # +-0.4 across the +-pi seam
        ]
    )
    plans = np.zeros((4, 7, 4))
    plans[..., 3] = yaws
    np.testing.assert_array_equal(max_turn_runs(plans, np.array([7, 4, 7, 7])), [3, 2, 2, 2])


def test_fisher_exact_gives_the_tea_tasting_value():
    assert fisher_greater(3, 4, 1, 4) == pytest.approx(17 / 70)  # Fisher's lady tasting tea, one-sided
    assert fisher_greater(0, 10, 0, 10) == 1.0
    assert fisher_greater(5, 5, 0, 5) == pytest.approx(1 / 252)


def test_the_report_adds_up_over_a_real_rollout(tmp_path):
    command = [sys.executable, str(ROOT / "scripts" / "falls_by_plan.py"), str(MAMBA), "--episodes", "3"]
    result = subprocess.run([*command, "--friction", "1.0", "0.2", "--output", str(tmp_path)], capture_output=True,
                            text=True, timeout=600)  # fmt: skip
    assert result.returncode == 0, result.stderr
    rows = [line.split(" | ") for line in (tmp_path / "falls_by_plan.md").read_text().splitlines()
            if line.startswith("| mamba |")]  # fmt: skip
    assert [row[1] for row in rows] == ["1", "0.2"]
    for row in rows:
        falls, episodes = (int(x) for x in row[3].split(" of "))
        bins = [tuple(int(x) for x in cell.split(" of ")) for cell in row[5:8]]
        assert episodes == 3 and sum(n for _, n in bins) == 3 and sum(f for f, _ in bins) == falls
        assert 0 <= int(row[4]) <= falls  # the leg-on-leg contacts are some of the falls


def test_bad_arguments_get_one_line_errors(tmp_path, capsys):
    cases = (
        (["--episodes", "0"], "--episodes must be >= 1, got 0"),
        (["--friction", "1", "-0.5"], "--friction must be > 0, got -0.5"),
        (["--labels", "a", "b"], "--labels must name each of the 1 policies once"),
    )
    for extra, message in cases:  # in this process: the checks come before any rollout
        assert message in refusal("falls_by_plan", [MAMBA, "--output", tmp_path, *extra], capsys)
    assert "ONNX file not found" in refusal("falls_by_plan", [tmp_path / "none.onnx"], capsys)
