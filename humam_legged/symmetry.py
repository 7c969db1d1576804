"""Left-right mirror of JVRC-1 observations and actions, for rsl-rl's symmetry extension.

Mirroring in the sagittal (x-z) plane swaps the legs and negates every lateral quantity: roll, angular velocity
about x and z, hip roll, hip yaw and ankle roll, footstep y and yaw. The gait clock is shifted by half a period
(right swing <-> left swing), which negates both sin and cos. Each mirror is a signed permutation and an
involution: applying it twice gives back the input.
"""

from __future__ import annotations

import torch
from tensordict import TensorDict

# Within one leg (HIP_P, HIP_R, HIP_Y, KNEE, ANKLE_R, ANKLE_P), the lateral joints change sign.
_LEG_SIGN = [1.0, -1.0, -1.0, 1.0, -1.0, 1.0]


def _signed_permutation(size: int, pairs: list[tuple[int, int]], negate: list[int]) -> tuple[list[int], list[float]]:
    index, sign = list(range(size)), [1.0] * size
    for a, b in pairs:
        index[a], index[b] = b, a
    for i in negate:
        sign[i] = -1.0
    return index, sign


def _leg_pairs(offset: int) -> list[tuple[int, int]]:
    return [(offset + i, offset + 6 + i) for i in range(6)]


def _leg_negations(offset: int) -> list[int]:
    return [offset + i + 6 * leg for leg in range(2) for i in range(6) if _LEG_SIGN[i] < 0]


ACTION_INDEX, ACTION_SIGN = _signed_permutation(12, _leg_pairs(0), _leg_negations(0))
# policy layout: roll pitch | w(3) | q(12) | qd(12) | t1(4) t2(4) | sin cos
OBS_INDEX, OBS_SIGN = _signed_permutation(
    39,
    _leg_pairs(5) + _leg_pairs(17),
    [0, 2, 4, *_leg_negations(5), *_leg_negations(17), 30, 32, 34, 36, 37, 38],
)
# privileged critic extras appended after the 39: lin vel (3), height, grf R, grf L, friction, push x, push y
PRIVILEGED_INDEX = OBS_INDEX + [39, 40, 41, 42, 44, 43, 45, 46, 47]
PRIVILEGED_SIGN = OBS_SIGN + [1.0, -1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, -1.0]


def _apply(x: torch.Tensor, index: list[int], sign: list[float]) -> torch.Tensor:
    return x[..., index] * torch.tensor(sign, dtype=x.dtype, device=x.device)


def mirror_actions(actions: torch.Tensor) -> torch.Tensor:
    """Mirror (..., 12) joint offsets."""
    return _apply(actions, ACTION_INDEX, ACTION_SIGN)


def mirror_observations(obs: torch.Tensor) -> torch.Tensor:
    """Mirror (..., 39) policy observations or (..., 48) privileged critic observations."""
    if obs.shape[-1] == 39:
        return _apply(obs, OBS_INDEX, OBS_SIGN)
    if obs.shape[-1] == 48:
        return _apply(obs, PRIVILEGED_INDEX, PRIVILEGED_SIGN)
    raise ValueError(f"cannot mirror observations of width {obs.shape[-1]}; expected 39 or 48")


def mirror_augmentation(
    env=None, obs: TensorDict | None = None, actions: torch.Tensor | None = None
) -> tuple[TensorDict | None, torch.Tensor | None]:
    """rsl-rl symmetry function: originals first, then their mirrors, stacked along the batch dimension."""
    obs_aug = None
    if obs is not None:
        mirrored = TensorDict(
            {key: mirror_observations(value) for key, value in obs.items()},
            batch_size=obs.batch_size,
            device=obs.device,
        )
        obs_aug = torch.cat([obs, mirrored], dim=0)
    actions_aug = None if actions is None else torch.cat([actions, mirror_actions(actions)], dim=0)
    return obs_aug, actions_aug
