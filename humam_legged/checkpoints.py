"""Reading rsl-rl checkpoints with errors a user can act on: one line naming the file and what is wrong."""

from __future__ import annotations

import os
import re
from pathlib import Path
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    import torch

CHECKPOINT_KEYS = ("actor_state_dict", "critic_state_dict", "optimizer_state_dict", "iter")


def checkpoint_iteration(path: str | os.PathLike) -> int:
    """The iteration of a ``model_<it>.pt`` file name; -1 for any other name."""
    match = re.fullmatch(r"model_(-?\d+)\.pt", Path(path).name)
    return int(match.group(1)) if match else -1


def first_line(err: BaseException) -> str:
    """The first line of an error's message (its type's name if it has none), for one-line errors."""
    text = str(err).strip()
    return text.splitlines()[0] if text else type(err).__name__


def read_checkpoint(path: str | os.PathLike) -> dict:
    """The saved dict of an rsl-rl checkpoint (on the CPU).

    Raises:
        FileNotFoundError: No such file.
        ValueError: A damaged or truncated file, or one that is not an rsl-rl checkpoint (one line, naming it).
    """
    import torch

    if not os.path.isfile(path):
        raise FileNotFoundError(f"checkpoint not found: {path}")
    try:
        saved = torch.load(path, weights_only=False, map_location="cpu")
    except Exception as err:  # a damaged file surfaces as any of pickle's, zipfile's or torch's error types
        raise ValueError(f"checkpoint {path} is damaged or not a checkpoint ({first_line(err)})") from None
    missing = [key for key in CHECKPOINT_KEYS if not isinstance(saved, dict) or key not in saved]
    if missing:
        raise ValueError(f"checkpoint {path} is not an rsl-rl checkpoint (no {', '.join(missing)})")
    return saved


def state_dict_mismatch(model: torch.nn.Module, state: dict) -> str | None:
    """How ``state`` fails to fit ``model`` (missing or extra tensors, shapes), in one line; None if it fits."""
    import torch

    own = model.state_dict()
    if not isinstance(state, dict):
        return f"a {type(state).__name__} instead of a state dict"
    problems = []
    missing = [k for k in own if k not in state]
    extra = [k for k in state if k not in own]
    if missing:
        problems.append(f"{len(missing)} tensor(s) of this model missing, e.g. {missing[0]}")
    if extra:
        problems.append(f"{len(extra)} tensor(s) this model does not have, e.g. {extra[0]}")
    for key in own:
        theirs = state.get(key)
        if isinstance(theirs, torch.Tensor) and theirs.shape != own[key].shape:
            problems.append(f"{key} is {tuple(theirs.shape)} in the file but {tuple(own[key].shape)} here")
            break
    return "; ".join(problems) or None
