"""Trial specifications: what one trial runs, a stable key for the cache, and the real trial function.

A trial is one autonomous execution of the demonstrated task under one condition and one seeded
perturbation. `TrialSpec` is a plain, picklable value: the demonstration, the condition, the seed
and the options of its execution as one `TrialOptions` (the error model `PerturbationModel`, the
controller `ControlOptions`, the run `RunOptions` and the scene's overrides). Its key, the cache's
identity of the trial, names the options' fields that differ from their defaults, so a new option
enters the key of the trials that use it and leaves every other key as it was. The trial function
`run_execution_trial(spec) -> dict` calls `dlomimic.execute` with the options in
whatever process runs it (a local worker process or a Dask worker) and returns the JSON-able
outcome (`ExecutionResult.to_dict()`).

Paired design: the perturbation of a trial is a function of its seed only, so trial i of every
condition uses seed `first_seed + i` and sees the same platform placement (as the paper positioned
the platform once for all conditions).
"""
from __future__ import annotations

import dataclasses
import hashlib
import json
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, Iterator, Mapping, Sequence

from .._core import AdmittanceParams, ParameterError, RunReason
from .._core import sim as _sim
from ..execution.options import (ADMITTANCE_FIELDS, CARRY_MODES, CONDITIONS, PASSIVITY_MODES, TIME_WARP_FIELDS,
                                 ControlOptions, Overrides, RunOptions)
from ..execution.perturbation import DEPTH_NOISE, ERROR_DIRECTIONS, PerturbationModel

__all__ = [
    "CONDITIONS",
    "TABLE2_CONDITIONS",
    "ERROR_DIRECTIONS",
    "CARRY_MODES",
    "ADMITTANCE_FIELDS",
    "TIME_WARP_FIELDS",
    "TrialOptions",
    "TrialSpec",
    "TrialFunction",
    "demo_digest",
    "file_sha256",
    "paired_specs",
    "admittance_params",
    "time_warp",
    "split_overrides",
    "run_execution_trial",
    "load_trial_function",
    "PASSIVITY_MODES",
]

#: Table II rows: the three conditions of Table I and the pure position replay baseline.
TABLE2_CONDITIONS = CONDITIONS + ("replay",)

#: A trial function: TrialSpec -> JSON-able dict with at least constraint_1, constraint_2, success,
#: time_s, peak_force_n, status (what `ExecutionResult.to_dict()` holds).
TrialFunction = Callable[["TrialSpec"], Mapping[str, Any]]

#: The option values of a trial, by their TrialOptions field.
_OPTIONS = (("perturbation", PerturbationModel), ("control", ControlOptions), ("run", RunOptions))
#: A field's name in a trial's key and spec dict is its own, but for these.
_RENAMED = {("perturbation", "direction"): "error_direction"}
#: Fields that are not part of a trial's identity: the replay is the condition's, the recording
#: changes nothing of the outcome.
_NOT_IDENTITY = {("control", "replay"), ("run", "record"), ("run", "overwrite")}
#: Values that run exactly what the field's default runs: stored as the default, so that the key
#: of the same execution is the same whichever way it was asked for.
_AS_DEFAULT = {("control", "passivity"): "off", ("control", "grasp_retries"): 0,
               ("control", "grasp_contact_force"): 0.0, ("control", "register_references"): False,
               ("control", "settle"): False,
               ("perturbation", "depth_noise"): DEPTH_NOISE}


#: The value a key leaves out where it is not the field's default: the vision's axis estimate is
#: the tube-refined fit by default, but the trial lines committed before it became the default
#: ran the marker-only estimate and their keys leave it out; so a key without `vision_axis` is a
#: marker-only trial and a tube-refined one names it.
_KEY_DEFAULTS = {("run", "vision_axis"): "marker"}


def _fields() -> Iterator[tuple[str, str, str, Any, dataclasses.Field]]:
    """(option, field, name in the key, default, dataclass field) of every option field."""
    for option, kind in _OPTIONS:
        for f in dataclasses.fields(kind):
            yield option, f.name, _RENAMED.get((option, f.name), f.name), f.default, f


@dataclass(frozen=True)
class TrialOptions:
    """The options of a trial's execution (everything but the demonstration, the condition and
    the seed): what a study's runner takes once for all its trials. The fields are checked and
    canonical: overrides by name for the admittance and the time warp (a trial's key names
    them), values that run as the default stored as the default; anything a key cannot name (a
    `runner_params`, an AdmittanceParams or TimeWarp object, a recording path: that is
    `TrialSpec.record`) raises ParameterError."""

    perturbation: PerturbationModel = PerturbationModel()  #: the error model (Sec. IV-B)
    control: ControlOptions = ControlOptions()  #: the controller (replay: the condition's)
    run: RunOptions = RunOptions()  #: perception and the vision's axis estimate
    #: the execution's scene overrides (`dlomimic.simulation.scene.execution_scene`): SceneParams field ->
    #: absolute value, applied to the demonstration's scene for the execution only
    scene: Mapping[str, float] = field(default_factory=dict)

    def __post_init__(self) -> None:
        for option, kind in _OPTIONS:
            if not isinstance(getattr(self, option), kind):
                raise ParameterError(f"TrialOptions.{option} must be a dlomimic.{kind.__name__}; "
                                     f"got {type(getattr(self, option)).__name__}")
        control = self.control
        if control.runner_params is not None:
            raise ParameterError("TrialOptions.control.runner_params must be None: a trial's key names its options "
                                 "field by field")
        for name in ("params", "time_warp"):
            if getattr(control, name) is not None and not isinstance(getattr(control, name), Overrides):
                raise ParameterError(f"TrialOptions.control.{name} must be overrides by name ({{name: value}}, "
                                     f"a trial's key names them) or None; got {type(getattr(control, name)).__name__}")
        if control.replay:
            raise ParameterError("TrialOptions.control.replay must be False: the replay baseline is the trial's "
                                 "condition \"replay\"")
        if self.run.record is not None:
            raise ParameterError("TrialOptions.run.record must be None: a trial's recording is TrialSpec.record")
        canonical = {}
        for option, name, _, default, f in _fields():
            value = getattr(getattr(self, option), name)
            if (option, name) in _AS_DEFAULT and value == _AS_DEFAULT[(option, name)]:
                value = default
            if isinstance(value, int) and not isinstance(value, bool) and "float" in str(f.type):
                value = float(value)
            if value is not getattr(getattr(self, option), name):
                canonical.setdefault(option, {})[name] = value
        for option, values in canonical.items():
            object.__setattr__(self, option, dataclasses.replace(getattr(self, option), **values))
        known = _sim.SceneParams().to_dict()
        for name, value in self.scene.items():
            if name not in known:
                raise ParameterError(f"TrialOptions.scene: unknown SceneParams field {name!r}")
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
                raise ParameterError(f"TrialOptions.scene: {name!r} must be a SceneParams field with a finite number; "
                                     f"got {value!r}")
        object.__setattr__(self, "scene", {k: self.scene[k] for k in sorted(self.scene)})

    def __hash__(self) -> int:
        return hash(json.dumps(self.identity(), sort_keys=True))

    def identity(self) -> dict:
        """The options' part of a trial's key: the fields that differ from their defaults, by
        their key names (`params` and `time_warp` always, as dicts of the overridden fields;
        `base_error` always, None unless the base error's bound or its direction is not the
        paper's, and then with `error_direction`; `scene` only when set)."""
        model = self.perturbation
        paper_error = (model.base_error == PerturbationModel.base_error and model.direction == PerturbationModel.direction)
        identity: dict[str, Any] = {"params": dict(self.control.params or {}),
                                    "time_warp": dict(self.control.time_warp or {}),
                                    "base_error": None if paper_error else model.base_error}
        if not paper_error:
            identity["error_direction"] = model.direction
        for option, name, key, default, _ in _fields():
            if (option, name) in _NOT_IDENTITY or key in identity or (option, name) == ("perturbation", "base_error"):
                continue
            value = getattr(getattr(self, option), name)
            if value != _KEY_DEFAULTS.get((option, name), default):
                identity[key] = list(value) if isinstance(value, tuple) else value
        if self.scene:
            identity["scene"] = dict(self.scene)
        return identity

    def shown(self) -> dict:
        """`identity()` against the options' own defaults rather than the key's (`_KEY_DEFAULTS`):
        the fields a repr or a label names."""
        shown = self.identity()
        for (option, name), _ in _KEY_DEFAULTS.items():
            key = _RENAMED.get((option, name), name)
            value = getattr(getattr(self, option), name)
            shown.pop(key, None)
            if value != getattr(type(getattr(self, option))(), name):
                shown[key] = value
        return shown

    @classmethod
    def from_fields(cls, fields: Mapping[str, Any], owner: str = "TrialOptions") -> "TrialOptions":
        """The options of a trial's fields by their key names (a key's, or a trial line's spec
        dict; None: the default); an unknown name raises ParameterError."""
        values: dict[str, dict] = {option: {} for option, _ in _OPTIONS}
        names = {key: (option, name) for option, name, key, _, _ in _fields()}
        for key, value in fields.items():
            if key == "scene":
                continue
            if key not in names:
                raise ParameterError(f"{owner}: unknown field {key!r}; valid: {', '.join(sorted(names))}, scene")
            if value is not None:
                option, name = names[key]
                values[option][name] = value
        for (option, name), value in _KEY_DEFAULTS.items():
            values[option].setdefault(name, value)
        kinds = dict(_OPTIONS)
        return cls(**{option: kinds[option](**values[option]) for option in values}, scene=dict(fields.get("scene") or {}))

    def check_paper_base_error(self, study: str) -> None:
        """ParameterError unless the base error is the paper's: `study` sets it trial by trial."""
        model = self.perturbation
        if model.base_error != PerturbationModel.base_error or model.direction != PerturbationModel.direction:
            raise ParameterError(f"{study} sets the base error and its direction of every trial: leave "
                                 f"TrialOptions.perturbation.base_error and .direction at the paper's; got "
                                 f"{model.base_error!r}, {model.direction!r}")

    def at_base_error(self, base_error: float, direction: str) -> "TrialOptions":
        """These options with a base error of bound `base_error` [m] shaped by `direction`."""
        return dataclasses.replace(self, perturbation=dataclasses.replace(self.perturbation, base_error=base_error,
                                                                          direction=direction))

    def fields(self) -> dict:
        """The options by their key names: `identity()` (what `from_fields` reads back)."""
        return self.identity()


@dataclass(frozen=True)
class TrialSpec:
    """One trial: a Table II row ("zero", "normal", "high" or "replay") with its seed and options."""

    demo: str  #: path of the demonstration HDF5 file
    condition: str  #: "zero" | "normal" | "high" | "replay"
    seed: int  #: perturbation seed (paired across conditions)
    demo_sha256: str = ""  #: digest of the demonstration file: results of another demo never match
    options: TrialOptions = TrialOptions()  #: the execution's options
    record: str | None = None  #: path where the execution HDF5 is saved (not part of the key)

    def __post_init__(self) -> None:
        if self.condition not in TABLE2_CONDITIONS:
            raise ParameterError(
                f"TrialSpec.condition must be one of {', '.join(TABLE2_CONDITIONS)}; got {self.condition!r}")
        if isinstance(self.seed, bool) or not isinstance(self.seed, int) or self.seed < 0:
            raise ParameterError(f"TrialSpec.seed must be a non-negative int; got {self.seed!r}")
        if not isinstance(self.options, TrialOptions):
            raise ParameterError(f"TrialSpec.options must be a TrialOptions; got {type(self.options).__name__}")

    @property
    def key(self) -> str:
        """Stable identity of the trial (everything that changes its outcome, not the demo's path
        nor where it is recorded): the cache looks trials up by it."""
        identity = {"demo_sha256": self.demo_sha256, "condition": self.condition, "seed": self.seed}
        return json.dumps(identity | self.options.identity(), sort_keys=True, separators=(",", ":"))

    def __repr__(self) -> str:
        identity = self.options.shown()
        extra = [f"{k}={v:g}" for k, v in {**identity.pop("params"), **identity.pop("time_warp")}.items()]
        base_error = identity.pop("base_error")
        if base_error is not None:
            extra.append(f"base_error {base_error:g} m")
        scene = identity.pop("scene", {})
        extra += [f"{name} {tuple(value) if isinstance(value, list) else value}" for name, value in identity.items()]
        extra += [f"{k}={v:g}" for k, v in scene.items()]
        return f"TrialSpec({self.condition}, seed {self.seed}, {self.demo}" + "".join(f", {e}" for e in extra) + ")"

    def to_dict(self) -> dict:
        """The spec as a trial line stores it: demo, condition, seed, demo_sha256, record and the
        options' fields by their key names (`TrialOptions.fields`), JSON-able."""
        return {"demo": self.demo, "condition": self.condition, "seed": self.seed, "demo_sha256": self.demo_sha256,
                "record": self.record} | self.options.fields()

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> "TrialSpec":
        """The spec of `to_dict`'s dict, of a trial line's spec or of a key's fields (with a demo)."""
        own = ("demo", "condition", "seed", "demo_sha256", "record")
        missing = [name for name in own[:3] if name not in data]
        if missing:
            raise ParameterError(f"TrialSpec.from_dict: no {', '.join(missing)}")
        return cls(**{k: data[k] for k in own if k in data},
                   options=TrialOptions.from_fields({k: v for k, v in data.items() if k not in own}, "TrialSpec"))

    def perturbation_model(self) -> PerturbationModel:
        """The error model of this trial (`dlomimic.PerturbationModel`)."""
        return self.options.perturbation

    def control_options(self) -> ControlOptions:
        """The controller of this trial (`dlomimic.ControlOptions`): the options' with the replay
        baseline for the "replay" row."""
        return dataclasses.replace(self.options.control, replay=self.condition == "replay")

    def run_options(self) -> RunOptions:
        """How this trial runs (`dlomimic.RunOptions`): the options' with its recording."""
        return dataclasses.replace(self.options.run, record=self.record)

    @property
    def execution_condition(self) -> str:
        """The Table I condition the execution runs (the replay baseline runs "normal")."""
        return "normal" if self.condition == "replay" else self.condition


#: What of a demonstration file its digest covers: the root attributes an execution reads (the
#: scene and the sample rate) and every dataset outside the groups below, which hold what the
#: execution never reads (the simulator's ground truth, the low-rate state for rendering).
DIGEST_ATTRS = ("rate_hz", "scene")
DIGEST_EXCLUDED_GROUPS = ("sim", "sim_state")


def demo_digest(path: str | Path) -> str:
    """SHA-256 (hex) of what a demonstration gives an execution: its `scene` and `rate_hz`
    attributes and every recorded stream (name, dtype, shape, bytes, in name order), not its
    `created` timestamp, version or schema attributes, nor the `sim`/`sim_state` groups. It ties
    cached trial results to the demonstration they came from, so that the same demonstration
    recorded again (on a fresh machine, by a build that also records more ground truth) continues
    from committed trial lines; a file SHA would differ in the timestamp alone. Trial lines keyed by
    the file SHA (`file_sha256`) are re-keyed by tools/rekey_trials.py."""
    import h5py
    import numpy as np

    digest = hashlib.sha256()

    def feed(*parts) -> None:
        for part in parts:
            data = part if isinstance(part, bytes) else str(part).encode()
            digest.update(len(data).to_bytes(8, "little") + data)

    try:
        with h5py.File(path, "r") as f:
            for key in DIGEST_ATTRS:
                if key in f.attrs:
                    value = f.attrs[key]
                    feed("attr", key, value if isinstance(value, (str, bytes)) else np.asarray(value).tobytes())
            names: list[str] = []
            f.visit(names.append)
            for name in sorted(names):
                if name.split("/")[0] in DIGEST_EXCLUDED_GROUPS or not isinstance(f[name], h5py.Dataset):
                    continue
                array = np.ascontiguousarray(f[name][()])
                feed("dataset", name, array.dtype.str, array.shape, array.tobytes())
    except (OSError, KeyError, ValueError, RuntimeError) as error:
        raise ParameterError(f"cannot read the demonstration {str(path)!r}: {error}") from None
    return digest.hexdigest()


def file_sha256(path: str | Path) -> str:
    """SHA-256 of a file's bytes, hex (the demo digest of the oldest trial keys)."""
    digest = hashlib.sha256()
    try:
        with open(path, "rb") as stream:
            for chunk in iter(lambda: stream.read(1 << 20), b""):
                digest.update(chunk)
    except OSError as error:
        raise ParameterError(f"cannot read the demonstration {str(path)!r}: {error}") from None
    return digest.hexdigest()


def paired_specs(demo: str | Path, conditions: Sequence[str], trials: int, *, first_seed: int = 0,
                 demo_sha256: str | None = None, options: TrialOptions = TrialOptions()) -> list[TrialSpec]:
    """`trials` specs per condition on the same seeds first_seed .. first_seed + trials - 1, trial-major
    (seed 0 of every condition first) so that an interrupted run has paired data for what it finished."""
    if isinstance(trials, bool) or not isinstance(trials, int) or trials < 1:
        raise ParameterError(f"trials must be an int >= 1; got {trials!r}")
    if not conditions:
        raise ParameterError("conditions must not be empty")
    sha = demo_digest(demo) if demo_sha256 is None else demo_sha256
    return [TrialSpec(demo=str(demo), condition=condition, seed=first_seed + i, demo_sha256=sha, options=options)
            for i in range(trials) for condition in conditions]


def split_overrides(values: Mapping[str, float]) -> dict[str, dict[str, float]]:
    """{"params": the admittance overrides, "time_warp": the time-warp ones} of {name: value}
    (ControlOptions' keyword arguments)."""
    return {"params": {n: v for n, v in values.items() if n in ADMITTANCE_FIELDS},
            "time_warp": {n: v for n, v in values.items() if n in TIME_WARP_FIELDS}}


def base_value(name: str, condition: str) -> float:
    """The value parameter `name` has in `condition` (Table I, or the time warp's paper defaults)."""
    from .._core import TimeWarp

    if name in ADMITTANCE_FIELDS:
        return float(getattr(AdmittanceParams.paper("normal" if condition == "replay" else condition), name))
    if name in TIME_WARP_FIELDS:
        return float(getattr(TimeWarp(), name))
    raise ParameterError(
        f"unknown parameter {name!r}; valid: {', '.join(ADMITTANCE_FIELDS + TIME_WARP_FIELDS)}")


def admittance_params(spec: TrialSpec):
    """The AdmittanceParams of a spec: Table I's condition with the overrides applied; None when the
    spec has no override (execute then uses AdmittanceParams.paper(condition) itself)."""
    control = spec.control_options()
    return control.admittance(spec.execution_condition) if control.params else None


def time_warp(spec: TrialSpec):
    """The TimeWarp of a spec (paper defaults with the overrides), None without overrides."""
    control = spec.control_options()
    return control.warp() if control.time_warp else None


def run_execution_trial(spec: TrialSpec) -> dict:
    """The real trial: `dlomimic.execute` on the spec, as a JSON-able dict. A session
    interrupted by Ctrl-C or SIGTERM raises KeyboardInterrupt instead (no outcome to store)."""
    from ..execution import simulated as execution

    scene = None
    if spec.options.scene:
        from ..recording.demonstration import Demonstration
        from ..simulation.scene import execution_scene

        demo = Demonstration.load(spec.demo)
        scene = execution_scene(demo.scene, spec.options.scene)
    result = execution.execute(spec.demo if scene is None else demo, spec.execution_condition, spec.seed,
                               perturbation=spec.perturbation_model(), control=spec.control_options(),
                               run=spec.run_options(), scene=scene)
    if result.reason == RunReason.interrupted:
        # The session stopped on Ctrl-C / SIGTERM (run_plan ends a robot's session cleanly): not an
        # outcome of the trial. Raised on, the runner stores what finished and stops.
        raise KeyboardInterrupt(f"{spec!r} interrupted at {result.time_s:.1f} s of robot time; not stored")
    return normalize_result(result.to_dict(), spec)


def normalize_result(result: Mapping[str, Any], spec: TrialSpec) -> dict:
    """ExecutionResult.to_dict() plus the names the statistics read: `success` (both constraints
    at the end), `peak_force_n` (from `peak_force` [N]), `status` (the runner's stop `reason`) and,
    for results that have `constraint_events` but predate them, each insertion on its own
    (`constraint_<i>_time_s`, `_step`, `_lost`, `dlomimic.execution.insertions`); the condition is the
    Table II row (the replay baseline runs execute with condition "normal")."""
    from ..execution.insertions import insertion_fields

    out = dict(result)
    if "constraint_events" in out and "constraint_1_time_s" not in out:
        out |= insertion_fields(out["constraint_events"])
    out["condition"] = spec.condition
    out.setdefault("success", bool(out["constraint_1"]) and bool(out["constraint_2"]))
    if "peak_force_n" not in out and "peak_force" in out:
        out["peak_force_n"] = out["peak_force"]
    if "status" not in out:
        out["status"] = str(out.get("reason", ""))
    return out


def load_trial_function(text: str | None) -> TrialFunction:
    """The trial function named `module:function` (same contract as `run_execution_trial`; e.g. a
    cheap stand-in in tests), or `run_execution_trial` for None / ""."""
    import importlib

    if not text:
        return run_execution_trial
    module, _, name = text.partition(":")
    try:
        return getattr(importlib.import_module(module), name)
    except (ImportError, AttributeError, ValueError) as error:
        raise ParameterError(f"trial function {text!r} cannot be imported (expected module:function): "
                             f"{error}") from None
