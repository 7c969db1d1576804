"""Batched humanoid (JVRC-1 by default) footstep-following environment implementing rsl-rl's ``VecEnv``.

All envs of the process live in one ``mujoco.batch.Batch`` (C++ thread pool, GIL released). Everything in
``step()`` is vectorized with numpy over envs: observation, reward, footstep window, termination, domain
randomization and resets by id.
"""

from __future__ import annotations

from dataclasses import replace

import mujoco
import numpy as np
import torch
from mujoco import batch as mj_batch
from rsl_rl.env import VecEnv
from tensordict import TensorDict

from envs.batched.control import latency_split, push_target, smooth_action
from envs.batched.episode_stats import EpisodeWindows, window_keys
from envs.choices import check_choice
from envs.config import INIT_NOISE_DISTRIBUTIONS, EnvConfig, check_latency, with_robot_defaults
from envs.mdp import rewards
from envs.mdp.observations import observation_layout, quat_to_mat
from envs.robot.model import load_model, robot_mass, robot_of
from envs.robot.randomization import ModelRandomizer, update_pushes
from envs.robot.spec import QPOS_PELVIS_POS, QPOS_PELVIS_QUAT, QVEL_PELVIS_LIN
from envs.task.curriculum import PushCurriculum
from envs.task.episodes import EpisodeSampler
from envs.task.footsteps import MODE_IDS, scored_spots, to_world, update_window
from envs.task.gait import force_clocks
from envs.task.state import fallen, read_state, reward_state, sensor_slices

_BAD_STATE_WARNINGS = [
    mujoco.mjtWarning.mjWARN_BADQPOS.value,
    mujoco.mjtWarning.mjWARN_BADQVEL.value,
    mujoco.mjtWarning.mjWARN_BADQACC.value,
    mujoco.mjtWarning.mjWARN_BADCTRL.value,
]
_WARNING_COUNT = 1  # mjWarningStat is (lastinfo, number)
# The episode bookkeeping that ``state()`` saves, as the env's array attributes
STATE_ARRAYS = (
    "phase", "mode", "plans", "plan_len", "target_idx", "hold", "stance_soles", "targets_reached", "prev_action",
    "latency", "_target_history", "_ep_len", "_steps", "_staggered", "_term_sums", "_push_left", "_push_force",
    "_obs", "_critic_obs",
)  # fmt: skip


class StepEnv(VecEnv):
    """Stepping task of the robot ``cfg.sim.robot`` (``robot``, its ``RobotSpec``) over ``num_envs`` simulations.

    Observation groups (``layout``, the robot's ``ObservationLayout``): ``policy`` (num_envs, layout.num_obs;
    JVRC-1 39, H1 35) and ``critic`` (the same, or 9 more with ``critic_privileged``). Actions: (num_envs,
    robot.num_joints; JVRC-1 12, H1 10) joint-position offsets (rad) from the robot's nominal pose, in
    ``robot.leg_joints`` order. Shapes below are JVRC-1's.

    With ``record_substeps`` the physics is stepped one substep at a time (same trajectory, slower) and every
    ``step()`` leaves ``substep_torque`` and ``substep_joint_vel`` (substeps, num_envs, 12): the actuator torque
    (N·m) applied during each physics step and the joint velocity (rad/s) at its end, for energy metrics.
    After every ``step()``, ``last_terms`` (num_envs, num_terms) weighted reward terms in ``rewards.TERMS``
    order, ``last_sole`` (num_envs, 2, 3), ``last_pelvis_xy`` (num_envs, 2), ``last_reached`` (num_envs,) and
    ``last_leg_contact`` (num_envs,), True where the step ended the episode on leg-on-leg contact with the pelvis
    still high enough (the log's ``Termination/self_collision``), describe the step's final state before any
    auto-reset.

    Read-only state, for evaluation, benchmarks and tests (copies: writing to them changes nothing; n = num_envs,
    positions in the world frame, sides ordered right then left):

    - ``qpos`` (n, 19), ``qvel`` (n, 18): generalized positions and velocities (pelvis free joint, then the legs).
    - ``joint_pos`` (n, 12) rad and ``joint_vel`` (n, 12) rad/s, in ``robot.leg_joints`` order.
    - ``pelvis_pos`` (n, 3) m and ``pelvis_quat`` (n, 4) unit quaternion (w, x, y, z).
    - ``sole_pos`` (n, 2, 3) m: sole centres. ``foot_forces`` (n, 2) N: net ground-reaction force magnitudes.
    - ``targets`` (n, 2, 4): footstep targets 1 and 2 (x, y, z in m, yaw in rad).
    - ``sensor(name)`` (n, dim): one MuJoCo sensor's reading, e.g. ``robot.sensors.leg_leg`` (n, 1) > 0 on
      leg-leg contact.
    - ``reward_weights`` (num_terms,) and ``term_sums`` (n, num_terms): the weights and the weighted per-term
      sums of the current episodes, in ``rewards.TERMS`` order.

    ``push_curriculum``: the ``envs.task.curriculum.PushCurriculum`` that sets the push ceiling, or None (no curriculum,
    pushes up to ``domain_rand.push_force``).

    ``set_state(ids, qpos=..., qvel=..., plans=...)`` puts envs in a given state (for tests and probes) and
    refreshes the sensors and observations; ``set_pelvis_force(force)`` holds a push on the pelvis (robustness
    sweeps).
    """

    def __init__(
        self,
        cfg: EnvConfig,
        num_envs: int,
        seed: int = 0,
        device: str | torch.device = "cpu",
        record_substeps: bool = False,
    ):
        if num_envs < 1:
            raise ValueError(f"num_envs must be >= 1, got {num_envs}")
        check_choice(
            "domain_rand.init_joint_noise_dist", cfg.domain_rand.init_joint_noise_dist, INIT_NOISE_DISTRIBUTIONS
        )
        self.robot = robot_of(cfg.sim)
        self.layout = observation_layout(self.robot)  # the observation table of this robot
        cfg = with_robot_defaults(cfg, self.robot)
        self.episodes = EpisodeSampler(cfg)
        cfg = replace(cfg, modes=self.episodes.modes)
        self.cfg = cfg  # its robot defaults filled in
        self.num_envs = num_envs
        self.num_actions = self.robot.num_joints
        self.max_episode_length = cfg.episode_length
        self.device = torch.device(device)
        self.substeps = cfg.sim.substeps
        self.step_dt = cfg.sim.control_dt
        self.rng = np.random.default_rng(seed)

        self.model = load_model(cfg.sim)
        self.batch = mj_batch.Batch(self.model, num_envs, nthread=cfg.sim.nthread, persistent=True)
        self._key = self.model.key(self.robot.keyframe).id
        self._qpos = self.batch.bind("qpos")
        self._qvel = self.batch.bind("qvel")
        self._ctrl = self.batch.bind("ctrl")
        self._xfrc = self.batch.bind("xfrc_applied")
        self._sensordata = self.batch.bind("sensordata")
        self.record_substeps = record_substeps
        self._actuator_force = self.batch.bind("actuator_force")
        if record_substeps:
            self.substep_torque = np.zeros((self.substeps, num_envs, self.num_actions))
            self.substep_joint_vel = np.zeros((self.substeps, num_envs, self.num_actions))
        self._sensor = sensor_slices(self.model)
        self._pelvis_id = self.model.body(self.robot.pelvis).id
        self.mass = robot_mass(self.model, self.robot)
        self._weights = rewards.weights(cfg.rewards)  # (num_terms,), fixed for the env's life

        self.mode_names = self.episodes.mode_names
        self._clock = force_clocks(cfg.gait, cfg.sim.control_dt)  # (L, 2)
        self.cycle = self.episodes.cycle
        k = self.episodes.size
        n = num_envs
        self.phase = np.zeros(n, dtype=np.int64)
        self.mode = np.zeros(n, dtype=np.int64)
        self.plans = np.zeros((n, k, 4))
        self.plan_len = np.ones(n, dtype=np.int64)
        self.target_idx = np.zeros(n, dtype=np.int64)
        self.hold = np.zeros(n, dtype=np.int64)
        self.stance_soles = np.zeros((n, 2, 3))  # world sole centres at reset: a standing episode's scored spots
        self.targets_reached = np.zeros(n, dtype=np.int64)
        self.prev_action = np.zeros((n, self.num_actions))
        # Action latency: each env's in physics steps, and the PD targets of the last control steps (newest first),
        # since a latency of more than one control period applies a target issued steps ago
        dr = cfg.domain_rand
        self._draw_latency = dr.enabled and dr.action_latency[1] > 0
        check_latency(cfg)
        longest = max(cfg.sim.action_latency, dr.action_latency[1] if self._draw_latency else 0)
        self.latency = np.full(n, cfg.sim.action_latency, dtype=np.int64)
        self._target_history = np.tile(self.robot.nominal_pose, (longest // self.substeps + 2, n, 1))
        self._ep_len = np.zeros(n, dtype=np.int64)  # drives time-outs; the runner may randomize it
        self._steps = np.zeros(n, dtype=np.int64)  # true steps since reset, for episode statistics
        self._staggered = np.zeros(n, dtype=bool)  # the current episode was shortened by a staggered start
        self._term_sums = np.zeros((n, len(rewards.TERMS)))
        self._push_left = np.zeros(n, dtype=np.int64)
        self._push_force = np.zeros((n, 2))
        pushing = dr.enabled and dr.push_force > 0
        self.push_curriculum = PushCurriculum(cfg, n) if pushing and dr.push_curriculum.enabled else None
        self._warn_seen = np.zeros(n, dtype=np.int64)
        self.nan_resets = 0  # total over the env's life
        self.episode_windows = EpisodeWindows(window_keys(self.mode_names))
        self._arange = np.arange(n)
        # per-env physics parameters, drawn at every reset (None: randomization off)
        self._randomizer = ModelRandomizer(self.model, self.batch, self.robot) if cfg.domain_rand.enabled else None
        self._obs = np.zeros((n, self.layout.num_obs))
        self._critic_obs = self._obs
        self.reset_ids(self._arange)
        self._compute_observations()

    # ------------------------------------------------------------------ rsl-rl VecEnv interface
    @property
    def episode_length_buf(self) -> torch.Tensor:
        """(num_envs,) control steps since each env's reset; the runner may overwrite it."""
        return torch.from_numpy(self._ep_len)

    @episode_length_buf.setter
    def episode_length_buf(self, value: torch.Tensor) -> None:
        self._ep_len[:] = np.asarray(value.detach().cpu().numpy() if torch.is_tensor(value) else value)
        # an episode moved ahead (or back) does not time out at its length: its return is not an episode's
        self._staggered |= self._ep_len != self._steps

    @property
    def unwrapped(self) -> StepEnv:
        return self

    def get_observations(self) -> TensorDict:
        """Current observations as a TensorDict with groups ``policy`` and ``critic``."""
        return TensorDict(
            {
                "policy": torch.from_numpy(self._obs.astype(np.float32)).to(self.device),
                "critic": torch.from_numpy(self._critic_obs.astype(np.float32)).to(self.device),
            },
            batch_size=[self.num_envs],
            device=self.device,
        )

    def step(self, actions: torch.Tensor) -> tuple[TensorDict, torch.Tensor, torch.Tensor, dict]:
        """Advance every env by one control step (``substeps`` physics steps) and auto-reset finished ones.

        Args:
            actions: (num_envs, num_actions) joint offsets (rad) from the nominal pose.

        Returns:
            observations, rewards (num_envs,), dones (num_envs,) and extras with ``time_outs`` and ``log``.
        """
        action = actions.detach().to("cpu", torch.float64).numpy()
        if action.shape != (self.num_envs, self.num_actions):
            raise ValueError(f"actions must have shape {(self.num_envs, self.num_actions)}, got {action.shape}")
        bad_action = ~np.isfinite(action).all(axis=1)
        action = np.where(bad_action[:, None], 0.0, action)  # such an env is reset below, like a failed sim
        applied = smooth_action(action, self.prev_action, self.cfg.action_smoothing)
        previous_action, self.prev_action = self.prev_action, action.copy()
        push_target(self._target_history, self.robot.nominal_pose + applied)
        dr = self.cfg.domain_rand
        if dr.enabled and dr.push_force > 0:
            curriculum = self.push_curriculum
            ceiling = None if curriculum is None else curriculum.ceiling
            pushed, magnitude = update_pushes(self._push_force, self._push_left, dr, self.step_dt, self.rng, ceiling)
            if curriculum is not None:
                curriculum.pushed(pushed, magnitude)
            self._xfrc[:, self._pelvis_id, :2] = self._push_force

        failed = self._step_physics()
        warn = self.batch.warning[:, _BAD_STATE_WARNINGS, _WARNING_COUNT].sum(axis=1)
        nan = failed | bad_action | (warn > self._warn_seen)
        nan |= ~np.isfinite(self._qpos).all(axis=1) | ~np.isfinite(self._qvel).all(axis=1)
        self._warn_seen = warn

        self.phase = (self.phase + 1) % self.cycle
        terms, fall, self_collision, advance = self._task_step(action, previous_action)
        reward = terms @ self._weights
        reward[nan] = 0.0
        terms[nan] = 0.0
        self.last_terms = terms * self._weights  # (n, num_terms) weighted terms of this step, for traces
        self._term_sums += self.last_terms
        self._ep_len += 1
        self._steps += 1

        terminated = fall | self_collision | nan
        self.last_leg_contact = self_collision & ~fall & ~nan
        time_out = (self._ep_len >= self.max_episode_length) & ~terminated
        done = terminated | time_out
        extras: dict = {"time_outs": torch.from_numpy(time_out).to(self.device), "log": {}}
        if self.push_curriculum is not None:
            self.push_curriculum.step(terminated & ~nan)  # a failed simulation is not the policy's fall
        done_ids = np.flatnonzero(done)
        if len(done_ids):
            self.nan_resets += int(nan.sum())
            extras["log"] = self._episode_log(done_ids, fall, self_collision, time_out, nan)
            self.reset_ids(done_ids)
        if self.push_curriculum is not None:
            impulse = self.push_curriculum.ceiling * self.cfg.domain_rand.push_duration
            extras["log"]["Curriculum/push_impulse_max"] = torch.tensor(impulse)
        self._compute_observations()
        return (
            self.get_observations(),
            torch.from_numpy(reward.astype(np.float32)).to(self.device),
            torch.from_numpy(done).to(self.device),
            extras,
        )

    def _step_physics(self) -> np.ndarray:
        """Run the control step's physics; returns (num_envs,) True where MuJoCo reported a failure.

        An env with latency L physics steps applies, from substep ``L mod substeps`` on, the target issued
        ``L // substeps`` control steps ago, and the one issued a control step before that until then. The
        substeps are stepped in chunks between the envs' switch points (one chunk without latency).
        """
        failed = np.zeros(self.num_envs, dtype=bool)
        switch, due = latency_split(self.latency, self.substeps)
        self._ctrl[:] = self._target_history[due + (switch > 0), self._arange]
        ends = range(1, self.substeps + 1) if self.record_substeps else [*np.unique(switch[switch > 0]), self.substeps]
        start = 0
        for end in ends:
            try:
                self.batch.step(None, nstep=int(end - start), stage=mujoco.mjtStage.mjSTAGE_VEL)
            except mj_batch.SimulationError as err:
                failed[err.ids] = True
            if self.record_substeps:
                self.substep_torque[end - 1] = self._actuator_force
                self.substep_joint_vel[end - 1] = self._qvel[:, self.robot.qvel_joints]
            reached = np.flatnonzero(switch == end)
            if len(reached):
                self._ctrl[reached] = self._target_history[due[reached], reached]
            start = end
        return failed

    # ------------------------------------------------------------------ read-only state and set_state
    @property
    def qpos(self) -> np.ndarray:
        """(num_envs, nq = 19) generalized positions: pelvis position (m), quaternion (w, x, y, z), joints (rad)."""
        return self._qpos.copy()

    @property
    def qvel(self) -> np.ndarray:
        """(num_envs, nv = 18) generalized velocities: pelvis linear (m/s) and angular (rad/s), joints (rad/s)."""
        return self._qvel.copy()

    @property
    def joint_pos(self) -> np.ndarray:
        """(num_envs, num_actions) leg joint angles (rad) in ``robot.leg_joints`` order."""
        return self._qpos[:, self.robot.qpos_joints].copy()

    @property
    def joint_vel(self) -> np.ndarray:
        """(num_envs, num_actions) leg joint velocities (rad/s) in ``robot.leg_joints`` order."""
        return self._qvel[:, self.robot.qvel_joints].copy()

    @property
    def pelvis_pos(self) -> np.ndarray:
        """(num_envs, 3) world pelvis position (m)."""
        return self._qpos[:, QPOS_PELVIS_POS].copy()

    @property
    def pelvis_quat(self) -> np.ndarray:
        """(num_envs, 4) world pelvis orientation, unit quaternion (w, x, y, z)."""
        return self._qpos[:, QPOS_PELVIS_QUAT].copy()

    @property
    def sole_pos(self) -> np.ndarray:
        """(num_envs, 2, 3) world sole centres (m), right then left."""
        return self._read_state()["sole"]

    @property
    def foot_forces(self) -> np.ndarray:
        """(num_envs, 2) magnitude of the net ground-reaction force on each foot (N), right then left."""
        return self._read_state()["grf"]

    @property
    def targets(self) -> np.ndarray:
        """(num_envs, 2, 4) world footstep targets 1 and 2: x, y, z (m) and yaw (rad)."""
        return np.stack(self._current_targets(), axis=1)

    @property
    def reward_weights(self) -> np.ndarray:
        """(num_terms,) weight of each reward term, in ``rewards.TERMS`` order."""
        return self._weights.copy()

    @property
    def term_sums(self) -> np.ndarray:
        """(num_envs, num_terms) weighted reward terms summed over each current episode, ``rewards.TERMS`` order."""
        return self._term_sums.copy()

    def sensor(self, name: str) -> np.ndarray:
        """(num_envs, dim) reading of the MuJoCo sensor ``name`` (units of the sensor) at the current state.

        Raises:
            ValueError: On an unknown sensor, naming the valid ones.
        """
        check_choice("sensor", name, self._sensor)
        return self._sensordata[:, self._sensor[name]].copy()

    def set_pelvis_force(self, force: np.ndarray) -> None:
        """Hold a horizontal force on the pelvis: ``force`` (num_envs, 2) N in the world x and y, applied at every
        physics step until changed (a reset clears it). With randomization's pushes on, they overwrite it."""
        self._xfrc[:, self._pelvis_id, :2] = np.asarray(force, dtype=np.float64).reshape(self.num_envs, 2)

    def set_state(
        self,
        ids: np.ndarray | list[int] | None = None,
        *,
        qpos: np.ndarray | None = None,
        qvel: np.ndarray | None = None,
        plans: np.ndarray | None = None,
    ) -> None:
        """Put envs ``ids`` (default all) in a given state, then refresh sensors and observations.

        Only what is given changes; the episode bookkeeping (phase, target index, hold, step counts, stance soles)
        stays. With observation noise on, the refresh draws noise as a step does.

        Args:
            ids: Env indices.
            qpos: (len(ids), 19) or (19,) generalized positions (see ``qpos``).
            qvel: (len(ids), 18) or (18,) generalized velocities (see ``qvel``).
            plans: (len(ids), K, 4) or (K, 4) world footstep plans (x, y, z in m, yaw in rad); ``plan_len`` stays.
        """
        ids = self._arange if ids is None else np.asarray(ids, dtype=np.int64)
        if qpos is not None:
            self._qpos[ids] = np.broadcast_to(qpos, (len(ids), self.model.nq))
        if qvel is not None:
            self._qvel[ids] = np.broadcast_to(qvel, (len(ids), self.model.nv))
        if plans is not None:
            self.plans[ids] = np.broadcast_to(plans, (len(ids), *self.plans.shape[1:]))
        self.batch.forward(ids)  # sensors (soles, forces, contacts) at the new state, as after a step
        self._compute_observations()

    # ------------------------------------------------------------------ checkpoint state
    def state(self) -> dict:
        """Everything the next ``step()`` depends on, for a checkpoint: the simulations' integration state, the
        randomized robots, the episodes in flight (plans, gait phase, targets, pushes, latency, step counts,
        reward sums), the last observations and the generator. Tensors (copies) and the generator's state dict,
        which torch's safe loader reads back; ``load_state`` of it in an env of the same config and size goes on
        bit for bit as this env would. A push curriculum's level (``push_curriculum.state()``) is not in it: the
        runner saves it on its own, as it did before env states were saved."""
        out: dict = {name: torch.from_numpy(np.array(getattr(self, name))) for name in STATE_ARRAYS}
        out["physics"] = torch.from_numpy(self.batch.state.copy())
        out["rng"] = self.rng.bit_generator.state
        out["nan_resets"] = self.nan_resets
        if self._randomizer is not None:
            out["randomization"] = {k: torch.from_numpy(v) for k, v in self._randomizer.state().items()}
        if self.push_curriculum is not None:
            out["push_ages"] = torch.from_numpy(self.push_curriculum.age.copy())
        return out

    def load_state(self, state: dict) -> None:
        """Continue from ``state()`` of an env of the same config and size (see ``state``).

        Raises:
            ValueError: A state of another size, robot or randomization, naming what does not fit; nothing of
                it is applied then.
        """
        missing = sorted({"physics", "rng", "nan_resets", *STATE_ARRAYS} - set(state))
        if missing:
            raise ValueError(f"env state lacks {', '.join(missing)}")
        physics = np.asarray(state["physics"], dtype=np.float64)
        if physics.shape != self.batch.state.shape:
            raise ValueError(f"env state of shape {physics.shape}, this env's is {self.batch.state.shape}")
        arrays = {name: np.asarray(state[name]) for name in STATE_ARRAYS}
        for name, value in arrays.items():
            if value.shape != np.shape(getattr(self, name)):
                raise ValueError(f"env state {name} has shape {value.shape}, expected {np.shape(getattr(self, name))}")
        for key, present in (("randomization", self._randomizer), ("push_ages", self.push_curriculum)):
            if (key in state) != (present is not None):
                has, config = ("has", "off") if key in state else ("lacks", "on")
                raise ValueError(f"env state {has} {key}, which this env's config has {config}")
        ages = None if self.push_curriculum is None else np.asarray(state["push_ages"])
        if ages is not None and ages.shape != self.push_curriculum.age.shape:
            raise ValueError(f"env state push_ages has shape {ages.shape}, expected {self.push_curriculum.age.shape}")
        try:
            type(self.rng.bit_generator)().state = state["rng"]  # checked on a scratch generator
            nan_resets = int(state["nan_resets"])
        except (TypeError, ValueError, KeyError) as err:
            raise ValueError(f"env state rng or nan_resets is not this env's kind: {err}") from None
        # everything is checked: from here on it is applied (the randomizer checks its own part before writing)
        if self._randomizer is not None:
            self._randomizer.load_state({k: np.asarray(v) for k, v in state["randomization"].items()})
        for name, value in arrays.items():
            if name in ("_obs", "_critic_obs"):  # replaced, not written into: they may be one array
                setattr(self, name, value.astype(np.float64))
            else:
                getattr(self, name)[...] = value
        if ages is not None:
            self.push_curriculum.age[:] = ages
        self.rng.bit_generator.state = state["rng"]
        self.nan_resets = nan_resets
        self.batch.state[:] = physics
        # the position and velocity stages a step leaves current, from which the next step continues
        self.batch.forward(None, stage=mujoco.mjtStage.mjSTAGE_VEL)
        self._warn_seen = self.batch.warning[:, _BAD_STATE_WARNINGS, _WARNING_COUNT].sum(axis=1)

    # ------------------------------------------------------------------ task logic
    def _read_state(self) -> dict[str, np.ndarray]:
        return read_state(self._qpos, self._sensordata, self._sensor, self.robot)

    def _current_targets(self) -> tuple[np.ndarray, np.ndarray]:
        t1 = self.plans[self._arange, self.target_idx]
        t2 = self.plans[self._arange, np.minimum(self.target_idx + 1, self.plan_len - 1)]
        return t1, t2

    def _task_step(
        self, action: np.ndarray, previous_action: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Rewards, footstep window and termination after the physics; ``action`` and ``previous_action`` (n, 12)
        are this step's and the last step's policy actions.

        Returns:
            (n, num_terms) unweighted reward terms, and (n,) fall, self-collision and window-advance flags.
        """
        st = self._read_state()
        cfg_fs = self.cfg.footsteps
        t1, t2 = self._current_targets()
        standing = self.mode == MODE_IDS["standing"]
        spots = scored_spots(t1, self.stance_soles, standing)
        dist, on_target, self.hold, advance = update_window(
            st["sole"], spots, self.hold, cfg_fs.target_radius, cfg_fs.hold_steps
        )

        force_clock = self._clock[self.phase]
        force_clock[standing] = 1.0
        state = reward_state(
            st, t1, t2, dist, on_target & ~advance, force_clock, self.mass, torque=self._actuator_force,
            joint_vel=self._qvel[:, self.robot.qvel_joints], action=action, previous_action=previous_action,
        )  # fmt: skip
        terms = rewards.compute_terms(state, self.cfg.rewards)

        self.last_reached = advance & (self.target_idx < self.plan_len - 1)
        self.targets_reached += self.last_reached
        self.last_sole = st["sole"]
        self.last_pelvis_xy = st["pelvis_pos"][:, :2].copy()  # qpos is overwritten by an auto-reset
        self.target_idx = np.where(advance, np.minimum(self.target_idx + 1, self.plan_len - 1), self.target_idx)

        return terms, fallen(st, self.robot), st["leg_leg"], advance

    def _episode_log(self, ids, fall, self_collision, time_out, nan) -> dict[str, torch.Tensor]:
        length = self._steps[ids].astype(np.float64)
        log = {f"Reward/{name}": self._term_sums[ids, i] / length for i, name in enumerate(rewards.TERMS)}
        log["Episode/length"] = length
        log["Episode/targets_reached"] = self.targets_reached[ids].astype(np.float64)
        log["Termination/fall"] = (fall[ids] & ~nan[ids]).astype(np.float64)
        log["Termination/self_collision"] = (self_collision[ids] & ~fall[ids] & ~nan[ids]).astype(np.float64)
        log["Termination/time_out"] = time_out[ids].astype(np.float64)
        out = {k: torch.from_numpy(v).float().mean() for k, v in log.items()}
        out["Episode/nan_resets"] = torch.tensor(float(self.nan_resets))  # running total of this env
        # Complete episodes feed the rolling windows, whose means go out at every step (see envs.batched.episode_stats).
        complete = ~self._staggered[ids]
        episode_return = self._term_sums[ids].sum(axis=1)
        windows = self.episode_windows
        windows.add("Episodes/return", episode_return[complete])
        windows.add("Episodes/length", length[complete])
        for name in self.mode_names:
            sel = (self.mode[ids] == MODE_IDS[name]) & complete
            windows.add(f"Mode/{name}/return", episode_return[sel])
            windows.add(f"Mode/{name}/episode_length", length[sel])
            windows.add(f"Mode/{name}/targets_reached", self.targets_reached[ids][sel])
        return out

    # ------------------------------------------------------------------ observations
    def _compute_observations(self) -> None:
        t1, t2 = self._current_targets()
        standing = self.mode == MODE_IDS["standing"]
        clean = self.layout.policy_observation(
            self._qpos, self._qvel, np.stack([t1, t2], axis=1), self.phase, self.cycle, standing
        )
        dr = self.cfg.domain_rand
        if dr.enabled and dr.obs_noise_scale > 0:
            self._obs = clean + self.rng.normal(size=clean.shape) * (self.layout.noise_std * dr.obs_noise_scale)
        else:
            self._obs = clean
        if self.cfg.critic_privileged:
            st = self._read_state()
            rot = quat_to_mat(st["pelvis_quat"])
            lin_vel = np.einsum("nji,nj->ni", rot, self._qvel[:, QVEL_PELVIS_LIN])
            height = st["pelvis_pos"][:, 2:3] - st["sole"][:, :, 2].min(axis=1, keepdims=True)
            friction = self._randomizer.friction[:, None] if self._randomizer else np.ones((self.num_envs, 1))
            extra = {
                "lin_vel": lin_vel,
                "pelvis_height": height,
                "grf": st["grf"] / (self.mass * rewards.GRAVITY),
                "friction": friction,
                "push": self._push_force / 100.0,
            }
            self._critic_obs = np.concatenate([clean, self.layout.in_table_order(extra, ("privileged",))], axis=1)
        else:
            self._critic_obs = clean

    # ------------------------------------------------------------------ resets and randomization
    def reset_ids(self, ids: np.ndarray) -> None:
        """Reset the given envs: the robot's keyframe, new randomization, gait phase and footstep plan."""
        ids = np.asarray(ids, dtype=np.int64)
        n = len(ids)
        if n == 0:
            return
        dr = self.cfg.domain_rand
        self.batch.reset(ids, keyframe=self._key, stage=mujoco.mjtStage.mjSTAGE_NONE)
        if dr.enabled:
            self._randomizer.draw(ids, self.cfg.domain_rand, self.rng)
            if dr.init_joint_noise_dist == "gaussian":
                noise = self.rng.normal(0.0, dr.init_joint_noise, size=(n, self.num_actions))
            else:
                noise = self.rng.uniform(-dr.init_joint_noise, dr.init_joint_noise, size=(n, self.num_actions))
            self._qpos[ids, self.robot.qpos_joints] += noise
        self.batch.forward(ids)
        self._warn_seen[ids] = self.batch.warning[ids][:, _BAD_STATE_WARNINGS, _WARNING_COUNT].sum(axis=1)

        episodes = self.episodes.draw(self.rng, n)
        self.phase[ids], self.mode[ids] = episodes.phase, episodes.mode
        plans, lengths = episodes.plans, episodes.lengths
        if dr.enabled:
            plans[..., :2] += self.rng.uniform(-dr.target_jitter_xy, dr.target_jitter_xy, size=plans[..., :2].shape)
            plans[..., 3] += self.rng.uniform(-dr.target_jitter_yaw, dr.target_jitter_yaw, size=plans.shape[:2])
            plans[self.mode[ids] == MODE_IDS["standing"]] = 0.0
        sd, s = self._sensordata, self._sensor
        soles = np.stack([sd[ids][:, s[name]] for name in self.robot.sensors.sole_pos], axis=1)  # (n, 2, 3)
        self.stance_soles[ids] = soles
        origin = soles[:, :, :2].mean(axis=1)
        self.plans[ids] = to_world(plans, origin, np.zeros(n))
        self.plan_len[ids] = lengths
        self.target_idx[ids] = 0
        self.hold[ids] = 0
        self.targets_reached[ids] = 0
        self.prev_action[ids] = 0.0
        self._target_history[:, ids] = self.robot.nominal_pose
        if self._draw_latency:
            low, high = self.cfg.domain_rand.action_latency
            self.latency[ids] = self.rng.integers(low, high + 1, size=n)
        self._ep_len[ids] = 0
        self._staggered[ids] = False
        self._steps[ids] = 0
        self._term_sums[ids] = 0.0
        self._push_left[ids] = 0
        self._push_force[ids] = 0.0
        self._xfrc[ids] = 0.0
        if self.push_curriculum is not None:
            self.push_curriculum.reset(ids)
