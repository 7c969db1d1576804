"""Reward decomposition: the mean weighted value of each reward term per control step."""

from __future__ import annotations

import numpy as np

from envs.mdp.rewards import TERMS


def reward_decomposition(weighted_terms: np.ndarray) -> dict[str, float]:
    """Mean per-step weighted reward of each term and their total.

    Args:
        weighted_terms: (..., 6) weighted terms (weight × term value in [0, 1]) of every evaluated control
            step, in the order of ``envs.mdp.rewards.TERMS``; any leading shape, e.g. (T, N).

    Returns:
        ``{term: mean}`` for the six terms plus ``"total"`` (their sum, in [0, ``envs.mdp.rewards.MAX_STEP_REWARD``]
        with the default weights).
    """
    weighted_terms = np.asarray(weighted_terms, dtype=np.float64)
    if weighted_terms.ndim < 1 or weighted_terms.shape[-1] != len(TERMS):
        raise ValueError(f"weighted_terms must end in the {len(TERMS)} terms, got shape {weighted_terms.shape}")
    flat = weighted_terms.reshape(-1, len(TERMS))
    if len(flat) == 0:
        raise ValueError("reward_decomposition needs at least one control step")
    means = flat.mean(axis=0)
    out = {name: float(v) for name, v in zip(TERMS, means, strict=True)}
    out["total"] = float(means.sum())
    return out
