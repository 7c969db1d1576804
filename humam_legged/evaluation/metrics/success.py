"""Task success: episodes, falls and footstep targets reached per episode."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class StepPace:
    """The footstep pace the gait clock allows, in control steps.

    Target 0 (the stance foot, already under a sole) is reached after ``hold`` steps. The foot of target k >= 1
    lands at the end of its swing, ``swing + (k - 1) * half`` steps into the episode (one swing per half cycle),
    and the window advances ``hold`` steps later. A policy that steps faster than its clock can beat this pace.
    """

    swing: int
    half: int
    hold: int

    def reachable(self, episode_steps: np.ndarray, plan_len: np.ndarray) -> np.ndarray:
        """Targets reachable at this pace within ``episode_steps`` (the last target of a plan never advances, so
        at most ``plan_len - 1``)."""
        steps = np.asarray(episode_steps, dtype=np.int64)
        first = (steps >= self.hold).astype(np.int64)
        later = np.maximum(0, (steps - self.swing - self.hold) // self.half + 1)
        return np.minimum(first + later, np.maximum(np.asarray(plan_len) - 1, 0))


def episode_statistics(
    done: np.ndarray,
    terminated: np.ndarray,
    reached: np.ndarray,
    plan_len: np.ndarray | None = None,
    pace: StepPace | None = None,
) -> dict[str, float]:
    """Episode statistics of an evaluation window in which envs reset themselves.

    Args:
        done: (T, N) the episode of env n ended at control step t (time-out or termination).
        terminated: (T, N) it ended by a fall, self-collision or simulation failure.
        reached: (T, N) a footstep target was reached at step t.
        plan_len: (T, N) targets in the plan of the episode running at step t; with ``pace``, the reachable
            targets of each finished episode are counted.

    Returns:
        ``episodes`` (finished inside the window), ``unfinished`` (still running at its end), ``falls``,
        ``fall_rate`` (falls per started episode, finished or not, so a window shorter than an episode does not
        read as "every episode falls"), ``targets_per_episode`` and ``episode_length`` (over finished episodes
        only, since an unfinished one had less time; NaN if none finished). With ``plan_len`` and ``pace``:
        ``reachable_per_episode`` (at the clock's pace, for each episode's own length) and ``reached_fraction``
        (targets reached over targets reachable, NaN when nothing was reachable, as in standing).
    """
    done, terminated, reached = (np.asarray(a, dtype=bool) for a in (done, terminated, reached))
    if not done.shape == terminated.shape == reached.shape or done.ndim != 2:
        raise ValueError("done, terminated and reached must all be (T, N)")
    steps = np.arange(done.shape[0])[:, None]
    last_done = np.where(done, steps, -1).max(axis=0)  # (N,) step of each env's last finished episode
    in_finished = steps <= last_done[None, :]
    episodes = int(done.sum())
    unfinished = int((last_done < done.shape[0] - 1).sum())
    falls = int((terminated & done).sum())
    targets = int((reached & in_finished).sum())
    started = episodes + unfinished
    # the step at which the episode ending at (t, n) began: one past the previous done of that env
    previous = np.vstack([np.full((1, done.shape[1]), -1), np.where(done, steps, -1)[:-1]])
    lengths = (steps - np.maximum.accumulate(previous, axis=0))[done]
    out = {
        "episodes": float(episodes),
        "unfinished": float(unfinished),
        "falls": float(falls),
        "fall_rate": falls / started if started else float("nan"),
        "targets_per_episode": targets / episodes if episodes else float("nan"),
        "episode_length": float(lengths.mean()) if episodes else float("nan"),
    }
    if plan_len is not None and pace is not None:
        if np.shape(plan_len) != done.shape:
            raise ValueError(f"plan_len must be (T, N) like done {done.shape}, got {np.shape(plan_len)}")
        reachable = int(pace.reachable(lengths, np.asarray(plan_len)[done]).sum())
        out["reachable_per_episode"] = reachable / episodes if episodes else float("nan")
        out["reached_fraction"] = targets / reachable if reachable else float("nan")
    return out
