"""Footstep plans for the stepping tasks, built for many envs at once.

A plan is a sequence of targets (x, y, z, yaw) in the robot's start frame: origin at the midpoint of the two
sole centres, x forward, z up from the ground. Step 0 is the stance foot in place (the foot that does not swing
first); later steps alternate feet, starting with the foot that swings first in the gait clock.
Sides: -1 is the right foot, +1 the left.
"""

from __future__ import annotations

import numpy as np

from envs.config import WALKING_MODES, FootstepConfig

MODE_IDS: dict[str, int] = {name: i for i, name in enumerate(WALKING_MODES)}


def build_plans(
    modes: np.ndarray,
    swing_first: np.ndarray,
    cfg: FootstepConfig,
    size: int | None = None,
    *,
    stance_half_width: float,
) -> tuple[np.ndarray, np.ndarray]:
    """Plans for ``n`` envs in their start frames.

    Args:
        modes: (n,) mode ids from ``MODE_IDS`` (curved plans come from a plan set, not from here).
        swing_first: (n,) side of the foot that swings first (-1 right, +1 left).
        cfg: Plan parameters.
        size: Rows of the returned buffer (>= ``cfg.num_steps``); curved plans from a plan set may be longer.
        stance_half_width: |y| (m) of the stance foot of step 0 (``RobotSpec.stance_half_width``).

    Returns:
        plans: (n, size, 4) targets (x, y, z, yaw); rows after a plan's end repeat its last target.
        lengths: (n,) number of valid targets per plan.
    """
    n, k = len(modes), cfg.num_steps
    size = size or k
    i = np.minimum(np.arange(size), k - 1)[None, :]  # (1, size): rows past the plan repeat its last step
    side = swing_first[:, None] * np.where(i % 2 == 1, 1.0, -1.0)  # step 0: stance side, then alternate
    moves = (i + 1) // 2  # how many times the foot of step i has moved
    plans = np.zeros((n, size, 4))
    y_walk = np.where(i == 0, side * stance_half_width, side * cfg.spread)

    forward = modes == MODE_IDS["forward"]
    plans[forward, :, 0] = (i * cfg.step_length).repeat(forward.sum(), 0)
    plans[forward, :, 1] = y_walk[forward]

    backward = modes == MODE_IDS["backward"]
    plans[backward, :, 0] = (-i * cfg.backward_step_length).repeat(backward.sum(), 0)
    plans[backward, :, 1] = y_walk[backward]

    # Lateral walking leads with the outer foot: toward the side of the foot that swings first (the random gait
    # phase picks the direction). Led by the inner foot, consecutive targets would lie within the target radius
    # of the standing foot and count as reached without a step.
    lateral = modes == MODE_IDS["lateral"]
    direction = swing_first[:, None]
    plans[lateral, :, 1] = (y_walk + direction * moves * cfg.lateral_step)[lateral]

    lengths = np.full(n, k)
    standing = modes == MODE_IDS["standing"]
    lengths[standing] = 1  # both targets at the origin, which never advances
    return plans, lengths


def to_world(plans: np.ndarray, origin_xy: np.ndarray, yaw: np.ndarray) -> np.ndarray:
    """Express start-frame plans in the world frame.

    Args:
        plans: (n, K, 4) start-frame targets.
        origin_xy: (n, 2) world position of the start frame.
        yaw: (n,) world heading of the start frame (rad).
    """
    c, s = np.cos(yaw)[:, None], np.sin(yaw)[:, None]
    world = plans.copy()
    world[..., 0] = origin_xy[:, :1] + c * plans[..., 0] - s * plans[..., 1]
    world[..., 1] = origin_xy[:, 1:] + s * plans[..., 0] + c * plans[..., 1]
    world[..., 3] = plans[..., 3] + yaw[:, None]
    return world


def scored_spots(target: np.ndarray, stance: np.ndarray, standing: np.ndarray) -> np.ndarray:
    """The spot each sole is scored against by the step reward: (n, 2, 3).

    Walking: target 1 for both soles (the nearer one counts). Standing: each sole's own spot at reset. The
    standing plan T1 = T2 = 0 is the midpoint of the feet, which no sole reaches without stepping under the
    pelvis; scored against it, the stance earned more the narrower it got, up to a leg-leg collision.

    Args:
        target: (n, 4) world target 1.
        stance: (n, 2, 3) world sole centres at the episode's reset.
        standing: (n,) standing episodes.
    """
    spots = np.repeat(target[:, None, :3], 2, axis=1)
    spots[standing] = stance[standing]
    return spots


def update_window(
    sole: np.ndarray, spots: np.ndarray, hold: np.ndarray, radius: float, hold_steps: int
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """One control step of the footstep window.

    Args:
        sole: (n, 2, 3) world positions of both sole centres.
        spots: (n, 2, 3) the spot each sole is scored against (``scored_spots``).
        hold: (n,) consecutive steps a sole has been within ``radius`` of its spot so far.

    Returns:
        distance (n,) of the nearer sole to its spot, on_target (n,), the new hold counts (n,; 0 where the window
        advances), and advance (n,): the window moves on after ``hold_steps`` consecutive steps on the target.
    """
    distance = np.linalg.norm(sole - spots, axis=2).min(axis=1)
    on_target = distance < radius
    hold = np.where(on_target, hold + 1, 0)
    advance = hold >= hold_steps
    return distance, on_target, np.where(advance, 0, hold), advance
