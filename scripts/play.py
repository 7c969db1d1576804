"""Replay a trained policy deterministically: summary, per-step trace, plots, and optionally a video or viewer.

Examples:
    python scripts/play.py --task jvrc_forward --pretrained             # the shipped Mamba policy, no training
    python scripts/play.py --task jvrc_forward --pretrained mlp         # the shipped MLP baseline
    python scripts/play.py --task jvrc_forward                          # newest run of the task
    python scripts/play.py --task jvrc_forward --load-run <run> --checkpoint 500 --episodes 3
    python scripts/play.py --checkpoint path/to/model_500.pt            # a checkpoint file (config.yaml beside it)
    python scripts/play.py --onnx policy.onnx --video walk.mp4           # exported policy, torch-free loop
    python scripts/play.py --pretrained --task jvrc_curved --model other_jvrc1.xml   # on another MJCF
    python scripts/play.py --task jvrc_forward --viewer                  # interactive viewer (needs a display)

Writes ``trace_<episode>.npz`` (time, pelvis pose, soles, targets, contact forces, joint positions, velocities,
torques, weighted reward terms) and ``foot_trajectory.png`` / ``joint_torques.png`` into ``--out-dir``
(default: ``play/<task>`` beside the replayed checkpoint or ONNX file, ``play/pretrained_<policy>/<task>`` for a
shipped policy), after removing an older replay's traces and plots from it.
"""

from __future__ import annotations

import argparse
import sys

from humam_legged.policy.replay import choose_gl_backend

RENDERING_FLAGS = ("--video", "--contact-sheet")
if any(a.split("=")[0] in RENDERING_FLAGS for a in sys.argv[1:]) and __name__ == "__main__":
    # MuJoCo binds its OpenGL platform when it is first imported, so choose it before any import of mujoco.
    try:
        choose_gl_backend()
    except RuntimeError as err:
        print(f"play.py: error: {err}", file=sys.stderr)
        sys.exit(2)

import envs  # noqa: E402 (after the GL choice)
from humam_legged.policy.play import PlaySettings, play, shipped_policies  # noqa: E402
from humam_legged.rl.checkpoints import add_trust_argument  # noqa: E402
from humam_legged.rl.errors import TrainingError  # noqa: E402


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--task", help=f"one of: {', '.join(envs.TASKS)} (default: the run's task)")
    p.add_argument("--log-dir", default="logs")
    p.add_argument("--load-run", help="run directory name or path (default: newest run of --task)")
    p.add_argument(
        "--checkpoint", help="a checkpoint file (its folder is the run unless --load-run), or an iteration or "
        "model_<it>.pt name within the run (default: newest)"
    )  # fmt: skip
    add_trust_argument(p)
    p.add_argument("--onnx", help="replay an exported .onnx policy instead (torch-free loop)")
    p.add_argument(
        "--pretrained", nargs="?", const="mamba", metavar="POLICY",
        help=f"replay a policy shipped in resources/policies/: {', '.join(shipped_policies())} (default mamba)",
    )  # fmt: skip
    p.add_argument("--episodes", type=int, default=1)
    p.add_argument("--steps", type=int, help="control steps per episode (default: the task's episode length)")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--domain-rand", action="store_true", help="randomize friction, masses, gains, damping")
    p.add_argument(
        "--video", help="write an mp4 of the first episode only (offscreen rendering); a bare file name goes into "
        "--out-dir, beside the traces"
    )  # fmt: skip
    p.add_argument("--contact-sheet", help="write a PNG of the first episode only, one frame per second (as --video)")
    p.add_argument("--viewer", action="store_true", help="open MuJoCo's interactive viewer")
    p.add_argument("--model", metavar="PATH.xml", help="another MJCF of JVRC-1 to run on (adapted, see README)")
    p.add_argument("--keep-actuators", action="store_true", help="with --model: keep its own leg servos")
    p.add_argument(
        "--latency-ms", type=float, default=0.0, metavar="MS", help="action latency: each action reaches the servos "
        "MS ms (whole physics steps) after its observation; the previous target holds until then (default 0)"
    )  # fmt: skip
    p.add_argument("--out-dir", help="where traces and plots go (an older replay's are removed from it first)")
    args = p.parse_args(argv)
    try:
        play(PlaySettings(**vars(args)))
    except (TrainingError, ValueError, FileNotFoundError, RuntimeError) as err:
        p.exit(2, f"{p.prog}: error: {err}\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
