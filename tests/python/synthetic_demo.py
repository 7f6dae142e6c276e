"""A synthetic demonstration of the paper's task (the grasp sequence of test_segmentation.synthetic),
for tests that need a Demonstration file but no physics (plan extraction, notebooks, Fig. 6)."""
from __future__ import annotations

import importlib.util
from pathlib import Path

TESTS = Path(__file__).resolve().parent


def synthetic_demonstration(dt=0.002):
    """The paper's grasp sequence (test_segmentation.synthetic), as a Demonstration."""
    import numpy as np

    import dlomimic

    spec = importlib.util.spec_from_file_location("seg_tests", TESTS / "test_segmentation.py")
    seg_tests = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(seg_tests)
    (t, y_l, y_r, p_l, p_r), _ = seg_tests.synthetic(seg_tests.paper_events(), 121.0, dt=dt)
    n = t.shape[0]
    identity = np.tile([1.0, 0.0, 0.0, 0.0], (n, 1))

    def arm(y, p):
        return {"pose": np.column_stack([p, identity]), "wrench": np.zeros((n, 6)),
                "gripper": np.where(y > 0, 0.04, 0.08), "gripper_command": np.where(y > 0, 40.0, 0.0),
                "grasp_point": y, "joint_positions": np.zeros((n, 7))}

    base = np.tile([0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0], (n, 1))
    return dlomimic.Demonstration.from_arrays(t, arm(y_l, p_l), arm(y_r, p_r), base, base, {"name": "synthetic"},
                                              rate_hz=1.0 / dt)
