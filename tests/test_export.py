"""The exported policy: ONNX parity with the module and with policy.pt as rlsmc loads it
(onnxruntime, ≤ 1e-5), and the standalone numpy example reproducing the pipeline's own
evaluation with either backend."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import torch

from rlsmc.agent.networks import SMCActor, SMCAffineActor
from rlsmc.evaluation.policy_io import export_onnx, load_policy, save_policy

from .conftest import ROOT

ort = pytest.importorskip("onnxruntime")
FEATURES = ["e", "x", "x_hat", "ref", "t"]


def _observations(count: int, dim: int) -> np.ndarray:
    obs = np.random.default_rng(0).normal(scale=2.0, size=(count, dim)).astype(np.float32)
    obs[:4, :2] = 0.0  # σ = 0 exactly: sign 0
    return obs


def _actor(name: str) -> torch.nn.Module:
    torch.manual_seed(0)
    # obs = (e1, e2, x1, x2, xh1, xh2, y, y', y'', t): e at columns 0, 1; surface [1, 2];
    # the affine head reads t's column as û here (any column will do for the graph)
    if name == "affine":
        return SMCAffineActor(
            10, [0, 1], [9], [0, 1, 2, 3], [1.0, 2.0], [32, 32], 8, "tanh", 3.0, 0.5
        ).eval()
    return SMCActor(10, [0, 1], [1.0, 2.0], [32, 32], 8, "tanh", 3.0).eval()


@pytest.mark.parametrize("name", ["smc", "affine"])
def test_onnx_matches_the_module_on_both_sides_of_the_surface(tmp_path, name):
    actor = _actor(name)
    assert export_onnx(tmp_path, actor, torch.zeros(2, 10))
    session = ort.InferenceSession(str(tmp_path / "policy.onnx"))
    obs = _observations(512, 10)
    sigma = obs[:, 0] + 2.0 * obs[:, 1]
    assert (sigma > 0).sum() > 100 and (sigma < 0).sum() > 100 and (sigma == 0).sum() == 4
    got = session.run(None, {"observation": obs})[0]
    want = actor(torch.from_numpy(obs)).detach().numpy()
    assert got.shape == (512, 1)
    assert np.abs(got - want).max() <= 1e-5
    # the SMC head matters: u1 jumps by 2μ across σ = 0 (−μ sign σ), and ONNX reproduces it
    at = torch.from_numpy(obs[:4])  # σ = 0 exactly (e = 0)
    mu = actor.head.mu(actor.trunk(at.index_select(-1, _trunk_columns(actor)))[:, 1:2])
    eps = np.zeros_like(obs[:4])
    eps[:, 0] = 1e-6
    sides = [session.run(None, {"observation": obs[:4] + s * eps})[0] for s in (1, -1)]
    np.testing.assert_allclose(sides[1] - sides[0], 2 * mu.detach().numpy(), atol=1e-4)
    assert (mu.abs() > 1e-2).all()


def _trunk_columns(actor: torch.nn.Module) -> torch.Tensor:
    return getattr(actor, "trunk_index", torch.arange(actor.spec["obs_dim"]))


def test_an_affine_policy_loads_as_it_was_saved(tmp_path):
    actor = _actor("affine")
    meta = {"obs_dim": 10, "features": FEATURES}
    save_policy(tmp_path, actor, torch.zeros(2, 10), meta)
    loaded, read = load_policy(tmp_path, FEATURES)
    obs = torch.from_numpy(_observations(64, 10))
    assert read["network"]["class"] == "SMCAffineActor"
    torch.testing.assert_close(loaded(obs), actor(obs), rtol=0, atol=0)


def _script(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, *args], cwd=ROOT, capture_output=True, text=True, timeout=300
    )


TRAINED = {  # actor -> its overrides
    "smc_head": ["env.features=[e,x,x_hat,ref,t]"],
    "smc_affine": ["actor=smc_affine", "env.features=[e,x,x_hat,ref,t,u_hat]"],
    "smc_head_inputs": ["env.features=[e,x,x_hat,ref,t]", "actor.inputs=[e,x,x_hat,ref]"],
    "x_hat_next": ["env.features=[e,x,x_hat,ref,t,x_hat_next]"],  # the example's own preview
    "d_hat": ["env.features=[e,x,x_hat,ref,t,d_hat]"],  # the example's own estimate, carried
}


@pytest.fixture(scope="module", params=list(TRAINED))
def run_dir(tmp_path_factory, request) -> Path:
    out = tmp_path_factory.mktemp("export") / "run"
    proc = _script(
        str(ROOT / "scripts" / "train.py"),
        "+exp=smoke",
        *TRAINED[request.param],
        f"hydra.run.dir={out}",
    )
    assert proc.returncode == 0, proc.stderr[-3000:]
    return out


def test_training_writes_onnx_next_to_the_weights(run_dir):
    meta = json.loads((run_dir / "policy.json").read_text())
    assert meta["onnx"] == "policy.onnx" and meta["features"][:5] == FEATURES
    session = ort.InferenceSession(str(run_dir / "policy.onnx"))
    policy, _ = load_policy(run_dir, meta["features"])
    obs = _observations(256, meta["obs_dim"])
    got = session.run(None, {"observation": obs})[0]
    want = policy(torch.from_numpy(obs)).numpy()
    assert np.abs(got - want).max() <= 1e-5


@pytest.mark.parametrize("backend", ["onnx", "torch"])
def test_standalone_example_reproduces_the_pipelines_evaluation(run_dir, backend):
    """The numpy loop (no torchrl, no rlsmc) gives the RMS e the pipeline measured from env.x0."""
    example = ROOT / "examples" / "run_exported_policy.py"
    proc = _script("-I", str(example), str(run_dir), "--backend", backend, "--json")
    assert proc.returncode == 0, proc.stderr[-3000:]
    got = json.loads(proc.stdout)
    want = json.loads((run_dir / "metrics.json").read_text())["final"]["train_start"]
    assert got["horizon"] == want["horizon"]
    np.testing.assert_allclose(got["rms_e"], want["rms_e"], rtol=1e-5, atol=1e-9)
    assert want["rms_e"][0] > 0  # the plant mismatch leaves an error to compare
