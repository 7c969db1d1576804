"""Acceptance checks on the shipped Mamba policy (real ONNX session, real env), at a small scale."""

from pathlib import Path

import numpy as np

from humam_legged.evaluation.acceptance import PLAN_END_STEPS, PLAN_END_TASKS, acceptance_report, run_checks

ROOT = Path(__file__).resolve().parent.parent


def test_checks_follow_the_measured_results_and_their_bounds():
    checks, results = run_checks(ROOT / "resources" / "policies" / "mamba" / "policy.onnx", steps=400, num_envs=1)
    assert {c.group for c in checks} == {"nominal", "randomized", "unseen plans", f"plan end ({PLAN_END_STEPS} steps)"}
    by_key = {(c.group, c.task, c.criterion): c for c in checks}
    for task, r in results["nominal"].items():
        falls = by_key[("nominal", task, "falls")]
        assert falls.value == r["success"]["falls"] and falls.passed == (r["success"]["falls"] == 0)
    standing = by_key[("nominal", "jvrc_standing", "episode length")]
    assert standing.passed == (standing.value >= 398)
    for task in PLAN_END_TASKS:
        s = results["plan_end"][task]["success"]
        # one env, 1,200 steps: one full-length episode, or a fall and an unfinished one after it
        assert s["episodes"] >= 1 and (s["falls"] > 0 or s["episode_length"] == PLAN_END_STEPS)
    for c in checks:
        assert isinstance(c.passed, bool) and (np.isfinite(c.value) or not c.passed)
    report = acceptance_report("mamba", checks, results, "pytest")
    assert f"{sum(c.passed for c in checks)} of {len(checks)} criteria met" in report
    assert report.count("\n| ") >= len(checks) + 5 * 4


def test_the_shipped_policy_stands_at_the_end_of_a_20_step_plan():
    import envs
    from envs.task.episodes import EpisodeSampler
    from humam_legged.policy.deploy import OnnxPolicy, rollout

    policy = OnnxPolicy(str(ROOT / "resources" / "policies" / "mamba" / "policy.onnx"))
    drawn = EpisodeSampler(envs.make_config("jvrc_forward")).draw(np.random.default_rng(0), 1)
    plan = drawn.plans[0, : drawn.lengths[0]]
    assert len(plan) == 20
    trace = rollout(policy, plan, phase=int(drawn.phase[0]), steps=PLAN_END_STEPS)
    assert not trace.fell and len(trace.reward) == PLAN_END_STEPS
    assert trace.targets_reached == 19  # every target but the last, which never advances
    # after the last target the robot stays at the end of its plan (it may step in place, it does not walk on)
    last = np.flatnonzero(np.all(np.isclose(trace.targets[:, 0], trace.targets[-1, 0]), axis=1))[0]
    end = trace.targets[-1, :, :2].mean(axis=0)  # targets 1 and 2 are both the last footstep by then
    gap = np.linalg.norm(trace.qpos[last:, :2] - end, axis=1)  # m, pelvis to the last footstep pair's middle
    # the shipped robust Mamba is 0.39 m behind when the last target appears, 0.03 m 2 s later, then steps in place
    assert len(gap) > 300 and gap[80:].max() < 0.3 and gap[-1] < 0.2
