"""Bad configuration is named at start-up in one line (key, value, rule), before anything is
written: most cases in-process through train()/evaluate(), a few through the real scripts."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest
import torch
from hydra import compose, initialize_config_dir

from rlsmc.agent.networks import SMCActor
from rlsmc.config.schema import TrainConfig, validate_config
from rlsmc.dynamics.plants import PLANTS
from rlsmc.dynamics.reference import REFERENCES
from rlsmc.evaluation.policy_io import save_policy
from rlsmc.evaluation.run import EvaluateConfig, evaluate
from rlsmc.runtime.cli import run
from rlsmc.runtime.errors import ConfigError
from rlsmc.runtime.keys import ge, key, node
from rlsmc.runtime.validate import entries
from rlsmc.training.trainer import train

from .conftest import CONF, ROOT, compose_config

TYPO_EXP = "# @package _global_\ntrainer:\n  episdoes: 5\n"
# A fourth-order chain: positive surface coefficients whose polynomial 10s³ + s² + s + 1 is not
# Hurwitz (a2·a1 = 1 < a3·a0 = 10).
CHAIN4 = [
    "plant=chain3",
    "plant.truth.c=[1,1,1,1]",
    "plant.truth.d=[0,0,0,0]",
    "plant.model.c=[1,1,1,1]",
    "plant.model.d=[0,0,0,0]",
]

# (overrides, the message's start: key=value, a piece of the rule)
BAD_TRAIN = [
    (["+trainer.episdoes=5"], "trainer.episdoes=5", "unknown key in trainer"),
    (["trainer.episodes=5.0"], "trainer.episodes=5.0", "must be an integer"),
    (["env.horizon=0"], "env.horizon=0", "must be an integer >= 1"),
    (["env.horizon=2.5"], "env.horizon=2.5", "must be an integer"),
    (["env.ts=0"], "env.ts=0", "must be > 0"),
    (["env.ts=-0.1"], "env.ts=-0.1", "must be > 0"),
    (["env.substeps=0"], "env.substeps=0", "must be an integer >= 1"),
    (["env.ts=fast"], "env.ts='fast'", "must be a number"),
    (["env.q=[-1,1]"], "env.q=[-1, 1]", "each must be >= 0"),
    (["env.q_u=-0.5"], "env.q_u=-0.5", "must be >= 0"),
    (["env.features=[e,y]"], "env.features=['e', 'y']", "one of e, x, x_hat, x_hat_next, ref, t"),
    (
        ["env.features=[e,d_hat]", "uncertainty=noise"],
        "env.features=['e', 'd_hat']",
        "d_hat needs uncertainty.noise_std=0, not 0.01",
    ),
    (["plant.truth.m=0"], "plant.truth.m=0", "must be > 0"),
    (["plant.model.m=-1"], "plant.model.m=-1", "must be > 0"),
    (["plant.mismatch=50"], "plant.mismatch=50", "plant.truth.m=-9: must be > 0"),
    (["plant.mismatch=-1"], "plant.mismatch=-1", "must be >= 0"),
    (["plant.model.m=1e12"], "plant.model: g(0)=1e-12", "|g| must be > 1e-09"),
    (["+plant.truth.mass=1"], "plant.truth.mass=1", "unknown key in plant.truth"),
    (["plant.name=pendulum"], "plant.name='pendulum'", "one of mass_spring_damper"),
    (["reference.name=square"], "reference.name='square'", "one of sine, sum_of_sines"),
    (["+reference.omgea=2"], "reference.omgea=2", "did you mean 'omega'?"),
    (["smc.surface=[1,0]"], "smc.surface=[1.0, 0.0]", "every a_i must be > 0"),
    (["smc.surface=[1,-2]"], "smc.surface=[1.0, -2.0]", "every a_i must be > 0"),
    (["smc.surface=[1,1,1]"], "smc.surface=[1.0, 1.0, 1.0]", "needs 2 coefficients"),
    ([*CHAIN4, "smc.surface=[1,1,1,10]"], "smc.surface=[1.0, 1.0, 1.0, 10.0]", "not Hurwitz"),
    (["smc.mu=0"], "smc.mu=0", "must be > 0"),
    (["actor.mu_scale=0"], "actor.mu_scale=0", "must be > 0"),
    (["actor.mu_scale=-1"], "actor.mu_scale=-1", "must be > 0"),
    (["actor.name=transformer"], "actor.name='transformer'", "one of smc_head, smc_affine, mlp"),
    (["actor=smc_affine"], "actor.name=smc_affine", "lacks 'u_hat'"),
    (["actor=smc_affine", "env.features=[e,u_hat]"], "actor.inputs=['e', 'x']", "lacks 'x'"),
    (["actor.inputs=[e,t]"], "actor.inputs=['e', 't']", "lacks 't'"),
    (["actor=smc_affine", "actor.gain_scale=0"], "actor.gain_scale=0", "must be > 0"),
    (["critic.inputs=[e,x]"], "critic.inputs=['e', 'x']", "lacks 'x'"),
    (["critic.inputs=[y]"], "critic.inputs=['y']", "one of e, x"),
    (["actor.hidden=[16,0]"], "actor.hidden=[16, 0]", "integer >= 1"),
    (["loss.loss_function=l3"], "loss.loss_function='l3'", "one of l2, l1, smooth_l1"),
    (["loss.gamma=1.5"], "loss.gamma=1.5", "must be in (0, 1]"),
    (["exploration.annealing_steps=0"], "exploration.annealing_steps=0", "integer >= 1"),
    (["optim.weight_decay=-1"], "optim.weight_decay=-1", "must be >= 0"),
    (["buffer.batch_size=64.0"], "buffer.batch_size=64.0", "must be an integer"),
    (["trainer.warmup_steps=2"], "trainer.warmup_steps=2", "must be >= buffer.batch_size"),
    (["logger.enabled=yes"], "logger.enabled='yes'", "must be true or false"),
    (["threads=0"], "threads=0", "must be an integer >= 1"),
    (["device=gpu"], "device='gpu'", "must be cpu, cuda or cuda:<index>"),
    (["eval.x0=${env.x00}"], "eval.x0: cannot be read", "env.x00"),
    (["+trainr.episodes=1"], "trainr={'episodes': 1}", "did you mean 'trainer'?"),
    (["eval.x0=[nan,0]"], "eval.x0=[nan, 0]", "every number must be finite"),
    (["env.ts=inf"], "env.ts=inf", "must be finite"),
    (["plant.truth.m=1e12"], "plant.truth: g(0)=1e-12", "|g| must be > 1e-09"),
    (["buffer.capacity=4"], "buffer.capacity=4", "must be >= buffer.batch_size (8)"),
    (
        ["trainer.selection_key=[p90_rms_e1,mean_rms_e1]"],
        "trainer.selection_key=['p90_rms_e1', 'mean_rms_e1']",
        "one of median_rms_e1, p90_rms_e1, worst_rms_e1",
    ),
    (["trainer.selection_key=[]"], "trainer.selection_key=[]", "a non-empty list"),
]


def _rejects(fn, cfg, start: str, rule: str, out: Path) -> None:
    with pytest.raises(ConfigError) as info:
        fn(cfg)
    message = str(info.value)
    assert message.startswith(start + ":") or message.startswith(start + " "), message
    assert rule in message, message
    assert "\n" not in message
    assert not out.exists()


@pytest.mark.parametrize(("overrides", "start", "rule"), BAD_TRAIN, ids=lambda v: str(v))
def test_train_rejects_bad_config_before_writing(overrides, start, rule, tmp_path):
    out = tmp_path / "run"
    cfg = compose_config("train", ["+exp=smoke", *overrides], out)
    _rejects(train, cfg, start, rule, out)


def test_evaluate_rejects_an_unknown_controller(tmp_path):
    out = tmp_path / "run"
    cfg = compose_config("evaluate", ["controller=lqr"], out)
    _rejects(
        evaluate,
        cfg,
        "controller='lqr'",
        "one of nominal, oracle, boundary_layer, super_twisting, policy",
        out,
    )


def test_cuda_without_cuda_is_a_config_error(tmp_path):
    if torch.cuda.is_available():
        pytest.skip("this machine has CUDA")
    out = tmp_path / "run"
    _rejects(train, compose_config("train", ["device=cuda"], out), "device='cuda'", "CUDA", out)


@pytest.mark.parametrize("content", [b"not a checkpoint", "foreign"])
def test_corrupt_or_foreign_checkpoint(content, tmp_path):
    old = tmp_path / "old"
    old.mkdir()
    if content == "foreign":
        torch.save({"weights": torch.zeros(2)}, old / "checkpoint.pt")
    else:
        (old / "checkpoint.pt").write_bytes(content)
    out = tmp_path / "run"
    cfg = compose_config("train", ["+exp=smoke", f"trainer.resume={old}"], out)
    _rejects(train, cfg, f"trainer.resume={old}", "corrupt checkpoint.pt", out)
    # a dir without a checkpoint, and no dir at all
    (old / "checkpoint.pt").unlink()
    _rejects(train, cfg, f"trainer.resume={old}", "no checkpoint.pt in that run dir", out)
    cfg = compose_config("train", ["+exp=smoke", f"trainer.resume={old / 'gone'}"], out)
    _rejects(train, cfg, f"trainer.resume={old / 'gone'}", "no such run dir", out)


@pytest.mark.parametrize("broken", ["policy.pt", "policy.json", "json_list"])
def test_corrupt_policy_run_dir(broken, tmp_path):
    old = tmp_path / "old"
    old.mkdir()
    actor = SMCActor(2, [0, 1], [1.0, 1.0], [4], 2, "tanh", 1.0)
    save_policy(old, actor, torch.zeros(2, 2), {"features": ["e"], "obs_dim": 2})
    if broken == "json_list":
        (old / "policy.json").write_text("[1, 2]")
    else:
        (old / broken).write_bytes(b"\x00garbage")
    out = tmp_path / "run"
    cfg = compose_config("evaluate", ["controller=policy", f"policy.run_dir={old}"], out)
    _rejects(evaluate, cfg, f"policy.run_dir={old}", "unreadable policy", out)


def test_a_typo_inside_a_yaml_file_is_named(tmp_path):
    (tmp_path / "conf" / "exp").mkdir(parents=True)
    (tmp_path / "conf" / "exp" / "typo.yaml").write_text(TYPO_EXP)
    with initialize_config_dir(config_dir=str(CONF), version_base="1.3"):
        cfg = compose("train", [f"hydra.searchpath=[file://{tmp_path / 'conf'}]", "+exp=typo"])
    cfg.paths.output_dir = str(tmp_path / "run")
    with pytest.raises(ConfigError, match=r"^trainer\.episdoes=5: unknown key in trainer"):
        validate_config(cfg)


@pytest.mark.parametrize("name", ["train", "evaluate"])
@pytest.mark.parametrize(
    "overrides",
    [[], ["plant=chain3"]]
    + [[f"+exp={p.stem}"] for p in sorted((CONF / "exp").glob("*.yaml"))]
    + [[f"reference={p.stem}"] for p in sorted((CONF / "reference").glob("*.yaml"))],
    ids=str,
)
def test_every_shipped_config_validates(name, overrides):
    validate_config(
        compose_config(name, overrides), EvaluateConfig if name == "evaluate" else TrainConfig
    )


def test_a_key_declared_with_a_default_needs_no_yaml():
    """Adding a key is one edit: a field with a default; it reaches the composed config."""

    @node
    class WithJitter(TrainConfig):
        jitter: float = key(ge(0), default=0.25)

    cfg = compose_config("train", ["+exp=smoke"])
    validate_config(cfg, WithJitter)
    assert cfg.jitter == 0.25
    cfg = compose_config("train", ["+exp=smoke", "+jitter=-1"])
    with pytest.raises(ConfigError, match=r"^jitter=-1: must be >= 0$"):
        validate_config(cfg, WithJitter)


def test_every_plant_and_reference_class_has_a_schema():
    for cls in [*PLANTS.values(), *REFERENCES.values()]:
        assert entries(cls)


# -- through the real scripts, in parallel --------------------------------------------------------
SCRIPT_CASES = {
    "yaml_typo": ("train.py", ["+exp=typo"], "trainer.episdoes=5: unknown key"),
    "bad_mass": ("train.py", ["+exp=smoke", "plant.model.m=0"], "plant.model.m=0: must be > 0"),
    "eval_ts": ("evaluate.py", ["env.ts=0"], "env.ts=0: must be > 0"),
}


@pytest.fixture(scope="module")
def script_runs(tmp_path_factory):
    base = tmp_path_factory.mktemp("scripts")
    (base / "conf" / "exp").mkdir(parents=True)
    (base / "conf" / "exp" / "typo.yaml").write_text(TYPO_EXP)
    env = {**os.environ, "OMP_NUM_THREADS": "1", "HYDRA_FULL_ERROR": "0"}
    procs = {}
    for name, (script, overrides, _) in SCRIPT_CASES.items():
        run_dir = base / name / "run"
        cmd = [sys.executable, str(ROOT / "scripts" / script), *overrides]
        cmd += [f"hydra.searchpath=['file://{base / 'conf'}']", f"hydra.run.dir={run_dir}"]
        procs[name] = (
            subprocess.Popen(
                cmd, cwd=ROOT, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True
            ),
            run_dir,
        )
    out = {}
    for name, (proc, run_dir) in procs.items():
        _, stderr = proc.communicate(timeout=180)
        out[name] = (proc.returncode, stderr, run_dir)
    return out


@pytest.mark.parametrize("name", list(SCRIPT_CASES))
def test_script_prints_one_line_exits_2_and_leaves_no_run_dir(script_runs, name):
    code, stderr, run_dir = script_runs[name]
    lines = stderr.strip().splitlines()
    assert code == 2, stderr
    assert len(lines) == 1 and lines[0].startswith("rlsmc: error: "), stderr
    assert SCRIPT_CASES[name][2] in lines[0]
    assert not run_dir.exists()


def test_cli_prints_one_line_and_exits_2_unless_debug(tmp_path, capsys):
    cfg = compose_config("train", ["+exp=smoke", "env.ts=0"], tmp_path / "run")
    with pytest.raises(SystemExit) as info:
        run(train, cfg)
    assert info.value.code == 2
    assert capsys.readouterr().err == "rlsmc: error: env.ts=0: must be > 0\n"
    cfg.debug = True  # the exception itself, for its traceback
    with pytest.raises(ConfigError, match=r"^env\.ts=0: must be > 0$"):
        run(train, cfg)
