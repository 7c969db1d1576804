"""Generate the curved-walking plan set: random goals and obstacle layouts, planned by ``envs.planner``.

Goals lie 1-2.5 m away in directions within +-1 rad, with final headings within +-pi/2 (left and right turns);
each layout has 0-4 rotated box obstacles near the straight line to the goal. Layouts the planner cannot solve
within its budget are redrawn (and counted). The output is deterministic: the same arguments give the same file.

With ``--arcs`` it writes instead a plan set of another kind, in the text format of other tools: footsteps along
constant-curvature arcs and S-curves built analytically (``envs.plans.arc_plans``), no planner involved; the
evaluation uses it to test walking on plans from outside the training distribution.

Usage:
    python scripts/make_plans.py --num 1000 --seed 0 [--output resources/plans/curved_v1.npz]
    python scripts/make_plans.py --num 100 --seed 1 --output resources/plans/curved_heldout_seed1.npz
    python scripts/make_plans.py --arcs --output resources/plans/arcs_v1.txt
"""

from __future__ import annotations

import argparse
import time

from envs.plan_generation import ARC_CURVATURES, generate
from envs.planner import PlannerConfig
from envs.plans import (
    DEFAULT_PLANS,
    arc_plans,
    load_plans,
    plan_statistics,
    save_plan_set,
    save_text_plans,
)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--num", type=int, default=1000)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--output", default=str(DEFAULT_PLANS))
    parser.add_argument("--arcs", action="store_true", help="write the analytic arc and S-curve set (text format)")
    args = parser.parse_args()
    if args.arcs:
        curvatures = [(k, k) for k in ARC_CURVATURES] + [(k, -k) for k in ARC_CURVATURES]
        plans = arc_plans([c for c in curvatures for _ in range(2)])  # each with either stance foot
        header = "envs.plans.arc_plans: constant-curvature arcs and S-curves, curvatures (1/m) " + str(curvatures)
        save_text_plans(plans, args.output, header=header)
        print(f"wrote {args.output}: {len(plans)} plans")
        for key, value in plan_statistics(load_plans(args.output)).items():
            print(f"  {key:>24}: {value:.3f}" if isinstance(value, float) else f"  {key:>24}: {value}")
        return
    if args.num < 1:
        parser.exit(2, f"{parser.prog}: error: --num must be >= 1, got {args.num}\n")
    start = time.perf_counter()
    plan_set, info = generate(args.num, args.seed, PlannerConfig())
    save_plan_set(plan_set, args.output)
    elapsed = time.perf_counter() - start
    stats = plan_statistics(load_plans(args.output))
    print(f"wrote {args.output}: {len(plan_set)} plans in {elapsed:.1f} s ({info})")
    for key, value in stats.items():
        print(f"  {key:>24}: {value:.3f}" if isinstance(value, float) else f"  {key:>24}: {value}")


if __name__ == "__main__":
    main()
