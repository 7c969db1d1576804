"""A push curriculum: the ceiling of the random pelvis pushes rises as the policy survives them.

One ceiling for all envs of a process (``PushCurriculumConfig`` says the rule). It judges pushes, not episodes,
so falls from other causes (a hard start pose, latency) neither hold it back nor count against the pushes unless
they come within ``survive_s`` of one. Its state (ceiling and the counts since its last move) goes into the
runner's checkpoints, so a resumed run goes on at its level instead of starting over.
"""

from __future__ import annotations

import math

import numpy as np

from envs.config import EnvConfig, check_push_curriculum


class PushCurriculum:
    """The push ceiling of ``num_envs`` envs and the pushes being judged.

    Args:
        cfg: The env's config: its ``domain_rand.push_curriculum`` rule, ``domain_rand.push_force`` (the top
            ceiling), control period and episode length.
        num_envs: Envs of the batch.

    Raises:
        ValueError: A rule that cannot work (``envs.config.check_push_curriculum``).
    """

    def __init__(self, cfg: EnvConfig, num_envs: int) -> None:
        check_push_curriculum(cfg)
        self.rule = cfg.domain_rand.push_curriculum
        self.top = cfg.domain_rand.push_force
        self.ceiling = float(self.rule.start)  # N
        self.survive_steps = round(self.rule.survive_s / cfg.sim.control_dt)
        self.age = np.full(num_envs, -1, dtype=np.int64)  # control steps since the judged push began; -1: none
        self.survived = 0
        self.failed = 0

    def pushed(self, ids: np.ndarray, magnitude: np.ndarray) -> None:
        """Pushes of ``magnitude`` (k,) N begin in envs ``ids`` (k,); those in the ceiling's upper half are judged
        (a judged push still running in such an env is dropped, neither survived nor failed)."""
        judged = magnitude >= 0.5 * self.ceiling
        self.age[ids[judged]] = 0

    def step(self, fell: np.ndarray) -> None:
        """One control step has passed; ``fell`` (num_envs,) marks the envs that fell in it (before their reset).
        A judged push has failed when its env falls within ``survive_steps`` steps of its start (counting the step
        it began in), and is survived when that many steps pass without a fall. Moves the ceiling once
        ``rule.pushes`` pushes are judged."""
        judging = self.age >= 0
        self.age[judging] += 1
        failed = judging & fell
        survived = judging & ~fell & (self.age >= self.survive_steps)
        self.age[failed | survived] = -1
        self.failed += int(failed.sum())
        self.survived += int(survived.sum())
        judged = self.failed + self.survived
        if judged < self.rule.pushes:
            return
        rate = self.survived / judged
        previous = self.ceiling
        if rate >= self.rule.raise_above:
            self.ceiling = min(self.ceiling + self.rule.step, self.top)
        elif rate < self.rule.lower_below:
            self.ceiling = max(self.ceiling - self.rule.step, self.rule.start)
        self.survived = self.failed = 0
        if self.ceiling != previous:
            self.age[:] = -1  # pushes drawn under the old ceiling say nothing about the new one

    def reset(self, ids: np.ndarray) -> None:
        """Envs ``ids`` start new episodes: a push of the old one still being judged is dropped."""
        self.age[ids] = -1

    def state(self) -> dict[str, float]:
        """The ceiling (N) and the counts since it last moved, for a checkpoint."""
        return {"push_ceiling": self.ceiling, "survived": self.survived, "failed": self.failed}

    def load(self, state: dict[str, float]) -> None:
        """Go on from ``state()`` (the ceiling clipped to this rule's range; pushes in flight start over).

        Raises:
            ValueError: A state that is not a finite ceiling and two counts.
        """
        try:
            ceiling, survived, failed = float(state["push_ceiling"]), int(state["survived"]), int(state["failed"])
        except (KeyError, TypeError, ValueError, OverflowError):
            ceiling, survived, failed = math.nan, 0, 0
        if not math.isfinite(ceiling) or survived < 0 or failed < 0:
            raise ValueError(f"push curriculum state {state!r} is not a finite ceiling (N) and two counts")
        self.ceiling = min(max(ceiling, self.rule.start), self.top)
        self.survived, self.failed = survived, failed
        self.age[:] = -1
