"""Sim-to-sim report: exported policies on variants of the robot description, each adapted as a user's MJCF is.

Every model (our own, each variant of ``humam_legged.evaluation.sim2sim.VARIANTS``, and any ``--extra-model`` file) goes
through ``envs.robot.adapter`` and is evaluated deterministically, randomization off, on every task: targets
reached against what the gait clock allows, falls, walking speed and pelvis pitch. Writes ``report.md`` and
``sim2sim.csv`` into ``--output`` (the variant files go into ``<output>/models/``).

Examples:
    python scripts/sim2sim.py --output docs/results/sim2sim_shipped_mixed
    python scripts/sim2sim.py --variants pgs_50 --extra-model my_jvrc1.xml --tasks jvrc_forward --steps 2000
"""

from __future__ import annotations

import argparse
import sys

import envs
from envs.robot.adapter import ModelFileError
from humam_legged.evaluation.evaluate import EVAL_TASKS
from humam_legged.evaluation.sim2sim import VARIANTS
from humam_legged.evaluation.sim2sim_report import SHIPPED, Sim2SimSettings, sim2sim
from humam_legged.rl.errors import TrainingError


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--policies", nargs="+", default=[str(s) for s in SHIPPED], help="ONNX files (default: shipped)")
    p.add_argument("--variants", nargs="+", default=list(VARIANTS), help=f"of: {', '.join(VARIANTS)}")
    p.add_argument("--extra-model", nargs="+", default=[], metavar="PATH.xml", help="other MJCF files to include")
    p.add_argument("--tasks", nargs="+", default=list(EVAL_TASKS), help=f"of: {', '.join(envs.TASKS)}")
    p.add_argument("--steps", type=int, default=4000, help="control steps per task, model and policy")
    p.add_argument("--num-envs", type=int, default=10)
    p.add_argument("--output", default="sim2sim", help="report directory (default: sim2sim)")
    args = p.parse_args(argv)
    command = "python scripts/sim2sim.py " + " ".join(sys.argv[1:] if argv is None else argv)
    try:
        sim2sim(Sim2SimSettings(**vars(args)), command)
    except (ModelFileError, TrainingError, ValueError, FileNotFoundError) as err:
        p.exit(2, f"{p.prog}: error: {err}\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
