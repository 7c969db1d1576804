"""Reading rsl-rl checkpoints with errors a user can act on: one line naming the file and what is wrong.

Every checkpoint is read here, with torch's safe loader (``weights_only=True``): tensors, numbers, strings and the
containers of them load, anything else (an object whose unpickling would call code) is refused before it runs.
``trust=True`` is the one way around it, for a file whose source the user trusts (``--trust-checkpoint``).
"""

from __future__ import annotations

import os
import pickle
import re
import warnings
from pathlib import Path
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    import torch

CHECKPOINT_KEYS = ("actor_state_dict", "critic_state_dict", "optimizer_state_dict", "iter")
TRUST_FLAG = "--trust-checkpoint"
"""The command-line flag of every entry point that loads checkpoints: read a file with pickle's full loader."""


def add_trust_argument(parser) -> None:
    """``--trust-checkpoint`` on an ``argparse`` parser: the one way past the safe loader."""
    parser.add_argument(
        TRUST_FLAG,
        action="store_true",
        help="read checkpoints with pickle's full loader, which runs any code the file names: only for a file from a "
        "trusted source (default: torch's safe loader, which refuses objects that are not weights)",
    )


class UnsafeCheckpointError(ValueError):
    """A checkpoint the safe loader refuses: it holds objects that are not weights (nothing in it was run)."""


def checkpoint_iteration(path: str | os.PathLike) -> int:
    """The iteration of a ``model_<it>.pt`` file name; -1 for any other name."""
    match = re.fullmatch(r"model_(-?\d+)\.pt", Path(path).name)
    return int(match.group(1)) if match else -1


def first_line(err: BaseException) -> str:
    """The first line of an error's message (its type's name if it has none), for one-line errors."""
    text = str(err).strip()
    return text.splitlines()[0] if text else type(err).__name__


def read_checkpoint(path: str | os.PathLike, trust: bool = False) -> dict:
    """The saved dict of an rsl-rl checkpoint (on the CPU), read with torch's safe loader.

    Args:
        path: The ``.pt`` file.
        trust: Read it with pickle's full loader, which runs whatever code the file names. Only for a file whose
            source is trusted; every checkpoint this project writes loads without it.

    Raises:
        FileNotFoundError: No such file.
        UnsafeCheckpointError: The safe loader refused the file (one line, naming it and the flag).
        ValueError: A damaged or truncated file, or one that is not an rsl-rl checkpoint (one line, naming it).
    """
    import torch

    if not os.path.isfile(path):
        raise FileNotFoundError(f"checkpoint not found: {path}")
    try:
        with warnings.catch_warnings():  # the safe loader's note on an old pickle protocol: the refusal says it
            warnings.simplefilter("ignore", UserWarning)
            saved = torch.load(path, weights_only=not trust, map_location="cpu")
    except pickle.UnpicklingError as err:
        reason = refusal_reason(err)
        if trust or reason is None:
            raise ValueError(f"checkpoint {path} is damaged or not a checkpoint ({first_line(err)})") from None
        raise UnsafeCheckpointError(
            f"checkpoint {path} contains objects that are not weights ({reason}): refused, nothing in it was run; "
            f"only if you trust its source, load it with {TRUST_FLAG}"
        ) from None
    except Exception as err:  # a damaged file surfaces as any of pickle's, zipfile's or torch's error types
        raise ValueError(f"checkpoint {path} is damaged or not a checkpoint ({first_line(err)})") from None
    missing = [key for key in CHECKPOINT_KEYS if not isinstance(saved, dict) or key not in saved]
    if missing:
        raise ValueError(f"checkpoint {path} is not an rsl-rl checkpoint (no {', '.join(missing)})")
    return saved


UNSAFE_MARKS = ("GLOBAL", "allowlisted", "call reduce")
"""Words of the safe unpickler's refusals of a class or function (not of a damaged byte stream)."""


def refusal_reason(err: pickle.UnpicklingError) -> str | None:
    """What the safe loader refused, from its message (e.g. "unsupported GLOBAL posix.system whose module posix is
    blocked"); None when it failed on bytes that are no pickle at all (a damaged file)."""
    lines = [line.strip() for line in str(err).splitlines() if line.strip()]
    if not lines or not lines[0].startswith("Weights only load failed"):
        return None
    detail = next((line for line in lines[1:] if any(mark in line for mark in UNSAFE_MARKS)), None)
    return detail.removeprefix("Trying to load ").split(". ")[0].rstrip(".") if detail else None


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
