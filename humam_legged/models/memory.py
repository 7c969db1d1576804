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


class SelectiveScan(torch.autograd.Function):
    """The selective scan over T steps with its gradient written out, one step at a time each way.

    Forward: ``h_t = exp(Δ_t A) h_{t-1} + (Δ_t x_t) B_t`` from ``h_0``, ``y_t = sum_n h_t[..., n] C_t[n]``.
    Inputs ``delta`` (T, B, E), ``dx`` = Δ x (T, B, E), ``a`` (E, N), ``b``, ``c`` (T, B, N), ``h0`` (B, E, N);
    outputs ``y`` (T, B, E) and ``h_T`` (B, E, N).

    Each step's decay and drive are formed inside the step, so nothing of shape (T, B, E, N) is built but the
    states (kept for the backward; not even those when no input needs a gradient). On one core at the ``fast``
    preset's minibatch (24 steps × 22 trajectories) its forward and backward take about half the time of building
    decay and drive over all T first and scanning those (``docs/benchmarks.md``). The backward runs the reverse
    recurrence ``g_t = y'_t C_t + exp(Δ_{t+1} A) g_{t+1}`` and takes each input's
    gradient from ``g_t`` within the same step (``tests/test_memory.py`` checks it against gradcheck and against
    autograd through the plain loop).
    """

    @staticmethod
    def forward(ctx, delta, dx, a, b, c, h0):  # noqa: D102
        if not any(ctx.needs_input_grad):  # no backward to come (e.g. the KL replay): keep only the outputs
            y, h = delta.new_empty(delta.shape), h0
            for t in range(delta.shape[0]):
                h = torch.exp(delta[t].unsqueeze(-1) * a).mul_(h).addcmul_(dx[t].unsqueeze(-1), b[t].unsqueeze(1))
                torch.matmul(h, c[t].unsqueeze(-1), out=y[t].unsqueeze(-1))
            return y, h.clone() if h is h0 else h
        states = h0.new_empty((delta.shape[0], *h0.shape))
        h = h0
        for t in range(delta.shape[0]):
            decay = torch.exp(delta[t].unsqueeze(-1) * a)
            h = torch.addcmul(decay.mul_(h), dx[t].unsqueeze(-1), b[t].unsqueeze(1), out=states[t])
        ctx.save_for_backward(delta, dx, a, b, c, h0, states)
        return torch.matmul(states, c.unsqueeze(-1)).squeeze(-1), states[-1].clone()

    @staticmethod
    def backward(ctx, grad_y, grad_last):  # noqa: D102
        delta, dx, a, b, c, h0, states = ctx.saved_tensors
        g = torch.zeros_like(h0) if grad_last is None else grad_last.clone()  # dL/dh_t, newest first
        grad_c = torch.matmul(grad_y.unsqueeze(-2), states).squeeze(-2)
        grad_delta, grad_dx, grad_b = torch.empty_like(delta), torch.empty_like(dx), torch.empty_like(b)
        grad_a = torch.zeros_like(h0)  # summed over the batch at the end
        log_decay_grad = torch.empty_like(h0)
        decay = None
        for t in range(delta.shape[0] - 1, -1, -1):
            if decay is not None:
                g.mul_(decay)  # through h_{t+1} = exp(Δ_{t+1} A) h_t + ...
            g.addcmul_(grad_y[t].unsqueeze(-1), c[t].unsqueeze(1))
            torch.matmul(g, b[t].unsqueeze(-1), out=grad_dx[t].unsqueeze(-1))
            torch.matmul(dx[t].unsqueeze(1), g, out=grad_b[t].unsqueeze(1))
            decay = torch.exp(delta[t].unsqueeze(-1) * a)
            torch.mul(g, states[t - 1] if t > 0 else h0, out=log_decay_grad).mul_(decay)  # dL/d(Δ_t A)
            grad_a.addcmul_(log_decay_grad, delta[t].unsqueeze(-1))
            torch.sum(log_decay_grad.mul_(a), -1, out=grad_delta[t])
        return grad_delta, grad_dx, grad_a.sum(0), grad_b, grad_c, g * decay


def mixer_sequence(
    mixer: MambaMixer, u: torch.Tensor, conv: torch.Tensor, ssm: torch.Tensor
) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
    """``mixer`` over T steps from a start state: ``u`` (T, B, D), ``conv`` (B, E, K - 1), ``ssm`` (B, E, N) ->
    (outputs (T, B, D), conv, ssm after the last step).

    Everything but the recurrence runs over all steps at once: the projections, the causal convolution over the
    start window and the inputs, Δ, B and C. The recurrence is ``SelectiveScan``, a loop over T.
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
    y, ssm = SelectiveScan.apply(delta, delta * xc, a, b.contiguous(), c.contiguous(), ssm)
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
