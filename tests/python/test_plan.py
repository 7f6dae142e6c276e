"""dlomimic.extract_plan and `dlomimic plan` on a synthetic demonstration of the paper's task."""
from __future__ import annotations

import importlib.util
import json
from pathlib import Path

import numpy as np
import pytest

import dlomimic
from dlomimic import cli

from figure_data import assert_written, spy_on_figures

_spec = importlib.util.spec_from_file_location("seg_tests", Path(__file__).with_name("test_segmentation.py"))
seg_tests = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(seg_tests)

DT = 0.002


def quaternions(n, phase):
    angle = 0.3 * np.sin(np.linspace(0, 6, n) + phase)
    return np.column_stack([np.cos(angle / 2), np.zeros(n), np.zeros(n), np.sin(angle / 2)])


@pytest.fixture(scope="module")
def demo():
    (t, y_l, y_r, p_l, p_r), _ = seg_tests.synthetic(seg_tests.paper_events(), 121.0, dt=DT)
    n = t.shape[0]
    rng = np.random.default_rng(0)

    def arm(y, p, phase):
        return {"pose": np.column_stack([p, quaternions(n, phase)]), "wrench": rng.standard_normal((n, 6)),
                "gripper": np.where(y > 0, 0.04, 0.08), "gripper_command": np.where(y > 0, 40.0, 0.0),
                "grasp_point": y, "joint_positions": rng.standard_normal((n, 7))}

    base = np.tile([0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0], (n, 1))
    return dlomimic.Demonstration.from_arrays(t, arm(y_l, p_l, 0.0), arm(y_r, p_r, 1.0), base, base,
                                              {"name": "synthetic"}, rate_hz=1.0 / DT)


def test_plan_has_the_papers_states_and_each_arms_primitives(demo):
    plan = dlomimic.extract_plan(demo)
    assert plan.states() == ["I_l I_r", "G_l I_r", "S_l G_r", "I_l M_r", "I_l I_r", "I_l G_r", "G_l S_r",
                             "S_l G_r", "I_l M_r", "I_l I_r"]
    assert "".join(s.primitive for s in plan.left) == "IGSIGSI"
    assert "".join(s.primitive for s in plan.right) == "IGMIGSGMI"
    for steps in (plan.left, plan.right):
        assert steps[0].start == demo.t[0] and steps[-1].end == demo.t[-1]
        for a, b in zip(steps, steps[1:]):
            assert a.end == b.start and a.end_index == b.start_index


def test_manipulate_steps_carry_the_demonstrated_chunk(demo):
    plan = dlomimic.extract_plan(demo)
    manipulations = [s for s in plan.right if s.primitive == "M"]
    assert [round(s.start) for s in manipulations] == [30, 88]
    for step in manipulations:
        k0, k1 = step.start_index, step.end_index
        assert demo.t[k0] == step.start and demo.t[k1] == step.end
        ref = step.reference
        assert isinstance(ref, dlomimic.core.Trajectory) and len(ref) == k1 - k0 + 1
        assert ref.dt == pytest.approx(DT)
        np.testing.assert_array_equal(ref.wrenches, demo.right.wrench[k0:k1 + 1])
        np.testing.assert_allclose(ref.poses, demo.right.pose[k0:k1 + 1], atol=1e-12)


def test_grasp_support_and_idle_steps_carry_their_set_points(demo):
    plan = dlomimic.extract_plan(demo)
    grasps = [s for s in plan.left if s.primitive == "G"]
    # The left closes at 10 s and 65 s; its second G lasts through the hand-over until 72 s.
    assert [round(demo.t[g.close_index]) for g in grasps] == [10, 65]
    assert [round(g.end) for g in grasps] == [10, 72]
    for g in grasps:
        assert g.grasp_point == 0.3  # the synthetic left grasp point
        np.testing.assert_array_equal(g.grasp_pose, demo.left.pose[g.close_index])
        assert demo.left.grasp_point[g.close_index] == 0.3 and demo.left.grasp_point[g.close_index - 1] == 0.0
    right_grasps = [s for s in plan.right if s.primitive == "G"]
    assert all(g.grasp_point == pytest.approx(0.7) for g in right_grasps)
    support = next(s for s in plan.left if s.primitive == "S")
    np.testing.assert_array_equal(support.setpoint, demo.left.pose[support.start_index])
    idle = plan.right[0]
    np.testing.assert_array_equal(idle.setpoint, demo.right.pose[idle.end_index])


def test_plan_command_prints_json_and_draws_fig6(demo, tmp_path, capsys, monkeypatch):
    path = tmp_path / "demo.h5"
    demo.save(path)
    png = tmp_path / "fig6.png"
    drawn = spy_on_figures(monkeypatch)
    assert cli.main(["plan", str(path), "--json", "--plot", str(png)]) == 0
    segments = json.loads(capsys.readouterr().out)
    expected = dlomimic.extract_plan(demo).segments
    assert segments == [{"start": s.start, "end": s.end, "left": s.left, "right": s.right} for s in expected]
    # The file is Fig. 6 of this demonstration: its grasp points, and the states it printed.
    (figure,) = drawn["plot_plan"]
    assert_written(figure, png, dpi=100)
    top, bottom = figure.axes
    for line, arm in zip(top.get_lines(), ("left", "right")):
        np.testing.assert_array_equal(line.get_ydata(), demo.arm(arm).grasp_point)
    for line, arm in zip(bottom.get_lines(), ("left", "right")):
        np.testing.assert_array_equal(line.get_xdata(), [s["start"] for s in segments] + [segments[-1]["end"]])
        assert len(line.get_ydata()) == len(segments) + 1
    assert cli.main(["plan", str(path)]) == 0
    text = capsys.readouterr().out
    assert "10 segments" in text and "S_l G_r" in text


def test_plan_command_reports_an_inadmissible_demonstration(tmp_path):
    (t, y_l, y_r, p_l, p_r), _ = seg_tests.synthetic(
        [(10.0, 0, True), (12.0, 1, True), (20.0, 0, False), (20.05, 1, False)], 30.0, dt=DT)
    n = t.shape[0]
    pose = lambda p: np.column_stack([p, np.tile([1.0, 0, 0, 0], (n, 1))])  # noqa: E731
    arm = lambda y, p: {"pose": pose(p), "wrench": np.zeros((n, 6)), "gripper": np.zeros(n),  # noqa: E731
                        "gripper_command": np.zeros(n), "grasp_point": y, "joint_positions": np.zeros((n, 7))}
    demo = dlomimic.Demonstration.from_arrays(t, arm(y_l, p_l), arm(y_r, p_r), pose(p_l), pose(p_l), {},
                                              rate_hz=1.0 / DT)
    with pytest.raises(dlomimic.ParameterError, match=r"transition \(S_l G_r\) -> \(I_l I_r\) at t = 20.050 s"):
        dlomimic.extract_plan(demo)


def test_plan_and_steps_have_short_reprs_and_full_dicts(demo):
    plan = dlomimic.extract_plan(demo)
    text = repr(plan)
    states = ", ".join(f"{s.left}_l {s.right}_r" for s in plan.segments)
    left = " ".join(s.primitive for s in plan.left)
    right = " ".join(s.primitive for s in plan.right)
    assert text == (f"Plan({len(plan.segments)} states, {plan.segments[0].start:.3f}-{plan.segments[-1].end:.3f} s: "
                    f"{states}; left {left}; right {right})")
    assert str(plan) == text and len(text) < 400
    manipulate = next(s for s in plan.right if s.primitive == "M")
    assert repr(manipulate) == (f"PlanStep(M, {manipulate.start:.3f}-{manipulate.end:.3f} s, samples "
                                f"{manipulate.start_index}-{manipulate.end_index}, reference {len(manipulate.reference)} samples)")
    grasp = next(s for s in plan.left if s.primitive == "G")
    assert repr(grasp).endswith(f", grasp point {grasp.grasp_point:.3f} m)")
    full = plan.to_dict()
    assert json.loads(json.dumps(full)) == full and len(full["left"]) == len(plan.left)
