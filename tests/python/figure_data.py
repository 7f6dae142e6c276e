"""Reading a figure back by its data: the Figures the plot functions (dlomimic.figures) return while
a command runs, and the size of the PNG file they wrote."""
from __future__ import annotations

import struct
import sys
from pathlib import Path

import numpy as np

PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"


def png_size(path) -> tuple[int, int]:
    """(width, height) [px] from the PNG's IHDR chunk, after checking the signature."""
    data = Path(path).read_bytes()[:24]
    assert data[:8] == PNG_SIGNATURE and data[12:16] == b"IHDR", f"{path} is not a PNG file"
    return struct.unpack(">II", data[16:24])


def assert_written(figure, path, dpi: int) -> None:
    """`path` is a PNG of `figure`: its pixel size is the figure's size in inches times `dpi`."""
    width, height = figure.get_size_inches() * dpi
    assert png_size(path) == (round(width), round(height)), (png_size(path), width, height)


def spy_on_figures(monkeypatch) -> dict[str, list]:
    """Wraps every plot function of dlomimic.figures, wherever a loaded dlomimic module holds it
    (`from ..figures import plot_sweep` at import time), so that the Figure each call returns is
    kept: {function name: [Figure, ...]} in call order. The functions still draw and write."""
    from dlomimic import figures

    drawn: dict[str, list] = {}
    for name in figures.__all__:
        if not name.startswith("plot_"):
            continue
        original = getattr(figures, name)

        def spy(*args, _original=original, _name=name, **kwargs):
            figure = _original(*args, **kwargs)
            drawn.setdefault(_name, []).append(figure)
            return figure

        for module in list(sys.modules.values()):
            if getattr(module, "__name__", "").startswith("dlomimic") and getattr(module, name, None) is original:
                monkeypatch.setattr(module, name, spy)
    return drawn


def lines_of(axis) -> list[tuple[np.ndarray, np.ndarray]]:
    """(x, y) of every Line2D of `axis` with a legend label (errorbar caps and bars excluded)."""
    return [(np.asarray(line.get_xdata(), float), np.asarray(line.get_ydata(), float)) for line in axis.get_lines()
            if not line.get_label().startswith("_")]


def labels_of(axis) -> list[str]:
    return [line.get_label() for line in axis.get_lines() if not line.get_label().startswith("_")]


def errorbars_of(axis) -> list[tuple[str, np.ndarray, np.ndarray, np.ndarray, np.ndarray]]:
    """Per errorbar container of `axis`: (label, x, y, lower end, upper end) of its bars."""
    out = []
    for container in axis.containers:
        if not hasattr(container, "has_yerr"):
            continue
        line, _caps, (bars,) = container.lines  # the data line, the caps, the vertical bars
        segments = np.array([np.asarray(s) for s in bars.get_segments()])  # (n, 2, 2): bottom, top
        out.append((container.get_label(), np.asarray(line.get_xdata(), float), np.asarray(line.get_ydata(), float),
                    segments[:, 0, 1], segments[:, 1, 1]))
    return out


def cell(figure, row: int, column: int) -> list:
    """The axes of one grid cell of `figure` (its subplot, then any twin axes), in creation order."""
    found = []
    for axis in figure.axes:
        spec = axis.get_subplotspec()
        if spec is not None and spec.rowspan.start == row and spec.colspan.start == column:
            found.append(axis)
    return found
