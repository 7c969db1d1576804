"""Env overhead benchmark: ``env.step()`` against raw batched physics of the same compiled model.

For each thread count (all cores, then one) it measures, in one run:
  (a) ``env.step()`` with random actions: control steps per second, everything included (observation, reward,
      footstep window, termination, domain randomization, auto-reset);
  (b) the same ``mujoco.batch.Batch`` stepping of the same compiled model with the same action statistics and
      25 substeps, but nothing else: a robot that meets the env's own end condition (pelvis less than 0.6 m
      above the lower sole, leg-on-leg contact, or 400 steps) is put back to the keyframe in C
      (``Batch.reset``), so both loops simulate the same standing-and-falling workload;
and prints the ratio (a)/(b). Both are timed in alternating rounds; the best round of each is kept.

Usage:
    python scripts/bench_env.py [--num-envs 256] [--steps 200] [--rounds 3] [--task jvrc_forward] [--domain-rand]
        [--json]
"""

from __future__ import annotations

import argparse
import json
import os
import time

import mujoco
import numpy as np
import torch
from mujoco import batch as mj_batch

import envs
from envs.task.state import sensor_slices

ACTION_STD = 0.1  # rad, random actions for both loops


def time_env(env: envs.StepEnv, steps: int, rng: np.random.Generator) -> float:
    shape = (steps, env.num_envs, env.num_actions)
    actions = torch.from_numpy(rng.normal(0.0, ACTION_STD, size=shape).astype(np.float32))
    start = time.perf_counter()
    for i in range(steps):
        env.step(actions[i])
    return steps * env.num_envs / (time.perf_counter() - start)


def time_physics(env: envs.StepEnv, batch: mj_batch.Batch, steps: int, rng: np.random.Generator) -> float:
    ctrl, qpos, sensordata = batch.bind("ctrl"), batch.bind("qpos"), batch.bind("sensordata")
    sensors = sensor_slices(env.model)  # addresses in this batch's sensordata, the same model as the env's
    robot = env.robot
    sole_z = [sensors[name].start + 2 for name in robot.sensors.sole_pos]
    leg_leg = sensors[robot.sensors.leg_leg].start
    key = env.model.key(robot.keyframe).id
    age = np.zeros(batch.nsim, dtype=np.int64)
    actions = rng.normal(0.0, ACTION_STD, size=(steps, batch.nsim, env.num_actions))
    start = time.perf_counter()
    for i in range(steps):
        ctrl[:] = robot.nominal_pose + actions[i]
        batch.step(None, nstep=env.substeps, stage=mujoco.mjtStage.mjSTAGE_VEL)
        age += 1
        ended = (qpos[:, 2] - sensordata[:, sole_z].min(axis=1) < robot.fall_height) | (sensordata[:, leg_leg] > 0)
        ended = np.flatnonzero(ended | (age >= env.max_episode_length))
        if len(ended):
            batch.reset(ended, keyframe=key)
            age[ended] = 0
    return steps * batch.nsim / (time.perf_counter() - start)


def run(task: str, num_envs: int, steps: int, rounds: int, threads: list[int], domain_rand: bool) -> list[dict]:
    rows = []
    for nthread in threads:
        torch.set_num_threads(1)
        env = envs.make(task, num_envs, seed=0, sim={"nthread": nthread}, domain_rand={"enabled": domain_rand})
        batch = mj_batch.Batch(env.model, num_envs, nthread=nthread, persistent=True)
        batch.reset(None, keyframe=env.model.key("half_sitting").id)
        rng = np.random.default_rng(0)
        time_env(env, 50, rng)  # warm-up: let the episodes desynchronize
        time_physics(env, batch, 50, rng)
        env_rates, phys_rates = [], []
        for _ in range(rounds):
            env_rates.append(time_env(env, steps, rng))
            phys_rates.append(time_physics(env, batch, steps, rng))
        env_rate, phys_rate = max(env_rates), max(phys_rates)
        rows.append(
            {
                "task": task,
                "num_envs": num_envs,
                "threads": nthread or os.cpu_count(),
                "substeps": env.substeps,
                "domain_rand": domain_rand,
                "env_steps_per_s": round(env_rate, 1),
                "physics_steps_per_s": round(phys_rate, 1),
                "physics_mj_steps_per_s": round(phys_rate * env.substeps, 1),
                "ratio": round(env_rate / phys_rate, 3),
            }
        )
    return rows


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--task", default="jvrc_forward", choices=envs.TASKS)
    parser.add_argument("--num-envs", type=int, default=256)
    parser.add_argument("--steps", type=int, default=200, help="control steps per timed round")
    parser.add_argument("--rounds", type=int, default=3)
    parser.add_argument("--domain-rand", action="store_true", help="randomize the env (the physics loop is not)")
    parser.add_argument("--json", action="store_true", help="print one line holding a JSON list of rows")
    args = parser.parse_args()
    rows = run(args.task, args.num_envs, args.steps, args.rounds, [0, 1], args.domain_rand)
    if args.json:
        print(json.dumps(rows))
        return
    header = (
        f"{'num_envs':>8} {'threads':>7} {'env steps/s':>12} {'physics steps/s':>16} {'mj_step/s':>10} {'ratio':>6}"
    )
    print(header)
    for r in rows:
        print(
            f"{r['num_envs']:>8} {r['threads']:>7} {r['env_steps_per_s']:>12.0f} {r['physics_steps_per_s']:>16.0f}"
            f" {r['physics_mj_steps_per_s']:>10.0f} {r['ratio']:>6.3f}"
        )


if __name__ == "__main__":
    main()
