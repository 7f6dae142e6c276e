"""One demonstration as a versioned, crash-safe HDF5 file (docs/demonstration_format.md).

`DemonstrationWriter` records the 1 kHz streams incrementally (resizable chunked datasets in
HDF5 SWMR mode, committed at least once per second of recorded time, `t` last so that its length is
the commit marker); `Demonstration.load` reads, validates and, after a crash of the recorder,
recovers a file. `Demonstration.from_arrays` builds one in memory (tests, plan extraction) and
`Demonstration.save` writes it back losslessly.

Shapes: T samples at `rate_hz`; poses (T, 7) `[x y z qw qx qy qz]` [m]; wrenches (T, 6) [N, Nm];
gripper opening and command (T,) [m] and [N]; grasp points (T,) arc length [m], 0 = not grasped;
joint positions (T, 7) [rad].
"""
from __future__ import annotations

import dataclasses
import datetime
import json
import math
import os
import warnings
import weakref
from dataclasses import dataclass, field
from typing import Any, Callable, Iterable, Mapping

import h5py
import numpy as np

from ._core import Error, __version__, recording_streams
from .write_errors import H5_WRITE_OPTIONS, is_write_error, write_error

__all__ = [
    "SCHEMA_VERSION",
    "ArmStreams",
    "CameraStreams",
    "SimStreams",
    "SimStateStreams",
    "RecoveryReport",
    "Demonstration",
    "DemonstrationWriter",
    "DemonstrationError",
    "DemonstrationRecoveredWarning",
    "check_target",
    "partial_path_for",
    "close_unfinished_recordings",
]

#: Version of the file layout; a reader refuses files with a larger version (see the docs).
#: 2 added the optional `sim_state/` group (the simulator state for re-rendering); a version 1
#: file reads as one without it.
SCHEMA_VERSION = 2

#: The recorded streams as the C++ recorder defines them (robot/recorded_streams.hpp): a tuple of
#: (HDF5 path, columns (None: a (T,) series), unit), `t` first; everything below is derived from it.
RECORDED_STREAMS: tuple[tuple[str, int | None, str], ...] = tuple(recording_streams())
#: Per-arm datasets: name -> number of columns (None: a (T,) series).
ARM_DATASETS: dict[str, int | None] = {
    path.split("/", 1)[1]: cols for path, cols, _ in RECORDED_STREAMS if path.startswith("left/")
}
#: Streams a robot may report as NaN = not measured (docs/robots.md): the grasp point of a robot
#: without contact sensing, the joints of one that does not expose them. Every other value is finite.
NOT_MEASURED = frozenset(f"{arm}/{name}" for arm in ("left", "right") for name in ("grasp_point", "joint_positions"))
#: Root datasets besides `t`.
ROOT_DATASETS: dict[str, int | None] = {
    path: cols for path, cols, _ in RECORDED_STREAMS if "/" not in path and path != "t"
}
ARMS = ("left", "right")
#: Every 1 kHz stream as (HDF5 path, columns); `t` comes last: it is written and flushed after the
#: others, so its length is the number of committed samples.
STREAMS: tuple[tuple[str, int | None], ...] = tuple(
    [(path, cols) for path, cols, _ in RECORDED_STREAMS if path != "t"] + [("t", None)]
)
ROOT_ATTRIBUTES = ("schema_version", "rate_hz", "dlomimic_version", "scene", "created")


class DemonstrationError(Error, ValueError):
    """A demonstration file or array set is missing a dataset, has a wrong shape, non-monotonic
    time, a non-finite value, or cannot be read; the message names the dataset and the sample."""


class DemonstrationRecoveredWarning(UserWarning):
    """`Demonstration.load` recovered a file whose recording was interrupted."""


@dataclass(frozen=True, eq=False)
class ArmStreams:
    """The recorded streams of one arm, T samples each."""

    pose: np.ndarray  #: (T, 7) end-effector pose [x y z qw qx qy qz], base frame [m]
    wrench: np.ndarray  #: (T, 6) external wrench on the end-effector, base frame [N, Nm]
    gripper: np.ndarray  #: (T,) gripper opening [m]
    gripper_command: np.ndarray  #: (T,) gripper command: 0 open, > 0 close with [N]
    grasp_point: np.ndarray  #: (T,) arc length of the tube held [m], 0 = not grasped
    joint_positions: np.ndarray  #: (T, 7) joint positions [rad]


@dataclass(frozen=True, eq=False)
class CameraStreams:
    """Head camera frames at a lower rate, K frames with their own time stamps."""

    t: np.ndarray  #: (K,) time of each frame [s], same clock as Demonstration.t
    rgb: np.ndarray | None = None  #: (K, H, W, 3) uint8, top row first
    depth: np.ndarray | None = None  #: (K, H, W) float32 depth along the optical axis [m]


@dataclass(frozen=True, eq=False)
class SimStreams:
    """Simulator ground truth (absent for a real robot)."""

    t: np.ndarray | None = None  #: (K,) time of each centerline sample [s]
    tube_centerline: np.ndarray | None = None  #: (K, N, 3) tube node positions, world frame [m]
    attrs: dict = field(default_factory=dict)  #: e.g. constraint_1, constraint_2 (end status)


@dataclass(frozen=True, eq=False)
class SimStateStreams:
    """The simulator's state at a low rate (`sim_state/`), enough to render the scene again
    (`dlomimic.render`): K samples with their own time stamps on the recording's clock."""

    t: np.ndarray  #: (K,) sample times [s]
    qpos: np.ndarray  #: (K, nq) float32 generalized positions mjData.qpos (hinges [rad], free/slide [m], quaternions)
    base_offset: np.ndarray  #: (K, 3) base offset [dx m, dy m, dyaw rad] (Simulator.set_base_offset)
    rate_hz: float  #: nominal sampling rate [Hz]

    @property
    def nq(self) -> int:
        return int(self.qpos.shape[1])


@dataclass(frozen=True)
class RecoveryReport:
    """What `Demonstration.load` kept of an interrupted recording."""

    samples: int  #: committed 1 kHz samples recovered
    duration: float  #: t[-1] - t[0] of the recovered samples [s]
    t_end: float  #: time of the last recovered sample [s]
    dropped_samples: int  #: samples written after the last commit (incomplete), discarded
    camera_frames: int  #: camera frames recovered
    sim_samples: int  #: ground-truth samples recovered
    #: What made `load(..., recover=True)` cut the file ("" for a plain interruption).
    corruption: str = ""

    def __str__(self) -> str:
        cut = f"cut at the damage ({self.corruption}), " if self.corruption else ""
        dropped = "invalid or uncommitted" if self.corruption else "uncommitted"
        return (f"recovered {self.samples} samples ({self.duration:.3f} s, up to t = "
                f"{self.t_end:.3f} s), {cut}dropped {self.dropped_samples} {dropped} samples, "
                f"{self.camera_frames} camera frames, {self.sim_samples} ground-truth samples")


def _shape_text(shape: Iterable[int]) -> str:
    shape = tuple(shape)
    return "(" + ", ".join(str(s) for s in shape) + ("," if len(shape) == 1 else "") + ")"


def _expected_shape(n: int, cols: int | None) -> tuple[int, ...]:
    return (n,) if cols is None else (n, cols)


def _check_finite(name: str, array: np.ndarray, offset: int = 0) -> None:
    # NaN = not measured is allowed in NOT_MEASURED streams; an infinity never is.
    finite = np.isfinite(array) | (np.isnan(array) if name in NOT_MEASURED else False)
    if not finite.all():
        bad = np.argwhere(~finite)[0]
        where = f"sample {bad[0] + offset}" + (f", column {bad[1]}" if len(bad) > 1 else "")
        raise DemonstrationError(
            f"dataset '{name}' has a non-finite value at {where}: {array[tuple(bad)]!r}")


def _check_increasing(name: str, t: np.ndarray) -> None:
    if t.size == 0:
        raise DemonstrationError(f"dataset '{name}' is empty: a demonstration needs at least one sample")
    _check_finite(name, t)  # a NaN would otherwise be reported as "not increasing"
    steps = np.diff(t)
    if steps.size and not (steps > 0).all():
        k = int(np.argmax(~(steps > 0))) + 1
        raise DemonstrationError(
            f"dataset '{name}' is not strictly increasing at sample {k}: "
            f"{name}[{k}] = {t[k]!r} <= {name}[{k - 1}] = {t[k - 1]!r}")


@dataclass(frozen=True, eq=False)
class Demonstration:
    """One demonstration: the 1 kHz streams of both arms, the poses of base and testbed, the
    scene, and optional camera frames and simulator ground truth."""

    t: np.ndarray  #: (T,) time [s], strictly increasing
    left: ArmStreams
    right: ArmStreams
    base_pose: np.ndarray  #: (T, 7) robot base pose in the world [m]
    testbed_pose: np.ndarray  #: (T, 7) testbed pose as tracked, robot base frame [m]
    scene_json: str  #: the scene parameter set as recorded (JSON text)
    rate_hz: float = 1000.0  #: nominal sampling rate [Hz]
    dlomimic_version: str = __version__  #: version of the recorder
    created: str = ""  #: ISO 8601 UTC time the recording started
    schema_version: int = SCHEMA_VERSION
    camera: CameraStreams | None = None
    sim: SimStreams | None = None
    recovered: RecoveryReport | None = None  #: set by load() when the recording was interrupted
    #: The simulator state for re-rendering (`sim_state/`, schema 2); None: not recorded.
    sim_state: SimStateStreams | None = None

    # ---- convenience -------------------------------------------------------------------------
    @property
    def scene(self) -> dict:
        """The scene parameter set (a dict parsed from `scene_json`)."""
        return json.loads(self.scene_json)

    @property
    def n_samples(self) -> int:
        return int(self.t.shape[0])

    @property
    def duration(self) -> float:
        """t[-1] - t[0] [s]."""
        return float(self.t[-1] - self.t[0])

    def arm(self, name: str) -> ArmStreams:
        if name not in ARMS:
            raise DemonstrationError(f"unknown arm '{name}': expected 'left' or 'right'")
        return self.left if name == "left" else self.right

    def stream(self, path: str) -> np.ndarray:
        """The 1 kHz dataset at an HDF5 path such as 'left/pose' or 't'."""
        if "/" in path:
            arm, name = path.split("/", 1)
            return getattr(self.arm(arm), name)
        return getattr(self, path)

    # ---- construction and validation ---------------------------------------------------------
    @classmethod
    def from_arrays(cls, t, left: Mapping[str, Any] | ArmStreams, right: Mapping[str, Any] | ArmStreams,
                    base_pose, testbed_pose, scene: Mapping[str, Any] | str = "{}", *,
                    rate_hz: float = 1000.0, created: str | None = None,
                    dlomimic_version: str = __version__, camera: CameraStreams | None = None,
                    sim: SimStreams | None = None, sim_state: SimStateStreams | None = None) -> "Demonstration":
        """Builds and validates a demonstration from arrays (copied to C-contiguous float64).
        `left`/`right`: ArmStreams or mappings with the keys of ARM_DATASETS."""

        def arm_streams(name: str, value) -> ArmStreams:
            if isinstance(value, ArmStreams):
                value = dataclasses.asdict(value)
            missing = [k for k in ARM_DATASETS if k not in value]
            if missing:
                raise DemonstrationError(f"missing dataset '{name}/{missing[0]}'")
            return ArmStreams(**{k: np.ascontiguousarray(value[k], dtype=np.float64) for k in ARM_DATASETS})

        scene_json = scene if isinstance(scene, str) else json.dumps(scene, sort_keys=True)
        demo = cls(
            t=np.ascontiguousarray(t, dtype=np.float64),
            left=arm_streams("left", left),
            right=arm_streams("right", right),
            base_pose=np.ascontiguousarray(base_pose, dtype=np.float64),
            testbed_pose=np.ascontiguousarray(testbed_pose, dtype=np.float64),
            scene_json=scene_json,
            rate_hz=float(rate_hz),
            dlomimic_version=dlomimic_version,
            created=created or _now(),
            camera=camera,
            sim=sim,
            sim_state=sim_state,
        )
        demo.validate()
        return demo

    def validate(self) -> None:
        """Raises DemonstrationError naming the dataset and sample of the first problem."""
        if not (math.isfinite(self.rate_hz) and self.rate_hz > 0):
            raise DemonstrationError(f"attribute 'rate_hz' must be finite and > 0, got {self.rate_hz!r}")
        try:
            json.loads(self.scene_json)
        except (TypeError, ValueError) as e:
            raise DemonstrationError(f"attribute 'scene' is not valid JSON: {e}") from None
        if self.t.ndim != 1:
            raise DemonstrationError(f"dataset 't' has shape {_shape_text(self.t.shape)}, expected (T,)")
        n = self.t.shape[0]
        for path, cols in STREAMS:
            array = self.stream(path)
            if array.shape != _expected_shape(n, cols):
                raise DemonstrationError(
                    f"dataset '{path}' has shape {_shape_text(array.shape)}, expected "
                    f"{_shape_text(_expected_shape(n, cols))} (T = {n} samples of 't')")
        _check_increasing("t", self.t)
        for path, _ in STREAMS:
            _check_finite(path, self.stream(path))
        if self.camera is not None:
            c = self.camera
            _check_increasing("camera/t", c.t)
            k = c.t.shape[0]
            if c.rgb is not None and (c.rgb.ndim != 4 or c.rgb.shape[0] != k or c.rgb.shape[3] != 3
                                      or c.rgb.dtype != np.uint8):
                raise DemonstrationError(f"dataset 'camera/rgb' has shape {_shape_text(c.rgb.shape)} "
                                         f"and dtype {c.rgb.dtype}, expected ({k}, H, W, 3) uint8")
            if c.depth is not None:
                if c.depth.ndim != 3 or c.depth.shape[0] != k:
                    raise DemonstrationError(f"dataset 'camera/depth' has shape "
                                             f"{_shape_text(c.depth.shape)}, expected ({k}, H, W)")
        if self.sim is not None and self.sim.tube_centerline is not None:
            s = self.sim
            if s.t is None:
                raise DemonstrationError("missing dataset 'sim/t' (needed by 'sim/tube_centerline')")
            _check_increasing("sim/t", s.t)
            c = s.tube_centerline
            if c.ndim != 3 or c.shape[0] != s.t.shape[0] or c.shape[2] != 3:
                raise DemonstrationError(f"dataset 'sim/tube_centerline' has shape {_shape_text(c.shape)}, "
                                         f"expected ({s.t.shape[0]}, N, 3)")
            _check_finite("sim/tube_centerline", c)
        if self.sim_state is not None:
            st = self.sim_state
            k = st.t.shape[0]
            _check_increasing("sim_state/t", st.t)
            if st.qpos.ndim != 2 or st.qpos.shape[0] != k:
                raise DemonstrationError(f"dataset 'sim_state/qpos' has shape {_shape_text(st.qpos.shape)}, "
                                         f"expected ({k}, nq) (K = {k} samples of 'sim_state/t')")
            if st.base_offset.shape != (k, 3):
                raise DemonstrationError(f"dataset 'sim_state/base_offset' has shape "
                                         f"{_shape_text(st.base_offset.shape)}, expected ({k}, 3)")
            _check_finite("sim_state/qpos", st.qpos)
            _check_finite("sim_state/base_offset", st.base_offset)

    # ---- files -------------------------------------------------------------------------------
    def save(self, path: str | os.PathLike) -> None:
        """Writes the demonstration (a complete, non-SWMR file with the same layout as the
        recorder's). load(save(d)) is bitwise equal to d."""
        with h5py.File(path, "w", libver="latest") as f:
            _write_root_attributes(f, self.scene_json, self.rate_hz, self.dlomimic_version, self.created)
            chunk = _chunk_samples(self.rate_hz)
            for p, cols in STREAMS:
                _create_stream(f, p, cols, chunk, data=self.stream(p))
            if self.camera is not None:
                _create_camera(f, self.camera.rgb.shape[1:3] if self.camera.rgb is not None else None,
                               self.camera.depth.shape[1:3] if self.camera.depth is not None else None,
                               data=self.camera)
            if self.sim is not None:
                g = f.require_group("sim")
                if self.sim.tube_centerline is not None:
                    _create_sim(f, self.sim.tube_centerline.shape[1], data=self.sim)
                for key, value in self.sim.attrs.items():
                    g.attrs[key] = value
            if self.sim_state is not None:
                _create_sim_state(f, self.sim_state.nq, self.sim_state.rate_hz, data=self.sim_state)
            f.attrs["complete"] = np.int64(1)

    @classmethod
    def load(cls, path: str | os.PathLike, *, recover: bool = False) -> "Demonstration":
        """Reads and validates a demonstration file. A file whose recording was interrupted (the
        recorder was killed) is recovered up to its last commit: the result has `recovered` set
        and a DemonstrationRecoveredWarning says what was kept. Raises DemonstrationError, naming
        the file and what failed, for every file it cannot read: a missing dataset, a wrong shape,
        non-monotonic time, NaN, a newer schema, a truncated file, damaged data or metadata.

        An unfinished file whose `t` has a non-finite value or a step back BEFORE its last
        committed sample is corrupted, not interrupted (an interruption only leaves unwritten
        samples at the end): it raises too, unless `recover=True`, which keeps the valid prefix,
        the samples before the first invalid one in any 1 kHz stream (`recovered` says where and
        why it was cut)."""
        path = os.fspath(path)
        if not os.path.exists(path):
            raise DemonstrationError(f"{path}: no such file")
        try:
            f = h5py.File(path, "r")
        except OSError as e:
            if "already open for write" not in str(e):
                raise DemonstrationError(f"{path}: not a readable HDF5 demonstration file "
                                         f"(truncated or corrupted?): {e}") from None
            # The recorder died in SWMR mode and left the file marked open: read it as a SWMR
            # reader, which sees exactly the last flushed state.
            try:
                f = h5py.File(path, "r", libver="latest", swmr=True)
            except OSError as e2:
                raise DemonstrationError(f"{path}: interrupted recording that cannot be opened "
                                         f"(corrupted?): {e2}") from None
        except _H5PY_ERRORS as e:  # damaged superblock: h5py raises more than OSError
            raise DemonstrationError(f"{path}: not a readable HDF5 demonstration file "
                                     f"(corrupted?): {type(e).__name__}: {e}") from None
        try:
            with f:
                return cls._read(f, path, recover)
        except DemonstrationError:
            raise
        except _H5PY_ERRORS as e:
            # Damaged metadata (object headers, B-trees, heaps) surfaces as KeyError, RuntimeError,
            # ValueError, ... from any access.
            raise DemonstrationError(f"{path}: cannot read the file structure (truncated or corrupted?): "
                                     f"{type(e).__name__}: {e}") from None

    @classmethod
    def _read(cls, f: h5py.File, path: str, recover: bool) -> "Demonstration":
        def attribute(name: str):
            try:
                return f.attrs[name]
            except _H5PY_ERRORS as e:
                raise DemonstrationError(f"{path}: cannot read root attribute '{name}' (corrupted?): "
                                         f"{type(e).__name__}: {e}") from None

        def read(name: str, n: int | None) -> np.ndarray:
            try:
                ds = f[name]
                return ds[()] if n is None else ds[:n]
            except _H5PY_ERRORS as e:
                raise DemonstrationError(f"{path}: cannot read dataset '{name}' (corrupted?): "
                                         f"{type(e).__name__}: {e}") from None

        def is_dataset(name: str) -> bool:
            try:
                return name in f and isinstance(f[name], h5py.Dataset)
            except _H5PY_ERRORS as e:
                raise DemonstrationError(f"{path}: cannot open dataset '{name}' (corrupted?): "
                                         f"{type(e).__name__}: {e}") from None

        for name in ROOT_ATTRIBUTES:
            if name not in f.attrs:
                raise DemonstrationError(f"{path}: missing root attribute '{name}'")
        version = int(attribute("schema_version"))
        if version > SCHEMA_VERSION:
            raise DemonstrationError(
                f"{path}: schema_version {version} is newer than this dlomimic "
                f"({__version__}) can read (schema_version {SCHEMA_VERSION}); upgrade dlomimic")
        if version < 1:
            raise DemonstrationError(f"{path}: invalid schema_version {version}, expected 1 to {SCHEMA_VERSION}")
        complete = "complete" in f.attrs and int(attribute("complete")) == 1
        for p, _ in STREAMS:
            if not is_dataset(p):
                raise DemonstrationError(f"{path}: missing dataset '{p}'")

        t = read("t", None)
        dropped = 0
        camera_frames = sim_samples = 0
        corruption = ""
        if not complete:
            # Commit marker: t is flushed last and its fill value is NaN, so its finite prefix is
            # the committed part; datasets longer than it hold a partial, uncommitted block. A
            # finite t after a non-finite one was committed after it: that is damage.
            finite = np.isfinite(t)
            n = int(np.argmin(finite)) if not finite.all() else t.shape[0]
            if finite[n:].any():
                last = n + int(np.flatnonzero(finite[n:])[-1])
                corruption = (f"dataset 't' has a non-finite value at sample {n} ({t[n]!r}) before its "
                              f"last committed sample {last}")
                if not recover:
                    raise DemonstrationError(
                        f"{path}: {corruption}: the file is corrupted, not an interrupted recording; "
                        f"Demonstration.load(path, recover=True) keeps the {n} samples before it")
            longest = max(f[p].shape[0] for p, _ in STREAMS)
            dropped = longest - n
            t = t[:n]
            if n == 0:
                raise DemonstrationError(f"{path}: interrupted recording with no committed sample")
        n = t.shape[0] if not complete else None
        arrays = {p: (t if p == "t" else read(p, n)) for p, _ in STREAMS}
        if recover:
            cut = _first_invalid_sample(arrays)
            if cut is not None:
                k, reason = cut
                if k == 0:
                    raise DemonstrationError(f"{path}: nothing to recover: {reason}")
                corruption = corruption or reason
                dropped += arrays["t"].shape[0] - k
                arrays = {p: a[:k] for p, a in arrays.items()}
                t = arrays["t"]
        camera = sim = None
        if "camera" in f:
            g = f["camera"]
            if "t" not in g:
                raise DemonstrationError(f"{path}: missing dataset 'camera/t'")
            ct = read("camera/t", None)
            if not complete:
                ct = ct[: int(np.argmin(np.isfinite(ct))) if not np.isfinite(ct).all() else ct.shape[0]]
                camera_frames = ct.shape[0]
            k = None if complete else ct.shape[0]
            camera = CameraStreams(t=ct, rgb=read("camera/rgb", k) if "rgb" in g else None,
                                   depth=read("camera/depth", k) if "depth" in g else None)
        if "sim" in f:
            g = f["sim"]
            st = centerline = None
            if "t" in g:
                st = read("sim/t", None)
                if not complete:
                    st = st[: int(np.argmin(np.isfinite(st))) if not np.isfinite(st).all() else st.shape[0]]
                    sim_samples = st.shape[0]
            if "tube_centerline" in g:
                centerline = read("sim/tube_centerline", None if complete or st is None else st.shape[0])
            attrs = {k: _attr(v) for k, v in g.attrs.items()}
            if st is not None or centerline is not None or attrs:
                sim = SimStreams(t=st, tube_centerline=centerline, attrs=attrs)
        sim_state = None
        if "sim_state" in f:
            for name in ("t", "qpos", "base_offset"):
                if not is_dataset(f"sim_state/{name}"):
                    raise DemonstrationError(f"{path}: missing dataset 'sim_state/{name}'")
            xt = read("sim_state/t", None)
            if not complete:  # t is written last: its finite prefix is the committed part
                xt = xt[: int(np.argmin(np.isfinite(xt))) if not np.isfinite(xt).all() else xt.shape[0]]
            k = None if complete else xt.shape[0]
            sim_state = SimStateStreams(t=xt, qpos=read("sim_state/qpos", k),
                                        base_offset=read("sim_state/base_offset", k),
                                        rate_hz=float(_attr(f["sim_state"].attrs.get("rate_hz", np.nan))))

        def arm(name: str) -> ArmStreams:
            return ArmStreams(**{k: arrays[f"{name}/{k}"] for k in ARM_DATASETS})

        report = None
        if not complete or corruption:
            report = RecoveryReport(samples=int(t.shape[0]), duration=float(t[-1] - t[0]), t_end=float(t[-1]),
                                    dropped_samples=int(dropped), camera_frames=camera_frames,
                                    sim_samples=sim_samples, corruption=corruption)
        scene_json = _attr(attribute("scene"))
        demo = cls(t=arrays["t"], left=arm("left"), right=arm("right"), base_pose=arrays["base_pose"],
                   testbed_pose=arrays["testbed_pose"], scene_json=scene_json,
                   rate_hz=float(attribute("rate_hz")), dlomimic_version=_attr(attribute("dlomimic_version")),
                   created=_attr(attribute("created")), schema_version=version, camera=camera, sim=sim,
                   recovered=report, sim_state=sim_state)
        try:
            demo.validate()
        except DemonstrationError as e:
            raise DemonstrationError(f"{path}: {e}") from None
        if report is not None:
            what = ("the file is damaged" if corruption and complete else
                    "the recording was interrupted (the file was not closed)")
            warnings.warn(DemonstrationRecoveredWarning(f"{path}: {what}; {report}"), stacklevel=3)
        return demo


#: What h5py raises for a damaged file, besides OSError: a KeyError ('Unable to open object
#: (incorrect metadata checksum ...)'), RuntimeError, ValueError, TypeError, ...
_H5PY_ERRORS = (OSError, KeyError, RuntimeError, ValueError, TypeError, AttributeError, IndexError,
                UnicodeDecodeError)


def _first_invalid_sample(arrays: Mapping[str, np.ndarray]) -> tuple[int, str] | None:
    """(k, reason) of the first sample that is not valid in the 1 kHz streams: a non-finite t, a
    t that does not increase, or a non-finite value in any stream; None if all are valid."""
    t = arrays["t"]
    candidates = []
    finite = np.isfinite(t)
    if not finite.all():
        k = int(np.argmin(finite))
        candidates.append((k, f"dataset 't' has a non-finite value at sample {k}: {t[k]!r}"))
    steps = np.diff(t)
    bad = np.flatnonzero(~(steps > 0) & np.isfinite(steps))
    if bad.size:
        k = int(bad[0]) + 1
        candidates.append((k, f"dataset 't' is not strictly increasing at sample {k}: "
                              f"t[{k}] = {t[k]!r} <= t[{k - 1}] = {t[k - 1]!r}"))
    for p, a in arrays.items():
        rows = np.isfinite(a).reshape(a.shape[0], -1).all(axis=1) if a.shape[0] else np.ones(0, bool)
        if p != "t" and not rows.all():
            k = int(np.argmin(rows))
            candidates.append((k, f"dataset '{p}' has a non-finite value at sample {k}"))
    return min(candidates) if candidates else None


def _attr(value):
    """HDF5 attribute -> plain Python (str for strings, scalars for 0-d arrays)."""
    if isinstance(value, bytes):
        return value.decode("utf-8")
    if isinstance(value, np.generic):
        return value.item()
    return value


def _now() -> str:
    return datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="milliseconds")


def _chunk_samples(rate_hz: float) -> int:
    # One chunk per second of recording: the commit unit, 56 kB for a pose stream at 1 kHz.
    return max(1, int(round(rate_hz)))


def _write_root_attributes(f: h5py.File, scene_json: str, rate_hz: float, version: str, created: str) -> None:
    f.attrs["schema_version"] = np.int64(SCHEMA_VERSION)
    f.attrs["rate_hz"] = np.float64(rate_hz)
    f.attrs["dlomimic_version"] = version
    f.attrs["scene"] = scene_json
    f.attrs["created"] = created


def _create_stream(f: h5py.File, path: str, cols: int | None, chunk: int, data: np.ndarray | None = None):
    n = 0 if data is None else data.shape[0]
    shape, maxshape = _expected_shape(n, cols), _expected_shape(None, cols)
    # NaN fill: a sample whose size was committed but whose data never reached the disk reads as
    # NaN, never as a plausible 0. fletcher32: corrupted chunks are detected on read.
    return f.create_dataset(path, shape=shape, maxshape=maxshape, chunks=_expected_shape(chunk, cols),
                            dtype=np.float64, fillvalue=np.nan, fletcher32=True, data=data)


def _create_camera(f: h5py.File, rgb_shape, depth_shape, data: CameraStreams | None = None):
    g = f.require_group("camera")
    k = 0 if data is None else data.t.shape[0]
    out = {"t": g.create_dataset("t", shape=(k,), maxshape=(None,), chunks=(64,), dtype=np.float64,
                                 fillvalue=np.nan, fletcher32=True, data=None if data is None else data.t)}
    if rgb_shape is not None:
        h, w = rgb_shape
        out["rgb"] = g.create_dataset("rgb", shape=(k, h, w, 3), maxshape=(None, h, w, 3), chunks=(1, h, w, 3),
                                      dtype=np.uint8, fletcher32=True, data=None if data is None else data.rgb)
    if depth_shape is not None:
        h, w = depth_shape
        out["depth"] = g.create_dataset("depth", shape=(k, h, w), maxshape=(None, h, w), chunks=(1, h, w),
                                        dtype=np.float32, fillvalue=np.nan, fletcher32=True,
                                        data=None if data is None else data.depth)
    return out


def _create_sim(f: h5py.File, nodes: int, data: SimStreams | None = None):
    g = f.require_group("sim")
    k = 0 if data is None else data.t.shape[0]
    return {
        "t": g.create_dataset("t", shape=(k,), maxshape=(None,), chunks=(64,), dtype=np.float64,
                              fillvalue=np.nan, fletcher32=True, data=None if data is None else data.t),
        "tube_centerline": g.create_dataset(
            "tube_centerline", shape=(k, nodes, 3), maxshape=(None, nodes, 3), chunks=(16, nodes, 3),
            dtype=np.float64, fillvalue=np.nan, fletcher32=True,
            data=None if data is None else data.tube_centerline),
    }


def _create_sim_state(f: h5py.File, nq: int, rate_hz: float, data: SimStateStreams | None = None):
    """The `sim_state/` group: t (K,) float64 [s], qpos (K, nq) float32, base_offset (K, 3)
    float64; attribute rate_hz. One chunk = 64 samples (2.6 s at 25 Hz, 31 kB of qpos for the
    default scene's nq = 121)."""
    g = f.require_group("sim_state")
    g.attrs["rate_hz"] = np.float64(rate_hz)
    k = 0 if data is None else data.t.shape[0]

    def dataset(name, cols, dtype, values):
        shape = (k,) if cols is None else (k, cols)
        return g.create_dataset(name, shape=shape, maxshape=(None,) + shape[1:], chunks=(64,) + shape[1:],
                                dtype=dtype, fillvalue=np.nan, fletcher32=True, data=values)

    return {"qpos": dataset("qpos", nq, np.float32, None if data is None else data.qpos),
            "base_offset": dataset("base_offset", 3, np.float64, None if data is None else data.base_offset),
            "t": dataset("t", None, np.float64, None if data is None else data.t)}


def _append_rows(dataset, k: int, values: np.ndarray) -> None:
    """Writes rows k.. of a resizable dataset (growing it) and flushes it to the file."""
    dataset.resize(k + values.shape[0], axis=0)
    dataset[k:] = values
    dataset.flush()


def _append_row(dataset, k: int, value) -> None:
    """Writes row k of a resizable dataset (growing it to k + 1 rows) and flushes it to the file."""
    dataset.resize(k + 1, axis=0)
    dataset[k] = value
    dataset.flush()


def check_target(path: str | os.PathLike, overwrite: bool = False) -> None:
    """Raises DemonstrationError if a recording to `path` would replace an existing file (unless
    `overwrite`) or could not be created (a file where its folder should be; missing folders
    are created by the writer). A command calls it before it starts work that ends in a
    recording, so that it fails at once, not after minutes."""
    path = os.fspath(path)
    if os.path.isdir(path):
        raise DemonstrationError(f"{path} is a folder; expected the path of an .h5 file to write")
    if os.path.lexists(path) and not overwrite:
        raise DemonstrationError(f"{path} exists; refusing to overwrite it (use --overwrite, or "
                                 f"overwrite=True, to replace it)")
    folder = os.path.dirname(os.path.abspath(path))
    while not os.path.exists(folder):
        folder = os.path.dirname(folder)
    if not os.path.isdir(folder):
        raise DemonstrationError(f"{path}: cannot create its folder, {folder} is a file")


def partial_path_for(path: str | os.PathLike) -> str:
    """The temporary name a recording to `path` is written under, in the same folder:
    `demo.h5` -> `demo.partial.h5` (`demo.partial.1.h5`, ... if an earlier interrupted recording
    holds that name: it is never replaced). Claimed atomically (O_EXCL): two recorders never share it."""
    path = os.fspath(path)
    stem, suffix = os.path.splitext(path)
    suffix = suffix or ".h5"
    for index in range(1000):
        candidate = f"{stem}.partial{'' if index == 0 else f'.{index}'}{suffix}"
        try:
            os.close(os.open(candidate, os.O_CREAT | os.O_EXCL | os.O_WRONLY, 0o644))
        except FileExistsError:
            continue
        except OSError as e:
            raise DemonstrationError(f"{path}: cannot create the recording's temporary file "
                                     f"{candidate}: {e.strerror}") from None
        return candidate
    raise DemonstrationError(f"{path}: 1000 unfinished recordings {stem}.partial.*{suffix} are in the way")


def _move_into_place(source: str, target: str, overwrite: bool) -> None:
    if overwrite:
        os.replace(source, target)
        return
    try:
        os.link(source, target)  # atomic and never replaces: fails if the target appeared meanwhile
    except FileExistsError:
        raise DemonstrationError(f"{target} appeared while recording; the recording is kept in "
                                 f"{source}") from None
    except OSError:  # a file system without hard links
        if os.path.lexists(target):
            raise DemonstrationError(f"{target} appeared while recording; the recording is kept in "
                                     f"{source}") from None
        os.rename(source, target)
        return
    os.unlink(source)


#: Writers whose recording is not finished, by temporary path (see close_unfinished_recordings).
_UNFINISHED: dict[str, "weakref.ReferenceType[DemonstrationWriter] | None"] = {}


def close_unfinished_recordings() -> list[str]:
    """Closes (as interrupted, committing what is buffered) every writer of this process that is
    still open, and returns the temporary paths of all recordings that did not finish, still on
    disk; forgets them. The `dlomimic` command calls it after Ctrl-C or an error to say where
    the unfinished recording is."""
    paths = []
    for path, ref in list(_UNFINISHED.items()):
        writer = ref() if ref is not None else None
        if writer is not None and not writer.closed:
            try:
                writer.close(complete=False)
            except Error:
                pass  # the buffer had an invalid sample: what was committed stays
        if os.path.exists(path):
            paths.append(path)
        _UNFINISHED.pop(path, None)
    return paths


class DemonstrationWriter:
    """Records a demonstration incrementally and crash-safely, never over an existing file.

    Usage::

        with DemonstrationWriter("demo.h5", scene) as writer:
            writer.append({"t": 0.0, "left/pose": pose, ...})        # one 1 kHz sample
            writer.append_block({"t": t_block, "left/pose": poses, ...})  # n samples, the fast path

    Keys are the dataset paths of STREAMS ("t", "left/pose", ..., "base_pose", "testbed_pose");
    values have shape (k,) / () for one sample and (n, k) / (n,) for a block. Samples are buffered
    in memory for at most `flush_interval` seconds of recorded time (1000 samples at 1 kHz), then
    committed: every dataset is extended, written and flushed, `t` last. The file is in HDF5 SWMR
    mode (libver='latest'), which keeps it consistent on disk between flushes, so if the process
    is killed (SIGKILL) the file holds everything up to the last commit and `Demonstration.load`
    recovers it. On close the root attribute `complete = 1` marks a finished recording.

    The recording is written to a temporary file in the target's folder (`partial_path`, e.g.
    `demo.partial.h5`; the folder is created if needed) and renamed to `path` by a complete
    `close()`. An existing `path` is
    refused (DemonstrationError) unless `overwrite=True`. An interrupted recording (an exception
    in the `with` block, close(complete=False), a kill) keeps its temporary name and stays
    loadable with `Demonstration.load`.
    """

    def __init__(self, path: str | os.PathLike, scene: Mapping[str, Any] | str = "{}", *,
                 rate_hz: float = 1000.0, camera_rgb_shape: tuple[int, int] | None = None,
                 camera_depth_shape: tuple[int, int] | None = None, centerline_nodes: int | None = None,
                 sim_state_nq: int | None = None, sim_state_rate_hz: float | None = None,
                 flush_interval: float = 1.0, created: str | None = None,
                 dlomimic_version: str = __version__, overwrite: bool = False):
        if not (math.isfinite(flush_interval) and 0 < flush_interval <= 1.0):
            raise DemonstrationError(f"flush_interval must be in (0, 1] s, got {flush_interval!r}")
        if not (math.isfinite(rate_hz) and rate_hz > 0):
            raise DemonstrationError(f"rate_hz must be finite and > 0, got {rate_hz!r}")
        self.path = os.fspath(path)  #: where the finished recording goes
        self.overwrite = bool(overwrite)
        self.scene_json = scene if isinstance(scene, str) else json.dumps(scene, sort_keys=True)
        try:
            json.loads(self.scene_json)
        except ValueError as e:
            raise DemonstrationError(f"scene is not valid JSON: {e}") from None
        if sim_state_nq is not None:  # checked before the file is opened
            if not (isinstance(sim_state_nq, (int, np.integer)) and sim_state_nq >= 1):
                raise DemonstrationError(f"sim_state_nq must be an integer >= 1, got {sim_state_nq!r}")
            if sim_state_rate_hz is None or not (math.isfinite(sim_state_rate_hz) and sim_state_rate_hz > 0):
                raise DemonstrationError(f"sim_state_rate_hz must be finite and > 0 Hz, got {sim_state_rate_hz!r}")
        check_target(self.path, self.overwrite)
        os.makedirs(os.path.dirname(os.path.abspath(self.path)), exist_ok=True)  # like `mkdir -p`
        self.rate_hz = float(rate_hz)
        self.flush_interval = float(flush_interval)
        self._capacity = max(1, int(math.floor(flush_interval * rate_hz + 1e-9)))
        self._closed = True  # until the file is open
        #: The temporary file written until a complete close() renames it to `path`.
        self.partial_path = partial_path_for(self.path)
        try:
            self._file = h5py.File(self.partial_path, "w", libver="latest", **H5_WRITE_OPTIONS)
        except OSError as e:
            os.unlink(self.partial_path)
            raise DemonstrationError(f"{self.path}: cannot write {self.partial_path}: {e}") from None
        _UNFINISHED[self.partial_path] = weakref.ref(self)
        _write_root_attributes(self._file, self.scene_json, self.rate_hz, dlomimic_version, created or _now())
        chunk = _chunk_samples(rate_hz)
        self._datasets = {p: _create_stream(self._file, p, cols, chunk) for p, cols in STREAMS}
        self._camera = (_create_camera(self._file, camera_rgb_shape, camera_depth_shape)
                        if camera_rgb_shape is not None or camera_depth_shape is not None else None)
        self._sim = _create_sim(self._file, centerline_nodes) if centerline_nodes is not None else None
        if self._sim is None:
            self._file.require_group("sim")  # groups cannot be created in SWMR mode
        self._sim_state = (_create_sim_state(self._file, int(sim_state_nq), float(sim_state_rate_hz))
                           if sim_state_nq is not None else None)
        self._sim_attrs: dict[str, Any] = {}
        self._file.swmr_mode = True
        self._buffer = {p: np.empty(_expected_shape(self._capacity, cols)) for p, cols in STREAMS}
        self._buffered = 0
        self._committed = 0
        self._t_last = -math.inf  # last appended time
        self._t_committed = None  # time of the last committed sample
        self._sim_state_t_last = -math.inf  # last sim_state time
        self._failure: OSError | None = None  # the write error that closed the file
        self._closed = False

    # ---- properties --------------------------------------------------------------------------
    @property
    def closed(self) -> bool:
        return self._closed

    @property
    def samples_written(self) -> int:
        """Samples appended so far (committed or buffered)."""
        return self._committed + self._buffered

    @property
    def samples_committed(self) -> int:
        """Samples on disk, recoverable after a crash."""
        return self._committed

    # ---- appending ---------------------------------------------------------------------------
    def append(self, sample: Mapping[str, Any]) -> None:
        """Appends one sample: a mapping from every dataset path of STREAMS to its value."""
        self._check_open()
        t = float(sample["t"]) if "t" in sample else None
        if t is None:
            raise DemonstrationError("sample is missing 't'")
        if not t > self._t_last:
            raise DemonstrationError(f"dataset 't' is not strictly increasing at sample "
                                     f"{self.samples_written}: {t!r} <= {self._t_last!r}")
        i = self._buffered
        for p, cols in STREAMS:
            try:
                self._buffer[p][i] = sample[p]
            except KeyError:
                raise DemonstrationError(f"sample is missing '{p}'") from None
            except ValueError:
                raise DemonstrationError(f"'{p}' of sample {self.samples_written} has shape "
                                         f"{_shape_text(np.shape(sample[p]))}, expected "
                                         f"{_shape_text(() if cols is None else (cols,))}") from None
        self._buffered += 1
        self._t_last = t
        if self._buffered == self._capacity or self._due(t):
            self._commit_buffer()

    def append_block(self, block: Mapping[str, Any]) -> None:
        """Appends n samples at once: every dataset path of STREAMS -> an (n, k) / (n,) array."""
        self._check_open()
        if "t" not in block:
            raise DemonstrationError("block is missing 't'")
        t = np.asarray(block["t"], dtype=np.float64)
        if t.ndim != 1:
            raise DemonstrationError(f"'t' of the block has shape {_shape_text(t.shape)}, expected (n,)")
        n = t.shape[0]
        arrays = {}
        for p, cols in STREAMS:
            if p not in block:
                raise DemonstrationError(f"block is missing '{p}'")
            a = np.asarray(block[p], dtype=np.float64)
            if a.shape != _expected_shape(n, cols):
                raise DemonstrationError(f"'{p}' of the block has shape {_shape_text(a.shape)}, expected "
                                         f"{_shape_text(_expected_shape(n, cols))}")
            arrays[p] = a
        if n == 0:
            return
        for p, a in arrays.items():
            if p != "t":
                _check_finite(p, a, offset=self.samples_written)
        steps_ok = bool(t[0] > self._t_last) and bool((np.diff(t) > 0).all())
        if not steps_ok:
            k = 0 if not t[0] > self._t_last else int(np.argmax(~(np.diff(t) > 0))) + 1
            prev = self._t_last if k == 0 else t[k - 1]
            raise DemonstrationError(f"dataset 't' is not strictly increasing at sample "
                                     f"{self.samples_written + k}: {t[k]!r} <= {prev!r}")
        start = 0
        while start < n:
            if self._buffered == 0 and n - start >= self._capacity:
                # Fast path: whole commits straight from the caller's arrays.
                stop = start + self._capacity
                self._commit({p: a[start:stop] for p, a in arrays.items()})
                start = stop
                continue
            take = min(self._capacity - self._buffered, n - start)
            # Stop early at the sample that makes the buffer span a flush interval.
            if self._t_committed is not None:
                due = np.nonzero(t[start:start + take] - self._t_committed >= self.flush_interval)[0]
                if due.size:
                    take = int(due[0]) + 1
            i = self._buffered
            for p, a in arrays.items():
                self._buffer[p][i:i + take] = a[start:start + take]
            self._buffered += take
            start += take
            self._t_last = float(t[start - 1])
            if self._buffered == self._capacity or self._due(self._t_last):
                self._commit_buffer()
        self._t_last = float(t[-1])

    def append_camera(self, t: float, rgb: np.ndarray | None = None, depth: np.ndarray | None = None) -> None:
        """Appends one camera frame (written and flushed at once; t last)."""
        self._check_open()
        if self._camera is None:
            raise DemonstrationError("this writer has no camera datasets (pass camera_rgb_shape / camera_depth_shape)")
        ds_t = self._camera["t"]
        k = ds_t.shape[0]
        for name, frame in (("rgb", rgb), ("depth", depth)):
            if name in self._camera:
                if frame is None:
                    raise DemonstrationError(f"camera frame {k} is missing '{name}'")
                ds = self._camera[name]
                frame = np.asarray(frame, dtype=ds.dtype)
                if frame.shape != ds.shape[1:]:
                    raise DemonstrationError(f"camera/{name} frame {k} has shape {_shape_text(frame.shape)}, "
                                             f"expected {_shape_text(ds.shape[1:])}")
                self._write(_append_row, ds, k, frame)
        self._write(_append_row, ds_t, k, float(t))  # t last: its length says how many samples are complete

    def append_sim(self, t: float, tube_centerline: np.ndarray) -> None:
        """Appends one ground-truth centerline sample (N, 3) [m]."""
        self._check_open()
        if self._sim is None:
            raise DemonstrationError("this writer has no sim datasets (pass centerline_nodes)")
        ds, ds_t = self._sim["tube_centerline"], self._sim["t"]
        c = np.asarray(tube_centerline, dtype=np.float64)
        if c.shape != ds.shape[1:]:
            raise DemonstrationError(f"sim/tube_centerline sample {ds_t.shape[0]} has shape "
                                     f"{_shape_text(c.shape)}, expected {_shape_text(ds.shape[1:])}")
        k = ds_t.shape[0]
        self._write(_append_row, ds, k, c)
        self._write(_append_row, ds_t, k, float(t))

    def append_sim_state(self, t, qpos, base_offset) -> None:
        """Appends K simulator-state samples (`Simulator.take_state_log()`): t (K,) [s], qpos
        (K, nq), base_offset (K, 3); written and flushed at once, t last. Times must increase."""
        self._check_open()
        if self._sim_state is None:
            raise DemonstrationError("this writer has no sim_state datasets (pass sim_state_nq)")
        ds = self._sim_state
        t = np.asarray(t, dtype=np.float64)
        k, nq = ds["t"].shape[0], ds["qpos"].shape[1]
        qpos, base_offset = np.asarray(qpos, dtype=np.float64), np.asarray(base_offset, dtype=np.float64)
        n = t.shape[0] if t.ndim == 1 else -1
        for name, value, shape in (("qpos", qpos, (n, nq)), ("base_offset", base_offset, (n, 3))):
            if value.shape != shape:
                raise DemonstrationError(f"sim_state/{name} of samples {k}.. has shape {_shape_text(value.shape)}, "
                                         f"expected {_shape_text(shape)}")
        if n == 0:
            return
        last = self._sim_state_t_last
        if not (t[0] > last and (np.diff(t) > 0).all()):
            raise DemonstrationError(f"dataset 'sim_state/t' is not strictly increasing at sample {k}: "
                                     f"{t.tolist()} after {last!r}")
        _check_finite("sim_state/qpos", qpos, offset=k)
        _check_finite("sim_state/base_offset", base_offset, offset=k)
        self._write(_append_rows, ds["qpos"], k, qpos.astype(np.float32))
        self._write(_append_rows, ds["base_offset"], k, base_offset)
        self._write(_append_rows, ds["t"], k, t)  # t last: its length says how many samples are complete
        self._sim_state_t_last = float(t[-1])

    def set_sim_attrs(self, **attrs) -> None:
        """Ground-truth attributes of `sim/` (e.g. constraint_1=True), written on close."""
        self._sim_attrs.update(attrs)

    # ---- committing and closing --------------------------------------------------------------
    def _due(self, t: float) -> bool:
        reference = self._t_committed if self._t_committed is not None else float(self._buffer["t"][0]) - 1.0 / self.rate_hz
        return t - reference >= self.flush_interval

    def _write(self, append, *args) -> None:
        try:
            append(*args)
        except (OSError, RuntimeError) as error:
            if not is_write_error(error):
                raise
            raise self._failed(error) from None

    def _commit_buffer(self) -> None:
        if self._buffered:
            m = self._buffered
            try:
                self._commit({p: b[:m] for p, b in self._buffer.items()})
            finally:
                self._buffered = 0  # a buffer with a non-finite value is dropped, not retried

    def _commit(self, arrays: Mapping[str, np.ndarray]) -> None:
        # Per-sample appends are checked here, once per commit: the samples before the first
        # non-finite one are committed, then the error names the dataset and the sample.
        m = arrays["t"].shape[0]
        first_bad, bad_path = m, None
        for p, _ in STREAMS:
            finite = (np.isfinite(arrays[p]) | (np.isnan(arrays[p]) if p in NOT_MEASURED else False))
            finite = finite.reshape(m, -1).all(axis=1)
            if not finite.all() and int(np.argmin(finite)) < first_bad:
                first_bad, bad_path = int(np.argmin(finite)), p
        if bad_path is not None:
            offset = self._committed
            if first_bad:
                self._commit({p: a[:first_bad] for p, a in arrays.items()})
            _check_finite(bad_path, arrays[bad_path], offset=offset)
        n0, n1 = self._committed, self._committed + m
        # Data first, each dataset flushed, then t: its length is the commit marker.
        try:
            for p, _ in STREAMS:
                ds = self._datasets[p]
                ds.resize(n1, axis=0)
                ds[n0:n1] = arrays[p]
                ds.flush()
        except (OSError, RuntimeError) as error:
            if not is_write_error(error):
                raise
            raise self._failed(error) from None
        self._committed = n1
        self._t_committed = float(arrays["t"][-1])

    def _check_open(self) -> None:
        if self._failure is not None:
            raise self._failure
        if self._closed:
            raise DemonstrationError(f"{self.path}: the writer is closed")

    def _failed(self, error: BaseException) -> OSError:
        """A write failed: the file is closed (every earlier commit stays loadable) and the error
        to raise names it; every later call raises it again."""
        self._buffered = 0
        try:
            self._file.close()
        except Exception:  # what could not be written is lost; the commits before it are on disk
            pass
        self._closed = True
        self._failure = write_error(self.partial_path, error, self._kept())
        return self._failure

    def _kept(self) -> str:
        t = self._t_committed
        if t is None:
            return f"nothing was committed to {self.partial_path}"
        return (f"the recording is kept in {self.partial_path} up to t = {t:.3f} s ({self._committed} samples; "
                f"dlomimic.Demonstration.load reads it)")

    def close(self, complete: bool = True, finish: Callable[[str], None] | None = None) -> None:
        """Commits the buffer and closes the file. `complete`: a finished recording, marked
        `complete = 1` and renamed from `partial_path` to `path`, after `finish(partial_path)`
        (if given) has added its own groups to the closed file (e.g. an execution's logs).
        Otherwise the file keeps its temporary name, loadable as an interrupted recording."""
        if self._failure is not None:
            if complete:
                raise self._failure
            return
        if self._closed:
            return
        try:
            self._commit_buffer()
        finally:
            if self._failure is None:
                try:
                    self._file.close()
                except (OSError, RuntimeError) as error:
                    if not is_write_error(error):
                        raise
                    raise self._failed(error) from None
            self._closed = True
        if complete:
            try:
                if finish is not None:
                    finish(self.partial_path)
                with h5py.File(self.partial_path, "r+", libver="latest", **H5_WRITE_OPTIONS) as f:
                    for key, value in self._sim_attrs.items():
                        f["sim"].attrs[key] = value
                    f.attrs["complete"] = np.int64(1)
            except (OSError, RuntimeError) as error:
                if not is_write_error(error):
                    raise
                self._failure = write_error(self.partial_path, error, self._kept())
                raise self._failure from None
            _move_into_place(self.partial_path, self.path, self.overwrite)
            _UNFINISHED.pop(self.partial_path, None)

    def __enter__(self) -> "DemonstrationWriter":
        return self

    def __exit__(self, exc_type, exc, tb) -> None:
        # An exception interrupts the recording: keep what was recorded, unmarked as complete.
        self.close(complete=exc_type is None)
