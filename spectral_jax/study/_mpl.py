"""matplotlib pieces shared by the figures, importable by name (so a figure pickles: the
figure painter draws a run's figures in a worker process, :mod:`._painter`)."""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg", force=True)

from matplotlib.ticker import LogFormatter  # noqa: E402


class PlainLogFormatter(LogFormatter):
    """Log-axis tick labels as plain numbers (``0.6``, ``20``) instead of ``6×10⁻¹``: a label
    where :class:`~matplotlib.ticker.LogFormatter` would put one, written as ``%.3g``."""

    def __call__(self, x, pos=None):
        return f"{x:.3g}" if super().__call__(x, pos) else ""


def plain_log_labels(minor: bool = False) -> PlainLogFormatter:
    return PlainLogFormatter(labelOnlyBase=False, minor_thresholds=(2, 0.5) if minor else (2, 0.4))
