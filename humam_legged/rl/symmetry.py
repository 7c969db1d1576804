"""Left-right mirror of the default robot's observations and actions, for rsl-rl's symmetry extension.

Mirroring in the sagittal (x-z) plane swaps the legs and negates every lateral quantity: roll, angular velocity
about x and z, the joints whose axis lies in the mirror plane (the robot spec's ``mirror_joints`` and
``mirror_signs``; JVRC-1: hip roll, hip yaw and ankle roll), footstep y and yaw. The gait clock is shifted by
half a period (right swing <-> left swing), which negates both sin and cos. Each mirror is a signed permutation
and an involution: applying it twice gives back the input. The rule of each value is in
``envs.observations.OBS_TABLE``.
"""

from __future__ import annotations

import torch
from tensordict import TensorDict

from envs.observations import MIRROR_INDEX, MIRROR_SIGN, NUM_OBS, NUM_PRIVILEGED
from envs.robot_spec import DEFAULT_ROBOT, load_robot

# The policy observation is the first NUM_OBS entries of the table's mirror; it never reaches the extras.
OBS_INDEX: list[int] = MIRROR_INDEX[:NUM_OBS].tolist()
OBS_SIGN: list[float] = MIRROR_SIGN[:NUM_OBS].tolist()
PRIVILEGED_INDEX: list[int] = MIRROR_INDEX.tolist()
PRIVILEGED_SIGN: list[float] = MIRROR_SIGN.tolist()
# Actions are offsets from the nominal pose, which is its own mirror image, so they mirror as the spec's joints.
ACTION_INDEX: list[int] = load_robot(DEFAULT_ROBOT).mirror_index.tolist()
ACTION_SIGN: list[float] = load_robot(DEFAULT_ROBOT).mirror_sign.tolist()


def _apply(x: torch.Tensor, index: list[int], sign: list[float]) -> torch.Tensor:
    return x[..., index] * torch.tensor(sign, dtype=x.dtype, device=x.device)


def mirror_actions(actions: torch.Tensor) -> torch.Tensor:
    """Mirror (..., num_joints) joint-position offsets (rad), in the robot spec's ``leg_joints`` order."""
    return _apply(actions, ACTION_INDEX, ACTION_SIGN)


def mirror_observations(obs: torch.Tensor) -> torch.Tensor:
    """Mirror (..., 39) policy observations or (..., 48) privileged critic observations."""
    if obs.shape[-1] == NUM_OBS:
        return _apply(obs, OBS_INDEX, OBS_SIGN)
    if obs.shape[-1] == NUM_OBS + NUM_PRIVILEGED:
        return _apply(obs, PRIVILEGED_INDEX, PRIVILEGED_SIGN)
    raise ValueError(
        f"cannot mirror observations of width {obs.shape[-1]}; expected {NUM_OBS} or {NUM_OBS + NUM_PRIVILEGED}"
    )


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
