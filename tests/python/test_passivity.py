"""Passivity of the variable admittance (docs/control.md): the energy account, the speed bound, the
energy tank. The expectations are computed here in NumPy from what a user sees of a run (the
commanded pose, the twist, the wrench fed in), not from the controller's own account."""
import math
import warnings

import numpy as np
import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st
from scipy.integrate import cumulative_trapezoid, quad

import dlomimic
from core_reference import NumpyAdmittance, paper_gains

DT = 0.001
REST = np.array([0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0])
NORMAL = dict(p_m=100.0, p_d=500.0, p_k=1000.0)
HIGH = dict(p_m=500.0, p_d=2500.0, p_k=5000.0)
X20_NORMAL = dict(p_m=2000.0, p_d=10000.0, p_k=20000.0)
X5_HIGH = dict(p_m=2500.0, p_d=12500.0, p_k=25000.0)
MASS_ONLY = dict(p_m=20000.0, p_d=0.0, p_k=0.0)  # "p_m = 20000 alone"


def params(gains, **kw):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", dlomimic.core.PassivityWarning)
        return dlomimic.AdmittanceParams(**gains, **kw)


# ---- NumPy expectations ------------------------------------------------------------------------
def potential(p, s):
    """V(s) = int_0^s max(k_min, k - p_k t) t dt by the trapezoid rule on a fine grid."""
    grid = np.linspace(0.0, max(2.0, float(np.max(s)) * 1.01), 400001)
    table = cumulative_trapezoid(np.maximum(p.k_min, p.k - p.p_k * grid) * grid, grid, initial=0.0)
    return np.interp(s, grid, table)


def kinetic(p, u, e):
    """1/2 u^T M(e) u per row, M(e) of eq. (2) via the paper's R(e) construction."""
    return np.array([0.5 * ui @ paper_gains(p, ei)[0] @ ui for ui, ei in zip(u, e)])


def pushes(duration, force=150.0, on=0.6, period=2.0, turn=0.7):
    """The issue's scenario: pushes of `force` N for `on` s every `period` s, in the xy plane, in a
    direction turning at `turn` rad/s. (n, 6) wrenches."""
    t = np.arange(int(round(duration / DT))) * DT
    f = np.zeros((len(t), 6))
    active = (t % period) < on
    f[active, 0] = force * np.cos(turn * t[active])
    f[active, 1] = force * np.sin(turn * t[active])
    return f


def run(p, wrenches, pose_d=REST, reset_twist=None):
    """Steps a VariableAdmittance; returns the user-visible log: poses (n, 7), twists (n, 6) after
    each step, and the controller's energy account and rendered mass per step."""
    admittance = dlomimic.VariableAdmittance(p)
    admittance.reset(pose_d if pose_d.ndim == 1 else pose_d[0],
                     reset_twist if reset_twist is not None else np.zeros(6))
    poses, twists, energy, masses = [], [], [], []
    for i, wrench in enumerate(wrenches):
        target = pose_d if pose_d.ndim == 1 else pose_d[i]
        poses.append(admittance.step(target, np.zeros(6), wrench, DT))
        twists.append(admittance.twist.copy())
        energy.append(admittance.energy)
        masses.append(admittance.mass.copy())
    account = {key: np.array([row[key] for row in energy]) for key in energy[0]}
    return np.array(poses), np.array(twists), account, np.array(masses)


def passivity_excess(p, poses, twists, wrenches, x_d=np.zeros(3), start=np.zeros(7)):
    """max over t of S(t) - S(0) - W(t) with S = 1/2 u^T M(e) u + V(e) at each logged state
    (M at the state's own error) and W = sum dt f . u, reference at rest, rotation at rest."""
    e = poses[:, :3] - x_d
    u = twists[:, :3]
    S = kinetic(p, u, e) + potential(p, np.linalg.norm(e, axis=1))
    S0 = potential(p, np.linalg.norm(start[:3] - x_d))
    W = np.cumsum(DT * np.einsum("ij,ij->i", wrenches[:, :3], u))
    return float(np.max(S - S0 - W))


# ---- the storage and the bound -----------------------------------------------------------------
@pytest.mark.parametrize("gains", [NORMAL, HIGH, X20_NORMAL, dict(p_m=0.0, p_d=0.0, p_k=0.0)])
@pytest.mark.parametrize("s", [0.0, 0.01, 0.2, 0.5, 1.5])
def test_stiffness_potential_is_the_integral_of_the_saturated_stiffness(gains, s):
    p = params(gains)
    kink = (p.k - p.k_min) / p.p_k if p.p_k > 0 else math.inf  # where the saturation starts
    expected, _ = quad(lambda t: max(p.k_min, p.k - p.p_k * t) * t, 0.0, s,
                       points=[kink] if 0.0 < kink < s else None, epsabs=1e-14, epsrel=1e-13)
    assert dlomimic.core.stiffness_potential(p, s) == pytest.approx(expected, rel=1e-12, abs=1e-15)


def brute_force_bound(p):
    """min over the direction cosine a and the damping along e (d_min .. d) of the speed where
    1/2 p_m |u| a (2 - a^2) = d_e a^2 + d (1 - a^2), on a grid."""
    a = np.linspace(1e-4, 1.0, 200001)
    speeds = [2.0 * (d_e * a ** 2 + p.d * (1 - a ** 2)) / (p.p_m * a * (2 - a ** 2))
              for d_e in np.linspace(p.d_min, p.d, 5)]
    return float(np.min(speeds))


@pytest.mark.parametrize("kw", [NORMAL, HIGH, X20_NORMAL, X5_HIGH, MASS_ONLY,
                                dict(p_m=300.0, d=600.0, d_min=500.0),   # interior worst direction
                                dict(p_m=300.0, d=600.0, d_min=600.0),
                                dict(p_m=50.0, d=900.0, d_min=100.0)])
def test_passivity_bound_is_the_worst_case_over_errors_and_directions(kw):
    p = params(kw)
    assert dlomimic.core.passivity_bound(p) == pytest.approx(brute_force_bound(p), rel=1e-6)


def test_passivity_bound_values_against_the_safety_speed():
    # d = 2 d_min (the default d_min = 0.5 d): the worst direction is along e, bound 2 d_min / p_m.
    assert dlomimic.core.passivity_bound(dlomimic.AdmittanceParams.paper("normal")) == pytest.approx(6.0)
    assert dlomimic.core.passivity_bound(dlomimic.AdmittanceParams.paper("high")) == pytest.approx(1.2)
    assert dlomimic.core.passivity_bound(params(X20_NORMAL)) == pytest.approx(0.3)
    assert dlomimic.core.passivity_bound(params(X5_HIGH)) == pytest.approx(0.24)
    assert dlomimic.core.passivity_bound(params(MASS_ONLY)) == pytest.approx(0.03)
    assert dlomimic.core.passivity_bound(dlomimic.AdmittanceParams.paper("zero")) == math.inf
    assert dlomimic.core.SafetyLimits().linear_speed == 0.3


def test_gains_whose_bound_is_below_the_speed_limit_warn_unless_the_tank_is_on():
    with pytest.warns(dlomimic.core.PassivityWarning,
                      match=r"with p_m = 2500 kg/m and d_min = 300 Ns/m eqs. \(1\)-\(3\) are passive only "
                            r"below 0.24 m/s, under the safety layer's linear_speed 0.3 m/s; use "
                            r"passivity='tank'"):
        dlomimic.AdmittanceParams(**X5_HIGH)
    with warnings.catch_warnings():
        warnings.simplefilter("error", dlomimic.core.PassivityWarning)
        dlomimic.AdmittanceParams(**X5_HIGH, passivity="tank")
        dlomimic.AdmittanceParams(**HIGH)
    assert issubclass(dlomimic.core.PassivityWarning, UserWarning)


# ---- the scenario ----------------------------------------------------------------------
@pytest.mark.parametrize("gains", [NORMAL, HIGH], ids=["normal", "high"])
def test_table_one_gains_are_passive_in_the_pushing_scenario(gains):
    p = params(gains)
    wrenches = pushes(20.0)
    poses, twists, _, _ = run(p, wrenches)
    speed = np.linalg.norm(twists[:, :3], axis=1).max()
    assert 0.2 < speed < dlomimic.core.passivity_bound(p)
    assert passivity_excess(p, poses, twists, wrenches) <= 1e-9


@pytest.mark.parametrize("gains, at_least", [(X20_NORMAL, 1.0), (X5_HIGH, 5.0), (MASS_ONLY, 100.0)],
                         ids=["x20 normal", "x5 high", "p_m 20000"])
def test_off_above_the_bound_violates_passivity(gains, at_least):
    p = params(gains)
    wrenches = pushes(20.0)
    poses, twists, _, _ = run(p, wrenches)
    assert np.linalg.norm(twists[:, :3], axis=1).max() > dlomimic.core.passivity_bound(p)
    assert passivity_excess(p, poses, twists, wrenches) > at_least


# ---- the account ---------------------------------------------------------------------------------
def test_account_terms_equal_their_numpy_definitions():
    """storage = 1/2 u+^T M(e) u+ + V(|e+|) + rotation, with e the error before the step (the mass
    the step rendered) and e+ after it; port f . [u w]; dissipation u^T D(e) u + w^T D_o w."""
    p = params(HIGH, K_o=[40.0, 30.0, 20.0])
    rng = np.random.default_rng(3)
    wrenches = pushes(3.0) + np.concatenate([np.zeros((3000, 3)), rng.normal(scale=2.0, size=(3000, 3))], axis=1)
    poses, twists, account, _ = run(p, wrenches)
    ref = NumpyAdmittance(p)
    ref.reset(REST)
    before = np.vstack([REST, poses[:-1]])
    e_before = before[:, :3]
    e_after = poses[:, :3]
    u, w = twists[:, :3], twists[:, 3:]
    K_o, M_o, D_o = np.asarray(p.K_o), np.asarray(p.M_o), np.asarray(p.D_o)
    from scipy.spatial.transform import Rotation
    e_r = Rotation.from_quat(poses[:, [4, 5, 6, 3]]).as_rotvec()
    S = (kinetic(p, u, e_before) + potential(p, np.linalg.norm(e_after, axis=1))
         + 0.5 * np.einsum("ij,j,ij->i", w, M_o, w) + 0.5 * np.einsum("ij,j,ij->i", e_r, K_o, e_r))
    # atol: the linear interpolation of the tabulated V, (grid step)^2 max V'' / 8 ~ 1.3e-9 J
    np.testing.assert_allclose(account["storage"], S, rtol=1e-9, atol=5e-9)
    np.testing.assert_allclose(account["power_port"], np.einsum("ij,ij->i", wrenches, twists), rtol=1e-9,
                               atol=1e-9)
    D = np.array([u_i @ paper_gains(p, e_i)[1] @ u_i for u_i, e_i in zip(u, e_before)])
    np.testing.assert_allclose(account["power_dissipated"], D + np.einsum("ij,j,ij->i", w, D_o, w),
                               rtol=1e-9, atol=1e-9)
    assert np.all(np.isnan(account["tank"]))


def balance_residual(account):
    """storage - storage_previous - dt (port + reference - dissipated + gain - numerical) [J]."""
    return (account["storage"] - account["storage_previous"]
            - DT * (account["power_port"] + account["power_reference"] - account["power_dissipated"]
                    + account["power_gain"] - account["power_numerical"]))


gain_sets = st.fixed_dictionaries({
    "p_m": st.sampled_from([0.0, 100.0, 500.0, 2000.0, 20000.0]),
    "p_d": st.sampled_from([0.0, 500.0, 2500.0, 12500.0]),
    "p_k": st.sampled_from([0.0, 1000.0, 5000.0, 25000.0]),
})
push_sets = st.lists(st.tuples(st.floats(-200, 200), st.floats(-200, 200), st.floats(-200, 200),
                               st.floats(0.05, 0.6)), min_size=1, max_size=4)


def push_wrenches(push_list, rest=0.4, torque=0.0):
    rows = []
    for fx, fy, fz, duration in push_list:
        n_on, n_off = int(duration / DT), int(rest / DT)
        rows += [[fx, fy, fz, torque, -torque, 0.5 * torque]] * n_on + [[0.0] * 6] * n_off
    return np.array(rows, float)


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(gains=gain_sets, push_list=push_sets, form=st.sampled_from(["paper", "tracking"]),
       moving=st.booleans(), torque=st.floats(-3.0, 3.0))
def test_discrete_balance_closes_and_the_scheme_only_dissipates(gains, push_list, form, moving, torque):
    p = params(gains, form=form)
    wrenches = push_wrenches(push_list, torque=torque)
    n = len(wrenches)
    pose_d = np.tile(REST, (n, 1))
    if moving:  # a reference that accelerates and turns: the reference port is not zero
        t = np.arange(n) * DT
        pose_d[:, 0] = 0.05 * np.sin(2.0 * t)
        pose_d[:, 1] = 0.02 * t * t
        angle = 0.3 * np.sin(1.5 * t)
        pose_d[:, 3], pose_d[:, 6] = np.cos(angle / 2), np.sin(angle / 2)
    _, _, account, _ = run(p, wrenches, pose_d=pose_d)
    scale = 1.0 + np.abs(account["storage"]).max()
    assert np.abs(balance_residual(account)).max() <= 1e-10 * scale
    # The linearly implicit Euler's own term is dissipative up to third order in the step.
    assert (DT * account["power_numerical"]).min() >= -1e-9 * scale
    if not moving and form == "paper":
        assert np.all(account["power_reference"] == 0.0) or np.abs(account["power_reference"]).max() < 1e-6


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(gains=gain_sets.filter(lambda g: g["p_m"] > 0), fraction=st.floats(0.05, 0.9),
       heading=st.floats(0.0, 2 * math.pi), push_list=push_sets, form=st.sampled_from(["paper", "tracking"]))
def test_below_the_bound_the_paper_law_is_passive(gains, fraction, heading, push_list, form):
    """Forces scaled so that the speed stays below the bound; reference at rest (paper) or moving at
    a constant velocity (tracking, where u = e' regardless)."""
    p = params(gains, form=form)
    bound = dlomimic.core.passivity_bound(p)
    wrenches = push_wrenches(push_list)
    peak = np.abs(wrenches[:, :3]).max()
    assume(peak >= 1.0)  # a push below 1 N is no push; a subnormal one would overflow the scaling
    wrenches *= fraction * bound * p.d_min / peak
    n = len(wrenches)
    velocity = 0.01 * np.array([math.cos(heading), math.sin(heading), 0.0])
    pose_d = np.tile(REST, (n, 1))
    if form == "tracking":
        pose_d[:, :3] += np.outer(np.arange(n) * DT, velocity)
    poses, twists, _, _ = run(p, wrenches, pose_d=pose_d)
    u = twists[:, :3] - (velocity if form == "tracking" else 0.0)
    u[0] = twists[0, :3]  # the first step's reference velocity is taken as zero (a reset)
    assume(np.linalg.norm(u, axis=1).max() < bound)
    e = poses[:, :3] - np.vstack([pose_d[1:, :3], pose_d[-1, :3] + DT * velocity * (form == "tracking")])
    S = kinetic(p, u, e) + potential(p, np.linalg.norm(e, axis=1))
    W = np.cumsum(DT * np.einsum("ij,ij->i", wrenches[:, :3], u))
    # The reset takes the reference as at rest; its start at `velocity` on the second step moves
    # the spring's end by dt |v| once, worth at most 1/2 k (dt |v|)^2 + k |e| dt |v| with |e| ~ dt |u|.
    start = p.k * (DT * 0.01) ** 2 + p.k * DT * bound * DT * 0.01
    assert np.max(S - W) <= start + 1e-9 * (1.0 + np.abs(W).max())


# ---- the tank ------------------------------------------------------------------------------------
@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(gains=gain_sets, push_list=push_sets, tank=st.sampled_from([(0.5, 1.0, 0.01), (0.05, 0.1, 0.0),
                                                                   (5.0, 10.0, 1.0)]),
       share=st.sampled_from([1.0, 0.5]))
def test_tank_keeps_storage_plus_tank_below_the_supplied_work(gains, push_list, tank, share):
    initial, maximum, minimum = tank
    p = params(gains, passivity="tank", tank_initial=initial, tank_max=maximum, tank_min=minimum,
               tank_share=share)
    wrenches = push_wrenches(push_list)
    poses, twists, account, masses = run(p, wrenches)
    T = account["tank"]
    assert T.min() >= minimum and T.max() <= maximum
    # NumPy storage with the mass the controller rendered (its state), V from the pose.
    u = twists[:, :3]
    S = 0.5 * np.einsum("ij,ijk,ik->i", u, masses, u) + potential(p, np.linalg.norm(poses[:, :3], axis=1))
    W = np.cumsum(DT * np.einsum("ij,ij->i", wrenches[:, :3], u))
    tolerance = 1e-7 * (1.0 + np.abs(W).max())  # the V quadrature and the scheme's third-order residual
    assert np.max(S + T - (initial + W)) <= tolerance


@pytest.mark.parametrize("gains", [X20_NORMAL, X5_HIGH, MASS_ONLY], ids=["x20 normal", "x5 high", "p_m 20000"])
def test_tank_makes_the_violating_gains_passive_in_the_pushing_scenario(gains):
    p = params(gains, passivity="tank")
    wrenches = pushes(20.0)
    poses, twists, account, masses = run(p, wrenches)
    u = twists[:, :3]
    S = 0.5 * np.einsum("ij,ijk,ik->i", u, masses, u) + potential(p, np.linalg.norm(poses[:, :3], axis=1))
    W = np.cumsum(DT * np.einsum("ij,ij->i", wrenches[:, :3], u))
    assert np.max(S + account["tank"] - (p.tank_initial + W)) <= 1e-7 * np.abs(W).max()
    assert account["tank"].min() >= p.tank_min
    assert account["withheld"].sum() > 0  # the tank had to refuse some mass increase


def test_zero_gains_the_tank_changes_nothing():
    wrenches = pushes(6.0)
    off, _, account_off, _ = run(dlomimic.AdmittanceParams.paper("zero"), wrenches)
    on, _, account_on, _ = run(params(dict(p_m=0.0, p_d=0.0, p_k=0.0), passivity="tank"), wrenches)
    np.testing.assert_array_equal(on, off)
    assert np.all(account_on["power_gain"] == 0.0) and np.all(account_on["withheld"] == 0.0)
    np.testing.assert_array_equal(account_on["storage"], account_off["storage"])


def test_off_is_the_paper_law_bit_for_bit_and_a_never_empty_tank_too():
    """"off" against the NumPy reference of eqs. (1)-(3) (unchanged by the account), and a tank that
    always pays (large) renders exactly the same commands as "off"."""
    p = params(HIGH)
    wrenches = pushes(4.0)
    poses, twists, _, _ = run(p, wrenches)
    ref = NumpyAdmittance(p)
    ref.reset(REST)
    expected = np.array([ref.step(REST, np.zeros(6), w, DT) for w in wrenches])
    np.testing.assert_allclose(poses, expected, atol=1e-10)
    full, _, account, _ = run(params(HIGH, passivity="tank", tank_initial=500.0, tank_max=1000.0), wrenches)
    np.testing.assert_array_equal(full, poses)
    assert np.all(account["withheld"] == 0.0)


# ---- parameters ----------------------------------------------------------------------------------
def test_tank_defaults_and_repr():
    p = dlomimic.AdmittanceParams()
    assert (p.passivity, p.tank_initial, p.tank_max, p.tank_min, p.tank_share) == ("off", 0.5, 1.0, 0.01, 1.0)
    assert "passivity='off')" in repr(p)
    assert "passivity='tank', tank_initial=0.5, tank_max=1, tank_min=0.01, tank_share=1)" in repr(
        dlomimic.AdmittanceParams(passivity="tank"))


@pytest.mark.parametrize("kw, message", [
    (dict(passivity="on"), "AdmittanceParams.passivity must be one of 'off', 'tank', got 'on'"),
    (dict(tank_min=-0.1), "AdmittanceParams.tank_min must be >= 0, got -0.1"),
    (dict(tank_max=0.01), "AdmittanceParams.tank_max must be finite and > tank_min = 0.01, got 0.01"),
    (dict(tank_initial=2.0), r"AdmittanceParams.tank_initial must be in \[tank_min, tank_max\] = \[0.01, 1\], got 2"),
    (dict(tank_initial=0.0), r"AdmittanceParams.tank_initial must be in \[tank_min, tank_max\] = \[0.01, 1\], got 0"),
    (dict(tank_share=0.0), r"AdmittanceParams.tank_share must be in \(0, 1\], got 0"),
    (dict(tank_share=math.nan), r"AdmittanceParams.tank_share must be in \(0, 1\], got nan"),
])
def test_bad_tank_parameters_raise_parameter_error_naming_them(kw, message):
    with pytest.raises(dlomimic.ParameterError, match=message):
        dlomimic.AdmittanceParams(**kw)


# ---- the primitive's log -------------------------------------------------------------------------
@pytest.mark.parametrize("passivity", ["off", "tank"])
def test_haptic_log_carries_the_energy_account(passivity):
    T = 1500
    poses = np.tile([0.5, 0.0, 0.3, 1.0, 0.0, 0.0, 0.0], (T, 1))
    poses[:, 2] -= np.linspace(0.0, 0.05, T)
    reference = dlomimic.core.Trajectory(poses, np.zeros((T, 6)), dt=DT)
    primitive = dlomimic.HapticPrimitive(reference, params(HIGH, passivity=passivity), dlomimic.TimeWarp())
    for i in range(800):
        primitive.step(np.array([0.0, 30.0 * (i < 400), 5.0, 0.0, 0.0, 0.0]), DT)
    log = primitive.log
    last = primitive.admittance.energy
    for key in ("storage", "power_port", "power_reference", "power_dissipated", "power_gain", "power_numerical",
                "tank"):
        assert log[key].shape == (800,)
        np.testing.assert_equal(log[key][-1], last[key])
    assert np.all(np.isnan(log["tank"])) == (passivity == "off")
    # the log's columns close the balance too (the reference moves: power_reference is not 0)
    closed = log["storage"][1:] - log["storage"][:-1] - DT * (
        log["power_port"] + log["power_reference"] - log["power_dissipated"] + log["power_gain"]
        - log["power_numerical"])[1:]
    assert np.abs(closed).max() < 1e-12
    assert np.abs(log["power_reference"]).max() > 0.0
