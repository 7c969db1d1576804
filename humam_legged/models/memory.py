"""Mamba as the policy's memory: the Mamba-1 mixer run along time, one token per control step.

HuMam's encoder scans two tokens of one instant (``encoder.TokenMambaEncoder``). ``MambaMemory`` scans the
episode instead: each control step's observation is one token, and the mixer's state carries from one step to the
next, as an LSTM's does. The state of one env is

* ``conv``: the last ``d_conv - 1`` inputs of the causal depthwise convolution, (d_inner, d_conv - 1);
* ``ssm``: the selective scan's state, (d_inner, d_state).

It plugs into rsl-rl's recurrent path as ``rsl_rl.modules.RNN`` does: the hidden state is a tuple of
[layers = 1, envs, dim] tensors (``conv`` flattened to d_inner (d_conv - 1), ``ssm`` to d_inner d_state), stored by
rsl-rl's ``RolloutStorage`` at every step, zeroed at dones by ``reset(dones)``, and handed back at each trajectory
start of a padded minibatch. Two modes compute the same recurrence:

* step mode (``masks is None``): one step for every env, the state read and written in place (rollouts, deploy);
* sequence mode (``masks`` given): padded trajectories (T, B, d_model) from their stored start states (PPO's
  update); the input projections and the convolution run over all T steps at once and the scan is a loop over T.

The parameters are ``mamba.MambaMixer``'s (names, shapes, init); ``mamba_reference_forward`` over a zero start is
the oracle the tests compare both modes with.

Shapes: ``T`` steps, ``B`` envs (or trajectories), ``D`` d_model, ``E`` d_inner, ``N`` d_state, ``K`` d_conv.
"""

from __future__ import annotations

import torch
import torch.nn as nn
import torch.nn.functional as F
from rsl_rl.utils import unpad_trajectories

from .encoder import RMSNorm
from .mamba import MambaMixer

MemoryState = tuple[torch.Tensor, torch.Tensor]
"""(conv, ssm): (1, B, E (K - 1)) and (1, B, E N), the layout rsl-rl's storage keeps per step."""


def zero_state(mixer: MambaMixer, batch: int, like: torch.Tensor) -> MemoryState:
    """The state of ``batch`` envs at an episode start: all zeros, in ``like``'s dtype and device."""
    conv = like.new_zeros(1, batch, mixer.d_inner * (mixer.d_conv - 1))
    ssm = like.new_zeros(1, batch, mixer.d_inner * mixer.d_state)
    return conv, ssm


def mixer_step(mixer: MambaMixer, u: torch.Tensor, conv: torch.Tensor, ssm: torch.Tensor) -> tuple[torch.Tensor, ...]:
    """One time step of ``mixer``: ``u`` (B, D), ``conv`` (B, E, K - 1), ``ssm`` (B, E, N) ->
    (output (B, D), conv (B, E, K - 1), ssm (B, E, N))."""
    x, z = mixer.in_proj(u).chunk(2, dim=-1)  # (B, E) each
    window = torch.cat([conv, x.unsqueeze(-1)], dim=-1)  # (B, E, K): oldest first, as conv1d's taps
    xc = (window * mixer.conv1d.weight[:, 0, :]).sum(-1)
    if mixer.conv1d.bias is not None:
        xc = xc + mixer.conv1d.bias
    xc = F.silu(xc)
    dt, b, c = torch.split(mixer.x_proj(xc), [mixer.dt_rank, mixer.d_state, mixer.d_state], dim=-1)
    delta = F.softplus(mixer.dt_proj(dt))  # (B, E)
    a = -torch.exp(mixer.A_log.float())  # (E, N)
    ssm = torch.exp(delta.unsqueeze(-1) * a) * ssm + (delta * xc).unsqueeze(-1) * b.unsqueeze(1)
    y = (ssm * c.unsqueeze(1)).sum(-1) + mixer.D * xc
    return mixer.out_proj(y * F.silu(z)), window[..., 1:], ssm


class LinearScan(torch.autograd.Function):
    """The selective scan's recurrence over T steps with its gradient written out (one tensor op per step each way).

    Forward: ``h_t = decay_t * h_{t-1} + drive_t`` from ``h_0``, ``y_t = sum_n h_t[..., n] c_t[n]``.
    Inputs ``decay``, ``drive`` (T, B, E, N), ``c`` (T, B, N), ``h0`` (B, E, N); outputs ``y`` (T, B, E) and
    ``h_T`` (B, E, N). Autograd through a Python loop of the same ops builds about ten graph nodes per step and,
    indexed per step, fills a zero tensor of all T steps in each step's backward; this keeps the T states in one
    buffer and runs the reverse recurrence ``g_t = gy_t c_t + decay_{t+1} g_{t+1}`` itself (``tests/test_memory.py``
    checks it against autograd through the loop).
    """

    @staticmethod
    def forward(ctx, decay, drive, c, h0):  # noqa: D102
        states = torch.empty_like(drive)
        previous = h0
        for t in range(decay.shape[0]):
            torch.addcmul(drive[t], decay[t], previous, out=states[t])
            previous = states[t]
        ctx.save_for_backward(decay, c, h0, states)
        return torch.einsum("tben,tbn->tbe", states, c), states[-1].clone()

    @staticmethod
    def backward(ctx, grad_y, grad_last):  # noqa: D102
        decay, c, h0, states = ctx.saved_tensors
        grad_states = torch.einsum("tbe,tbn->tben", grad_y, c)  # what each y_t asks of h_t directly
        if grad_last is not None:
            grad_states[-1] += grad_last
        for t in range(decay.shape[0] - 2, -1, -1):  # through the recurrence, newest first
            grad_states[t].addcmul_(decay[t + 1], grad_states[t + 1])
        previous = torch.cat([h0.unsqueeze(0), states[:-1]])
        grad_c = torch.einsum("tbe,tben->tbn", grad_y, states)
        return grad_states * previous, grad_states, grad_c, decay[0] * grad_states[0]


def mixer_sequence(
    mixer: MambaMixer, u: torch.Tensor, conv: torch.Tensor, ssm: torch.Tensor
) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
    """``mixer`` over T steps from a start state: ``u`` (T, B, D), ``conv`` (B, E, K - 1), ``ssm`` (B, E, N) ->
    (outputs (T, B, D), conv, ssm after the last step).

    Everything but the recurrence runs over all steps at once: the projections, the causal convolution over the
    start window and the inputs, Δ, B and C. The recurrence is ``LinearScan``: a loop over T of one fused update.
    """
    steps, k = u.shape[0], mixer.d_conv
    x, z = mixer.in_proj(u).chunk(2, dim=-1)  # (T, B, E)
    padded = torch.cat([conv.permute(2, 0, 1), x], dim=0)  # (K - 1 + T, B, E)
    w = mixer.conv1d.weight[:, 0, :]  # (E, K)
    xc = sum(padded[j : j + steps] * w[:, j] for j in range(k))
    if mixer.conv1d.bias is not None:
        xc = xc + mixer.conv1d.bias
    xc = F.silu(xc)  # (T, B, E)
    dt, b, c = torch.split(mixer.x_proj(xc), [mixer.dt_rank, mixer.d_state, mixer.d_state], dim=-1)
    delta = F.softplus(mixer.dt_proj(dt))  # (T, B, E)
    a = -torch.exp(mixer.A_log.float())
    decay = torch.exp(delta.unsqueeze(-1) * a)  # (T, B, E, N)
    drive = (delta * xc).unsqueeze(-1) * b.unsqueeze(2)  # (T, B, E, N)
    y, ssm = LinearScan.apply(decay, drive, c, ssm)
    y = y + mixer.D * xc
    return mixer.out_proj(y * F.silu(z)), padded[steps:].permute(1, 2, 0), ssm


class MambaMemory(nn.Module):
    """One Mamba-1 layer scanned along time, with its state kept between calls (``rsl_rl.modules.RNN``'s contract).

    Block: ``h_t = RMSNorm(u_t + mixer(RMSNorm(u_t)))`` with ``u_t = ReLU(W x_t)`` the step's token (HuMam's
    token projection and pre-norm residual, the mixer run over steps instead of two tokens).

    Args:
        input_size: Width of each step's input (the normalized observation).
        d_model, d_state, d_conv, expand: Mamba-1 sizes (128, 16, 4, 2).

    Forward: ``x`` (B, input_size) in step mode -> (B, d_model); (T, B, input_size) padded trajectories with
    ``masks`` (T, B) and their start ``hidden_state`` in sequence mode -> (valid steps, d_model), as rsl-rl's RNN.
    """

    def __init__(self, input_size: int, d_model: int = 128, d_state: int = 16, d_conv: int = 4, expand: int = 2):
        super().__init__()
        if d_conv < 2:
            raise ValueError(f"a memory needs d_conv >= 2 (a conv window to carry), got {d_conv}")
        self.input_size, self.d_model = input_size, d_model
        self.proj = nn.Sequential(nn.Linear(input_size, d_model), nn.ReLU())
        self.pre_norm = RMSNorm(d_model, eps=1e-5)
        self.mixer = MambaMixer(d_model, d_state=d_state, d_conv=d_conv, expand=expand)
        self.out_norm = RMSNorm(d_model, eps=1e-5)
        self.hidden_state: MemoryState | None = None

    # ------------------------------------------------------------------ the computation
    def _split(self, state: MemoryState) -> tuple[torch.Tensor, torch.Tensor]:
        conv, ssm = state
        m = self.mixer
        return conv[0].view(-1, m.d_inner, m.d_conv - 1), ssm[0].view(-1, m.d_inner, m.d_state)

    def step(self, x: torch.Tensor, state: MemoryState | None) -> tuple[torch.Tensor, MemoryState]:
        """One control step: ``x`` (B, input_size) and the state before it -> (latent (B, d_model), state after)."""
        state = zero_state(self.mixer, x.shape[0], x) if state is None else state
        token = self.proj(x)
        conv, ssm = self._split(state)
        mixed, conv, ssm = mixer_step(self.mixer, self.pre_norm(token), conv, ssm)
        batch = x.shape[0]
        return self.out_norm(token + mixed), (conv.reshape(1, batch, -1), ssm.reshape(1, batch, -1))

    def sequence(self, x: torch.Tensor, state: MemoryState) -> tuple[torch.Tensor, MemoryState]:
        """T steps of every trajectory: ``x`` (T, B, input_size) from ``state`` -> (latents (T, B, d_model),
        state after step T)."""
        token = self.proj(x)
        conv, ssm = self._split(state)
        mixed, conv, ssm = mixer_sequence(self.mixer, self.pre_norm(token), conv, ssm)
        batch = x.shape[1]
        return self.out_norm(token + mixed), (conv.reshape(1, batch, -1), ssm.reshape(1, batch, -1))

    # ------------------------------------------------------------------ rsl-rl's RNN contract
    def forward(
        self, x: torch.Tensor, masks: torch.Tensor | None = None, hidden_state: MemoryState | None = None
    ) -> torch.Tensor:
        """Step mode (``masks`` None): advance the kept state. Sequence mode: scan padded trajectories from their
        stored start states and return the valid steps (``rsl_rl.utils.unpad_trajectories``).

        Raises:
            ValueError: Sequence mode without start states.
        """
        if masks is None:
            latent, self.hidden_state = self.step(x, self.hidden_state)
            return latent
        if hidden_state is None:
            raise ValueError("MambaMemory: hidden states not passed during the policy update")
        latent, _ = self.sequence(x, hidden_state)
        return unpad_trajectories(latent, masks)

    def reset(self, dones: torch.Tensor | None = None, hidden_state: MemoryState | None = None) -> None:
        """Zero the state of envs whose episode ended (``dones`` (B,)); with no dones, set it (None: zero on the next
        step)."""
        if dones is None:
            self.hidden_state = hidden_state
        elif self.hidden_state is not None:
            if hidden_state is not None:
                raise NotImplementedError("resetting done envs to a given state is not supported")
            for part in self.hidden_state:
                part[..., dones == 1, :] = 0.0

    def detach_hidden_state(self, dones: torch.Tensor | None = None) -> None:
        """Cut the graph behind the kept state (all envs, or the done ones)."""
        if self.hidden_state is None:
            return
        if dones is None:
            self.hidden_state = tuple(part.detach() for part in self.hidden_state)  # type: ignore[assignment]
        else:
            for part in self.hidden_state:
                part[..., dones == 1, :] = part[..., dones == 1, :].detach()

    def state_shapes(self) -> tuple[tuple[int, int], tuple[int, int]]:
        """(layers, dim) of each state part: ((1, E (K - 1)), (1, E N))."""
        m = self.mixer
        return (1, m.d_inner * (m.d_conv - 1)), (1, m.d_inner * m.d_state)
