"""Reading a run's ``progress.csv`` as written (csv only: evaluation and the study read it without torch)."""

from __future__ import annotations

import csv
from pathlib import Path


def read_progress_rows(path: str | Path) -> list[dict[str, str]]:
    """The rows of a ``progress.csv`` as written, column -> text (empty when there is no file)."""
    path = Path(path)
    if not path.exists():
        return []
    with path.open(newline="") as f:
        return list(csv.DictReader(f))
