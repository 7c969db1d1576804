"""Replay of one policy (a run's checkpoint, a checkpoint file, an ONNX file or a shipped policy): deterministic
episodes with a summary line each, a trace per episode, plots, and optionally a video, a contact sheet or the viewer.

Where the output goes (``output_root``): next to what was replayed, in ``play/<task>/`` beside the checkpoint or
ONNX file; a shipped policy's replay goes to ``play/pretrained_<name>/<task>/`` under the working directory,
never into ``resources/``. A replay first removes an older replay's traces and plots from its folder, so what
is there afterwards is one replay's.
"""

from __future__ import annotations

import dataclasses
import os
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np

import envs
from envs.choices import check_choice
from envs.robot.model import robot_of
from envs.task.episodes import EpisodeSampler
from humam_legged.policy.deploy import OnnxPolicy, rollout
from humam_legged.policy.metadata import policy_env
from humam_legged.policy.replay import (
    FrameSampler,
    VideoRecorder,
    camera_for,
    plot_trace,
    save_contact_sheet,
    save_trace,
)

PROJECT_ROOT = Path(__file__).resolve().parents[2]
SHIPPED = PROJECT_ROOT / "resources" / "policies"
REPLAY_FILES = ("trace_*.npz", "foot_trajectory.png", "joint_torques.png")
"""What a replay writes into its folder (and removes from it first)."""


@dataclass
class PlaySettings:
    """What to replay and how (the fields of ``scripts/play.py``'s flags).

    Attributes:
        task: Task to replay on (default: the policy's own).
        log_dir, load_run: Where runs live, and the run (name or path; default: the newest run of ``task``).
        checkpoint: An iteration or ``model_<it>.pt`` name within the run, or the path of a checkpoint file
            (whose folder is then the run, unless ``load_run`` names one).
        trust_checkpoint: Read the checkpoint with torch's full unpickler instead of its safe loader.
        onnx: An exported ``.onnx`` file instead (torch-free loop). pretrained: a shipped policy's name instead.
        episodes, steps, seed: Episodes to replay, control steps per episode (None: the task's episode length),
            and the seed of episode ``i`` (``seed + i``).
        domain_rand: One draw of the env's randomization per episode.
        video, contact_sheet: mp4 / PNG of the first episode (a bare file name goes into ``out_dir``, beside the
            traces). viewer: MuJoCo's interactive viewer.
        model, keep_actuators: Another MJCF of the robot (adapted), keeping its own leg servos or not.
        latency_ms: Action latency (whole physics steps).
        out_dir: Where traces and plots go (default: ``output_root``).
    """

    task: str | None = None
    log_dir: str = "logs"
    load_run: str | None = None
    checkpoint: str | None = None
    trust_checkpoint: bool = False
    onnx: str | None = None
    pretrained: str | None = None
    episodes: int = 1
    steps: int | None = None
    seed: int = 0
    domain_rand: bool = False
    video: str | None = None
    contact_sheet: str | None = None
    viewer: bool = False
    model: str | None = None
    keep_actuators: bool = False
    latency_ms: float = 0.0
    out_dir: str | None = None


def shipped_policies() -> list[str]:
    """Names of the policies shipped in ``resources/policies``."""
    return sorted(p.name for p in SHIPPED.glob("*") if (p / "config.yaml").is_file())


def output_root(replayed: str | Path) -> Path:
    """The ``play`` folder of a replayed checkpoint or ONNX file: beside it, or ``play/pretrained_<name>`` (under
    the working directory) for a file of a shipped policy, since ``resources/`` holds only what is tracked."""
    path = Path(replayed).resolve()
    if path.is_relative_to(SHIPPED.resolve()):
        return Path("play") / f"pretrained_{path.relative_to(SHIPPED.resolve()).parts[0]}"
    return Path(replayed).parent / "play"


def find_replayed_checkpoint(
    log_dir: str | Path, task: str | None, load_run: str | None, checkpoint: str | None
) -> tuple[Path, Path]:
    """(run directory, checkpoint file) to replay.

    A ``checkpoint`` that is an existing file (other than an iteration, or a bare name that ``load_run`` also
    holds) is that file, as IsaacLab's ``--checkpoint`` is; its folder is the run (``config.yaml``) unless
    ``load_run`` names one. Otherwise an iteration or a ``model_<it>.pt`` name selects within the run
    (``load_run``, else the newest run of ``task``).

    Raises:
        TrainingError: No such run or checkpoint.
    """
    from humam_legged.rl.errors import TrainingError
    from humam_legged.rl.training import find_checkpoint, find_run

    task_dir = Path(log_dir) / (task or "")
    named_path = checkpoint and not checkpoint.isdigit() and Path(checkpoint).parent != Path(".")
    if named_path and not Path(checkpoint).is_file() and not (load_run and (Path(log_dir) / load_run).is_dir()):
        raise TrainingError(f"checkpoint {checkpoint}: no such file")
    if checkpoint and not checkpoint.isdigit() and Path(checkpoint).is_file():
        if not load_run:
            run_dir = Path(checkpoint).parent
            if not (run_dir / "config.yaml").is_file():
                raise TrainingError(
                    f"checkpoint {checkpoint}: no config.yaml beside it; pass --load-run with the run it belongs to"
                )
            return run_dir, Path(checkpoint)
        run_dir = find_run(task_dir, load_run)
        bare = Path(checkpoint).name == checkpoint
        return run_dir, run_dir / checkpoint if bare and (run_dir / checkpoint).is_file() else Path(checkpoint)
    run_dir = find_run(task_dir, load_run)
    return run_dir, find_checkpoint(run_dir, checkpoint)


class TorchStep:
    """A checkpoint's deterministic export module as a numpy policy (B, num_obs) -> (B, num_joints); a memory
    policy's state is kept between calls as ``OnnxPolicy`` keeps it (``reset`` at each episode start)."""

    def __init__(self, module, source: str) -> None:
        from humam_legged.policy.state import RecurrentState

        self.module = module
        spec = getattr(module, "spec", None)
        self.memory = None if spec is None else RecurrentState(spec.names, spec.shapes, source)

    def reset(self, envs: int | np.ndarray) -> None:
        if self.memory is not None:
            self.memory.reset(envs)

    def __call__(self, obs: np.ndarray) -> np.ndarray:
        import torch

        with torch.inference_mode():
            x = torch.from_numpy(np.asarray(obs, dtype=np.float32))
            if self.memory is None:
                return self.module(x).numpy()
            actions, *state = self.module(x, *(torch.from_numpy(p) for p in self.memory.inputs(x.shape[0])))
            self.memory.update([part.numpy().copy() for part in state])
            return actions.numpy()


def torch_policy(run_dir: Path, checkpoint: Path, trust_checkpoint: bool = False):
    """(run config, metadata, numpy policy) of a checkpoint; the metadata is what its exported ONNX file would
    carry. ``run_dir`` gives the config the checkpoint is rebuilt with."""
    from humam_legged.policy.export import onnx_module
    from humam_legged.policy.metadata import load_run, onnx_metadata

    cfg, runner, path = load_run(run_dir, str(checkpoint), trust_checkpoint)
    module = onnx_module(runner.get_inference_policy()).eval()
    print(f"policy: {path} ({cfg.policy})")
    return cfg, onnx_metadata(cfg, run_dir, runner.current_learning_iteration, path), TorchStep(module, str(path))


def clear_replay(out_dir: Path) -> int:
    """Remove an older replay's traces and plots from ``out_dir``; returns how many files went."""
    old = [p for pattern in REPLAY_FILES for p in out_dir.glob(pattern) if p.is_file()]
    for path in old:
        path.unlink()
    return len(old)


def play(settings: PlaySettings) -> Path:
    """Replay ``settings``' policy; returns the folder of its traces and plots.

    Raises:
        TrainingError: No such run or checkpoint.
        ValueError: A bad choice (task, shipped policy), flags that do not go together, a checkpoint of another
            policy, a model file that cannot be adapted.
        FileNotFoundError: A missing ONNX file.
        RuntimeError: No display for the viewer, or no offscreen GL for a video or contact sheet.
    """
    s = dataclasses.replace(settings)
    if s.task is not None:
        check_choice("task", s.task, envs.TASKS)
    if s.pretrained is not None:
        check_choice("shipped policy", s.pretrained, shipped_policies())
        if s.load_run or s.onnx:
            raise ValueError("--pretrained replaces --load-run and --onnx; pass only one of them")
        s.load_run = str(SHIPPED / s.pretrained)
    if s.onnx:
        if not Path(s.onnx).is_file():
            raise FileNotFoundError(f"ONNX file not found: {s.onnx}")
        policy = OnnxPolicy(s.onnx)
        spec = policy.env(s.task)
        out_root = output_root(s.onnx)
        print(f"policy: {s.onnx} ({spec.policy}, onnxruntime)")
    else:
        task = s.task or ("jvrc_forward" if s.load_run is None else None)
        run_dir, checkpoint = find_replayed_checkpoint(s.log_dir, task, s.load_run, s.checkpoint)
        cfg, metadata, policy = torch_policy(run_dir, checkpoint, s.trust_checkpoint)
        spec = policy_env(metadata, s.task, source=str(run_dir))
        if spec.task == cfg.task:  # on its own task a run replays with all of its env config, not only the metadata's
            spec = dataclasses.replace(spec, env=cfg.env)
        out_root = output_root(checkpoint)
    env_cfg = replay_env(spec.env, s)
    sampler = EpisodeSampler(env_cfg)
    warn_untrained_modes(sampler.modes, spec.trained_modes)
    steps = s.steps or env_cfg.episode_length
    out_dir = Path(s.out_dir) if s.out_dir else out_root / env_cfg.task
    out_dir.mkdir(parents=True, exist_ok=True)
    removed = clear_replay(out_dir)
    if removed:
        print(f"removed {removed} files of an older replay from {out_dir}")
    # a bare file name goes beside the traces and plots; a path with a folder is where the user put it
    s.video, s.contact_sheet = (
        str(out_dir / name) if name and Path(name).parent == Path(".") else name for name in (s.video, s.contact_sheet)
    )
    if (s.video or s.contact_sheet) and "MUJOCO_GL" not in os.environ:
        raise RuntimeError("set MUJOCO_GL (egl or osmesa) before mujoco is imported, or run play.py as a script")

    viewer = open_viewer() if s.viewer else None
    pngs: list[Path] = []
    for episode in range(s.episodes):
        drawn = sampler.draw(np.random.default_rng(s.seed + episode), 1)
        mode, phase = drawn.mode_name(0), int(drawn.phase[0])
        plan = drawn.plans[0, : drawn.lengths[0]]
        model = randomized_model(env_cfg, s.seed + episode) if s.domain_rand else None
        recorder = sheet = None
        if (s.video or s.contact_sheet) and episode == 0:
            from envs.robot.model import load_model

            model = model if model is not None else load_model(env_cfg.sim)
            camera = camera_for(mode, model, robot_of(env_cfg.sim).pelvis)
            recorder = VideoRecorder(model, s.video, camera=camera) if s.video else None
            every = int(round(1.0 / env_cfg.sim.control_dt))
            sheet = FrameSampler(model, every, camera=camera) if s.contact_sheet else None
        hooks = [h for h in (recorder, sheet, viewer and viewer_hook(viewer, env_cfg.sim.control_dt)) if h]
        trace = rollout(
            policy, plan, env=env_cfg, phase=phase, steps=steps, standing=mode == "standing", model=model,
            on_step=step_hooks(hooks),
        )  # fmt: skip
        if recorder is not None:
            recorder.close()
            only = f"; episode 0 of {s.episodes} only" if s.episodes > 1 else ""
            print(f"video: {s.video} ({recorder.frames} frames{only})")
        if sheet is not None:
            sheet.close()
            title = f"{env_cfg.task} ({mode}): one frame per second"
            only = f" (episode 0 of {s.episodes} only)" if s.episodes > 1 else ""
            print(f"contact sheet: {save_contact_sheet(sheet.frames, sheet.times, s.contact_sheet, title)}{only}")
        save_trace(trace, out_dir / f"trace_{episode}.npz")
        if episode == 0:
            pngs = plot_trace(trace, out_dir, robot_of(env_cfg.sim).leg_joints, title=f"({mode}, episode {episode})")
        print(
            f"episode {episode} [{mode}]: return {trace.reward.sum():.1f} over {len(trace.reward)} steps "
            f"({trace.reward.mean() if len(trace.reward) else 0:.3f}/step), targets reached {trace.targets_reached}, "
            f"{'fell' if trace.fell else 'no fall'}"
        )
    print(f"traces and plots in {out_dir}" + (f" ({', '.join(p.name for p in pngs)})" if pngs else ""))
    if viewer is not None:
        viewer.close()
    return out_dir


def replay_env(env_cfg, s: PlaySettings):
    """The policy's env config with the replay's model file and latency."""
    from envs.config import apply_overrides, latency_steps

    if s.keep_actuators and not s.model:
        raise ValueError("--keep-actuators applies to --model")
    if s.model:
        from envs.robot.model import load_model

        env_cfg = apply_overrides(env_cfg, {"sim.model_file": s.model, "sim.keep_actuators": s.keep_actuators})
        load_model(env_cfg.sim)  # a file it cannot adapt fails here, before any output
        print(f"model: {s.model} (adapted{', its own leg servos' if s.keep_actuators else ''})")
    if s.latency_ms:
        steps = latency_steps(s.latency_ms, env_cfg.sim.physics_dt)
        env_cfg = apply_overrides(env_cfg, {"sim.action_latency": steps})
        print(f"action latency: {s.latency_ms:g} ms ({steps} physics steps)")
    return env_cfg


def warn_untrained_modes(playing_modes: dict[str, float], trained_modes: dict[str, float] | None) -> None:
    """One warning line on stderr when the replay draws walking modes the policy was not trained on."""
    playing = {m for m, w in playing_modes.items() if w > 0}
    trained = {m for m, w in trained_modes.items() if w > 0} if trained_modes is not None else playing
    untrained = sorted(playing - trained)
    if untrained:
        print(
            f"warning: the policy was not trained on {', '.join(untrained)} walking (trained on: "
            f"{', '.join(sorted(trained))}); expect it to fail there",
            file=sys.stderr,
        )


def step_hooks(hooks: list[Callable]) -> Callable | None:
    """One ``on_step`` callback that calls each hook (None without hooks)."""
    if not hooks:
        return None

    def on_step(model, data, targets) -> None:
        for hook in hooks:
            hook(model, data, targets)

    return on_step


def randomized_model(env_cfg, seed: int):
    """A model with one draw of the env's domain randomization (friction, masses, gains, damping)."""
    from envs.batched.step_env import StepEnv
    from envs.config import apply_overrides

    cfg = apply_overrides(env_cfg, {"domain_rand.enabled": True})
    env = StepEnv(cfg, num_envs=1, seed=seed)
    return env.batch.get_model(0)


def open_viewer() -> _LazyViewer:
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


def viewer_hook(viewer: _LazyViewer, control_dt: float) -> Callable:
    """An ``on_step`` hook that shows each control step and waits out the rest of its ``control_dt`` (real time)."""

    def hook(model, data, targets) -> None:
        start = time.perf_counter()
        viewer.sync(model, data)
        time.sleep(max(0.0, control_dt - (time.perf_counter() - start)))

    return hook
