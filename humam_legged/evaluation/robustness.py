"""Robustness sweeps: how much of one disturbance a policy survives, each disturbance on its own.

Every point of a sweep runs ``episodes`` envs through one full episode each (deterministic policy, fixed seeds,
randomization off except the swept quantity) and scores each episode a *success* when it ends without a fall
and with at least 90 % of the targets the gait clock's pace allows reached, in whole targets (rounded down: an
episode of 9 reachable targets may miss one; standing: without a fall).

Disturbances (``SWEEPS``):

* ``push_side`` / ``push_front``: one impulse (N·s) on the pelvis per episode, at a random step in
  ``PUSH_WINDOW`` (so at a random gait phase), along the pelvis's lateral / forward axis with a random sign,
  spread over ``PUSH_DURATION``;
* ``friction``: the sliding friction of the floor and both feet;
* ``mass_scale``: the mass and inertia of every link; ``payload_kg``: a mass on the torso, 0.3 m above the pelvis;
* ``gain_scale``: the PD gains (kp and kd) the servos really have, against those the policy was trained with;
* ``latency_ms``: ms (whole 1 ms physics steps) between an observation and its action reaching the servos, the
  previous target holding until then (``SimConfig.action_latency``; 25 ms is one control step);
* ``noise_scale``: observation noise, in multiples of the training noise (the layout's ``noise_std``).

Every point also counts foot slides (``touchdown_slides``): how far each sole travels in the ``SLIDE_WINDOW``
control steps after it lands, and the share of landings that slide more than ``SLIDE_DISTANCE`` (it rises as
the friction falls).

The model-side disturbances are edits of our MJCF with ``MjSpec``, run through ``envs.robot.adapter`` (so the
nominal point of every sweep is the same adapted model).
"""

from __future__ import annotations

import csv
import tempfile
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import mujoco
import numpy as np

from envs.config import EnvConfig, apply_overrides, latency_steps
from envs.mdp.observations import quat_to_mat
from envs.robot.model import robot_of
from envs.robot.spec import RobotSpec
from humam_legged.evaluation.sim2sim import scale_link_masses
from humam_legged.policy.state import start_episodes

PUSH_WINDOW = (80, 280)  # control steps: 2–7 s into the 10 s episode
PUSH_DURATION = 4  # control steps (0.1 s at 40 Hz)
SUCCESS_REACHED = 0.9  # of the reachable targets
SURVIVAL = 0.9  # "survives" a disturbance: at least this share of episodes succeed
PAYLOAD_HEIGHT = 0.3  # m above the pelvis origin: the torso
TOUCHDOWN_LOAD = 0.1  # of the robot's weight: a foot bearing more is on the ground
SLIDE_WINDOW = 3  # control steps after a touchdown (75 ms at 40 Hz) over which the sole's travel is summed
SLIDE_DISTANCE = 0.05  # m: a landing whose sole travels further in SLIDE_WINDOW slid
STANCE_LOAD = 0.3  # of the robot's weight: a foot bearing more at both ends of a control step is in stance
STANCE_SLIP = 0.01  # m per control step (0.4 m/s at 40 Hz): a stance foot whose sole travels further slips


@dataclass(frozen=True)
class Sweep:
    """One disturbance: its axis label, the values swept, the nominal value, and which way is harder."""

    label: str
    values: tuple[float, ...]
    nominal: float
    harder: str  # "up" or "down": the direction in which the disturbance grows


SWEEPS: dict[str, Sweep] = {
    "push_side": Sweep("impulse on the pelvis from the side (N·s)", (0, 10, 20, 30, 40, 50, 60), 0, "up"),
    "push_front": Sweep("impulse on the pelvis from the front or back (N·s)", (0, 10, 20, 30, 40, 50, 60), 0, "up"),
    "friction": Sweep("ground and foot friction", (0.1, 0.2, 0.3, 0.4, 0.6, 1.0), 1.0, "down"),
    "mass_scale": Sweep("link mass and inertia scale", (0.7, 0.8, 0.9, 1.0, 1.1, 1.2, 1.3), 1.0, "up"),
    "payload_kg": Sweep("payload on the torso (kg)", (0, 5, 10, 15, 20, 30), 0, "up"),
    "gain_scale": Sweep("PD gain scale (kp and kd)", (0.5, 0.7, 0.85, 1.0, 1.15, 1.3, 1.5), 1.0, "down"),
    "latency_ms": Sweep("action latency (ms)", (0, 5, 10, 15, 20, 25, 30, 40), 0, "up"),
    "noise_scale": Sweep("observation noise (x training noise)", (0, 1, 2, 4, 8), 0, "up"),
}


def _edit_friction(spec: mujoco.MjSpec, robot: RobotSpec, value: float) -> None:
    for name in (robot.floor_geom, *robot.foot_geoms):  # contact friction is the larger of the two geoms'
        geom = spec.geom(name)
        geom.friction = [value, *list(geom.friction)[1:]]


def _edit_mass(spec: mujoco.MjSpec, robot: RobotSpec, value: float) -> None:
    scale_link_masses(spec, value)


def _edit_payload(spec: mujoco.MjSpec, robot: RobotSpec, value: float) -> None:
    if value > 0:
        side = 0.2  # m, a 20 cm cube of uniform density
        spec.body(robot.pelvis).add_body(
            name="payload", pos=[0, 0, PAYLOAD_HEIGHT], mass=value, inertia=[value * side**2 / 6] * 3,
            explicitinertial=True,
        )  # fmt: skip


def _edit_gains(spec: mujoco.MjSpec, robot: RobotSpec, value: float) -> None:
    for actuator in spec.actuators:
        kp, kd = actuator.gainprm[0], -actuator.biasprm[2]
        actuator.set_to_position(kp=kp * value, kv=kd * value)


MODEL_EDITS: dict[str, Callable[[mujoco.MjSpec, RobotSpec, float], None]] = {
    "friction": _edit_friction,
    "mass_scale": _edit_mass,
    "payload_kg": _edit_payload,
    "gain_scale": _edit_gains,
}


def model_file(name: str, value: float, out_dir: Path, robot: RobotSpec) -> tuple[str, bool]:
    """The robot's own model with disturbance ``name`` at ``value`` written to
    ``out_dir``: (path, keep its actuators)."""
    spec = mujoco.MjSpec.from_file(str(robot.mjcf))
    if name in MODEL_EDITS:
        MODEL_EDITS[name](spec, robot, value)
    path = out_dir / f"{name}_{value:g}.xml"
    path.write_text(spec.to_xml())
    return str(path), name == "gain_scale"  # the gain error lives in the servos the policy does not know


def touchdown_slides(
    loaded: np.ndarray, sole_xy: np.ndarray, in_episode: np.ndarray, window: int = SLIDE_WINDOW
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Horizontal distance (m) each sole travels in the ``window`` control steps after each of its touchdowns.

    Args:
        loaded: (T, n, 2) bool, after control step t the foot bears more than ``TOUCHDOWN_LOAD`` of the weight.
        sole_xy: (T, n, 2, 2) world sole-centre xy (m) after step t, right then left.
        in_episode: (T, n) bool, the state after step t belongs to the env's episode (False from its end on).

    Returns:
        (distance, env, step), each (k,): one entry per touchdown (a foot unloaded after step t - 1 and loaded
        after step t) whose window ends inside the episode, with its env and its step t.
    """
    steps = loaded.shape[0]
    t, env, foot = np.nonzero(~loaded[:-1] & loaded[1:])
    t = t + 1
    keep = t + window < steps
    t, env, foot = t[keep], env[keep], foot[keep]
    keep = in_episode[t + window, env]
    t, env, foot = t[keep], env[keep], foot[keep]
    path = sole_xy[t[:, None] + np.arange(window + 1), env[:, None], foot[:, None]]  # (k, window + 1, 2)
    return np.linalg.norm(np.diff(path, axis=1), axis=-1).sum(axis=1), env, t


def stance_slips(
    load: np.ndarray, sole_xy: np.ndarray, in_episode: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Which control steps of a foot in stance (bearing more than ``STANCE_LOAD`` of the weight before and after
    the step) see its sole travel more than ``STANCE_SLIP``.

    Args:
        load: (T, n, 2) each foot's load after control step t, in multiples of the robot's weight.
        sole_xy, in_episode: as for ``touchdown_slides``.

    Returns:
        (slipped, env, step), each (k,): one entry per foot and stance step t (from after step t - 1 to after
        step t) inside the episode.
    """
    stance = (load[:-1] > STANCE_LOAD) & (load[1:] > STANCE_LOAD) & in_episode[1:, :, None]
    t, env, foot = np.nonzero(stance)
    travel = np.linalg.norm(sole_xy[t + 1, env, foot] - sole_xy[t, env, foot], axis=-1)
    return travel > STANCE_SLIP, env, t + 1


def share(flags: np.ndarray) -> float:
    """The share of True in ``flags``; NaN for none (no touchdown or stance step to count)."""
    return float(flags.mean()) if len(flags) else float("nan")


@dataclass(frozen=True)
class Episodes:
    """The episodes of one sweep point (``run_episodes``), one per env, in env order.

    Attributes:
        fell, success: (n,) bool; leg_contact: (n,) bool, the fall was a leg-on-leg contact (the pelvis still
            high). reached, reachable, length: (n,) targets reached, targets the gait clock's pace allows, control
            steps.
        plans: (n, k, 4) each episode's footstep plan (world x, y, z in m, yaw in rad); plan_len: (n,) its length.
        slides, slide_env, slide_step: (m,) the sole's travel (m) after each touchdown of every episode, its
            env and its control step (``touchdown_slides``).
        stance_slipped, stance_env, stance_step: (s,) whether each stance step of a foot slipped, its env and
            its control step (``stance_slips``).
    """

    fell: np.ndarray
    success: np.ndarray
    leg_contact: np.ndarray
    reached: np.ndarray
    reachable: np.ndarray
    length: np.ndarray
    plans: np.ndarray
    plan_len: np.ndarray
    slides: np.ndarray
    slide_env: np.ndarray
    slide_step: np.ndarray
    stance_slipped: np.ndarray
    stance_env: np.ndarray
    stance_step: np.ndarray


def run_point(
    actor, cfg: EnvConfig, name: str, value: float, episodes: int, seed: int, model_dir: Path
) -> dict[str, float]:
    """One sweep point: ``episodes`` envs, one episode each. Returns success rate, falls, targets, reach, and the
    touchdowns per episode with the share that slid (``touchdown_slides``; NaN without a touchdown)."""
    e = run_episodes(actor, cfg, name, value, episodes, seed, model_dir)
    n = len(e.fell)
    return {
        "episodes": float(n),
        "success_rate": float(e.success.mean()),
        "fall_rate": float(e.fell.mean()),
        "targets_per_episode": float(e.reached.mean()),
        "reached_fraction": float(e.reached.sum() / e.reachable.sum()) if e.reachable.sum() else float("nan"),
        "touchdowns_per_episode": len(e.slides) / n,
        "slid_share": share(e.slides > SLIDE_DISTANCE),
    }


def run_episodes(actor, cfg: EnvConfig, name: str, value: float, episodes: int, seed: int, model_dir: Path) -> Episodes:
    """``episodes`` envs through one episode each with disturbance ``name`` at ``value`` (deterministic policy,
    randomization off, seeded by ``seed``); the model edit is written to ``model_dir``."""
    import torch

    from envs.batched.step_env import StepEnv
    from humam_legged.evaluation.evaluate import step_pace

    path, keep = model_file(name, value, model_dir, robot_of(cfg.sim))
    latency = latency_steps(value, cfg.sim.physics_dt) if name == "latency_ms" else cfg.sim.action_latency
    changes = {"domain_rand.enabled": False, "sim.model_file": path, "sim.keep_actuators": keep}
    cfg = apply_overrides(cfg, {**changes, "sim.action_latency": latency})
    env = StepEnv(cfg, num_envs=episodes, seed=seed)
    rng = np.random.default_rng(seed + 7919)
    n, steps = episodes, cfg.episode_length
    push_at = rng.integers(*PUSH_WINDOW, size=n)
    push_sign = rng.choice([-1.0, 1.0], size=n)
    plans, plan_len = env.plans.copy(), env.plan_len.copy()  # of each env's first episode
    active, fell, leg_contact = np.ones(n, dtype=bool), np.zeros(n, dtype=bool), np.zeros(n, dtype=bool)
    reached, length = np.zeros(n, dtype=np.int64), np.zeros(n, dtype=np.int64)
    weight = env.mass * 9.81
    load = np.zeros((steps, n, 2))  # in multiples of the weight
    sole_xy = np.zeros((steps, n, 2, 2))
    in_episode = np.zeros((steps, n), dtype=bool)
    obs = env.get_observations()["policy"].numpy()
    start_episodes(actor, n)  # a memory policy starts from a zero state
    for t in range(steps):
        if name == "noise_scale" and value > 0:
            obs = obs + rng.normal(size=obs.shape) * env.layout.noise_std * value
        action = np.asarray(actor(obs.astype(np.float32)), dtype=np.float32)
        if name in ("push_side", "push_front"):
            pushing = active & (t >= push_at) & (t < push_at + PUSH_DURATION)
            forward = quat_to_mat(env.pelvis_quat)[:, :2, 0]  # the pelvis x axis in the world xy plane: its heading
            forward /= np.linalg.norm(forward, axis=1, keepdims=True)
            axis = np.stack([-forward[:, 1], forward[:, 0]], axis=1) if name == "push_side" else forward
            force = value / (PUSH_DURATION * cfg.sim.control_dt) * push_sign[:, None] * axis
            env.set_pelvis_force(np.where(pushing[:, None], force, 0.0))
        observations, _, done, extras = env.step(torch.from_numpy(action))
        done = done.numpy()
        reached += env.last_reached & active
        fell |= done & ~extras["time_outs"].numpy() & active
        leg_contact |= env.last_leg_contact & active
        length += active
        active &= ~done
        load[t] = env.foot_forces / weight
        sole_xy[t] = env.sole_pos[..., :2]
        in_episode[t] = active
        obs = observations["policy"].numpy()
        start_episodes(actor, done)  # the env restarted (its episode no longer counts): so does the memory
    reachable = step_pace(cfg, env.cycle).reachable(length, plan_len)
    success = ~fell & (reached >= np.floor(SUCCESS_REACHED * reachable + 1e-9))
    slides = touchdown_slides(load > TOUCHDOWN_LOAD, sole_xy, in_episode)
    slips = stance_slips(load, sole_xy, in_episode)
    return Episodes(fell, success, leg_contact, reached, reachable, length, plans, plan_len, *slides, *slips)


def sweep(policies: dict[str, str], task: str, names: list[str], episodes: int, seed: int = 0, log=print) -> list[dict]:
    """Every point of every sweep in ``names`` for every ONNX policy ``{label: path}``; one row per point."""
    from humam_legged.evaluation.evaluate import OnnxActor

    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for label, path in policies.items():
            actor = OnnxActor(path)
            cfg = actor.env_config(task)
            for name in names:
                for value in SWEEPS[name].values:
                    row = {"policy": label, "disturbance": name, "value": float(value)}
                    row.update(run_point(actor, cfg, name, float(value), episodes, seed, Path(tmp)))
                    log(
                        f"{label} {name}={value:g}: success {row['success_rate']:.2f}, falls {row['fall_rate']:.2f}, "
                        f"targets {row['targets_per_episode']:.1f}"
                    )
                    rows.append(row)
    return rows


def limits(rows: list[dict]) -> dict[tuple[str, str], float]:
    """Per (policy, disturbance) the hardest value survived: every value from the nominal one up to it (in the
    direction the disturbance grows) has a success rate >= ``SURVIVAL``. NaN if the nominal point already fails."""
    out = {}
    for policy in dict.fromkeys(r["policy"] for r in rows):
        for name, spec in SWEEPS.items():
            points = sorted(
                ((r["value"], r["success_rate"]) for r in rows if r["policy"] == policy and r["disturbance"] == name),
                reverse=spec.harder == "down",
            )
            if not points:
                continue
            survived = float("nan")
            for value, rate in points:
                if (value < spec.nominal) if spec.harder == "up" else (value > spec.nominal):
                    continue  # the easier side of the nominal value
                if rate < SURVIVAL:
                    break
                survived = value
            out[(policy, name)] = survived
    return out


def read_rows(path: Path, task: str, episodes: int, names: list[str]) -> list[dict]:
    """The rows of an earlier sweep's ``robustness.csv`` for the disturbances ``names``, to draw beside a new one.

    Raises:
        FileNotFoundError: No such file.
        ValueError: The file is of another task or episode count, or lacks a point of ``names``.
    """
    if not path.is_file():
        raise FileNotFoundError(f"sweep file not found: {path}")
    with path.open(newline="") as f:
        rows = [
            {k: (v if k in ("policy", "disturbance", "task") else float(v)) for k, v in r.items()}
            for r in csv.DictReader(f)
        ]
    for r in rows:
        if r.get("task", task) != task or r["episodes"] != episodes:
            raise ValueError(
                f"{path} is a sweep of {r.get('task', task)} with {r['episodes']:g} episodes per point, not of "
                f"{task} with {episodes}"
            )
    have = {(r["policy"], r["disturbance"], r["value"]) for r in rows}
    for policy in dict.fromkeys(r["policy"] for r in rows):
        for name in names:
            missing = [v for v in SWEEPS[name].values if (policy, name, float(v)) not in have]
            if missing:
                raise ValueError(f"{path} has no {name} point at {missing[0]:g} for {policy}")
    return [r for r in rows if r["disturbance"] in names]


def write_report(
    out_dir: Path, rows: list[dict], task: str, episodes: int, command: str, baseline: tuple[str, ...] = ()
) -> Path:
    """``robustness.md``, ``robustness.csv`` and one ``robustness_<disturbance>.png`` per disturbance; the
    policies in ``baseline`` (an earlier sweep's, ``read_rows``) are drawn dashed."""
    from humam_legged.evaluation.report import pyplot

    out_dir.mkdir(parents=True, exist_ok=True)
    keys = ["policy", "task", "disturbance", "value", "episodes", "success_rate", "fall_rate", "targets_per_episode",
            "reached_fraction"]  # fmt: skip
    with (out_dir / "robustness.csv").open("w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=keys)
        writer.writeheader()
        for r in rows:
            r = {**r, "task": task}
            writer.writerow({k: f"{r[k]:.6g}" if isinstance(r[k], float) else r[k] for k in keys})
    policies = list(dict.fromkeys(r["policy"] for r in rows))
    survived = limits(rows)
    lines = [
        f"# Robustness: {', '.join(policies)} on {task}",
        "",
        f"Command: `{command}`",
        "",
        f"Each point: {episodes} envs, one 400-step episode each, deterministic policy, seed fixed, randomization "
        f"off except the swept disturbance (`humam_legged/evaluation/robustness.py`). Success: no fall and at least "
        f"{SUCCESS_REACHED:.0%} of the targets the gait clock allows (whole targets, rounded down). *Survives*: "
        f"the hardest value up to which every point has at least {SURVIVAL:.0%} success.",
        "",
        "| disturbance | " + " | ".join(f"{p} survives" for p in policies) + " |",
        "|---" * (1 + len(policies)) + "|",
    ]
    names = list(dict.fromkeys(r["disturbance"] for r in rows))
    point = {(r["policy"], r["disturbance"], r["value"]): r for r in rows}
    for name in names:
        cells = [f"{survived[(p, name)]:g}" if np.isfinite(survived[(p, name)]) else "none" for p in policies]
        lines.append(f"| {SWEEPS[name].label} | " + " | ".join(cells) + " |")
    plt = pyplot()
    for name in names:
        lines += ["", f"## {SWEEPS[name].label}", ""]
        lines += ["| value | " + " | ".join(f"{p}: success, falls, targets" for p in policies) + " |"]
        lines += ["|---" * (1 + len(policies)) + "|"]
        fig, ax = plt.subplots(figsize=(5.5, 3.4))
        values = [float(v) for v in SWEEPS[name].values]
        for p in policies:
            rates = [point[(p, name, v)]["success_rate"] for v in values]
            ax.plot(values, rates, marker="o", ls="--" if p in baseline else "-", label=p)
        for v in values:
            cells = [
                f"{r['success_rate']:.0%}, {r['fall_rate']:.0%}, {r['targets_per_episode']:.1f}"
                for r in (point[(p, name, v)] for p in policies)
            ]
            lines.append(f"| {v:g} | " + " | ".join(cells) + " |")
        ax.axhline(SURVIVAL, color="0.5", ls="--", lw=1)
        ax.set_xlabel(SWEEPS[name].label)
        ax.set_ylabel("success rate")
        ax.set_ylim(-0.05, 1.05)
        ax.grid(alpha=0.3)
        ax.legend()
        fig.tight_layout()
        fig.savefig(out_dir / f"robustness_{name}.png", dpi=110)
        plt.close(fig)
        lines += ["", f"![{name}](robustness_{name}.png)"]
    path = out_dir / "robustness.md"
    path.write_text("\n".join(lines) + "\n")
    return path
