"""Strict-feedback form -> normal form by the paper's Remark 1 (eq. 4): z1 = ξ1, z_{k+1} = ż_k.

A strict-feedback system

    ξ_i' = f_i(t, ξ_1..ξ_i) + g_i(t, ξ_1..ξ_i)·ξ_{i+1}   (i < n),   ξ_n' = f_n(t, ξ) + g_n(t, ξ)·u

is given as two lists of callables (t, ξ[..., n]) -> [...]. Along its drift
F = (f_1 + g_1 ξ_2, …, f_{n-1} + g_{n-1} ξ_n, f_n), the Lie-derivative chain

    z_1 = ξ_1,   z_{k+1} = ∂z_k/∂t + ∇_ξ z_k · F      (k < n)

needs no u (z_k depends on ξ_1..ξ_k only), and z_n' = f(t, z) + g(t, z)·u with
f = ∂z_n/∂t + ∇_ξ z_n · F and g = (∂z_n/∂ξ_n)·g_n. Every derivative is exact (torch.autograd).

The map is triangular and affine in its newest coordinate: z_{k+1} = ψ_k(ξ_1..ξ_k) + γ_k·ξ_{k+1}
with γ_k = ∂z_{k+1}/∂ξ_{k+1} = g_1···g_k, so ξ = T⁻¹(z) is exact forward substitution.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

import torch
from torch import Tensor

Field = Callable[[Tensor, Tensor], Tensor]  # (t, ξ[..., n]) -> [...]


def _grad(z: Tensor, t: Tensor, xi: Tensor) -> tuple[Tensor, Tensor]:
    dt, dxi = torch.autograd.grad(z.sum(), (t, xi), create_graph=True, allow_unused=True)
    return (torch.zeros_like(t) if dt is None else dt), (
        torch.zeros_like(xi) if dxi is None else dxi
    )


def _drift(t: Tensor, xi: Tensor, fs: Sequence[Field], gs: Sequence[Field]) -> Tensor:
    n = xi.shape[-1]
    parts = [fs[i](t, xi) + gs[i](t, xi) * xi[..., i + 1] for i in range(n - 1)]
    parts.append(fs[n - 1](t, xi) * xi.new_ones(()))
    return torch.stack([p.expand(xi.shape[:-1]) for p in parts], dim=-1)


def lie_chain(
    t: Tensor, xi: Tensor, fs: Sequence[Field], gs: Sequence[Field], upto: int | None = None
) -> tuple[list[Tensor], Tensor, Tensor]:
    """(z_1..z_upto, f, g) at (t, ξ), inside a graph (t and ξ must require grad).

    f and g are those of z_n' = f + g·u; they are only meaningful when upto = n (the default).
    """
    n = xi.shape[-1]
    upto = n if upto is None else upto
    F = _drift(t, xi, fs, gs)
    z = [xi[..., 0]]
    for _ in range(upto - 1):
        dt, dxi = _grad(z[-1], t, xi)
        z.append(dt + (dxi * F).sum(-1))
    if upto < n:
        return z, xi.new_zeros(()), xi.new_zeros(())
    dt, dxi = _grad(z[-1], t, xi)
    gain = dxi[..., n - 1] * gs[n - 1](t, xi)
    return z, dt + (dxi * F).sum(-1), gain.expand(xi.shape[:-1])


def _leaves(t, x: Tensor) -> tuple[Tensor, Tensor]:
    tt = torch.as_tensor(t, dtype=x.dtype).expand(x.shape[:-1]).detach().clone()
    return tt.requires_grad_(True), x.detach().clone().requires_grad_(True)


def to_normal(t, xi: Tensor, fs: Sequence[Field], gs: Sequence[Field]) -> Tensor:
    """z = T(t, ξ), shape of ξ."""
    with torch.enable_grad():
        tt, leaf = _leaves(t, xi)
        z, _, _ = lie_chain(tt, leaf, fs, gs)
    return torch.stack(z, dim=-1).detach()


def to_strict(t, z: Tensor, fs: Sequence[Field], gs: Sequence[Field]) -> Tensor:
    """ξ = T⁻¹(t, z) by forward substitution: ξ_{k+1} = (z_{k+1} − ψ_k)/γ_k."""
    n = z.shape[-1]
    xi = torch.zeros_like(z)
    xi[..., 0] = z[..., 0]
    with torch.enable_grad():
        for k in range(1, n):
            tt, leaf = _leaves(t, xi)  # ξ_{k+1..n} = 0 here
            chain, _, _ = lie_chain(tt, leaf, fs, gs, upto=k + 1)
            (gamma,) = torch.autograd.grad(chain[k].sum(), leaf, retain_graph=False)
            xi[..., k] = (z[..., k] - chain[k].detach()) / gamma[..., k]
    return xi


def normal_form(t, z: Tensor, fs: Sequence[Field], gs: Sequence[Field]) -> tuple[Tensor, Tensor]:
    """(f, g) of the normal form z_n' = f(t, z) + g(t, z)·u at normal coordinates z."""
    xi = to_strict(t, z, fs, gs)
    with torch.enable_grad():
        tt, leaf = _leaves(t, xi)
        _, f, g = lie_chain(tt, leaf, fs, gs)
    return f.detach(), g.detach()
