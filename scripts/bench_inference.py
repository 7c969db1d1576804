"""Batch-1 actor latency of every policy: torch eager, TorchScript, and onnxruntime (1 thread); their size.

All backends run the same deterministic export module (normalization baked in) on one core, in one run. A memory
policy (``mamba_memory``, ``lstm``, ``gru``) is timed as it is deployed: one step with its state fed in and
returned (TorchScript: traced). ``params`` counts the actor's parameters, ``mflops`` the multiply-adds of one step
as torch's ``FlopCounterMode`` counts them (2 per multiply-add of matmuls and convolutions; elementwise work such
as the selective scan's update, about 4 E N = 16k operations for the Mamba memory, is not in it), ``state`` the
floats a memory carries from step to step.

Usage:
    python scripts/bench_inference.py [--repeats 2000] [--policies mamba mlp ...] [--json]
"""

from __future__ import annotations

import argparse
import json
import os
import tempfile
import time

import numpy as np
import torch
from torch.utils.flop_counter import FlopCounterMode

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


def uncounted_lstm_flops(module: torch.nn.Module) -> int:
    """The multiply-adds (x 2) of one step of each ``nn.LSTM`` in ``module``: torch's fused LSTM kernel is not among
    the ops ``FlopCounterMode`` counts (its GRU's matmuls are), so its four gates are counted here."""
    total = 0
    for lstm in (m for m in module.modules() if isinstance(m, torch.nn.LSTM)):
        for layer in range(lstm.num_layers):
            width = lstm.input_size if layer == 0 else lstm.hidden_size
            total += 2 * 4 * lstm.hidden_size * (width + lstm.hidden_size)
    return total


def measure(policy: str, repeats: int) -> list[dict]:
    import onnxruntime as ort

    cfg = resolve("jvrc_forward", policy, "fast", {"runner.num_envs": 1, "runner.torch_compile_mode": "none"})
    actor = make_runner(cfg, None, quiet=True).get_inference_policy()
    module = onnx_module(actor).eval()
    obs = torch.from_numpy(np.random.default_rng(0).normal(size=(1, observation_layout().num_obs)).astype(np.float32))
    recurrent = getattr(module, "is_recurrent", False)
    state = module.zero_state(1) if recurrent else ()
    inputs = (obs, *state)
    rows = []
    with torch.no_grad():
        jit = torch.jit.trace(module, inputs) if recurrent else torch.jit.script(actor.as_jit().eval())
        rows.append(("torch", latency_us(lambda a: module(*a), inputs, repeats)))
        rows.append(("jit", latency_us(lambda a: jit(*a), inputs, repeats)))
        with FlopCounterMode(display=False) as counter:
            module(*inputs)
    flops = counter.get_total_flops() + uncounted_lstm_flops(module)
    with tempfile.TemporaryDirectory() as tmp:
        path = export_policy_onnx(actor, os.path.join(tmp, "policy.onnx"))
        options = ort.SessionOptions()
        options.intra_op_num_threads = 1
        options.inter_op_num_threads = 1
        session = ort.InferenceSession(path, options, providers=["CPUExecutionProvider"])
        names = [i.name for i in session.get_inputs()]
        feed = {name: x.numpy() for name, x in zip(names, inputs, strict=True)}
        rows.append(("onnx", latency_us(lambda f: session.run(None, f), feed, repeats)))
    params = sum(p.numel() for p in module.parameters())
    size = dict(
        params=params,
        mflops=round(flops / 1e6, 3),
        state=sum(s.numel() for s in state),
    )
    return [
        {"policy": policy, "backend": b, "median_us": round(m, 1), "p99_us": round(p, 1), **size} for b, (m, p) in rows
    ]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--repeats", type=int, default=2000)
    parser.add_argument("--policies", nargs="+", default=list(POLICIES), choices=POLICIES)
    parser.add_argument("--json", action="store_true", help="print one line holding a JSON list of rows")
    args = parser.parse_args()
    torch.set_num_threads(1)
    rows = [row for policy in args.policies for row in measure(policy, args.repeats)]
    if args.json:
        print(json.dumps(rows))
        return
    print(f"{'policy':>12} {'backend':>7} {'median us':>10} {'p99 us':>8} {'params':>8} {'MFLOPs':>7} {'state':>6}")
    for r in rows:
        print(
            f"{r['policy']:>12} {r['backend']:>7} {r['median_us']:>10.1f} {r['p99_us']:>8.1f} {r['params']:>8} "
            f"{r['mflops']:>7.3f} {r['state']:>6}"
        )


if __name__ == "__main__":
    main()
