"""TensorBoard logging under one namespace (train/…, eval/…, time/…), env steps on the x-axis."""

from __future__ import annotations

from pathlib import Path

from torch.utils.tensorboard import SummaryWriter

from rlsmc.runtime.keys import ge, key, node


@node
class LoggerConfig:
    """The `logger` node (conf/logger/tensorboard.yaml)."""

    enabled: bool
    figures: bool  # closed-loop and generalisation plots as images at each evaluation
    # ... the periodic closed-loop images only every this many evaluations (and at the run's end):
    # drawing them is most of a population's evaluation time (docs/bench); metrics unchanged
    figure_every: int = key(ge(1))


class Logger:
    def __init__(self, cfg, folder: str | Path, purge_step: int | None = None) -> None:
        self.figures = bool(cfg.figures)
        self.writer = (
            SummaryWriter(str(Path(folder) / "tb"), purge_step=purge_step) if cfg.enabled else None
        )

    def scalars(self, values: dict[str, float], step: int) -> None:
        if self.writer is not None:
            for tag, value in values.items():
                self.writer.add_scalar(tag, value, step)

    def text(self, tag: str, text: str) -> None:
        if self.writer is not None:
            self.writer.add_text(tag, text)

    @property
    def wants_figures(self) -> bool:
        """Whether `figure` writes anything (callers skip drawing when it does not)."""
        return self.writer is not None and self.figures

    def figure(self, tag: str, fig, step: int) -> None:
        """Write and close `fig`; closed unwritten when figures are off (no pyplot leak)."""
        if self.wants_figures:
            self.writer.add_figure(tag, fig, step, close=True)
        else:
            import matplotlib.pyplot as plt

            plt.close(fig)

    def hparams(self, hparams: dict, metrics: dict[str, float]) -> None:
        if self.writer is not None:
            self.writer.add_hparams(hparams, metrics, run_name=".")

    def close(self) -> None:
        if self.writer is not None:
            self.writer.close()
