"""dlomimic.simulation.Simulator: physics, sensing, ground truth and errors of the tube-mounting scene."""
import numpy as np
import pytest

import dlomimic
from dlomimic.simulation import simulator as sim


@pytest.fixture(scope="module")
def settled():
    """A simulator after 0.3 s at home: the tube lies on the table, the grippers are open."""
    s = sim.Simulator()
    s.step(300)
    return s


def quat_to_matrix(q):
    w, x, y, z = q
    return np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
        [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
        [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
    ])


def test_tube_at_rest_on_the_table_stays_still_and_above_it(settled):
    p = sim.SceneParams()
    before = settled.tube_centerline("world")
    assert before.shape == (p.tube_segments + 1, 3)
    settled.step(1000)
    after = settled.tube_centerline("world")
    assert np.abs(after - before).max() < 1e-4
    # Axis at one radius above the table top (soft-contact penetration below 1 mm).
    assert np.all(after[:, 2] > p.table_height + p.tube_radius - 1e-3)
    assert np.all(after[:, 2] < p.table_height + p.tube_radius + 1e-3)
    # Length is preserved: consecutive points one segment apart.
    seg = np.linalg.norm(np.diff(after, axis=0), axis=1)
    assert seg == pytest.approx(np.full(p.tube_segments, p.tube_length / p.tube_segments), abs=1e-9)


def test_centerline_frames_differ_by_the_base_pose(settled):
    world = settled.tube_centerline("world")
    base = settled.tube_centerline("base")
    b = settled.base_pose()
    R = quat_to_matrix(b[3:])
    assert base == pytest.approx((world - b[:3]) @ R, abs=1e-12)


def test_wrench_at_rest_is_below_half_a_newton(settled):
    for arm in ("left", "right"):
        w = settled.wrench(arm)
        assert w.shape == (6,)
        assert np.linalg.norm(w[:3]) < 0.5


def test_wrench_noise_is_seeded_gaussian():
    """The noise is what the noisy simulator's wrench differs by from a noise-free twin stepped
    alike (the noise is added to the reading only, never to the physics): zero-mean, independent
    normal samples of the set standard deviations, fresh every step, for each arm and axis. Bounds
    of 5 standard errors of each estimate over n = 2 arms x 3 axes x 2000 steps."""
    steps, force_std, torque_std = 2000, 0.3, 0.02
    noisy, twin = sim.Simulator(), sim.Simulator()
    noisy.set_wrench_noise(force_std, torque_std, 11)
    noise = np.empty((steps, 2, 6))
    for k in range(steps):
        noisy.step(1)
        twin.step(1)
        for a, arm in enumerate(("left", "right")):
            noise[k, a] = noisy.wrench(arm) - twin.wrench(arm)
    np.testing.assert_array_equal(noisy.qpos, twin.qpos)  # the physics is untouched
    n = noise[..., :3].size
    for z in (noise[..., :3].ravel() / force_std, noise[..., 3:].ravel() / torque_std):
        assert abs(z.mean()) < 5 / np.sqrt(n)
        assert z.std() == pytest.approx(1.0, abs=5 / np.sqrt(2 * n))
        p = 0.6826894921370859  # P(|z| < 1) of a standard normal
        assert np.mean(np.abs(z) < 1.0) == pytest.approx(p, abs=5 * np.sqrt(p * (1 - p) / n))
    # Independent across arms, axes and steps: correlations within 5 standard errors of 0.
    flat = noise.reshape(steps, 12)
    correlation = np.corrcoef(np.hstack([flat[1:], flat[:-1]]), rowvar=False)
    assert np.abs(correlation[~np.eye(24, dtype=bool)]).max() < 5 / np.sqrt(steps)
    # Seeded: the same seed repeats the first sample exactly.
    again, again_twin = sim.Simulator(), sim.Simulator()
    again.set_wrench_noise(force_std, torque_std, 11)
    again.step(1)
    again_twin.step(1)
    np.testing.assert_array_equal(again.wrench("left") - again_twin.wrench("left"), noise[0, 0])


def test_base_offset_moves_the_testbed_in_the_base_frame():
    s = sim.Simulator()
    t0 = s.testbed_pose()
    dx, dy, dyaw = 0.01, -0.02, 0.03
    s.set_base_offset(dx, dy, dyaw)
    s.reset()
    assert s.base_offset == pytest.approx((dx, dy, dyaw))
    # The testbed's position in the base frame: R(-yaw) (p_world - base_world).
    p = sim.SceneParams()
    c, si = np.cos(p.base_yaw + dyaw), np.sin(p.base_yaw + dyaw)
    rel = np.array([0.0, 0.0, p.table_height]) - np.array([p.base_x + dx, p.base_y + dy, 0.0])
    expected = np.array([c * rel[0] + si * rel[1], -si * rel[0] + c * rel[1], rel[2]])
    assert s.testbed_pose()[:3] == pytest.approx(expected, abs=1e-12)
    assert not np.allclose(s.testbed_pose()[:3], t0[:3])
    # The arm keeps its joint angles, so its pose in the base frame is unchanged.
    moved, home = s.ee_pose("left"), sim.Simulator().ee_pose("left")
    assert moved[:3] == pytest.approx(home[:3], abs=1e-12)
    assert quat_to_matrix(moved[3:]) == pytest.approx(quat_to_matrix(home[3:]), abs=1e-12)


def grasp_tube_at(s, arm, arc):
    """Puts the tube straight along the end-effector's x axis with arc length `arc` at the TCP."""
    ee = s.ee_pose(arm)
    x_axis = quat_to_matrix(ee[3:])[:, 0]
    # Tube axis = pose x axis: use the end-effector orientation itself.
    s.set_tube_pose(np.r_[ee[:3] - arc * x_axis, ee[3:]], "base")


@pytest.mark.parametrize("marker", [0, 2])
def test_grasp_point_is_the_held_arc_length_and_zero_after_opening(marker):
    s = sim.Simulator()
    s.step(100)
    arc = sim.SceneParams().markers[marker].arc_length
    grasp_tube_at(s, "left", arc)
    assert s.grasp_point("left") == 0.0  # open: no finger touches the tube
    s.set_gripper("left", 80.0)
    s.step(500)
    assert s.gripper_command("left") == 80.0
    # The 40 mm tube is held between the pads (opening = diameter, less sub-mm penetration).
    assert s.gripper_opening("left") == pytest.approx(0.04, abs=1e-3)
    assert abs(s.grasp_point("left") - arc) < s.tube_segment_length
    held = s.grasp_point("left")
    s.step(1000)  # friction grasp: the tube (1.25 kg, one end hanging) does not slip out
    assert abs(s.grasp_point("left") - held) < 5e-3
    s.set_gripper("left", 0.0)
    s.step(300)
    assert s.grasp_point("left") == 0.0
    assert s.gripper_opening("left") == pytest.approx(2 * sim.SceneParams().gripper_stroke, abs=1e-3)


def test_constraint_status_follows_the_centerline():
    # The inline layout (c1, c2 on the line x = 0): the straight tube can lie in both.
    p = sim.SceneParams(constraints=sim.constraint_layout("inline"))
    s = sim.Simulator(p)
    assert s.constraint_status() == [False, False]  # start: lying on the table in front
    # Straight along +y through both gaps, resting on the table (world frame).
    s.set_tube_pose([0.0, -0.6, p.table_height + p.tube_radius, np.cos(np.pi / 4), 0, 0, np.sin(np.pi / 4)])
    assert s.constraint_status() == [True, True]
    # Shifted sideways by more than half the gap: misses both.
    s.set_tube_pose([0.03, -0.6, p.table_height + p.tube_radius, np.cos(np.pi / 4), 0, 0, np.sin(np.pi / 4)])
    assert s.constraint_status() == [False, False]
    # Above the wall tops: not inside.
    s.set_tube_pose([0.0, -0.6, p.table_height + p.wall_height + 0.03, np.cos(np.pi / 4), 0, 0, np.sin(np.pi / 4)])
    assert s.constraint_status() == [False, False]
    # Only through c2: starts just after c1's mid-plane.
    s.set_tube_pose([0.0, -0.2, p.table_height + p.tube_radius, np.cos(np.pi / 4), 0, 0, np.sin(np.pi / 4)])
    assert s.constraint_status() == [False, True]


def test_on_the_offset_layout_a_straight_tube_lies_in_one_constraint_only():
    s = sim.Simulator()  # the default layout: c2 0.10 m towards the robot from c1's line
    p = sim.SceneParams()
    c1, c2 = p.constraints
    along_y = [np.cos(np.pi / 4), 0, 0, np.sin(np.pi / 4)]
    z = p.table_height + p.tube_radius
    s.set_tube_pose([c1.x, -0.6, z, *along_y])
    assert s.constraint_status() == [True, False]
    s.set_tube_pose([c2.x, -0.6, z, *along_y])
    assert s.constraint_status() == [False, True]
    # The steepest straight line that still fits between c1's walls (clearance gap/2 - R at both
    # wall ends) misses c2's gap too: no straight tube lies in both.
    clearance = p.wall_gap / 2 - p.tube_radius
    yaw = np.pi / 2 + np.arctan2(-2 * clearance, p.wall_length)  # heading towards -x (c2's side)
    start = np.array([c1.x, c1.y]) - 0.3 * np.array([np.cos(yaw), np.sin(yaw)])
    s.set_tube_pose([start[0], start[1], z, np.cos(yaw / 2), 0, 0, np.sin(yaw / 2)])
    assert s.constraint_status() == [True, False]


def test_save_restore_replays_bit_for_bit():
    s = sim.Simulator()
    s.set_gripper("right", 30.0)
    s.step(50)
    state = s.save()
    q = s.joint_targets("left") + np.array([0.0, 0.05, 0.0, -0.05, 0.0, 0.0, 0.0])

    def run():
        s.set_joint_targets("left", q)
        s.step(150)
        return s.tube_centerline(), s.joint_positions("left"), s.wrench("right"), s.time

    first = run()
    s.restore(state)
    assert s.time == state.time
    second = run()
    for a, b in zip(first, second):
        assert np.array_equal(a, b)


def test_unknown_arm_lists_the_valid_ones(settled):
    with pytest.raises(dlomimic.ParameterError) as err:
        settled.ee_pose("middle")
    assert str(err.value) == "unknown arm 'middle'; valid arms are 'left', 'right'"
    with pytest.raises(dlomimic.ParameterError, match="^unknown frame 'robot'; valid frames are 'world', 'base'$"):
        settled.tube_centerline("robot")


def test_bad_per_cycle_inputs_raise_and_change_nothing():
    s = sim.Simulator()
    before = s.joint_targets("left")
    with pytest.raises(dlomimic.InvalidSample, match=r"^set_joint_targets: q must be finite, got \["):
        s.set_joint_targets("left", [0, 0, np.nan, 0, 0, 0, 0])
    with pytest.raises(dlomimic.ParameterError) as err:
        s.set_joint_targets("left", np.zeros(6))
    assert str(err.value) == "set_joint_targets: q must have shape (7,), got (6,)"
    assert np.array_equal(s.joint_targets("left"), before)
    with pytest.raises(dlomimic.InvalidSample, match="^set_gripper: force must be finite, got nan$"):
        s.set_gripper("left", float("nan"))
    with pytest.raises(dlomimic.ParameterError, match=r"^set_gripper: force must be >= 0 N \(0 = open\), got -1"):
        s.set_gripper("left", -1.0)
    with pytest.raises(dlomimic.ParameterError, match="^step: n must be >= 0, got -1$"):
        s.step(-1)
    with pytest.raises(dlomimic.ParameterError, match=r"^base offset must be finite, got dx=nan"):
        s.set_base_offset(float("nan"), 0.0, 0.0)


UNSTABLE = """<mujoco><option timestep="0.001"/><worldbody><body>
<joint name="hinge" type="hinge" axis="0 1 0" stiffness="1e9" springref="1"/>
<geom type="capsule" fromto="0 0 0 0.1 0 0" size="0.01" mass="0.001"/>
</body></worldbody></mujoco>"""


def test_instability_raises_simulation_error_naming_time_and_warning():
    # A spring far too stiff for its inertia and the step (omega dt ~ 1e3) diverges in a few steps.
    s = sim.Simulator.from_mjcf(UNSTABLE)
    with pytest.raises(dlomimic.SimulationError) as err:
        s.step(100)
    message = str(err.value)
    assert message.startswith("MuJoCo warning at t = 0.0")
    assert " s: instability: bad number in qacc, MuJoCo reset the state (mjWARN_BADQACC)" in message
    assert s.fault == message
    # MuJoCo reset its state; the simulator refuses to carry on from it.
    with pytest.raises(dlomimic.SimulationError):
        s.step(1)
    s.reset()
    assert s.fault == "" and s.time == 0.0


def test_from_mjcf_builds_a_minimal_model_without_arms():
    s = sim.Simulator.from_mjcf('<mujoco><worldbody><geom type="plane" size="1 1 0.1"/></worldbody></mujoco>')
    s.step(10)
    assert s.timestep == 0.002  # MuJoCo's default
    assert s.time == pytest.approx(10 * 0.002)
    with pytest.raises(dlomimic.ParameterError, match="^the model has no arm 'left'$"):
        s.ee_pose("left")
    with pytest.raises(dlomimic.SimulationError, match="^MuJoCo cannot compile the scene: "):
        sim.Simulator.from_mjcf("<mujoco><worldbody><geom type='nonsense'/></worldbody></mujoco>")


@pytest.mark.parametrize("root", [0, -1])
def test_tube_bends_like_a_discrete_cantilever_with_the_chosen_ei(root):
    # Clamp the root segment (no free joint) high above everything and let the rest sag under
    # gravity: rooted at segment 0 (the old tree) one cantilever of length L - l, rooted at the
    # middle segment (the default) two, one either side. A stiff, short, heavily damped tube keeps
    # the deflection small (small-angle statics below hold) and settles within the run.
    import re

    p = sim.SceneParams(tube_length=0.5, tube_mass=0.5, tube_bending_stiffness=5.0, tube_damping=3.0,
                        markers=[], tube_root_segment=root)
    n, L, g = p.tube_segments, p.tube_length, p.gravity
    r = 0 if root == 0 else n // 2
    xml = sim.generate_mjcf(p)
    xml = xml.replace('<freejoint name="tube/root"/>', "")
    xml = re.sub(r'<keyframe>.*</keyframe>', "", xml)
    xml = re.sub(rf'(<body name="tube/seg{r}" pos=")[^"]*"', r'\g<1>-0.2 -0.25 1.5"', xml)
    s = sim.Simulator.from_mjcf(xml, p)
    s.step(2000)
    centerline = s.tube_centerline("world")
    l, m, k = L / n, p.tube_mass / n, p.tube_bending_stiffness / (L / n)
    # Node i (arc i l) carries the moment of the segments beyond it (mass at their centres); its
    # rotation theta_i = M_i / k lowers the free end by theta_i times the distance to it.
    forward = sum(sum(m * g * ((j + 0.5) * l - i * l) for j in range(i, n)) / k * (L - i * l)
                  for i in range(r + 1, n))
    backward = sum(sum(m * g * (i * l - (j + 0.5) * l) for j in range(i)) / k * (i * l)
                   for i in range(1, r + 1))
    assert 1.5 - centerline[-1, 2] == pytest.approx(forward, rel=0.01)
    assert 1.5 - centerline[0, 2] == pytest.approx(backward, rel=0.01, abs=1e-9)
    # The continuous beam (w L^4 / 8 EI over the free length) agrees to discretisation accuracy
    # for the long cantilever (24 joints; the two 12-joint halves are 17 % stiffer than it).
    free = L - (r + 1) * l
    if r == 0:
        assert forward == pytest.approx((p.tube_mass / L) * g * free**4 / (8 * p.tube_bending_stiffness),
                                        rel=0.1)