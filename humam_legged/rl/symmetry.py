"""Left-right mirror of a robot's observations and actions, for rsl-rl's symmetry extension.

Mirroring in the sagittal (x-z) plane swaps the legs and negates every lateral quantity: roll, angular velocity
about x and z, the joints whose axis lies in the mirror plane (the robot spec's ``mirror_joints`` and
``mirror_signs``; JVRC-1: hip roll, hip yaw and ankle roll), footstep y and yaw. The gait clock is shifted by
half a period (right swing <-> left swing), which negates both sin and cos. Each mirror is a signed permutation
and an involution: applying it twice gives back the input. The rule of each value is in the robot's
``envs.mdp.observations.observation_layout``; rsl-rl passes the env, whose ``layout`` it is.
"""

from __future__ import annotations

import torch
from tensordict import TensorDict

from envs.mdp.observations import ObservationLayout, observation_layout


def _apply(x: torch.Tensor, index: list[int], sign: list[float]) -> torch.Tensor:
    return x[..., index] * torch.tensor(sign, dtype=x.dtype, device=x.device)


def mirror_actions(actions: torch.Tensor, layout: ObservationLayout | None = None) -> torch.Tensor:
    """Mirror (..., num_joints) joint-position offsets (rad), in the robot spec's ``leg_joints`` order.

    Actions are offsets from the nominal pose, which is its own mirror image, so they mirror as the spec's joints
    (``layout``'s robot; None: the default robot).
    """
    robot = (layout or observation_layout()).robot
    return _apply(actions, robot.mirror_index.tolist(), robot.mirror_sign.tolist())


def mirror_observations(obs: torch.Tensor, layout: ObservationLayout | None = None) -> torch.Tensor:
    """Mirror (..., num_obs) policy observations or (..., num_obs + num_privileged) privileged critic ones of
    ``layout`` (None: the default robot's; JVRC-1: 39 or 48 values)."""
    layout = layout or observation_layout()
    policy, critic = layout.num_obs, layout.num_obs + layout.num_privileged
    if obs.shape[-1] not in (policy, critic):
        raise ValueError(
            f"cannot mirror observations of width {obs.shape[-1]}; {layout.robot.name}'s are {policy} or {critic}"
        )
    # the policy observation is the first num_obs entries of the table's mirror; it never reaches the extras
    width = obs.shape[-1]
    return _apply(obs, layout.mirror_index[:width].tolist(), layout.mirror_sign[:width].tolist())


def mirror_augmentation(
    env=None, obs: TensorDict | None = None, actions: torch.Tensor | None = None
) -> tuple[TensorDict | None, torch.Tensor | None]:
    """rsl-rl symmetry function: originals first, then their mirrors, stacked along the batch dimension.

    The mirror is the layout of ``env`` (``StepEnv.layout``); without an env, the default robot's.
    """
    layout = getattr(env, "layout", None)
    obs_aug = None
    if obs is not None:
        mirrored = TensorDict(
            {key: mirror_observations(value, layout) for key, value in obs.items()},
            batch_size=obs.batch_size,
            device=obs.device,
        )
        obs_aug = torch.cat([obs, mirrored], dim=0)
    actions_aug = None if actions is None else torch.cat([actions, mirror_actions(actions, layout)], dim=0)
    return obs_aug, actions_aug
