"""Figures of the paper drawn from recorded data (matplotlib, Agg backend: no display needed)."""
from __future__ import annotations

import os

import numpy as np

__all__ = ["plot_plan"]

#: Vertical order of the primitives in the state plot (paper Fig. 6, bottom).
STATE_LEVELS = {"I": 0, "G": 1, "S": 2, "M": 3}


def plot_plan(demo, segments, path: str | os.PathLike) -> None:
    """Paper Fig. 6: the grasp sequence (top: grasp point y [m] of each arm over time) and the
    extracted states (bottom), left arm solid, right arm dashed. Writes `path` (PNG)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (top, bottom) = plt.subplots(2, 1, sharex=True, figsize=(9, 5), constrained_layout=True)
    t = demo.t
    top.plot(t, demo.left.grasp_point, "k-", label="left")
    top.plot(t, demo.right.grasp_point, "k--", label="right")
    top.set_ylabel("grasp point y [m]")
    top.set_title("grasping sequence")
    top.legend(loc="upper right")
    for arm, style in (("left", "k-"), ("right", "k--")):
        times = [s.start for s in segments] + [segments[-1].end]
        levels = [STATE_LEVELS[getattr(s, arm)] for s in segments]
        bottom.step(times, levels + levels[-1:], style, where="post", label=arm)
    bottom.set_yticks(list(STATE_LEVELS.values()), list(STATE_LEVELS.keys()))
    bottom.set_ylim(-0.4, 3.4)
    bottom.set_xlabel("t [s]")
    bottom.set_ylabel("state")
    bottom.set_title("extracted states")
    bottom.legend(loc="upper right")
    bottom.set_xlim(float(np.min(t)), float(np.max(t)))
    fig.savefig(path, dpi=100)
    plt.close(fig)
