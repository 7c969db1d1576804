"""Which footstep plans a policy falls on in curved walking: falls split by the plan's longest run of maximal
turns (0.4 rad a step), at each friction, with the share of touchdowns that slid (``humam_legged/evaluation/falls.py``).

Writes ``falls_by_plan.md`` into ``--output``.

Examples:
    python scripts/falls_by_plan.py resources/policies/mamba/policy.onnx resources/policies/mlp/policy.onnx \\
        --labels mamba mlp --friction 1.0 0.3 --episodes 100 --output eval/falls
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from humam_legged.evaluation.falls import falls_command
from humam_legged.rl.errors import TrainingError


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("policies", nargs="+", help=".onnx files or run directories")
    p.add_argument("--labels", nargs="+", help="one name per policy (default: the file or folder names)")
    p.add_argument("--checkpoint", help="the run directories' checkpoint (default: the newest)")
    p.add_argument("--friction", nargs="+", type=float, default=[1.0], help="floor and foot friction (default 1)")
    p.add_argument("--episodes", type=int, default=100, help="plans (one episode each) per policy and friction")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--output", default="eval/falls", help="report directory (default: eval/falls)")
    args = p.parse_args(argv)
    command = "python scripts/falls_by_plan.py " + " ".join(sys.argv[1:] if argv is None else argv)
    try:
        path = falls_command(args.policies, args.labels, args.checkpoint, args.friction, args.episodes, args.seed,
                             Path(args.output), command)  # fmt: skip
    except (TrainingError, ValueError, FileNotFoundError) as err:
        p.exit(2, f"{p.prog}: error: {err}\n")
    print(f"report: {path}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
