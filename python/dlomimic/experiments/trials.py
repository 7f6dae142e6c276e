"""Trial specifications: what one trial runs, a stable key for the cache, and the real trial function.

A trial is one autonomous execution of the demonstrated task under one condition and one seeded
perturbation. `TrialSpec` is a plain, picklable, JSON-able value; it builds the typed options of
its execution (`perturbation_model()`, `control_options()`, `run_options()`), and the trial
function `run_execution_trial(spec) -> dict` calls `dlomimic.execution.execute` with them in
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
from typing import Any, Callable, Mapping, Sequence

from .._core import AdmittanceParams, ParameterError, RunReason
from .._core import sim as _sim
from ..execution_options import (ADMITTANCE_LAW_FIELDS, CARRY_MODES, CONDITIONS, PASSIVITY_MODES, PERCEPTIONS,
                                 VISION_AXES, _check_flag, force_band)
from ..perturbation import DEPTH_NOISE, ERROR_DIRECTIONS, camera_noise

__all__ = [
    "CONDITIONS",
    "TABLE2_CONDITIONS",
    "ERROR_DIRECTIONS",
    "CARRY_MODES",
    "ADMITTANCE_FIELDS",
    "TIME_WARP_FIELDS",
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
#: Scalar admittance parameters a sweep may vary (eqs. 1-3) [kg, Ns/m, N/m, kg/m, Ns/m^2, N/m^2, N/m, Ns/m]:
#: the numbers of the law (not the rotational diagonals M_o, D_o, K_o, nor the form).
ADMITTANCE_FIELDS = tuple(name for name in ADMITTANCE_LAW_FIELDS
                          if isinstance(getattr(AdmittanceParams(), name), float))
#: Time-warp parameters a sweep may vary (eq. 4) [samples per cycle, samples per cycle, 1/m].
TIME_WARP_FIELDS = ("delta_tau", "delta_tau_min", "p_tau")
#: Fields that define a condition in Table I (with Sec. IV-B's m, d, k), a subset by meaning of
#: ADMITTANCE_FIELDS: the paper gives no floors, so k_min and d_min keep dlomimic's documented
#: defaults (0.1 k, 0.5 d) and scaling k also scales the saturation bound (test_experiments.py
#: checks the subset against the binding's fields).
_TABLE1_FIELDS = ("m", "d", "k", "p_m", "p_d", "p_k")

#: A trial function: TrialSpec -> JSON-able dict with at least constraint_1, constraint_2, success,
#: time_s, peak_force_n, status (what `ExecutionResult.to_dict()` holds).
TrialFunction = Callable[["TrialSpec"], Mapping[str, Any]]


@dataclass(frozen=True)
class TrialSpec:
    """One trial. `condition` is a Table II row ("zero", "normal", "high" or "replay"); the override
    dicts hold ABSOLUTE values (scale factors are resolved before a spec is made)."""

    demo: str  #: path of the demonstration HDF5 file
    condition: str  #: "zero" | "normal" | "high" | "replay"
    seed: int  #: perturbation seed (paired across conditions)
    demo_sha256: str = ""  #: digest of the demonstration file: results of another demo never match
    params: Mapping[str, float] = field(default_factory=dict)  #: admittance overrides, ADMITTANCE_FIELDS
    time_warp: Mapping[str, float] = field(default_factory=dict)  #: time-warp overrides, TIME_WARP_FIELDS
    base_error: float | None = None  #: bound of the base positioning error [m]; None: the paper's 0.01
    error_direction: str | None = None  #: its shape (execution.ERROR_DIRECTIONS); None: the paper's "box"
    carry: str | None = None  #: execute's carry ("relative" | "absolute"); None: its default, relative
    record: str | None = None  #: path where the execution HDF5 is saved (not part of the key)
    perception: str | None = None  #: execute's grasp perception ("vision" | "oracle"); None: its default
    #: execute's passivity ("tank"); None or "off": the paper's law. "off" is stored as None, since it
    #: computes exactly what runs before the option existed did (their cached results stay valid).
    passivity: str | None = None
    #: execute's compliant phases beyond the paper (ControlOptions): re-grasp retries, the
    #: force-limited grasp descent's contact force [N]; None: off (the paper's position control)
    grasp_retries: int | None = None
    grasp_contact_force: float | None = None
    #: the Support's internal-force band (lower, upper) [N] (ControlOptions.internal_force_band);
    #: None: off. In the key only when set, as a list [lower, upper].
    internal_force_band: tuple[float, float] | None = None
    #: the reference registration (ControlOptions.register_references); None: off. False is
    #: stored as None (the same execution), so the key has it only when True.
    register_references: bool | None = None
    #: the vision's tube-axis estimate (RunOptions.vision_axis); None: "marker", stored as None (the
    #: same execution), so the key has it only when it is another estimate
    vision_axis: str | None = None
    #: the head camera's depth noise std [m] (PerturbationModel.depth_noise); None: the default
    #: (DEPTH_NOISE, 2 mm), which is stored as None (the same execution), so the key has it only
    #: when it is another value
    depth_noise: float | None = None
    #: the head camera's depth-sensor model (PerturbationModel.sensor, a dlomimic.sim.SENSOR_PRESETS
    #: name) instead of the Gaussian depth noise; None: off. In the key only when set.
    sensor: str | None = None
    #: the execution's scene overrides (`dlomimic.scene.execution_scene`): SceneParams field ->
    #: absolute value, applied to the demonstration's scene for the execution only; in the key
    #: under "scene" only when set
    scene: Mapping[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        if self.condition not in TABLE2_CONDITIONS:
            raise ParameterError(
                f"TrialSpec.condition must be one of {', '.join(TABLE2_CONDITIONS)}; got {self.condition!r}")
        if isinstance(self.seed, bool) or not isinstance(self.seed, int) or self.seed < 0:
            raise ParameterError(f"TrialSpec.seed must be a non-negative int; got {self.seed!r}")
        for name in self.params:
            if name not in ADMITTANCE_FIELDS:
                raise ParameterError(
                    f"unknown admittance parameter {name!r}; valid: {', '.join(ADMITTANCE_FIELDS)}")
        for name in self.time_warp:
            if name not in TIME_WARP_FIELDS:
                raise ParameterError(
                    f"unknown time-warp parameter {name!r}; valid: {', '.join(TIME_WARP_FIELDS)}")
        for name, value in {**self.params, **self.time_warp}.items():
            if not isinstance(value, (int, float)) or not math.isfinite(value):
                raise ParameterError(f"parameter {name} must be a finite number; got {value!r}")
        if self.perception is not None and self.perception not in PERCEPTIONS:
            raise ParameterError(f"TrialSpec.perception must be 'vision', 'oracle' or None; got {self.perception!r}")
        if self.error_direction is not None and self.error_direction not in ERROR_DIRECTIONS:
            raise ParameterError(f"TrialSpec.error_direction must be one of {', '.join(ERROR_DIRECTIONS)} "
                                 f"or None; got {self.error_direction!r}")
        if self.carry is not None and self.carry not in CARRY_MODES:
            raise ParameterError(f"TrialSpec.carry must be one of {', '.join(CARRY_MODES)} or None; "
                                 f"got {self.carry!r}")
        if self.passivity is not None and self.passivity not in PASSIVITY_MODES:
            raise ParameterError(f"TrialSpec.passivity must be one of {', '.join(PASSIVITY_MODES)} or None; "
                                 f"got {self.passivity!r}")
        if self.passivity == "off":
            object.__setattr__(self, "passivity", None)
        if self.grasp_retries is not None and (isinstance(self.grasp_retries, bool) or not isinstance(self.grasp_retries, int)
                                               or self.grasp_retries < 0):
            raise ParameterError(f"TrialSpec.grasp_retries must be an int >= 0 or None; got {self.grasp_retries!r}")
        if self.grasp_contact_force is not None and not (
                isinstance(self.grasp_contact_force, (int, float)) and not isinstance(self.grasp_contact_force, bool)
                and math.isfinite(self.grasp_contact_force) and self.grasp_contact_force >= 0.0):
            raise ParameterError(f"TrialSpec.grasp_contact_force must be >= 0 N or None; got {self.grasp_contact_force!r}")
        # 0 is the paper's behaviour, the same trial as None (cached results stay valid).
        if self.grasp_retries == 0:
            object.__setattr__(self, "grasp_retries", None)
        if self.grasp_contact_force is not None:
            object.__setattr__(self, "grasp_contact_force", float(self.grasp_contact_force) or None)
        object.__setattr__(self, "internal_force_band", force_band("TrialSpec", self.internal_force_band, "; "))
        if self.register_references is not None:
            _check_flag("TrialSpec", "register_references", self.register_references)
        if self.vision_axis is not None and self.vision_axis not in VISION_AXES:
            raise ParameterError(f"TrialSpec.vision_axis must be one of {', '.join(VISION_AXES)} or None; "
                                 f"got {self.vision_axis!r}")
        if self.vision_axis == VISION_AXES[0]:
            object.__setattr__(self, "vision_axis", None)
        if self.register_references is False:
            object.__setattr__(self, "register_references", None)
        if self.depth_noise is not None or self.sensor is not None:
            camera_noise(self.depth_noise, self.sensor, "TrialSpec")
        if self.depth_noise is not None:
            object.__setattr__(self, "depth_noise", float(self.depth_noise))
        if self.depth_noise == DEPTH_NOISE:
            object.__setattr__(self, "depth_noise", None)
        if self.base_error is not None and not (math.isfinite(self.base_error) and self.base_error >= 0.0):
            raise ParameterError(f"TrialSpec.base_error must be >= 0 m; got {self.base_error!r}")
        known = _sim.SceneParams().to_dict()
        for name, value in self.scene.items():
            if name not in known:
                raise ParameterError(f"TrialSpec.scene: unknown SceneParams field {name!r}")
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
                raise ParameterError(f"TrialSpec.scene: {name!r} must be a SceneParams field with a finite number; "
                                     f"got {value!r}")
        object.__setattr__(self, "scene", {k: self.scene[k] for k in sorted(self.scene)})
        # Canonical, hashable and picklable: plain sorted dicts of floats.
        object.__setattr__(self, "params", {k: float(self.params[k]) for k in sorted(self.params)})
        object.__setattr__(self, "time_warp", {k: float(self.time_warp[k]) for k in sorted(self.time_warp)})

    @property
    def key(self) -> str:
        """Stable identity of the trial (everything that changes its outcome, not the demo's path
        nor where it is recorded): the cache looks trials up by it."""
        identity = {
            "demo_sha256": self.demo_sha256,
            "condition": self.condition,
            "seed": self.seed,
            "params": dict(self.params),
            "time_warp": dict(self.time_warp),
            "base_error": self.base_error,
        }
        if self.perception is not None:  # absent by default: keys of earlier runs stay valid
            identity["perception"] = self.perception
        for name in ("error_direction", "carry", "passivity", "grasp_retries", "grasp_contact_force",
                     "internal_force_band", "register_references", "vision_axis", "depth_noise",
                     "sensor"):  # likewise
            if getattr(self, name) is not None:
                identity[name] = getattr(self, name)
        if self.scene:
            identity["scene"] = dict(self.scene)
        return json.dumps(identity, sort_keys=True, separators=(",", ":"))

    def __repr__(self) -> str:
        extra = [f"{k}={v:g}" for k, v in {**self.params, **self.time_warp}.items()]
        if self.base_error is not None:
            extra.append(f"base_error {self.base_error:g} m")
        extra += [f"{name} {getattr(self, name)}" for name in ("error_direction", "carry", "perception",
                                                                "grasp_retries", "grasp_contact_force",
                                                                "internal_force_band", "register_references",
                                                                "vision_axis", "depth_noise", "sensor")
                  if getattr(self, name) is not None]
        extra += [f"{k}={v:g}" for k, v in self.scene.items()]
        return f"TrialSpec({self.condition}, seed {self.seed}, {self.demo}" + "".join(f", {e}" for e in extra) + ")"

    def to_dict(self) -> dict:
        """Every field, JSON-able."""
        return dataclasses.asdict(self) | {"params": dict(self.params), "time_warp": dict(self.time_warp),
                                           "scene": dict(self.scene)}

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> "TrialSpec":
        names = {f.name for f in dataclasses.fields(cls)}
        return cls(**{k: v for k, v in data.items() if k in names})

    def perturbation_model(self):
        """The error model of this trial (`dlomimic.PerturbationModel`; None fields: its defaults)."""
        from ..perturbation import PerturbationModel

        fields = {"base_error": self.base_error, "direction": self.error_direction,
                  "depth_noise": self.depth_noise, "sensor": self.sensor}
        return PerturbationModel(**{k: v for k, v in fields.items() if v is not None})

    def control_options(self):
        """The controller of this trial (`dlomimic.ControlOptions`): Table I with the overrides
        (`admittance_params`, `time_warp`), the carry, the passivity; the replay baseline for the
        "replay" row."""
        from ..execution_options import ControlOptions

        fields = {"carry": self.carry, "passivity": self.passivity, "grasp_retries": self.grasp_retries,
                  "grasp_contact_force": self.grasp_contact_force, "internal_force_band": self.internal_force_band,
                  "register_references": self.register_references}
        return ControlOptions(params=admittance_params(self), time_warp=time_warp(self),
                              replay=self.condition == "replay", **{k: v for k, v in fields.items() if v is not None})

    def run_options(self):
        """How this trial runs (`dlomimic.RunOptions`): its perception and recording."""
        from ..execution_options import RunOptions

        fields = {"perception": self.perception, "vision_axis": self.vision_axis}
        return RunOptions(record=self.record, **{k: v for k, v in fields.items() if v is not None})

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
                 demo_sha256: str | None = None, **overrides: Any) -> list[TrialSpec]:
    """`trials` specs per condition on the same seeds first_seed .. first_seed + trials - 1, trial-major
    (seed 0 of every condition first) so that an interrupted run has paired data for what it finished."""
    if isinstance(trials, bool) or not isinstance(trials, int) or trials < 1:
        raise ParameterError(f"trials must be an int >= 1; got {trials!r}")
    if not conditions:
        raise ParameterError("conditions must not be empty")
    sha = demo_digest(demo) if demo_sha256 is None else demo_sha256
    return [TrialSpec(demo=str(demo), condition=condition, seed=first_seed + i, demo_sha256=sha, **overrides)
            for i in range(trials) for condition in conditions]


def split_overrides(values: Mapping[str, float]) -> dict[str, dict[str, float]]:
    """{"params": the admittance overrides, "time_warp": the time-warp ones} of {name: value}
    (TrialSpec's keyword arguments)."""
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
    if not spec.params:
        return None
    paper = AdmittanceParams.paper("normal" if spec.condition == "replay" else spec.condition)
    floors = set(ADMITTANCE_FIELDS) - set(_TABLE1_FIELDS)  # not Table I's: their defaults follow k, d
    values = {name: getattr(paper, name) for name in ADMITTANCE_LAW_FIELDS if name not in floors}
    values.update(spec.params)
    return AdmittanceParams(**values, passivity=spec.passivity or "off")


def time_warp(spec: TrialSpec):
    """The TimeWarp of a spec (paper defaults with the overrides), None without overrides."""
    from .._core import TimeWarp

    if not spec.time_warp:
        return None
    values = {name: float(getattr(TimeWarp(), name)) for name in TIME_WARP_FIELDS}
    values.update(spec.time_warp)
    return TimeWarp(**values)


def run_execution_trial(spec: TrialSpec) -> dict:
    """The real trial: `dlomimic.execution.execute` on the spec, as a JSON-able dict. A session
    interrupted by Ctrl-C or SIGTERM raises KeyboardInterrupt instead (no outcome to store)."""
    from .. import execution

    scene = None
    if spec.scene:
        from ..demonstration import Demonstration
        from ..scene import execution_scene

        demo = Demonstration.load(spec.demo)
        scene = execution_scene(demo.scene, spec.scene)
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
    (`constraint_<i>_time_s`, `_step`, `_lost`, `dlomimic.insertions`); the condition is the
    Table II row (the replay baseline runs execute with condition "normal")."""
    from ..insertions import insertion_fields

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
