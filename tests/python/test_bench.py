import json
import subprocess
import sys

import numpy as np

import dlomimic
from dlomimic.benchmarks import core_figures
from dlomimic.benchmarks.numpy_baseline import NumpyHapticPrimitive


def test_the_numpy_baseline_of_the_benchmark_is_the_same_maths_as_the_core():
    T = 300
    t = np.arange(T) * 0.001
    poses = np.column_stack([0.5 + 0.05 * np.cos(t), 0.05 * np.sin(t), 0.3 + 0.1 * t,
                             np.cos(0.5 * t), np.zeros(T), np.sin(0.5 * t), np.zeros(T)])
    wrenches = np.random.default_rng(10).normal(size=(T, 6))
    params = dlomimic.AdmittanceParams.paper("high")
    cpp = dlomimic.HapticPrimitive(dlomimic.core.Trajectory(poses, wrenches, 0.001), params,
                                   dlomimic.TimeWarp())
    ref = NumpyHapticPrimitive(poses, wrenches, params)
    start = poses[0] + np.array([0.01, -0.02, 0.0, 0, 0, 0, 0])
    cpp.reset(start)
    ref.reset(start)
    for wrench in np.random.default_rng(11).normal(scale=4.0, size=(200, 6)):
        got, expected = cpp.step(wrench, 0.001), ref.step(wrench, 0.001)
        np.testing.assert_allclose(got[:3], expected[:3], atol=1e-10)
        assert np.allclose(got[3:], expected[3:], atol=1e-10) or np.allclose(got[3:], -expected[3:], atol=1e-10)
        assert abs(cpp.tau - ref.tau) < 1e-9


def test_core_figures_are_positive_and_report_the_steps_asked_for():
    # Speed is not asserted here (the benchmark prints it); the figures exist and are measurements.
    figures = core_figures(n_cpp=2000, n_python=200, n_numpy=20)
    for key in ("cpp_loop_ns_per_step", "python_call_ns_per_step", "numpy_ns_per_step"):
        assert np.isfinite(figures[key]) and figures[key] > 0
    assert figures["steps"] == {"cpp": 2000, "python": 200, "numpy": 20}


def test_bench_core_command_prints_json():
    out = subprocess.run([sys.executable, "-m", "dlomimic.cli", "bench", "core", "--json"],
                         capture_output=True, text=True, check=True, timeout=300).stdout
    figures = json.loads(out)
    assert {"cpp_loop_ns_per_step", "python_call_ns_per_step", "numpy_ns_per_step"} <= set(figures)
