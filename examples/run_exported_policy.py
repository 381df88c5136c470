"""Run an exported policy on its plant in a plain numpy loop: no torchrl, no rlsmc.

    python examples/run_exported_policy.py <run dir> [--backend onnx|torch] [--x0 2 -1]

The run dir is a training run's (policy.onnx or policy.pt, policy.json, .hydra/config.yaml).
Backends: onnx (onnxruntime on policy.onnx) or torch (policy.pt's tensors, loaded with
torch.load(weights_only=True), through the forward pass docs/policy-format.md describes,
written out below in plain torch). Every file is read as data: no code comes from the run dir.
The loop follows docs/physics.md: ts = env.ts, env.substeps RK4 steps per sample, the nominal
SMC û recomputed at every substep on both plants, the policy's u1 held over the sample, u =
û(t, x) + u1 on the original plant. Prints RMS e1 (and --json: the metrics as JSON).
Plants: mass_spring_damper, inverted_pendulum, duffing; references: sine, constant.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path

import numpy as np
import yaml


# -- plants: x_n' = f(t, x) + g(t, x)·u, parameters as a dict ---------------------------------
def msd(p, t, x):
    f = -p["c_lin"] * x[1] - p["c_quad"] * x[1] * abs(x[1]) - p["k"] * x[0] - p["b"] * x[0] ** 3
    return f / p["m"], 1.0 / p["m"]


def pendulum(p, t, x):
    ml2 = p["m"] * p["l"] ** 2
    return (p["grav"] / p["l"]) * math.sin(x[0]) - p["b"] / ml2 * x[1], 1.0 / ml2


def duffing(p, t, x):
    drive = p["forcing"] * math.cos(p["omega"] * t)
    return -p["delta"] * x[1] - p["alpha"] * x[0] - p["beta"] * x[0] ** 3 + drive, p["gain"]


PLANTS = {"mass_spring_damper": msd, "inverted_pendulum": pendulum, "duffing": duffing}


def reference(cfg: dict, t: float, order: int) -> np.ndarray:
    """(y, y', …, y^(order))."""
    if cfg["name"] == "constant":
        return np.array([cfg["value"]] + [0.0] * order)
    if cfg["name"] != "sine":
        raise SystemExit(f"reference.name={cfg['name']}: this example knows sine and constant")
    a, w, ph = cfg["amplitude"], cfg["omega"], cfg["phase"]
    y = [a * w**k * math.sin(w * t + ph + k * math.pi / 2) for k in range(order + 1)]
    y[0] += cfg["offset"]
    return np.array(y)


def load_policy(run: Path, backend: str, meta: dict):
    if backend == "onnx":
        import onnxruntime

        session = onnxruntime.InferenceSession(str(run / "policy.onnx"))
        return lambda obs: float(session.run(None, {"observation": obs[None]})[0][0, 0])
    import torch

    weights = torch.load(run / "policy.pt", map_location="cpu", weights_only=True)
    forward = torch_forward(weights, meta["network"])
    return lambda obs: float(forward(torch.from_numpy(obs[None]))[0, 0])


def torch_forward(weights: dict, net: dict):
    """The actor of policy.json "network": the trunk's Linear layers in order (trunk.0.<i>: the
    hidden layers, each followed by ReLU; trunk.1, trunk.2: linear), then for SMCActor the SMC
    head u1 = −r − μ·sign(σ), μ = mu_scale·squash(μ_raw), σ = Σ surface_i · obs[e_index_i];
    with a "trunk_index" (SMCAffineActor; SMCActor with actor.inputs) the trunk reads
    obs[trunk_index] only. SMCAffineActor: u1 = −r0 − ρ·û − μ·sign(σ) with
    ρ = gain_scale·tanh(ρ_raw), û = obs[u_hat_index]."""
    import torch
    import torch.nn.functional as F

    layers = sorted(
        (k.removesuffix(".weight") for k in weights if k.endswith(".weight")),
        key=lambda name: [int(i) for i in name.split(".")[1:]],  # trunk.0.0 < trunk.0.2 < trunk.1
    )

    affine = net["class"] == "SMCAffineActor"

    def forward(obs):
        h = obs.index_select(-1, weights["trunk_index"]) if "trunk_index" in net else obs
        for name in layers:
            h = F.linear(h, weights[f"{name}.weight"], weights[f"{name}.bias"])
            if name.startswith("trunk.0."):
                h = torch.relu(h)
        if net["class"] == "MLPActor":
            return h
        r, mu_raw = h[..., 0:1], h[..., 1:2]
        squash = torch.tanh if net["squash"] == "tanh" else torch.sigmoid
        mu = float(net["mu_scale"]) * squash(mu_raw)
        sigma = (obs.index_select(-1, weights["e_index"]) * weights["surface"]).sum(-1, True)
        u1 = -r - mu * torch.sign(sigma)
        if affine:
            rho = float(net["gain_scale"]) * torch.tanh(h[..., 2:3])
            u1 = u1 - rho * obs.index_select(-1, weights["u_hat_index"])
        return u1

    return forward


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("run_dir", type=Path)
    parser.add_argument("--backend", choices=("onnx", "torch"), default="onnx")
    parser.add_argument("--x0", type=float, nargs="+", default=None, help="default: env.x0")
    parser.add_argument("--horizon", type=int, default=None, help="default: env.horizon")
    parser.add_argument("--json", action="store_true")
    args = parser.parse_args(argv)

    cfg = yaml.safe_load((args.run_dir / ".hydra" / "config.yaml").read_text())
    meta = json.loads((args.run_dir / "policy.json").read_text())
    plant, env, smc = cfg["plant"], cfg["env"], cfg["smc"]
    if plant["name"] not in PLANTS:
        raise SystemExit(f"plant.name={plant['name']}: this example knows {', '.join(PLANTS)}")
    dynamics = PLANTS[plant["name"]]
    s = float(plant["mismatch"])
    model = plant["model"]
    true = {k: model[k] + s * (plant["truth"][k] - model[k]) for k in model}
    a = np.array(meta["surface"], dtype=float)
    n = len(a)
    mu, ts, substeps = float(smc["mu"]), float(env["ts"]), int(env["substeps"])
    h = ts / substeps
    policy = load_policy(args.run_dir, args.backend, meta)

    def u_hat(t, x):  # the nominal SMC on the model (paper eq. 6-7 with Remark 2)
        y = reference(cfg["reference"], t, n)
        e = x - y[:n]
        f, g = dynamics(model, t, x)
        drift = a[:-1] @ e[1:] + a[-1] * (f - y[n])
        return -(drift + mu * np.sign(a @ e)) / (a[-1] * g)

    def rhs(params, t, x, u):
        f, g = dynamics(params, t, x)
        return np.concatenate([x[1:], [f + g * u]])

    def rk4(params, t, x, u):
        k1 = rhs(params, t, x, u)
        k2 = rhs(params, t + h / 2, x + h / 2 * k1, u)
        k3 = rhs(params, t + h / 2, x + h / 2 * k2, u)
        k4 = rhs(params, t + h, x + h * k3, u)
        return x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)

    def predict(t, x, u1=None):  # the model's x one sample ahead under û (+ u1 held)
        for j in range(substeps):
            u = u_hat(t + j * h, x)
            x = rk4(model, t + j * h, x, u if u1 is None else u + u1)
        return x

    def observe(t, x, xh, d_hat):
        parts = {"e": x - xh, "x": x, "x_hat": xh, "ref": reference(cfg["reference"], t, n)}
        if "x_hat_next" in meta["features"]:
            parts["x_hat_next"] = predict(t, xh)  # x̂ one sample ahead: the model's loop alone
        parts["t"], parts["u_hat"] = np.array([t]), np.array([u_hat(t, x)])
        parts["d_hat"] = np.array([d_hat])
        return np.concatenate([parts[f] for f in meta["features"]]).astype(np.float32)

    x = np.array(args.x0 if args.x0 is not None else env["x0"], dtype=float)
    xh = x.copy() if env["xhat0"] is None else np.array(env["xhat0"], dtype=float)
    horizon = args.horizon if args.horizon is not None else int(env["horizon"])
    t, errors, d_hat = 0.0, [], 0.0
    for _ in range(horizon):
        u1 = float(policy(observe(t, x, xh, d_hat)))
        pred = predict(t, x, u1) if "d_hat" in meta["features"] else None
        for j in range(substeps):
            tj = t + j * h
            u, uh = u_hat(tj, x) + u1, u_hat(tj, xh)
            x, xh = rk4(true, tj, x, u), rk4(model, tj, xh, uh)
        if pred is not None:  # the lumped uncertainty over the sample, time-delay estimate
            d_hat = (x[-1] - pred[-1]) / ts
        t += ts
        errors.append(x - xh)
    rms = np.sqrt(np.mean(np.square(errors), axis=0))
    if args.json:
        print(json.dumps({"rms_e": rms.tolist(), "x_final": x.tolist(), "horizon": horizon}))
    else:
        print(f"RMS e1 = {rms[0]:.6g} over {horizon} samples ({args.backend})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
