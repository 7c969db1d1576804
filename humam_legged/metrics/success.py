"""Task success: finished episodes, falls and footstep targets reached per episode."""

from __future__ import annotations

import numpy as np


def episode_statistics(done: np.ndarray, terminated: np.ndarray, reached: np.ndarray) -> dict[str, float]:
    """Statistics over the episodes that finished inside the evaluation window.

    Args:
        done: (T, N) the episode of env n ended at control step t (time-out or termination).
        terminated: (T, N) it ended by a fall, self-collision or simulation failure.
        reached: (T, N) a footstep target was reached at step t.

    Returns:
        ``episodes`` (finished), ``falls``, ``fall_rate`` (falls per finished episode) and
        ``targets_per_episode`` (targets reached in finished episodes / finished episodes). Steps after an
        env's last finished episode belong to an unfinished episode and are left out.
    """
    done, terminated, reached = (np.asarray(a, dtype=bool) for a in (done, terminated, reached))
    if not done.shape == terminated.shape == reached.shape or done.ndim != 2:
        raise ValueError("done, terminated and reached must all be (T, N)")
    steps = np.arange(done.shape[0])[:, None]
    last_done = np.where(done, steps, -1).max(axis=0)  # (N,) step of each env's last finished episode
    in_finished = steps <= last_done[None, :]
    episodes = int(done.sum())
    falls = int((terminated & done).sum())
    targets = int((reached & in_finished).sum())
    return {
        "episodes": float(episodes),
        "falls": float(falls),
        "fall_rate": falls / episodes if episodes else float("nan"),
        "targets_per_episode": targets / episodes if episodes else float("nan"),
    }
