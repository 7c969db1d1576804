"""One episode sampler for the env's resets and for replay: curved episodes walk their planned path."""

import csv
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import torch
from tiny import TINY

import envs
from envs.robot.spec import RobotSpecError, load_robot
from envs.task.episodes import EpisodeSampler
from envs.task.footsteps import MODE_IDS, to_world
from envs.task.plans import arc_plans, load_plans, save_text_plans
from humam_legged.rl.progress import PROGRESS_FIELDS
from humam_legged.rl.training import train

ROOT = Path(__file__).resolve().parent.parent
JVRC = load_robot("jvrc1")
CLEAN = {"domain_rand": {"enabled": False}}


def test_a_curved_episode_walks_a_plan_of_the_plan_set():
    cfg = envs.make_config("jvrc_curved")
    drawn = EpisodeSampler(cfg).draw(np.random.default_rng(3), 16)
    plans = load_plans(JVRC.plan_file("curved"))
    assert np.all(drawn.mode == MODE_IDS["curved"])
    for row in range(16):
        plan = drawn.plans[row, : drawn.lengths[row]]
        matches = [p for p in plans if len(p) == len(plan) and np.allclose(p, plan)]
        assert matches, f"episode {row} walks no plan of the set"
        # the plan's first entry is the stance foot: the other foot swings first (phase 0 = right swing)
        assert (drawn.phase[row] == 0) == (plan[0, 1] > 0)
        assert np.linalg.norm(plan[-1, :2]) > 1.0  # a real path, not a target between the feet


def test_the_env_resets_to_the_episodes_the_sampler_draws():
    env = envs.make("jvrc_mixed", 32, seed=5, **CLEAN)
    drawn = EpisodeSampler(env.cfg).draw(np.random.default_rng(5), 32)
    np.testing.assert_array_equal(env.mode, drawn.mode)
    np.testing.assert_array_equal(env.phase, drawn.phase)
    np.testing.assert_array_equal(env.plan_len, drawn.lengths)
    origin = env.stance_soles[:, :, :2].mean(axis=1)
    np.testing.assert_allclose(env.plans, to_world(drawn.plans, origin, np.zeros(32)))
    assert {MODE_IDS[m] for m in ("forward", "backward", "lateral", "curved")} <= set(env.mode.tolist())


def test_play_replays_the_episode_the_sampler_draws_on_curved(tmp_path):
    onnx_path = ROOT / "resources" / "policies" / "mamba" / "policy.onnx"
    script = [sys.executable, str(ROOT / "scripts" / "play.py"), "--onnx", str(onnx_path), "--task", "jvrc_curved"]
    result = subprocess.run(
        [*script, "--seed", "4", "--steps", "3", "--out-dir", str(tmp_path)], capture_output=True, text=True
    )
    assert result.returncode == 0, result.stderr
    assert "episode 0 [curved]" in result.stdout
    drawn = EpisodeSampler(envs.make_config("jvrc_curved")).draw(np.random.default_rng(4), 1)
    seen = np.load(tmp_path / "trace_0.npz")["targets"][0]  # (2, 4) world targets 1 and 2 at the first step
    start = envs.make("jvrc_curved", 1, **CLEAN).stance_soles[:, :, :2].mean(axis=1)  # the keyframe's soles
    expected = to_world(drawn.plans[:, :2], start, np.zeros(1))[0]
    np.testing.assert_allclose(seen, expected, atol=1e-9)


def test_text_plans_round_trip_and_arcs_turn_as_asked(tmp_path):
    plans = arc_plans([(0.5, 0.5), (-0.5, 0.5)], JVRC, num_steps=10)
    path = tmp_path / "arcs.txt"
    save_text_plans(plans, path, header="two plans")
    loaded = load_plans(path)
    assert len(loaded) == 2
    np.testing.assert_allclose(loaded[0], plans[0], atol=1e-4)
    # heading = curvature x arc length: 9 steps of 0.25 m at 0.5/m; the S-curve turns right, then back
    assert abs(loaded[0][-1, 3] - 9 * 0.25 * 0.5) < 1e-3
    assert loaded[1][5, 3] < 0 and abs(loaded[1][-1, 3] - (-5 + 4) * 0.25 * 0.5) < 1e-3
    assert loaded[0][0, 1] < 0 < loaded[1][0, 1]  # right, then left stance foot


def test_episode_windows_keep_per_mode_returns_lengths_and_targets():
    env = envs.make("jvrc_mixed", 24, seed=1, episode_length=6, **CLEAN)
    for _ in range(5):
        env.step(torch.zeros(24, 12))
    modes, sums = env.mode.copy(), env.term_sums.sum(axis=1)  # the last step adds the 6th reward
    _, reward, done, extras = env.step(torch.zeros(24, 12))
    assert done.all()
    windows = env.episode_windows.windows
    np.testing.assert_allclose(list(windows["Episodes/return"]), sums + reward.numpy(), rtol=1e-5)
    for name, mode_id in MODE_IDS.items():
        sel = modes == mode_id
        if not sel.any():
            assert not windows[f"Mode/{name}/return"]
            continue
        np.testing.assert_allclose(list(windows[f"Mode/{name}/return"]), (sums + reward.numpy())[sel], rtol=1e-5)
        np.testing.assert_array_equal(list(windows[f"Mode/{name}/episode_length"]), 6.0)
        assert len(windows[f"Mode/{name}/targets_reached"]) == int(sel.sum())
        assert env.episode_windows.means()[f"Mode/{name}/return"] == pytest.approx(
            np.mean((sums + reward.numpy())[sel])
        )


def test_training_on_the_mixture_logs_every_mode_in_progress_csv(tmp_path):
    overrides = {**TINY, "runner.max_iterations": 2, "runner.num_envs": 32, "env.episode_length": 8}
    train("jvrc_mixed", "mlp", "fast", overrides=overrides, run_dir=tmp_path)
    rows = list(csv.DictReader((tmp_path / "progress.csv").open()))
    assert list(rows[0]) == PROGRESS_FIELDS
    last = rows[-1]
    for mode in ("forward", "backward", "lateral", "curved"):
        length = float(last[f"Mode/{mode}/episode_length"])  # starts are staggered, and some fall
        assert 1.0 <= length <= 8.0
        assert 0.0 < float(last[f"Mode/{mode}/return"]) <= 0.9 * length
    assert float(last["Mode/forward/return"]) != float(last["Mode/backward/return"])


def test_held_out_plans_are_not_training_plans_and_bad_plan_files_name_themselves(tmp_path):
    training = load_plans(JVRC.plan_file("curved"))
    for path in (JVRC.plan_file("heldout"), JVRC.plan_file("arcs")):
        for plan in load_plans(path):
            assert not any(len(p) == len(plan) and np.allclose(p, plan, atol=1e-3) for p in training), path
    bare = tmp_path / "robot.yaml"  # a robot whose spec names no plans: the curved task says how to make them
    text = (ROOT / "resources" / "robots" / "jvrc1" / "robot.yaml").read_text()
    bare.write_text(text[: text.index("plans:")].replace("mjcf: jvrc1.xml", f"mjcf: {JVRC.mjcf}"))
    with pytest.raises(RobotSpecError, match=r"no curved footstep plans .*make_plans.py --robot jvrc1 --role curved"):
        envs.make("jvrc_curved", 1, sim={"robot": str(bare)})
    junk = tmp_path / "junk.npz"
    junk.write_bytes(np.random.default_rng(0).bytes(2000))
    try:
        load_plans(junk)
    except ValueError as err:
        assert str(junk) in str(err) and "not a zip archive" in str(err) and "pickle" not in str(err)
    else:
        raise AssertionError("random bytes loaded as a plan set")
