"""A population's Ornstein-Uhlenbeck exploration noise, each agent with its own generator,
σ, θ and annealed ε: the math and draw order of torchrl's OrnsteinUhlenbeckProcessModule
(rlsmc.agent.components.make_exploration), whose normal draws come from the global torch
generator; agent k's generator continues from where its single run's global generator would be
when the training loop starts, so it draws the very same numbers.

    n ← n + θ(μ − n)dt + σ√dt·N(0, 1)    (μ = 0, n reset to 0 at an episode start)
    u1 ← u1 + ε·n,    ε ← max(ε_end, ε − (ε_init − ε_end)/annealing_steps) per env step
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import torch
from torch import Tensor


class PopulationOU:
    def __init__(
        self,
        states: Sequence[Tensor],
        sigma: Sequence[float],
        theta: Sequence[float],
        dt: float,
        eps_init: float,
        eps_end: float,
        annealing_steps: int,
        shape: tuple[int, int],
        device,
    ) -> None:
        """`states`: each agent's generator state; shape: (K, B) copies, one action each."""
        self.generators = []
        for state in states:
            g = torch.Generator()
            g.set_state(state)
            self.generators.append(g)
        K, B = shape
        self.sigma = torch.tensor(list(sigma), dtype=torch.float32, device=device).view(K, 1, 1)
        self.theta = torch.tensor(list(theta), dtype=torch.float32, device=device).view(K, 1, 1)
        self.dt, self.sqrt_dt = float(dt), np.sqrt(float(dt))
        self.eps_init = torch.tensor(float(eps_init))
        self.eps_end = torch.tensor(float(eps_end))
        self.annealing_steps = int(annealing_steps)
        self.eps = torch.full((K,), float(eps_init), dtype=torch.float32)
        self.noise = torch.zeros(K, B, 1, device=device)
        self.steps = torch.zeros(K, B, dtype=torch.long, device=device)
        self.device = device

    def __call__(self, action: Tensor, is_init: Tensor) -> Tensor:
        """The exploring action [K, B, 1] from the actor's; is_init [K, B] restarts the noise."""
        noise = self.noise.masked_fill(is_init.unsqueeze(-1), 0)
        steps = self.steps.masked_fill(is_init, 0)
        draws = torch.stack(
            [torch.randn(noise.shape[1:], generator=g) for g in self.generators]
        ).to(self.device)
        sigma = self.sigma + 0.0 * steps.unsqueeze(-1)  # current_sigma: no σ annealing
        noise = noise + self.theta * (0.0 - noise) * self.dt + sigma * self.sqrt_dt * draws
        self.noise, self.steps = noise, steps + 1
        eps = self.eps.to(self.device).view(-1, 1, 1)
        return action + eps * noise

    def anneal(self, frames: int) -> None:
        for _ in range(frames):
            drop = (self.eps_init - self.eps_end) / self.annealing_steps
            self.eps = torch.maximum(self.eps_end, self.eps - drop)

    def state_dict(self) -> dict:
        return {
            "generators": [g.get_state() for g in self.generators],
            "eps": self.eps,
            "noise": self.noise,
            "steps": self.steps,
        }

    def load_state_dict(self, state: dict) -> None:
        for g, s in zip(self.generators, state["generators"], strict=True):
            g.set_state(s)
        self.eps = state["eps"].clone()
        self.noise = state["noise"].to(self.device)
        self.steps = state["steps"].to(self.device)
