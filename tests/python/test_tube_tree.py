"""The tube's kinematic tree (SceneParams.tube_root_segment) changes the cost of a step, not the
physics: the same scripted motion, a grasp and lift, then pressing the tube onto a wall top and
sliding it across towards the gap, gives the same tube centreline for the tree rooted at the end
(the tree before 2026-12-14) and the one rooted at the middle segment (the default)."""
import numpy as np
import pytest

import dlomimic
from dlomimic.simulation import simulator as sim
from dlomimic.perception import OracleLocator

#: The equivalence bound of the throughput issue [m].
CENTERLINE_TOLERANCE = 0.002


def _move(robot, arm, target, seconds):
    """Minimum-jerk straight line from the current pose to `target` (7,), one command per cycle."""
    start = np.asarray(robot.state(arm).pose, float)
    n = int(seconds * 1000)
    for k in range(1, n + 1):
        a = k / n
        s = a ** 3 * (10 - 15 * a + 6 * a * a)
        robot.command_pose(arm, np.r_[start[:3] + s * (target[:3] - start[:3]), target[3:]])
        robot.step()


def scripted_motion(root: int) -> list[np.ndarray]:
    """The left hand grasps the tube at arc length 0.875 m, lifts it 20 cm, lays it onto the top
    of wall a of constraint 2 (pressing 3 mm) and slides it across towards the gap. Returns the
    centreline (base frame) after the grasp, the lift, the press and the slide."""
    simulator = sim.Simulator(sim.SceneParams(tube_root_segment=root))
    robot = sim.SimRobot(simulator)
    arm, p = "left", simulator.params
    spec = dlomimic.core.GraspSpec(grasp_pose=np.asarray(robot.state(arm).pose, float), arc_length=0.875)
    grasp = OracleLocator(simulator).locate(arm, spec)
    centerlines = []
    _move(robot, arm, grasp + np.r_[0, 0, 0.07, 0, 0, 0, 0], 1.5)
    _move(robot, arm, grasp, 1.0)
    robot.command_gripper(arm, 100.0)
    robot.run(600)
    centerlines.append(simulator.tube_centerline("base"))
    lift = grasp + np.r_[0, 0, 0.20, 0, 0, 0, 0]
    _move(robot, arm, lift, 1.5)
    robot.run(300)
    centerlines.append(simulator.tube_centerline("base"))
    c2 = simulator.constraint_pose(1, "base")
    wall_a = -0.5 * (p.wall_gap + p.wall_thickness)  # the wall's centre line, constraint frame x
    over = lift.copy()
    over[:2] = c2[0] + wall_a, c2[1] + 0.12
    _move(robot, arm, over, 2.0)
    press = over.copy()
    press[2] = c2[2] + p.wall_height + 0.036  # the hand is 2 cm above the axis: tube 3 mm into the top
    _move(robot, arm, press, 1.5)
    centerlines.append(simulator.tube_centerline("base"))
    slide = press.copy()
    slide[0] = c2[0]
    _move(robot, arm, slide, 2.5)
    robot.run(500)
    centerlines.append(simulator.tube_centerline("base"))
    return centerlines


def test_the_middle_rooted_tree_moves_the_tube_like_the_end_rooted_one():
    old, new = scripted_motion(0), scripted_motion(-1)
    for stage, a, b in zip(("grasp", "lift", "press", "slide"), old, new):
        deviation = np.linalg.norm(a - b, axis=1).max()
        assert deviation < CENTERLINE_TOLERANCE, f"{stage}: centrelines differ by {1e3 * deviation:.2f} mm"
    # The motion did what it says: lifted, then the tube lay on the wall top.
    assert old[1][:, 2].max() > old[0][:, 2].max() + 0.15
    assert abs(old[2][:, 2].max() - old[3][:, 2].max()) < 0.02


def test_the_tree_is_rooted_where_the_parameters_say():
    for root, expected in ((0, 0), (7, 7), (-1, 12)):
        p = sim.SceneParams(tube_root_segment=root)
        xml = sim.generate_mjcf(p)
        # The free joint belongs to the body opened last before it.
        before = xml[:xml.index('<freejoint name="tube/root"/>')]
        assert before[before.rindex('<body name="'):].startswith(f'<body name="tube/seg{expected}" ')
        s = sim.Simulator(p)
        # Every segment frame sits at its start on the straight tube, whatever the tree.
        c = s.tube_centerline("world")
        np.testing.assert_allclose(np.diff(c[:, 1]), p.tube_length / p.tube_segments, atol=1e-9)
        assert c[0, 1] == pytest.approx(p.tube_start_y - 0.5 * p.tube_length, abs=1e-9)


@pytest.mark.parametrize("root", [-2, 25, 100])
def test_a_root_outside_the_tube_is_refused_naming_the_field(root):
    import dlomimic

    with pytest.raises(dlomimic.ParameterError,
                       match=rf"^SceneParams.tube_root_segment must be -1 \(the middle segment\) or in \[0, tube_segments\), got {root}$"):
        sim.Simulator(sim.SceneParams(tube_root_segment=root))
