"""Task success: episodes, falls and footstep targets reached per episode."""

from __future__ import annotations

import numpy as np


def episode_statistics(done: np.ndarray, terminated: np.ndarray, reached: np.ndarray) -> dict[str, float]:
    """Episode statistics of an evaluation window in which envs reset themselves.

    Args:
        done: (T, N) the episode of env n ended at control step t (time-out or termination).
        terminated: (T, N) it ended by a fall, self-collision or simulation failure.
        reached: (T, N) a footstep target was reached at step t.

    Returns:
        ``episodes`` (finished inside the window), ``unfinished`` (still running at its end), ``falls``,
        ``fall_rate`` (falls per started episode, finished or not, so a window shorter than an episode does not
        read as "every episode falls") and ``targets_per_episode`` (over finished episodes only, since an
        unfinished one had less time; NaN if none finished).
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
    return {
        "episodes": float(episodes),
        "unfinished": float(unfinished),
        "falls": float(falls),
        "fall_rate": falls / started if started else float("nan"),
        "targets_per_episode": targets / episodes if episodes else float("nan"),
    }
