"""Recording the simulator's state for re-rendering (`sim_state/`, docs/demonstration_format.md).

Every simulated recording (`dlomimic demo record`, `dlomimic teleop --out`, `run_plan(record=...)`
on a `SimRobot`, so `dlomimic execute --record`) keeps, besides its 1 kHz streams, the
simulator's generalized positions and base offset at `STATE_RATE_HZ` (25 Hz): enough for
`dlomimic.simulation.render` to rebuild the picture at any recorded moment. The sampling is done in C++ by the
simulator's `StateLog` (sim/state_log.hpp) at every physics step, into preallocated storage; the
recorder drains it between its blocks, where it already hands the 1 kHz block to the writer.
"""
from __future__ import annotations

import math
import warnings

from .._core import sim as _sim
from ..execution.hooks import SessionHook

__all__ = ["STATE_RATE_HZ", "start_state_log", "drain_state_log", "SimulatorStateLog"]

#: Sampling rate of the recorded simulator state [Hz] (the C++ StateLog's default: every 40th
#: 1 ms physics step, a video frame rate).
STATE_RATE_HZ: float = float(_sim.STATE_LOG_RATE_HZ)


def start_state_log(simulator, drain_interval: float) -> dict:
    """Starts `simulator`'s state log with room for `drain_interval` [s] of simulated time (the
    longest the recorder runs between two `drain_state_log` calls) and returns the
    `DemonstrationWriter` keywords of its `sim_state/` group."""
    simulator.start_state_log(STATE_RATE_HZ, int(math.ceil(drain_interval * STATE_RATE_HZ)) + 2)
    return {"sim_state_nq": simulator.nq, "sim_state_rate_hz": STATE_RATE_HZ}


def drain_state_log(simulator, writer) -> None:
    """Moves the samples logged since the last call into `writer` (DemonstrationWriter.append_sim_state)."""
    log = simulator.take_state_log()
    if log is None:
        return
    if log["dropped"]:  # one warning per file: the default filter shows a repeated text once
        warnings.warn(f"{writer.path}: the simulator state log overflowed and lost samples of sim_state/ "
                      f"(drained too rarely)", RuntimeWarning, stacklevel=2)
    writer.append_sim_state(log["t"], log["qpos"], log["base_offset"])


class SimulatorStateLog(SessionHook):
    """The simulated robot's hook of a `run_plan` session (`dlomimic.execution.session.SessionHook`): a
    recorded session also keeps the simulator's state (`sim_state/`), drained with every block
    and stopped when the session ends."""

    def __init__(self, simulator):
        self.simulator = simulator
        self.active = False

    def recording_started(self, chunk_cycles: int) -> dict:
        # The runner returns at least every chunk_cycles cycles (or when its block is full): the
        # state log holds that much simulated time.
        self.active = True
        return start_state_log(self.simulator, chunk_cycles * self.simulator.timestep)

    def block_written(self, writer) -> None:
        if self.active:
            drain_state_log(self.simulator, writer)

    def session_ended(self) -> None:
        if self.active:
            self.simulator.stop_state_log()
            self.active = False
