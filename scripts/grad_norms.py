"""Where a run's PPO gradient goes: the surrogate and the value loss backpropagated apart, per parameter group.

One rollout of the run's own size with its policy (a checkpoint, or the fresh weights of its config with
``--init``), then the gradient norms of the first minibatches, by loss (surrogate, value, their sum) and by group
(policy head, the encoder shared with the critic, the critic), and what rsl-rl's per-model clipping does to them.
Nothing is trained or written.

Usage:
    python scripts/grad_norms.py docs/results/study_paper_20M_mixed/runs/mamba_seed1 [--checkpoint 400] [--init]
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from humam_legged.rl.checkpoints import add_trust_argument
from humam_legged.rl.errors import TrainingError


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("run", help="run directory (with config.yaml and model_*.pt)")
    parser.add_argument("--checkpoint", help="checkpoint file name or iteration (default: newest)")
    parser.add_argument("--init", action="store_true", help="the config's freshly initialized weights instead")
    parser.add_argument("--minibatches", type=int, default=20, help="minibatches measured (medians over them)")
    parser.add_argument("--seed", type=int, help="seed of the rollout and the initialization (default: the run's)")
    add_trust_argument(parser)
    args = parser.parse_args(argv)
    try:
        if args.minibatches < 1:
            raise ValueError(f"--minibatches must be >= 1, got {args.minibatches}")
        if args.init and args.checkpoint:
            raise ValueError("--init measures fresh weights; --checkpoint names trained ones: pass one")
        print(measure(Path(args.run), args))
    except (TrainingError, ValueError, FileNotFoundError) as err:
        parser.exit(2, f"{parser.prog}: error: {err}\n")
    return 0


def measure(run: Path, args: argparse.Namespace) -> str:
    from humam_legged.rl.config import from_yaml
    from humam_legged.rl.gradients import gradient_norms, gradient_table
    from humam_legged.rl.training import find_checkpoint, make_runner

    if not (run / "config.yaml").is_file():
        raise TrainingError(f"{run} is not a run directory (no config.yaml)")
    cfg = from_yaml(run / "config.yaml")
    cfg.seed = cfg.seed if args.seed is None else args.seed
    path = None if args.init else find_checkpoint(run, args.checkpoint)
    runner = make_runner(cfg, None, quiet=True)
    if path is not None:
        runner.load(str(path), trust=args.trust_checkpoint)
    norms = gradient_norms(runner, args.minibatches)
    weights = "fresh weights (--init)" if path is None else str(path)
    batch = cfg.runner.num_envs * cfg.runner.num_steps_per_env // cfg.algorithm.num_mini_batches
    head = (
        f"{run} ({cfg.policy}, preset {cfg.preset}), {weights}: medians over {args.minibatches} minibatches of {batch}"
    )
    return head + "\n\n" + gradient_table(norms, cfg.algorithm.max_grad_norm)


if __name__ == "__main__":
    sys.exit(main())
