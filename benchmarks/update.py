"""Update cost (issue 6, item 1): the pipeline's full update against the plain loop and the
update's GEMMs alone, and the effect of each change to the pipeline, at 512 and 64 wide."""

from __future__ import annotations

import torch
from torchrl.objectives import SoftUpdate

from benchmarks.agent import make_agent, paper_config, width
from benchmarks.plain import PlainDDPG, gemm_replay, record_gemms
from benchmarks.timing import interleaved, ms, ratio


def _softupdate(cfg):
    return lambda loss: SoftUpdate(loss, tau=float(cfg.optim.tau))


def variants(w: int, bf16: bool) -> dict:
    """name -> update function. "before": main's update (per-tensor Adam, TorchRL SoftUpdate);
    each following one adds one change; "pipeline" is the configured default."""
    size = width(w)
    cfg_before = paper_config([*size, "optim.fused=false"])
    out = {
        "before": make_agent(cfg_before, target_updater=_softupdate(cfg_before)),
        "fused_adam": make_agent(
            paper_config(size), target_updater=_softupdate(paper_config(size))
        ),
        "pipeline": make_agent(paper_config(size)),  # fused Adam + foreach soft update
    }
    if bf16:
        out["pipeline_bf16"] = make_agent(paper_config([*size, "optim.bf16_autocast=true"]))
    return out


def bench_update(w: int, repeats: int, calls: int, bf16: bool = True) -> dict:
    agents = variants(w, bf16)
    plain = PlainDDPG(agents["pipeline"])
    gemms, flops = gemm_replay(record_gemms(agents["pipeline"].update))
    fns = {name: a.update for name, a in agents.items()}
    fns["plain"] = plain.update
    fns["gemms"] = gemms
    samples = interleaved(fns, repeats, calls)
    names = [n for n in fns if n not in ("plain", "gemms")]
    return {
        "width": w,
        "batch": int(agents["pipeline"].cfg.buffer.batch_size),
        "gemm_flops_per_update": flops,
        "per_update": ms(samples),
        "speedup_vs_plain": {n: ratio(samples, "plain", n) for n in names},
        "over_gemms": {n: ratio(samples, n, "gemms") for n in names},
        "plain_over_gemms": ratio(samples, "plain", "gemms"),
        "gemm_gflops_per_s": flops / min(samples["gemms"]["cpu_s"]) / 1e9,
        "measure": "per-thread CPU time (time.thread_time), torch 1 thread; ratios paired "
        "per repeat, variants interleaved",
        "repeats": repeats,
        "calls_per_repeat": calls,
    }


def bf16_effect(updates: int = 100) -> dict:
    """Effect of optim.bf16_autocast on what is learned: the same init, buffer and batches,
    `updates` updates in fp32 and in bf16; the actor's outputs on the buffer's observations."""
    agents = {b: make_agent(paper_config([f"optim.bf16_autocast={b}"])) for b in ("false", "true")}
    obs = agents["false"].buffer[:]["observation"]
    with torch.no_grad():
        start = agents["false"].actor.module(obs)
    losses, outs = {}, {}
    for name, agent in agents.items():
        losses[name] = [agent.update()["loss_value"] for _ in range(updates)]
        with torch.no_grad():
            outs[name] = agent.actor.module(obs)
    moved = (outs["false"] - start).norm().item()
    return {
        "updates": updates,
        "actor_change_fp32_norm": moved,
        "bf16_minus_fp32_over_fp32_change": (outs["true"] - outs["false"]).norm().item() / moved,
        "critic_loss_last10_fp32": sum(losses["false"][-10:]) / 10,
        "critic_loss_last10_bf16": sum(losses["true"][-10:]) / 10,
    }


if __name__ == "__main__":  # python -m benchmarks.update: the 512-wide comparison alone
    import json

    torch.set_num_threads(1)
    print(json.dumps(bench_update(512, 5, 10), indent=1))
