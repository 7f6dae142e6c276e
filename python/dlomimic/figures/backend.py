"""The figures' matplotlib: pyplot on the Agg backend (no display needed) and how every figure is
finished (written to a PNG when given a path, released from pyplot's registry, returned)."""
from __future__ import annotations

from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from matplotlib.figure import Figure

__all__ = ["pyplot", "finish"]


def finish(plt, figure: Figure, path, *, dpi: int, tight: bool = False) -> Figure:
    """Writes `figure` to `path` (PNG) unless path is None, releases it from pyplot's registry (the
    artists and their data stay readable) and returns it."""
    if tight:
        figure.tight_layout()
    if path is not None:
        figure.savefig(path, dpi=dpi)
    plt.close(figure)
    return figure


def pyplot():
    """matplotlib.pyplot, on the non-interactive Agg backend unless pyplot is already in use (a
    notebook keeps its inline backend); the plot functions return their Figure and write it to a
    file when given a path."""
    import sys

    import matplotlib

    if "matplotlib.pyplot" not in sys.modules:
        matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt
