"""Footstep planner, plan sets (ours and the text format), and curved walking in the env."""

import dataclasses
import hashlib

import numpy as np
import pytest
import torch

import envs
from envs.robot.spec import load_robot
from envs.task.planner import Grid, Lattice, PlannerConfig, goal_feet, plan, step_is_feasible
from envs.task.plans import load_plan_set, load_plans, load_text_plans, save_plan_set

JVRC = load_robot("jvrc1")
CONFIG = PlannerConfig.for_robot(JVRC)
DEFAULT_PLANS = JVRC.plan_file("curved")


def grid_of(boxes):
    grid = Grid.empty()
    for cx, cy, length, width, yaw in boxes:
        grid.add_box((cx, cy), (length, width), yaw)
    return grid


def check_plan(steps, goal, grid):
    """Alternating feet, every step feasible and collision-free, ends side by side at the goal."""
    sides = [np.sign(steps[0, 1]) or -1.0]
    for _ in range(len(steps) - 1):
        sides.append(-sides[-1])
    assert sides[1] == np.sign(steps[1, 1])  # the two standing feet come first
    for i in range(2, len(steps)):
        prev, cur = steps[i - 1][[0, 1, 3]], steps[i][[0, 1, 3]]
        assert step_is_feasible(prev, cur, sides[i - 1], CONFIG, grid), i
    feet = goal_feet(goal, JVRC.stance_half_width)
    np.testing.assert_allclose(steps[-1][[0, 1, 3]], feet[sides[-1]], atol=1e-9)
    np.testing.assert_allclose(steps[-2][[0, 1, 3]], feet[sides[-2]], atol=1e-9)


@pytest.fixture(scope="module")
def shipped():
    return load_plan_set(DEFAULT_PLANS)


def test_shipped_plan_set_has_1000_feasible_collision_free_plans(shipped):
    assert len(shipped) == 1000
    for i in range(len(shipped)):
        check_plan(shipped.plan(i), shipped.goals[i], grid_of(shipped.boxes(i)))


def test_shipped_plans_cover_left_and_right_turns_and_distances(shipped):
    headings = shipped.goals[:, 2]
    distances = np.linalg.norm(shipped.goals[:, :2], axis=1)
    assert (headings > 0.3).sum() > 200 and (headings < -0.3).sum() > 200
    assert np.abs(headings).max() <= np.pi / 2 + 1e-9
    assert distances.min() >= 1.0 and distances.max() <= 2.5


def test_plan_reaches_goals_around_an_obstacle():
    grid = Grid.empty()
    grid.add_box((1.0, 0.0), (0.4, 0.8))
    goal = np.array([2.0, 0.0, 0.0])
    result = plan(np.zeros(3), goal, grid, CONFIG)
    assert result.found and result.expansions > 0
    check_plan(result.steps, goal, grid)
    assert np.abs(result.steps[:, 1]).max() > 0.3  # it went around the box


def test_the_lattice_is_sized_from_the_spec():
    """JVRC-1's lattice is the hand-written one its shipped plans were made with; H1's is centred on its spread."""
    jvrc = Lattice.for_robot(JVRC)
    assert (jvrc.forward, jvrc.separation) == ((-0.10, 0.05, 0.15, 0.25), (0.16, 0.22, 0.28))
    assert (jvrc.forward_range, jvrc.separation_range) == ((-0.10, 0.30), (0.12, 0.30))
    h1 = load_robot("h1")
    lattice = Lattice.for_robot(h1)
    assert lattice.separation == (0.336, 0.384, 0.432) and lattice.separation_range == (0.304, 0.448)
    goal = np.array([1.5, 0.4, 0.5])
    grid = Grid.empty()
    result = plan(np.zeros(3), goal, grid, PlannerConfig.for_robot(h1))
    assert result.found
    feet = goal_feet(goal, h1.stance_half_width)
    np.testing.assert_allclose(np.linalg.norm(feet[1.0][:2] - feet[-1.0][:2]), 2 * h1.stance_half_width)
    with pytest.raises(ValueError, match="outside the planner's separation range"):
        Lattice.for_robot(dataclasses.replace(h1, stance_half_width=0.1))


def test_unreachable_goals_return_no_plan():
    grid = Grid.empty()
    walls = ((2.0, 0.6, 1.4, 0.2), (2.0, -0.6, 1.4, 0.2), (1.4, 0.0, 0.2, 1.4), (2.6, 0, 0.2, 1.4))
    for cx, cy, length, width in walls:
        grid.add_box((cx, cy), (length, width))  # a closed wall around the goal
    result = plan(np.zeros(3), np.array([2.0, 0.0, 0.0]), grid, PlannerConfig.for_robot(JVRC, max_expansions=800))
    assert not result.found and result.steps is None and result.expansions > 0
    inside = Grid.empty()
    inside.add_box((2.0, 0.0), (0.8, 0.8))  # the goal footprints are inside an obstacle
    assert not plan(np.zeros(3), np.array([2.0, 0.0, 0.0]), inside, CONFIG).found


def test_generator_is_deterministic(tmp_path):
    from envs.task import plan_generation as make_plans

    digests = []
    for name in ("a.npz", "b.npz"):
        plan_set, _ = make_plans.generate(3, seed=5, cfg=CONFIG)
        save_plan_set(plan_set, tmp_path / name)
        digests.append(hashlib.sha256((tmp_path / name).read_bytes()).hexdigest())
    assert digests[0] == digests[1]
    other, _ = make_plans.generate(3, seed=6, cfg=CONFIG)
    assert not np.array_equal(other.steps[: len(plan_set.steps)], plan_set.steps[: len(other.steps)])


def test_text_format_loader(tmp_path):
    body = "0,-0.07,0\n0.2,0.1,0.1\n---\n0.005,0.075,0\n0.2,-0.1,-0.1\n0.4,0.1,-0.2\n"
    for text in (body, body + "---\n"):
        path = tmp_path / "plans.txt"
        path.write_text(text)
        plans = load_text_plans(path)
        assert [len(p) for p in plans] == [2, 3]
        np.testing.assert_allclose(plans[1][2], [0.4, 0.1, 0.0, -0.2])
    bad = tmp_path / "bad.txt"
    bad.write_text("0,0,0\n---\n0.1,0.2\n")
    with pytest.raises(ValueError, match=r"bad.txt:3: expected 'x,y,theta'"):
        load_text_plans(bad)
    bad.write_text("0,0,zero\n")
    with pytest.raises(ValueError, match=r"bad.txt:1:"):
        load_text_plans(bad)


def test_jvrc_curved_steps_and_takes_an_external_text_plan_file(tmp_path):
    env = envs.make("jvrc_curved", 4, seed=0, domain_rand={"enabled": False})
    for _ in range(5):
        obs, reward, _, _ = env.step(torch.zeros(4, 12))
    assert torch.isfinite(obs["policy"]).all() and torch.isfinite(reward).all()
    # the stance target is under the stance foot, the swing-first foot is the other one
    stance_right = env.plans[:, 0, 1] < 0
    assert np.array_equal(env.phase[stance_right] - 5, np.full(stance_right.sum(), env.cycle // 2))
    path = tmp_path / "plans.txt"
    path.write_text("0,-0.096,0\n0.25,0.12,0\n0.5,-0.12,0\n---\n0,0.096,0\n0.25,-0.12,0\n")
    external = envs.make("jvrc_forward", 6, seed=0, plans_file=str(path), domain_rand={"enabled": False})
    assert set(external.plan_len) <= {3, 2} and external.cfg.modes["curved"] == 1.0
    assert len(load_plans(path)) == 2
    mixed = envs.make("jvrc_mixed", 64, seed=0)
    assert (mixed.mode == 4).any()  # curved episodes are in the mixture


@pytest.mark.slow
def test_shipped_plan_set_regenerates_bit_for_bit(tmp_path):
    """python scripts/make_plans.py --num 1000 --seed 0 reproduces the shipped file (about 10 CPU-minutes)."""
    import subprocess
    import sys
    from pathlib import Path

    out = tmp_path / "plans.npz"
    script = Path(__file__).resolve().parent.parent / "scripts" / "make_plans.py"
    subprocess.run([sys.executable, str(script), "--num", "1000", "--seed", "0", "--output", str(out)], check=True)
    assert out.read_bytes() == DEFAULT_PLANS.read_bytes()
