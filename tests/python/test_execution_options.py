"""The typed options of `dlomimic.execute` (PerturbationModel, ControlOptions, RunOptions): every
bad field is a ParameterError naming it, the error model draws what Perturbation.from_seed draws,
and a TrialSpec builds the values its fields say."""
from __future__ import annotations

import json

import pytest

import dlomimic
from dlomimic.experiments import TrialSpec
from dlomimic.execution.perturbation import Perturbation, PerturbationModel
from dlomimic.execution.options import ControlOptions, RunOptions
from dlomimic.experiments.trials import TrialOptions


@pytest.mark.parametrize("make, text", [
    (lambda: dlomimic.PerturbationModel(base_error=-0.01), "PerturbationModel.base_error must be finite and >= 0, got -0.01"),
    (lambda: dlomimic.PerturbationModel(depth_noise=float("nan")), "PerturbationModel.depth_noise must be finite and >= 0, got nan"),
    (lambda: dlomimic.PerturbationModel(yaw_error="1"), "PerturbationModel.yaw_error must be finite and >= 0, got '1'"),
    (lambda: dlomimic.PerturbationModel(direction="up"), "PerturbationModel.direction must be one of box, radial, x, y, x+, x-; got 'up'"),
    (lambda: dlomimic.PerturbationModel(enabled=1), "PerturbationModel.enabled must be True or False, got 1"),
    (lambda: dlomimic.ControlOptions(carry="both"), "ControlOptions.carry must be one of relative, absolute, height; got 'both'"),
    (lambda: dlomimic.ControlOptions(passivity="on"), "ControlOptions.passivity must be one of off, tank or None; got 'on'"),
    (lambda: dlomimic.ControlOptions(replay="yes"), "ControlOptions.replay must be True or False, got 'yes'"),
    (lambda: dlomimic.ControlOptions(params=400), "ControlOptions.params must be a dlomimic.AdmittanceParams, a mapping "
     "of overrides or None, got int"),
    (lambda: dlomimic.ControlOptions(params={"stiffness": 400}), "ControlOptions.params: unknown admittance parameter "
     "'stiffness'; valid: m, d, k, p_m, p_d, p_k, k_min, d_min"),
    (lambda: dlomimic.ControlOptions(time_warp=1.2), "ControlOptions.time_warp must be a dlomimic.TimeWarp, a mapping of "
     "overrides or None, got float"),
    (lambda: dlomimic.ControlOptions(grasp_retries=1.5), "ControlOptions.grasp_retries must be an int >= 0 or None, got 1.5"),
    (lambda: dlomimic.ControlOptions(grasp_contact_force=float("inf")),
     "ControlOptions.grasp_contact_force must be a finite number of N >= 0 or None, got inf"),
    (lambda: dlomimic.ControlOptions(internal_force_band=(10, -10)),
     "ControlOptions.internal_force_band must be (lower, upper): two finite forces [N] with lower <= upper, or "
     "None, got (10, -10)"),
    (lambda: dlomimic.ControlOptions(internal_force_band=10.0),
     "ControlOptions.internal_force_band must be (lower, upper): two finite forces [N] with lower <= upper, or "
     "None, got 10.0"),
    (lambda: dlomimic.ControlOptions(internal_force_band=(-10, float("nan"))),
     "ControlOptions.internal_force_band must be (lower, upper): two finite forces [N] with lower <= upper, or "
     "None, got (-10, nan)"),
    (lambda: dlomimic.RunOptions(perception="sonar"), "RunOptions.perception must be 'vision' or 'oracle'; got 'sonar'"),
    (lambda: dlomimic.RunOptions(record=3), "RunOptions.record must be a path or None, got int"),
    (lambda: dlomimic.RunOptions(timeout=0.0), "RunOptions.timeout must be a finite number of seconds > 0 or None, got 0.0"),
    (lambda: dlomimic.RunOptions(overwrite=None), "RunOptions.overwrite must be True or False, got None"),
])
def test_every_bad_field_is_named(make, text):
    with pytest.raises(dlomimic.ParameterError) as error:
        make()
    assert str(error.value) == text


def test_execute_takes_only_the_typed_values():
    plan = dlomimic.core.TaskPlan()
    with pytest.raises(dlomimic.ParameterError, match=r"^execute: run must be a dlomimic.RunOptions, got dict$"):
        dlomimic.execute(plan, run={"perception": "oracle"})
    with pytest.raises(dlomimic.ParameterError, match=r"^execute: perturbation must be a dlomimic.PerturbationModel, "
                                                      r"got Perturbation$"):
        dlomimic.execute(plan, perturbation=Perturbation.none())
    with pytest.raises(TypeError, match="perception"):
        dlomimic.execute(plan, perception="oracle")  # the keywords of before are gone


def test_the_model_draws_what_from_seed_draws():
    for seed in (0, 7, 123):
        for direction in ("box", "radial", "x", "y"):
            model = PerturbationModel(base_error=0.03, direction=direction, depth_noise=0.004)
            assert model.draw(seed) == Perturbation.from_seed(seed, base_error=0.03, direction=direction,
                                                              depth_noise=0.004)
    assert PerturbationModel().draw(5) == Perturbation.from_seed(5)  # the paper's Sec. IV-B
    assert PerturbationModel(enabled=False).draw(5) == Perturbation(5, 0.0, 0.0, 0.0, 0.0, 0.0)
    # The paper's bounds, read back from the defaults
    default = PerturbationModel()
    assert (default.base_error, default.yaw_error, default.tracking_error) == (0.01, 0.001, 0.005)


def test_the_admittance_of_a_condition():
    paper = dlomimic.AdmittanceParams.paper("high")
    assert repr(dlomimic.ControlOptions().admittance("high")) == repr(paper)
    tank = dlomimic.ControlOptions(passivity="tank").admittance("high")
    assert tank.passivity == "tank" and tank.k == paper.k and tank.p_k == paper.p_k
    own = dlomimic.AdmittanceParams(k=250.0)
    assert dlomimic.ControlOptions(params=own).admittance("zero") is own


def test_a_trial_spec_builds_the_values_of_its_fields():
    spec = TrialSpec(demo="d.h5", condition="replay", seed=2, options=TrialOptions(perturbation=PerturbationModel(base_error=0.04, direction="x"), control=ControlOptions(carry="absolute", passivity="tank", params={"k": 300.0}, time_warp={"p_tau": 5.0}), run=RunOptions(perception="oracle")), record="r.h5")
    assert spec.perturbation_model() == PerturbationModel(base_error=0.04, direction="x")
    control = spec.control_options()
    assert (control.carry, control.replay, control.passivity) == ("absolute", True, "tank")
    admittance = control.admittance(spec.execution_condition)
    assert admittance.k == 300.0 and admittance.passivity == "tank" and control.warp().p_tau == 5.0
    assert spec.run_options() == dlomimic.RunOptions(perception="oracle", record="r.h5")
    assert spec.execution_condition == "normal"  # the replay baseline runs Table I's normal
    plain = TrialSpec(demo="d.h5", condition="high", seed=2)
    assert plain.perturbation_model() == PerturbationModel() and plain.run_options() == dlomimic.RunOptions()
    assert plain.control_options() == dlomimic.ControlOptions() and plain.execution_condition == "high"


def runner_params_seen(monkeypatch, controls, read):
    """`read(params)` of the TaskRunnerParams that `execute` hands run_plan, per ControlOptions."""
    from dlomimic.execution import simulated as execution
    from dlomimic.simulation import simulator as sim

    seen = []

    class Stop(Exception):
        pass

    def capture(task, robot, locator, *, params, **kwargs):
        seen.append(read(params))
        raise Stop

    monkeypatch.setattr(execution, "run_plan", capture)
    simulator = sim.Simulator()
    simulator.reset()
    plan = sim.grasp_and_lift_plan(simulator)
    for control in controls:
        with pytest.raises(Stop):
            dlomimic.execute(plan, control=control, run=dlomimic.RunOptions(perception="oracle"))
    return seen


def test_the_time_warp_reaches_the_task_runner(monkeypatch):
    """ControlOptions(time_warp=...) becomes TaskRunnerParams.time_warp of the execution; None keeps
    runner_params' own (the paper's 1.2, 0.2, 10)."""
    own = dlomimic.core.TaskRunnerParams()
    own.time_warp = dlomimic.TimeWarp(delta_tau=1.1, delta_tau_min=0.4, p_tau=3.0)
    controls = (None, dlomimic.ControlOptions(time_warp=dlomimic.TimeWarp(p_tau=20.0)),
                dlomimic.ControlOptions(runner_params=own))
    seen = runner_params_seen(monkeypatch, controls, lambda params: (
        params.time_warp.delta_tau, params.time_warp.delta_tau_min, params.time_warp.p_tau))
    assert seen == [(1.2, 0.2, 10.0), (1.2, 0.2, 20.0), (1.1, 0.4, 3.0)]


def test_the_compliant_phase_options_reach_the_task_runner(monkeypatch):
    """ControlOptions(grasp_retries, grasp_contact_force) set TaskRunnerParams.grasp_retries and
    .grasp.contact_force of the execution; None keeps runner_params' own (the paper's: 0, 0)."""
    seen = runner_params_seen(monkeypatch, (None, dlomimic.ControlOptions(grasp_retries=2, grasp_contact_force=15.0)),
                              lambda params: (params.grasp_retries, params.grasp.contact_force))
    assert seen == [(0, 0.0), (2, 15.0)]


def test_the_internal_force_band_reaches_the_task_runner(monkeypatch):
    """ControlOptions(internal_force_band=(lo, hi)) enables TaskRunnerParams.internal_force_band with
    that band and runner_params' own gain and limits; None leaves it as runner_params has it (off)."""
    own = dlomimic.core.TaskRunnerParams()
    own.internal_force_band.gain = 0.002
    controls = (None, dlomimic.ControlOptions(internal_force_band=(-5, 20)),
                dlomimic.ControlOptions(internal_force_band=[-10, 10], runner_params=own))
    seen = runner_params_seen(monkeypatch, controls, lambda params: (
        params.internal_force_band.enabled, params.internal_force_band.lower, params.internal_force_band.upper,
        params.internal_force_band.gain))
    default_gain = dlomimic.core.InternalForceBand().gain
    assert seen == [(False, -10.0, 10.0, default_gain), (True, -5.0, 20.0, default_gain), (True, -10.0, 10.0, 0.002)]
    assert own.internal_force_band.enabled is False  # the caller's params are copied, not changed


def test_an_internal_force_band_is_checked_and_named():
    band = dlomimic.core.InternalForceBand()
    assert (band.enabled, band.lower, band.upper, band.max_offset, band.max_speed) == (False, -10.0, 10.0, 0.1, 0.1)
    band.lower = 20.0
    with pytest.raises(dlomimic.ParameterError, match=r"^InternalForceBand.upper must be finite and >= lower \(20 N\), "
                                                      r"got 10$"):
        band.validate()
    params = dlomimic.core.TaskRunnerParams()
    params.internal_force_band.gain = -1.0
    with pytest.raises(dlomimic.ParameterError,
                       match=r"^TaskRunnerParams.internal_force_band.gain must be finite and > 0 m/\(N s\), got -1$"):
        params.validate()


def test_a_trial_spec_carries_the_compliant_phases_into_its_key_and_control():
    plain = TrialSpec(demo="d.h5", condition="normal", seed=2, demo_sha256="0" * 64)
    paper = TrialSpec(demo="d.h5", condition="normal", seed=2, demo_sha256="0" * 64, options=TrialOptions(control=ControlOptions(grasp_retries=0, grasp_contact_force=0.0)))
    assert paper.key == plain.key  # 0 is the paper's behaviour: the cached trials stay valid
    compliant = TrialSpec(demo="d.h5", condition="normal", seed=2, demo_sha256="0" * 64, options=TrialOptions(control=ControlOptions(grasp_retries=2, grasp_contact_force=15)))
    assert compliant.key != plain.key
    control = compliant.control_options()
    assert (control.grasp_retries, control.grasp_contact_force) == (2, 15.0)
    assert (plain.control_options().grasp_retries, plain.control_options().grasp_contact_force) == (None, None)
    assert TrialSpec.from_dict(compliant.to_dict()) == compliant
    with pytest.raises(dlomimic.ParameterError, match=r"^ControlOptions.grasp_retries must be an int >= 0 or None, got -1$"):
        TrialSpec(demo="d.h5", condition="normal", seed=2, options=TrialOptions(control=ControlOptions(grasp_retries=-1)))


def test_a_trial_spec_keys_the_internal_force_band_only_when_set():
    plain = TrialSpec(demo="d.h5", condition="normal", seed=2, demo_sha256="0" * 64)
    assert "internal_force_band" not in plain.key  # the committed trial lines keep their keys
    banded = TrialSpec(demo="d.h5", condition="normal", seed=2, demo_sha256="0" * 64, options=TrialOptions(control=ControlOptions(internal_force_band=[-10, 10])))
    assert banded.control_options().internal_force_band == (-10.0, 10.0)
    assert '"internal_force_band":[-10.0,10.0]' in banded.key and banded.key != plain.key
    assert banded.control_options().internal_force_band == (-10.0, 10.0)
    assert plain.control_options().internal_force_band is None
    assert TrialSpec.from_dict(json.loads(json.dumps(banded.to_dict()))) == banded  # a trial line's list
    assert "internal_force_band (-10.0, 10.0)" in repr(banded)
    with pytest.raises(dlomimic.ParameterError, match=r"^ControlOptions.internal_force_band must be \(lower, upper\): two "
                                                      r"finite forces \[N\] with lower <= upper, or None, got \(5, 1\)$"):
        TrialSpec(demo="d.h5", condition="normal", seed=2, options=TrialOptions(control=ControlOptions(internal_force_band=(5, 1))))


def test_the_reference_registration_reaches_the_task_runner(monkeypatch):
    """ControlOptions(register_references=True) sets TaskRunnerParams.register_references; None keeps
    runner_params' own (default False); anything but a bool is named."""
    own = dlomimic.core.TaskRunnerParams()
    own.register_references = True
    controls = (None, dlomimic.ControlOptions(register_references=True), dlomimic.ControlOptions(runner_params=own),
                dlomimic.ControlOptions(register_references=False, runner_params=own))
    seen = runner_params_seen(monkeypatch, controls, lambda params: params.register_references)
    assert seen == [False, True, True, False]
    assert own.register_references is True  # copied, not changed
    with pytest.raises(dlomimic.ParameterError, match=r"^ControlOptions.register_references must be True or False, "
                                                      r"got 'yes'$"):
        dlomimic.ControlOptions(register_references="yes")


def test_a_trial_spec_keys_the_registration_only_when_on():
    plain = TrialSpec(demo="d.h5", condition="normal", seed=2, demo_sha256="0" * 64)
    off = TrialSpec(demo="d.h5", condition="normal", seed=2, demo_sha256="0" * 64, options=TrialOptions(control=ControlOptions(register_references=False)))
    on = TrialSpec(demo="d.h5", condition="normal", seed=2, demo_sha256="0" * 64, options=TrialOptions(control=ControlOptions(register_references=True)))
    assert off.key == plain.key and "register_references" not in plain.key  # the committed lines keep their keys
    assert '"register_references":true' in on.key
    assert on.control_options().register_references is True and plain.control_options().register_references is None
    assert TrialSpec.from_dict(on.to_dict()) == on
    with pytest.raises(dlomimic.ParameterError, match=r"^ControlOptions.register_references must be True or False, got 1$"):
        TrialSpec(demo="d.h5", condition="normal", seed=2, options=TrialOptions(control=ControlOptions(register_references=1)))
