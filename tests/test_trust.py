"""Untrusted run dirs are data (docs/reliability.md: Trust): every file rlsmc reads from a run
dir (checkpoint.pt, policy.pt, policy.json, .hydra/*.yaml, metrics.json) is loaded as data, and
a crafted or broken one ends the script with one line `rlsmc: error: …`, exit 2, nothing
written and no code of the file run. Each crafted pickle here would create a marker file when
unpickled (checked on its opcodes, without unpickling it); the test asserts that it was not."""

from __future__ import annotations

import contextlib
import io
import json
import os
import pickle
import pickletools
import shutil
import subprocess
import sys
import warnings
import zipfile
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import pytest
import torch
from omegaconf import OmegaConf

from rlsmc.agent.networks import SMCActor
from rlsmc.evaluation.policy_io import is_torchscript, load_policy
from rlsmc.reporting.figures import figures_for_runs
from rlsmc.reporting.report import main as report_main
from rlsmc.runtime.errors import ConfigError
from rlsmc.training.checkpoint import check_resumable, load_checkpoint
from rlsmc.training.trainer import train

from .conftest import ROOT, compose_config

ENV = {**os.environ, "OMP_NUM_THREADS": "1", "HYDRA_FULL_ERROR": "0"}


class Payload:
    """Unpickled, this runs `touch <marker>` (os.system): what a shared checkpoint could do to
    whoever opened it with an unrestricted unpickler."""

    def __init__(self, marker: Path) -> None:
        self.marker = str(marker)

    def __reduce__(self):
        return (os.system, (f"touch '{self.marker}'",))


class TouchingPolicy(torch.nn.Module):
    """A TorchScript policy whose forward creates (and writes) a file: aten::from_file with
    shared=True, no Python needed; what an old-style policy.pt could do when evaluated."""

    def __init__(self, marker: str) -> None:
        super().__init__()
        self.marker = marker

    def forward(self, obs: torch.Tensor) -> torch.Tensor:
        t = torch.from_file(self.marker, shared=True, size=4, dtype=torch.uint8)
        t.fill_(80)
        return obs[:, :1] + t.sum().float() * 0.0


def _pickle_of(path: Path) -> bytes:
    """The pickle inside a torch.save zip, or the whole file for a raw pickle."""
    if zipfile.is_zipfile(path):
        with zipfile.ZipFile(path) as archive:
            name = next(n for n in archive.namelist() if n.endswith("data.pkl"))
            return archive.read(name)
    return path.read_bytes()


def _calls_os_system(data: bytes) -> bool:
    """The pickle names os.system and reduces (calls) it: it is live, not a dud."""
    ops = list(pickletools.genops(data))
    strings = {str(arg) for _, arg, _ in ops if isinstance(arg, str)}
    globals_ = {arg for op, arg, _ in ops if op.name == "GLOBAL"}
    named = f"{os.system.__module__} system" in globals_ or {os.system.__module__, "system"} <= (
        strings
    )
    return named and any(op.name == "REDUCE" for op, _, _ in ops)


def _script(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, *args], cwd=ROOT, env=ENV, capture_output=True, text=True, timeout=300
    )


@pytest.fixture(scope="module")
def trained(tmp_path_factory) -> Path:
    """A smoke training run, in-process, with the .hydra/ files Hydra would have written."""
    run = tmp_path_factory.mktemp("trained") / "run"
    cfg = compose_config("train", ["+exp=smoke"], run)
    train(cfg)
    (run / ".hydra").mkdir()
    OmegaConf.save(cfg, run / ".hydra" / "config.yaml")
    (run / ".hydra" / "overrides.yaml").write_text("- +exp=smoke\n")
    return run


# -- the crafted run dirs ---------------------------------------------------------------------
def _malicious_checkpoint(src: Path, d: Path, marker: Path) -> None:
    torch.save(Payload(marker), d / "checkpoint.pt")


def _raw_pickle_checkpoint(src: Path, d: Path, marker: Path) -> None:
    (d / "checkpoint.pt").write_bytes(pickle.dumps(Payload(marker), protocol=2))


def _payload_inside_a_checkpoint(src: Path, d: Path, marker: Path) -> None:
    state = torch.load(src / "checkpoint.pt", weights_only=True)
    state["counters"]["returns"] = Payload(marker)  # a real checkpoint with one poisoned entry
    torch.save(state, d / "checkpoint.pt")


def _truncated_checkpoint(src: Path, d: Path, marker: Path) -> None:
    data = (src / "checkpoint.pt").read_bytes()
    (d / "checkpoint.pt").write_bytes(data[: len(data) // 2])


def _policy_dir(src: Path, d: Path) -> None:
    for name in ("policy.pt", "policy.json"):
        shutil.copy(src / name, d / name)


def _malicious_policy(src: Path, d: Path, marker: Path) -> None:
    _policy_dir(src, d)
    torch.save(Payload(marker), d / "policy.pt")


def _truncated_policy(src: Path, d: Path, marker: Path) -> None:
    _policy_dir(src, d)
    data = (d / "policy.pt").read_bytes()
    (d / "policy.pt").write_bytes(data[: len(data) // 2])


def _torchscript_policy(src: Path, d: Path, marker: Path) -> None:
    _policy_dir(src, d)
    meta = json.loads((d / "policy.json").read_text())
    for key in ("format", "network"):  # policy.json as rlsmc wrote it beside TorchScript
        meta.pop(key)
    (d / "policy.json").write_text(json.dumps(meta))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        torch.jit.save(torch.jit.script(TouchingPolicy(str(marker))), str(d / "policy.pt"))


def _policy_json_not_an_object(src: Path, d: Path, marker: Path) -> None:
    _policy_dir(src, d)
    (d / "policy.json").write_text("[1, 2]")


def _policy_json_mismatch(src: Path, d: Path, marker: Path) -> None:
    _policy_dir(src, d)
    meta = json.loads((d / "policy.json").read_text())
    meta["network"]["hidden"] = [32, 16]  # the weights are 16-16
    (d / "policy.json").write_text(json.dumps(meta))


def _policy_json_unknown_class(src: Path, d: Path, marker: Path) -> None:
    _policy_dir(src, d)
    meta = json.loads((d / "policy.json").read_text())
    meta["network"]["class"] = "os.system"
    (d / "policy.json").write_text(json.dumps(meta))


PYTHON_TAG = "!!python/object/apply:os.system [\"touch '{marker}'\"]"


def _yaml_config(src: Path, d: Path, marker: Path) -> None:
    (d / ".hydra").mkdir()
    (d / ".hydra" / "config.yaml").write_text(PYTHON_TAG.format(marker=marker) + "\n")


def _yaml_config_value(src: Path, d: Path, marker: Path) -> None:
    shutil.copytree(src / ".hydra", d / ".hydra")
    text = (d / ".hydra" / "config.yaml").read_text()
    tagged = PYTHON_TAG.format(marker=marker)
    (d / ".hydra" / "config.yaml").write_text(text.replace("seed: 0", f"seed: {tagged}", 1))


def _metrics_not_json(src: Path, d: Path, marker: Path) -> None:
    shutil.copytree(src / ".hydra", d / ".hydra")
    _policy_dir(src, d)
    (d / "metrics.json").write_text('{"episode_returns": [1.0, ')


def _report_yaml(src: Path, d: Path, marker: Path) -> None:
    job = d / "0"
    shutil.copytree(src / ".hydra", job / ".hydra")
    shutil.copy(src / "metrics.json", job / "metrics.json")
    (job / ".hydra" / "overrides.yaml").write_text(f"- {PYTHON_TAG.format(marker=marker)}\n")


def _report_json(src: Path, d: Path, marker: Path) -> None:
    job = d / "0"
    shutil.copytree(src / ".hydra", job / ".hydra")
    (job / "metrics.json").write_text("[1, 2]")


TRAIN = ["scripts/train.py", "+exp=smoke", "trainer.resume={dir}"]
EVALUATE = ["scripts/evaluate.py", "+exp=smoke", "controller=policy", "policy.run_dir={dir}"]
FIGURES = ["scripts/figures.py", "{dir}"]
REPORT = ["scripts/report.py", "{dir}"]
# name: (how the run dir is crafted, the command that reads it ({dir}: that dir), a piece of the
# one line). SCRIPTS run as the user would (one process each); the others, which go through the
# same loaders, in-process (LOADERS).
SCRIPTS = {
    "checkpoint_payload": (_malicious_checkpoint, TRAIN, "not plain data: it names posix.system"),
    "checkpoint_truncated": (_truncated_checkpoint, TRAIN, "corrupt checkpoint.pt (truncated"),
    "policy_payload": (_malicious_policy, EVALUATE, "policy.pt: not plain data: it names posix"),
    "policy_torchscript": (_torchscript_policy, EVALUATE, "policy.pt is TorchScript"),
    "policy_json_mismatch": (_policy_json_mismatch, EVALUATE, "does not match policy.pt"),
    "yaml_config": (_yaml_config, FIGURES, "python/object/apply:os.system"),
    "report_yaml": (_report_yaml, REPORT, "python/object/apply:os.system"),
}
OTHERS = {
    "checkpoint_raw_pickle": (_raw_pickle_checkpoint, TRAIN, "not plain data: it names posix"),
    "checkpoint_poisoned_entry": (_payload_inside_a_checkpoint, TRAIN, "names posix.system"),
    "policy_truncated": (_truncated_policy, EVALUATE, "unreadable policy (policy.pt"),
    "policy_json_list": (_policy_json_not_an_object, EVALUATE, "policy.json: no object"),
    "policy_json_class": (_policy_json_unknown_class, EVALUATE, "network.class"),
    "yaml_config_value": (_yaml_config_value, FIGURES, "python/object/apply:os.system"),
    "metrics_json": (_metrics_not_json, FIGURES, "unreadable JSON"),
    "report_json": (_report_json, REPORT, "not a JSON object"),
}
CASES = {**SCRIPTS, **OTHERS}


def _read(command: list[str], d: Path) -> None:
    """What the script of `command` reads from `d`, in-process."""
    if command is TRAIN:
        state = load_checkpoint(d)
        cfg = compose_config("train", ["+exp=smoke", f"trainer.resume={d}"], d)
        check_resumable(state["config"], cfg)
    elif command is EVALUATE:
        load_policy(d, ["e"])
    elif command is FIGURES:
        figures_for_runs([d])
    else:
        assert report_main([str(d)]) == 2  # its one line is printed; raise like the others
        raise ConfigError("printed")


@pytest.fixture(scope="module")
def crafted(trained, tmp_path_factory):
    """Craft every run dir; run each SCRIPTS case's command (three at a time), each OTHERS case
    in-process; per case (returncode, stderr, marker, the crafted dir, its files before, the
    Hydra run dir)."""
    base = tmp_path_factory.mktemp("crafted")
    jobs = {}
    for name, (craft, command, _) in CASES.items():
        d, marker, hydra_dir = base / name, base / f"PWNED_{name}", base / f"{name}_run"
        d.mkdir()
        craft(trained, d, marker)
        files = sorted(p.relative_to(d) for p in d.rglob("*"))
        jobs[name] = (command, marker, d, files, hydra_dir)

    def run(name):
        command, marker, d, files, hydra_dir = jobs[name]
        args = [a.format(dir=d) for a in command]
        if command in (TRAIN, EVALUATE):
            args.append(f"hydra.run.dir={hydra_dir}")
        proc = _script(*args)
        return name, (proc.returncode, proc.stderr, marker, d, files, hydra_dir)

    with ThreadPoolExecutor(3) as pool:
        results = dict(pool.map(run, list(SCRIPTS)))
    for name in OTHERS:
        command, marker, d, files, hydra_dir = jobs[name]
        with pytest.raises(ConfigError) as info, contextlib.redirect_stderr(io.StringIO()) as err:
            _read(command, d)
        line = err.getvalue() if command is REPORT else f"rlsmc: error: {info.value}\n"
        results[name] = (2, line, marker, d, files, hydra_dir)
    return results


@pytest.mark.parametrize("name", list(CASES))
def test_a_crafted_file_is_one_line_and_runs_nothing(crafted, name):
    code, stderr, marker, d, files, hydra_dir = crafted[name]
    lines = stderr.strip().splitlines()
    assert code == 2, stderr[-3000:]
    assert len(lines) == 1 and lines[0].startswith("rlsmc: error: "), stderr[-3000:]
    assert CASES[name][2] in lines[0], lines[0]
    assert not marker.exists()  # the file's code did not run
    assert sorted(p.relative_to(d) for p in d.rglob("*")) == files  # nothing written there
    assert not hydra_dir.exists()  # … nor a run dir of its own


@pytest.mark.parametrize(
    "name", ["checkpoint_payload", "checkpoint_raw_pickle", "policy_payload"], ids=str
)
def test_the_payloads_are_live(crafted, name):
    """Not duds: each pickle names os.system and calls it (read from its opcodes only)."""
    file = "checkpoint.pt" if name.startswith("checkpoint") else "policy.pt"
    assert _calls_os_system(_pickle_of(crafted[name][3] / file))


def test_a_checkpoint_is_plain_data(trained):
    """torch.load(weights_only=True) reads a real checkpoint: no object but tensors, numbers,
    strings and plain containers; the RNG states and the carrier converted to those."""
    state = torch.load(trained / "checkpoint.pt", map_location="cpu", weights_only=True)
    assert isinstance(state["rng"]["numpy"]["key"], torch.Tensor)
    assert isinstance(state["rng"]["python"]["internal"], list)
    assert isinstance(state["carrier"]["tensors"], dict)
    assert state["counters"]["episodes"] == 3

    def plain(obj) -> bool:
        if isinstance(obj, dict):  # OrderedDict too (state dicts)
            return all(isinstance(k, str | int) and plain(v) for k, v in obj.items())
        if isinstance(obj, list | tuple):
            return all(plain(v) for v in obj)
        return obj is None or isinstance(obj, torch.Tensor | str | int | float | bool)

    assert plain(state)


def test_a_policy_is_plain_data(trained):
    weights = torch.load(trained / "policy.pt", map_location="cpu", weights_only=True)
    assert isinstance(weights, dict) and all(isinstance(v, torch.Tensor) for v in weights.values())
    meta = json.loads((trained / "policy.json").read_text())
    assert meta["format"] == "state_dict" and meta["network"]["class"] == "SMCActor"
    assert not is_torchscript(trained / "policy.pt")


def test_loading_a_policy_prints_no_warning(trained):
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # a deprecation warning would raise here
        policy, _ = load_policy(trained, ["e"])
    assert policy(torch.zeros(3, 2)).shape == (3, 1)


def test_migration_rewrites_a_trusted_torchscript_policy(tmp_path):
    """scripts/migrate_policy.py: a TorchScript policy.pt of an older rlsmc becomes a state dict
    that rlsmc loads as data and that computes the same u1, bit for bit."""
    torch.manual_seed(0)
    actor = SMCActor(2, [0, 1], [1.0, 0.5], [16, 16], 8, "sigmoid", 2.0).eval()
    run = tmp_path / "old"
    (run / ".hydra").mkdir(parents=True)
    (run / ".hydra" / "config.yaml").write_text(
        "actor:\n  name: smc_head\n  hidden: [16, 16]\n  linear: 8\n  squash: sigmoid\n"
        "  mu_scale: 2.0\n"
    )
    meta = {"features": ["e"], "observation": ["e1", "e2"], "obs_dim": 2, "actor": "smc_head"}
    (run / "policy.json").write_text(json.dumps(meta))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        traced = torch.jit.trace(actor, torch.zeros(2, 2), check_trace=False)
        torch.jit.save(traced, str(run / "policy.pt"))
    with pytest.raises(ConfigError, match=r"policy\.pt is TorchScript"):
        load_policy(run, ["e"])
    proc = _script(str(ROOT / "scripts" / "migrate_policy.py"), str(run))
    assert proc.returncode == 0, proc.stderr
    assert "rewritten as data" in proc.stdout
    policy, meta = load_policy(run, ["e"])
    assert meta["network"]["squash"] == "sigmoid" and meta["network"]["mu_scale"] == 2.0
    obs = torch.randn(1024, 2) * 3
    with torch.no_grad():
        assert torch.equal(policy(obs), actor(obs))
    again = _script(str(ROOT / "scripts" / "migrate_policy.py"), str(run))
    assert again.returncode == 0 and "left alone" in again.stdout


@pytest.mark.parametrize(
    ("entry", "value", "rule"),
    [
        ("counters.episodes", "many", "counters.episodes: str does not fit int"),
        ("counters.best_validation", [0.1, "x"], "counters.best_validation: list does not fit"),
        ("best.actor", {"trunk.0.0.weight": torch.zeros(3)}, "not the weights of this run"),
        ("rng.numpy", {"bit_generator": "MT19937"}, "KeyError"),
    ],
    ids=["counter", "selection-key", "best", "rng"],
)
def test_plain_data_that_does_not_fit_is_one_line(trained, tmp_path, entry, value, rule):
    """A checkpoint of plain data that is not this run's state: a ConfigError at restore, before
    the run dir is touched."""
    state = torch.load(trained / "checkpoint.pt", weights_only=True)
    part, key = entry.split(".")
    state[part][key] = value
    old = tmp_path / "old"
    old.mkdir()
    torch.save(state, old / "checkpoint.pt")
    cfg = compose_config("train", ["+exp=smoke", f"trainer.resume={old}"], tmp_path / "run")
    with pytest.raises(ConfigError) as info:
        train(cfg)
    message = str(info.value)
    assert message.startswith(f"trainer.resume={old}: corrupt checkpoint.pt (does not fit")
    assert rule in message and "\n" not in message
    assert sorted(p.name for p in old.iterdir()) == ["checkpoint.pt"]
