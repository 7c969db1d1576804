"""Batch-1 actor latency of the Mamba and MLP policies: torch eager, TorchScript, and onnxruntime (1 thread).

All backends run the same deterministic export module (normalization baked in) on one core, in one run.

Usage:
    python scripts/bench_inference.py [--repeats 2000] [--json]
"""

from __future__ import annotations

import argparse
import json
import os
import tempfile
import time

import numpy as np
import torch

from envs.mdp.observations import observation_layout
from humam_legged.policy.export import export_policy_onnx, onnx_module
from humam_legged.rl.config import POLICIES, resolve
from humam_legged.rl.training import make_runner


def latency_us(fn, x, repeats: int) -> tuple[float, float]:
    for _ in range(min(200, repeats)):
        fn(x)
    samples = np.empty(repeats)
    for i in range(repeats):
        start = time.perf_counter()
        fn(x)
        samples[i] = time.perf_counter() - start
    return float(np.median(samples) * 1e6), float(np.percentile(samples, 99) * 1e6)


def measure(policy: str, repeats: int) -> list[dict]:
    import onnxruntime as ort

    cfg = resolve("jvrc_forward", policy, "fast", {"runner.num_envs": 1, "runner.torch_compile_mode": "none"})
    actor = make_runner(cfg, None, quiet=True).get_inference_policy()
    module = onnx_module(actor).eval()
    obs = torch.from_numpy(np.random.default_rng(0).normal(size=(1, observation_layout().num_obs)).astype(np.float32))
    rows = []
    jit = torch.jit.script(actor.as_jit().eval())
    with torch.no_grad():
        rows.append(("torch", latency_us(module, obs, repeats)))
        rows.append(("jit", latency_us(jit, obs, repeats)))
    with tempfile.TemporaryDirectory() as tmp:
        path = export_policy_onnx(actor, os.path.join(tmp, "policy.onnx"))
        options = ort.SessionOptions()
        options.intra_op_num_threads = 1
        options.inter_op_num_threads = 1
        session = ort.InferenceSession(path, options, providers=["CPUExecutionProvider"])
        x = obs.numpy()
        rows.append(("onnx", latency_us(lambda a: session.run(None, {"obs": a}), x, repeats)))
    params = sum(p.numel() for p in module.parameters())
    return [
        {"policy": policy, "backend": b, "median_us": round(m, 1), "p99_us": round(p, 1), "params": params}
        for b, (m, p) in rows
    ]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--repeats", type=int, default=2000)
    parser.add_argument("--json", action="store_true", help="print one line holding a JSON list of rows")
    args = parser.parse_args()
    torch.set_num_threads(1)
    rows = [row for policy in POLICIES for row in measure(policy, args.repeats)]
    if args.json:
        print(json.dumps(rows))
        return
    print(f"{'policy':>7} {'backend':>7} {'median us':>10} {'p99 us':>8} {'params':>8}")
    for r in rows:
        print(f"{r['policy']:>7} {r['backend']:>7} {r['median_us']:>10.1f} {r['p99_us']:>8.1f} {r['params']:>8}")


if __name__ == "__main__":
    main()
