"""A run's progress: its counters (checkpointed field by field, rlsmc/training/checkpoint.py),
the time/… scalars logged at each episode's end, and the console progress bar."""

from __future__ import annotations

import dataclasses
import time


@dataclasses.dataclass
class Counters:
    episodes: int = 0
    env_steps: int = 0
    updates: int = 0
    skipped_updates: int = 0
    diverged_episodes: int = 0
    episodes_to_threshold: int | None = None
    best_rms_e1: float = float("inf")  # best deterministic RMS e1 from the training start
    best_validation: list[float] | None = None  # with a selection suite: its best selection key
    best_episode: int | None = None
    wall_time_s: float = 0.0
    loop_cpu_s: float = 0.0  # CPU seconds of the training loop, over every resumed segment
    returns: list[float] = dataclasses.field(default_factory=list)


class LoopCpu:
    """The training loop's CPU seconds since this process's loop began (`segment`) and with the
    resumed segments before it, Counters.loop_cpu_s at the start (`total`)."""

    def __init__(self, before: float) -> None:
        self.before, self.t0 = before, time.process_time()

    def segment(self) -> float:
        return time.process_time() - self.t0

    def total(self) -> float:
        return self.before + self.segment()

    def seconds(self) -> dict[str, float]:
        """{cpu: this segment's, cpu_total: with the resumed ones}, from one clock reading."""
        cpu = self.segment()
        return {"cpu": cpu, "cpu_total": self.before + cpu}


def time_scalars(times: dict[str, float], counters: Counters, elapsed: float) -> dict:
    """Rates and shares of the wall time `elapsed` since the run started (`times`: seconds spent
    in env steps, updates and periodic evaluations)."""
    total = max(elapsed, 1e-9)
    return {
        "time/env_steps_per_s": counters.env_steps / total,
        "time/updates_per_s": counters.updates / total,
        "time/share_update": times["update"] / total,
        "time/share_env": times["env"] / total,
        "time/share_eval": times["eval"] / total,
        "time/wall_s": elapsed,
    }


def progress_bar(cfg, initial: int):
    """tqdm over trainer.episodes (off unless trainer.progress)."""
    from tqdm import tqdm

    return tqdm(
        total=int(cfg.trainer.episodes),
        initial=initial,
        unit="ep",
        disable=not cfg.trainer.progress,
        dynamic_ncols=True,
    )
