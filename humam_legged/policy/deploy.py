"""Torch-free deployment loop: an exported ONNX policy in closed loop on its robot's MuJoCo model.

Only numpy, mujoco and onnxruntime are imported (the ``envs`` helpers used here are numpy/mujoco modules).
The whole robot interface is in this file (J leg joints: JVRC-1 12, H1 10; the robot is the ONNX file's):

* observation (15 + 2 J): roll, pitch, pelvis angular velocity (pelvis frame), J joint positions, J joint
  velocities, targets 1 and 2 (x, y, z, yaw) in the pelvis frame, sin/cos of the 88-step gait clock
  (``envs.mdp.observations.ObservationLayout.policy_observation``);
* action (J): joint offsets (rad) from the nominal pose, smoothed 0.5 a_t + 0.5 a_{t-1}, sent as
  position targets to PD servos (kp, kd in the ONNX metadata) for 25 physics steps of 1 ms;
* footsteps: targets in the world frame; target 1 advances after 30 consecutive control steps with a sole
  within 0.2 m of it (``envs.task.footsteps.update_window``);
* memory (``mamba_memory``, ``lstm``, ``gru`` files): the state travels from step to step, zero at the start.

Usage (episodes drawn as the training env draws them, ``envs.task.episodes.EpisodeSampler``):
    policy = OnnxPolicy("policy.onnx")
    episode = EpisodeSampler(cfg).draw(np.random.default_rng(0), 1)
    trace = rollout(policy, episode.plans[0, : episode.lengths[0]], phase=int(episode.phase[0]), steps=400)

On another MJCF of the robot, adapted by ``envs.robot.adapter``:
    env = policy.env().env
    env.sim.model_file = "other_jvrc1.xml"
    trace = rollout(policy, plan, env=env, steps=400)
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np
import onnxruntime as ort

from envs.batched.control import latency_split, push_target, smooth_action
from envs.config import EnvConfig, with_robot_defaults
from envs.mdp import rewards
from envs.mdp.observations import observation_layout
from envs.robot.model import load_model, robot_mass, robot_of
from envs.task.footsteps import scored_spots, to_world, update_window
from envs.task.gait import cycle_length, force_clocks
from envs.task.state import fallen, read_state, reward_state, sensor_slices
from humam_legged.policy.metadata import POLICY_ENV_FIELDS, PolicyEnv, policy_env
from humam_legged.policy.state import RecurrentState, start_episodes
from humam_legged.rl.checkpoints import first_line

__all__ = ["POLICY_ENV_FIELDS", "OnnxPolicy", "Trace", "rollout"]


class OnnxPolicy:
    """An exported actor: ``obs`` (B, num_obs) float32 -> ``actions`` (B, num_joints), deterministic mean, of the
    robot its metadata names (JVRC-1: 39 -> 12).

    A memory policy's file (``mamba_memory``, ``lstm``, ``gru``) also maps its state, ``<part>_in`` ->
    ``<part>_out`` (layers, B, dim); the policy keeps it (``memory``) between calls: ``reset(B)`` at the episode
    start, ``reset(mask)`` for the envs whose episode starts anew; ``step(obs, state)`` is the same step with the
    state passed in and returned. A policy without memory ignores ``reset``.

    Args:
        path: The ``.onnx`` file written by ``scripts/export_onnx.py``.
        threads: onnxruntime intra-op threads (1 is fastest at batch 1).
    """

    def __init__(self, path: str, threads: int = 1) -> None:
        options = ort.SessionOptions()
        options.intra_op_num_threads = threads
        options.inter_op_num_threads = 1
        self.path = str(path)
        try:
            self.session = ort.InferenceSession(self.path, options, providers=["CPUExecutionProvider"])
        except Exception as err:  # onnxruntime raises its own error types (Fail, InvalidProtobuf, ...) for bad files
            raise ValueError(f"ONNX file {self.path} is damaged or not an ONNX model ({first_line(err)})") from None
        self.metadata = dict(self.session.get_modelmeta().custom_metadata_map)
        self.robot = robot_of(self.env().env.sim)
        self.layout = observation_layout(self.robot)
        inputs, outputs = self.session.get_inputs(), self.session.get_outputs()
        shapes = [tuple(a.shape) for a in (inputs[0], outputs[0])]
        widths = [self.layout.num_obs, self.robot.num_joints]
        state_in, state_out = inputs[1:], outputs[1:]
        state_shapes = [tuple(a.shape) for a in state_in]
        valid_state = (
            len(state_in) == len(state_out)
            and all(len(a) == 3 and isinstance(a[0], int) and isinstance(a[2], int) for a in state_shapes)
            and state_shapes == [tuple(a.shape) for a in state_out]
        )
        if [s[-1] if s else None for s in shapes] != widths or not valid_state:
            every = " ".join(str(tuple(a.shape)) for a in (*inputs, *outputs))
            raise ValueError(
                f"ONNX file {self.path} maps {every}: not a {self.robot.name} policy "
                f"(input (batch, {widths[0]}) -> output (batch, {widths[1]}), and a memory's state parts)"
            )
        self.input_name = inputs[0].name
        self.state_inputs = [a.name for a in state_in]
        self.is_recurrent = bool(state_in)
        self.memory = RecurrentState(
            [name.removesuffix("_in") for name in self.state_inputs],
            [(a[0], a[2]) for a in state_shapes],
            f"ONNX file {self.path}",
        )

    def reset(self, envs: int | np.ndarray) -> None:
        """Episodes start: ``envs`` the batch (all start), or a mask (B,) of the envs that start anew."""
        if self.is_recurrent:
            self.memory.reset(envs)

    def step(self, obs: np.ndarray, state: list[np.ndarray]) -> tuple[np.ndarray, list[np.ndarray]]:
        """One step with the state passed in: ``obs`` (B, num_obs), ``state`` its parts (layers, B, dim) ->
        (actions (B, num_joints), the state after the step). Raises ``ValueError`` on a state of another shape."""
        obs = np.asarray(obs, dtype=np.float32)
        self.memory.check(state, obs.shape[0])
        feed = {
            self.input_name: obs,
            **{n: np.asarray(p, np.float32) for n, p in zip(self.state_inputs, state, strict=True)},
        }
        actions, *new = self.session.run(None, feed)
        return actions, new

    def __call__(self, obs: np.ndarray) -> np.ndarray:
        obs = np.asarray(obs, dtype=np.float32)
        if not self.is_recurrent:
            return self.session.run(None, {self.input_name: obs})[0]
        actions, new = self.step(obs, self.memory.inputs(obs.shape[0]))
        self.memory.update(new)
        return actions

    def env(self, task: str | None = None) -> PolicyEnv:
        """The env to run the policy in on ``task`` (default: its own), from its metadata (``policy_env``)."""
        return policy_env(self.metadata, task, source=f"ONNX file {self.path}")


@dataclass
class Trace:
    """Per-control-step record of a rollout (T steps).

    Attributes:
        time: (T,) s. qpos: (T, 19), qvel: (T, 18), torque: (T, 12) N·m (actuator force at the last substep),
        action: (T, 12) raw policy output, sole: (T, 2, 3) sole centres, grf: (T, 2) N, targets: (T, 2, 4) world
        targets 1 and 2 seen by the policy, terms: (T, 6) weighted reward terms, reward: (T,), fell: bool.
    """

    time: np.ndarray
    qpos: np.ndarray
    qvel: np.ndarray
    torque: np.ndarray
    action: np.ndarray
    sole: np.ndarray
    grf: np.ndarray
    targets: np.ndarray
    terms: np.ndarray
    reward: np.ndarray
    targets_reached: int
    fell: bool


def rollout(
    policy: OnnxPolicy,
    plan: np.ndarray,
    *,
    env: EnvConfig | None = None,
    phase: int = 0,
    steps: int = 400,
    standing: bool = False,
    model: mujoco.MjModel | None = None,
    data: mujoco.MjData | None = None,
    plan_in_world: bool = False,
    on_step=None,
) -> Trace:
    """Run ``policy`` from the robot's keyframe (``sim.robot``) until ``steps`` control steps or a fall.

    Args:
        policy: Any callable (1, num_obs) -> (1, num_joints), e.g. ``OnnxPolicy`` (JVRC-1: 39 -> 12); one with a
            ``reset`` (a memory policy) is reset at the start.
        plan: (K, 4) footstep targets (x, y, z, yaw), in the start frame (origin at the midpoint of the soles)
            unless ``plan_in_world``.
        env: The env to run it in: its ``sim``, ``gait``, ``footsteps``, ``rewards`` and ``action_smoothing`` are
            read (default: ``policy.env().env`` for an ``OnnxPolicy``, else ``EnvConfig()``).
        phase: Initial gait phase (0: right foot swings first, half a cycle: left first).
        standing: Standing mode (targets observed as zero, constant stance clocks for the reward).
        model, data: Use these instead of a freshly compiled model and a keyframe reset (e.g. for rendering).
        on_step: Optional callback ``on_step(model, data, targets)`` after every control step.
    """
    if env is None:
        env = policy.env().env if isinstance(policy, OnnxPolicy) else EnvConfig()
    sim, gait = env.sim, env.gait
    robot = robot_of(sim)
    if isinstance(policy, OnnxPolicy) and robot.name != policy.robot.name:
        raise ValueError(f"ONNX file {policy.path} is a {policy.robot.name} policy; it cannot run {robot.name}")
    layout = observation_layout(robot)
    footsteps = with_robot_defaults(env.footsteps, robot)
    reward_cfg = with_robot_defaults(env.rewards, robot)
    if model is None:
        model = load_model(sim)
    if data is None:
        data = mujoco.MjData(model)
        mujoco.mj_resetDataKeyframe(model, data, model.key(robot.keyframe).id)
        mujoco.mj_forward(model, data)
    slices = sensor_slices(model)
    mass = robot_mass(model, robot)
    substeps = sim.substeps
    cycle = cycle_length(gait, sim.control_dt)
    clock = force_clocks(gait, sim.control_dt)
    weights = rewards.weights(reward_cfg)
    plan = np.asarray(plan, dtype=np.float64)
    stance = read_state(data.qpos[None], data.sensordata[None], slices, robot)["sole"]  # (1, 2, 3)
    if not plan_in_world:
        plan = to_world(plan[None], stance[:, :, :2].mean(axis=1), np.zeros(1))[0]
    index, hold, reached = 0, np.zeros(1, dtype=np.int64), 0
    previous = np.zeros(robot.num_joints)
    switch, due = latency_split(sim.action_latency, substeps)
    history = np.tile(robot.nominal_pose, (due + 2, 1))  # PD targets, newest first
    log: dict[str, list] = {k: [] for k in ("time", "qpos", "qvel", "torque", "action", "sole", "grf", "targets")}
    log.update(terms=[], reward=[])
    fell = False
    start_episodes(policy, 1)  # a memory policy starts the episode from a zero state
    for _ in range(steps):
        t1, t2 = plan[index], plan[min(index + 1, len(plan) - 1)]
        targets = np.stack([t1, t2])[None]
        obs = layout.policy_observation(
            data.qpos[None], data.qvel[None], targets, np.array([phase]), cycle, np.array([standing])
        )
        action = np.asarray(policy(obs.astype(np.float32)), dtype=np.float64)[0]
        applied = smooth_action(action, previous, env.action_smoothing)
        previous_action, previous = previous, action
        push_target(history, robot.nominal_pose + applied)
        if switch:
            data.ctrl[:] = history[due + 1]
            mujoco.mj_step(model, data, switch)
        data.ctrl[:] = history[due]
        mujoco.mj_step(model, data, substeps - switch)
        mujoco.mj_step1(model, data)  # position and velocity sensors at the new state, as the batched env
        phase = (phase + 1) % cycle
        st = read_state(data.qpos[None], data.sensordata[None], slices, robot)
        spots = scored_spots(t1[None], stance, np.array([standing]))
        distance, on_target, hold, advance = update_window(
            st["sole"], spots, hold, footsteps.target_radius, footsteps.hold_steps
        )
        force_clock = np.ones((1, 2)) if standing else clock[phase][None]
        state = reward_state(
            st, t1[None], t2[None], distance, on_target & ~advance, force_clock, mass,
            torque=data.actuator_force[None], joint_vel=data.qvel[None, robot.qvel_joints], action=action[None],
            previous_action=previous_action[None],
        )  # fmt: skip
        terms = rewards.compute_terms(state, reward_cfg)
        for key, value in (
            ("time", data.time),
            ("qpos", data.qpos.copy()),
            ("qvel", data.qvel.copy()),
            ("torque", data.actuator_force.copy()),
            ("action", action),
            ("sole", st["sole"][0]),
            ("grf", st["grf"][0]),
            ("targets", targets[0]),
            ("terms", terms[0] * weights),
            ("reward", float(terms[0] @ weights)),
        ):
            log[key].append(value)
        if advance[0]:
            reached += int(index < len(plan) - 1)
            index = min(index + 1, len(plan) - 1)
        if on_step is not None:
            on_step(model, data, np.stack([plan[index], plan[min(index + 1, len(plan) - 1)]]))
        if fallen(st, robot)[0] or st["leg_leg"][0]:
            fell = True
            break
    return Trace(**{k: np.asarray(v) for k, v in log.items()}, targets_reached=reached, fell=fell)
