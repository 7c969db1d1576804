"""Token mixers for the HuMam encoder: a Mamba-1 mixer and the paper's sigmoid-gate recurrence.

``MambaMixer`` has the parameter names, shapes and initialisation of ``mamba_ssm.modules.mamba_simple.Mamba``
(state-spaces/mamba), so state dicts are interchangeable with that module and with mambapy's ``MambaBlock``.
It is written in pure PyTorch without custom kernels or in-place ops, so it runs on CPU, is bitwise
deterministic and exports to ONNX.

HuMam feeds exactly two tokens (robot state, external state) through the mixer, so the selective scan is
evaluated in closed form for ``L == 2`` (see ``docs/mamba.md`` §1.5 in the shared notes): only one
``(B, d_inner, d_state)`` tensor, ``exp(Δ_1 ⊗ A)``, is materialised. ``mamba_reference_forward`` is the
general-``L`` step-by-step scan, kept as the test oracle and used for any ``L != 2``.

Shapes: ``B`` batch, ``L`` tokens, ``d_model`` token width, ``d_inner = expand * d_model``,
``N = d_state``, ``R = dt_rank``.
"""

from __future__ import annotations

import math

import torch
import torch.nn as nn
import torch.nn.functional as F


class MambaMixer(nn.Module):
    """Mamba-1 selective-SSM mixer (one ``mamba_simple.Mamba`` layer, no norm, no residual).

    Args:
        d_model: Token width (128 in HuMam).
        d_state: SSM state size per channel ``N`` (16).
        d_conv: Causal depthwise conv kernel size (4). With two tokens only the last two taps see data.
        expand: Inner expansion factor (2), ``d_inner = expand * d_model``.
        dt_rank: Rank of the Δ projection; ``None`` means ``ceil(d_model / 16)``.
        dt_min, dt_max: Range of the initial step size Δ = softplus(dt_proj.bias) (log-uniform).
        dt_init_floor: Lower clamp of the initial Δ.
        dt_scale: Scale of the uniform ``dt_proj.weight`` init (``±dt_scale / sqrt(dt_rank)``).
        conv_bias: Bias on the depthwise conv (True in Mamba-1).
        bias: Bias on ``in_proj``/``out_proj`` (False in Mamba-1).

    Forward: ``u`` of shape ``(B, L, d_model)`` -> ``(B, L, d_model)``. Causal: output ``t`` depends on tokens
    ``<= t`` only.
    """

    def __init__(
        self,
        d_model: int,
        d_state: int = 16,
        d_conv: int = 4,
        expand: int = 2,
        dt_rank: int | None = None,
        dt_min: float = 1e-3,
        dt_max: float = 1e-1,
        dt_init_floor: float = 1e-4,
        dt_scale: float = 1.0,
        conv_bias: bool = True,
        bias: bool = False,
    ) -> None:
        super().__init__()
        if d_conv < 1:
            raise ValueError(f"d_conv must be >= 1, got {d_conv}")
        self.d_model = d_model
        self.d_state = d_state
        self.d_conv = d_conv
        self.expand = expand
        self.d_inner = expand * d_model
        self.dt_rank = math.ceil(d_model / 16) if dt_rank is None else dt_rank

        self.in_proj = nn.Linear(d_model, 2 * self.d_inner, bias=bias)
        self.conv1d = nn.Conv1d(
            self.d_inner,
            self.d_inner,
            kernel_size=d_conv,
            groups=self.d_inner,
            padding=d_conv - 1,
            bias=conv_bias,
        )
        self.x_proj = nn.Linear(self.d_inner, self.dt_rank + 2 * d_state, bias=False)
        self.dt_proj = nn.Linear(self.dt_rank, self.d_inner, bias=True)

        # Δ projection init: uniform weight keeps dt_proj(δ) O(1) at init; the bias is the inverse softplus
        # of a log-uniform Δ in [dt_min, dt_max], so each channel starts with its own time scale.
        dt_init_std = self.dt_rank**-0.5 * dt_scale
        nn.init.uniform_(self.dt_proj.weight, -dt_init_std, dt_init_std)
        with torch.no_grad():
            dt = torch.exp(torch.rand(self.d_inner) * (math.log(dt_max) - math.log(dt_min)) + math.log(dt_min))
            dt = dt.clamp(min=dt_init_floor)
            # softplus^{-1}(dt) = dt + log(1 - exp(-dt)), written with expm1 for accuracy at small dt
            self.dt_proj.bias.copy_(dt + torch.log(-torch.expm1(-dt)))
        self.dt_proj.bias._no_reinit = True  # type: ignore[attr-defined]

        # S4D-real init: A = -[1, 2, ..., N] for every channel, stored as log so A stays negative.
        a = torch.arange(1, d_state + 1, dtype=torch.float32).repeat(self.d_inner, 1)
        self.A_log = nn.Parameter(torch.log(a))
        self.A_log._no_weight_decay = True  # type: ignore[attr-defined]
        self.D = nn.Parameter(torch.ones(self.d_inner))
        self.D._no_weight_decay = True  # type: ignore[attr-defined]

        self.out_proj = nn.Linear(self.d_inner, d_model, bias=bias)

    def forward(self, u: torch.Tensor) -> torch.Tensor:
        """Mix tokens ``u`` (B, L, d_model) -> (B, L, d_model); closed form for L == 2, scan otherwise."""
        if u.shape[1] == 2:
            return self._forward_two_tokens(u)
        return self.forward_reference(u)

    def forward_reference(self, u: torch.Tensor) -> torch.Tensor:
        """Reference forward for any ``L``: real ``conv1d`` (cropped to causal) + step-by-step scan.

        Independent of the closed form on purpose (it uses ``F.conv1d`` and the generic recurrence), so tests
        use it as the oracle. ``u``: (B, L, d_model) -> (B, L, d_model).
        """
        length = u.shape[1]
        xz = self.in_proj(u)
        x, z = xz.chunk(2, dim=-1)
        x = self.conv1d(x.transpose(1, 2))[..., :length].transpose(1, 2)  # causal: drop the right overhang
        x = F.silu(x)
        dbc = self.x_proj(x)
        dt, b, c = torch.split(dbc, [self.dt_rank, self.d_state, self.d_state], dim=-1)
        delta = F.softplus(self.dt_proj(dt))
        a = -torch.exp(self.A_log.float())
        y = selective_scan_reference(x, delta, a, b, c, self.D)
        return self.out_proj(y * F.silu(z))

    def _forward_two_tokens(self, u: torch.Tensor) -> torch.Tensor:
        """Closed-form Mamba-1 for two tokens with a zero initial state.

        With ``u_t = Δ_t ⊙ x_t`` and ``h_{-1} = 0``:
            y_0 = u_0 (B_0·C_0) + D ⊙ x_0
            y_1 = u_0 ⊙ Σ_n exp(Δ_1 A)[:, n] B_0[n] C_1[n] + u_1 (B_1·C_1) + D ⊙ x_1
        """
        xz = self.in_proj(u)  # (B, 2, 2*d_inner)
        x, z = xz.chunk(2, dim=-1)  # (B, 2, d_inner) each
        # Causal depthwise conv in closed form: with left padding d_conv-1, output t sees taps w[-1] on x_t
        # and w[-2] on x_{t-1}; earlier taps only ever multiply the zero padding.
        w = self.conv1d.weight[:, 0, :]  # (d_inner, d_conv)
        c0 = w[:, -1] * x[:, 0]
        c1 = w[:, -1] * x[:, 1]
        if self.d_conv >= 2:
            c1 = c1 + w[:, -2] * x[:, 0]
        conv_bias = self.conv1d.bias
        if conv_bias is not None:
            c0 = c0 + conv_bias
            c1 = c1 + conv_bias
        x0 = F.silu(c0)
        x1 = F.silu(c1)

        xs = torch.stack([x0, x1], dim=1)  # (B, 2, d_inner)
        dbc = self.x_proj(xs)
        dt, b, c = torch.split(dbc, [self.dt_rank, self.d_state, self.d_state], dim=-1)
        delta = F.softplus(self.dt_proj(dt))  # (B, 2, d_inner)
        a = -torch.exp(self.A_log.float())  # (d_inner, N)

        b0, b1 = b[:, 0], b[:, 1]  # (B, N)
        c0_, c1_ = c[:, 0], c[:, 1]
        u0 = delta[:, 0] * x0  # (B, d_inner)
        u1 = delta[:, 1] * x1
        decay = torch.exp(delta[:, 1].unsqueeze(-1) * a)  # (B, d_inner, N): the only large tensor
        carry = torch.matmul(decay, (b0 * c1_).unsqueeze(-1)).squeeze(-1)  # (B, d_inner)
        y0 = u0 * (b0 * c0_).sum(-1, keepdim=True) + self.D * x0
        y1 = u0 * carry + u1 * (b1 * c1_).sum(-1, keepdim=True) + self.D * x1
        y = torch.stack([y0, y1], dim=1) * F.silu(z)
        return self.out_proj(y)


def selective_scan_reference(
    x: torch.Tensor,
    delta: torch.Tensor,
    a: torch.Tensor,
    b: torch.Tensor,
    c: torch.Tensor,
    d: torch.Tensor,
) -> torch.Tensor:
    """Step-by-step selective scan (Mamba-1 recurrence), general ``L``, zero initial state.

    ``h_t = exp(Δ_t ⊙ A) ⊙ h_{t-1} + (Δ_t ⊙ x_t) ⊗ B_t``,  ``y_t = h_t · C_t + D ⊙ x_t``.

    Args:
        x: (B, L, d_inner) scan input (after conv + SiLU).
        delta: (B, L, d_inner) positive step sizes.
        a: (d_inner, N) state matrix (negative).
        b: (B, L, N) input vectors, shared across channels.
        c: (B, L, N) readout vectors, shared across channels.
        d: (d_inner,) skip.

    Returns:
        y: (B, L, d_inner).
    """
    batch, length, d_inner = x.shape
    h = x.new_zeros(batch, d_inner, a.shape[-1])
    ys: list[torch.Tensor] = []
    for t in range(length):
        decay = torch.exp(delta[:, t].unsqueeze(-1) * a)  # (B, d_inner, N)
        h = decay * h + (delta[:, t] * x[:, t]).unsqueeze(-1) * b[:, t].unsqueeze(1)
        ys.append((h * c[:, t].unsqueeze(1)).sum(-1) + d * x[:, t])
    return torch.stack(ys, dim=1)


def mamba_reference_forward(mixer: MambaMixer, u: torch.Tensor) -> torch.Tensor:
    """Step-by-step reference output of ``mixer`` for ``u`` (B, L, d_model); see ``forward_reference``."""
    return mixer.forward_reference(u)


class PaperGateMixer(nn.Module):
    """Sigmoid-gated element-wise recurrence of HuMam paper Eq. 15 (ablation; not the Mamba-1 block).

    ``x_{k+1} = σ(W_A u_k) ⊙ x_k + σ(W_B u_k) ⊙ u_k``,  ``y_k = σ(W_C u_k) ⊙ x_k + σ(W_D u_k) ⊙ u_k``,
    with ``x_0 = 0``; the readout uses the pre-update state. The four gates are one fused
    ``Linear(d_model, 4 d_model)`` with bias (66,048 parameters at d_model = 128).

    Note: with two tokens ``y_1`` reads ``x_1``, which does not depend on ``W_A`` (``x_0 = 0``), so the
    forget gate gets zero gradient in HuMam's setting.

    Forward: ``u`` (B, L, d_model) -> (B, L, d_model); causal.
    """

    def __init__(self, d_model: int) -> None:
        super().__init__()
        self.d_model = d_model
        self.gates = nn.Linear(d_model, 4 * d_model)

    def forward(self, u: torch.Tensor) -> torch.Tensor:
        """Run the gated recurrence over the token axis (L is tiny, so a plain loop)."""
        g_a, g_b, g_c, g_d = torch.sigmoid(self.gates(u)).chunk(4, dim=-1)  # (B, L, d_model) each
        state = torch.zeros_like(u[:, 0])
        ys: list[torch.Tensor] = []
        for k in range(u.shape[1]):
            ys.append(g_c[:, k] * state + g_d[:, k] * u[:, k])
            state = g_a[:, k] * state + g_b[:, k] * u[:, k]
        return torch.stack(ys, dim=1)
