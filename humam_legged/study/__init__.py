"""The multi-seed study: training every (policy, seed) pair, and its report beside the paper's figures.

Modules: ``runs`` (the study directory, training, resuming), ``report`` (tables and figures), ``paper`` (the
paper's published figures).
"""
