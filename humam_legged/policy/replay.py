"""Replay of a policy: episode rollouts, offscreen video with footstep markers, traces and plots."""

from __future__ import annotations

import os
import subprocess
import sys
from dataclasses import asdict
from pathlib import Path

import numpy as np

GL_BACKENDS = ("egl", "osmesa")


def choose_gl_backend() -> str:
    """Pick an offscreen OpenGL backend that works here (``MUJOCO_GL`` if set, else EGL, then OSMesa).

    Each candidate is tried in a subprocess, since a failed GL context can take the process down with it.

    Raises:
        RuntimeError: One line: the ``MUJOCO_GL`` that was set cannot render here, or no backend can.
    """
    probe = "import mujoco; m = mujoco.MjModel.from_xml_string('<mujoco/>'); mujoco.Renderer(m, 8, 8).render()"
    chosen = os.environ.get("MUJOCO_GL")
    if chosen:
        result = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True, timeout=60)
        if result.returncode != 0:
            lines = [line.strip() for line in result.stderr.splitlines() if line.strip()]
            raise RuntimeError(
                f"MUJOCO_GL={chosen} cannot render here ({lines[-1] if lines else 'it failed'}); for offscreen "
                "rendering use MUJOCO_GL=egl or MUJOCO_GL=osmesa, or unset it to let this pick one"
            )
        return chosen
    for backend in GL_BACKENDS:
        env = {**os.environ, "MUJOCO_GL": backend}
        if backend == "osmesa":
            env["PYOPENGL_PLATFORM"] = "osmesa"
        result = subprocess.run([sys.executable, "-c", probe], env=env, capture_output=True, timeout=60)
        if result.returncode == 0:
            os.environ.update({k: v for k, v in env.items() if k in ("MUJOCO_GL", "PYOPENGL_PLATFORM")})
            return backend
    raise RuntimeError(
        "no offscreen OpenGL backend works here: install EGL (libegl1, libgl1-mesa-dri) or OSMesa "
        "(libosmesa6) and retry, or set MUJOCO_GL"
    )


TRACK_CAMERA = "track"  # the model's camera following the robot, side-on to forward walking
SIDEWAYS_VIEW = (150.0, -10.0, 3.2)  # azimuth (deg), elevation (deg), distance (m): a front view, 30 deg off


def camera_for(mode: str, model, pelvis: str):
    """The camera a video of a ``mode`` episode is shot from: the model's ``track`` camera, side-on, where the
    robot walks along x; for lateral walking, where side-on would show it walking towards the lens, a camera
    following the pelvis from the front and slightly to the side (``SIDEWAYS_VIEW``)."""
    import mujoco

    if mode != "lateral":
        return TRACK_CAMERA
    camera = mujoco.MjvCamera()
    camera.type = mujoco.mjtCamera.mjCAMERA_TRACKING
    camera.trackbodyid = model.body(pelvis).id
    camera.azimuth, camera.elevation, camera.distance = SIDEWAYS_VIEW
    return camera


class VideoRecorder:
    """Renders every control step from ``camera`` (a camera name or an ``MjvCamera``, see ``camera_for``), with the
    current footstep targets as markers."""

    def __init__(
        self, model, path: str | Path, width: int = 640, height: int = 480, fps: int = 40, camera=TRACK_CAMERA
    ) -> None:
        import imageio.v2 as imageio
        import mujoco

        self.renderer = mujoco.Renderer(model, height, width)
        self.camera = camera
        self.writer = imageio.get_writer(str(path), fps=fps, codec="libx264", quality=7, macro_block_size=8)
        self.frames = 0

    def __call__(self, model, data, targets: np.ndarray) -> None:
        self.writer.append_data(render_with_targets(self.renderer, data, targets, self.camera))
        self.frames += 1

    def close(self) -> None:
        self.writer.close()
        self.renderer.close()


def render_with_targets(renderer, data, targets: np.ndarray, camera=TRACK_CAMERA) -> np.ndarray:
    """(H, W, 3) uint8 frame from ``camera``, targets 1 (orange) and 2 (green) drawn as flat boxes."""
    import mujoco as mj

    renderer.update_scene(data, camera=camera)
    scene = renderer.scene
    for i, (x, y, z, yaw) in enumerate(targets[:2]):
        if scene.ngeom >= scene.maxgeom:
            break
        rgba = np.array([0.95, 0.55, 0.1, 0.8] if i == 0 else [0.2, 0.75, 0.3, 0.6], dtype=np.float32)
        c, s = np.cos(yaw), np.sin(yaw)
        mat = np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]], dtype=np.float64).reshape(-1)
        mj.mjv_initGeom(
            scene.geoms[scene.ngeom], mj.mjtGeom.mjGEOM_BOX, np.array([0.1, 0.05, 0.004]),
            np.array([x, y, z + 0.004]), mat, rgba,
        )  # fmt: skip
        scene.ngeom += 1
    return renderer.render()


class FrameSampler:
    """Keeps one rendered frame every ``every`` control steps (with its time), for a contact sheet."""

    def __init__(self, model, every: int, width: int = 240, height: int = 300, camera=TRACK_CAMERA) -> None:
        import mujoco

        self.renderer = mujoco.Renderer(model, height, width)
        self.camera = camera
        self.every = every
        self.frames: list[np.ndarray] = []
        self.times: list[float] = []
        self._step = 0

    def __call__(self, model, data, targets: np.ndarray) -> None:
        self._step += 1
        if self._step % self.every == 0:
            self.frames.append(render_with_targets(self.renderer, data, targets, self.camera))
            self.times.append(float(data.time))

    def close(self) -> None:
        self.renderer.close()


def save_contact_sheet(frames: list[np.ndarray], times: list[float], path: str | Path, title: str = "") -> Path:
    """A PNG grid of frames, each labelled with its time (s)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    if not frames:
        raise ValueError("no frames to put on a contact sheet (the episode ended before the first frame)")
    columns = min(5, len(frames))
    rows = -(-len(frames) // columns)
    height, width = frames[0].shape[:2]
    scale = 1.6 / width
    fig, axes = plt.subplots(rows, columns, figsize=(columns * width * scale, rows * height * scale + 0.4))
    for ax in np.atleast_1d(axes).reshape(-1):
        ax.axis("off")
    for ax, frame, t in zip(np.atleast_1d(axes).reshape(-1), frames, times, strict=False):
        ax.imshow(frame)
        ax.set_title(f"{t:.1f} s", fontsize=8, pad=2)
    if title:
        fig.suptitle(title, fontsize=9)
    fig.tight_layout(pad=0.3, rect=(0, 0, 1, 0.94 if title else 1))
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return path


def save_trace(trace, path: str | Path) -> None:
    """Write a ``deploy.Trace`` as ``.npz`` (one array per field)."""
    from envs.mdp.rewards import TERMS

    data = {k: np.asarray(v) for k, v in asdict(trace).items()}
    data["term_names"] = np.array(TERMS)
    np.savez_compressed(path, **data)


def plot_trace(trace, out_dir: str | Path, joints: tuple[str, ...], title: str = "") -> list[Path]:
    """PNGs of a trace: top view of the soles against the targets, and joint torques over time (``joints``: the
    robot's leg joints, the order of ``trace.torque``)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    fig, ax = plt.subplots(figsize=(7, 5))
    for side, color, name in ((0, "tab:red", "right sole"), (1, "tab:blue", "left sole")):
        ax.plot(trace.sole[:, side, 0], trace.sole[:, side, 1], color=color, lw=1.2, label=name)
    targets = np.unique(np.round(trace.targets[:, 0, :2], 4), axis=0)
    ax.scatter(targets[:, 0], targets[:, 1], marker="s", s=80, facecolors="none", edgecolors="k", label="targets")
    ax.plot(trace.qpos[:, 0], trace.qpos[:, 1], color="0.5", ls="--", lw=1, label="pelvis")
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_title(f"Foot trajectory {title}".strip())
    ax.legend(loc="best", fontsize=8)
    feet = out_dir / "foot_trajectory.png"
    fig.tight_layout()
    fig.savefig(feet, dpi=120)
    plt.close(fig)

    fig, axes = plt.subplots(2, 1, figsize=(9, 6), sharex=True)
    per_leg = len(joints) // 2
    for leg, ax in enumerate(axes):
        for j in range(per_leg):
            ax.plot(trace.time, trace.torque[:, per_leg * leg + j], lw=1, label=joints[per_leg * leg + j])
        ax.set_ylabel("torque (N·m)")
        ax.legend(loc="upper right", fontsize=7, ncol=3)
    axes[-1].set_xlabel("time (s)")
    axes[0].set_title(f"Joint torques {title}".strip())
    torques = out_dir / "joint_torques.png"
    fig.tight_layout()
    fig.savefig(torques, dpi=120)
    plt.close(fig)
    return [feet, torques]
