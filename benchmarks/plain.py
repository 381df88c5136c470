"""The straightforward plain-PyTorch DDPG update with the pipeline's math and networks, and the
update's matrix multiplies alone (the arithmetic floor)."""

from __future__ import annotations

import copy

import torch
from torch.utils._python_dispatch import TorchDispatchMode

from benchmarks.agent import BenchAgent

aten = torch.ops.aten
GEMMS = (aten.mm.default, aten.addmm.default, aten.bmm.default)


class PlainDDPG:
    """One update as a textbook loop would write it, the math of rlsmc's Updater + DDPGLoss:
    y = r + γ(1 − d)·Q'(s', μ'(s')) (TD(0), d = the loss's terminal flag), L_Q = mean (Q(s,a) − y)²,
    L_μ = −mean Q(s, μ(s)) with the critic held fixed (its gradient is L_Q's alone), default
    Adam for both, θ' ← θ' + τ(θ − θ'). Replay: plain tensors indexed by torch.randint."""

    def __init__(self, agent: BenchAgent) -> None:
        cfg = agent.cfg
        self.actor = copy.deepcopy(agent.actor.module)
        self.critic = copy.deepcopy(agent.critic.module)
        self.actor_t = copy.deepcopy(self.actor).requires_grad_(False)
        self.critic_t = copy.deepcopy(self.critic).requires_grad_(False)
        self.opt_a = torch.optim.Adam(self.actor.parameters(), lr=float(cfg.optim.actor_lr))
        self.opt_c = torch.optim.Adam(self.critic.parameters(), lr=float(cfg.optim.critic_lr))
        self.gamma, self.tau = float(cfg.loss.gamma), float(cfg.optim.tau)
        self.batch = int(cfg.buffer.batch_size)
        data = agent.buffer[: len(agent.buffer)]
        self.s, self.a = data["observation"], data["action"]
        self.s2, self.r = data["next", "observation"], data["next", "reward"]
        flag = "done" if not cfg.loss.bootstrap_on_truncation else "terminated"
        self.d = data["next", flag].float()
        self.g = torch.Generator().manual_seed(0)

    def update(self, i: torch.Tensor | None = None) -> tuple[float, float]:
        """One update from the rows `i` of the replay (default: a uniform draw)."""
        if i is None:
            i = torch.randint(0, self.s.shape[0], (self.batch,), generator=self.g)
        s, a, r, s2, d = self.s[i], self.a[i], self.r[i], self.s2[i], self.d[i]
        with torch.no_grad():
            y = r + self.gamma * (1 - d) * self.critic_t(s2, self.actor_t(s2))
        loss_q = ((self.critic(s, a) - y) ** 2).mean()
        loss_mu = -self.critic(s, self.actor(s)).mean()
        self.opt_a.zero_grad()
        self.opt_c.zero_grad()
        loss_q.backward(inputs=list(self.critic.parameters()))
        loss_mu.backward(inputs=list(self.actor.parameters()))
        self.opt_c.step()
        self.opt_a.step()
        with torch.no_grad():
            for net, target in ((self.actor, self.actor_t), (self.critic, self.critic_t)):
                for p, pt in zip(net.parameters(), target.parameters(), strict=True):
                    pt.mul_(1 - self.tau).add_(p, alpha=self.tau)
        return loss_mu.item(), loss_q.item()


class _RecordGemms(TorchDispatchMode):
    def __init__(self) -> None:
        super().__init__()
        self.calls: list[tuple] = []

    def __torch_dispatch__(self, func, types, args=(), kwargs=None):
        kwargs = kwargs or {}
        if func in GEMMS:
            tensors = [
                (a.shape, a.stride(), a.dtype) if isinstance(a, torch.Tensor) else a for a in args
            ]
            self.calls.append((func, tensors, dict(kwargs)))
        return func(*args, **kwargs)


def record_gemms(update) -> list[tuple]:
    """The matrix multiplies (op, argument shapes/strides/dtypes) one call of `update` runs."""
    mode = _RecordGemms()
    with mode:
        update()
    return mode.calls


def gemm_replay(calls: list[tuple]):
    """A function running exactly the recorded GEMMs on preallocated operands; and their FLOPs."""
    prepared, flops = [], 0
    for func, args, kwargs in calls:
        real = []
        for a in args:
            if isinstance(a, tuple):
                shape, stride, dtype = a
                size = 1 + sum((n - 1) * s for n, s in zip(shape, stride, strict=True))
                base = torch.randn(max(size, 1)).to(dtype)
                real.append(base.as_strided(shape, stride))
            else:
                real.append(a)
        mats = [t for t in real if isinstance(t, torch.Tensor)][-2:]
        m, k = mats[0].shape[-2:]
        n = mats[1].shape[-1]
        batch = mats[0].shape[0] if mats[0].dim() == 3 else 1
        flops += 2 * batch * m * k * n
        prepared.append((func, real, kwargs))

    def run() -> None:
        for func, real, kwargs in prepared:
            func(*real, **kwargs)

    return run, flops
