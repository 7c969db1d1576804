"""Export a run's actor as one self-contained ONNX file and verify it against torch.

The file has input ``obs`` (batch, 39) and output ``actions`` (batch, 12) with a dynamic batch axis, the
observation normalization baked in, the deterministic mean action, and metadata describing the interface. A memory
policy's file adds its state as inputs ``<part>_in`` and outputs ``<part>_out`` (layers, batch, dim), named in the
``recurrent_state`` metadata, and is checked over a whole 400-step rollout with the state carried.

Usage:
    python scripts/export_onnx.py --load-run logs/jvrc_forward/<run> [--checkpoint N] --output policy.onnx
"""

from __future__ import annotations

import argparse
import sys

from humam_legged.policy.metadata import ONNX_TOLERANCE, export_run
from humam_legged.rl.checkpoints import add_trust_argument
from humam_legged.rl.errors import TrainingError


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--load-run", required=True, help="run directory (with config.yaml and model_*.pt)")
    parser.add_argument("--checkpoint", help="checkpoint file name or iteration (default: newest)")
    add_trust_argument(parser)
    parser.add_argument("--output", required=True, help="the .onnx file to write")
    parser.add_argument("--num-obs", type=int, default=1024, help="rollout observations for the check (>= 1000)")
    args = parser.parse_args(argv)
    if args.num_obs < 1000:
        parser.exit(2, f"{parser.prog}: error: --num-obs must be >= 1000, got {args.num_obs}\n")
    try:
        report = export_run(args.load_run, args.output, args.checkpoint, args.num_obs, args.trust_checkpoint)
    except (TrainingError, ValueError, FileNotFoundError) as err:
        parser.exit(2, f"{parser.prog}: error: {err}\n")
    except RuntimeError as err:
        parser.exit(1, f"{parser.prog}: error: {err}\n")
    if "steps" in report:  # a memory policy: checked over a whole rollout, its state carried
        print(
            f"wrote {args.output}: onnxruntime vs torch over a {report['steps']}-step rollout of 16 envs "
            f"({report['episode_ends']} episode ends inside it), the state carried and reset at each: max abs error "
            f"{report['max_abs_err_batch1']:.2e} (batch 1), {report['max_abs_err_batch16']:.2e} (batch 16), "
            f"{report['max_scaled_err']:.2e} of the action's size (checked against {ONNX_TOLERANCE:g})"
        )
        return 0
    print(
        f"wrote {args.output}: onnxruntime vs torch on {report['num_obs']} rollout observations, "
        f"max abs error {report['max_abs_err_batch1']:.2e} (batch 1), {report['max_abs_err_batch1024']:.2e} "
        f"(batch 1024), {report['max_scaled_err']:.2e} of the action's size (checked against {ONNX_TOLERANCE:g})"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
