"""Rewrite the policy of run dirs written before rlsmc stored policies as data:
python scripts/migrate_policy.py <run dir> [<run dir> ...]

Only for run dirs you trust: their policy.pt is TorchScript, a program, which this script loads
(torch.jit.load) and runs once to check the rewritten policy computes exactly the same u1. It
takes the weights out of it, rebuilds the actor with rlsmc's classes from the run's
.hydra/config.yaml (actor.*) and policy.json, and writes policy.pt as a state dict and
policy.json with "format" and "network" (docs/policy-format.md). policy.onnx is left as it is.
A run dir already in the data format is left alone.
"""

import sys
import warnings
from pathlib import Path

import torch

from rlsmc.agent.networks import MLPActor, SMCActor
from rlsmc.evaluation.policy_io import FORMAT, is_torchscript, policy_meta, save_weights
from rlsmc.reporting.figures import load_config
from rlsmc.runtime.errors import ConfigError
from rlsmc.runtime.io import read_json, write_json

CHECKED = 4096  # random observations (and σ = 0 exactly) the two policies must agree on


def migrate(run: Path) -> str:
    meta = read_json(run / "policy.json")
    if not isinstance(meta, dict):
        raise ConfigError(f"{run / 'policy.json'}: not a JSON object")
    if not is_torchscript(run / "policy.pt"):
        if meta.get("format") == FORMAT:
            return "already data, left alone"
        raise ConfigError(f"{run}: policy.pt is not TorchScript and policy.json has no format")
    actor = load_config(run / ".hydra" / "config.yaml").actor
    with warnings.catch_warnings():  # torch.jit.load is deprecated: this is its last use
        warnings.simplefilter("ignore", FutureWarning)
        scripted = torch.jit.load(str(run / "policy.pt"), map_location="cpu")
    weights = {k: v.detach().clone() for k, v in scripted.state_dict().items()}
    obs_dim, hidden, linear = int(meta["obs_dim"]), list(actor.hidden), int(actor.linear)
    if actor.name == "mlp":
        module = MLPActor(obs_dim, hidden, linear)
    else:
        e_index, surface = weights["e_index"].tolist(), weights["surface"].tolist()
        squash, mu_scale = str(actor.squash), float(actor.mu_scale)
        module = SMCActor(obs_dim, e_index, surface, hidden, linear, squash, mu_scale)
    module.load_state_dict(weights, strict=True)
    module.eval()
    obs = torch.randn(CHECKED, obs_dim, generator=torch.Generator().manual_seed(0)) * 3
    obs[:8] = 0.0
    with torch.no_grad():
        old, new = scripted(obs), module(obs)
    if not torch.equal(old, new):
        raise ConfigError(
            f"{run}: the rebuilt actor differs from policy.pt by up to"
            f" {(old - new).abs().max().item():.3g}; nothing written"
        )
    save_weights(run, module)
    write_json(run / "policy.json", policy_meta(meta, module))
    return f"rewritten as data ({type(module).__name__}, u1 identical on {CHECKED} observations)"


def main(argv: list[str]) -> int:
    if not argv:
        print(__doc__.strip().splitlines()[1], file=sys.stderr)
        return 2
    for arg in argv:
        run = Path(arg)
        try:
            print(f"{run}: {migrate(run)}")
        except (ConfigError, KeyError, RuntimeError, ValueError) as err:
            print(f"rlsmc: error: {run}: {err}", file=sys.stderr)
            return 2
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
