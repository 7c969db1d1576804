"""Each metric on hand-made arrays with known answers."""

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from envs.robot.spec import load_robot
from humam_legged.evaluation import metrics
from humam_legged.evaluation.metrics import percent_change

ROOT = Path(__file__).resolve().parent.parent


def test_constant_torque_and_velocity_give_the_exact_power_and_energy():
    steps, envs, dt = 1000, 3, 0.001
    torque = np.full((steps, envs, 12), 2.0)
    joint_vel = np.full((steps, envs, 12), 3.0)
    joint_vel[..., ::2] *= -1.0  # negative work costs as much as positive work
    power = metrics.mechanical_power(torque, joint_vel)
    np.testing.assert_allclose(power, 72.0)
    stats = metrics.energy_statistics(torque, joint_vel, dt, mass=62.4, distance=2.0)
    assert stats["power_w"] == pytest.approx(72.0)
    assert stats["power_w_per_kg"] == pytest.approx(72.0 / 62.4)
    assert stats["energy_j"] == pytest.approx(72.0 * steps * envs * dt)
    assert stats["j_per_m"] == pytest.approx(72.0 * steps * envs * dt / 2.0)
    assert stats["speed_m_per_s"] == pytest.approx(2.0 / (steps * envs * dt))
    assert stats["j_per_m"] == pytest.approx(stats["power_w"] / stats["speed_m_per_s"])
    assert np.isnan(metrics.energy_statistics(torque, joint_vel, dt, 62.4, distance=None)["j_per_m"])
    with pytest.raises(ValueError, match="same shape"):
        metrics.mechanical_power(torque, joint_vel[:10])


def test_pelvis_distance_sums_per_step_displacements():
    start = np.array([[[0.0, 0.0]], [[0.3, 0.4]], [[5.0, 5.0]]])  # (T=3, N=1, 2); the last step starts after a reset
    end = np.array([[[0.3, 0.4]], [[0.6, 0.8]], [[5.0, 5.1]]])
    assert metrics.pelvis_distance(start, end) == pytest.approx(0.5 + 0.5 + 0.1)


def test_torque_statistics_per_joint_and_total():
    t = np.zeros((4, 12))
    t[:, 0] = [10.0, -10.0, 10.0, -10.0]  # |τ| constant 10
    t[:, 3] = [0.0, 0.0, 40.0, -40.0]  # |τ| 0, 0, 40, 40: mean 20, std 20, peak 40
    joints = load_robot("jvrc1").leg_joints
    stats = metrics.torque_statistics(t, joints)
    assert stats["R_HIP_P"] == {"mean": 10.0, "std": 0.0, "peak": 10.0}
    assert stats["R_KNEE"] == pytest.approx({"mean": 20.0, "std": 20.0, "peak": 40.0})
    assert stats["total"] == pytest.approx({"mean": 30.0 / 12, "std": 20.0 / 12, "peak": 40.0})
    assert percent_change(90.0, 100.0) == pytest.approx(-10.0)


def test_reward_decomposition_means_each_term_and_sums_the_total():
    terms = np.tile(np.array([0.15, 0.1, 0.45, 0.05, 0.0, 0.05]), (10, 4, 1))
    terms[:5, :, 2] = 0.0  # step reward only half the time
    out = metrics.reward_decomposition(terms)
    assert out["step"] == pytest.approx(0.225)
    assert out["foot_force"] == pytest.approx(0.15)
    assert out["total"] == pytest.approx(0.15 + 0.1 + 0.225 + 0.05 + 0.05)


def test_episode_statistics_over_finished_and_unfinished_episodes():
    done = np.zeros((10, 2), dtype=bool)
    terminated = np.zeros_like(done)
    reached = np.zeros_like(done)
    done[9, 0] = True  # env 0: one full episode (time-out) with 3 targets
    reached[[2, 5, 8], 0] = True
    done[3, 1] = terminated[3, 1] = True  # env 1: falls at step 3 after 1 target, then an unfinished episode
    reached[[1, 6], 1] = True  # the second target is in the unfinished episode
    out = metrics.episode_statistics(done, terminated, reached)
    # 3 started episodes (1 unfinished), 1 fall; targets over the 2 finished episodes: (3 + 1) / 2; lengths 10, 4
    assert out == {
        "episodes": 2.0,
        "unfinished": 1.0,
        "falls": 1.0,
        "fall_rate": 1 / 3,
        "targets_per_episode": 2.0,
        "episode_length": 7.0,
    }
    # at a pace of one target after 2 steps, then one per 3 steps: 10 steps allow 1 + 3, 4 steps allow 1 + 1
    plan_len = np.full_like(done, 20, dtype=np.int64)
    paced = metrics.episode_statistics(done, terminated, reached, plan_len, metrics.StepPace(swing=0, half=3, hold=2))
    assert paced["reachable_per_episode"] == 3.0
    assert paced["reached_fraction"] == pytest.approx(4 / 6)


def test_step_pace_of_the_gait_clock():
    # 88-step cycle: target 0 after the 30-step hold, target k >= 1 lands at 30 + 44 (k - 1) and is held 30 steps
    pace = metrics.StepPace(swing=30, half=44, hold=30)
    assert pace.reachable(np.array([29, 30, 59, 60, 103, 104, 400]), np.full(7, 20)).tolist() == [0, 1, 1, 2, 2, 3, 9]
    assert pace.reachable(np.array([400, 400, 1200]), np.array([5, 1, 20])).tolist() == [4, 0, 19]


def test_samples_to_threshold_on_a_synthetic_curve():
    samples = np.arange(1, 101) * 100_000.0  # 0.1 M per iteration
    returns = samples / 30_000.0  # crosses 240 at 7.2 M, 260 at 7.8 M
    returns[:3] = np.nan  # no finished episode yet
    assert metrics.samples_to_threshold(samples, returns, 240.0) == pytest.approx(7.2e6)
    assert metrics.samples_to_threshold(samples, returns, 260.0) == pytest.approx(7.8e6)
    assert np.isnan(metrics.samples_to_threshold(samples, returns, 1e9))


def test_learning_statistics_across_seeds():
    samples = np.arange(1, 101) * 1000.0
    base = np.linspace(0.0, 300.0, 100)
    curves = [{"env_samples": samples, "mean_return": base + d} for d in (-5.0, 5.0)]
    out = metrics.learning_statistics(curves, thresholds=(240.0,))
    assert out["curve_deviation"]["value"] == pytest.approx(np.sqrt(50.0))  # sample std of ±5 at every iteration
    assert out["peak"]["values"] == pytest.approx([295.0, 305.0])
    assert out["peak"]["mean"] == pytest.approx(300.0)
    assert out["peak"]["std"] == pytest.approx(np.sqrt(50.0))
    last10 = base[-10:]
    assert out["final"]["mean"] == pytest.approx(last10.mean())
    assert out["late_variance"]["mean"] == pytest.approx(last10.var())
    crossing = [samples[np.flatnonzero(base + d >= 240.0)[0]] for d in (-5.0, 5.0)]
    assert out["samples_to_240"]["values"] == pytest.approx(crossing)
    assert out["samples_to_240"]["count"] == 2


def test_training_course_finds_a_collapse_where_the_smoothed_return_fell_below_half_its_peak():
    samples = np.arange(1, 201) * 50_000.0  # 0.05 M per iteration: a 0.5 M window is 10 iterations
    rises = np.minimum(samples / 10_000.0, 100.0)  # 100 from 1 M on
    returns = np.where(samples <= 3e6, rises, 10.0)  # falls at once to 10 after 3 M
    returns[::7] += 40.0  # lucky iterations: no peak of their own after smoothing
    length = np.where(samples <= 3e6, 300.0, 40.0)
    surrogate = np.where(samples <= 3e6, -0.01, 0.2)
    curve = {"env_samples": samples, "mean_return": returns, "mean_episode_length": length, "Loss/surrogate": surrogate}
    c = metrics.training_course(curve)
    assert (
        c["collapsed"] and c["final"] == pytest.approx(returns[-20:].mean()) and 10.0 <= c["end"] <= 18.0
    )  # 10, plus at most 2 lucky
    assert 100.0 < c["peak"] <= 108.0 and 1e6 <= c["peak_samples"] <= 3e6  # 100, plus at most 2 lucky ones in 10
    assert c["retained"] == pytest.approx(c["final"] / c["peak"])
    # the trailing mean drops below half the peak once six or seven of its ten iterations are past 3 M
    assert 3.3e6 <= c["fell_at_samples"] <= 3.35e6
    assert c["episode_length_at_peak"] == pytest.approx(300.0) and c["episode_length_final"] == pytest.approx(40.0)
    assert c["surrogate_to_peak"] == pytest.approx(-0.01) and c["surrogate_after_peak"] > 0.1

    steady = metrics.training_course({"env_samples": samples, "mean_return": rises})
    assert not steady["collapsed"] and np.isnan(steady["fell_at_samples"]) and steady["final"] == pytest.approx(100.0)
    assert np.isnan(steady["surrogate_to_peak"]) and np.isnan(steady["episode_length_final"])
    with pytest.raises(ValueError, match="drop must be in"):
        metrics.training_course(curve, drop=1.5)


def test_a_run_that_falls_inside_its_final_tenth_has_collapsed_and_one_that_came_back_has_not():
    samples = np.arange(1, 201) * 50_000.0  # 0.05 M per iteration: 20 iterations are the final 10 %, 10 a window
    late_fall = np.where(np.arange(200) < 188, 100.0, 30.0)  # the last 12 iterations, 0.6 M samples, at 30
    c = metrics.training_course({"env_samples": samples, "mean_return": late_fall})
    # final (8 * 100 + 12 * 30) / 20 = 58 is above half the peak; the end (30) is below it
    assert c["final"] == pytest.approx(58.0) and c["end"] == pytest.approx(30.0) and c["collapsed"]
    # a window of 3 at 100 and 7 at 30 averages 51; the next, 2 at 100 and 8 at 30, 44
    assert c["fell_at_samples"] == pytest.approx(samples[188 + 7])

    dip = np.where((np.arange(200) >= 100) & (np.arange(200) < 130), 10.0, 100.0)  # down for 1.5 M, then back
    back = metrics.training_course({"env_samples": samples, "mean_return": dip})
    assert np.isfinite(back["fell_at_samples"]) and back["end"] == pytest.approx(100.0) and not back["collapsed"]


def test_window_means_average_the_window_ending_at_each_mark():
    samples = np.arange(1, 41) * 250_000.0  # 0.25 M per iteration, up to 10 M
    curve = {"env_samples": samples, "mean_return": samples / 1e5, "Loss/surrogate": np.full(40, 0.01)}
    curve["mean_return"][0] = np.nan  # no finished episode yet
    means = metrics.window_means(curve, np.array([0.25e6, 1e6, 10e6, 12e6]), 0.5e6)
    # (0.75, 1.0] M holds the iterations at 0.75 and 1.0 M: returns 7.5 and 10
    assert np.isnan(means[0]) and means[1] == pytest.approx(8.75) and means[2] == pytest.approx(98.75)
    assert np.isnan(means[3])  # not reached yet
    assert np.isnan(metrics.window_means(curve, np.array([1e6]), 0.5e6, "Loss/value")).all()


def test_plot_progress_table_gives_each_run_its_window_means(tmp_path):
    run = tmp_path / "run"
    run.mkdir()
    rows = ["iteration,env_samples,mean_return,Loss/surrogate,kl"]
    rows += [f"{i},{(i + 1) * 100_000},{10.0 * (i + 1)},-0.002,{0.001 * i}" for i in range(30)]  # 0.1 M each
    (run / "progress.csv").write_text("\n".join(rows) + "\n")
    script = [sys.executable, str(ROOT / "scripts" / "plot_progress.py")]
    out = subprocess.run([*script, str(run), "--table", "1", "3", "4"], capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    # (0.5, 1.0] M: iterations 5..9, returns 60..100
    assert f"| {run} | 80 (-0.002; KL 0.0070) | 280 (-0.002; KL 0.0270) | – |" in out.stdout
    missing = subprocess.run([*script, str(tmp_path / "nothing"), "--table", "1"], capture_output=True, text=True)
    assert missing.returncode == 2 and "no such progress file" in missing.stderr
    neither = subprocess.run([*script, str(run)], capture_output=True, text=True)
    assert neither.returncode == 2 and "give --output" in neither.stderr


def test_bootstrap_ci_brackets_the_mean_and_needs_two_values():
    values = np.array([1.0, 2.0, 3.0, 4.0, 5.0])
    low, high = metrics.bootstrap_ci(values)
    assert low < values.mean() < high
    assert low >= 1.0 and high <= 5.0
    assert all(np.isnan(metrics.bootstrap_ci(np.array([1.0, np.nan]))))


def test_permutation_p_value_counts_every_split_of_small_groups():
    assert metrics.permutation_p_value([0.0, 1.0], [2.0, 3.0]) == pytest.approx(2 / 6)  # |diff| 2 in 2 of 6 splits
    assert metrics.permutation_p_value([0.0, 2.0], [1.0, 3.0]) == pytest.approx(4 / 6)
    assert metrics.permutation_p_value([6.5, 8.3, 7.2], [5.7, 6.0, 5.8]) == pytest.approx(0.1)  # the floor for 3 v 3
    assert metrics.permutation_p_value([0.0, 1.0, 2.0], [10.0, 11.0]) == pytest.approx(1 / 10)  # no mirror split
    assert metrics.permutation_p_value([1.0, 2.0, 3.0], [3.0, 2.0, 1.0]) == 1.0
    assert np.isnan(metrics.permutation_p_value([1.0, np.nan], [2.0, 3.0]))


def test_permutation_p_value_samples_splits_of_large_groups():
    rng = np.random.default_rng(3)
    a, b = rng.normal(0.0, 1.0, 6), rng.normal(1.0, 1.0, 6)  # 924 splits
    exact = metrics.permutation_p_value(a, b)
    sampled = metrics.permutation_p_value(a, b, max_splits=4000)
    assert 0.0 < exact < 1.0 and sampled == pytest.approx(exact, abs=0.03)
    assert metrics.permutation_p_value([0.0, 0.1, 0.2], [5.0, 5.1, 5.2], max_splits=4) >= 1 / 5  # counts itself


def test_progress_reader_rows_and_columns(tmp_path):
    path = tmp_path / "progress.csv"
    assert metrics.read_progress_rows(path) == []
    with pytest.raises(FileNotFoundError, match="progress.csv"):
        metrics.read_progress(path)
    path.write_text("iteration,env_samples,mean_return,Reward/step\n0,4096,,nan\n1,8192,12.5,0.25\n")
    assert metrics.read_progress_rows(path)[0] == {"iteration": "0", "env_samples": "4096", "mean_return": "",
                                                   "Reward/step": "nan"}  # fmt: skip
    cols = metrics.read_progress(path)
    np.testing.assert_array_equal(cols["env_samples"], [4096.0, 8192.0])
    np.testing.assert_array_equal(cols["mean_return"], [np.nan, 12.5])
    np.testing.assert_array_equal(cols["Reward/step"], [np.nan, 0.25])
    (tmp_path / "other.csv").write_text("a,b\n1,2\n")
    with pytest.raises(ValueError, match="not a training progress file"):
        metrics.read_progress(tmp_path / "other.csv")
