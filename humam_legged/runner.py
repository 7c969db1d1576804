"""``HumamRunner``: rsl-rl's ``OnPolicyRunner`` with resumable numbering, Ctrl-C checkpoints, a CSV of progress,
one console line per iteration, and multi-process training on CPU (gloo) as well as GPU (NCCL)."""

from __future__ import annotations

import contextlib
import csv
import datetime
import io
import os
import signal
import statistics
import time
from collections import deque
from pathlib import Path

import torch
from rsl_rl.runners import OnPolicyRunner
from rsl_rl.utils import check_nan

from envs.config import WALKING_MODES
from envs.rewards import TERMS

SECOND_SIGINT_S = 1.0  # a Ctrl-C this long after the first aborts at once
ETA_WINDOW = 20  # iterations behind the ETA (a moving mean)
WARMUP_ITERATIONS = 2  # the first iterations of a session compile and allocate: kept out of the ETA
PROJECT_ROOT = Path(__file__).resolve().parent.parent
MODE_STATS = ("return", "episode_length", "targets_reached")
MODE_KEYS = [f"Mode/{m}/{stat}" for m in WALKING_MODES for stat in MODE_STATS]
EPISODE_WINDOW = 100  # finished episodes behind each mean (as rsl-rl's return buffer), overall and per mode
CHECKPOINT_KEYS = ("actor_state_dict", "critic_state_dict", "optimizer_state_dict", "iter")


def _first_line(err: BaseException) -> str:
    text = str(err).strip()
    return text.splitlines()[0] if text else type(err).__name__


def read_checkpoint(path: str | os.PathLike) -> dict:
    """The saved dict of an rsl-rl checkpoint (on the CPU).

    Raises:
        FileNotFoundError: No such file.
        ValueError: A damaged or truncated file, or one that is not an rsl-rl checkpoint (one line, naming it).
    """
    if not os.path.isfile(path):
        raise FileNotFoundError(f"checkpoint not found: {path}")
    try:
        saved = torch.load(path, weights_only=False, map_location="cpu")
    except Exception as err:  # a damaged file surfaces as any of pickle's, zipfile's or torch's error types
        raise ValueError(f"checkpoint {path} is damaged or not a checkpoint ({_first_line(err)})") from None
    missing = [key for key in CHECKPOINT_KEYS if not isinstance(saved, dict) or key not in saved]
    if missing:
        raise ValueError(f"checkpoint {path} is not an rsl-rl checkpoint (no {', '.join(missing)})")
    return saved


def state_dict_mismatch(model: torch.nn.Module, state: dict) -> str | None:
    """How ``state`` fails to fit ``model`` (missing or extra tensors, shapes), in one line; None if it fits."""
    own = model.state_dict()
    if not isinstance(state, dict):
        return f"a {type(state).__name__} instead of a state dict"
    problems = []
    missing = [k for k in own if k not in state]
    extra = [k for k in state if k not in own]
    if missing:
        problems.append(f"{len(missing)} tensor(s) of this model missing, e.g. {missing[0]}")
    if extra:
        problems.append(f"{len(extra)} tensor(s) this model does not have, e.g. {extra[0]}")
    for key in own:
        theirs = state.get(key)
        if isinstance(theirs, torch.Tensor) and theirs.shape != own[key].shape:
            problems.append(f"{key} is {tuple(theirs.shape)} in the file but {tuple(own[key].shape)} here")
            break
    return "; ".join(problems) or None


PROGRESS_FIELDS = (
    ["iteration", "env_samples", "wall_s", "resumed", "mean_return", "mean_episode_length"]
    + [f"Reward/{t}" for t in TERMS]
    + ["targets_reached", "fps", "collect_s", "learn_s", "learning_rate", "action_std"]
    + ["Loss/value", "Loss/surrogate", "Loss/entropy", "nan_resets"]
    + MODE_KEYS
)


class HumamRunner(OnPolicyRunner):
    """On-policy runner whose iteration numbers continue across resumes.

    ``save()`` stores the last *completed* iteration; ``load()`` makes ``learn()`` start at the next one. A SIGINT
    (Ctrl-C) stops after the current env step, writes ``model_<last completed>.pt`` and returns. Under torchrun the
    ranks finish the current rollout and agree to stop before the update, so none is left in a collective.
    """

    def __init__(self, env, train_cfg: dict, log_dir: str | None = None, device: str = "cpu") -> None:
        super().__init__(env, train_cfg, log_dir=log_dir, device=device)
        self.next_iteration = 0
        self.interrupted = False
        self._stop_requested = False
        self._stop_time = 0.0
        self._samples = 0
        self._wall = 0.0
        self.timings: list[tuple[float, float]] = []  # (collect_s, learn_s) per iteration of this process
        # The last EPISODE_WINDOW complete episodes (the env leaves out those cut short by a staggered start), overall
        # and per mode, so a mode that lags is visible in the mixture. Checkpoints carry them, so a resumed run's
        # curve continues where it stopped instead of restarting from the first short episodes.
        keys = ["Episodes/return", "Episodes/length", *MODE_KEYS]
        self.episode_buffers = {k: deque(maxlen=EPISODE_WINDOW) for k in keys}
        self._resumed = False
        self._iteration_s: deque[float] = deque(maxlen=ETA_WINDOW)
        # rsl-rl stores the git diff of its own install; ours is what reproduces a run (none outside a checkout)
        self.logger.git_status_repos = [str(PROJECT_ROOT)] if (PROJECT_ROOT / ".git").exists() else []
        self.progress_path = Path(log_dir) / "progress.csv" if log_dir and self.gpu_global_rank == 0 else None
        if self.progress_path is not None and self.progress_path.exists():
            rows = list(csv.DictReader(self.progress_path.open()))
            if rows:
                self._samples, self._wall = int(rows[-1]["env_samples"]), float(rows[-1]["wall_s"])

    # ------------------------------------------------------------------ checkpoints
    def save(self, path: str, infos: dict | None = None) -> None:
        self.current_learning_iteration = self.next_iteration - 1
        buffers = {k: list(b) for k, b in self.episode_buffers.items()}
        saved = self.alg.save()  # rsl-rl's save, with the file written whole and then renamed into place, so that
        saved["iter"] = self.current_learning_iteration  # a save cut short never leaves a torn checkpoint
        saved["infos"] = {**(infos or {}), "episode_buffers": buffers}
        partial = f"{path}.partial"
        torch.save(saved, partial)
        os.replace(partial, path)
        self.logger.save_model(path, self.current_learning_iteration)

    def load(self, path: str, load_cfg: dict | None = None, strict: bool = True, map_location: str | None = None):
        """rsl-rl's ``load`` after checking the file: a damaged file or one of another policy or observation size
        raises ``ValueError`` (``FileNotFoundError`` if missing), one line naming the file and the problem."""
        saved = read_checkpoint(path)
        for name in ("actor", "critic"):
            if strict and (load_cfg is None or load_cfg.get(name)):
                model = getattr(self.alg, f"_raw_{name}", getattr(self.alg, name))  # the uncompiled module
                problem = state_dict_mismatch(model, saved[f"{name}_state_dict"])
                if problem:
                    raise ValueError(f"checkpoint {path} does not match this policy/config ({name}: {problem})")
        try:
            infos = super().load(path, load_cfg=load_cfg, strict=strict, map_location=map_location)
        except (RuntimeError, ValueError, KeyError) as err:  # e.g. an optimizer state of other parameter groups
            raise ValueError(f"checkpoint {path} does not match this policy/config: {_first_line(err)}") from None
        self.next_iteration = self.current_learning_iteration + 1
        for key, values in ((infos or {}).get("episode_buffers") or {}).items():
            if key in self.episode_buffers:
                self.episode_buffers[key].extend(values)
        self._resumed = True
        self._truncate_progress()
        return infos

    def _truncate_progress(self) -> None:
        """Drop progress rows at or after ``next_iteration`` (resuming from an older checkpoint) and continue the
        sample and wall-clock totals from the last kept row."""
        if self.progress_path is None or not self.progress_path.exists():
            return
        with self.progress_path.open() as f:
            rows = list(csv.DictReader(f))
        kept = [r for r in rows if int(r["iteration"]) < self.next_iteration]
        if len(kept) != len(rows):
            self._write_progress(kept)
        self._samples = int(kept[-1]["env_samples"]) if kept else 0
        self._wall = float(kept[-1]["wall_s"]) if kept else 0.0

    def checkpoint_path(self, iteration: int) -> str:
        return os.path.join(self.logger.log_dir, f"model_{max(iteration, 0)}.pt")

    # ------------------------------------------------------------------ training loop
    def learn(self, num_learning_iterations: int, init_at_random_ep_len: bool = False) -> None:
        """Run ``num_learning_iterations`` PPO iterations starting at ``next_iteration``."""
        if init_at_random_ep_len:
            self.env.episode_length_buf = torch.randint_like(
                self.env.episode_length_buf, high=int(self.env.max_episode_length)
            )
        obs = self.env.get_observations().to(self.device)
        self.alg.train_mode()
        if self.is_distributed:
            self.alg.broadcast_parameters()
        with contextlib.redirect_stdout(io.StringIO()):  # rsl-rl's note of where it stored the git diff
            self.logger.init_logging_writer()
        writer = self.logger.writer
        self._stop_requested = self.interrupted = False
        start_it = self.next_iteration
        total_it = start_it + num_learning_iterations
        previous = signal.signal(signal.SIGINT, self._on_sigint)
        self._iteration_s.clear()
        if writer is not None and self.cfg.get("torch_compile_mode"):
            print(
                f"warm-up: compiling the policy (torch.compile, mode {self.cfg['torch_compile_mode']}); the first "
                "iterations take longer and are left out of the ETA",
                flush=True,
            )
        try:
            for it in range(start_it, total_it):
                t0 = time.time()
                with torch.inference_mode():
                    for _ in range(self.cfg["num_steps_per_env"]):
                        actions = self.alg.act(obs)
                        obs, rewards, dones, extras = self.env.step(actions.to(self.env.device))
                        if self.cfg.get("check_for_nan", True):
                            check_nan(obs, rewards, dones)
                        obs, rewards, dones = obs.to(self.device), rewards.to(self.device), dones.to(self.device)
                        self.alg.process_env_step(obs, rewards, dones, extras)
                        self.logger.process_env_step(rewards, dones, extras, None)
                        if self._stop_requested and not self.is_distributed:
                            break
                    if self._stop_agreed():
                        self.alg.storage.clear()
                        self.interrupted = True
                        break
                    collect = time.time() - t0
                    t1 = time.time()
                    self.alg.compute_returns(obs)
                loss = self.alg.update()
                learn = time.time() - t1
                self.next_iteration = it + 1
                if it - start_it >= WARMUP_ITERATIONS:
                    self._iteration_s.append(time.time() - t0)
                self._log(it, start_it, total_it, collect, learn, loss)
                if writer is not None and it % self.cfg["save_interval"] == 0:
                    self.save(self.checkpoint_path(it))
        finally:
            signal.signal(signal.SIGINT, previous)
        if writer is not None:
            self.save(self.checkpoint_path(self.next_iteration - 1))
            if self.interrupted:
                print(f"Interrupted: saved {self.checkpoint_path(self.next_iteration - 1)}; resume with --resume")
            self.logger.stop_logging_writer()

    def _stop_agreed(self) -> bool:
        """Whether any rank was asked to stop (a MAX all-reduce of the flag in a distributed run)."""
        if not self.is_distributed:
            return self._stop_requested
        flag = torch.tensor([float(self._stop_requested)], device=self.device)
        torch.distributed.all_reduce(flag, op=torch.distributed.ReduceOp.MAX)
        return bool(flag.item())

    def _on_sigint(self, signum, frame) -> None:
        # A terminal's Ctrl-C reaches every process of the group and torchrun forwards its own copy to the ranks:
        # only a second Ctrl-C well after the first aborts.
        if self._stop_requested:
            if time.monotonic() - self._stop_time > SECOND_SIGINT_S:
                raise KeyboardInterrupt
            return
        self._stop_requested, self._stop_time = True, time.monotonic()
        print("\nCtrl-C: finishing this env step, then saving a checkpoint (Ctrl-C again to abort)", flush=True)

    # ------------------------------------------------------------------ logging
    def _log(self, it, start_it, total_it, collect, learn, loss: dict) -> None:
        lg = self.logger
        samples = self.cfg["num_steps_per_env"] * self.env.num_envs * self.gpu_world_size
        self.timings.append((collect, learn))
        self._samples += samples
        self._wall += collect + learn
        extras: dict[str, float] = {}
        for key in dict.fromkeys(k for info in lg.ep_extras for k in info):
            values = [torch.as_tensor(info[key], dtype=torch.float).reshape(-1) for info in lg.ep_extras if key in info]
            if key in self.episode_buffers:
                self.episode_buffers[key].extend(torch.cat(values).tolist())
            else:
                extras[key if "/" in key else f"Episode/{key}"] = float(torch.cat(values).mean())
        lg.ep_extras.clear()
        means = {k: statistics.mean(b) for k, b in self.episode_buffers.items() if b}
        mode_means = {k: v for k, v in means.items() if k.startswith("Mode/")}
        mean_return = means.get("Episodes/return", float("nan"))
        mean_length = means.get("Episodes/length", float("nan"))
        resumed, self._resumed = self._resumed, False
        fps = samples / max(collect + learn, 1e-9)
        std = float(self.alg.get_policy().output_std.detach().mean())
        if lg.writer is None:
            return
        scalars = {
            **extras,
            **mode_means,
            **{f"Loss/{k}": v for k, v in loss.items()},
            "Loss/learning_rate": self.alg.learning_rate,
            "Policy/mean_std": std,
            "Perf/total_fps": fps,
            "Perf/collection_time": collect,
            "Perf/learning_time": learn,
        }
        if "Episodes/return" in means:
            scalars["Train/mean_reward"] = mean_return
            scalars["Train/mean_episode_length"] = mean_length
        for key, value in scalars.items():
            lg.writer.add_scalar(key, value, it)
        if self.progress_path is not None:
            row = {
                "iteration": it,
                "env_samples": self._samples,
                "wall_s": round(self._wall, 3),
                "resumed": int(resumed),
                "mean_return": mean_return,
                "mean_episode_length": mean_length,
                **{f"Reward/{t}": extras.get(f"Reward/{t}", float("nan")) for t in TERMS},
                "targets_reached": extras.get("Episode/targets_reached", float("nan")),
                "fps": round(fps, 1),
                "collect_s": round(collect, 4),
                "learn_s": round(learn, 4),
                "learning_rate": self.alg.learning_rate,
                "action_std": std,
                "Loss/value": loss.get("value", float("nan")),
                "Loss/surrogate": loss.get("surrogate", float("nan")),
                "Loss/entropy": loss.get("entropy", float("nan")),
                "nan_resets": extras.get("Episode/nan_resets", 0.0),
                **{k: mode_means.get(k, float("nan")) for k in MODE_KEYS},
            }
            self._append_progress(row)
        if self._iteration_s:
            eta = str(datetime.timedelta(seconds=int(statistics.mean(self._iteration_s) * (total_it - it - 1))))
        else:
            eta = "after warm-up"
        modes = getattr(self.env.unwrapped, "mode_names", ())
        per_mode = " ".join(
            f"{m} {mode_means[f'Mode/{m}/return']:.0f}" for m in modes if f"Mode/{m}/return" in mode_means
        )
        print(
            f"it {it:5d}/{total_it - 1} | return {mean_return:7.2f} | ep len {mean_length:6.1f} | "
            f"targets {extras.get('Episode/targets_reached', float('nan')):5.2f} | "
            f"fps {fps:6.0f} | collect {collect:5.2f}s learn {learn:5.2f}s | "
            f"samples {self._samples / 1e6:6.2f}M | ETA {eta}"
            + (f" | per mode: {per_mode}" if len(modes) > 1 and per_mode else "")
            + (" | resumed: episode statistics from the checkpoint" if resumed else ""),
            flush=True,
        )

    def _append_progress(self, row: dict) -> None:
        """Append one row to ``progress.csv``; a file written with older columns is rewritten with the current
        header first (its missing columns empty), so a resumed run of an earlier version stays one table."""
        path = self.progress_path
        if path.exists():
            with path.open() as f:
                header = next(csv.reader(f), [])
            if header != PROGRESS_FIELDS:
                with path.open() as f:
                    self._write_progress(list(csv.DictReader(f)))
        new = not path.exists()
        with path.open("a", newline="") as f:
            writer = csv.DictWriter(f, fieldnames=PROGRESS_FIELDS)
            if new:
                writer.writeheader()
            writer.writerow(row)

    def _write_progress(self, rows: list[dict]) -> None:
        """Rewrite ``progress.csv`` with the current columns: missing ones empty, unknown and ragged ones dropped."""
        with self.progress_path.open("w", newline="") as f:
            writer = csv.DictWriter(f, fieldnames=PROGRESS_FIELDS, extrasaction="ignore")
            writer.writeheader()
            writer.writerows({k: v for k, v in r.items() if k is not None} for r in rows)

    # ------------------------------------------------------------------ distributed
    def _configure_multi_gpu(self) -> None:
        """torchrun support on CPU (gloo) and GPU (NCCL); rsl-rl's own version is NCCL + CUDA only."""
        self.gpu_world_size = int(os.getenv("WORLD_SIZE", "1"))
        self.is_distributed = self.gpu_world_size > 1
        self.gpu_local_rank = int(os.getenv("LOCAL_RANK", "0")) if self.is_distributed else 0
        self.gpu_global_rank = int(os.getenv("RANK", "0")) if self.is_distributed else 0
        if not self.is_distributed:
            self.cfg["multi_gpu"] = None
            return
        self.cfg["multi_gpu"] = {
            "global_rank": self.gpu_global_rank,
            "local_rank": self.gpu_local_rank,
            "world_size": self.gpu_world_size,
        }
        cuda = str(self.device).startswith("cuda")
        if cuda and str(self.device) != f"cuda:{self.gpu_local_rank}":
            raise ValueError(
                f"device {self.device!r} does not match local rank {self.gpu_local_rank}: use cuda:LOCAL_RANK"
            )
        if not torch.distributed.is_initialized():
            torch.distributed.init_process_group(
                backend="nccl" if cuda else "gloo", rank=self.gpu_global_rank, world_size=self.gpu_world_size
            )
        if cuda:
            torch.cuda.set_device(self.gpu_local_rank)
