"""Rolling windows over the last finished episodes, overall and per walking mode.

The env feeds them with complete episodes only (those cut short by a staggered start would read as a drop in
performance); the runner logs their means at the end of each iteration and saves them in its checkpoints, so the
curve neither restarts after a resume nor hides a mode that lags in a mixture.

After a resume from a checkpoint without the envs' state (an older one, or a multi-process run's) the runner also
holds the restored windows (``held``) for an episode length: every env restarts then, so the only episodes that
can finish in that time are the short ones (falls), and their mean would read as a drop of a policy that did not
change. A checkpoint with the envs' state needs no hold: the episodes go on where they were.
"""

from __future__ import annotations

from collections import deque

import numpy as np

EPISODE_WINDOW = 100  # finished episodes behind each mean (as rsl-rl's own return buffer)
MODE_STATS = ("return", "episode_length", "targets_reached")


OVERALL_KEYS = ("Episodes/return", "Episodes/length")


def mode_keys(mode_names: tuple[str, ...] | list[str]) -> list[str]:
    """Each mode's statistics, ``Mode/<mode>/<stat>``."""
    return [f"Mode/{m}/{stat}" for m in mode_names for stat in MODE_STATS]


def window_keys(mode_names: tuple[str, ...] | list[str]) -> list[str]:
    """The statistics an env with these modes keeps: overall return and length, then each mode's."""
    return [*OVERALL_KEYS, *mode_keys(mode_names)]


class EpisodeWindows:
    """The last ``size`` values of each named episode statistic.

    Args:
        keys: Statistic names, e.g. ``"Episodes/return"`` or ``"Mode/forward/return"``.
        size: Episodes per window.
    """

    def __init__(self, keys: list[str], size: int = EPISODE_WINDOW) -> None:
        self.windows: dict[str, deque[float]] = {k: deque(maxlen=size) for k in keys}
        self.held = False

    def add(self, key: str, values: np.ndarray) -> None:
        """Append one value per finished episode, (k,); nothing while ``held``."""
        if self.held:
            return
        self.windows[key].extend(np.asarray(values, dtype=np.float64).tolist())

    def means(self) -> dict[str, float]:
        """Mean of every window that holds at least one episode."""
        return {k: float(np.mean(w)) for k, w in self.windows.items() if w}

    def __len__(self) -> int:
        """Episodes in the overall return window (or the first window)."""
        return len(self.windows.get("Episodes/return", next(iter(self.windows.values()), ())))

    def state(self) -> dict[str, list[float]]:
        """Plain lists, for a checkpoint."""
        return {k: list(w) for k, w in self.windows.items()}

    def load(self, state: dict[str, list[float]]) -> None:
        """Restore windows saved by ``state()``; keys this env does not log are ignored."""
        for key, values in state.items():
            if key in self.windows:
                self.windows[key].clear()
                self.windows[key].extend(values)
