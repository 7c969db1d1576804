"""Evaluate trained policies: reward decomposition, joint torques, energy and task success per task.

Each policy (an ``.onnx`` file or a training run directory, exported and verified first) is rolled out with
fixed seeds and domain randomization off, for ``--steps`` control steps per task spread over ``--num-envs``
envs. Writes ``report.md``, CSVs and PNGs (torque profiles, foot trajectories) into ``--output``.

Examples:
    python scripts/evaluate.py logs/jvrc_forward/<run> --output eval/forward
    python scripts/evaluate.py mamba.onnx mlp.onnx --labels mamba mlp --tasks jvrc_forward jvrc_standing
    python scripts/evaluate.py policy.onnx --tasks jvrc_curved --plans-file my_plans.txt
    python scripts/evaluate.py policy.onnx --model other_jvrc1.xml        # on another MJCF of the robot
    python scripts/evaluate.py mamba.onnx mlp.onnx --sweep push_side friction --output eval/robustness
    python scripts/evaluate.py mamba.onnx --deployment --output eval/deployment   # latency, pushes, friction goals
"""

from __future__ import annotations

import argparse
import sys

import envs
from humam_legged.evaluation.command import SWEEP_EPISODES, EvaluateSettings, evaluate
from humam_legged.evaluation.deployment import DISTURBANCE_EPISODES
from humam_legged.evaluation.evaluate import EVAL_TASKS
from humam_legged.evaluation.robustness import SWEEPS
from humam_legged.rl.checkpoints import add_trust_argument
from humam_legged.rl.errors import TrainingError


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("policies", nargs="+", help=".onnx files or run directories")
    p.add_argument("--checkpoint", help="checkpoint of the run directories: file name or iteration (default newest)")
    add_trust_argument(p)
    p.add_argument("--labels", nargs="+", help="one name per policy (default: file or run name)")
    p.add_argument("--tasks", nargs="+", default=list(EVAL_TASKS), help=f"of: {', '.join(envs.TASKS)}")
    p.add_argument("--steps", type=int, default=10_000, help="control steps per task and policy (default 10000)")
    p.add_argument("--num-envs", type=int, default=25, help="envs stepped together (default 25)")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--domain-rand", action="store_true", help="evaluate with domain randomization on")
    p.add_argument("--plans-file", default="", help="plan file for jvrc_curved (our .npz or the text format)")
    p.add_argument(
        "--episode-length", type=int, help="control steps per episode (default: the policy's, 400); e.g. 1200 "
        "walks past the end of the 20-step plans and shows whether the robot then stands"
    )  # fmt: skip
    p.add_argument(
        "--set", action="append", default=[], metavar="KEY=VALUE",
        help="env config override for every task, e.g. domain_rand.push_force=0 (with --domain-rand)",
    )  # fmt: skip
    p.add_argument(
        "--latency-ms", type=float, default=0.0, metavar="MS", help="action latency: each action reaches the servos "
        "MS ms (whole 1 ms physics steps) after its observation; the previous target holds until then (default 0)"
    )  # fmt: skip
    p.add_argument("--model", default="", metavar="PATH.xml", help="another MJCF of JVRC-1 to evaluate on (adapted)")
    p.add_argument("--keep-actuators", action="store_true", help="with --model: keep its own leg servos")
    p.add_argument(
        "--acceptance", action="store_true", help="also run the acceptance checks (randomization, unseen plans, "
        "plan end; humam_legged/evaluation/acceptance.py) and write acceptance_<label>.md"
    )  # fmt: skip
    p.add_argument(
        "--sweep", nargs="*", metavar="DISTURBANCE", help="instead: the robustness report, each disturbance on its "
        f"own (default all of: {', '.join(SWEEPS)}); humam_legged/evaluation/robustness.py"
    )  # fmt: skip
    p.add_argument("--sweep-task", default="jvrc_forward", help="task of the sweep (default jvrc_forward)")
    p.add_argument(
        "--sweep-episodes", type=int, default=None, help="episodes per disturbance point (default "
        f"{SWEEP_EPISODES} for --sweep, {DISTURBANCE_EPISODES} for --deployment)"
    )  # fmt: skip
    p.add_argument(
        "--sweep-with", nargs="+", default=[], metavar="CSV", help="with --sweep: draw the policies of earlier "
        "sweeps (their robustness.csv; same task and episodes) dashed beside these, without rerunning them"
    )  # fmt: skip
    p.add_argument(
        "--deployment", action="store_true", help="instead: the deployment checks (20 ms latency, 30 N·s pushes, "
        "friction 0.3 on forward and curved walking; the reference randomization on every task; "
        "humam_legged/evaluation/deployment.py), deployment_<label>.md"
    )  # fmt: skip
    p.add_argument(
        "--randomized-episodes", type=int, default=100, help="with --deployment: episodes per task under the "
        "reference randomization (default 100)"
    )  # fmt: skip
    p.add_argument("--output", default="eval", help="report directory (default: eval)")
    args = p.parse_args(argv)
    command = "python scripts/evaluate.py " + " ".join(sys.argv[1:] if argv is None else argv)
    try:
        evaluate(EvaluateSettings(**vars(args)), command)
    except (TrainingError, ValueError, FileNotFoundError, RuntimeError) as err:
        p.exit(2, f"{p.prog}: error: {err}\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
