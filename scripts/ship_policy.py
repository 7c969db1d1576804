"""Ship a trained policy under ``resources/policies/<name>/`` for ``play.py --pretrained <name>``.

Copies the run's ``config.yaml`` and one checkpoint, exports and verifies ``policy.onnx``, evaluates it on the
five evaluation tasks and writes ``summary.md``. What it ships loads with torch's safe loader: a checkpoint the
safe loader refuses is shipped, with ``--trust-checkpoint``, as a copy of its weights, optimizer state and iteration
alone.

Example:
    python scripts/ship_policy.py logs/jvrc_forward/<run> --name mamba --checkpoint 2500
"""

from __future__ import annotations

import argparse
import shutil
import sys
from pathlib import Path

from humam_legged.evaluation.evaluate import EVAL_TASKS, evaluate_policy
from humam_legged.evaluation.report import policy_summary
from humam_legged.policy.metadata import export_run, load_run
from humam_legged.rl.checkpoints import CHECKPOINT_KEYS, add_trust_argument, read_checkpoint
from humam_legged.rl.errors import TrainingError
from humam_legged.rl.training import find_checkpoint

ROOT = Path(__file__).resolve().parent.parent


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("run", help="training run directory")
    p.add_argument("--name", required=True, help="name under resources/policies (e.g. mamba, mlp)")
    p.add_argument("--checkpoint", help="checkpoint file name or iteration (default: newest)")
    add_trust_argument(p)
    p.add_argument("--note", default="", help="a line on where the policy comes from, for summary.md")
    p.add_argument("--steps", type=int, default=10_000, help="evaluation control steps per task")
    p.add_argument("--dest", default=str(ROOT / "resources" / "policies"), help="where <name>/ is written")
    args = p.parse_args(argv)
    try:
        run = Path(args.run)
        if not (run / "config.yaml").is_file():
            raise TrainingError(f"{run} is not a run directory (no config.yaml)")
        checkpoint = find_checkpoint(run, args.checkpoint)
        # a bad config or checkpoint is named here, not as its staged copy
        load_run(run, str(checkpoint), args.trust_checkpoint)
        if not args.name or "/" in args.name or args.name.startswith("."):
            raise ValueError(f"invalid policy name {args.name!r}: use a plain directory name such as mamba")
        out = Path(args.dest) / args.name
        if out.resolve() in (run.resolve(), *run.resolve().parents):
            raise ValueError(f"{run} lies inside {out}: ship from a training run, not from the shipped copy")
        staged = Path(args.dest) / f".{args.name}.partial"  # the shipped policy is replaced only on success
        if staged.exists():
            shutil.rmtree(staged)
        staged.mkdir(parents=True)
        shutil.copy(run / "config.yaml", staged / "config.yaml")
        if args.trust_checkpoint:  # ship only what the safe loader reads, so that no one else has to trust it
            import torch

            saved = read_checkpoint(checkpoint, trust=True)
            torch.save({**{k: saved[k] for k in CHECKPOINT_KEYS}, "infos": None}, staged / checkpoint.name)
        else:
            shutil.copy(checkpoint, staged / checkpoint.name)
        check = export_run(staged, staged / "policy.onnx")
        results, _ = evaluate_policy(staged / "policy.onnx", EVAL_TASKS, total_steps=args.steps, num_envs=25)
        text = policy_summary(args.name, results, args.steps, 25)
        source = f"Source: run `{run.resolve().name}`, `{checkpoint.name}`. {args.note}".strip()
        worst = max(value for key, value in check.items() if key.startswith("max_abs_err"))
        over = f" over a {check['steps']}-step rollout, the state carried" if "steps" in check else ""
        check_line = f"ONNX check: max error {worst:.1e}{over}."
        (staged / "summary.md").write_text(text.replace("\n\n", f"\n\n{source}\n\n{check_line}\n\n", 1))
        if out.exists():
            shutil.rmtree(out)
        staged.rename(out)
        print((out / "summary.md").read_text())
    except (TrainingError, ValueError, FileNotFoundError, RuntimeError) as err:
        p.exit(2, f"{p.prog}: error: {err}\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
