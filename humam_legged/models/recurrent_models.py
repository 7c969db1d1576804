"""Actors with memory: the Mamba memory (``memory.MambaMemory``) and rsl-rl's own LSTM and GRU (``RNNModel``).

All three take the HuMam actor's observation normalization, head and init (``heads``), so that only the memory
differs; the critic of the comparison is the feed-forward ``MLPCritic``. rsl-rl's PPO, storage and runner train
them through its recurrent path (``is_recurrent``: hidden states stored per step, padded trajectories with
masks in the update, a reset at dones).

Export (``as_onnx``): ``RecurrentExport``, a deterministic step with the state as explicit inputs and outputs:
``(obs (B, obs_dim), *state_in (layers, B, dim)) -> (actions (B, A), *state_out)``; ``state_spec`` names them.
"""

from __future__ import annotations

import copy

import torch
import torch.nn as nn
from rsl_rl.models import RNNModel
from rsl_rl.modules import HiddenState
from tensordict import TensorDict

from .heads import HeadModel, Role
from .memory import MambaMemory
from .normalization import resolve_obs_normalization

ACTOR_ROLE = Role(stochastic=True, hidden_dims=(256,), output_init_scale=0.01)
"""The memory actors' head: one 256 ReLU layer over the memory's latent, as HuMam's actor head."""


class StateSpec:
    """A recurrent export's state: names and (layers, dim) per part; the batch is axis 1 of every part.

    ONNX names: ``<name>_in`` inputs and ``<name>_out`` outputs, after ``obs`` and ``actions``.
    """

    def __init__(self, names: tuple[str, ...], shapes: tuple[tuple[int, int], ...]) -> None:
        self.names, self.shapes = tuple(names), tuple(tuple(s) for s in shapes)

    def to_list(self) -> list[dict]:
        """The ``recurrent_state`` ONNX metadata: one entry per part."""
        return [
            {"name": n, "input": f"{n}_in", "output": f"{n}_out", "shape": [s[0], "batch", s[1]]}
            for n, s in zip(self.names, self.shapes, strict=True)
        ]


class MambaMemoryActor(HeadModel):
    """Actor with a Mamba memory: normalized obs (B, obs_dim) -> ``MambaMemory`` (B, d_model) -> 256 ReLU ->
    action means, Gaussian noise.

    Args (cfg keys): ``hidden_dims`` (default (256,)), ``activation`` "relu", ``obs_normalization`` "fixed" |
    "empirical" | "running" | "none", ``distribution_cfg``, ``head_init`` "lhw" | "torch", ``output_init_scale``,
    ``robot``, and the memory's ``d_model``, ``d_state``, ``d_conv``, ``expand`` (128, 16, 4, 2).
    """

    role = ACTOR_ROLE
    is_recurrent = True

    def __init__(
        self,
        obs: TensorDict,
        obs_groups: dict[str, list[str]],
        obs_set: str,
        output_dim: int,
        hidden_dims: tuple[int, ...] | list[int] | None = None,
        activation: str = "relu",
        obs_normalization: str | bool = "fixed",
        distribution_cfg: dict | None = None,
        head_init: str = "lhw",
        output_init_scale: float | None = None,
        robot: str = "",
        d_model: int = 128,
        d_state: int = 16,
        d_conv: int = 4,
        expand: int = 2,
    ) -> None:
        resolve_obs_normalization(obs_normalization)  # a bad mode is refused before anything is built
        self._memory_dim = d_model
        self._build_head(
            obs, obs_groups, obs_set, output_dim, hidden_dims, activation, distribution_cfg, head_init,
            output_init_scale,
        )  # fmt: skip
        self._build_obs_normalizer(obs_normalization, robot)
        self.memory = MambaMemory(self.obs_dim, d_model=d_model, d_state=d_state, d_conv=d_conv, expand=expand)

    def _get_latent_dim(self) -> int:
        return self._memory_dim

    def get_latent(
        self, obs: TensorDict, masks: torch.Tensor | None = None, hidden_state: HiddenState = None
    ) -> torch.Tensor:
        """(B, d_model) in step mode; (valid steps, d_model) of padded trajectories with ``masks``."""
        x = self.obs_normalizer(torch.cat([obs[g] for g in self.obs_groups], dim=-1))
        return self.memory(x, masks, hidden_state)  # type: ignore[arg-type]

    def reset(self, dones: torch.Tensor | None = None, hidden_state: HiddenState = None) -> None:
        self.memory.reset(dones, hidden_state)  # type: ignore[arg-type]

    def get_hidden_state(self) -> HiddenState:
        return self.memory.hidden_state

    def detach_hidden_state(self, dones: torch.Tensor | None = None) -> None:
        self.memory.detach_hidden_state(dones)

    def state_spec(self) -> StateSpec:
        return StateSpec(("conv_state", "ssm_state"), self.memory.state_shapes())

    def as_onnx(self) -> nn.Module:
        return RecurrentExport(self)

    def as_jit(self) -> nn.Module:
        return RecurrentExport(self)


class RNNActor(HeadModel, RNNModel):
    """rsl-rl's ``RNNModel`` (LSTM or GRU) as an actor with the HuMam normalization, head and init: normalized obs
    (B, obs_dim) -> RNN (B, rnn_hidden_dim) -> 256 ReLU -> action means, Gaussian noise.

    Args (cfg keys): as ``MambaMemoryActor``'s common ones, and ``rnn_type`` "lstm" | "gru", ``rnn_hidden_dim``
    (128), ``rnn_num_layers`` (1).
    """

    role = ACTOR_ROLE

    def __init__(
        self,
        obs: TensorDict,
        obs_groups: dict[str, list[str]],
        obs_set: str,
        output_dim: int,
        hidden_dims: tuple[int, ...] | list[int] | None = None,
        activation: str = "relu",
        obs_normalization: str | bool = "fixed",
        distribution_cfg: dict | None = None,
        head_init: str = "lhw",
        output_init_scale: float | None = None,
        robot: str = "",
        rnn_type: str = "lstm",
        rnn_hidden_dim: int = 128,
        rnn_num_layers: int = 1,
    ) -> None:
        if rnn_type not in ("lstm", "gru"):
            raise ValueError(f"rnn_type must be lstm or gru, got {rnn_type!r}")
        resolve_obs_normalization(obs_normalization)
        self._build_head(
            obs, obs_groups, obs_set, output_dim, hidden_dims, activation, distribution_cfg, head_init,
            output_init_scale, base=RNNModel, rnn_type=rnn_type, rnn_hidden_dim=rnn_hidden_dim,
            rnn_num_layers=rnn_num_layers,
        )  # fmt: skip
        self.rnn_type = rnn_type
        self._build_obs_normalizer(obs_normalization, robot)

    def state_spec(self) -> StateSpec:
        rnn = self.rnn.rnn
        names = ("h", "c") if self.rnn_type == "lstm" else ("h",)
        return StateSpec(names, tuple((rnn.num_layers, rnn.hidden_size) for _ in names))

    def as_onnx(self) -> nn.Module:
        return RecurrentExport(self)

    def as_jit(self) -> nn.Module:
        return RecurrentExport(self)


class RecurrentExport(nn.Module):
    """Deterministic step of a memory actor, its state explicit: ``(obs (B, obs_dim), *state_in) -> (actions (B, A),
    *state_out)``, each state part (layers, B, dim); the obs normalization is inside. Zero state: episode start."""

    is_recurrent: bool = True
    __jit_unused_properties__ = ["input_names", "output_names"]

    def __init__(self, model: MambaMemoryActor | RNNActor) -> None:
        super().__init__()
        self.obs_normalizer = copy.deepcopy(model.obs_normalizer)
        self.mlp = copy.deepcopy(model.mlp)
        self.deterministic_output = model.distribution.as_deterministic_output_module()
        self.spec = model.state_spec()
        self.input_size = model.obs_dim
        self.kind = "mamba" if isinstance(model, MambaMemoryActor) else model.rnn_type
        if isinstance(model, MambaMemoryActor):
            self.memory = copy.deepcopy(model.memory)
            self.memory.hidden_state = None
        else:
            self.rnn = copy.deepcopy(model.rnn.rnn)

    def forward(
        self, obs: torch.Tensor, state: torch.Tensor, second_state: torch.Tensor | None = None
    ) -> tuple[torch.Tensor, ...]:
        """One step: ``obs`` and the state's one or two parts (a GRU has one) -> actions and the new parts."""
        x = self.obs_normalizer(obs)
        if self.kind == "mamba":
            latent, new = self.memory.step(x, (state, second_state))
        elif self.kind == "lstm":
            out, (h, c) = self.rnn(x.unsqueeze(0), (state, second_state))
            latent, new = out.squeeze(0), (h, c)
        else:
            out, h = self.rnn(x.unsqueeze(0), state)
            latent, new = out.squeeze(0), (h,)
        return (self.deterministic_output(self.mlp(latent)), *new)

    def zero_state(self, batch: int) -> tuple[torch.Tensor, ...]:
        """The state at an episode start for ``batch`` envs."""
        return tuple(torch.zeros(layers, batch, dim) for layers, dim in self.spec.shapes)

    @torch.jit.unused
    def get_dummy_inputs(self) -> tuple[torch.Tensor, ...]:
        return (torch.zeros(1, self.input_size), *self.zero_state(1))

    @property
    def batch_axes(self) -> tuple[int, ...]:
        """The batch axis of each input (and of each output, in the same order)."""
        return (0, *(1 for _ in self.spec.names))

    @property
    def input_names(self) -> list[str]:
        return ["obs", *(f"{n}_in" for n in self.spec.names)]

    @property
    def output_names(self) -> list[str]:
        return ["actions", *(f"{n}_out" for n in self.spec.names)]
