"""``HumamPPO``: rsl-rl's PPO with Adam's fused step and a settable epsilon; the losses, gradients and update rule
are rsl-rl's.

rsl-rl builds ``torch.optim.Adam(params, lr)``, whose default on the CPU is the single-tensor implementation: a
Python loop over the parameters with about six kernel calls each. With the ``paper`` preset's 225 minibatches of
64 per iteration, that loop is a fifth of the Mamba update (24 parameter tensors: 1.8 ms of about 9 ms per
minibatch on the 2-core AMD EPYC). The fused kernel (torch >= 2.4 on CPU and CUDA) does the same update in one
call. It computes the same formula in another order, so parameters agree with the loop's to float rounding, not
bit for bit (``tests/test_training.py`` checks both).
"""

from __future__ import annotations

import torch
from rsl_rl.algorithms import PPO


def fuse_adam(optimizer: torch.optim.Optimizer) -> None:
    """Switch an Adam optimizer to its fused kernel where every parameter lives on a device that has it.

    Loading an optimizer state restores the flags it was saved with, so this also runs after ``load``.
    """
    if type(optimizer) is not torch.optim.Adam:
        return
    params = [p for group in optimizer.param_groups for p in group["params"]]
    if not params or any(p.device.type not in ("cpu", "cuda") or not p.is_floating_point() for p in params):
        return
    for group in optimizer.param_groups:
        group["fused"], group["foreach"] = True, False


class HumamPPO(PPO):
    """rsl-rl ``PPO`` whose Adam step is fused (``fuse_adam``) and whose Adam epsilon is ``adam_eps`` (rsl-rl
    keeps torch's 1e-8; LearningHumanoidWalking, the paper's baseline code, used 1e-5); everything else is
    inherited unchanged."""

    def __init__(self, *args, adam_eps: float = 1e-8, **kwargs) -> None:
        super().__init__(*args, **kwargs)
        for group in self.optimizer.param_groups:
            group["eps"] = adam_eps
        fuse_adam(self.optimizer)

    def load(self, loaded_dict: dict, load_cfg: dict | None, strict: bool) -> bool:
        load_iteration = super().load(loaded_dict, load_cfg, strict)
        fuse_adam(self.optimizer)
        return load_iteration
