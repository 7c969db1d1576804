"""Episode sampling: the one place where an episode's mode, gait phase and footstep plan are drawn.

The batched env's ``reset``, ``scripts/play.py``, the evaluation (through the env) and the deployment loop's
callers all draw episodes with ``EpisodeSampler.draw``, so a replay walks the same kind of episode as training.
numpy only (no torch), like the rest of the task logic that the deployment loop imports.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from envs.config import WALKING_MODES, EnvConfig, with_robot_defaults
from envs.robot.spec import load_robot
from envs.task.footsteps import MODE_IDS, build_plans
from envs.task.gait import cycle_length
from envs.task.plans import load_plans


@dataclass
class Episodes:
    """``n`` drawn episodes, in their start frames (origin at the midpoint of the standing soles).

    Attributes:
        mode: (n,) mode ids (``envs.task.footsteps.MODE_IDS``).
        phase: (n,) initial gait phase (0: the right foot swings first, half a cycle: the left).
        plans: (n, size, 4) targets (x, y, z, yaw); rows past a plan's end repeat its last target.
        lengths: (n,) valid targets per plan (1 for standing: T1 = T2 = 0).
    """

    mode: np.ndarray
    phase: np.ndarray
    plans: np.ndarray
    lengths: np.ndarray

    def mode_name(self, i: int) -> str:
        return WALKING_MODES[int(self.mode[i])]


def sampled_modes(cfg: EnvConfig) -> dict[str, float]:
    """The mode probabilities episodes are drawn with.

    A plans file given to a task without curved walking replaces the built-in plans of every walking mode, so
    its walking share goes to ``curved`` (the mode that walks a plan set).
    """
    unknown = sorted(set(cfg.modes) - set(WALKING_MODES))
    if unknown or not cfg.modes or sum(cfg.modes.values()) <= 0 or min(cfg.modes.values()) < 0:
        raise ValueError(f"invalid modes {cfg.modes!r}; valid modes: {', '.join(WALKING_MODES)}")
    if cfg.plans_file and cfg.modes.get("curved", 0.0) <= 0:
        walking = sum(v for m, v in cfg.modes.items() if m != "standing")
        return {"curved": walking, "standing": cfg.modes.get("standing", 0.0)}
    return dict(cfg.modes)


class EpisodeSampler:
    """Draws episodes of an env config: mode by its probabilities, a random starting foot, then the plan.

    Walking modes other than ``curved`` get the built-in plans (``envs.task.footsteps.build_plans``); ``curved`` draws
    a path from the plan set (``cfg.plans_file``, default the shipped set), whose first entry fixes the stance foot
    and so the starting phase.
    """

    def __init__(self, cfg: EnvConfig) -> None:
        self.modes = sampled_modes(cfg)
        robot = load_robot(cfg.sim.robot)
        self.footsteps = with_robot_defaults(cfg.footsteps, robot)
        self.stance_half_width = robot.stance_half_width
        self.cycle = cycle_length(cfg.gait, cfg.sim.control_dt)
        self.mode_names = tuple(m for m in WALKING_MODES if self.modes.get(m, 0.0) > 0)
        probs = np.array([self.modes[m] for m in self.mode_names])
        self.mode_ids = np.array([MODE_IDS[m] for m in self.mode_names])
        self.mode_probs = probs / probs.sum()
        self.curved_plans: list[np.ndarray] = (
            load_plans(cfg.plans_file or robot.plan_file("curved")) if "curved" in self.mode_names else []
        )
        self.size = max([cfg.footsteps.num_steps] + [len(p) for p in self.curved_plans])

    def draw(self, rng: np.random.Generator, n: int) -> Episodes:
        """``n`` episodes drawn with ``rng`` (the draws are in a fixed order, so a seed gives the same episodes)."""
        half = self.cycle // 2
        phase = rng.choice([0, half], size=n)
        mode = rng.choice(self.mode_ids, size=n, p=self.mode_probs)
        curved = np.flatnonzero(mode == MODE_IDS["curved"])
        chosen = rng.integers(len(self.curved_plans), size=len(curved)) if len(curved) else np.zeros(0, dtype=int)
        if len(curved):
            # a planned path fixes its own first stance foot; the other foot swings first
            stance_right = np.array([self.curved_plans[c][0, 1] < 0 for c in chosen])
            phase[curved] = np.where(stance_right, half, 0)
        swing_first = np.where(phase == 0, -1.0, 1.0)  # phase 0 starts with the right swing
        plans, lengths = build_plans(
            mode, swing_first, self.footsteps, self.size, stance_half_width=self.stance_half_width
        )
        for row, c in zip(curved, chosen, strict=True):
            plan = self.curved_plans[c]
            plans[row] = plan[np.minimum(np.arange(self.size), len(plan) - 1)]
            lengths[row] = len(plan)
        return Episodes(mode=mode, phase=phase, plans=plans, lengths=lengths)
