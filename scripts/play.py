"""Replay a trained policy deterministically: summary, per-step trace, plots, and optionally a video or viewer.

Examples:
    python scripts/play.py --task jvrc_forward --pretrained             # the shipped Mamba policy, no training
    python scripts/play.py --task jvrc_forward --pretrained mlp         # the shipped MLP baseline
    python scripts/play.py --task jvrc_forward                          # newest run of the task
    python scripts/play.py --task jvrc_forward --load-run <run> --checkpoint 500 --episodes 3
    python scripts/play.py --onnx policy.onnx --video walk.mp4           # exported policy, torch-free loop
    python scripts/play.py --pretrained --task jvrc_curved --model other_jvrc1.xml   # on another MJCF
    python scripts/play.py --task jvrc_forward --viewer                  # interactive viewer (needs a display)

Writes ``trace_<episode>.npz`` (time, pelvis pose, soles, targets, contact forces, joint positions, velocities,
torques, weighted reward terms) and ``foot_trajectory.png`` / ``joint_torques.png`` into ``--out-dir``
(default: ``<run>/play/<task>``, ``play/pretrained_<policy>/<task>``, or ``play/<task>`` next to an ONNX file).
"""

from __future__ import annotations

import argparse
import dataclasses
import os
import sys
import time
from pathlib import Path

import numpy as np

from humam_legged.policy.replay import (
    FrameSampler,
    VideoRecorder,
    choose_gl_backend,
    plot_trace,
    save_contact_sheet,
    save_trace,
)

RENDERING_FLAGS = ("--video", "--contact-sheet")
if any(a.split("=")[0] in RENDERING_FLAGS for a in sys.argv[1:]) and __name__ == "__main__":
    # MuJoCo binds its OpenGL platform when it is first imported, so choose it before any import of mujoco.
    try:
        choose_gl_backend()
    except RuntimeError as err:
        sys.exit(f"play.py: error: {err}")

import envs  # noqa: E402 (after the GL choice)
from envs.choices import check_choice  # noqa: E402
from envs.episodes import EpisodeSampler  # noqa: E402
from humam_legged.rl.checkpoints import add_trust_argument  # noqa: E402
from humam_legged.rl.training import TrainingError, find_run  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent
PRETRAINED = ROOT / "resources" / "policies"


def torch_policy(run_dir: Path, checkpoint: str | None, trust_checkpoint: bool = False):
    """(run config, metadata, numpy policy) of a run's checkpoint; the metadata is what its exported ONNX file would
    carry."""
    import torch

    from humam_legged.policy.export import onnx_module
    from humam_legged.policy.metadata import load_run, onnx_metadata

    cfg, runner, path = load_run(run_dir, checkpoint, trust_checkpoint)
    module = onnx_module(runner.get_inference_policy()).eval()
    print(f"policy: {path} ({cfg.policy})")

    def act(obs: np.ndarray) -> np.ndarray:
        with torch.inference_mode():
            return module(torch.from_numpy(obs)).numpy()

    return cfg, onnx_metadata(cfg, run_dir, runner.current_learning_iteration, path), act


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--task", help=f"one of: {', '.join(envs.TASKS)} (default: the run's task)")
    p.add_argument("--log-dir", default="logs")
    p.add_argument("--load-run", help="run directory name or path (default: newest run of --task)")
    p.add_argument("--checkpoint", help="checkpoint file name or iteration (default: newest)")
    add_trust_argument(p)
    p.add_argument("--onnx", help="replay an exported .onnx policy instead (torch-free loop)")
    p.add_argument(
        "--pretrained", nargs="?", const="mamba", metavar="POLICY",
        help=f"replay a policy shipped in {PRETRAINED.relative_to(ROOT)}/ (mamba, the default, or mlp)",
    )  # fmt: skip
    p.add_argument("--episodes", type=int, default=1)
    p.add_argument("--steps", type=int, help="control steps per episode (default: the task's episode length)")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--domain-rand", action="store_true", help="randomize friction, masses, gains, damping")
    p.add_argument("--video", help="write an mp4 of the first episode (offscreen rendering)")
    p.add_argument("--contact-sheet", help="write a PNG of the first episode, one frame per second")
    p.add_argument("--viewer", action="store_true", help="open MuJoCo's interactive viewer")
    p.add_argument("--model", metavar="PATH.xml", help="another MJCF of JVRC-1 to run on (adapted, see README)")
    p.add_argument("--keep-actuators", action="store_true", help="with --model: keep its own leg servos")
    p.add_argument(
        "--latency-ms", type=float, default=0.0, metavar="MS", help="action latency: each action reaches the servos "
        "MS ms (whole physics steps) after its observation; the previous target holds until then (default 0)"
    )  # fmt: skip
    p.add_argument("--out-dir", help="where traces and plots go")
    args = p.parse_args(argv)
    try:
        return replay(args)
    except (TrainingError, ValueError, FileNotFoundError, RuntimeError) as err:
        p.exit(2, f"{p.prog}: error: {err}\n")


def replay(args: argparse.Namespace) -> int:
    from humam_legged.policy.deploy import OnnxPolicy, rollout
    from humam_legged.policy.metadata import policy_env

    if args.task is not None:
        check_choice("task", args.task, envs.TASKS)
    if args.pretrained is not None:
        shipped = sorted(p.name for p in PRETRAINED.glob("*") if (p / "config.yaml").is_file())
        check_choice("shipped policy", args.pretrained, shipped)
        if args.load_run or args.onnx:
            raise ValueError("--pretrained replaces --load-run and --onnx; pass only one of them")
        args.load_run = str(PRETRAINED / args.pretrained)
    if args.onnx:
        if not Path(args.onnx).is_file():
            raise FileNotFoundError(f"ONNX file not found: {args.onnx}")
        policy = OnnxPolicy(args.onnx)
        spec = policy.env(args.task)
        out_root = Path(args.onnx).parent / "play"
        print(f"policy: {args.onnx} ({spec.policy}, onnxruntime)")
    else:
        if args.task is None and args.load_run is None:
            args.task = "jvrc_forward"
        run_dir = find_run(Path(args.log_dir) / (args.task or ""), args.load_run)
        cfg, metadata, policy = torch_policy(run_dir, args.checkpoint, args.trust_checkpoint)
        spec = policy_env(metadata, args.task, source=str(run_dir))
        if spec.task == cfg.task:  # on its own task a run replays with all of its env config, not only the metadata's
            spec = dataclasses.replace(spec, env=cfg.env)
        out_root = Path("play") / f"pretrained_{args.pretrained}" if args.pretrained else run_dir / "play"
    env_cfg, trained_modes = spec.env, spec.trained_modes
    if args.keep_actuators and not args.model:
        raise ValueError("--keep-actuators applies to --model")
    if args.model:
        from envs.config import apply_overrides
        from envs.robot import load_model

        env_cfg = apply_overrides(env_cfg, {"sim.model_file": args.model, "sim.keep_actuators": args.keep_actuators})
        load_model(env_cfg.sim)  # a file it cannot adapt fails here, before any output
        print(f"model: {args.model} (adapted{', its own leg servos' if args.keep_actuators else ''})")
    if args.latency_ms:
        from envs.config import apply_overrides, latency_steps

        steps = latency_steps(args.latency_ms, env_cfg.sim.physics_dt)
        env_cfg = apply_overrides(env_cfg, {"sim.action_latency": steps})
        print(f"action latency: {args.latency_ms:g} ms ({steps} physics steps)")
    sampler = EpisodeSampler(env_cfg)
    playing = {m for m, w in sampler.modes.items() if w > 0}
    trained = {m for m, w in trained_modes.items() if w > 0} if trained_modes is not None else playing
    untrained = sorted(playing - trained)
    if untrained:
        print(
            f"warning: the policy was not trained on {', '.join(untrained)} walking (trained on: "
            f"{', '.join(sorted(trained))}); expect it to fail there",
            file=sys.stderr,
        )
    steps = args.steps or env_cfg.episode_length
    out_dir = Path(args.out_dir) if args.out_dir else out_root / env_cfg.task
    out_dir.mkdir(parents=True, exist_ok=True)
    if (args.video or args.contact_sheet) and "MUJOCO_GL" not in os.environ:
        raise RuntimeError("set MUJOCO_GL (egl or osmesa) before mujoco is imported, or run play.py as a script")

    viewer = open_viewer() if args.viewer else None
    for episode in range(args.episodes):
        drawn = sampler.draw(np.random.default_rng(args.seed + episode), 1)
        mode, phase = drawn.mode_name(0), int(drawn.phase[0])
        plan = drawn.plans[0, : drawn.lengths[0]]
        model = randomized_model(env_cfg, args.seed + episode) if args.domain_rand else None
        recorder = sheet = None
        if (args.video or args.contact_sheet) and episode == 0:
            from envs.robot import load_model

            model = model if model is not None else load_model(env_cfg.sim)
            recorder = VideoRecorder(model, args.video) if args.video else None
            every = int(round(1.0 / env_cfg.sim.control_dt))
            sheet = FrameSampler(model, every) if args.contact_sheet else None
        hooks = [h for h in (recorder, sheet, viewer and viewer_hook(viewer, env_cfg.sim.control_dt)) if h]
        trace = rollout(
            policy, plan, env=env_cfg, phase=phase, steps=steps, standing=mode == "standing", model=model,
            on_step=(lambda m, d, t, hooks=hooks: [h(m, d, t) for h in hooks]) if hooks else None,
        )  # fmt: skip
        if recorder is not None:
            recorder.close()
            print(f"video: {args.video} ({recorder.frames} frames)")
        if sheet is not None:
            sheet.close()
            title = f"{env_cfg.task} ({mode}): one frame per second"
            print(f"contact sheet: {save_contact_sheet(sheet.frames, sheet.times, args.contact_sheet, title)}")
        save_trace(trace, out_dir / f"trace_{episode}.npz")
        pngs = plot_trace(trace, out_dir, title=f"({mode}, episode {episode})") if episode == 0 else []
        print(
            f"episode {episode} [{mode}]: return {trace.reward.sum():.1f} over {len(trace.reward)} steps "
            f"({trace.reward.mean() if len(trace.reward) else 0:.3f}/step), targets reached {trace.targets_reached}, "
            f"{'fell' if trace.fell else 'no fall'}"
        )
    print(f"traces and plots in {out_dir}" + (f" ({', '.join(p.name for p in pngs)})" if pngs else ""))
    if viewer is not None:
        viewer.close()
    return 0


def randomized_model(env_cfg, seed: int):
    """A model with one draw of the env's domain randomization (friction, masses, PD gains, damping)."""
    from envs.config import apply_overrides
    from envs.jvrc_env import JvrcStepEnv

    cfg = apply_overrides(env_cfg, {"domain_rand.enabled": True})
    env = JvrcStepEnv(cfg, num_envs=1, seed=seed)
    return env.batch.get_model(0)


def open_viewer():
    if not os.environ.get("DISPLAY") and sys.platform.startswith("linux"):
        raise RuntimeError("--viewer needs a display (DISPLAY is not set); use --video for offscreen rendering")
    import mujoco.viewer  # noqa: F401

    return _LazyViewer()


class _LazyViewer:
    """Opens the passive viewer on the first control step, once the episode's model and data exist."""

    def __init__(self) -> None:
        self.handle = None

    def sync(self, model, data) -> None:
        import mujoco.viewer

        if self.handle is None:
            self.handle = mujoco.viewer.launch_passive(model, data)
        self.handle.sync()

    def close(self) -> None:
        if self.handle is not None:
            self.handle.close()


def viewer_hook(viewer: _LazyViewer, control_dt: float):
    def hook(model, data, targets) -> None:
        start = time.perf_counter()
        viewer.sync(model, data)
        time.sleep(max(0.0, control_dt - (time.perf_counter() - start)))

    return hook


if __name__ == "__main__":
    sys.exit(main())
