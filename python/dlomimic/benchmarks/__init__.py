"""Every benchmark of the library: functions that measure and return figures (dicts), printed by
`dlomimic bench <name>` and `dlomimic experiment benchmark` (dlomimic.cli); speed is never
asserted in tests.

- `core_figures` (core): ns per HapticPrimitive step (C++ loop, Python call, NumPy);
- `recording_figures` (recording): segmentation time and the HDF5 recording's size and throughput;
- `render_figures` (simulation): offscreen RGB-D frames and marker detection;
- `sim_figures` (simulation): the 1 kHz control cycle against the bare physics step;
- `teleop_figures` (simulation): the teleoperation loop;
- `robot_figures` (robot): the Python cost per cycle of a Python RobotInterface;
- `execution_figures` (execution): one full profiled execution (optionally against another git
  revision);
- `measure_throughput` (execution): trials per hour of the experiment executors with 1, 2, ...
  workers.

`BENCHMARKS` maps the names `dlomimic bench` accepts to these functions. The remote robot's
benchmark, `dlomimic bench remote`, is `dlomimic.remote.bench`.
"""
from __future__ import annotations

from .core import core_figures
from .execution import DEFAULT_DEMO, ensure_demo, execution_figures, execution_profile, measure_throughput
from .recording import recording_figures
from .robot import robot_figures
from .simulation import render_figures, sim_figures, teleop_figures

__all__ = ["BENCHMARKS", "DEFAULT_DEMO", "core_figures", "recording_figures", "render_figures", "sim_figures",
           "execution_figures", "execution_profile", "ensure_demo", "teleop_figures", "robot_figures",
           "measure_throughput"]

#: `dlomimic bench <name>`: name -> function() -> figures (execution_figures takes its options).
BENCHMARKS = {"core": core_figures, "recording": recording_figures, "render": render_figures,
              "sim": sim_figures, "execution": execution_figures, "teleop": teleop_figures,
              "robot": robot_figures}
