"""Shared fixtures: tiny real training runs, each trained once per test session."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import Any

import pytest
from tiny import train_tiny


@pytest.fixture(scope="session")
def tiny_run(tmp_path_factory) -> Callable[..., Path]:
    """``tiny_run(policy, overrides=None) -> run_dir``: a one-iteration ``train_tiny`` run of ``policy``, trained on
    first use and shared after, so a test may add files to it (an export) but must not change what is there."""
    runs: dict[tuple, Path] = {}

    def get(policy: str, overrides: dict[str, Any] | None = None) -> Path:
        key = (policy, tuple(sorted((overrides or {}).items())))
        if key not in runs:
            run_dir = tmp_path_factory.mktemp(f"tiny_{policy}")
            train_tiny(run_dir, policy, overrides=overrides)
            runs[key] = run_dir
        return runs[key]

    return get
