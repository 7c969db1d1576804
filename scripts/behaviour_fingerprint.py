"""Print hashes of what a refactor must not change, to compare two checkouts bit for bit.

Hashes: 60 steps of every task's env (4 envs, randomization on, seed 3, fixed random actions: the policy and
critic observations, rewards and dones), and the shipped ONNX policies' actions on a fixed batch of observations.

Example (in each checkout, then compare)::

    python scripts/behaviour_fingerprint.py > after.json && diff before.json after.json
"""

from __future__ import annotations

import argparse
import hashlib
import json
from pathlib import Path

import numpy as np
import onnxruntime as ort
import torch

import envs

ROOT = Path(__file__).resolve().parent.parent


def digest(arrays: list[np.ndarray]) -> str:
    h = hashlib.sha256()
    for a in arrays:
        h.update(np.ascontiguousarray(a).tobytes())
    return h.hexdigest()[:16]


def env_digest(task: str, steps: int) -> str:
    env = envs.make(task, num_envs=4, seed=3)
    generator = torch.Generator().manual_seed(0)
    obs = env.get_observations()
    seen = [obs["policy"].numpy().copy(), obs["critic"].numpy().copy()]
    for _ in range(steps):
        obs, reward, done, _ = env.step(0.1 * torch.randn(4, env.num_actions, generator=generator))
        seen += [obs["policy"].numpy().copy(), obs["critic"].numpy().copy(), reward.numpy().copy(), done.numpy()]
    return digest(seen)


def policy_digest(path: Path) -> str:
    session = ort.InferenceSession(str(path))
    obs = (0.5 * np.random.default_rng(0).standard_normal((8, envs.observation_layout().num_obs))).astype(np.float32)
    return digest(session.run(None, {session.get_inputs()[0].name: obs}))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--steps", type=int, default=60, help="control steps per task")
    args = parser.parse_args()
    out = {f"env/{task}": env_digest(task, args.steps) for task in envs.TASKS}
    for path in sorted((ROOT / "resources" / "policies").glob("*/policy.onnx")):
        out[f"onnx/{path.parent.name}"] = policy_digest(path)
    print(json.dumps(out, indent=1))


if __name__ == "__main__":
    main()
