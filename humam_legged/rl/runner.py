"""``HumamRunner``: rsl-rl's ``OnPolicyRunner`` with what this project adds to it, and nothing else.

- Ctrl-C checkpoints: a SIGINT finishes the current iteration (rollout and update: 2 s with the ``fast`` preset
  on two cores), writes ``model_<it>.pt`` and returns; the ranks of a multi-process run agree to stop at the same
  iteration, so none is left waiting in a collective. torchrun kills its ranks 30 s after forwarding the signal
  (``--shutdown_timeout``), ample for our presets.
- Multi-process training on CPU (gloo) as well as GPU (NCCL); rsl-rl's own set-up is NCCL on CUDA only.
- Checkpoints written whole and then renamed into place, carrying the envs' state (``StepEnv.state``),
  torch's generators (of every rank, gathered on rank 0, in a multi-process run), the episode windows and the push
  curriculum's level, so that a resumed run goes on bit for bit as if it had not stopped (``progress.csv`` and
  the weights; rsl-rl's own tensorboard reward and episode-length curves start their buffers again). A checkpoint
  without the envs' state (an older one, or one of another number of ranks) restarts every env instead: the
  curve then continues from the windows, held for the first ``held_iterations`` after the restart (see
  ``envs.batched.episode_stats``), and the pushes stay as hard; read once with torch's safe loader
  (``read_checkpoint``), never by rsl-rl's own ``load``, which would run whatever code a crafted file names.

Iteration numbering across resumes, the learning loop and the averaging of what the env reports are rsl-rl's;
``progress.csv`` and the console line come from its log-writer extension point (``humam_legged.rl.progress``).
"""

from __future__ import annotations

import contextlib
import io
import math
import os
import signal
import time
from pathlib import Path

import torch
from rsl_rl.runners import OnPolicyRunner
from rsl_rl.runners import on_policy_runner as rsl_rl_runner_module
from rsl_rl.utils.logger import Logger

from envs.batched.episode_stats import EpisodeWindows
from humam_legged.rl.checkpoints import checkpoint_iteration, first_line, read_checkpoint, state_dict_mismatch
from humam_legged.rl.progress import ProgressWriter

SECOND_SIGINT_S = 1.0  # a Ctrl-C this long after the first aborts at once
PROJECT_ROOT = Path(__file__).resolve().parents[2]


class _StopRequested(Exception):
    """Raised inside rsl-rl's loop once the stop is agreed and the iteration's checkpoint is written."""


class _QuietLogger(Logger):
    """rsl-rl's logger without its console block (``ProgressWriter`` prints one line per iteration instead) that
    keeps each iteration's ``(collect_s, learn_s)`` in ``timings``, on every rank, for the benchmarks."""

    def __init__(self, **kwargs) -> None:
        super().__init__(**kwargs)
        self.timings: list[tuple[float, float]] = []

    def log(self, it: int, start_it: int, total_it: int, collect_time: float, learn_time: float, **kwargs) -> None:
        self.timings.append((collect_time, learn_time))
        with contextlib.redirect_stdout(io.StringIO()):
            super().log(it, start_it, total_it, collect_time, learn_time, **kwargs)
        if isinstance(self.writer, ProgressWriter):
            self.writer.flush()  # the iteration's row and console line, now that it has every scalar

    def init_logging_writer(self) -> None:
        with contextlib.redirect_stdout(io.StringIO()):  # its note of where it stored the git diff
            super().init_logging_writer()


@contextlib.contextmanager
def _without_sync_notice():
    """Drop rsl-rl's "Synchronizing parameters for rank N..." line (one per rank at every start, saying nothing a
    user can act on); every other line of its runner module prints as before."""

    def quiet_print(*args, **kwargs) -> None:
        if not (args and str(args[0]).startswith("Synchronizing parameters for rank")):
            print(*args, **kwargs)

    rsl_rl_runner_module.print = quiet_print  # a module global shadows the builtin for that module only
    try:
        yield
    finally:
        del rsl_rl_runner_module.print


class HumamRunner(OnPolicyRunner):
    """On-policy runner with Ctrl-C checkpoints, CPU multi-process training and episode windows in checkpoints.

    ``next_iteration`` is the iteration ``learn()`` starts at: 0 for a new run, the checkpoint's plus one after
    ``load()``. ``interrupted`` tells whether the last ``learn()`` stopped on a Ctrl-C.
    """

    def __init__(self, env, train_cfg: dict, log_dir: str | None = None, device: str = "cpu") -> None:
        backend = train_cfg.get("logger", "tensorboard")
        writer = f"{ProgressWriter.__module__}:{ProgressWriter.__name__}"
        train_cfg = {**train_cfg, "logger": {"class_name": writer, "backend": backend}}
        super().__init__(env, train_cfg, log_dir=log_dir, device=device)
        self.logger = _QuietLogger(
            log_dir=log_dir,
            cfg=self.cfg,
            env_cfg=self.env.cfg,
            num_envs=self.env.num_envs,
            is_distributed=self.is_distributed,
            gpu_world_size=self.gpu_world_size,
            gpu_global_rank=self.gpu_global_rank,
            device=self.device,
        )
        # rsl-rl stores the git diff of its own install; ours is what reproduces a run (none outside a checkout)
        self.logger.git_status_repos = [str(PROJECT_ROOT)] if (PROJECT_ROOT / ".git").exists() else []
        self.iteration_callbacks += [
            self._log_episode_windows,
            self._save_on_time,
            self._stop_on_request,
            self._schedule_next_update,
            self._gather_rank_states,
        ]
        self.interrupted = False
        self._restored = False  # load() restored episode windows, which the next learn() holds for a while
        self.env_restored = False  # load() restored the envs and torch's generator: the run goes on bit for bit
        self._held_left = 0  # iterations the windows are still held for
        self._stop_requested = False
        self._stop_time = 0.0
        self._stopping = False
        self._save_interval = int(self.cfg["save_interval"])  # the configured interval; a due save sets 1 for one
        self._last_save_time = time.monotonic()
        self._last_iteration = -1  # the last iteration of the current learn(), whose checkpoint rsl-rl always writes
        self._rank_states: tuple[int, list[dict]] | None = None  # (iteration, every rank's envs and generator)

    @property
    def next_iteration(self) -> int:
        """The iteration ``learn()`` starts at: 0 for a new run, the loaded checkpoint's plus one."""
        return 0 if self.current_learning_iteration is None else self.current_learning_iteration + 1

    @property
    def timings(self) -> list[tuple[float, float]]:
        """(collect_s, learn_s) of every iteration this process ran."""
        return self.logger.timings

    @property
    def episode_windows(self) -> EpisodeWindows:
        """The env's windows of the last complete episodes (saved in and restored from checkpoints)."""
        return self.env.unwrapped.episode_windows

    # ------------------------------------------------------------------ checkpoints
    def save(self, path: str, infos: dict | None = None) -> None:
        saved = self.alg.save()
        saved["iter"] = self.current_learning_iteration
        saved["infos"] = {**(infos or {}), "episode_buffers": self.episode_windows.state()}
        curriculum = self.env.unwrapped.push_curriculum
        if curriculum is not None:
            saved["infos"]["push_curriculum"] = curriculum.state()
        if not self.is_distributed:
            saved["infos"].update(self._rank_state())
        elif self._rank_states is not None and self._rank_states[0] == self.current_learning_iteration:
            saved["infos"]["rank_states"] = self._rank_states[1]  # gathered from every rank for this iteration
        partial = f"{path}.partial"  # a save cut short never leaves a torn checkpoint
        torch.save(saved, partial)
        os.replace(partial, path)
        self._drop_old_checkpoints(Path(path))
        self.logger.save_model(path, self.current_learning_iteration)
        self._last_save_time = time.monotonic()
        if self._stopping:
            raise _StopRequested

    def _rank_state(self) -> dict:
        """This process's envs, torch's generators (the learner's action noise and minibatch order draw from
        them) and a memory actor's state: what a resume needs, besides the models, to go on bit for bit. Nothing for a
        memory actor under ``checkpoint_memory_state: false``."""
        hidden = self.alg._raw_actor.get_hidden_state()  # a memory actor's state, mid-episode in every env
        if hidden is not None and not self.cfg.get("checkpoint_memory_state", True):
            return {}  # without its memory an episode cannot go on, so the resume restarts every env
        state = {"env_state": self.env.unwrapped.state(), "torch_rng_state": torch.get_rng_state()}
        if str(self.device).startswith("cuda"):
            state["cuda_rng_state"] = torch.cuda.get_rng_state(self.device)
        if hidden is not None:
            parts = hidden if isinstance(hidden, tuple) else (hidden,)
            state["actor_hidden_state"] = [part.clone() for part in parts]
        return state

    def _drop_old_checkpoints(self, newest: Path) -> None:
        """With ``keep_checkpoints`` N > 0, delete all but the newest N ``model_<it>.pt`` next to ``newest``."""
        keep = int(self.cfg.get("keep_checkpoints", 0))
        if keep <= 0:
            return
        models = sorted(newest.parent.glob("model_*.pt"), key=checkpoint_iteration)
        for old in models[:-keep]:
            if old != newest:
                old.unlink(missing_ok=True)

    def load(
        self,
        path: str,
        load_cfg: dict | None = None,
        strict: bool = True,
        map_location: str | None = None,
        trust: bool = False,
        envs: bool = False,
    ) -> dict | None:
        """Restore models, optimizer, iteration, episode windows and the push curriculum's level from a checkpoint
        read once, safely; with ``envs`` (a resume) also the envs' state and torch's generator, where the
        checkpoint holds them for envs like these (``env_restored`` says whether it did).

        rsl-rl's own ``load`` unpickles the file with ``weights_only=False``, which runs any code a crafted file
        names; this reads it with ``read_checkpoint`` (the safe loader unless ``trust``) and hands the dict to the
        algorithm, so no path reaches rsl-rl's loader. Tensors are read on the CPU and copied to the models'
        device (``map_location`` is accepted for rsl-rl's signature and not needed).

        Returns:
            The checkpoint's ``infos``.

        Raises:
            FileNotFoundError: No such file.
            UnsafeCheckpointError: The safe loader refused it (objects that are not weights).
            ValueError: A damaged file, or one of another policy or observation size (one line naming the file).
        """
        saved = self._load_models(path, load_cfg, strict, trust)
        if saved["load_iteration"]:
            self.current_learning_iteration = saved["iter"]
        infos = saved.get("infos")
        self.episode_windows.load((infos or {}).get("episode_buffers") or {})
        curriculum = self.env.unwrapped.push_curriculum
        if curriculum is not None and (infos or {}).get("push_curriculum"):
            try:
                curriculum.load(infos["push_curriculum"])
            except ValueError as err:
                raise ValueError(f"checkpoint {path}: {err}") from None
        self.env_restored = envs and self._load_env_state(infos or {}, path)
        self._restored = True
        return infos

    def _load_env_state(self, infos: dict, path: str) -> bool:
        """The envs and torch's generator as the checkpoint left them, so that the run goes on bit for bit: in a
        multi-process run each rank takes its own from the checkpoint's ``rank_states``. False (every env
        restarts) for a checkpoint without them (an older one, or one of another number of ranks) or one whose
        envs do not fit this run's (another ``num_envs``)."""
        if self.is_distributed:
            states = infos.get("rank_states") or []
            if len(states) != self.gpu_world_size:
                if states and self.gpu_global_rank == 0:
                    ranks = f"saved by {len(states)} ranks, not {self.gpu_world_size}"
                    print(f"checkpoint {path}: {ranks}: every env restarts")
                return False
            mine = states[self.gpu_global_rank]
        else:
            mine = infos
        if not {"env_state", "torch_rng_state"} <= set(mine):
            return False
        try:
            self.env.unwrapped.load_state(mine["env_state"])
        except (ValueError, KeyError, TypeError) as err:
            if self.gpu_global_rank == 0:
                print(f"checkpoint {path}: its envs do not fit this run ({first_line(err)}): every env restarts")
            return False
        torch.set_rng_state(mine["torch_rng_state"])
        if str(self.device).startswith("cuda") and "cuda_rng_state" in mine:
            torch.cuda.set_rng_state(mine["cuda_rng_state"], self.device)
        parts = mine.get("actor_hidden_state")
        if parts is not None and self.alg._raw_actor.is_recurrent:  # the episodes go on, so does their memory
            parts = [part.to(self.device) for part in parts]
            self.alg._raw_actor.reset(hidden_state=parts[0] if len(parts) == 1 else tuple(parts))
        return True

    def init_from(self, path: str, trust: bool = False) -> None:
        """Start a new run from the actor, critic and optimizer of another run's checkpoint (a fine-tune, e.g.
        of a shipped policy under a harder preset): the iteration count and the episode statistics stay this
        run's own. Raises as ``load``."""
        self._load_models(path, {"actor": True, "critic": True, "optimizer": True}, True, trust)

    def _load_models(self, path: str, load_cfg: dict | None, strict: bool, trust: bool) -> dict:
        """The checkpoint read safely and its models handed to the algorithm; returns it, with ``load_iteration``
        (whether its iteration applies) added."""
        saved = read_checkpoint(path, trust=trust)
        for name in ("actor", "critic"):
            if strict and (load_cfg is None or load_cfg.get(name)):
                model = getattr(self.alg, f"_raw_{name}", getattr(self.alg, name))  # the uncompiled module
                problem = state_dict_mismatch(model, saved[f"{name}_state_dict"])
                if problem:
                    raise ValueError(f"checkpoint {path} does not match this policy/config ({name}: {problem})")
        try:
            load_iteration = self.alg.load(saved, load_cfg, strict)
        except (RuntimeError, ValueError, KeyError) as err:  # e.g. an optimizer state of other parameter groups
            raise ValueError(f"checkpoint {path} does not match this policy/config: {first_line(err)}") from None
        return {**saved, "load_iteration": load_iteration}

    def checkpoint_path(self, iteration: int) -> str:
        return os.path.join(self.logger.log_dir, f"model_{max(iteration, 0)}.pt")

    @property
    def held_iterations(self) -> int:
        """Iterations after a resume whose episodes do not enter the restored windows: enough for an episode that
        starts with the restart to time out, so that the windows take short and long episodes alike again."""
        return math.ceil(int(self.env.max_episode_length) / self.cfg["num_steps_per_env"])

    # ------------------------------------------------------------------ training loop
    def learn(self, num_learning_iterations: int, init_at_random_ep_len: bool = False) -> None:
        """Run ``num_learning_iterations`` PPO iterations starting at ``next_iteration``; Ctrl-C stops cleanly."""
        start_it = self.next_iteration
        self.cfg["logger"].update(
            samples_per_iteration=self.cfg["num_steps_per_env"] * self.env.num_envs * self.gpu_world_size,
            episode_length=int(self.env.max_episode_length),
            start_iteration=start_it,
            total_iterations=start_it + num_learning_iterations,
        )
        if self.gpu_global_rank == 0 and self.cfg.get("torch_compile_mode"):
            print(
                f"warm-up: compiling the policy (torch.compile, mode {self.cfg['torch_compile_mode']}); the first "
                "iterations take longer and are left out of the ETA",
                flush=True,
            )
        self._stop_requested = self._stopping = self.interrupted = False
        restarted = self._restored and not self.env_restored
        self._held_left = self.held_iterations if restarted else 0
        self.episode_windows.held, self._restored = self._held_left > 0, False
        if self.env_restored:  # the episodes go on where they were: no new staggered starts
            init_at_random_ep_len, self.env_restored = False, False
        self._save_interval = int(self.cfg["save_interval"])
        self._last_save_time = time.monotonic()
        self.alg.set_iteration(start_it)  # the linear schedule's rate for the first update (a resume's too)
        self._last_iteration, self._rank_states = start_it + num_learning_iterations - 1, None
        previous = signal.signal(signal.SIGINT, self._on_sigint)
        try:
            with _without_sync_notice():
                super().learn(num_learning_iterations, init_at_random_ep_len=init_at_random_ep_len)
        except _StopRequested:  # rsl-rl has closed the writer (its abort path)
            self.interrupted = True
            if self.logger.writer is not None:
                print(f"Interrupted: saved {self.checkpoint_path(self.next_iteration - 1)}; resume with --resume")
        finally:
            signal.signal(signal.SIGINT, previous)
            self.episode_windows.held = False
            self.cfg["save_interval"] = self._save_interval
            self._stopping = self._stop_requested = False

    def _log_episode_windows(self, runner: HumamRunner, it: int, loss_dict: dict, stats_dict: dict) -> None:
        """Iteration callback: the env's episode-window means as they stand at the end of the iteration; after a
        resume, releases the held windows once ``held_iterations`` have passed."""
        if self._held_left > 0:
            self._held_left -= 1
            self.episode_windows.held = self._held_left > 0
        if self.logger.writer is not None:
            for key, value in self.episode_windows.means().items():
                self.logger.writer.add_scalar(key, value, it)

    def _save_on_time(self, runner: HumamRunner, it: int, loss_dict: dict, stats_dict: dict) -> None:
        """Iteration callback (before rsl-rl saves): with ``save_every_minutes`` set, make rsl-rl save this
        iteration's checkpoint once that much wall-clock time has passed since the last one."""
        minutes = float(self.cfg.get("save_every_minutes") or 0.0)
        due = minutes > 0 and time.monotonic() - self._last_save_time >= 60.0 * minutes
        if minutes > 0 and self.is_distributed:  # rank 0's clock decides, so every rank knows a save is coming
            flag = torch.tensor([float(due and self.gpu_global_rank == 0)], device=self.device)
            torch.distributed.all_reduce(flag, op=torch.distributed.ReduceOp.MAX)
            due = bool(flag.item())
        self.cfg["save_interval"] = 1 if due else self._save_interval

    def _schedule_next_update(self, runner: HumamRunner, it: int, loss_dict: dict, stats_dict: dict) -> None:
        """Iteration callback: the learning rate of the next iteration's update (``HumamPPO.set_iteration``)."""
        self.alg.set_iteration(it + 1)

    def _gather_rank_states(self, runner: HumamRunner, it: int, loss_dict: dict, stats_dict: dict) -> None:
        """Iteration callback (the last, once the save is decided): in a multi-process run, when this iteration's
        checkpoint is written, gather every rank's envs and generators on rank 0, which writes them into it. Nothing
        draws from the generators or steps the envs between here and the save."""
        if self.is_distributed and (it % int(self.cfg["save_interval"]) == 0 or it == self._last_iteration):
            gathered: list[dict] | None = [{}] * self.gpu_world_size if self.gpu_global_rank == 0 else None
            torch.distributed.gather_object(self._rank_state(), gathered, dst=0)
            self._rank_states = (it, gathered) if gathered is not None else None
        elif self.is_distributed:
            self._rank_states = None
        if self._stopping and self.logger.writer is None:  # this rank neither logs nor saves: it leaves now
            raise _StopRequested

    def _stop_on_request(self, runner: HumamRunner, it: int, loss_dict: dict, stats_dict: dict) -> None:
        """Iteration callback (after the update, before rsl-rl logs and saves): once a stop is agreed, make rsl-rl
        save this iteration's checkpoint, whose ``save()`` then ends the loop."""
        if not self._stop_agreed():
            return
        self._stopping = True  # a rank that neither logs nor saves leaves once its state is gathered
        self.cfg["save_interval"] = 1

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
        if self.gpu_global_rank == 0:  # every rank gets the signal; one line says it was seen
            print("\nCtrl-C: finishing this iteration, then saving a checkpoint (Ctrl-C again to abort)", flush=True)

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
