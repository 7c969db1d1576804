"""Evaluation metrics: pure functions over rollout arrays and training curves (numpy only).

* ``reward``: per-step weighted reward decomposition (paper Table 4).
* ``torque``: per-joint mean, spread and peak of absolute torque (Table 5).
* ``energy``: mechanical power, energy per distance (Table 6).
* ``success``: episodes, falls and footstep targets reached.
* ``learning``: sample efficiency, stability and final performance across seeds (Table 3), and whether and
  when a run collapsed.
"""

from humam_legged.evaluation.metrics.energy import energy_statistics, mechanical_power, pelvis_distance
from humam_legged.evaluation.metrics.learning import (
    bootstrap_ci,
    bootstrap_difference_ci,
    learning_statistics,
    permutation_p_value,
    read_progress,
    read_progress_rows,
    samples_to_threshold,
    seed_statistics,
    training_course,
    window_means,
)
from humam_legged.evaluation.metrics.reward import reward_decomposition
from humam_legged.evaluation.metrics.success import StepPace, episode_statistics
from humam_legged.evaluation.metrics.torque import percent_change, torque_statistics

__all__ = [
    "StepPace",
    "bootstrap_ci",
    "bootstrap_difference_ci",
    "energy_statistics",
    "episode_statistics",
    "learning_statistics",
    "mechanical_power",
    "pelvis_distance",
    "percent_change",
    "permutation_p_value",
    "read_progress",
    "read_progress_rows",
    "reward_decomposition",
    "samples_to_threshold",
    "seed_statistics",
    "torque_statistics",
    "training_course",
    "window_means",
]
