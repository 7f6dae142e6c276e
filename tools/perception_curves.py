#!/usr/bin/env python3
"""Tube axis and grasp position errors of `VisionLocator` against the simulator's true
centreline, against the depth noise (0-6 mm) and the fraction of dropped pixels (0-30 %, at 2 mm of
noise), from one frame and from N frames averaged, for the old estimator (axis="marker", the
default) and the new one (axis="tube", marker_width set), plus the Kinect v1 preset:

    .venv/bin/python tools/perception_curves.py [--out docs/results/perception] [--seeds 8] [--frames 8]

The scene is the demonstration's (`dlomimic.simulation.operator.demo_scene()`, markers at 0.225, 0.625, 0.715
and 1.025 m) at the arms' home pose, the tube at rest, seen by the head camera: markers 1 and 2 are
whole in view, of markers 0 and 3 one half each (the other is behind a hand). Rendering and
detection only, no physics: a few minutes. Writes perception_curves.csv (one row per estimator,
frames, fault and level, over seeds x markers) and perception_curves.png, and prints a Markdown
table of the one-frame rows.
"""
from __future__ import annotations

import argparse
import csv
import math
from pathlib import Path

import numpy as np

import dlomimic
from dlomimic.simulation import simulator as sim
from dlomimic.simulation.operator import demo_scene
from dlomimic.perception import GRASP_OFFSET, MarkerNotFound, VisionLocator, true_tube_axis
from dlomimic.perception.camera import Frame
from dlomimic.perception.locators import _average_depth, _grasp_pose

NOISE_MM = (0, 1, 2, 3, 4, 5, 6)
HOLES_PERCENT = (0, 5, 10, 15, 20, 25, 30)
HOLES_NOISE = 0.002  # the holes' curve is taken at 2 mm of depth noise [m]
Q_DOWN = np.array([0.0, math.sqrt(0.5), math.sqrt(0.5), 0.0])
#: (label, VisionLocator options, markers): the old estimator on the whole markers, the new one on
#: the same, and the new one on the half-hidden end markers (the old one finds none of them).
ESTIMATORS = (("marker", {}, (1, 2)), ("tube", {"axis": "tube"}, (1, 2)), ("tube_half", {"axis": "tube"}, (0, 3)))
FIELDS = ("estimator", "frames", "fault", "level", "samples", "found", "axis_median_deg", "axis_max_deg",
          "axis_sigma_mean_deg", "position_median_mm", "position_max_mm", "grasp_median_mm", "grasp_max_mm")


def truth(simulator, arc):
    return true_tube_axis(simulator, arc)


def looks(camera, frames: int):
    """The one-frame and the `frames`-frame look of one camera seed (the first capture; the mean
    depth of all `frames`, as VisionLocator(frames=...) takes it)."""
    shots = [(rgb.copy(), depth.copy()) for rgb, depth in (camera.capture() for _ in range(frames))]
    pose = np.asarray(camera.pose(), float)
    one = Frame(shots[0][0], shots[0][1], camera.intrinsics, pose)
    many = Frame(shots[-1][0], _average_depth([d for _, d in shots]), camera.intrinsics, pose)
    return {1: one, frames: many}


def measure(simulator, cameras, frames: int) -> dict:
    """{(estimator, frames): [(axis_deg, sigma_deg, position_mm, grasp_mm) or None per look]}."""
    params = simulator.params
    out: dict = {}
    for camera in cameras:
        frame_of = looks(camera, frames)
        for label, options, markers in ESTIMATORS:
            locator = VisionLocator(camera, params.markers, tube_radius=params.tube_radius,
                                    marker_width=params.marker_width if label != "marker" else None, **options)
            for n, frame in frame_of.items():
                rows = out.setdefault((label, n), [])
                for k in markers:
                    position, axis = truth(simulator, params.markers[k].arc_length)
                    reference = np.r_[position + [0.0, 0.0, GRASP_OFFSET], Q_DOWN]
                    try:
                        found = locator.detect(frame, k, reference[:3])
                    except MarkerNotFound:
                        rows.append(None)
                        continue
                    grasp = _grasp_pose(found.position, found.axis, reference, GRASP_OFFSET)
                    true_grasp = _grasp_pose(position, axis, reference, GRASP_OFFSET)
                    rows.append((math.degrees(math.acos(min(1.0, abs(float(found.axis @ axis))))),
                                 found.axis_sigma_deg, 1e3 * np.linalg.norm(found.position - position),
                                 1e3 * np.linalg.norm(grasp[:3] - true_grasp[:3])))
    return out


def summary(label, n, fault, level, rows) -> dict:
    found = np.array([r for r in rows if r is not None]).reshape(-1, 4)
    row = {"estimator": label, "frames": n, "fault": fault, "level": level, "samples": len(rows),
           "found": len(found)}
    for name, column in (("axis", 0), ("position", 2), ("grasp", 3)):
        unit = "deg" if name == "axis" else "mm"
        values = found[:, column]
        row[f"{name}_median_{unit}"] = float(np.median(values)) if len(values) else float("nan")
        row[f"{name}_max_{unit}"] = float(np.max(values)) if len(values) else float("nan")
    row["axis_sigma_mean_deg"] = float(np.mean(found[:, 1])) if len(found) else float("nan")
    return row


def plot(rows: list[dict], path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(2, 2, figsize=(10, 7), sharex="col")
    styles = {"marker": ("tab:red", "marker only (default)"), "tube": ("tab:blue", "tube-refined"),
              "tube_half": ("tab:green", "tube-refined, half-hidden marker")}
    for col, (fault, xlabel) in enumerate((("depth_noise_mm", "depth noise [mm]"),
                                           ("holes_percent", "dropped pixels [%] (2 mm noise)"))):
        for row_i, (name, unit) in enumerate((("axis", "deg"), ("position", "mm"))):
            ax = axes[row_i, col]
            for label, (colour, text) in styles.items():
                for n, dash in ((1, "-"), (max(r["frames"] for r in rows), "--")):
                    sel = [r for r in rows if r["estimator"] == label and r["frames"] == n and r["fault"] == fault]
                    if not sel:
                        continue
                    x = [r["level"] for r in sel]
                    ax.plot(x, [r[f"{name}_max_{unit}"] for r in sel], dash, color=colour,
                            label=f"{text}, {n} frame{'s' if n > 1 else ''}")
            if name == "axis":
                ax.axhline(0.5, color="grey", lw=0.8, ls=":")
                ax.set_ylabel("tube axis error, max [deg]")
            else:
                ax.axhline(3.0, color="grey", lw=0.8, ls=":")
                ax.set_ylabel("marker position error, max [mm]")
            ax.set_yscale("log")
            ax.grid(True, which="both", alpha=0.3)
            if row_i == 1:
                ax.set_xlabel(xlabel)
    axes[0, 0].legend(fontsize=7)
    fig.suptitle("VisionLocator against the true centreline (head camera, demonstration scene at home pose)")
    fig.tight_layout()
    fig.savefig(path, dpi=110)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=Path("docs/results/perception"))
    parser.add_argument("--seeds", type=int, default=8)
    parser.add_argument("--frames", type=int, default=8)
    args = parser.parse_args()
    if args.seeds < 1 or args.frames < 2:
        raise dlomimic.ParameterError("perception_curves: --seeds must be >= 1 and --frames >= 2")
    args.out.mkdir(parents=True, exist_ok=True)
    simulator = sim.Simulator(demo_scene())
    simulator.reset()
    points = ([("depth_noise_mm", level, {"depth_noise": 1e-3 * level}) for level in NOISE_MM]
              + [("holes_percent", level, {"depth_noise": HOLES_NOISE, "hole_fraction": level / 100.0})
                 for level in HOLES_PERCENT]
              + [("kinect_v1", 0, {"sensor": "kinect_v1"})])
    rows = []
    for fault, level, options in points:
        cameras = [sim.SimCamera(simulator, seed=seed, **options) for seed in range(args.seeds)]
        for (label, n), looked in measure(simulator, cameras, args.frames).items():
            rows.append(summary(label, n, fault, level, looked))
    rows.sort(key=lambda r: (r["fault"], r["estimator"], r["frames"], r["level"]))
    with open(args.out / "perception_curves.csv", "w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=FIELDS)
        writer.writeheader()
        for r in rows:
            writer.writerow({k: (f"{v:.4f}" if isinstance(v, float) else v) for k, v in r.items()})
    plot(rows, args.out / "perception_curves.png")
    print("| fault | level | estimator | frames | found | axis median / max [deg] | sigma [deg] | "
          "position median / max [mm] | grasp max [mm] |")
    print("|---|---|---|---|---|---|---|---|---|")
    for r in rows:
        print(f"| {r['fault']} | {r['level']} | {r['estimator']} | {r['frames']} | {r['found']}/{r['samples']} | "
              f"{r['axis_median_deg']:.2f} / {r['axis_max_deg']:.2f} | {r['axis_sigma_mean_deg']:.2f} | "
              f"{r['position_median_mm']:.2f} / {r['position_max_mm']:.2f} | {r['grasp_max_mm']:.2f} |")


if __name__ == "__main__":
    main()
