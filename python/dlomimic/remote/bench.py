"""`dlomimic bench remote`: the robot in another process against the robot in this one and the
machine's own jitter, in one run (docs/robots.md, "Measured").

Side by side, with the client pinned to one core and the server (`dlomimic robot serve`) to the
other (`taskset`):

- the machine: a sleep loop in its own process (0.5 ms sleeps) for the whole run: the gaps between
  its wake-ups (p50, p99, p99.9, max) and every gap over 1 ms (a pause of the machine);
- lockstep: the plan on the remote robot as fast as it goes (no pacing): the round trip per
  cycle, the server's own step and the transport (round trip - server step), and the client's
  own compute per cycle (state received to command sent: the runner's primitives, recording and
  checks), all p50 / p99 / max. "transport" is everything of the round trip but the robot's step:
  ZeroMQ both ways, and the server's own handling of the message (pyzmq, the header);
- real time: the same plan paced at 1 kHz on the in-process SimRobot and on the remote robot:
  cycles, overruns, p99 and max cycle (run_plan's pacer), the remote's round trip again, and each
  late cycle attributed to the part that took longest beyond its median: the client's compute,
  the server's step or the transport; or to a pause of the machine when the sleep loop saw one
  over 1 ms that overlaps it.

A late cycle is one whose reply came more than `LATE` after one period past the previous reply;
the pacer's own overrun count is printed beside it.
"""
from __future__ import annotations

import logging
import os
import subprocess
import sys
import tempfile
import time
from contextlib import contextmanager
from pathlib import Path

import numpy as np

log = logging.getLogger(__name__)

#: A pause of the machine: a gap of the sleep loop over this [s].
PAUSE = 0.001
#: A late cycle: its reply more than this after one period past the previous reply [s].
LATE = 0.0002

_SLEEP_LOOP = """
import sys, time
import numpy as np
out, sleep = sys.argv[1], float(sys.argv[2])
stamps = []
last = time.monotonic()
try:
    while True:
        time.sleep(sleep)
        stamps.append(time.monotonic())
except KeyboardInterrupt:
    np.save(out, np.asarray(stamps))
"""


def _quantiles(values, prefix: str, scale: float = 1e6, unit: str = "us") -> dict:
    values = np.asarray(values, float)
    if values.size == 0:
        return {}
    return {f"{prefix}_p50_{unit}": float(np.percentile(values, 50) * scale),
            f"{prefix}_p99_{unit}": float(np.percentile(values, 99) * scale),
            f"{prefix}_max_{unit}": float(values.max() * scale)}


@contextmanager
def _sleep_loop(folder: Path, sleep: float = 0.0005):
    """The machine's witness: a sleep loop in its own process; yields a dict filled on exit with
    its wake-up times."""
    out = folder / "sleep_loop.npy"
    process = subprocess.Popen([sys.executable, "-c", _SLEEP_LOOP, str(out), str(sleep)])
    result: dict = {}
    try:
        time.sleep(0.2)
        yield result
    finally:
        process.send_signal(2)
        process.wait(30)
        result["stamps"] = np.load(out) if out.exists() else np.zeros(0)


@contextmanager
def _pinned(cpu: int | None):
    if cpu is None or not hasattr(os, "sched_setaffinity"):
        yield
        return
    before = os.sched_getaffinity(0)
    os.sched_setaffinity(0, {cpu})
    try:
        yield
    finally:
        os.sched_setaffinity(0, before)


def _plan_and_params(demo_path):
    """The plan the bench runs, its TaskRunnerParams, the scene and its demonstration file: the
    whole task of `demo_path`, or (None) the grasp-and-lift plan on the default scene."""
    from ..simulation import simulator as sim
    from ..recording.demonstration import Demonstration
    from ..plan import extract_plan
    from ..execution.task_plan import to_task_plan
    from .simulation import client_params, scene_demonstration

    if demo_path is not None:
        demo = Demonstration.load(demo_path)
        scene = sim.SceneParams.from_dict(demo.scene)
        return to_task_plan(extract_plan(demo)), client_params(demo), scene, str(demo_path), None
    scene = sim.SceneParams()
    simulator = sim.Simulator(scene)
    simulator.reset()
    plan = sim.grasp_and_lift_plan(simulator)
    folder = tempfile.mkdtemp(prefix="dlomimic-bench-remote-")
    path = Path(folder) / "scene.h5"
    demo = scene_demonstration(path, scene)
    return plan, client_params(demo), scene, str(path), folder


class _Server:
    def __init__(self, demo_path: str, cpu: int | None):
        command = [sys.executable, "-m", "dlomimic", "robot", "serve", "--demo", demo_path, "--address",
                   "tcp://127.0.0.1:*", "--no-perturbation", "--hold-timeout", "5"]
        if cpu is not None:
            command = ["taskset", "-c", str(cpu), *command]
        self.process = subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True)
        line = self.process.stdout.readline()
        if " at tcp://" not in line:
            self.process.kill()
            raise RuntimeError(f"dlomimic robot serve did not start: {line!r}")
        self.address = line.split(" at ", 1)[1].split(" ", 1)[0]

    def stop(self):
        self.process.terminate()
        self.process.wait(30)
        self.process.stdout.close()


def _remote_run(address, plan, params, scene, realtime: bool, trace_cycles: int):
    from ..perception import VisionLocator
    from ..execution.session import SessionOptions, run_plan
    from . import RemoteCamera, RemoteRobot

    robot = RemoteRobot(address, timeout_s=5.0, trace_cycles=trace_cycles)
    camera = RemoteCamera(address)
    looks: list[tuple[float, float]] = []
    locator = _TimedLocator(VisionLocator(camera, scene.markers, tube_radius=scene.tube_radius), looks)
    result = run_plan(plan, robot, locator, params=params, options=SessionOptions(realtime=realtime),
                      judge=robot.constraint_status, scene=scene)
    robot.hold()
    camera.close()
    return result, robot.trace(), looks


class _TimedLocator:
    """A locator that records when each look began and ended (time.monotonic())."""

    def __init__(self, inner, looks):
        self.inner, self.looks = inner, looks
        self.name = getattr(inner, "name", "vision")

    def locate(self, arm, spec):
        start = time.monotonic()
        try:
            return self.inner.locate(arm, spec)
        finally:
            self.looks.append((start, time.monotonic()))

    @property
    def last_axis(self):
        return getattr(self.inner, "last_axis", None)

    @property
    def last_timing(self):
        return getattr(self.inner, "last_timing", None)


def _lockstep_figures(trace: np.ndarray, looks) -> dict:
    call, sent, received, server = trace.T
    rtt = received - sent
    compute = call[1:] - received[:-1]  # state received -> the next command sent (no pacing here)
    compute = compute[~_spans_a_look(received[:-1], call[1:], looks)]
    return {"cycles": int(trace.shape[0]),
            **_quantiles(rtt, "round_trip"), **_quantiles(server, "server_step"),
            **_quantiles(rtt - server, "transport"), **_quantiles(compute, "client_compute"),
            **_quantiles(sent - call, "client_send")}


def _spans_a_look(start, end, looks) -> np.ndarray:
    inside = np.zeros(start.shape, bool)
    for a, b in looks:
        inside |= (start <= b) & (end >= a)
    return inside


def _pauses(stamps: np.ndarray) -> np.ndarray:
    """(n, 2) the sleep loop's gaps over PAUSE: (start, end) [s]."""
    if stamps.size < 2:
        return np.zeros((0, 2))
    gaps = np.diff(stamps)
    i = np.flatnonzero(gaps > PAUSE)
    return np.column_stack([stamps[i], stamps[i + 1]])


def _attribute(trace: np.ndarray, period: float, pauses: np.ndarray, looks, compute_median: float) -> dict:
    """Late cycles of a paced remote run and what made each late."""
    call, sent, received, server = trace.T
    span = np.diff(received)
    gap = call[1:] - received[:-1]  # post-processing + the pacer's sleep + the next cycle's compute
    rtt = (received - sent)[1:]
    srv = server[1:]
    transport = rtt - srv
    late = (span > period + LATE) & ~_spans_a_look(received[:-1], received[1:], looks)
    causes = {"client_compute": 0, "server_step": 0, "transport": 0, "machine_pause": 0}
    worst = {}
    med_srv, med_tr = float(np.median(srv)), float(np.median(transport))
    for k in np.flatnonzero(late):
        a, b = received[k], received[k + 1]
        if pauses.size and np.any((pauses[:, 0] < b) & (pauses[:, 1] > a)):
            cause = "machine_pause"
        else:
            # the client's compute only counts where the pacer did not sleep: its part of the gap
            # beyond what the client computes in a lockstep cycle
            excess = {"client_compute": gap[k] - compute_median - max(0.0, period - rtt[k] - compute_median),
                      "server_step": srv[k] - med_srv, "transport": transport[k] - med_tr}
            cause = max(excess, key=excess.get)
        causes[cause] += 1
        worst[cause] = max(worst.get(cause, 0.0), float(span[k] - period))
    out = {"late_cycles": int(late.sum())}
    for cause, n in causes.items():
        out[f"late_{cause}"] = n
        if cause in worst:
            out[f"late_{cause}_worst_ms"] = 1e3 * worst[cause]
    return out


def _pacing(result) -> dict:
    pacing = result.pacing or {}
    return {"reason": result.reason.name, "constraint_1": result.constraint_1, "constraint_2": result.constraint_2,
            "robot_time_s": result.time_s, "wall_s": result.wall_time_s, "cycles": pacing.get("cycles"),
            "overruns": pacing.get("overruns"), "p99_cycle_us": 1e6 * pacing.get("p99_cycle_s", float("nan")),
            "max_cycle_ms": 1e3 * pacing.get("max_cycle_s", float("nan")),
            "max_overrun_ms": 1e3 * pacing.get("max_overrun_s", float("nan"))}


def remote_figures(demo: str | None = None, client_cpu: int | None = 0, server_cpu: int | None = 1) -> dict:
    """The figures of the module docstring, for `demo`'s whole task or (None) the grasp and lift.
    client_cpu / server_cpu: the cores (None: not pinned)."""
    from ..simulation import simulator as sim
    from ..perception import VisionLocator
    from ..execution.session import SessionOptions, run_plan

    if client_cpu is not None and os.cpu_count() is not None and max(client_cpu, server_cpu or 0) >= os.cpu_count():
        client_cpu = server_cpu = None  # a one-core machine: nothing to pin apart
    plan, params, scene, demo_path, folder = _plan_and_params(demo)
    figures: dict = {"plan": "grasp and lift" if demo is None else str(demo), "client_cpu": client_cpu,
                     "server_cpu": server_cpu}
    with tempfile.TemporaryDirectory(prefix="dlomimic-bench-remote-") as tmp, _pinned(client_cpu):
        with _sleep_loop(Path(tmp)) as witness:
            t0 = time.monotonic()
            # in process, real time
            simulator = sim.Simulator(scene)
            simulator.reset()
            camera = sim.SimCamera(simulator)
            local = run_plan(plan, sim.SimRobot(simulator, testbed_noise=0.0), VisionLocator(
                camera, scene.markers, tube_radius=scene.tube_radius), params=params,
                options=SessionOptions(realtime=True), judge=simulator.constraint_status, scene=scene)
            del camera, simulator
            server = _Server(demo_path, server_cpu)
            try:
                fast, fast_trace, fast_looks = _remote_run(server.address, plan, params, scene, False, 1 << 20)
            finally:
                server.stop()
            server = _Server(demo_path, server_cpu)
            try:
                paced, paced_trace, paced_looks = _remote_run(server.address, plan, params, scene, True, 1 << 20)
            finally:
                server.stop()
            t1 = time.monotonic()
    stamps = witness["stamps"]
    stamps = stamps[(stamps >= t0) & (stamps <= t1)]
    gaps = np.diff(stamps) if stamps.size > 1 else np.zeros(0)
    figures["machine"] = {"sleep_s": 0.0005, "wakeups": int(stamps.size),
                          **_quantiles(gaps - 0.0005, "late_wakeup"),
                          "late_wakeup_p99.9_us": float(np.percentile(gaps - 0.0005, 99.9) * 1e6) if gaps.size else None,
                          "pauses_over_1ms": int((gaps > PAUSE).sum()), "pauses_over_10ms": int((gaps > 0.01).sum())}
    lockstep = _lockstep_figures(fast_trace, fast_looks)
    figures["remote_lockstep"] = {"reason": fast.reason.name, "constraint_1": fast.constraint_1, "constraint_2": fast.constraint_2,
                                  "wall_s": fast.wall_time_s, **lockstep}
    figures["in_process_realtime"] = _pacing(local)
    period = 0.001
    compute_median = lockstep.get("client_compute_p50_us", 0.0) * 1e-6
    figures["remote_realtime"] = {**_pacing(paced), **_quantiles(paced_trace[:, 2] - paced_trace[:, 1], "round_trip"),
                                  **_attribute(paced_trace, period, _pauses(stamps), paced_looks, compute_median)}
    if folder is not None:
        import shutil

        shutil.rmtree(folder, ignore_errors=True)
    return figures
