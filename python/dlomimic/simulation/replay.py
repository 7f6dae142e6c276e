"""Open-loop replay of a demonstration on the simulated robot (the baseline `dlomimic replay`):
the recorded poses and gripper commands are commanded as they were recorded, in the recorded scene,
and the replayed poses are compared with the recording."""
from __future__ import annotations

import json
import math
import os

import numpy as np

__all__ = ["replay_demonstration"]


def replay_demonstration(path, progress=None, seconds: float | None = None, demo=None) -> dict:
    """Replays `path` (or `demo`, the Demonstration already loaded from it) open loop: the first
    `seconds` of it (default all), one recorded sample per simulator step, in blocks of one second
    of samples; `progress(t)` is called after each block with the replayed time [s].

    Returns {'path', 'duration' [s], 'constraints' [bool, bool] (the simulator's status at the end),
    'deviation': {arm: {'mean', 'max'}} (replayed against recorded position [m]), 'fault' (the
    safety stop or physics error that ended the replay early, "" if none)}.
    The sample rate is the recording's own (`Demonstration.rate_hz`); it must be the rate of the
    scene's simulator (1 / timestep), else the replay would play faster or slower than recorded."""
    from .._core import Error, ParameterError
    from . import simulator as _sim
    from ..recording.demonstration import Demonstration

    demo = Demonstration.load(path) if demo is None else demo
    scene = _sim.SceneParams.from_dict(json.loads(demo.scene_json))
    simulator = _sim.Simulator(scene)
    rate = float(demo.rate_hz)
    if not math.isclose(rate * simulator.timestep, 1.0, rel_tol=1e-6):
        raise ParameterError(f"replay: the recording's rate {rate:g} Hz is not the simulator's "
                             f"{1.0 / simulator.timestep:g} Hz (timestep {simulator.timestep:g} s)")
    session = _sim.TeleopSession(simulator)
    if seconds is not None and not (math.isfinite(seconds) and seconds > 0):
        raise ParameterError(f"replay: seconds must be finite and > 0, got {seconds!r}")
    n = demo.n_samples if seconds is None else min(demo.n_samples, max(1, int(round(seconds * rate))))
    block_samples = max(1, int(round(rate)))
    replayed = {arm: np.empty((n, 7)) for arm in ("left", "right")}
    done, fault = 0, ""
    while done < n:
        stop = min(n, done + block_samples)
        try:
            block = session.replay(demo.left.pose[done:stop], demo.right.pose[done:stop],
                                   demo.left.gripper_command[done:stop],
                                   demo.right.gripper_command[done:stop])
        except Error as e:  # a safety stop or physics error ends the replay
            fault = str(e)
            break
        k = len(block["t"])
        for arm in replayed:
            replayed[arm][done:done + k] = block[f"{arm}/pose"]
        done += k
        if progress is not None:
            progress(done / rate)
    deviation = {}
    for arm in replayed:
        err = np.linalg.norm(replayed[arm][:done, :3] - demo.arm(arm).pose[:done, :3], axis=1)
        deviation[arm] = {"mean": float(err.mean()) if done else float("nan"),
                          "max": float(err.max()) if done else float("nan")}
    return {"path": os.fspath(path), "duration": done / rate,
            "constraints": [bool(v) for v in simulator.constraint_status()],
            "deviation": deviation, "fault": fault}
