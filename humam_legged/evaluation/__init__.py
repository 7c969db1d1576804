"""Evaluation of exported policies: per-task rollouts, acceptance, robustness sweeps, sim-to-sim, metrics.

Modules: ``evaluate`` (fixed-seed batched rollouts and their metrics), ``acceptance`` (the shipping criteria),
``robustness`` (one disturbance at a time), ``sim2sim`` (other descriptions of a policy's robot) and
``sim2sim_report`` (the policies on them), ``command`` (the ``scripts/evaluate.py`` command), ``report`` (the
evaluation and study report's tables and figures), ``paper`` (the paper's published figures), ``metrics``
(numpy only).
"""
