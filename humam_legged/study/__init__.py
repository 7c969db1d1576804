"""The multi-seed study: training every (policy, seed) pair, and its report beside the paper's figures.

Modules: ``runs`` (the study directory, training, resuming, the claims and course sections). The tables and
figures are ``humam_legged.evaluation.report``'s, the paper's published figures ``humam_legged.evaluation.paper``.
"""
