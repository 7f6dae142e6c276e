"""The options of an execution (`dlomimic.execute`), as two frozen values besides the error model
(`dlomimic.execution.perturbation.PerturbationModel`):

- `ControlOptions`: what the robot's controller does: the admittance parameters (Table I's
  condition unless given, or some of its fields overridden by name), the time warp of eq. (4), the
  carry of a Grasp, the replay baseline, the passivity mode, the task runner's parameters; it
  applies itself to the task runner's parameters (`ControlOptions.runner_params_for`);
- `RunOptions`: how the run is carried out and kept: perception, recording, time limit. (No real-time pacing: the simulated robot runs as fast as it can, slower than real time
  on a loaded machine, where pacing would only report overruns; `run_plan(realtime=True)` paces a
  real robot.)

Every field is checked when the value is made; a bad one raises ParameterError naming it. The
names every caller shares (CONDITIONS, CARRY_MODES, PASSIVITY_MODES, PERCEPTIONS) are defined
here, once; this module loads no simulator (the experiments and the command line read it).
"""
from __future__ import annotations

import copy
import math
import os
from dataclasses import dataclass
from typing import Iterator, Mapping

from .._core import AdmittanceParams, ParameterError, TaskRunnerParams, TimeWarp

__all__ = ["CONDITIONS", "CARRY_MODES", "PASSIVITY_MODES", "PERCEPTIONS", "VISION_AXES", "ADMITTANCE_LAW_FIELDS",
           "ADMITTANCE_FIELDS", "TIME_WARP_FIELDS", "TABLE1_FIELDS", "Overrides", "ControlOptions", "RunOptions",
           "with_passivity", "force_band"]

#: The admittance conditions of Table I (`AdmittanceParams.paper`).
CONDITIONS = ("zero", "normal", "high")
#: The fields of the admittance law, eqs. (1)-(3) and the form of eq. (1), in the binding's order:
#: AdmittanceParams.fields() but the passivity layer on top of it (passivity, the tank's tank_*).
ADMITTANCE_LAW_FIELDS = tuple(name for name in AdmittanceParams.fields()
                              if name != "passivity" and not name.startswith("tank_"))
#: Where a Grasp's carry and a moving Support go (TaskRunnerParams.absolute_carry,
#: absolute_carry_height).
CARRY_MODES = ("relative", "absolute", "height")
#: `AdmittanceParams.passivity`: the paper's law, or the energy tank (docs/control.md).
PASSIVITY_MODES = ("off", "tank")
#: Grasp localisation: the head camera's look-and-move (the paper's) or the simulator's truth.
PERCEPTIONS = ("vision", "oracle")
#: The vision's tube-axis estimates (dlomimic.perception.AXIS_ESTIMATORS, spelled out so that this
#: module loads no perception; a test keeps them equal), the default first.
VISION_AXES = ("tube", "marker")
#: Scalar admittance parameters that may be overridden by name (eqs. 1-3) [kg, Ns/m, N/m, kg/m,
#: Ns/m^2, N/m^2, N/m, Ns/m]: the numbers of the law (not the rotational diagonals M_o, D_o, K_o,
#: nor the form).
ADMITTANCE_FIELDS = tuple(name for name in ADMITTANCE_LAW_FIELDS
                          if isinstance(getattr(AdmittanceParams(), name), float))
#: Time-warp parameters that may be overridden by name (eq. 4) [samples per cycle, samples per cycle, 1/m].
TIME_WARP_FIELDS = ("delta_tau", "delta_tau_min", "p_tau")
#: Fields that define a condition in Table I (with Sec. IV-B's m, d, k), a subset by meaning of
#: ADMITTANCE_FIELDS: the paper gives no floors, so k_min and d_min keep dlomimic's documented
#: defaults (0.1 k, 0.5 d) and overriding k also scales the saturation bound (test_experiments.py
#: checks the subset against the binding's fields).
TABLE1_FIELDS = ("m", "d", "k", "p_m", "p_d", "p_k")


class Overrides(Mapping):
    """Named absolute values that replace fields of a default (Table I's condition, the paper's
    time warp): a read-only, hashable mapping of finite floats in name order. Unknown names and
    values other than finite numbers raise ParameterError naming `owner`."""

    __slots__ = ("_items",)

    def __init__(self, values: Mapping[str, float], valid: tuple[str, ...], what: str, owner: str):
        for name, value in values.items():
            if name not in valid:
                raise ParameterError(f"{owner}: unknown {what} parameter {name!r}; valid: {', '.join(valid)}")
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
                raise ParameterError(f"{owner}: parameter {name} must be a finite number; got {value!r}")
        self._items = tuple((name, float(values[name])) for name in sorted(values))

    def __getitem__(self, name: str) -> float:
        for key, value in self._items:
            if key == name:
                return value
        raise KeyError(name)

    def __iter__(self) -> Iterator[str]:
        return (name for name, _ in self._items)

    def __len__(self) -> int:
        return len(self._items)

    def __hash__(self) -> int:
        return hash(self._items)

    def __repr__(self) -> str:
        return repr(dict(self._items))

    def __reduce__(self):
        return _overrides, (dict(self._items),)


def _overrides(values: dict) -> Overrides:
    """Unpickles an Overrides (its names were checked when it was made)."""
    result = Overrides.__new__(Overrides)
    result._items = tuple(sorted(values.items()))
    return result


def _check_type(owner: str, name: str, value, kind, what: str) -> None:
    if value is not None and not isinstance(value, kind):
        raise ParameterError(f"{owner}.{name} must be {what} or None, got {type(value).__name__}")


def _check_flag(owner: str, name: str, value) -> None:
    if not isinstance(value, bool):
        raise ParameterError(f"{owner}.{name} must be True or False, got {value!r}")


def force_band(owner: str, value, separator: str = ", ") -> tuple[float, float] | None:
    """`value` as an internal-force band (lower, upper) of floats [N]; None stays None. Anything
    but two finite numbers with lower <= upper raises ParameterError naming `owner`'s field."""
    if value is None:
        return None
    numbers = isinstance(value, (tuple, list)) and len(value) == 2 and all(
        isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v) for v in value)
    if not numbers or value[0] > value[1]:
        raise ParameterError(f"{owner}.internal_force_band must be (lower, upper): two finite forces [N] with "
                             f"lower <= upper, or None{separator}got {value!r}")
    return float(value[0]), float(value[1])


@dataclass(frozen=True)
class ControlOptions:
    """What the controller of an execution does (the defaults are the paper's)."""

    #: the variable admittance's parameters; a mapping {name: absolute value} (ADMITTANCE_FIELDS)
    #: overrides those fields of `AdmittanceParams.paper(condition)`; None: Table I's condition
    params: AdmittanceParams | Mapping[str, float] | None = None
    #: eq. (4)'s delta_tau, delta_tau_min, p_tau; a mapping (TIME_WARP_FIELDS) overrides those of
    #: the paper's; None: runner_params' (TaskRunnerParams.time_warp, the paper's 1.2, 0.2, 10)
    time_warp: TimeWarp | Mapping[str, float] | None = None
    #: a Grasp's carry and a moving Support: "relative" repeats the demonstrated displacement from
    #: where the arm really is; "absolute" goes to the demonstrated end pose in the base frame;
    #: "height" is relative in x and y and ends at the demonstrated end height (beyond the paper:
    #: the base error is planar, the height at which a lighter or stiffer tube is grasped is not)
    carry: str = "relative"
    #: the baseline of a pure position replay: each Manipulate commands its demonstrated poses at
    #: the demonstrated speed, ignoring the wrench (TaskRunnerParams.replay)
    replay: bool = False
    #: "off" | "tank" replaces `params.passivity` (tank: the energy tank at its default sizes,
    #: docs/control.md); None keeps the params' own
    passivity: str | None = None
    #: re-grasp retries per grasp after a failed verification (TaskRunnerParams.grasp_retries,
    #: beyond the paper); None: runner_params' own (default 0, the paper's single try)
    grasp_retries: int | None = None
    #: force-limited grasp descent: the Grasp closes where the measured |f| first exceeds this
    #: contact force [N] (GraspMotionParams.contact_force, beyond the paper); None: runner_params'
    #: own (default 0: off, the paper's descent to the grasp pose)
    grasp_contact_force: float | None = None
    #: internal-force regulation (TaskRunnerParams.internal_force_band, beyond the paper): while
    #: both hands hold the tube, the Support yields along the line between them so that f_int stays
    #: in (lower, upper) [N] (e.g. (-10, 10)), at the band's default gain and limits; None:
    #: runner_params' own (default off, the paper's position-controlled Support)
    internal_force_band: tuple[float, float] | None = None
    #: reference registration (TaskRunnerParams.register_references, beyond the paper): every
    #: Manipulate reference position moves by the x, y offset the plan's first vision-based grasp
    #: measured (located - demonstrated grasp position: the base error seen from the base);
    #: None: runner_params' own (default False, the references as demonstrated)
    register_references: bool | None = None
    #: the settle phase of every Manipulate (TaskRunnerParams.settle, beyond the paper): once its
    #: reference has ended, the haptic primitive integrates the remaining position error into its
    #: wrench reference (at most 20 N, for at most 10 s, until within 5 mm of the demonstrated end
    #: pose: SettleParams' defaults, docs/control.md), so that a contact that needs more force
    #: than demonstrated does not leave the hand F / K short; None: runner_params' own (default
    #: off, the paper's primitive)
    settle: bool | None = None
    #: TaskRunnerParams to start from (copied; the fields above override it); None: the defaults
    runner_params: TaskRunnerParams | None = None

    def __post_init__(self) -> None:
        for name, valid, what in (("params", ADMITTANCE_FIELDS, "admittance"), ("time_warp", TIME_WARP_FIELDS, "time-warp")):
            value = getattr(self, name)
            if isinstance(value, Mapping):  # no override is the default itself
                object.__setattr__(self, name, Overrides(value, valid, what, f"ControlOptions.{name}") or None)
        _check_type("ControlOptions", "params", self.params, (AdmittanceParams, Overrides),
                    "a dlomimic.AdmittanceParams, a mapping of overrides")
        _check_type("ControlOptions", "time_warp", self.time_warp, (TimeWarp, Overrides),
                    "a dlomimic.TimeWarp, a mapping of overrides")
        _check_type("ControlOptions", "runner_params", self.runner_params, TaskRunnerParams,
                    "a dlomimic.core.TaskRunnerParams")
        if self.carry not in CARRY_MODES:
            raise ParameterError(f"ControlOptions.carry must be one of {', '.join(CARRY_MODES)}; got {self.carry!r}")
        _check_flag("ControlOptions", "replay", self.replay)
        if self.grasp_retries is not None and (isinstance(self.grasp_retries, bool) or not isinstance(self.grasp_retries, int)
                                               or self.grasp_retries < 0):
            raise ParameterError(f"ControlOptions.grasp_retries must be an int >= 0 or None, got {self.grasp_retries!r}")
        if self.grasp_contact_force is not None and (
                isinstance(self.grasp_contact_force, bool) or not isinstance(self.grasp_contact_force, (int, float))
                or not (math.isfinite(self.grasp_contact_force) and self.grasp_contact_force >= 0)):
            raise ParameterError(f"ControlOptions.grasp_contact_force must be a finite number of N >= 0 or None, "
                                 f"got {self.grasp_contact_force!r}")
        object.__setattr__(self, "internal_force_band", force_band("ControlOptions", self.internal_force_band))
        if self.register_references is not None:
            _check_flag("ControlOptions", "register_references", self.register_references)
        if self.settle is not None:
            _check_flag("ControlOptions", "settle", self.settle)
        if self.passivity is not None and self.passivity not in PASSIVITY_MODES:
            raise ParameterError(f"ControlOptions.passivity must be one of {', '.join(PASSIVITY_MODES)} or None; "
                                 f"got {self.passivity!r}")

    def admittance(self, condition: str) -> AdmittanceParams:
        """The admittance parameters of an execution in `condition`, with the passivity mode."""
        params = self.params
        if params is None or isinstance(params, Overrides):
            paper = AdmittanceParams.paper(condition)
            if params is None:
                params = paper
            else:
                floors = set(ADMITTANCE_FIELDS) - set(TABLE1_FIELDS)  # not Table I's: their defaults follow k, d
                values = {name: getattr(paper, name) for name in ADMITTANCE_LAW_FIELDS if name not in floors}
                params = AdmittanceParams(**(values | dict(params)), passivity=self.passivity or paper.passivity)
        return with_passivity(params, self.passivity)

    def warp(self) -> TimeWarp | None:
        """The time warp of eq. (4): `time_warp` itself, the paper's with the overrides, or None
        (the runner's own)."""
        if isinstance(self.time_warp, Overrides):
            paper = TimeWarp()
            return TimeWarp(**({name: float(getattr(paper, name)) for name in TIME_WARP_FIELDS} | dict(self.time_warp)))
        return self.time_warp

    def runner_params_for(self, condition: str) -> TaskRunnerParams:
        """The task runner's parameters of an execution in `condition`: a copy of `runner_params`
        (or the defaults) with every field of these options applied."""
        rp = copy.copy(self.runner_params) if self.runner_params is not None else TaskRunnerParams()
        rp.admittance = self.admittance(condition)
        warp = self.warp()
        if warp is not None:
            rp.time_warp = warp
        rp.replay = self.replay
        if self.grasp_retries is not None:
            rp.grasp_retries = self.grasp_retries
        if self.grasp_contact_force is not None:
            rp.grasp.contact_force = float(self.grasp_contact_force)  # rp is a copy: in place
        if self.internal_force_band is not None:
            band = copy.copy(rp.internal_force_band)  # runner_params' gain and limits
            band.enabled = True
            band.lower, band.upper = self.internal_force_band
            rp.internal_force_band = band
        if self.register_references is not None:
            rp.register_references = self.register_references
        if self.settle is not None:
            rp.settle.enabled = self.settle  # rp is a copy: in place, runner_params' gain and limits kept
        rp.absolute_carry = self.carry == "absolute"
        rp.absolute_carry_height = self.carry == "height"
        return rp


@dataclass(frozen=True)
class RunOptions:
    """How an execution is carried out and what it keeps."""

    #: grasp localisation, one of PERCEPTIONS: "vision" (the paper's look-and-move with the head
    #: camera) or "oracle" (the simulator's true marker pose: perfect perception)
    perception: str = "vision"
    #: HDF5 file for the execution in the demonstration schema (+ /execution, /primitives, sim
    #: attrs constraint_1/2, `dlomimic.recording.execution`); None: not recorded
    record: str | os.PathLike | None = None
    #: replace an existing `record` file (refused otherwise, before anything runs)
    overwrite: bool = False
    #: robot-time limit [s]; None: 2.5 x the demonstration + 60 s
    timeout: float | None = None
    #: the vision's tube-axis estimate (`VisionLocator(axis=...)`, `dlomimic.perception.AXIS_ESTIMATORS`):
    #: "tube" (the tube-refined M-estimator fit, with the scene's marker width for half-hidden
    #: markers) or "marker" (the marker's own points alone, the estimate of the results committed
    #: before the tube-refined one became the default)
    vision_axis: str = "tube"

    def __post_init__(self) -> None:
        if self.perception not in PERCEPTIONS:
            raise ParameterError(f"RunOptions.perception must be 'vision' or 'oracle'; got {self.perception!r}")
        _check_type("RunOptions", "record", self.record, (str, os.PathLike), "a path")
        _check_flag("RunOptions", "overwrite", self.overwrite)
        if self.vision_axis not in VISION_AXES:
            raise ParameterError(f"RunOptions.vision_axis must be one of {', '.join(VISION_AXES)}; "
                                 f"got {self.vision_axis!r}")
        if self.timeout is not None and (isinstance(self.timeout, bool) or not isinstance(self.timeout, (int, float))
                                         or not (math.isfinite(self.timeout) and self.timeout > 0)):
            raise ParameterError(f"RunOptions.timeout must be a finite number of seconds > 0 or None, "
                                 f"got {self.timeout!r}")


def with_passivity(params: AdmittanceParams, passivity: str | None) -> AdmittanceParams:
    """params with `passivity` ("off" | "tank", the tank at its default sizes); None: params itself."""
    if passivity is None or passivity == params.passivity:
        return params
    law = {name: getattr(params, name) for name in ADMITTANCE_LAW_FIELDS}
    return AdmittanceParams(**law, passivity=passivity)
