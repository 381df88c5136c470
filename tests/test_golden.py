"""Behaviour unchanged across refactors: a `+exp=smoke` run (and, slow, a 5-episode `+exp=paper`
run) gives the very returns, losses and weights recorded from the code before the layered
restructure (tests/data/golden_*.json, written by `python tests/test_golden.py <run dir>`).

The numbers are exact only on the CPU model they were recorded on: float kernels round
otherwise on another one (an AMD EPYC's smoke run differs from the Intel Xeon's record by ~1e-6
relative). So each record names its CPU (`cpu`, /proc/cpuinfo's model name) and there is one per
model the project runs on (tests/data/golden_<name>.json: Intel Xeon, the first;
golden_<name>@<slug>.json: the others); a run is compared bit for bit with its own CPU's record,
and on a CPU without one the smoke run with every number within 1e-4 relative of the first record
(no digest), which still fails on any change of behaviour (the paper's run is skipped there: its
bound-terminated episodes amplify the last bits). A deliberate change of behaviour rewrites the
files, in its own commit, on each model it can (`python tests/test_golden.py <run dir> <name>`
writes this CPU's record).
"""

from __future__ import annotations

import hashlib
import json
import re
import subprocess
import sys
from pathlib import Path

import pytest
import torch

ROOT = Path(__file__).resolve().parents[1]
DATA = Path(__file__).resolve().parent / "data"


def cpu_model() -> str:
    """/proc/cpuinfo's model name (the kernels' rounding follows the CPU model)."""
    cpuinfo = Path("/proc/cpuinfo")
    text = cpuinfo.read_text() if cpuinfo.exists() else ""
    names = re.findall(r"^model name\s*:\s*(.+)$", text, flags=re.MULTILINE)
    return names[0].strip() if names else "unknown"


def record_path(name: str, cpu: str) -> Path:
    """Where the CPU model `cpu`'s record of golden_<name> lives: the first record's file when it
    is that CPU's (or there is none yet), else golden_<name>@<slug>.json."""
    first = DATA / f"golden_{name}.json"
    if not first.exists() or json.loads(first.read_text())["cpu"] == cpu:
        return first
    slug = re.sub(r"[^a-z0-9]+", "-", cpu.lower()).strip("-")
    return DATA / f"golden_{name}@{slug}.json"


def capture(run: Path) -> dict:
    """Returns, per-episode losses (TensorBoard) and every weight of the run's loss module."""
    from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

    metrics = json.loads((run / "metrics.json").read_text())
    ckpt = torch.load(run / "checkpoint.pt", map_location="cpu", weights_only=True)
    digest, sums = hashlib.sha256(), {}
    for key, value in sorted(ckpt["loss"].items()):
        if torch.is_tensor(value) and value.is_floating_point():
            digest.update(key.encode())
            digest.update(value.detach().contiguous().numpy().tobytes())
            sums[key] = float(value.double().sum())
    events = EventAccumulator(str(run / "tb"), size_guidance={"scalars": 0})
    events.Reload()
    losses = {
        tag: [e.value for e in events.Scalars(tag)]
        for tag in events.Tags()["scalars"]
        if tag.startswith("train/loss")
    }
    return {
        "cpu": cpu_model(),
        "returns": metrics["episode_returns"],
        "losses": losses,
        "weights_sha256": digest.hexdigest(),
        "weight_sums": sums,
        "final_rms": {name: m["rms_e"] for name, m in metrics["final"].items()},
    }


def _train(tmp_path: Path, *overrides: str) -> Path:
    run = tmp_path / "run"
    cmd = [sys.executable, "scripts/train.py", *overrides, f"hydra.run.dir={run}"]
    subprocess.run(cmd, cwd=ROOT, check=True, capture_output=True)
    return run


def _check(got: dict, name: str, tolerant: bool = True) -> None:
    """Bit for bit against this CPU model's record; without one, within 1e-4 of the first record
    if `tolerant` (a run whose float differences stay small), else skipped."""
    own = record_path(name, got["cpu"])
    if own.exists():  # this CPU model's record: bit for bit
        want = json.loads(own.read_text())
        assert got["returns"] == want["returns"]
        assert got["losses"] == want["losses"]
        # The sums are a readable summary: a double sum's reduction order follows torch's thread
        # split, so they are compared to 1e-12; the digest of the bytes is the bit-for-bit check.
        assert got["weight_sums"] == pytest.approx(want["weight_sums"], rel=1e-12, abs=0)
        assert got["weights_sha256"] == want["weights_sha256"]
        assert got["final_rms"] == want["final_rms"]
        return
    if not tolerant:
        pytest.skip(
            f"no golden_{name} record for CPU {got['cpu']!r}: write one with "
            f"python tests/test_golden.py <run dir> {name}"
        )
    first = json.loads((DATA / f"golden_{name}.json").read_text())
    close = lambda a, b: a == pytest.approx(b, rel=1e-4, abs=1e-9)  # noqa: E731
    assert close(got["returns"], first["returns"])
    assert got["losses"].keys() == first["losses"].keys()
    assert all(close(got["losses"][k], v) for k, v in first["losses"].items())
    assert close(got["weight_sums"], first["weight_sums"])
    assert all(close(got["final_rms"][k], v) for k, v in first["final_rms"].items())


def test_every_record_names_its_cpu_and_sits_where_its_cpu_says():
    for path in sorted(DATA.glob("golden_*.json")):
        record = json.loads(path.read_text())
        name = path.stem.removeprefix("golden_").split("@")[0]
        assert record_path(name, record["cpu"]) == path


def test_smoke_run_is_bit_identical_to_the_recorded_one(tmp_path):
    _check(capture(_train(tmp_path, "+exp=smoke", "trainer.progress=false")), "smoke")


@pytest.mark.slow
def test_paper_5_episodes_is_bit_identical_to_the_recorded_one(tmp_path):
    run = _train(tmp_path, "+exp=paper", "trainer.episodes=5", "trainer.progress=false")
    # Not tolerant: its bound-terminated episodes amplify the last bits (an AMD EPYC's returns
    # are equal to the Intel record's in episode 1, 2e-4 off in episode 2, 33 % by episode 5).
    _check(capture(run), "paper5", tolerant=False)


if __name__ == "__main__":
    # python tests/test_golden.py RUN_DIR [NAME]: print the run's record, or write it as this
    # CPU's record of golden_NAME (the first record when none exists yet).
    record = capture(Path(sys.argv[1]))
    if len(sys.argv) < 3:
        print(json.dumps(record, indent=1))
    else:
        path = record_path(sys.argv[2], record["cpu"])
        path.write_text(json.dumps(record, indent=1) + "\n")
        print(path)
