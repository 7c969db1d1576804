"""The multi-seed study end to end on a tiny budget: training, resume, evaluation, report, a time limit and
its resume from a fresh git clone, bad input."""

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import onnx
import yaml
from in_process import refusal
from tiny import TINY

from humam_legged.evaluation import metrics
from humam_legged.evaluation.metrics import read_progress
from humam_legged.policy.metadata import CHECKPOINT_DIGEST_KEY, checkpoint_digest, exported_checkpoint
from humam_legged.study.runs import claims_section, course_section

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
    for heading in ("The paper's claims, tested", "Collapses", "Learning efficiency and stability (Table 3)",
                    "Reward decomposition", "Joint torques", "Energy (Table 6)", "Task success"):  # fmt: skip
        assert f"## {heading}" in report
    assert "| mamba_seed0 | finished | 2 | " in report and "| mlp_seed0 | finished | 2 | " in report
    assert "paper HuMam" in report and "in progress" not in report
    assert "| mamba_seed0 | " in report.split("## Collapses")[1]
    assert (tmp_path / "learning_curves.png").stat().st_size > 0
    assert (tmp_path / "learning_curves_wallclock.png").stat().st_size > 0
    assert (tmp_path / "policies" / "mlp_seed0.onnx").is_file()
    # the newest checkpoint only, and no event files: the directory is what gets committed
    assert sorted(p.name for p in (tmp_path / "runs" / "mlp_seed0").glob("model_*.pt")) == ["model_1.pt"]
    assert not list((tmp_path / "runs").rglob("events.out.tfevents.*"))

    # each export records the checkpoint it came from, and is exported again when that is not the run's checkpoint
    # (as after a run retrained under its old name, which ends at the same iteration) or when it is damaged
    for name in ("mamba_seed0", "mlp_seed0"):
        digest = checkpoint_digest(tmp_path / "runs" / name / "model_1.pt")
        assert exported_checkpoint(tmp_path / "policies" / f"{name}.onnx") == digest
    mamba_onnx = tmp_path / "policies" / "mamba_seed0.onnx"
    exported = onnx.load(str(mamba_onnx))
    [recorded] = [entry for entry in exported.metadata_props if entry.key == CHECKPOINT_DIGEST_KEY]
    recorded.value = "0" * 64  # the digest of the weights a retrained run replaced
    onnx.save(exported, str(mamba_onnx))
    (tmp_path / "policies" / "mlp_seed0.onnx").write_bytes(b"not an onnx file")
    assert exported_checkpoint(tmp_path / "policies" / "mlp_seed0.onnx") is None
    assert exported_checkpoint(tmp_path / "policies" / "missing.onnx") is None
    again = study(tmp_path)  # the same command again: nothing to train, the two policies exported and evaluated
    assert again.returncode == 0, again.stdout + again.stderr
    assert "mamba_seed0: finished, skipped" in again.stdout
    assert "mamba_seed0: exporting model_1.pt" in again.stdout and "mlp_seed0: exporting model_1.pt" in again.stdout
    assert exported_checkpoint(mamba_onnx) == checkpoint_digest(tmp_path / "runs" / "mamba_seed0" / "model_1.pt")

    changed = study(tmp_path, budget="256")
    assert changed.returncode == 2 and "budget_samples=128" in changed.stderr


def git(cwd: Path, *args: str) -> str:
    command = ["git", "-c", "user.name=t", "-c", "user.email=t@t", *args]
    return subprocess.run(command, cwd=cwd, check=True, capture_output=True, text=True).stdout


ITERATIONS = 100


def test_a_study_stopped_at_its_time_limit_resumes_from_a_fresh_clone(tmp_path):
    origin = tmp_path / "origin"
    out = origin / "study"
    # 100 iterations of 64 samples: the run finishes its iteration at most 1 s after the stop (the study polls once
    # a second), far sooner than it could train them all
    stopped = study(out, "--stop-after", "0.01", budget=str(64 * ITERATIONS))
    assert stopped.returncode == 0, stopped.stdout + stopped.stderr
    assert "time limit" in stopped.stdout and "rerun the same command to resume" in stopped.stdout
    assert "mamba_seed0: it " in stopped.stdout and "(stopped at the time limit" in stopped.stdout
    assert "mlp_seed0" not in stopped.stdout  # no run starts after the limit
    report = (out / "report.md").read_text()
    assert "in progress: 0 of 2 runs finished" in report and "| mamba_seed0 | in progress (" in report
    assert "cover only the iterations trained so far" in report
    [checkpoint] = (out / "runs" / "mamba_seed0").glob("model_*.pt")
    stopped_at = int(checkpoint.stem.removeprefix("model_"))
    assert stopped_at < ITERATIONS - 1
    config = (out / "runs" / "mamba_seed0" / "config.yaml").read_text()

    # commit what the study leaves (its .gitignore keeps the logs out) and resume in a fresh clone
    git(origin, "init", "-q")
    git(origin, "add", ".")
    git(origin, "commit", "-qm", "study state")
    tracked = git(origin, "ls-files").split()
    assert "study/runs/mamba_seed0/train.log" not in tracked and f"study/{checkpoint.relative_to(out)}" in tracked
    clone = tmp_path / "clone"
    git(tmp_path, "clone", "-q", str(origin), str(clone))
    resumed = study(clone / "study", budget=str(64 * ITERATIONS))
    assert resumed.returncode == 0, resumed.stdout + resumed.stderr
    assert f"mamba_seed0: resuming model_{stopped_at}.pt to {ITERATIONS} iterations" in resumed.stdout
    progress = read_progress(clone / "study" / "runs" / "mamba_seed0" / "progress.csv")
    assert progress["iteration"].tolist() == [float(i) for i in range(ITERATIONS)]  # every iteration once, in order
    assert progress["env_samples"][-1] == 64 * ITERATIONS
    assert (clone / "study" / "runs" / "mamba_seed0" / "config.yaml").read_text() == config  # same settings
    checkpoints = [p.name for p in (clone / "study" / "runs" / "mamba_seed0").glob("model_*.pt")]
    assert checkpoints == [f"model_{ITERATIONS - 1}.pt"]
    assert "in progress" not in (clone / "study" / "report.md").read_text()
    saved = yaml.safe_load(config)
    assert saved["runner"]["keep_checkpoints"] == 1 and saved["runner"]["max_iterations"] == ITERATIONS
    assert saved["runner"]["save_every_minutes"] == 5.0 and saved["runner"]["checkpoint_memory_state"] is False

    # the finished study, committed, reports again on another clone: the same report, no policy exported again
    git(clone, "add", ".")
    git(clone, "commit", "-qm", "study finished")
    again = tmp_path / "again"
    git(tmp_path, "clone", "-q", str(clone), str(again))
    reported = study(again / "study", "--report-only")
    assert reported.returncode == 0, reported.stdout + reported.stderr
    assert "exporting" not in reported.stdout
    first_report = (clone / "study" / "report.md").read_text().replace(str(clone), str(again))  # its command
    assert (again / "study" / "report.md").read_text() == first_report
    # exported again in another checkout, a policy is the same file byte for byte (no source paths in it)
    (again / "study" / "policies" / "mamba_seed0.onnx").unlink()
    reexported = study(again / "study", "--report-only")
    assert reexported.returncode == 0, reexported.stdout + reexported.stderr
    assert "mamba_seed0: exporting" in reexported.stdout and "mlp_seed0: exporting" not in reexported.stdout
    assert git(again, "status", "--porcelain", "study/policies") == ""


def test_a_jobs_2_study_stopped_at_its_time_limit_resumes_both_runs_from_a_fresh_clone(tmp_path):
    origin = tmp_path / "origin"
    out = origin / "study"
    iterations = ITERATIONS  # the limit (3 s) comes after both runs start; each stops after its first iteration
    budget = str(64 * iterations)
    stopped = study(out, "--stop-after", "0.05", "--jobs", "2", budget=budget)
    assert stopped.returncode == 0, stopped.stdout + stopped.stderr
    stopped_at = {}
    for name in ("mamba_seed0", "mlp_seed0"):  # both ran side by side and both left a checkpoint
        assert f"{name}: training to {iterations} iterations" in stopped.stdout
        [checkpoint] = (out / "runs" / name).glob("model_*.pt")
        stopped_at[name] = int(checkpoint.stem.removeprefix("model_"))
        assert stopped_at[name] < iterations - 1
    git(origin, "init", "-q")
    git(origin, "add", ".")
    git(origin, "commit", "-qm", "study state")
    clone = tmp_path / "clone"
    git(tmp_path, "clone", "-q", str(origin), str(clone))
    resumed = study(clone / "study", "--jobs", "2", budget=budget)
    assert resumed.returncode == 0, resumed.stdout + resumed.stderr
    for name, iteration in stopped_at.items():
        assert f"{name}: resuming model_{iteration}.pt to {iterations} iterations" in resumed.stdout
        progress = read_progress(clone / "study" / "runs" / name / "progress.csv")
        assert progress["iteration"].tolist() == [float(i) for i in range(iterations)]
    assert "in progress" not in (clone / "study" / "report.md").read_text()


def test_a_sigint_sent_to_the_study_alone_stops_its_runs_with_a_checkpoint(tmp_path):
    """``kill -INT <study pid>`` (a background study, a scheduler) reaches no run by itself: the study passes it on,
    so the run saves and stops instead of training on to its budget (here hours away) while the study waits. The
    study starts with SIGINT ignored, as ``nohup study.py ... &`` inside a script leaves it, and with ``--threads``."""
    import os
    import signal
    import time

    out = tmp_path / "study"
    command = [sys.executable, str(ROOT / "scripts" / "study.py"), "--out", str(out), "--task", "jvrc_forward"]
    command += ["--policies", "mlp", "--seeds", "0", "--budget-samples", str(64 * 100_000), *SETS, "--threads", "1"]

    def ignore_sigint() -> None:
        signal.signal(signal.SIGINT, signal.SIG_IGN)

    pipes = {"stdout": subprocess.PIPE, "stderr": subprocess.PIPE, "text": True}
    proc = subprocess.Popen(command, **pipes, preexec_fn=ignore_sigint)
    try:
        deadline = time.monotonic() + 300
        progress = [out / "runs" / "mlp_seed0" / "progress.csv"]
        while not all(p.exists() for p in progress):  # the run is in its loop
            assert proc.poll() is None and time.monotonic() < deadline, proc.communicate()
            time.sleep(0.5)
        os.kill(proc.pid, signal.SIGINT)
        stdout, stderr = proc.communicate(timeout=120)
    finally:
        proc.kill()
    assert proc.returncode == 130, stdout + stderr
    assert "every running run saved a checkpoint" in stderr
    for path in progress:
        [checkpoint] = path.parent.glob("model_*.pt")
        assert int(checkpoint.stem.removeprefix("model_")) == read_progress(path)["iteration"][-1]
        config = yaml.safe_load((path.parent / "config.yaml").read_text())
        assert config["runner"]["torch_threads"] == 1 and config["env"]["sim"]["nthread"] == 1


def test_study_rejects_bad_arguments(tmp_path, capsys):
    cases = [
        (["--budget-samples", "lots"], "invalid budget 'lots'"),
        (["--budget-samples", "inf"], "invalid budget 'inf'"),
        (["--budget-samples", "100", "--policies", "transformer"], "unknown policy 'transformer'"),
        (["--budget-samples", "100", "--task", "jvrc_moon"], "unknown task 'jvrc_moon'"),
        (["--budget-samples", "10"], "less than one iteration"),
        (["--budget-samples", "1e6", "--set", "runner.bogus=1"], "bogus"),
        (["--budget-samples", "1e6", "--set", "seed=3"], "--set seed is set by the study itself"),
        (["--budget-samples", "1e6", "--jobs", "0"], "--jobs must be >= 1"),
        (["--budget-samples", "1e6", "--threads", "0"], "--threads must be >= 1"),
        (["--budget-samples", "1e6", "--stop-after", "-5"], "--stop-after must be a positive number of minutes"),
        (["--budget-samples", "1e6", "--set", "runner.keep_checkpoints=3"], "is set by the study itself"),
        ([], "--budget-samples is required"),
        (["--report-only"], "no study in"),
    ]
    for args, message in cases:  # argparse's own refusals (a budget that is no number) print its usage too
        assert message in refusal("study", ["--out", tmp_path / "s", *args], capsys, max_lines=None), args
    assert not (tmp_path / "s" / "runs").exists()  # nothing was trained


def test_claims_give_each_difference_its_interval_permutation_p_and_verdict():
    samples = np.arange(1, 201) * 1e5  # up to 20 M samples
    ramp = np.linspace(0.0, 280.0, 200)

    def curves(lift: float) -> list[dict[str, np.ndarray]]:  # three seeds, the policy's returns raised by lift
        return [{"env_samples": samples, "mean_return": ramp + lift + d} for d in (-1.0, 0.0, 1.0)]

    learning = {"mamba": metrics.learning_statistics(curves(0.0)), "mlp": metrics.learning_statistics(curves(6.0))}
    section = claims_section(learning, {})
    rows = {row.split(" | ")[0].removeprefix("| "): row.split(" | ") for row in section.splitlines() if "|" in row}
    peak = rows["peaks higher"]  # claim, the paper's difference, ours [CI], p, verdict
    low, high = (float(x) for x in peak[2].removeprefix("-6.00 [").removesuffix("]").split(", "))
    assert low < -6.0 < high < 0.0 and peak[3] == "0.10" and peak[4] == "contradicted |"
    assert rows["reaches a return of 240 with fewer samples"][4] == "contradicted |"  # the MLP's seeds cross first
    assert "with 3 and 3 seeds its smallest value is 0.10" in section and "no claim can pass a 5 % test" in section
    assert "Not yet" in claims_section({"mamba": learning["mamba"]}, {})
    never_260 = {**learning, "mamba": metrics.learning_statistics(curves(-30.0))}  # peaks at 251: censored
    row_260 = [row for row in claims_section(never_260, {}).splitlines() if "reaches 260" in row][0].split(" | ")
    assert row_260[3] == "–" and "never reached it" in row_260[4]  # a lower bound is not a value to permute
    two_mlp_seeds = {**learning, "mlp": metrics.learning_statistics(curves(6.0)[:2])}
    assert "with 3 and 2 seeds its smallest value is 0.10, so no claim" in claims_section(two_mlp_seeds, {})
    assert "collapsed" not in rows["varies less late in training"][4]
    collapsing = [{**c, "mean_return": np.where(samples > 5e6, 10.0, c["mean_return"])} for c in curves(0.0)[:2]]
    two_collapsed = {**learning, "mamba": metrics.learning_statistics([*collapsing, curves(0.0)[2]])}
    assert two_collapsed["mamba"]["collapsed"] == {"value": 2.0, "seeds": 3}
    late = [row for row in claims_section(two_collapsed, {}).splitlines() if "varies less late" in row][0]
    assert "2 of 3 Mamba seeds collapsed (see Collapses)" in late


def test_the_collapses_table_calls_a_run_that_ends_below_half_its_peak_collapsed():
    samples = np.arange(1, 201) * 50_000.0  # 10 M samples; the last 0.5 M is 10 iterations, the last 10 % is 20
    late_fall = np.where(np.arange(200) < 188, 100.0, 30.0)  # its last 10 % averages 58, its end is 30
    steady = np.full(200, 100.0)
    section = course_section(
        {
            "mamba_seed0": ({"env_samples": samples, "mean_return": late_fall}, {}, "done"),
            "mlp_seed0": ({"env_samples": samples[:100], "mean_return": steady[:100]}, {}, "training"),
        }
    )
    rows = {row.split(" | ")[0].removeprefix("| "): row.split(" | ") for row in section.splitlines() if "_seed" in row}
    assert rows["mamba_seed0"][2:5] == ["30.0 (30 %)", "58.0 (58 %)", "**collapsed**"]
    assert rows["mamba_seed0"][5] == "9.80 M"  # the first 0.5 M window below 50: 2 iterations at 100, 8 at 30
    assert rows["mlp_seed0 (in progress)"][2:6] == ["100.0 (100 %)", "100.0 (100 %)", "no", "–"]


def test_bench_study_compares_jobs_on_the_same_runs():
    tiny = ["--set", "runner.num_steps_per_env=8", "--set", "algorithm.num_mini_batches=2"]
    command = [sys.executable, str(ROOT / "scripts" / "bench_study.py"), "--preset", "paper", "--policy", "mlp"]
    command += ["--iterations", "4", "--warmup", "1", "--jobs", "1", "2", "--json", *tiny]
    result = subprocess.run(command, capture_output=True, text=True, timeout=600)
    assert result.returncode == 0, result.stderr[-3000:]
    rows = json.loads(result.stdout.strip().splitlines()[-1])
    assert [r["jobs"] for r in rows] == [1, 2] and all(r["runs"] == 2 and r["iterations"] == 4 for r in rows)
    assert rows[0]["end_to_end_gain"] == rows[0]["steady_gain"] == 1.0
    assert all(r["end_to_end_samples_per_s"] > 0 and r["steady_samples_per_s"] > 0 for r in rows)
    assert rows[0]["first_return_difference"] == [None, None] and rows[0]["iteration0_loss_rel_gap"] == 0.0
    # one thread instead of two changes float rounding at most: the first iteration's losses agree closely
    assert rows[1]["iteration0_loss_rel_gap"] < 1e-3


def test_torque_and_energy_claims_need_both_policies_walking():
    samples = np.arange(1, 201) * 1e5
    curves = [{"env_samples": samples, "mean_return": np.linspace(0.0, 250.0, 200) + d} for d in (-1.0, 0.0, 1.0)]
    learning = {g: metrics.learning_statistics(curves) for g in ("mamba", "mlp")}

    def member(j_per_m: float, fall_rate: float) -> dict:
        forward = {"torque": {"total": {"mean": j_per_m / 20}}, "energy": {"j_per_m": j_per_m}}
        return {"jvrc_forward": {**forward, "success": {"fall_rate": fall_rate}}}

    def energy_row(mamba_falls: float) -> list[str]:
        groups = {
            "mamba": [member(400.0 + d, mamba_falls if d == 0 else 0.0) for d in (-5.0, 0.0, 5.0)],
            "mlp": [member(560.0 + d, 0.0) for d in (-5.0, 0.0, 5.0)],
        }
        section = claims_section(learning, groups)
        return [row for row in section.splitlines() if "less energy" in row][0].split(" | ")

    walking = energy_row(0.04)
    assert walking[2].startswith("-160.00 [") and walking[4] == "holds |"
    falling = energy_row(0.86)  # one seed of three falls: the claim has its numbers but no verdict
    assert (
        falling[2].startswith("-160.00 [")
        and falling[4] == "not comparable (mamba's worst seed falls in 86 % of its forward episodes) |"
    )
