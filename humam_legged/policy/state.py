"""The state a memory policy carries between control steps, outside torch (numpy arrays; the ONNX file's layout).

A memory policy's exported step is ``(obs (B, obs_dim), *state_in) -> (actions (B, A), *state_out)`` with each
state part (layers, B, dim) (``humam_legged.models.recurrent_models.RecurrentExport``). ``RecurrentState`` holds
the parts between calls: zero at an episode start (``reset``), replaced by the step's outputs after every step.
A state that is missing (no ``reset`` before the first step), of another batch than the observation, or not of
the policy's shape fails in one line instead of running on.

Every rollout loop in the project starts its episodes with ``start_episodes`` (all envs at the start, then the
envs whose episode just ended), which does nothing for a policy without memory.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np


class RecurrentState:
    """The state of a memory policy for a batch of envs.

    Args:
        names: The state parts (e.g. ``conv_state``, ``ssm_state``; ``h``, ``c``).
        shapes: (layers, dim) of each part; the batch is axis 1.
        source: The policy, for error messages (e.g. the ONNX file).
    """

    def __init__(self, names: Sequence[str], shapes: Sequence[tuple[int, int]], source: str) -> None:
        self.names, self.shapes, self.source = tuple(names), tuple(tuple(s) for s in shapes), source
        self.parts: list[np.ndarray] | None = None

    @property
    def batch(self) -> int | None:
        return None if self.parts is None else self.parts[0].shape[1]

    def reset(self, envs: int | np.ndarray) -> None:
        """Start episodes: ``envs`` an int B zeroes the state of B envs (all start); a boolean mask (B,) zeroes the
        envs it marks and keeps the others' (a batched env whose episodes end at different steps).

        Raises:
            ValueError: A mask for another batch than the state's, or a mask before any state.
        """
        if isinstance(envs, (int, np.integer)):
            self.parts = [np.zeros((layers, int(envs), dim), dtype=np.float32) for layers, dim in self.shapes]
            return
        mask = np.asarray(envs, dtype=bool).reshape(-1)
        if self.parts is None or mask.shape[0] != self.batch:
            raise ValueError(
                f"{self.source}: a reset mask of {mask.shape[0]} envs for a state of {self.batch} envs; "
                "reset(batch) at the first episode start"
            )
        for part in self.parts:
            part[:, mask] = 0.0

    def inputs(self, batch: int) -> list[np.ndarray]:
        """The state parts to feed a step of ``batch`` observations.

        Raises:
            ValueError: No state yet (``reset`` was not called at the episode start), or a state of another batch.
        """
        if self.parts is None:
            raise ValueError(f"{self.source} is a memory policy: reset(batch) at the episode start before stepping it")
        if self.batch != batch:
            raise ValueError(
                f"{self.source}: its state holds {self.batch} envs, the observation {batch}; reset({batch}) at the "
                "episode start"
            )
        return self.parts

    def update(self, parts: Sequence[np.ndarray]) -> None:
        """Keep a step's output state.

        Raises:
            ValueError: Parts of another number or shape than the policy's.
        """
        parts = [np.asarray(p, dtype=np.float32) for p in parts]
        expected = [(layers, self.batch, dim) for layers, dim in self.shapes]
        if [p.shape for p in parts] != expected:
            raise ValueError(f"{self.source}: a state of shapes {[p.shape for p in parts]}, expected {expected}")
        self.parts = parts

    def check(self, parts: Sequence[np.ndarray], batch: int) -> None:
        """Check a state given from outside for a step of ``batch`` observations (``OnnxPolicy.step``).

        Raises:
            ValueError: Another number of parts, or a part not of shape (layers, batch, dim).
        """
        expected = [(layers, batch, dim) for layers, dim in self.shapes]
        shapes = [tuple(np.shape(p)) for p in parts]
        if shapes != expected:
            raise ValueError(
                f"{self.source}: state {', '.join(self.names)} of shapes {shapes} for {batch} observations; "
                f"expected {expected}"
            )


def start_episodes(policy, envs: int | np.ndarray) -> None:
    """Tell ``policy`` that episodes start: at a rollout's start ``envs`` is the batch, after a step the mask of
    the envs that were reset. A no-op for a policy without memory (no ``reset``)."""
    reset = getattr(policy, "reset", None)
    if reset is not None:
        reset(envs)
