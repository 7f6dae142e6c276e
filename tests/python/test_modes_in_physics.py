"""Every condition and mode of `dlomimic.execute` run in the simulator on a short plan, each checked
by an observable that only that mode produces against an expectation computed here, not by the
library: Table I's gains (eqs. 2-3) and the time warp (eq. 4) recomputed in NumPy from the logged
error; the energy tank's update and its bound integrated from the logged powers; the registration's
offset from the grasps and the plan; the internal-force law replayed on the recorded forces; the
force-limited descent, the re-grasp back-off and the position replay read off the recorded streams.

The plan is `dlomimic.simulation.grasp_and_lift_plan` (the left arm grasps the marker at the tube's middle,
a 2 s haptic lift of 6 cm, rest: G_l I_r, M_l I_r, I_l I_r) built on the unperturbed scene, executed
on a base moved 3 cm along x (seed 3), so that every Manipulate starts off its reference by the base
error; the internal-force band needs a Support beside a Grasp and runs the session demonstration's
plan up to its first hand-over (I I, G_l I_r, S_l G_r). Grasps use the oracle perception (the true
marker), so each run is deterministic and the modes differ only where the mode acts.
"""
from __future__ import annotations

import json

import h5py
import numpy as np
import pytest

import dlomimic
from dlomimic import RunReason
from dlomimic.simulation import simulator as sim

SEED = 3
#: The base moved by -3 cm along x (seed 3): every haptic reference starts 3 cm off the tube.
PERTURBATION = dlomimic.PerturbationModel(base_error=0.03, direction="x")
GRASP, MANIPULATE, REST = 0, 1, 2  # the combined states of the grasp-and-lift plan

# The paper's numbers, written out here (Sec. IV-B and Table I) rather than read from the library,
# and dlomimic's documented saturation bounds k_min = 0.1 k, d_min = 0.5 d (docs/control.md).
M_BASIC, D_BASIC, K_BASIC = 8.0, 600.0, 400.0
TABLE_I = {"zero": (0.0, 0.0, 0.0), "normal": (100.0, 500.0, 1000.0), "high": (500.0, 2500.0, 5000.0)}
K_MIN, D_MIN = 0.1 * K_BASIC, 0.5 * D_BASIC
DELTA_TAU, DELTA_TAU_MIN, P_TAU = 1.2, 0.2, 10.0  # eq. (4)
# The energy tank's documented sizes (docs/control.md, section 4).
TANK_INITIAL, TANK_MAX, TANK_MIN, TANK_SHARE = 0.5, 1.0, 0.01, 1.0


def table_i_gains(condition: str, e_norm: np.ndarray):
    """Eqs. (2)-(3) along the error: m + p_m|e|, max(d_min, d - p_d|e|), max(k_min, k - p_k|e|)."""
    p_m, p_d, p_k = TABLE_I[condition]
    return (M_BASIC + p_m * e_norm, np.maximum(D_MIN, D_BASIC - p_d * e_norm),
            np.maximum(K_MIN, K_BASIC - p_k * e_norm))


def _retry_params() -> dlomimic.core.TaskRunnerParams:
    """A grasp tolerance of 0.1 mm: the verification of every grasp fails (the tube is held some
    tenths of a millimetre off the marker's arc length), so that the re-grasp retry is exercised."""
    params = dlomimic.core.TaskRunnerParams()
    params.grasp.tolerance = 1e-4
    return params


#: name -> (condition, ControlOptions) of the short runs.
RUNS = {
    "replay": ("normal", dlomimic.ControlOptions(replay=True)),
    "normal": ("normal", None),
    "high": ("high", None),
    "tank": ("high", dlomimic.ControlOptions(passivity="tank")),
    "registered": ("normal", dlomimic.ControlOptions(register_references=True)),
    "contact": ("normal", dlomimic.ControlOptions(grasp_contact_force=1.0)),
    "retry": ("normal", dlomimic.ControlOptions(grasp_retries=1, runner_params=_retry_params())),
}
BAND = (-2.0, 2.0)  # [N], narrow enough to act during the first hand-over


@pytest.fixture(scope="module")
def lift_plan():
    simulator = sim.Simulator()
    simulator.reset()
    return sim.grasp_and_lift_plan(simulator)


@pytest.fixture(scope="module")
def run(lift_plan, tmp_path_factory):
    """run(name) -> (ExecutionResult, recording path, streams): each run of RUNS executed once
    per module through the public `dlomimic.execute`, recorded; streams holds the recorded arrays."""
    directory = tmp_path_factory.mktemp("modes")
    done: dict = {}

    def get(name: str):
        if name not in done:
            condition, control = RUNS[name]
            path = directory / f"{name}.h5"
            result = dlomimic.execute(lift_plan, condition, seed=SEED, perturbation=PERTURBATION, control=control,
                                      run=dlomimic.RunOptions(record=path, perception="oracle"))
            done[name] = (result, path, read_streams(path))
        return done[name]

    return get


def read_streams(path) -> dict:
    with h5py.File(path, "r") as f:
        out = {name: np.asarray(f[name]) for name in ("t", "execution/step")}
        for arm in ("left", "right"):
            for stream in ("pose", "wrench", "gripper_command", "grasp_point"):
                out[f"{arm}/{stream}"] = np.asarray(f[f"{arm}/{stream}"])
        out["log"] = ({key: np.asarray(value) for key, value in f["primitives/0000"].items()}
                      if "primitives/0000" in f else None)
        out["reference_offset"] = (np.asarray(f["primitives/0000"].attrs["reference_offset"])
                                   if "primitives/0000" in f else None)
    return out


def test_replay_advances_tau_one_sample_per_cycle_and_commands_the_reference(run, lift_plan):
    """ControlOptions(replay=True): the Manipulate commands the demonstrated sample k in its cycle k,
    so it lasts exactly one cycle per reference interval (n - 1 cycles for n samples), no
    admittance step runs (its primitive log stays empty), and the hand follows the reference
    itself: after the jump from where it grasped (3 cm off) it stays within 5 mm of sample k. The
    admittance at the same seed stays centimetres away (it starts from where the hand is)."""
    result, _, s = run("replay")
    assert result.reason == RunReason.done, result.message
    chunk = lift_plan.chunk(lift_plan.steps[MANIPULATE].left.chunk)
    reference = np.asarray(chunk.poses)
    cycles = np.flatnonzero(s["execution/step"] == MANIPULATE)
    assert len(cycles) == len(reference) - 1  # d tau = 1 sample per 1 ms cycle, from 0 to n - 1
    assert np.all(np.diff(cycles) == 1)
    assert s["log"] is not None and len(s["log"]["tau"]) == 0  # no admittance ran
    deviation = np.linalg.norm(s["left/pose"][cycles, :3] - reference[:len(cycles), :3], axis=1)
    settled = s["t"][cycles] - s["t"][cycles[0]] >= 0.5
    assert deviation[0] > 0.02  # it grasped where the tube is, 3 cm off the reference
    assert deviation[settled].max() < 0.005

    _, _, normal = run("normal")
    normal_cycles = np.flatnonzero(normal["execution/step"] == MANIPULATE)
    assert len(normal["log"]["tau"]) == len(normal_cycles) != len(reference) - 1
    k = np.minimum(np.arange(len(normal_cycles)), len(reference) - 1)
    normal_deviation = np.linalg.norm(normal["left/pose"][normal_cycles, :3] - reference[k, :3], axis=1)
    assert normal_deviation[normal["t"][normal_cycles] - normal["t"][normal_cycles[0]] >= 0.5].min() > 0.01


@pytest.mark.parametrize("condition", ["normal", "high"])
def test_the_adapted_gains_along_the_error_are_table_is_at_the_measured_error(run, condition):
    """Each logged cycle's m, d, k along the error are eqs. (2)-(3) with the condition's row of
    Table I at the logged |e| (recomputed here), and not the other row's: at the largest error of
    the run the two rows differ by kilograms and tens of N/m."""
    params = dlomimic.AdmittanceParams.paper(condition)
    assert (params.m, params.d, params.k) == (M_BASIC, D_BASIC, K_BASIC)
    assert (params.p_m, params.p_d, params.p_k) == TABLE_I[condition]
    assert (params.k_min, params.d_min) == (K_MIN, D_MIN)
    result, _, s = run(condition)
    assert result.reason == RunReason.done, result.message
    log = s["log"]
    e_norm = log["e_norm"]
    np.testing.assert_allclose(e_norm, np.linalg.norm(log["e"], axis=1), rtol=1e-12, atol=1e-15)
    assert e_norm.max() > 0.02  # the base error: the adaptation is far from the basic gains
    m, d, k = table_i_gains(condition, e_norm)
    np.testing.assert_allclose(log["m"], m, rtol=1e-12)
    np.testing.assert_allclose(log["d"], d, rtol=1e-12)
    np.testing.assert_allclose(log["k"], k, rtol=1e-12)
    other = "high" if condition == "normal" else "normal"
    m_other, _, k_other = table_i_gains(other, e_norm)
    assert np.abs(log["m"] - m_other).max() > 5.0 and np.abs(log["k"] - k_other).max() > 50.0


@pytest.mark.parametrize("condition", ["normal", "high"])
def test_tau_advances_by_the_time_warp_of_eq_4_at_the_logged_error(run, lift_plan, condition):
    """Eq. (4), one increment per 1 ms cycle of the 1 ms reference: tau_k - tau_(k-1) =
    max(dtau_min, dtau - p_tau |e_k|) with the paper's 1.2, 0.2, 10/m; the Manipulate ends on the
    first cycle whose tau reaches the last sample."""
    _, _, s = run(condition)
    log = s["log"]
    increments = np.diff(np.r_[0.0, log["tau"]])
    np.testing.assert_allclose(increments, np.maximum(DELTA_TAU_MIN, DELTA_TAU - P_TAU * log["e_norm"]),
                               rtol=1e-9, atol=1e-12)
    last = len(lift_plan.chunk(lift_plan.steps[MANIPULATE].left.chunk)) - 1
    assert log["tau"][-1] >= last > log["tau"][-2]
    assert len(log["tau"]) == np.count_nonzero(s["execution/step"] == MANIPULATE)


def test_the_energy_tank_stays_in_its_bounds_and_caps_storage_by_the_port_work(run):
    """passivity="tank" (high's gains): the tank column is finite (NaN without the tank), follows
    its documented update (pay the mass switch dt P_gain, fill with tank_share dt P_dissipated, at
    most tank_max) and stays within [tank_min, tank_max]; storage + tank never exceed their value
    after the first step plus the work through the ports since (sum of dt (P_port + P_reference))."""
    params = dlomimic.ControlOptions(passivity="tank").admittance("high")
    assert (params.tank_initial, params.tank_max, params.tank_min, params.tank_share) == (
        TANK_INITIAL, TANK_MAX, TANK_MIN, TANK_SHARE)
    result, _, s = run("tank")
    assert result.reason == RunReason.done, result.message
    log = s["log"]
    tank = log["tank"]
    assert len(tank) > 1000 and np.all(np.isfinite(tank))
    assert np.all((tank >= TANK_MIN) & (tank <= TANK_MAX))
    dt = np.r_[0.001, np.diff(log["time"])]  # the log's time is on the recorded clock; 1 ms cycles
    np.testing.assert_allclose(dt, 0.001, rtol=1e-9)
    before = np.r_[TANK_INITIAL, tank[:-1]]
    paid = before - dt * log["power_gain"]
    assert np.all(paid >= TANK_MIN)  # nothing withheld on this run: the update is the plain one
    np.testing.assert_allclose(tank, np.minimum(TANK_MAX, paid + TANK_SHARE * dt * log["power_dissipated"]),
                               rtol=1e-12, atol=1e-15)
    assert tank.max() > TANK_INITIAL + 0.01  # it filled from the dissipation
    energy = log["storage"] + tank
    work = np.cumsum(dt * (log["power_port"] + log["power_reference"]))
    slack = 1e-9 * (1.0 + log["storage"].max()) * np.arange(len(tank))  # the scheme's 3rd-order remainder
    assert np.all(energy - energy[0] <= work - work[0] + slack)
    _, _, normal = run("normal")
    assert np.all(np.isnan(normal["log"]["tank"]))  # passivity "off": no tank


def test_registration_moves_the_reference_by_the_located_minus_the_demonstrated_grasp(run, lift_plan):
    """register_references: the offset is the first grasp's located position minus the plan's
    demonstrated grasp position in x and y (z = 0), recorded with the primitive; it is about the
    base error seen from the base, -(dx, dy); and the Manipulate starts off its moved reference by
    exactly the unregistered run's start error minus the offset (the runs are identical up to it)."""
    result, _, s = run("registered")
    assert result.reason == RunReason.done, result.message
    demonstrated = np.asarray(lift_plan.steps[GRASP].left.grasp_pose)[:3]
    located = np.asarray(result.grasps[0]["position"])
    expected = np.r_[(located - demonstrated)[:2], 0.0]
    np.testing.assert_allclose(result.reference_offset_m, expected, rtol=0, atol=1e-15)
    np.testing.assert_allclose(s["reference_offset"], expected, rtol=0, atol=1e-15)
    assert np.linalg.norm(expected[:2] + [result.perturbation["dx"], result.perturbation["dy"]]) < 0.003
    unregistered, _, normal = run("normal")
    assert unregistered.reference_offset_m is None
    np.testing.assert_array_equal(normal["reference_offset"], np.zeros(3))
    np.testing.assert_allclose(s["log"]["e"][0], normal["log"]["e"][0] - expected, rtol=0, atol=1e-12)
    assert np.linalg.norm(s["log"]["e"][0]) < 0.002 < 0.02 < np.linalg.norm(normal["log"]["e"][0])


def test_the_force_limited_grasp_closes_where_the_descent_first_exceeds_the_contact_force(run):
    """grasp_contact_force=1 N: the gripper closes in the first cycle of the DESCENT whose measured
    |f| (the state the cycle starts from) exceeds 1 N, short of the grasp pose, and the hand stays
    where it closed; the approach's contacts above 1 N before it do not count (only the descent is
    force-limited). Without the contact force the same grasp closes later, at the grasp pose.
    (After closing 8 mm high this run ends in a safety stop; that is not asserted here.)"""
    result, _, s = run("contact")
    _, _, normal = run("normal")
    target = np.asarray(result.grasps[0]["position"])
    force = np.linalg.norm(s["left/wrench"][:, :3], axis=1)
    close = int(np.argmax(s["left/gripper_command"] > 0))
    normal_close = int(np.argmax(normal["left/gripper_command"] > 0))
    assert 0 < close < normal_close
    # Identical runs up to the close: the same recorded forces.
    np.testing.assert_array_equal(force[:close], np.linalg.norm(normal["left/wrench"][:close, :3], axis=1))
    # The descent: from the last cycle at the pre-grasp height (fingers down: 8 cm above the target).
    z = s["left/pose"][:close, 2]
    descent = int(np.flatnonzero(z >= target[2] + 0.08 - 0.001)[-1])
    assert force[close - 1] > 1.0 and np.all(force[descent:close - 1] <= 1.0)
    assert np.any(force[:descent] > 1.0)  # a contact before the descent, ignored
    assert s["left/pose"][close - 1, 2] - target[2] > 0.005  # it closes short of the grasp pose
    # Commanded to stay where it touched, the hand overshoots by its lag but stays short of the
    # grasp pose through the close (0.6 s, or up to the end of the run); the unlimited descent
    # closes at the grasp pose.
    held = s["left/pose"][close:close + 600, :3]
    assert np.all(held[:, 2] - target[2] > 0.002)
    assert np.linalg.norm(normal["left/pose"][normal_close - 1, :3] - target) < 0.001


def test_a_failed_grasp_backs_off_looks_again_and_retries_once(run):
    """grasp_retries=1 with a verification that cannot pass (tolerance 0.1 mm): the first grasp
    fails, the arm opens and backs off to the failed grasp pose raised by retry_backoff (5 cm) and
    moved by look_offset (-10, +25, +5 cm for the left arm), looks again (a second grasp entry,
    attempt 1, after naming why the first failed, with the grasp point measured then) and tries
    again; the second failure ends the run (grasp_failed), with no third try."""
    result, _, s = run("retry")
    assert result.reason == RunReason.grasp_failed
    assert [g.get("attempt") for g in result.grasps] == [None, 1]
    first_close = int(np.argmax(s["left/gripper_command"] > 0))
    opened = first_close + int(np.argmax(s["left/gripper_command"][first_close:] == 0))
    failed = opened - 2  # the state the failing cycle started from; the next cycle opens
    measured = s["left/grasp_point"][failed]
    assert result.grasps[1]["after"] == (f"left grasp failed: grasped the tube at arc length {measured:.4f} m, "
                                         f"expected {result.grasps[0]['arc_length']:.4f} m +- 0.0001 m")
    assert result.message.startswith("left grasp failed: grasped the tube at arc length ")
    params = dlomimic.core.TaskRunnerParams()
    back = s["left/pose"][failed, :3] + np.asarray(params.look_offset) + [0.0, 0.0, params.retry_backoff]
    look = int(np.searchsorted(s["t"], result.grasps[1]["time"]))
    hand = s["left/pose"][look, :3]
    assert np.linalg.norm(hand[:2] - back[:2]) < 0.002 and abs(hand[2] - back[2]) < 0.01
    assert np.count_nonzero(np.diff((s["left/gripper_command"] > 0).astype(int)) == 1) == 2  # two closes


@pytest.fixture(scope="module")
def first_hand_over(demo_path):
    """The session demonstration's plan up to its first hand-over (I I, G_l I_r, S_l G_r) and
    the demonstration's scene."""
    from dlomimic.plan import extract_plan
    from dlomimic.execution.task_plan import to_task_plan

    demo = dlomimic.Demonstration.load(demo_path)
    full = to_task_plan(extract_plan(demo))
    kinds = [(step.left.kind, step.right.kind) for step in full.steps[:3]]
    assert kinds == [("I", "I"), ("G", "I"), ("S", "G")], kinds
    plan = dlomimic.core.TaskPlan()
    for step in full.steps[:3]:
        plan.add_step(step.start, step.end, step.left, step.right)
    return plan, demo.scene


def test_the_internal_force_band_yields_the_support_by_the_documented_law(first_hand_over, run, tmp_path):
    """internal_force_band=(-2, 2) N: in every cycle of a Support in which both hands hold the tube
    (grasp point > 0), the offset d integrates gain (f_int - clamp(f_int, lower, upper)) with the
    rate and offset limits, from 0 at the Support's start, on the state the cycle starts from;
    f_int = -0.5 (f_l - f_r) . u from the recorded wrenches and positions. The largest |d| of this
    NumPy replay is the execution's internal_force_offset_peak_m; the band acted (f_int left it)."""
    plan, scene = first_hand_over
    path = tmp_path / "band.h5"
    result = dlomimic.execute(plan, "normal", seed=2, scene=scene,
                              control=dlomimic.ControlOptions(internal_force_band=BAND),
                              run=dlomimic.RunOptions(record=path, perception="oracle"))
    assert result.reason == RunReason.done, result.message
    s = read_streams(path)
    band = dlomimic.core.TaskRunnerParams().internal_force_band
    gain, max_offset, max_speed = band.gain, band.max_offset, band.max_speed
    assert (gain, max_offset, max_speed) == (0.005, 0.10, 0.10)  # the documented defaults
    between = s["left/pose"][:, :3] - s["right/pose"][:, :3]
    u = between / np.linalg.norm(between, axis=1)[:, None]
    f_int = -0.5 * np.einsum("ij,ij->i", s["left/wrench"][:, :3] - s["right/wrench"][:, :3], u)
    both_hold = (s["left/grasp_point"] > 0) & (s["right/grasp_point"] > 0)
    supports = [("S" in (step.left.kind, step.right.kind)) for step in plan.steps]
    step = s["execution/step"]
    offset = peak = 0.0
    beyond_band = 0
    for k in range(1, len(step)):
        if not supports[step[k]]:
            continue
        if step[k - 1] != step[k]:
            offset = 0.0
        if both_hold[k - 1]:
            beyond = f_int[k - 1] - np.clip(f_int[k - 1], *BAND)
            beyond_band += beyond != 0.0
            offset = np.clip(offset + 0.001 * np.clip(gain * beyond, -max_speed, max_speed), -max_offset, max_offset)
            peak = max(peak, abs(offset))
    assert beyond_band > 100 and peak > 1e-4
    assert result.internal_force_offset_peak_m == pytest.approx(peak, rel=1e-9, abs=1e-15)
    with h5py.File(path, "r") as f:
        recorded = json.loads(f["execution"].attrs["result"])
    assert recorded["internal_force_offset_peak_m"] == result.internal_force_offset_peak_m
    assert run("normal")[0].internal_force_offset_peak_m is None  # the band off
