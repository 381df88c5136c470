"""trainer.population: K agents in one process. Agent k matches the single run of its seed to
float tolerance after 50+ updates, a population is deterministic, a SIGKILLed population resumes
exactly, and report.py tabulates a population sweep's agent dirs as single runs. (A population
of one is the single run itself: tests/test_golden.py runs it with trainer.population: 1.)"""

from __future__ import annotations

import json
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
import torch
from omegaconf import OmegaConf

from rlsmc.agent.ensemble import agent_state
from rlsmc.training.population import PopulationTrainer
from rlsmc.training.trainer import Trainer

from .conftest import ROOT, compose_config

SHORT = [
    "+exp=smoke",
    "trainer.episodes=6",  # 60 env steps, warm-up 8: 53 updates
    "trainer.progress=false",
    "logger.enabled=false",
    "trainer.checkpoint_every=0",
]


def _weights_diff(pop: PopulationTrainer, k: int, single: Trainer, critic: bool = True) -> float:
    diff, nets = 0.0, [(pop.actor, single.agent.actor)]
    if critic:
        nets.append((pop.critic, single.agent.critic))
    for stacked, module in nets:
        want, got = module.module.state_dict(), agent_state(stacked, k)
        diff = max(diff, *(float((want[n] - got[n]).abs().max()) for n in want))
    return diff


def test_agent_k_matches_its_single_run(tmp_path):
    cfg = compose_config("train", [*SHORT, "trainer.population=2", "seed=4"], tmp_path / "pop")
    pop = PopulationTrainer(cfg)
    metrics = pop.run()["agents"]
    for k, seed in enumerate((4, 5)):
        single = Trainer(compose_config("train", [*SHORT, f"seed={seed}"], tmp_path / f"s{k}"))
        want = single.run()
        assert metrics[k]["seed"] == seed
        assert metrics[k]["updates"] == want["updates"] >= 50
        assert _weights_diff(pop, k, single) <= 1e-5
        assert metrics[k]["episode_returns"] == pytest.approx(want["episode_returns"], rel=1e-4)


def _td3_critics_diff(pop: PopulationTrainer, k: int, single: Trainer) -> float:
    """Agent k's twin critics and their targets against the single run's TD3Loss's."""
    loss, copies, diff = single.agent.loss, pop.critic.copies, 0.0
    pairs = ((loss.qvalue_network_params, pop.critic), (loss.target_qvalue_network_params, None))
    for params, net in pairs:
        stacked = (net or pop.updater.target_critic).stacked
        for i in range(copies):
            got = agent_state(stacked, k * copies + i)
            for key in params.keys(True, True):
                want = params[key][i].detach()
                diff = max(diff, float((want - got[".".join(key[1:])]).abs().max()))
    return diff


def test_agent_k_matches_its_td3_single_run(tmp_path):
    over = [*SHORT, "loss=td3", "trainer.episodes=8"]  # 73 critic updates, 37 actor updates
    pop = PopulationTrainer(
        compose_config("train", [*over, "trainer.population=2"], tmp_path / "p")
    )
    metrics = pop.run()["agents"]
    for k in range(2):
        single = Trainer(compose_config("train", [*over, f"seed={k}"], tmp_path / f"s{k}"))
        want = single.run()
        assert metrics[k]["updates"] == want["updates"] >= 50
        diff = max(_td3_critics_diff(pop, k, single), _weights_diff(pop, k, single, critic=False))
        assert diff <= 1e-5
        assert metrics[k]["episode_returns"] == pytest.approx(want["episode_returns"], rel=1e-4)
    # the smoothing noise is each agent's own: agents with one seed draw the same noise
    twins = compose_config(
        "train", [*over, "trainer.population=2", "trainer.population_seeds=[0,0]"]
    )
    twins.paths.output_dir = str(tmp_path / "twins")
    same = PopulationTrainer(twins).run()["agents"]
    assert same[0]["episode_returns"] == same[1]["episode_returns"]


DRAWS = [  # draws inside the env: each agent's come from its own generator
    "env.batch_size=2",
    "env.x0_low=[-2,-2]",
    "env.x0_high=[2,2]",
    "env.bound=-2",  # episodes end at different samples: the agents' resets fall apart
    "uncertainty=randomise",
    "uncertainty.randomise.m=[0.7,0.9]",
    "uncertainty.noise_std=0.01",  # measurement noise at every observation
    "+env.reference_draws={sine: {amplitude: [0.5, 1.5]}, smooth_step: {weight: 0.5}}",
]


def test_agent_k_matches_its_single_run_with_draws_in_the_env(tmp_path):
    over = [*SHORT, *DRAWS, "trainer.episodes=24"]
    cfg = compose_config("train", [*over, "trainer.population=2"], tmp_path / "p")
    pop = PopulationTrainer(cfg)
    metrics = pop.run()["agents"]
    for k in range(2):
        single = Trainer(compose_config("train", [*over, f"seed={k}"], tmp_path / f"s{k}"))
        want = single.run()
        assert metrics[k]["updates"] == want["updates"] >= 50
        assert _weights_diff(pop, k, single) <= 1e-5
        assert metrics[k]["episode_returns"] == pytest.approx(want["episode_returns"], rel=1e-4)
    returns = [m["episode_returns"] for m in metrics]
    assert returns[0] != returns[1]  # the agents drew different episodes


def test_per_agent_values_and_explicit_seeds(tmp_path):
    over = [
        *SHORT,
        "trainer.episodes=2",
        "trainer.population=2",
        "trainer.population_seeds=[3,3]",
        "+trainer.population_values.env.q_u=[0,0.5]",
        "+trainer.population_values.optim.tau=[0.005,0.01]",
    ]
    pop = PopulationTrainer(compose_config("train", over, tmp_path / "pop"))
    metrics = pop.run()["agents"]
    assert [m["seed"] for m in metrics] == [3, 3]
    assert [a.cfg.env.q_u for a in pop.agents] == [0.0, 0.5]
    single_over = [*SHORT, "trainer.episodes=2", "seed=3", "env.q_u=0.5", "optim.tau=0.01"]
    single = Trainer(compose_config("train", single_over, tmp_path / "s"))
    single.run()
    assert _weights_diff(pop, 1, single) <= 1e-5
    overrides = (tmp_path / "pop" / "agent_1" / ".hydra" / "overrides.yaml").read_text()
    assert "env.q_u=0.5" in overrides and "seed=3" in overrides


def test_same_seed_twice_is_identical(tmp_path):
    runs = []
    for name in ("a", "b"):
        cfg = compose_config("train", [*SHORT, "trainer.episodes=3", "trainer.population=2"])
        cfg.paths.output_dir = str(tmp_path / name)
        runs.append(PopulationTrainer(cfg).run()["agents"])
    keys = ("episode_returns", "final", "updates")
    assert [{k: m[k] for k in keys} for m in runs[0]] == [{k: m[k] for k in keys} for m in runs[1]]


# -- subprocesses: resume after SIGKILL, a sweep of populations tabulated ------------------------
ARGS = [
    "+exp=smoke",
    "trainer.episodes=8",
    "trainer.population=3",
    "trainer.checkpoint_every=1",
    "trainer.eval_every=1",
    "logger.figures=false",
]
COMPARED = ("final", "episode_returns", "episodes", "env_steps", "updates", "seed")


def _train(*args: str) -> subprocess.Popen:
    return subprocess.Popen(
        [sys.executable, str(ROOT / "scripts" / "train.py"), *ARGS, *args],
        cwd=ROOT,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
        text=True,
    )


def _results(run_dir: Path) -> list[dict]:
    out = []
    for k in range(3):
        metrics = json.loads((run_dir / f"agent_{k}" / "metrics.json").read_text())
        out.append({key: metrics[key] for key in COMPARED})
    return out


def _loop_times(run_dir: Path) -> list[dict]:
    """loop_time_s of the population's summary, then of each agent's metrics."""
    files = [
        run_dir / "population.json",
        *(run_dir / f"agent_{k}" / "metrics.json" for k in range(3)),
    ]
    return [json.loads(f.read_text())["loop_time_s"] for f in files]


def _complete(run_dir: Path) -> bool:
    return all((run_dir / f"agent_{k}" / "metrics.json").is_file() for k in range(3))


@pytest.mark.parametrize(
    "loss",
    # lr decay: rates set again after restore; a selection suite: each agent's best selection
    # key (a list, None before the first validation) restored; reference draws: the env's
    # per-copy references restored; d_hat: the env's carried uncertainty estimate restored; an
    # average of the actor's weights restored
    [
        "ddpg",
        "td3",
        "ddpg optim.lr_decay_to=0.1",
        "ddpg trainer.selection_suite=validation",
        "ddpg +env.reference_draws={sine:{amplitude:[0.5,1.5]},smooth_step:{weight:0.5}}",
        "ddpg env.features=[e,x,d_hat]",
        # the averaged actor (trainer.policy_average) restored, and selected on
        "ddpg trainer.selection_suite=validation trainer.keep=best trainer.policy_average=0.05",
    ],
)
def test_sigkill_then_resume_matches_uninterrupted(tmp_path, loss):
    loss, *extra = loss.split()
    ref = tmp_path / "ref"
    proc = _train(f"loss={loss}", *extra, f"hydra.run.dir={ref}")
    assert proc.wait(timeout=300) == 0, proc.stderr.read()
    run_dir = tmp_path / "run"
    proc = _train(f"loss={loss}", *extra, f"hydra.run.dir={run_dir}")
    deadline = time.time() + 120
    while not (run_dir / "population.pt").exists() and time.time() < deadline:
        time.sleep(0.05)
    time.sleep(0.5)
    killed = proc.poll() is None
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    attempts = 0
    while not _complete(run_dir):
        attempts += 1
        assert attempts < 5
        resume = [f"trainer.resume={run_dir}", f"hydra.run.dir={tmp_path / f'r{attempts}'}"]
        proc = _train(f"loss={loss}", *extra, *resume)
        assert proc.wait(timeout=300) == 0, proc.stderr.read()
    assert killed
    assert _results(run_dir) == _results(ref)


def test_a_finished_population_trained_on_ends_like_the_longer_one(tmp_path):
    """trainer.episodes may grow on resume (rlsmc/training/checkpoint.py): a finished 4-episode
    population trained on to 8 ends, agent by agent, like the uninterrupted 8-episode one."""
    ref = tmp_path / "ref"
    proc = _train(f"hydra.run.dir={ref}")
    assert proc.wait(timeout=300) == 0, proc.stderr.read()
    run_dir = tmp_path / "run"
    proc = _train("trainer.episodes=4", f"hydra.run.dir={run_dir}")
    assert proc.wait(timeout=300) == 0, proc.stderr.read()
    assert [r["episodes"] for r in _results(run_dir)] == [4, 4, 4]
    first = _loop_times(run_dir)
    proc = _train(f"trainer.resume={run_dir}", f"hydra.run.dir={tmp_path / 'r'}")
    assert proc.wait(timeout=300) == 0, proc.stderr.read()
    assert _results(run_dir) == _results(ref)
    # the loop's CPU time counts both segments (the checkpoint carried the first one's), in the
    # population's summary and in every agent's metrics alike
    then = _loop_times(run_dir)
    assert all(t["cpu_total"] == first[0]["cpu"] > 0 for t in first)
    want = first[0]["cpu"] + then[0]["cpu"]
    assert all(t["cpu_total"] == pytest.approx(want, rel=1e-12) for t in then)
    for d in (run_dir, *(run_dir / f"agent_{k}" for k in range(3))):  # the budget recorded
        assert OmegaConf.load(d / "config.resolved.yaml").trainer.episodes == 8
        overrides = [str(o) for o in OmegaConf.load(d / ".hydra" / "overrides.yaml")]
        assert "trainer.episodes=8" in overrides and "trainer.episodes=4" not in overrides


def test_a_sweep_of_populations_is_tabulated_per_agent(tmp_path):
    sweep = tmp_path / "sweep"
    cmd = [
        sys.executable,
        str(ROOT / "scripts" / "train.py"),
        "-m",
        "+exp=smoke",
        "trainer.episodes=2",
        "trainer.population=2",
        "env.q_u=0,0.1",
        "logger.enabled=false",
        f"hydra.sweep.dir={sweep}",
    ]
    proc = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stderr
    report = subprocess.run(
        [sys.executable, str(ROOT / "scripts" / "report.py"), str(sweep)],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert report.returncode == 0, report.stderr
    rows = (sweep / "runs.csv").read_text().splitlines()
    assert len(rows) == 1 + 4  # header, 2 jobs x 2 agents
    assert not (sweep / "report.md").read_text().count("no metrics.json")
    table = (sweep / "report.md").read_text()
    # One configuration per swept value: a per-agent-able key set for the whole population is
    # the agents' override too (it was dropped once, and both jobs' agents shared one label).
    labels = {row.split("|")[1].strip() for row in table.splitlines() if row.startswith("| train:")}
    assert {tuple(x for x in label.split() if x.startswith("env.q_u=")) for label in labels} == {
        ("env.q_u=0",),
        ("env.q_u=0.1",),
    }


def test_the_population_ablation_is_ablate_qus_grid(tmp_path):
    from rlsmc.config.population import check_population
    from rlsmc.training.population_config import agent_configs

    cfg = compose_config("train", ["+exp=ablate_qu_population"], tmp_path)
    check_population(cfg)
    agents = agent_configs(cfg, tmp_path)
    grid = sorted((float(a.env.q_u), int(a.seed)) for a in agents)
    assert grid == sorted((q, s) for q in (0, 0.01, 0.1, 1) for s in (0, 1, 2))
    assert {a.trainer.population for a in agents} == {1}
    assert agents[4].paths.output_dir == str(tmp_path / "agent_4")


@pytest.mark.skipif(not torch.cuda.is_available(), reason="needs CUDA (the device tool's GPU)")
def test_a_population_on_cuda_matches_its_cpu_run(tmp_path):
    """device=cuda: the same population as on the CPU (replay indices and OU noise are drawn
    on CPU generators, networks initialised on the CPU), to GPU float rounding."""
    pops, metrics = {}, {}
    for device in ("cpu", "cuda"):
        over = [*SHORT, "trainer.population=2", f"device={device}"]
        pops[device] = PopulationTrainer(compose_config("train", over, tmp_path / device))
        metrics[device] = pops[device].run()["agents"]
    for k, (cpu, gpu) in enumerate(zip(metrics["cpu"], metrics["cuda"], strict=True)):
        assert gpu["updates"] == cpu["updates"] >= 50
        assert gpu["episode_returns"] == pytest.approx(cpu["episode_returns"], rel=1e-3, abs=1e-4)
        for stacked in ("actor", "critic"):
            want = agent_state(getattr(pops["cpu"], stacked), k)
            got = agent_state(getattr(pops["cuda"], stacked), k)
            assert max(float((got[n].cpu() - want[n]).abs().max()) for n in want) <= 1e-3
        assert (tmp_path / "cuda" / f"agent_{k}" / "policy.pt").is_file()
