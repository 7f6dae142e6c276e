"""Autonomous execution (dlomimic.execution.simulated: run_plan on a SimRobot): the perturbation, plan
checks, a short real task in the scene (vision-guided grasp of a marker, a haptic lift, release),
on the demonstration's base and on a perturbed one, and the full task on the real demonstration.
"""
import json

import h5py
import numpy as np
import pytest

import dlomimic
from dlomimic import RunReason
from dlomimic.simulation import simulator as sim
from dlomimic.execution.simulated import GRASP_OFFSET, Perturbation, execute
from dlomimic.so3 import pose_matrix

# Reference grasp orientation: fingers down (a = -z), tube axis n along +y of the base (the start
# configuration), s = a x n.
R_REF = np.column_stack([[0.0, 1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, -1.0]])
Q_REF = np.array([0.0, np.sqrt(0.5), np.sqrt(0.5), 0.0])  # quaternion of R_REF (w x y z)
ARC = 1.0  # the marker the left arm grasps [m]
LIFT = 0.06  # [m]
Q_POSE = np.r_[0.5, 0.0, 0.8, Q_REF]


def tube_point_base(simulator, arc):
    """Ground truth: the tube axis at arc length `arc` in the base frame."""
    c = simulator.tube_centerline()
    s = np.r_[0.0, np.cumsum(np.linalg.norm(np.diff(c, axis=0), axis=1))]
    p = np.array([np.interp(arc, s, c[:, i]) for i in range(3)])
    T = np.linalg.inv(pose_matrix(simulator.base_pose()))
    return T[:3, :3] @ p + T[:3, 3]


def grasp_and_lift_plan():
    """I I -> G_l I -> M_l I -> I I: grasp the marker at ARC with the left arm, lift it LIFT in
    2 s as a haptic reference (built at the unperturbed scene's marker), release, rest."""
    simulator = sim.Simulator()
    simulator.reset()
    grasp = np.r_[tube_point_base(simulator, ARC) + [0.0, 0.0, GRASP_OFFSET], Q_REF]
    n = 2001
    poses = np.tile(grasp, (n, 1))
    poses[:, 2] += np.linspace(0.0, LIFT, n)
    plan = dlomimic.core.TaskPlan()
    chunk = plan.add_chunk(dlomimic.core.Trajectory(poses, np.zeros((n, 6)), 0.001))
    rest_l = dlomimic.core.IdleSpec(rest=simulator.ee_pose("left"))
    rest_r = dlomimic.core.IdleSpec(rest=simulator.ee_pose("right"))
    plan.add_step(0, 1, rest_l, rest_r)
    plan.add_step(1, 2, dlomimic.core.GraspSpec(grasp_pose=grasp, arc_length=ARC), rest_r)
    plan.add_step(2, 4, dlomimic.core.ManipulateSpec(chunk=chunk), rest_r)
    plan.add_step(4, 5, rest_l, rest_r)
    return plan, grasp


def test_perturbation_is_seeded_and_within_the_papers_bounds():
    a, b = Perturbation.from_seed(3), Perturbation.from_seed(3)
    assert a == b
    assert Perturbation.from_seed(4) != a
    draws = [Perturbation.from_seed(s) for s in range(200)]
    dx = np.array([p.dx for p in draws])
    dyaw = np.array([p.dyaw for p in draws])
    assert np.all(np.abs(dx) <= 0.01) and np.all(np.abs(dyaw) <= 0.001)
    # Uniform on [-0.01, 0.01]: std 0.01 / sqrt(3) (5.8 mm); 200 draws are within 15 %.
    assert abs(dx.std() - 0.01 / np.sqrt(3)) < 0.15 * 0.01 / np.sqrt(3)
    assert a.tracking_error == 0.005
    with pytest.raises(dlomimic.ParameterError, match="seed must be a non-negative integer, got -1"):
        Perturbation.from_seed(-1)
    with pytest.raises(dlomimic.ParameterError, match="base_error must be finite and >= 0, got -0.1"):
        Perturbation.from_seed(0, base_error=-0.1)


def test_error_directions_shape_the_base_offset_and_keep_the_papers_box():
    r = 0.02
    for seed in range(50):
        box = Perturbation.from_seed(seed, base_error=r)
        # "box" is the paper's draw: the seed's first two uniforms on [-r, r], then dyaw.
        rng = np.random.default_rng(seed)
        expected = rng.uniform(-r, r, size=2)
        assert (box.dx, box.dy) == tuple(expected)
        assert box.dyaw == rng.uniform(-0.001, 0.001)
        radial = Perturbation.from_seed(seed, base_error=r, direction="radial")
        across = Perturbation.from_seed(seed, base_error=r, direction="x")
        along = Perturbation.from_seed(seed, base_error=r, direction="y")
        assert np.hypot(radial.dx, radial.dy) == pytest.approx(r, abs=1e-15)
        assert abs(across.dx) == r and across.dy == 0.0
        assert along.dx == 0.0 and abs(along.dy) == r
        towards = Perturbation.from_seed(seed, base_error=r, direction="x+")
        away = Perturbation.from_seed(seed, base_error=r, direction="x-")
        assert (towards.dx, towards.dy, away.dx, away.dy) == (r, 0.0, -r, 0.0)
        assert radial.dyaw == across.dyaw == along.dyaw == box.dyaw == towards.dyaw == away.dyaw
    headings = [np.arctan2(p.dy, p.dx) for p in
                (Perturbation.from_seed(s, base_error=r, direction="radial") for s in range(400))]
    # Uniform heading: each quadrant holds a quarter of 400 draws (binomial std 8.7).
    counts = np.histogram(headings, bins=4, range=(-np.pi, np.pi))[0]
    assert np.all(np.abs(counts - 100) < 35), counts
    signs = [np.sign(Perturbation.from_seed(s, base_error=r, direction="x").dx) for s in range(400)]
    assert abs(np.sum(signs)) < 70  # both sides of the slot, about equally often
    with pytest.raises(dlomimic.ParameterError, match=r"direction must be one of box, radial, x, y, x\+, x-; got 'z'"):
        Perturbation.from_seed(0, direction="z")


def test_bad_input_errors():
    plan, _ = grasp_and_lift_plan()
    with pytest.raises(dlomimic.ParameterError, match="condition must be one of zero, normal, high; got 'medium'"):
        execute(plan, "medium")
    with pytest.raises(dlomimic.ParameterError, match="^execute: expected a Demonstration, a path, a Plan or a TaskPlan, got int$"):
        execute(42)
    with pytest.raises(dlomimic.ParameterError, match="perception must be 'vision' or 'oracle'; got 'sonar'"):
        execute(plan, run=dlomimic.RunOptions(perception="sonar"))
    with pytest.raises(dlomimic.ParameterError, match="carry must be one of relative, absolute, height; got 'both'"):
        execute(plan, control=dlomimic.ControlOptions(carry="both"))
    with pytest.raises(dlomimic.ParameterError, match=r"direction must be one of box, radial, x, y, x\+, x-; got 'up'"):
        execute(plan, perturbation=dlomimic.PerturbationModel(direction="up"))
    bad = dlomimic.core.TaskPlan()
    idle = dlomimic.core.IdleSpec(rest=Q_POSE)
    bad.add_step(0, 1, dlomimic.core.ManipulateSpec(chunk=0), idle)
    with pytest.raises(dlomimic.ParameterError, match=r"step 0 \(left, M\): chunk index 0 is not in \[0, 0\)"):
        bad.validate()
    both = dlomimic.core.TaskPlan()
    both.add_chunk(dlomimic.core.Trajectory(np.tile([0.5, 0, 0.8, 1, 0, 0, 0], (3, 1)), np.zeros((3, 6)), 0.001))
    both.add_step(0, 1, dlomimic.core.ManipulateSpec(chunk=0), dlomimic.core.ManipulateSpec(chunk=0))
    with pytest.raises(dlomimic.ParameterError, match="step 0: inadmissible combined state M_l M_r"):
        both.validate()
    jump = dlomimic.core.TaskPlan()
    jump.add_step(0, 1, idle, idle)
    jump.add_step(1, 2, dlomimic.core.SupportSpec(), dlomimic.core.GraspSpec(grasp_pose=Q_POSE, arc_length=0.5))
    with pytest.raises(dlomimic.ParameterError, match="step 1: inadmissible transition I_l I_r -> S_l G_r"):
        jump.validate()
    with pytest.raises(dlomimic.ParameterError, match=r"^SupportSpec: motion_start and motion_end go together "
                       r"\(the demonstrated support motion\); got only motion_start$"):
        dlomimic.core.SupportSpec(motion_start=Q_POSE)
    with pytest.raises(dlomimic.ParameterError,
                       match=r"^GraspSpec: grasp_pose must have shape \(7,\) \[x y z qw qx qy qz\], got \(3,\)$"):
        dlomimic.core.GraspSpec(grasp_pose=[0.5, 0.0, 0.8], arc_length=0.5)
    unit = dlomimic.core.TaskPlan()
    unit.add_step(0, 1, dlomimic.core.IdleSpec(rest=[0.5, 0, 0.8, 2, 0, 0, 0]), idle)
    with pytest.raises(dlomimic.ParameterError,
                       match=r"^TaskPlan step 0 \(left, I\): rest pose must be a finite pose with a unit quaternion$"):
        unit.validate()
    simulator = sim.Simulator()
    ex = dlomimic.core.TaskRunner(sim.SimRobot(simulator), plan, dlomimic.core.TaskRunnerParams())
    with pytest.raises(dlomimic.ParameterError, match="no grasp of the right arm is pending"):
        ex.set_grasp_target("right", np.r_[0.5, 0, 0.8, 1, 0, 0, 0])
    with pytest.raises(dlomimic.ParameterError, match=r"pose must have shape \(7,\), got \(3,\)"):
        ex.set_grasp_target("left", np.zeros(3))
    params = dlomimic.core.TaskRunnerParams()
    params.timeout = -1.0
    with pytest.raises(dlomimic.ParameterError, match="timeout must be finite and > 0 s, got -1"):
        dlomimic.core.TaskRunner(sim.SimRobot(simulator), plan, params)


def _check_grasp_and_lift(result, path, grasp_truth):
    assert result.reason == RunReason.done, result.message
    assert result.states_reached == result.states_total == 4
    with h5py.File(path, "r") as f:
        t = f["t"][:]
        step = f["execution/step"][:]
        z = f["left/pose"][:, 2]
        y = f["left/grasp_point"][:]
        assert step.shape == t.shape and np.all(np.diff(t) > 0)
        assert json.loads(f["execution"].attrs["result"])["reason"] == "done"
        e_last = f["primitives/0000/e"][-1]
        tau_last = f["primitives/0000/tau"][-1]
    during_m = step == 2
    # Held at the marker during the whole haptic lift (the grasp point is the marker's arc length).
    assert np.all(np.abs(y[during_m] - ARC) < 0.02)
    # The reference was run to its end, and the arm went where the admittance put it: at the end
    # of M the measured height is the reference's final height plus the admittance's own error
    # e_z (eq. 1: it lags the rising reference and sags under the tube's weight, the reference
    # wrench being 0), within the Cartesian tracking error; and it did rise.
    assert tau_last >= 2000 - 1e-9
    z_ref_end = grasp_truth[2] + LIFT
    assert abs(z[during_m][-1] - (z_ref_end + e_last[2])) < 0.005
    assert z[during_m][-1] - z[during_m][0] > 0.01
    return t, step


def test_short_task_on_the_demonstrations_base(tmp_path):
    plan, grasp = grasp_and_lift_plan()
    path = tmp_path / "exec.h5"
    result = execute(plan, "normal", seed=0, perturbation=dlomimic.PerturbationModel(enabled=False),
                     run=dlomimic.RunOptions(record=path))
    _check_grasp_and_lift(result, path, grasp)
    # Vision: the detected grasp position is the marker (+ the grasp offset) within 5 mm.
    assert np.linalg.norm(np.array(result.grasps[0]["position"]) - grasp[:3]) < 0.005
    # The recording reads back as a demonstration (same schema, same tools).
    demo = dlomimic.Demonstration.load(path)
    assert demo.n_samples == len(h5py.File(path, "r")["execution/step"])
    # The profile: one SimRobot cycle per recorded sample; the C++ parts, timed by the steady
    # clock inside the loop, fit in the loop's own wall time measured from Python; the vision of
    # the one grasp is its render plus its detection; the solver figures are those of a contact
    # state (the tube lies on the table: tens of contacts, a few Newton iterations).
    timing = result.timing
    assert timing["cycles"] == demo.n_samples
    assert 0 < timing["physics_s"] and 0 < timing["control_s"] and 0 < timing["sense_s"]
    assert timing["physics_s"] + timing["control_s"] + timing["sense_s"] <= timing["loop_s"] <= result.wall_time_s
    (grasp_timing,) = timing["vision_per_grasp"]
    assert grasp_timing["capture_s"] + grasp_timing["detect_s"] <= grasp_timing["total_s"]
    assert 10 <= timing["contacts_mean"] <= 100 and 1 <= timing["solver_iterations_mean"] <= 30
    assert timing["constraint_rows_mean"] >= 3 * timing["contacts_mean"]


def test_plan_runs_on_a_perturbed_base(tmp_path):
    """The same plan with the base moved by the seed's perturbation: the grasp re-localises (here
    with the oracle perception, the true marker pose, so that this test checks the runner and
    the perturbation independently of the camera), the haptic reference does not (it is off by
    the perturbation)."""
    plan, grasp = grasp_and_lift_plan()
    perturbation = Perturbation.from_seed(7)
    path = tmp_path / "exec.h5"
    result = execute(plan, "normal", seed=7, run=dlomimic.RunOptions(record=path, perception="oracle"))
    assert result.perturbation["dx"] == perturbation.dx
    _check_grasp_and_lift(result, path, grasp)
    # The marker, seen from the moved base: world point fixed, base frame shifted by -(dx, dy).
    shifted = np.array(result.grasps[0]["position"]) - grasp[:3]
    assert np.linalg.norm(shifted[:2] + [perturbation.dx, perturbation.dy]) < 0.006


def test_full_task_without_perturbation_succeeds_in_normal(request, tmp_path):
    try:
        demo_path = request.getfixturevalue("demo_path")
    except pytest.FixtureLookupError:
        pytest.skip("the session fixture demo_path (virtual-operator demonstration) is not available")
    from dlomimic.plan import extract_plan

    result = execute(demo_path, "normal", seed=0, perturbation=dlomimic.PerturbationModel(enabled=False))
    assert result.reason == RunReason.done, result.message
    assert result.constraint_1 and result.constraint_2
    # Each insertion on its own (offset layout): constraint 1 in the right arm's first Manipulate,
    # constraint 2 only in its second, neither lost again. The plan's structure says which combined
    # states those are; the status is sampled every 2 s, so an insertion at the end of a Manipulate
    # may be seen in the state right after it (the release).
    states = extract_plan(dlomimic.Demonstration.load(demo_path)).states()
    manipulates = [i for i, state in enumerate(states) if state.endswith("M_r")]
    assert len(manipulates) == 2, states
    print(f"\nconstraint events {result.constraint_events}")
    assert result.constraint_1_step in (manipulates[0], manipulates[0] + 1)
    assert result.constraint_2_step in (manipulates[1], manipulates[1] + 1)
    assert result.constraint_1_time_s < result.constraint_2_time_s
    assert not result.constraint_1_lost and not result.constraint_2_lost


def test_plan_truncated_after_the_first_manipulate_inserts_into_constraint_1_only(request):
    """The guard of issue 14: on the offset layout the first insertion cannot thread constraint 2."""
    from dlomimic.execution.simulated import to_task_plan
    from dlomimic.plan import Plan, extract_plan

    try:
        demo_path = request.getfixturevalue("demo_path")
    except pytest.FixtureLookupError:
        pytest.skip("the session fixture demo_path (virtual-operator demonstration) is not available")
    demo = dlomimic.Demonstration.load(demo_path)
    plan = extract_plan(demo)
    first_m = next(i for i, s in enumerate(plan.segments) if s.right == "M")
    assert plan.states()[: first_m + 2] == ["I_l I_r", "G_l I_r", "S_l G_r", "I_l M_r", "I_l I_r"]
    # The first insertion and the release after it (the right hand lets go of the tube).
    truncated = Plan(segments=plan.segments[: first_m + 2], left=plan.left, right=plan.right, rate_hz=plan.rate_hz)
    result = execute(to_task_plan(truncated), "normal", seed=0, scene=demo.scene)
    print(f"\ntruncated plan: {result.reason}, {result.constraint_events}")
    assert result.reason == RunReason.done, result.message
    assert result.states_reached == result.states_total == first_m + 2
    assert (result.constraint_1, result.constraint_2) == (True, False)
    assert result.constraint_2_time_s is None


def test_cli_reports_a_missing_demonstration(tmp_path, capsys):
    from dlomimic.cli import main

    missing = tmp_path / "missing.h5"
    assert main(["execute", str(missing), "--condition", "normal", "--json"]) == 2
    assert capsys.readouterr().err.strip() == f"dlomimic execute: {missing}: no such file"


def test_execution_result_has_a_short_repr_and_a_full_dict():
    from dlomimic.execution.simulated import ExecutionResult

    result = ExecutionResult(condition="normal", seed=3, constraint_1=True, constraint_2=False, time_s=86.04,
                             perturbation={"dx": 0.001}, peak_force=15.349, reason="done", message="plan done",
                             states_reached=10, states_total=10, wall_time_s=61.26, grasps=[{"arm": "left"}] * 4)
    assert repr(result) == ("ExecutionResult(normal, seed 3: constraint 1 yes, constraint 2 no, 86.0 s, peak force "
                            "15.3 N, 10/10 states, stop done: plan done; wall 61.3 s)")
    assert str(result) == repr(result)
    assert result.to_dict()["grasps"] == [{"arm": "left"}] * 4 and result.to_dict()["perturbation"] == {"dx": 0.001}


def _execute_as_before(demo, condition, seed, timeout):
    """The execution loop as it was before run_plan and the perception objects (issue 11),
    re-implemented here on the TaskRunner, the SimRobot and the renderer directly: the look renders
    the head camera, adds the seeded depth noise, detects the marker nearest the plan's arc length
    and grasps GRASP_OFFSET behind its axis with grasp_orientation(R_ref, n). Returns the recorded
    streams, the grasps, the reason and the runner."""
    from scipy.spatial.transform import Rotation

    from dlomimic.execution.task_plan import to_task_plan
    from dlomimic.perception.detection import MarkerNotFound, detect_marker

    def quat(R):
        x, y, z, w = Rotation.from_matrix(R).as_quat()
        q = np.array([w, x, y, z])
        return q / np.linalg.norm(q)

    task = to_task_plan(dlomimic.extract_plan(demo))
    scene = sim.SceneParams.from_dict(demo.scene)
    p = Perturbation.from_seed(seed)
    simulator = sim.Simulator(scene)
    simulator.set_base_offset(p.dx, p.dy, p.dyaw)
    simulator.reset()
    rp = dlomimic.core.TaskRunnerParams()
    rp.admittance = dlomimic.AdmittanceParams.paper(condition)
    rp.timeout, rp.block_capacity, rp.base_pose = timeout, 2000, simulator.base_pose()
    runner = dlomimic.core.TaskRunner(sim.SimRobot(simulator, testbed_noise=p.tracking_error, seed=p.seed), task, rp)
    renderer = sim.Renderer(simulator, scene.camera_width, scene.camera_height)
    streams, grasps = [], []
    while True:
        reason = runner.run(2000)
        if runner.block_size:
            streams.append(runner.block())
            runner.clear_block()
        if reason == RunReason.need_grasp_target:
            arm, spec = runner.pending_grasp_arm, runner.pending_grasp
            markers = list(simulator.params.markers)
            k = int(np.argmin([abs(m.arc_length - spec.arc_length) for m in markers]))
            frame = renderer.render(simulator, "head")
            frame.add_depth_noise(p.depth_noise, p.seed * 1000 + len(grasps))
            T = np.linalg.inv(pose_matrix(simulator.base_pose())) @ pose_matrix(frame.camera_pose)
            try:
                d = detect_marker(frame, markers[k].color_a, markers[k].color_b, simulator.params.tube_radius + 0.002,
                                  name=f"marker{k}", camera_pose=np.r_[T[:3, 3], quat(T[:3, :3])],
                                  near=spec.grasp_pose[:3])
            except MarkerNotFound:
                return streams, grasps, RunReason.marker_not_found, runner
            R = np.asarray(dlomimic.core.grasp_orientation(pose_matrix(spec.grasp_pose)[:3, :3], d.axis))
            pose = np.r_[d.position - GRASP_OFFSET * R[:, 2], quat(R)]
            grasps.append({"arm": arm, "position": pose[:3].tolist(), "axis": d.axis.tolist()})
            runner.set_grasp_target(arm, pose)
        elif reason not in (RunReason.block_full, RunReason.cycles_done):
            return streams, grasps, reason, runner


def test_execute_is_unchanged_on_seed_0(demo_path, tmp_path):
    """execute() (run_plan + SimRobot + VisionLocator(SimCamera)) reproduces the loop it replaced
    bit for bit on seed 0: every recorded sample, the grasps and the result (first 25 s of robot
    time, which hold the first look-and-move grasps and haptic motions), with the marker-only axis
    the old loop fitted."""
    demo = dlomimic.Demonstration.load(demo_path)
    streams, grasps, reason, runner = _execute_as_before(demo, "normal", 0, timeout=25.0)
    path = tmp_path / "now.h5"
    result = execute(demo, "normal", 0, run=dlomimic.RunOptions(timeout=25.0, record=path, vision_axis="marker"))
    assert result.reason == reason == RunReason.timeout
    assert len(result.grasps) == len(grasps) >= 1
    for now, before in zip(result.grasps, grasps):
        assert (now["arm"], now["position"], now["axis"]) == (before["arm"], before["position"], before["axis"])
    assert result.time_s == runner.elapsed and result.peak_force == max(runner.peak_force)
    assert result.states_reached == sum(1 for t in runner.step_start_times if np.isfinite(t))
    with h5py.File(path, "r") as f:
        for name in streams[0]:
            before = np.concatenate([s[name] for s in streams])
            now = f["execution/step"][:] if name == "step" else f[name][:]
            assert now.shape == before.shape and np.array_equal(now, before), name


def test_the_registered_reference_follows_the_grasp_offset_on_a_perturbed_base(tmp_path):
    """register_references: the lift's reference moves by the first grasp's measured x, y offset
    (here the oracle's: the base error seen from the base), the hand tracks the moved reference,
    and the recording keeps the offset its primitive used."""
    plan, grasp = grasp_and_lift_plan()
    perturbation = Perturbation.from_seed(7)
    path = tmp_path / "exec.h5"
    result = execute(plan, "normal", seed=7, control=dlomimic.ControlOptions(register_references=True),
                     run=dlomimic.RunOptions(record=path, perception="oracle"))
    measured = np.array(result.grasps[0]["offset"])
    np.testing.assert_allclose(result.reference_offset_m, [measured[0], measured[1], 0.0], atol=1e-12)
    assert np.linalg.norm(measured[:2] + [perturbation.dx, perturbation.dy]) < 0.006
    with h5py.File(path, "r") as f:
        np.testing.assert_allclose(f["primitives/0000"].attrs["reference_offset"], result.reference_offset_m,
                                   atol=1e-12)
        step = np.asarray(f["execution/step"])
        left = np.asarray(f["left/pose"])[step == 2]  # M_l I_r
    moved = grasp[:2] + measured[:2]
    assert np.linalg.norm(left[-1, :2] - moved) < 0.003 < np.linalg.norm(left[-1, :2] - grasp[:2])
    plain = execute(plan, "normal", seed=7, run=dlomimic.RunOptions(perception="oracle"))
    assert plain.reference_offset_m is None
