"""A push curriculum: the ceiling of the random pelvis pushes rises as the policy survives them.

One ceiling for all envs of a process (``PushCurriculumConfig`` says the rule). It judges pushes, not episodes,
so falls from other causes (a hard start pose, latency) neither hold it back nor count against the pushes unless
they come within ``survive_s`` of one. Its state (ceiling and the counts since its last move) goes into the
runner's checkpoints, so a resumed run goes on at its level instead of starting over.
"""

from __future__ import annotations

import math

import numpy as np

from envs.config import DomainRandConfig


class PushCurriculum:
    """The push ceiling of ``num_envs`` envs and the pushes being judged.

    Args:
        cfg: The env's domain randomization: its ``push_curriculum`` rule and ``push_force``, the top ceiling.
        num_envs: Envs of the batch.
        step_dt: Control period (s), the unit of the env's step counts.

    Raises:
        ValueError: A rule that cannot move (a start outside (0, push_force], a step or count below one, a
            threshold outside [0, 1] or ``lower_below`` above ``raise_above``, a survival time of no steps).
    """

    def __init__(self, cfg: DomainRandConfig, num_envs: int, step_dt: float) -> None:
        rule = cfg.push_curriculum
        problems = []
        if not 0 < rule.start <= cfg.push_force:
            problems.append(f"start={rule.start:g} must be in (0, push_force={cfg.push_force:g}]")
        if not rule.step > 0:
            problems.append(f"step={rule.step:g} must be > 0")
        if rule.pushes < 1:
            problems.append(f"pushes={rule.pushes} must be >= 1")
        if not 0 <= rule.lower_below <= rule.raise_above <= 1:
            problems.append(f"0 <= lower_below ({rule.lower_below:g}) <= raise_above ({rule.raise_above:g}) <= 1")
        if not (math.isfinite(rule.survive_s) and rule.survive_s >= step_dt):
            problems.append(f"survive_s={rule.survive_s:g} must be at least one control step ({step_dt:g} s)")
        if problems:
            raise ValueError("domain_rand.push_curriculum: " + "; ".join(problems))
        self.rule = rule
        self.top = cfg.push_force
        self.ceiling = float(rule.start)  # N
        self.survive_steps = round(rule.survive_s / step_dt)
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
        Moves the ceiling once ``rule.pushes`` pushes are judged."""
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
        if rate >= self.rule.raise_above:
            self.ceiling = min(self.ceiling + self.rule.step, self.top)
        elif rate < self.rule.lower_below:
            self.ceiling = max(self.ceiling - self.rule.step, self.rule.start)
        self.survived = self.failed = 0

    def reset(self, ids: np.ndarray) -> None:
        """Envs ``ids`` start new episodes: a push of the old one still being judged is dropped."""
        self.age[ids] = -1

    def state(self) -> dict[str, float]:
        """The ceiling (N) and the counts since it last moved, for a checkpoint."""
        return {"push_ceiling": self.ceiling, "survived": self.survived, "failed": self.failed}

    def load(self, state: dict[str, float]) -> None:
        """Go on from ``state()`` (the ceiling clipped to this rule's range; pushes in flight start over)."""
        self.ceiling = float(min(max(state["push_ceiling"], self.rule.start), self.top))
        self.survived, self.failed = int(state["survived"]), int(state["failed"])
        self.age[:] = -1
