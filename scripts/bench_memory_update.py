"""PPO's update step of each memory actor: one padded minibatch through the memory, forward and backward.

rsl-rl's recurrent update feeds each minibatch as padded trajectories (T steps × B trajectories) from their stored
start states; this times exactly that call, ``actor.get_latent(obs, masks, hidden_state)`` and the head, plus the
backward of a loss on the action means, for each memory policy (``mamba_memory``, ``lstm``, ``gru``) built as
training builds it. One thread, one process, all policies in one run; the median of ``--repeats`` calls after
three warm-up calls. The default shape is the ``fast`` preset's minibatch: 24 steps of 21 envs (its 256 envs in
12 minibatches), a third of which end an episode half-way, so the minibatch holds 28 padded trajectories.
``--no-grad`` times the forward alone (the KL replay after the update).

Usage:
    python scripts/bench_memory_update.py [--steps 24] [--envs 21] [--repeats 20] [--no-grad] [--json]
"""

from __future__ import annotations

import argparse
import json
import time

import torch
from rsl_rl.utils import resolve_class, split_and_pad_trajectories
from tensordict import TensorDict

from envs.mdp.observations import observation_layout
from humam_legged.models import model_cfgs
from humam_legged.rl.config import MEMORY_POLICIES


def build_actor(policy: str, obs_dim: int, num_actions: int) -> torch.nn.Module:
    """The policy's actor as rsl-rl's runner builds it (its cfg from ``model_cfgs``)."""
    cfg, _ = model_cfgs(policy)
    cls, kwargs = resolve_class(cfg)
    obs = TensorDict({"policy": torch.zeros(1, obs_dim)}, batch_size=[1])
    return cls(obs, {"actor": ["policy"]}, "actor", num_actions, **kwargs)


def time_update(policy: str, steps: int, envs: int, repeats: int, grad: bool) -> float:
    """Median seconds of one minibatch's memory + head forward (and backward, with ``grad``)."""
    torch.manual_seed(0)
    layout = observation_layout()
    actor = build_actor(policy, layout.num_obs, layout.robot.num_joints)
    dones = torch.zeros(steps, envs)
    dones[steps // 2, ::3] = 1  # a third of the envs end an episode mid-rollout, as rsl-rl's storage splits them
    rollout = TensorDict({"policy": torch.randn(steps, envs, layout.num_obs)}, batch_size=[steps, envs])
    obs, masks = split_and_pad_trajectories(rollout, dones)
    actor.reset()
    actor(rollout[0])  # one step fixes the state's shapes
    trajectories = masks.shape[1]
    hidden = tuple(torch.randn(part.shape[0], trajectories, part.shape[-1]) * 0.1 for part in _parts(actor))
    hidden = hidden if len(hidden) > 1 else hidden[0]  # a GRU's state is one tensor

    def call() -> None:
        with torch.set_grad_enabled(grad):
            latent = actor.get_latent(obs, masks, hidden)
            loss = actor.mlp(latent).square().mean()
        if grad:
            actor.zero_grad(set_to_none=True)
            loss.backward()

    for _ in range(3):
        call()
    samples = []
    for _ in range(repeats):
        start = time.perf_counter()
        call()
        samples.append(time.perf_counter() - start)
    return sorted(samples)[len(samples) // 2]


def _parts(actor: torch.nn.Module) -> tuple[torch.Tensor, ...]:
    state = actor.get_hidden_state()
    return tuple(state) if isinstance(state, tuple) else (state,)


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--steps", type=int, default=24, help="steps per padded trajectory (T)")
    parser.add_argument("--envs", type=int, default=21, help="envs per minibatch (fast: 256 / 12)")
    parser.add_argument("--repeats", type=int, default=20)
    parser.add_argument("--policies", nargs="+", default=list(MEMORY_POLICIES), choices=MEMORY_POLICIES)
    parser.add_argument("--no-grad", action="store_true", help="time the forward alone")
    parser.add_argument("--json", action="store_true", help="print one line holding a JSON list of rows")
    args = parser.parse_args(argv)
    for name in ("steps", "envs", "repeats"):
        if getattr(args, name) < 1:
            parser.error(f"--{name} must be >= 1, got {getattr(args, name)}")
    threads = torch.get_num_threads()
    torch.set_num_threads(1)
    try:
        rows = []
        for policy in args.policies:
            seconds = time_update(policy, args.steps, args.envs, args.repeats, grad=not args.no_grad)
            rows.append({"policy": policy, "ms": round(seconds * 1e3, 2)})
    finally:
        torch.set_num_threads(threads)
    reference = next((r["ms"] for r in rows if r["policy"] == "lstm"), None)
    for r in rows:
        r["vs_lstm"] = round(r["ms"] / reference, 2) if reference else None
    if args.json:
        print(json.dumps(rows))
        return
    what = "forward" if args.no_grad else "forward + backward"
    print(f"one minibatch of {args.envs} envs x {args.steps} steps (a third split mid-way), {what}, one thread")
    print(f"{'policy':>12} {'ms':>8} {'x lstm':>7}")
    for r in rows:
        ratio = f"{r['vs_lstm']:.2f}" if r["vs_lstm"] is not None else "-"
        print(f"{r['policy']:>12} {r['ms']:>8.2f} {ratio:>7}")


if __name__ == "__main__":
    main()
