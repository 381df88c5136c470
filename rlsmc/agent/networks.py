"""The paper's actor (SMC-structured head, Fig. 1) and two-branch critic (Sec. V).

Each actor keeps the arguments it was built with in `spec` ({"class": ..., **arguments}, plain
JSON): an exported policy is its state dict plus this spec (policy.json "network"), rebuilt by
`actor_from_spec` (docs/policy-format.md)."""

from __future__ import annotations

import itertools
from collections.abc import Sequence

import torch
from torch import Tensor, nn


def mlp(sizes: Sequence[int], last_activation: bool) -> nn.Sequential:
    layers: list[nn.Module] = []
    for i, (a, b) in enumerate(itertools.pairwise(sizes)):
        layers.append(nn.Linear(a, b))
        if i < len(sizes) - 2 or last_activation:
            layers.append(nn.ReLU())
    return nn.Sequential(*layers)


class SMCHead(nn.Module):
    """u1 = −r − μ·sign(σ) (paper eq. 17) from the trunk's two outputs (r, μ_raw).

    r is linear; μ = mu_scale·tanh(μ_raw) (sign of g + Δg unknown) or mu_scale·sigmoid(μ_raw).
    """

    def __init__(self, squash: str, mu_scale: float) -> None:
        super().__init__()
        if squash not in ("tanh", "sigmoid"):
            raise ValueError(f"actor.squash={squash!r}: must be 'tanh' or 'sigmoid'")
        self.squash = squash
        self.mu_scale = float(mu_scale)

    def mu(self, mu_raw: Tensor) -> Tensor:
        squashed = torch.tanh(mu_raw) if self.squash == "tanh" else torch.sigmoid(mu_raw)
        return self.mu_scale * squashed

    def forward(self, raw: Tensor, sigma: Tensor) -> Tensor:
        r, mu_raw = raw[..., 0:1], raw[..., 1:2]
        return -r - self.mu(mu_raw) * torch.sign(sigma)


class SMCActor(nn.Module):
    """obs → 3×512 ReLU → 64 linear → 2 → SMC head; σ = Σ a_i e_i from the observed error.

    `trunk_index` (actor.inputs): the observation columns the trunk reads (None: all), e.g. to
    keep t, which only the critic's finite-horizon value needs, out of the policy."""

    outputs = 2  # the trunk's: r, μ_raw

    def __init__(
        self,
        obs_dim: int,
        e_index: Sequence[int],
        surface: Sequence[float],
        hidden: Sequence[int],
        linear: int,
        squash: str,
        mu_scale: float,
        trunk_index: Sequence[int] | None = None,
    ) -> None:
        super().__init__()
        width = obs_dim if trunk_index is None else len(trunk_index)  # what the trunk reads
        self.trunk = nn.Sequential(
            mlp([width, *hidden], last_activation=True),
            nn.Linear(hidden[-1] if hidden else width, linear),  # the 64-unit linear layer
            nn.Linear(linear, self.outputs),
        )
        self.head = SMCHead(squash, mu_scale)
        self.register_buffer("e_index", torch.tensor(list(e_index), dtype=torch.long))
        self.register_buffer("surface", torch.tensor(list(surface), dtype=torch.float32))
        self.spec = {
            "class": "SMCActor",
            "obs_dim": int(obs_dim),
            "e_index": [int(i) for i in e_index],
            "surface": [float(a) for a in surface],
            "hidden": [int(h) for h in hidden],
            "linear": int(linear),
            "squash": str(squash),
            "mu_scale": float(mu_scale),
        }
        self.selects = trunk_index is not None
        if self.selects:
            self.register_buffer("trunk_index", torch.tensor(list(trunk_index), dtype=torch.long))
            self.spec["trunk_index"] = [int(i) for i in trunk_index]

    def sigma(self, obs: Tensor) -> Tensor:
        return (obs.index_select(-1, self.e_index) * self.surface).sum(-1, keepdim=True)

    def trunk_input(self, obs: Tensor) -> Tensor:
        return obs.index_select(-1, self.trunk_index) if self.selects else obs

    def forward(self, obs: Tensor) -> Tensor:
        return self.head(self.trunk(self.trunk_input(obs)), self.sigma(obs))


class SMCAffineActor(SMCActor):
    """The SMC head (eq. 17) with r affine in the nominal law: u1 = −r0 − ρ·û − μ·sign(σ).

    The correction the plant needs is u1* = (ĝ/g − 1)·û + (f̂ − f)/g (docs/training.md): a gain
    on û plus a function of x. The trunk reads only the observation columns `trunk_index` (by
    default e and x, not the reference) and outputs (r0, μ_raw, ρ_raw); ρ = gain_scale·tanh(ρ_raw)
    multiplies û, read from the observation's u_hat column. The reference then enters u1 only
    through û, exactly as it enters u1*: what is learned on one reference holds for others."""

    outputs = 3  # r0, μ_raw, ρ_raw

    def __init__(
        self,
        obs_dim: int,
        e_index: Sequence[int],
        u_hat_index: Sequence[int],
        trunk_index: Sequence[int],
        surface: Sequence[float],
        hidden: Sequence[int],
        linear: int,
        squash: str,
        mu_scale: float,
        gain_scale: float,
    ) -> None:
        super().__init__(
            obs_dim, e_index, surface, hidden, linear, squash, mu_scale, trunk_index=trunk_index
        )
        self.gain_scale = float(gain_scale)
        self.register_buffer("u_hat_index", torch.tensor(list(u_hat_index), dtype=torch.long))
        self.spec |= {
            "class": "SMCAffineActor",
            "u_hat_index": [int(i) for i in u_hat_index],
            "gain_scale": float(gain_scale),
        }

    def gain(self, raw: Tensor) -> Tensor:
        return self.gain_scale * torch.tanh(raw[..., 2:3])

    def forward(self, obs: Tensor) -> Tensor:
        raw = self.trunk(self.trunk_input(obs))
        u_hat = obs.index_select(-1, self.u_hat_index)
        return self.head(raw[..., 0:2], self.sigma(obs)) - self.gain(raw) * u_hat


class MLPActor(nn.Module):
    """Unstructured baseline: the same trunk, its output is u1 directly."""

    def __init__(self, obs_dim: int, hidden: Sequence[int], linear: int) -> None:
        super().__init__()
        self.trunk = nn.Sequential(
            mlp([obs_dim, *hidden], last_activation=True),
            nn.Linear(hidden[-1] if hidden else obs_dim, linear),
            nn.Linear(linear, 1),
        )
        self.spec = {
            "class": "MLPActor",
            "obs_dim": int(obs_dim),
            "hidden": [int(h) for h in hidden],
            "linear": int(linear),
        }

    def forward(self, obs: Tensor) -> Tensor:
        return self.trunk(obs)


def layer_spec(net: nn.Sequential) -> list[dict]:
    """The layers of a Sequential of Linear / ReLU / Tanh in order ({"linear": [in, out]} or
    {"activation": "relu" | "tanh"}): what rebuilds it from a weights-only state dict."""
    spec = []
    for layer in net:
        if isinstance(layer, nn.Linear):
            spec.append({"linear": [layer.in_features, layer.out_features]})
        elif isinstance(layer, nn.ReLU | nn.Tanh):
            spec.append({"activation": type(layer).__name__.lower()})
        else:
            raise TypeError(f"layer_spec: unexpected layer {layer!r}")
    return spec


class SequentialActor(nn.Module):
    """u1 = clamp(low + (a + 1)(high − low)/2, low, high), a = net(obs) ∈ [−1, 1]: an actor of
    another library acting in [−1, 1] (Stable-Baselines3's TD3/SAC, rlsmc/training/peers.py);
    `net` is a Sequential of Linear / ReLU / Tanh layers, given or built from `layers`."""

    def __init__(
        self,
        obs_dim: int,
        layers: Sequence[dict],
        low: float,
        high: float,
        net: nn.Sequential | None = None,
    ) -> None:
        super().__init__()
        if net is None:
            acts = {"relu": nn.ReLU, "tanh": nn.Tanh}
            built = [
                nn.Linear(*layer["linear"]) if "linear" in layer else acts[layer["activation"]]()
                for layer in layers
            ]
            net = nn.Sequential(*built)
        self.net = net
        self.register_buffer("low", torch.tensor([float(low)]))
        self.register_buffer("high", torch.tensor([float(high)]))
        self.spec = {
            "class": "SequentialActor",
            "obs_dim": int(obs_dim),
            "layers": layer_spec(net),
            "low": float(low),
            "high": float(high),
        }

    def forward(self, obs: Tensor) -> Tensor:
        a = self.net(obs)
        u1 = self.low + 0.5 * (a + 1.0) * (self.high - self.low)
        return torch.minimum(torch.maximum(u1, self.low), self.high)


ACTOR_CLASSES: dict[str, type[nn.Module]] = {
    "SMCActor": SMCActor,
    "SMCAffineActor": SMCAffineActor,
    "MLPActor": MLPActor,
    "SequentialActor": SequentialActor,
}


def actor_from_spec(spec: dict) -> nn.Module:
    """The actor an actor's `spec` describes (fresh weights; the caller loads its state dict)."""
    params = {k: v for k, v in spec.items() if k != "class"}
    return ACTOR_CLASSES[spec["class"]](**params)


class TwoBranchCritic(nn.Module):
    """Q(s, a): observation branch and action branch (ReLU), concatenated, joint layers, scalar.
    `obs_index`: the observation columns the critic reads (None: all of them)."""

    def __init__(
        self,
        obs_dim: int,
        action_dim: int,
        obs_hidden: Sequence[int],
        action_hidden: Sequence[int],
        joint_hidden: Sequence[int],
        obs_index: Sequence[int] | None = None,
    ) -> None:
        super().__init__()
        if obs_index is None:
            self.obs_index = None
        else:
            self.register_buffer("obs_index", torch.tensor(list(obs_index), dtype=torch.long))
            obs_dim = len(obs_index)
        self.obs_branch = mlp([obs_dim, *obs_hidden], last_activation=True)
        self.action_branch = mlp([action_dim, *action_hidden], last_activation=True)
        joint_in = (obs_hidden[-1] if obs_hidden else obs_dim) + (
            action_hidden[-1] if action_hidden else action_dim
        )
        self.joint = mlp([joint_in, *joint_hidden, 1], last_activation=False)

    def forward(self, obs: Tensor, action: Tensor) -> Tensor:
        if self.obs_index is not None:
            obs = obs.index_select(-1, self.obs_index)
        return self.joint(torch.cat([self.obs_branch(obs), self.action_branch(action)], dim=-1))
