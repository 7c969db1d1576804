"""Evaluation of exported policies: per-task rollouts, acceptance, robustness sweeps, sim-to-sim, metrics.

Modules: ``evaluate`` (fixed-seed batched rollouts and their metrics), ``acceptance`` (the shipping criteria),
``robustness`` (one disturbance at a time), ``sim2sim`` (other JVRC-1 descriptions) and ``sim2sim_report`` (the
policies on them), ``command`` (the ``scripts/evaluate.py`` command), ``metrics`` (numpy only).
"""
