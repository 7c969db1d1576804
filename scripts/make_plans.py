"""Generate the curved-walking plan set: random goals and obstacle layouts, planned by ``envs.task.planner``.

Goals lie 1-2.5 m away in directions within +-1 rad, with final headings within +-pi/2 (left and right turns);
each layout has 0-4 rotated box obstacles near the straight line to the goal. Layouts the planner cannot solve
within its budget are redrawn (and counted). The output is deterministic: the same arguments give the same file.

With ``--arcs`` it writes instead a plan set of another kind, in the text format of other tools: footsteps along
constant-curvature arcs and S-curves built analytically (``envs.task.plans.arc_plans``), no planner involved; the
evaluation uses it to test walking on plans from outside the training distribution.

Plans are made for one robot's feet and steps (``--robot``, default jvrc1). ``--role`` writes the file its
``robot.yaml`` names for that role (``plans.curved``, ``plans.heldout``, ``plans.arcs``), with the role's size
and seed unless ``--num`` / ``--seed`` say otherwise; ``--output`` writes anywhere else.

Usage:
    python scripts/make_plans.py --robot h1 --role curved      # 1,000 planned paths, seed 0
    python scripts/make_plans.py --robot h1 --role heldout     # 100 unseen paths, seed 1
    python scripts/make_plans.py --robot h1 --role arcs        # the analytic arcs (text format)
    python scripts/make_plans.py --num 200 --seed 3 --output /tmp/plans.npz
"""

from __future__ import annotations

import argparse
import os
import time

from envs.robot.spec import DEFAULT_ROBOT, PLAN_ROLES, RobotSpecError, load_robot
from envs.task.plan_generation import ARC_CURVATURES, generate
from envs.task.planner import PlannerConfig
from envs.task.plans import (
    arc_plans,
    load_plans,
    plan_statistics,
    save_plan_set,
    save_text_plans,
)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--robot", default=DEFAULT_ROBOT, help="a robot name, folder or robot.yaml")
    parser.add_argument("--role", choices=PLAN_ROLES, help="write the robot's plan file of this role")
    parser.add_argument("--num", type=int, help="plans to make (default: 1000, or 100 for --role heldout)")
    parser.add_argument("--seed", type=int, help="seed of the problems (default: 0, or 1 for --role heldout)")
    parser.add_argument("--output", help="where to write (default: the file robot.yaml names for --role)")
    parser.add_argument("--arcs", action="store_true", help="write the analytic arc and S-curve set (text format)")
    args = parser.parse_args()
    try:
        robot = load_robot(args.robot)
    except RobotSpecError as err:
        parser.exit(2, f"{parser.prog}: error: {err}\n")
    if args.role:
        args.arcs = args.arcs or args.role == "arcs"
        if args.output is None and args.role not in robot.plans:
            parser.exit(2, f"{parser.prog}: error: robot {robot.name}'s robot.yaml names no plans.{args.role}\n")
        args.output = args.output or str(robot.plans[args.role])
    if args.output is None:
        parser.exit(2, f"{parser.prog}: error: give --role or --output\n")
    heldout = args.role == "heldout"
    args.num = args.num if args.num is not None else (100 if heldout else 1000)
    args.seed = args.seed if args.seed is not None else (1 if heldout else 0)
    os.makedirs(os.path.dirname(os.path.abspath(args.output)), exist_ok=True)
    if args.arcs:
        curvatures = [(k, k) for k in ARC_CURVATURES] + [(k, -k) for k in ARC_CURVATURES]
        plans = arc_plans([c for c in curvatures for _ in range(2)], robot)  # each with either stance foot
        header = "envs.task.plans.arc_plans: constant-curvature arcs and S-curves, curvatures (1/m) " + str(curvatures)
        save_text_plans(plans, args.output, header=header)
        print(f"wrote {args.output}: {len(plans)} plans")
        for key, value in plan_statistics(load_plans(args.output)).items():
            print(f"  {key:>24}: {value:.3f}" if isinstance(value, float) else f"  {key:>24}: {value}")
        return
    if args.num < 1:
        parser.exit(2, f"{parser.prog}: error: --num must be >= 1, got {args.num}\n")
    start = time.perf_counter()
    plan_set, info = generate(args.num, args.seed, PlannerConfig.for_robot(robot))
    save_plan_set(plan_set, args.output)
    elapsed = time.perf_counter() - start
    stats = plan_statistics(load_plans(args.output))
    print(f"wrote {args.output}: {len(plan_set)} plans in {elapsed:.1f} s ({info})")
    for key, value in stats.items():
        print(f"  {key:>24}: {value:.3f}" if isinstance(value, float) else f"  {key:>24}: {value}")


if __name__ == "__main__":
    main()
