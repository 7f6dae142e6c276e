"""The default scene in an interactive window, simulated in real time (`dlomimic view`).

The window is `dlomimic.simulation.Viewer` (C++, GLFW); this module only paces the loop: each frame it
steps the simulation by the wall-clock time elapsed (at most `MAX_LAG_S` of simulated time per frame,
so a slow machine runs slower than real time instead of falling ever further behind), renders, and
sleeps to the frame rate. The achieved real-time factor is printed at the end.
"""
from __future__ import annotations

import time
from typing import Optional

# Simulated time stepped per frame at most [s].
MAX_LAG_S = 0.1


def sleep_rest_of_frame(frame_start: float, frame_period: float) -> None:
    """Sleeps what is left of a frame that began at `frame_start` (time.perf_counter) [s]."""
    remaining = frame_period - (time.perf_counter() - frame_start)
    if remaining > 0:
        time.sleep(remaining)


def save_screenshot(pixels, path: str, command: str) -> None:
    """Writes the RGB `pixels` of a window (Viewer.read_pixels, None if the window closed first) to
    `path`; `command` names the caller in the errors."""
    import cv2

    if pixels is None:
        raise RuntimeError(f"{command}: the window was closed before the screenshot could be taken")
    if not cv2.imwrite(path, pixels[:, :, ::-1]):
        raise OSError(f"{command}: could not write the screenshot to {path!r}")


def view(
    seconds: Optional[float] = None,
    screenshot: Optional[str] = None,
    width: int = 1200,
    height: int = 800,
    camera: Optional[str] = None,
    fps: float = 60.0,
    simulator=None,
) -> dict:
    """Runs the window loop; returns {"sim_time_s", "wall_time_s", "real_time_factor", "frames"}."""
    from .._core import ParameterError
    from .simulator import Simulator, Viewer

    if seconds is not None and not seconds > 0:
        raise ParameterError(f"view: seconds must be > 0, got {seconds}")
    if not fps > 0:
        raise ParameterError(f"view: fps must be > 0, got {fps}")
    sim = simulator if simulator is not None else Simulator()
    viewer = Viewer(sim, width, height, "dlomimic: the tube-mounting testbed")
    if camera is not None:
        viewer.set_camera(camera)
    dt = sim.timestep
    frame_period = 1.0 / fps
    start = time.perf_counter()
    last = start
    sim_start = sim.time
    budget = sim.time  # simulated time the loop should have reached
    frames = 0
    pixels = None
    try:
        while viewer.is_open():
            now = time.perf_counter()
            if seconds is not None and now - start >= seconds:
                break
            if not viewer.paused:
                budget = max(budget + (now - last), sim.time)
                budget = min(budget, sim.time + MAX_LAG_S)
                steps = int((budget - sim.time) / dt + 0.5)
                if steps > 0:
                    sim.step(steps)
            last = now
            viewer.render()
            frames += 1
            sleep_rest_of_frame(now, frame_period)
        if screenshot and viewer.is_open():
            pixels = viewer.read_pixels()
    finally:
        wall = time.perf_counter() - start
        viewer.close()
    if screenshot:
        save_screenshot(pixels, screenshot, "view")
    simulated = sim.time - sim_start
    return {
        "sim_time_s": simulated,
        "wall_time_s": wall,
        "real_time_factor": simulated / wall if wall > 0 else 0.0,
        "frames": frames,
    }
