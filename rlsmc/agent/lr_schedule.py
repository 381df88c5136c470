"""The learning rates' schedule (optim.lr_decay_from, optim.lr_decay_to): the configured rates
until lr_decay_from × trainer.episodes episodes have ended, then linearly down to lr_decay_to ×
those rates at the last episode. A function of the episodes ended only: a resumed run sets the
rates its uninterrupted twin had, and lr_decay_to = 1 (the default) leaves them untouched."""

from __future__ import annotations


def lr_factor(episodes: int, total: int, start: float, final: float) -> float:
    """The multiplier of the configured learning rates after `episodes` of `total` episodes."""
    if final == 1.0:
        return 1.0
    begin = start * total
    if episodes <= begin:
        return 1.0
    progress = min(1.0, (episodes - begin) / max(total - begin, 1e-9))
    return 1.0 - (1.0 - final) * progress


def decays(optim_cfg) -> bool:
    return float(optim_cfg.lr_decay_to) != 1.0
