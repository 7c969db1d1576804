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
import tempfile
from pathlib import Path

from humam_legged.evaluation.command import default_label
from humam_legged.evaluation.evaluate import resolve_policy
from humam_legged.evaluation.falls import falls_by_plan, falls_report
from humam_legged.rl.training import TrainingError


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
        if args.episodes < 1:
            raise ValueError(f"--episodes must be >= 1, got {args.episodes}")
        if bad := [f for f in args.friction if f <= 0]:
            raise ValueError(f"--friction must be > 0, got {bad[0]:g}")
        labels = args.labels or [default_label(source) for source in args.policies]
        if len(labels) != len(args.policies) or len(set(labels)) != len(labels):
            raise ValueError(f"--labels must name each of the {len(args.policies)} policies once, got {labels}")
        out = Path(args.output)
        with tempfile.TemporaryDirectory() as tmp:
            policies = {
                label: str(resolve_policy(source, tmp, label, args.checkpoint))
                for label, source in zip(labels, args.policies, strict=True)
            }
            rows = falls_by_plan(policies, args.friction, args.episodes, args.seed)
        out.mkdir(parents=True, exist_ok=True)
        (out / "falls_by_plan.md").write_text(falls_report(rows, command))
    except (TrainingError, ValueError, FileNotFoundError) as err:
        p.exit(2, f"{p.prog}: error: {err}\n")
    print(f"report: {out / 'falls_by_plan.md'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
