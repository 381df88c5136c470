"""Divergence during training, announced on the console: one stderr line for each of the first
few diverged episodes, then a count of the rest when the run ends (every one is also counted
in metrics.json and TensorBoard's train/diverged_episodes)."""

from __future__ import annotations

import sys
from collections.abc import Callable

SHOWN = 5  # diverged episodes announced one by one


def _stderr(line: str) -> None:
    print(line, file=sys.stderr)


class DivergenceWarnings:
    """`write` prints one line (stderr; the trainer passes tqdm's write so the bar survives)."""

    def __init__(self, divergence_bound: float, write: Callable[[str], None] = _stderr) -> None:
        self.bound, self.write = divergence_bound, write
        self.seen = 0

    def episode(
        self, episode: int, copy: int, step: int, action_finite: bool, stored: bool
    ) -> None:
        """Episode `episode` (numbered over all copies from 1) of env copy `copy` diverged at
        its sample `step` (from 1); `stored`: its last transition went into the replay buffer
        (finite: the env clamps a diverged state at the bound, rlsmc/sim/transition.py)."""
        self.seen += 1
        if self.seen > SHOWN:
            if self.seen == SHOWN + 1:
                self.write("rlsmc: warning: further diverged episodes are counted, not shown")
            return
        why = (
            "non-finite action"
            if not action_finite
            else f"state not finite or |x| > env.divergence_bound={self.bound:g}"
        )
        kept = "stored finite" if stored else "not stored (not finite)"
        self.write(
            f"rlsmc: warning: episode {episode} (env copy {copy}) diverged at step {step} "
            f"({why}); the transition was {kept}"
        )

    def close(self, total: int) -> None:
        """The count of those not shown; `total`: the run's diverged episodes (a resumed run's
        include those before the interruption)."""
        more = self.seen - SHOWN
        if more > 0:
            self.write(
                f"rlsmc: warning: {more} more episode{'s' if more > 1 else ''} diverged "
                f"({total} in all; metrics.json: diverged_episodes)"
            )
