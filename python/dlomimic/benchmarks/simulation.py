"""`dlomimic bench render|sim|teleop`: the simulator's costs: offscreen RGB-D frames and marker
detection, the 1 kHz control cycle against the bare physics step, and the teleoperation loop."""
from __future__ import annotations

import time


def render_figures(frames: int = 20) -> dict:
    """Offscreen RGB-D rendering of the default scene's head camera (OSMesa, software) and marker
    detection on it: milliseconds per frame, the first frame (GL context creation) apart."""

    import numpy as np

    from ..perception import detection
    from ..simulation.simulator import Simulator

    simulator = Simulator()
    params = simulator.params
    start = time.perf_counter()
    simulator.render_rgbd("head")
    first_s = time.perf_counter() - start
    times = []
    for i in range(frames):
        start = time.perf_counter()
        frame = simulator.render_rgbd("head", depth_noise=0.002, seed=i)
        times.append(time.perf_counter() - start)
    detect = []
    for i, marker in enumerate(params.markers):
        start = time.perf_counter()
        try:
            detection.detect_marker(frame, marker.color_a, marker.color_b, params.tube_radius + 0.002,
                                    tube_radius=params.tube_radius)
        except detection.MarkerNotFound:
            pass
        detect.append(time.perf_counter() - start)
    return {
        "image": f"{frame.width}x{frame.height}",
        "rgbd_frame_ms_median": 1e3 * float(np.median(times)),
        "rgbd_frame_ms_min": 1e3 * min(times),
        "first_frame_with_context_ms": 1e3 * first_s,
        "detect_marker_ms_median": 1e3 * float(np.median(detect)),
    }


def sim_figures(steps: int = 3000, frames: int = 5) -> dict:
    """The simulated robot against the bare physics of the default scene, both in C++ loops
    (dlomimic.simulation.time_sim_robot): bare mj_step, the full 1 kHz control cycle (IK for both arms,
    servo targets, the physics step with gravity compensation, kinematics refresh, sensing, safety
    check), the overhead ratio (target <= 10 %) and the real-time factor; plus the render time per
    RGB-D frame of the head camera if the renderer is built."""

    import numpy as np

    from ..simulation import simulator as sim

    simulator = sim.Simulator()
    timing = sim._sim.time_sim_robot(simulator, steps)
    period_us = 1e6 * simulator.timestep
    figures = {
        "bare_mj_step_us": timing["bare_step_us"],
        "control_cycle_us": timing["control_cycle_us"],
        "control_overhead": timing["control_cycle_us"] / timing["bare_step_us"] - 1.0,
        "target_overhead_at_most_10pct": bool(timing["control_cycle_us"] <= 1.1 * timing["bare_step_us"]),
        "ik_us_per_arm": timing["ik_us"],
        "refresh_and_sense_us": timing["refresh_sense_us"],
        "real_time_factor": period_us / timing["control_cycle_us"],
        "contacts": timing["contacts"],
        "steps": timing["steps"],
    }
    if hasattr(sim.Simulator, "render_rgbd"):
        simulator.render_rgbd("head")  # GL context creation apart
        times = []
        for _ in range(frames):
            start = time.perf_counter()
            simulator.render_rgbd("head")
            times.append(time.perf_counter() - start)
        figures["rgbd_frame_ms_median"] = 1e3 * float(np.median(times))
    else:
        figures["rgbd_frame_ms_median"] = "skipped: no renderer in dlomimic.simulation"
    return figures


def teleop_figures(steps: int = 3000) -> dict:
    """The teleoperation loop (TeleopSession: two hand models, two bilateral couplings, SimRobot,
    recording, C++ 1 kHz) against the bare physics of the same scene (Simulator.step), and the
    bilateral coupling step alone through one Python call."""

    import numpy as np

    from .._core import BilateralCoupling
    from ..simulation import simulator as sim

    bare = sim.Simulator()
    start = time.perf_counter()
    bare.step(steps)
    bare_us = 1e6 * (time.perf_counter() - start) / steps
    simulator = sim.Simulator()
    session = sim.TeleopSession(simulator)
    target = np.asarray(session.pose("right"))
    target[:3] += [0.05, 0.0, 0.05]
    session.move_to("right", target, steps / 2000.0)
    start = time.perf_counter()
    done = 0
    while done < steps:
        done += len(session.run(min(1000, steps - done))["t"])
    teleop_us = 1e6 * (time.perf_counter() - start) / steps
    coupling = BilateralCoupling()
    f = np.zeros(6)
    start = time.perf_counter()
    for _ in range(10000):
        coupling.step(f, f, 0.001)
    python_step_us = 1e6 * (time.perf_counter() - start) / 10000
    return {
        "bare_mj_step_us": bare_us,
        "teleop_us_per_cycle": teleop_us,
        "teleop_over_bare_physics": teleop_us / bare_us,
        "teleop_real_time_factor": 1e6 / teleop_us / 1e3,
        "coupling_step_python_call_us": python_step_us,
    }
