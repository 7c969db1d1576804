"""The one check of an option against its valid choices, with the message every module of the project gives."""

from __future__ import annotations

from collections.abc import Iterable
from typing import Any


def check_choice(name: str, value: Any, choices: Iterable[Any]) -> None:
    """Raise ``ValueError("unknown <name> 'value'; valid choices: a, b")`` unless ``value`` is one of ``choices``.

    Args:
        name: The option as the user spells it (``"task"``, ``"mixer"``, ``"algorithm.schedule"``).
        value: The given value.
        choices: The valid values, in the order they are listed.
    """
    choices = tuple(choices)
    if value not in choices:
        raise ValueError(f"unknown {name} {value!r}; valid choices: {', '.join(map(str, choices))}")
