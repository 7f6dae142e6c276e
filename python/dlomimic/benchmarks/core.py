"""`dlomimic bench core`: ns per HapticPrimitive step, in a C++ loop, through one Python call per
step and in NumPy (`numpy_baseline`, the same maths without the C++ core)."""
from __future__ import annotations

import time


def core_figures(n_cpp: int = 200_000, n_python: int = 20_000, n_numpy: int = 2_000) -> dict:
    """ns per HapticPrimitive.step: a C++ loop (GIL released), one Python call per step, and the
    same maths in NumPy (dlomimic.benchmarks.numpy_baseline); the primitive tracks a helix with a
    rotating end-effector under a constant 5 N / 0.2 Nm external wrench (so the gains do adapt)."""

    import numpy as np

    from .._core import AdmittanceParams, HapticPrimitive, TimeWarp, Trajectory, time_haptic_primitive_steps
    from .numpy_baseline import NumpyHapticPrimitive

    dt = 0.001
    T = int(1.2 * max(n_cpp, n_python, n_numpy)) + 2  # never finishes during the measurement
    t = np.arange(T) * dt
    half = 0.05 * t
    poses = np.column_stack([0.5 + 0.05 * np.cos(t), 0.05 * np.sin(t), 0.3 + 0.01 * t,
                             np.cos(half), np.zeros(T), np.zeros(T), np.sin(half)])
    wrenches = np.column_stack([np.zeros((T, 2)), np.full(T, -2.0), np.zeros((T, 3))])
    trajectory = Trajectory(poses, wrenches, dt)
    params = AdmittanceParams.paper("normal")
    wrench = np.array([0.0, 3.0, 4.0, 0.2, 0.0, 0.0])

    def primitive():
        return HapticPrimitive(trajectory, params, TimeWarp(), log_capacity=1)

    cpp_ns = time_haptic_primitive_steps(primitive(), wrench, dt, n_cpp) / n_cpp

    python_primitive = primitive()
    step = python_primitive.step
    start = time.perf_counter_ns()
    for _ in range(n_python):
        step(wrench, dt)
    python_ns = (time.perf_counter_ns() - start) / n_python

    numpy_primitive = NumpyHapticPrimitive(poses, wrenches, params)
    start = time.perf_counter_ns()
    for _ in range(n_numpy):
        numpy_primitive.step(wrench, dt)
    numpy_ns = (time.perf_counter_ns() - start) / n_numpy

    return {
        "cpp_loop_ns_per_step": float(cpp_ns),
        "python_call_ns_per_step": float(python_ns),
        "numpy_ns_per_step": float(numpy_ns),
        "python_call_over_cpp_loop": float(python_ns / cpp_ns),
        "numpy_over_cpp_loop": float(numpy_ns / cpp_ns),
        "numpy_over_python_call": float(numpy_ns / python_ns),
        "target_cpp_under_1us": bool(cpp_ns < 1000.0),
        "target_numpy_over_cpp_at_least_200x": bool(numpy_ns / cpp_ns >= 200.0),
        "steps": {"cpp": n_cpp, "python": n_python, "numpy": n_numpy},
    }
