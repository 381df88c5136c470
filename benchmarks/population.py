"""Populations (issue 15): K agents in one process against K sequential single runs, measured
side by side in one process, and which population network is fastest here.

    python -m benchmarks.population [--episodes 4] [--out docs/bench]

    python -m benchmarks.population --only-evaluation   # the evaluation keys alone
    python -m benchmarks.population --widths 64 --episodes 20 --out <dir>   # the 20-episode
        # 64-wide run whose ratio docs/bench/results.json reports as population_speedup_64

Keys merged into <out>/results.json: population_speedup_64 and population_speedup_512 (agent
env samples per second of wall time, a 5-agent population / 5 sequential single runs of the
same seeds and budget, 64 and 512 wide), population_equivalence_max_abs (the largest weight
difference between any agent and its single run, after the equivalence budget),
population_eval_speedup (one periodic evaluation of +exp=robust's 5 agents: each rolling out
alone / the batched rollout of all agents × cases, CPU time per evaluation, paired), and
population (details: per-run times, CPU-time ratios, the network methods, machine, versions and
the load before and after).
"""

from __future__ import annotations

import argparse
import json
import os
import tempfile
import time
from pathlib import Path

import torch
from tensordict import TensorDict
from tensordict.nn import EnsembleModule, TensorDictModule
from torch.func import functional_call, stack_module_state

from benchmarks.record import DEFAULT_OUT, machine, versions_used, write_result
from benchmarks.timing import interleaved, ratio, summary
from rlsmc.agent.ensemble import agent_state, stack_networks
from rlsmc.agent.networks import TwoBranchCritic
from rlsmc.reporting.plots import closed_loop_figure
from rlsmc.sim.physics import make_loop, make_physics
from rlsmc.training.population import PopulationTrainer
from rlsmc.training.trainer import Trainer

K = 5
WIDE = {
    64: [
        "actor.hidden=[64,64]",
        "actor.linear=16",
        "critic.obs_hidden=[64]",
        "critic.action_hidden=[64]",
        "critic.joint_hidden=[64,64]",
    ],
    512: [],  # the paper's 3x512 actor and critic
}
BASE = [
    "+exp=paper",
    "trainer.progress=false",
    "logger.enabled=false",
    "trainer.checkpoint_every=0",
    "trainer.eval_every=0",
    "figures.write=false",
]


def _compose(overrides: list[str], out: Path):
    from hydra import compose, initialize_config_dir

    conf = Path(__file__).resolve().parents[1] / "conf"
    with initialize_config_dir(config_dir=str(conf), version_base="1.3"):
        cfg = compose("train", overrides=overrides)
    cfg.paths.output_dir = str(out)
    return cfg


def _clocked(fn) -> tuple[object, float, float]:
    w0, c0 = time.perf_counter(), time.process_time()
    result = fn()
    return result, time.perf_counter() - w0, time.process_time() - c0


def _max_diff(pop: PopulationTrainer, singles: list[Trainer]) -> float:
    diff = 0.0
    for k, single in enumerate(singles):
        for stacked, module in ((pop.actor, single.agent.actor), (pop.critic, single.agent.critic)):
            want, got = module.module.state_dict(), agent_state(stacked, k)
            diff = max(diff, *(float((want[n] - got[n]).abs().max()) for n in want))
    return diff


def side_by_side(width: int, episodes: int, tmp: Path) -> dict:
    """5 single runs (seeds 0..4) one after the other, then the 5-agent population of the same
    seeds and budget; whole train() calls (setup, loop, final evaluation and exports)."""
    over = [*BASE, *WIDE[width], f"trainer.episodes={episodes}"]
    singles, single_wall, single_cpu, samples = [], 0.0, 0.0, 0
    for seed in range(K):
        trainer, wall, cpu = _clocked(
            lambda s=seed: Trainer(_compose([*over, f"seed={s}"], tmp / f"w{width}_s{s}"))
        )
        metrics, w2, c2 = _clocked(trainer.run)
        singles.append(trainer)
        single_wall, single_cpu = single_wall + wall + w2, single_cpu + cpu + c2
        samples += metrics["env_steps"]
    cfg = _compose([*over, f"trainer.population={K}", "seed=0"], tmp / f"w{width}_pop")
    pop, wall, cpu = _clocked(lambda: PopulationTrainer(cfg))
    result, w2, c2 = _clocked(pop.run)
    pop_wall, pop_cpu = wall + w2, cpu + c2
    pop_samples = sum(m["env_steps"] for m in result["agents"])
    assert pop_samples == samples, (pop_samples, samples)
    updates = [m["updates"] for m in result["agents"]]
    return {
        "width": width,
        "episodes": episodes,
        "agent_samples": samples,
        "updates_per_agent": updates,
        "single_runs_wall_s": single_wall,
        "population_wall_s": pop_wall,
        "single_runs_cpu_s": single_cpu,
        "population_cpu_s": pop_cpu,
        "speedup_wall": single_wall / pop_wall,
        "speedup_cpu": single_cpu / pop_cpu,
        "agent_samples_per_s": {"single": samples / single_wall, "population": samples / pop_wall},
        "population_time_split_s": pop.times,
        "max_abs_weight_diff": _max_diff(pop, singles),
    }


def network_methods(width: int, batch: int = 70, repeats: int = 5, calls: int = 20) -> dict:
    """Forward + backward of K stacked critics on [K, batch] samples: hand-written batched
    matmuls (rlsmc/agent/ensemble.py), torch.func.stack_module_state + vmap, tensordict's
    EnsembleModule; and the K critics called one after the other (the baseline)."""
    torch.manual_seed(0)
    hidden = [width] * 3 if width == 512 else [width]
    joint = [width] * 2
    critics = [TwoBranchCritic(2, 1, hidden, hidden, joint) for _ in range(K)]
    obs, act = torch.randn(K, batch, 2), torch.randn(K, batch, 1)
    stacked = stack_networks(critics)
    params, buffers = stack_module_state(critics)
    base = critics[0]

    def one(p, b, o, a):
        return functional_call(base, (p, b), (o, a))

    vmapped = torch.vmap(one)
    module = TensorDictModule(critics[0], in_keys=["o", "a"], out_keys=["q"])
    ensemble = EnsembleModule(module, num_copies=K, expand_input=False)
    td = TensorDict({"o": obs, "a": act}, batch_size=[K, batch])

    def bmm():
        stacked(obs, act).sum().backward()

    def vmap():
        vmapped(params, buffers, obs, act).sum().backward()

    def ens():
        ensemble(td.clone())["q"].sum().backward()

    def loop():
        sum(c(obs[k], act[k]).sum() for k, c in enumerate(critics)).backward()

    variants = {"batched_matmul": bmm, "vmap": vmap, "ensemble_module": ens, "sequential": loop}
    samples = interleaved(variants, repeats, calls)
    return {name: summary(s["cpu_s"]) for name, s in samples.items()}


def evaluation(tmp: Path, repeats: int = 3) -> dict:
    """One periodic evaluation of a 5-agent +exp=robust population (eval starts and the
    validation suite, logger off): every agent rolling out alone (Trainer.evaluate, as before
    the batched evaluation) against the one batched rollout of all agents × cases and each
    agent's metrics and selection from its slice (PopulationTrainer's periodic evaluation),
    eager and with eval.compile (its first evaluation, which compiles, timed apart).
    Also the closed-loop figure drawn at each evaluation, with and without tight_layout, and
    the batched evaluation with TensorBoard on: drawing and writing every agent's closed-loop
    images against none (an evaluation logger.figure_every skips)."""
    import matplotlib.pyplot as plt

    over = ["+exp=robust", f"trainer.population={K}", "logger.enabled=false"]
    pop = PopulationTrainer(_compose([*over, "trainer.progress=false"], tmp / "eval"))
    agents = pop.agents

    def alone():
        for a in agents:
            Trainer.evaluate(a)

    eager_loop = pop.evaluation.loop
    compiled_loop = make_loop(pop.cfg, make_physics(pop.cfg), compile=True)  # eval.compile

    def batched(loop=eager_loop):
        pop.evaluation.loop = loop
        for a, rollouts in zip(agents, pop.evaluation(), strict=True):
            a.evaluate(rollouts=rollouts)
        pop.evaluation.loop = eager_loop

    _, compile_wall, compile_cpu = _clocked(lambda: batched(compiled_loop))  # compiles once
    variants = {
        "alone": alone,
        "batched": batched,
        "batched_compiled": lambda: batched(compiled_loop),
    }
    samples = interleaved(variants, repeats, 1, warmup=1)
    traj = agents[0].nominal_trajs["train_start"]

    def logged(name: str, *extra: str):
        logged_pop = PopulationTrainer(
            _compose([*over[:2], "trainer.progress=false", *extra], tmp / name)
        )

        def run():
            for a, rollouts in zip(logged_pop.agents, logged_pop.evaluation(), strict=True):
                a.evaluate(rollouts=rollouts)

        return run

    images = interleaved(
        {
            "images": logged("images", "logger.figures=true"),
            "no_images": logged("no_images", "logger.figures=false"),
        },
        repeats,
        1,
        warmup=1,
    )
    kept = ratio(images, "no_images", "images")  # 1 - kept: the images' share, paired
    share = {"median": 1 - kept["median"], "min": 1 - kept["max"], "max": 1 - kept["min"]}

    def figure(tight: bool):
        fig = closed_loop_figure(traj, traj, "train_start")
        if tight:
            fig.tight_layout()
        plt.close(fig)

    figs = interleaved(
        {"fixed_margins": lambda: figure(False), "tight_layout": lambda: figure(True)}, 5, 2
    )
    return {
        "agents": K,
        "copies_per_rollout": K * pop.evaluation.C,
        "cases_per_agent": pop.evaluation.C,
        "cpu_s_per_evaluation": {n: summary(v["cpu_s"]) for n, v in samples.items()},
        "wall_s_per_evaluation": {n: summary(v["wall_s"]) for n, v in samples.items()},
        "speedup_cpu": ratio(samples, "alone", "batched"),
        "compiled_speedup_cpu": ratio(samples, "batched", "batched_compiled"),
        "compile_first_evaluation_s": {"wall": compile_wall, "cpu": compile_cpu},
        "closed_loop_figure_cpu_s": {n: summary(v["cpu_s"]) for n, v in figs.items()},
        "logged_cpu_s_per_evaluation": {n: summary(v["cpu_s"]) for n, v in images.items()},
        "images_share_of_logged_evaluation": share,  # 1 - no_images / images, paired
    }


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(prog="python -m benchmarks.population")
    parser.add_argument("--episodes", type=int, default=4, help="per run (horizon 70)")
    parser.add_argument("--equivalence-episodes", type=int, default=2)
    parser.add_argument("--widths", type=int, nargs="+", default=[64, 512], choices=[64, 512])
    parser.add_argument("--out", type=Path, default=DEFAULT_OUT)
    parser.add_argument("--only-evaluation", action="store_true", help="population_eval_* only")
    args = parser.parse_args(argv)
    torch.set_num_threads(1)
    load = os.getloadavg()
    t0 = time.perf_counter()
    if args.only_evaluation:
        return _write_evaluation(args.out, load, t0)
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        methods = {w: network_methods(w) for w in (64, 512)}
        equivalence = side_by_side(64, args.equivalence_episodes, tmp / "eq")
        runs = {w: side_by_side(w, args.episodes, tmp / "speed") for w in args.widths}
    details = {
        "agents": K,
        "methods_cpu_s_per_call": methods,
        "equivalence": equivalence,
        "runs": runs,
        "machine": machine(load),
        "versions": versions_used(),
        "bench_wall_s": time.perf_counter() - t0,
    }
    write_result(args.out, "population.json", details)
    results_path = args.out / "results.json"
    results = json.loads(results_path.read_text()) if results_path.is_file() else {}
    results |= {
        **{f"population_speedup_{w}": runs[w]["speedup_wall"] for w in runs},
        "population_equivalence_max_abs": equivalence["max_abs_weight_diff"],
        "population": {k: details[k] for k in ("agents", "machine", "versions")}
        | {
            "details": "docs/bench/population.json",
            "speedup_cpu": {w: runs[w]["speedup_cpu"] for w in runs},
            "equivalence_updates_per_agent": equivalence["updates_per_agent"],
            "max_abs_at_speed_budget": {w: runs[w]["max_abs_weight_diff"] for w in runs},
        },
    }
    write_result(args.out, "results.json", results)
    _write_evaluation(args.out, load, t0)


def _write_evaluation(out: Path, load, t0: float) -> None:
    with tempfile.TemporaryDirectory() as tmp:
        details = evaluation(Path(tmp))
    details |= {"machine": machine(load), "versions": versions_used()}
    details["bench_wall_s"] = time.perf_counter() - t0
    write_result(out, "population_eval.json", details)
    results_path = out / "results.json"
    results = json.loads(results_path.read_text()) if results_path.is_file() else {}
    results["population_eval_speedup"] = details["speedup_cpu"]["median"]
    results["population_eval"] = {
        "details": "docs/bench/population_eval.json",
        "cpu_s_per_evaluation": details["cpu_s_per_evaluation"],
        "logged_cpu_s_per_evaluation": details["logged_cpu_s_per_evaluation"],
        "machine": details["machine"],
    }
    write_result(out, "results.json", results)
    print(json.dumps({k: results[k] for k in results if k.startswith("population_")}, indent=1))


if __name__ == "__main__":
    main()
