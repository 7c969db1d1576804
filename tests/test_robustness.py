"""Robustness sweeps: the disturbances reach the physics, a push makes the shipped policy fall, the limits and
the report are read off the points, the deployment checks follow their points, and bad arguments get one-line
errors."""

import subprocess
import sys
from pathlib import Path

import mujoco
import numpy as np
import pytest
from in_process import refusal

from envs.config import SimConfig
from envs.robot.model import load_model
from envs.robot.spec import load_robot
from humam_legged.evaluation import deployment
from humam_legged.evaluation.deployment import points_to
from humam_legged.evaluation.evaluate import OnnxActor
from humam_legged.evaluation.robustness import (
    SWEEPS,
    limits,
    model_file,
    read_rows,
    run_point,
    stance_slips,
    touchdown_slides,
    write_report,
)
from humam_legged.evaluation.sim2sim import scale_link_masses

JVRC = load_robot("jvrc1")
KP = JVRC.kp

ROOT = Path(__file__).resolve().parent.parent
MAMBA = ROOT / "resources" / "policies" / "mamba" / "policy.onnx"


def compiled(name: str, value: float, tmp_path: Path) -> mujoco.MjModel:
    path, keep = model_file(name, value, tmp_path, JVRC)
    return load_model(SimConfig(model_file=path, keep_actuators=keep))


def test_model_side_disturbances_reach_the_compiled_model(tmp_path):
    nominal = compiled("friction", 1.0, tmp_path)
    slippery = compiled("friction", 0.2, tmp_path)
    for geom in ("floor", "R_FOOT", "L_FOOT"):
        assert slippery.geom(geom).friction[0] == pytest.approx(0.2)
        assert nominal.geom(geom).friction[0] == pytest.approx(1.0)
    assert compiled("payload_kg", 20, tmp_path).body_subtreemass[1] == pytest.approx(62.4 + 20)
    heavy = compiled("mass_scale", 1.2, tmp_path)
    assert heavy.body_subtreemass[1] == pytest.approx(62.4 * 1.2)
    np.testing.assert_allclose(heavy.body_inertia, 1.2 * nominal.body_inertia, rtol=1e-5)  # the MJCF has 6 digits
    np.testing.assert_allclose(compiled("gain_scale", 0.5, tmp_path).actuator_gainprm[:, 0], 0.5 * KP)


def test_mass_scaling_scales_a_full_inertia_too():
    xml = """<mujoco><worldbody><body name="link"><freejoint/><geom size="0.1"/>
    <inertial pos="0 0 0" mass="2" fullinertia="0.3 0.25 0.2 0.02 0 0"/></body></worldbody></mujoco>"""
    models = []
    for factor in (1.0, 1.3):
        spec = mujoco.MjSpec.from_string(xml)
        scale_link_masses(spec, factor)
        models.append(spec.compile())
    assert models[1].body_mass[1] == pytest.approx(2.6)
    np.testing.assert_allclose(models[1].body_inertia[1], 1.3 * models[0].body_inertia[1], rtol=1e-12)
    assert models[0].body_inertia[1].max() > 0.3  # the off-diagonal term is in: its principal axes are rotated


def test_a_hard_push_makes_the_shipped_policy_fall_where_none_does_not(tmp_path):
    actor = OnnxActor(MAMBA)
    cfg = actor.env_config("jvrc_forward")
    calm = run_point(actor, cfg, "push_side", 0.0, 4, 0, tmp_path)
    shoved = run_point(actor, cfg, "push_side", 60.0, 4, 0, tmp_path)
    assert calm["fall_rate"] == 0.0 and calm["success_rate"] >= 0.75
    assert shoved["fall_rate"] >= 0.75 and shoved["success_rate"] <= 0.25
    late = run_point(actor, cfg, "latency_ms", 40.0, 4, 0, tmp_path)  # the shipped policies fall at 25 ms
    assert late["fall_rate"] >= 0.75 and late["success_rate"] <= 0.25


def test_touchdown_slides_sum_each_soles_travel_after_it_lands():
    steps, n = 12, 2
    loaded = np.zeros((steps, n, 2), dtype=bool)
    sole = np.zeros((steps, n, 2, 2))
    in_episode = np.ones((steps, n), dtype=bool)
    loaded[2:, 0, 0] = True  # env 0's right foot lands after step 2 and slides 3 cm, 4 cm, 0 then 5 cm a step
    sole[3:, 0, 0, 0] = np.cumsum([0.03, 0.04, 0.0, 0.05] + [0.0] * 5)
    loaded[:, 0, 1] = True  # its left foot is down from the start: no landing
    loaded[9:, 1, 0] = True  # env 1 lands too late for a full window ...
    loaded[4:, 1, 1] = True  # ... and after its episode ended: neither counts
    in_episode[6:, 1] = False
    distance, env, step = touchdown_slides(loaded, sole, in_episode)
    np.testing.assert_allclose(distance, [0.07])
    assert env.tolist() == [0] and step.tolist() == [2]
    loaded[4, 0, 0] = False  # lifted for step 4 and landed again after step 5: a second landing
    distance, env, step = touchdown_slides(loaded, sole, in_episode)
    np.testing.assert_allclose(distance, [0.07, 0.05])
    assert step.tolist() == [2, 5]


def test_stance_slips_are_the_loaded_steps_a_sole_travels_more_than_a_centimetre():
    steps = 6
    load = np.zeros((steps, 1, 2))
    load[:, 0, 0] = [0.2, 0.5, 0.5, 0.5, 0.5, 0.5]  # in stance from step 1 on: steps 2 to 4 count
    load[:, 0, 1] = 1.0  # the other foot is loaded throughout, until the episode ends after step 4
    sole = np.zeros((steps, 1, 2, 2))
    sole[:, 0, 0, 0] = [0.0, 0.1, 0.105, 0.125, 0.13, 0.13]  # 0.5 cm, 2 cm, 0.5 cm, 0
    sole[:, 0, 1, 1] = [0.0, 0.0, 0.02, 0.02, 0.02, 0.5]  # 2 cm over step 2; the jump after the end does not count
    in_episode = np.array([[True]] * 5 + [[False]])
    slipped, env, step = stance_slips(load, sole, in_episode)
    pairs = sorted(zip(step.tolist(), slipped.tolist(), strict=True))
    assert pairs == [(1, False), (2, False), (2, True), (3, False), (3, True), (4, False), (4, False)]
    assert env.tolist() == [0] * 7


def test_low_friction_makes_the_shipped_policys_feet_slide(tmp_path):
    actor = OnnxActor(MAMBA)
    cfg = actor.env_config("jvrc_forward")
    grip = run_point(actor, cfg, "friction", 1.0, 4, 0, tmp_path)
    ice = run_point(actor, cfg, "friction", 0.2, 4, 0, tmp_path)
    assert grip["touchdowns_per_episode"] > 20  # two steps a gait cycle, 10 s: about 30 landings
    assert ice["slid_share"] > 1.5 * grip["slid_share"]


def test_limits_and_report_are_read_off_the_points(tmp_path):
    rows = []
    for value, rate in zip(SWEEPS["push_side"].values, (1, 1, 0.95, 0.9, 0.5, 1.0, 0), strict=True):
        rows.append({"policy": "a", "disturbance": "push_side", "value": float(value), "episodes": 20.0,
                     "success_rate": rate, "fall_rate": 1 - rate, "targets_per_episode": 8.0,
                     "reached_fraction": 1.0})  # fmt: skip
    for value in SWEEPS["friction"].values:  # harder downwards; 0.3 and below fail
        rows.append({"policy": "a", "disturbance": "friction", "value": float(value), "episodes": 20.0,
                     "success_rate": 1.0 if value > 0.3 else 0.2, "fall_rate": 0.0, "targets_per_episode": 8.0,
                     "reached_fraction": 1.0})  # fmt: skip
    survived = limits(rows)
    assert survived[("a", "push_side")] == 30.0  # 40 fails; the 1.0 at 50 after it does not count
    assert survived[("a", "friction")] == 0.4
    report = write_report(tmp_path, rows, "jvrc_forward", 20, "python scripts/evaluate.py ... --sweep").read_text()
    assert "| impulse on the pelvis from the side (N·s) | 30 |" in report
    assert (tmp_path / "robustness_friction.png").stat().st_size > 0 and (tmp_path / "robustness.csv").is_file()


def test_an_earlier_sweep_is_read_back_and_drawn_beside_a_new_one(tmp_path):
    def rows(policy, rate):
        return [{"policy": policy, "disturbance": "push_side", "value": float(v), "episodes": 20.0,
                 "success_rate": rate, "fall_rate": 1 - rate, "targets_per_episode": 8.0, "reached_fraction": 1.0}
                for v in SWEEPS["push_side"].values]  # fmt: skip

    write_report(tmp_path / "old", rows("old", 0.5), "jvrc_forward", 20, "earlier")
    earlier = read_rows(tmp_path / "old" / "robustness.csv", "jvrc_forward", 20, ["push_side"])
    assert [{k: v for k, v in r.items() if k != "task"} for r in earlier] == rows("old", 0.5)
    with pytest.raises(ValueError, match="is a sweep of jvrc_forward with 20 episodes per point, not of jvrc_curved"):
        read_rows(tmp_path / "old" / "robustness.csv", "jvrc_curved", 20, ["push_side"])
    with pytest.raises(ValueError, match="has no friction point at 0.1 for old"):
        read_rows(tmp_path / "old" / "robustness.csv", "jvrc_forward", 20, ["push_side", "friction"])
    report = write_report(tmp_path / "new", earlier + rows("new", 1.0), "jvrc_forward", 20, "now", ("old",))
    assert "| impulse on the pelvis from the side (N·s) | none | 60 |" in report.read_text()


def test_bad_sweep_arguments_get_one_line_errors(tmp_path):
    command = [sys.executable, str(ROOT / "scripts" / "evaluate.py"), str(MAMBA), "--output", str(tmp_path)]
    for extra, message in ((["--sweep", "earthquake"], "unknown disturbance 'earthquake'"),
                           (["--sweep", "--sweep-episodes", "0"], "--sweep-episodes must be >= 1"),
                           (["--sweep", "--sweep-task", "jvrc_moon"], "unknown task 'jvrc_moon'"),
                           (["--tasks", "jvrc_forward", "--steps", "8", "--num-envs", "1", "--set",
                             "domain_rand.gusts=3"], "gusts")):  # fmt: skip
        result = subprocess.run([*command, *extra], capture_output=True, text=True, timeout=300)
        assert result.returncode == 2 and message in result.stderr, result.stderr
        assert len(result.stderr.strip().splitlines()) == 1


def test_deployment_goals_run_the_sweep_points_up_to_each_goal():
    assert points_to("latency_ms", 20.0) == [0.0, 5.0, 10.0, 15.0, 20.0]
    assert points_to("friction", 0.3) == [1.0, 0.6, 0.4, 0.3]  # harder downwards: from the nominal 1.0
    assert points_to("push_side", 25.0) == [0.0, 10.0, 20.0, 25.0]  # a goal between grid points is measured too
    with pytest.raises(ValueError, match="goal 1.5 of friction is easier than its nominal value 1"):
        points_to("friction", 1.5)


def test_deployment_checks_follow_the_measured_points_and_bounds(tmp_path):
    checks, results = deployment.run_checks(
        MAMBA, episodes=1, randomized_episodes=1, goals={"latency_ms": 40.0}, tasks=("jvrc_forward",), log=print
    )
    [latency] = [c for c in checks if c.group == "disturbance"]
    curve = results["disturbances"][("jvrc_forward", "latency_ms")]
    rates = [p["success_rate"] for _, p in curve]
    assert [v for v, _ in curve] == points_to("latency_ms", 40.0)[: len(curve)]
    assert latency.value == min(rates) and latency.passed == (min(rates) >= 0.9)
    assert all(rate >= 0.9 for rate in rates[:-1])  # measuring stops at the first point that misses
    if not latency.passed:  # that point is what run_point gives there
        value, point = curve[-1]
        actor = OnnxActor(MAMBA)
        again = run_point(actor, actor.env_config("jvrc_forward"), "latency_ms", value, 1, 0, tmp_path)
        np.testing.assert_equal(again, point)  # NaN where no foot landed
    randomized = {c.task: c for c in checks if c.group == "randomized" and c.criterion == "fall rate"}
    assert set(randomized) == set(results["randomized"])
    for task, check in randomized.items():
        assert check.value == results["randomized"][task]["success"]["fall_rate"]
        assert check.passed == (check.value <= deployment.MAX_FALL_RATE)
    report = deployment.deployment_report("mamba", checks, results, "pytest")
    assert f"{sum(c.passed for c in checks)} of {len(checks)} goals met" in report
    assert "| jvrc_forward | latency_ms | 0: " in report and "% slid" in report
    assert "Each point up to the goal: 1 episodes" in report


def test_bad_deployment_arguments_get_one_line_errors(tmp_path, capsys):
    cases = (
        (["--deployment", "--randomized-episodes", "0"], "--randomized-episodes must be >= 1"),
        (["--deployment", "--sweep"], "--sweep and --deployment are two reports"),
        (["--deployment", "--latency-ms", "20"], "--latency-ms applies to the evaluation"),
        (["--sweep-with", "x.csv"], "--sweep-with draws earlier sweeps beside a new one: it needs --sweep"),
        (["--sweep", "--sweep-with", str(tmp_path / "x.csv")], "sweep file not found"),
    )
    for extra, message in cases:  # in this process: the checks come before any rollout
        assert message in refusal("evaluate", [MAMBA, "--output", tmp_path, *extra], capsys)
