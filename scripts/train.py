"""Train a HuMam (Mamba) or MLP policy on a footstep task with rsl-rl's PPO (JVRC-1, or ``--robot h1``).

Examples:
    python scripts/train.py --task jvrc_forward
    python scripts/train.py --task jvrc_mixed --robot h1               # Unitree H1 (or a folder, or its robot.yaml)
    python scripts/train.py --task jvrc_mixed --policy mlp --preset paper --seed 1
    python scripts/train.py --task jvrc_forward --set algorithm.learning_rate=3e-4 --set env.domain_rand.enabled=false
    python scripts/train.py --task jvrc_forward --resume                # newest run of the task, newest checkpoint
    python scripts/train.py --task jvrc_mixed --preset robust --init-from docs/results/mamba_fast_s6_mixed/model_3305.pt
    torchrun --nproc_per_node=2 scripts/train.py --task jvrc_forward   # one batched env per rank, gloo on CPU
"""

from __future__ import annotations

import argparse
import sys

import envs
from envs.robot.spec import load_robot
from humam_legged.rl.checkpoints import add_trust_argument
from humam_legged.rl.config import POLICIES, presets
from humam_legged.rl.errors import TrainingError
from humam_legged.rl.launch import TrainSettings, run_training
from humam_legged.rl.training import MAX_AUTO_RANKS


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--task", default="jvrc_forward", help=f"one of: {', '.join(envs.TASKS)}")
    p.add_argument("--policy", default="mamba", help=f"one of: {', '.join(POLICIES)}")
    p.add_argument("--robot", help="robot name, folder or robot.yaml (default jvrc1; same as --set env.sim.robot=)")
    p.add_argument("--preset", default="fast", help=f"one of: {', '.join(presets())}")
    p.add_argument("--num-envs", type=int, help="envs per process (overrides the preset)")
    p.add_argument("--max-iterations", type=int, help="total PPO iterations of the run; a resumed run continues to it")
    p.add_argument("--seed", type=int, help="seed of env and learner (default 0; a resumed run keeps its own)")
    p.add_argument("--device", help="torch device of the learner, e.g. cpu or cuda:0 (default cpu)")
    p.add_argument("--log-dir", default="logs", help="root of the run directories (logs/<task>/<time>_<name>)")
    p.add_argument("--run-name", default="", help="suffix of the run directory")
    p.add_argument("--resume", action="store_true", help="continue a run (in its own directory)")
    p.add_argument("--load-run", help="run directory name or path to resume (default: newest of the task)")
    p.add_argument("--checkpoint", help="checkpoint file name or iteration (default: newest)")
    add_trust_argument(p)
    p.add_argument(
        "--init-from", metavar="PATH.pt", help="start a new run from this checkpoint's actor, critic and optimizer "
        "(a fine-tune, e.g. of a shipped policy under another preset; same policy and observations)"
    )  # fmt: skip
    p.add_argument("--set", action="append", default=[], metavar="KEY=VALUE", help="override any config field")
    p.add_argument("--verbose", action="store_true", help="print rsl-rl's summary of the actor and critic models")
    p.add_argument(
        "--ranks", type=int, help=f"training processes on CPU, the envs split between them (default: one per core, "
        f"at most {MAX_AUTO_RANKS}; a resumed run keeps its own; 1: train in this process). Under torchrun, ignored"
    )  # fmt: skip
    return p


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    robot = vars(args).pop("robot")
    try:
        if robot is not None:
            load_robot(robot)  # a bad name fails here, in one line
            args.set.append(f"env.sim.robot={robot}")
        return run_training(TrainSettings(**vars(args)), __file__, sys.argv[1:] if argv is None else argv)
    except (TrainingError, ValueError, FileNotFoundError) as err:
        parser.exit(2, f"{parser.prog}: error: {err}\n")


if __name__ == "__main__":
    sys.exit(main())
