"""The demonstration file's layout (docs/demonstration_format.md): the streams and their shapes,
the typed stream groups, the checks every reader and writer applies, and how each dataset is
created.

Shapes: T samples at `rate_hz`; poses (T, 7) `[x y z qw qx qy qz]` [m]; wrenches (T, 6) [N, Nm];
gripper opening and command (T,) [m] and [N]; grasp points (T,) arc length [m], 0 = not grasped;
joint positions (T, 7) [rad].
"""
from __future__ import annotations

import datetime
from dataclasses import dataclass, field
from typing import Iterable

import h5py
import numpy as np

from .._core import Error, recording_streams

__all__ = [
    "SCHEMA_VERSION",
    "STREAMS",
    "ARM_DATASETS",
    "ArmStreams",
    "CameraStreams",
    "SimStreams",
    "SimStateStreams",
    "RecoveryReport",
    "DemonstrationError",
    "DemonstrationRecoveredWarning",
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
    (`dlomimic.simulation.render`): K samples with their own time stamps on the recording's clock."""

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


def shape_text(shape: Iterable[int]) -> str:
    shape = tuple(shape)
    return "(" + ", ".join(str(s) for s in shape) + ("," if len(shape) == 1 else "") + ")"


def expected_shape(n: int, cols: int | None) -> tuple[int, ...]:
    return (n,) if cols is None else (n, cols)


def check_finite(name: str, array: np.ndarray, offset: int = 0) -> None:
    # NaN = not measured is allowed in NOT_MEASURED streams; an infinity never is.
    finite = np.isfinite(array) | (np.isnan(array) if name in NOT_MEASURED else False)
    if not finite.all():
        bad = np.argwhere(~finite)[0]
        where = f"sample {bad[0] + offset}" + (f", column {bad[1]}" if len(bad) > 1 else "")
        raise DemonstrationError(
            f"dataset '{name}' has a non-finite value at {where}: {array[tuple(bad)]!r}")


def check_increasing(name: str, t: np.ndarray) -> None:
    if t.size == 0:
        raise DemonstrationError(f"dataset '{name}' is empty: a demonstration needs at least one sample")
    check_finite(name, t)  # a NaN would otherwise be reported as "not increasing"
    steps = np.diff(t)
    if steps.size and not (steps > 0).all():
        k = int(np.argmax(~(steps > 0))) + 1
        raise DemonstrationError(
            f"dataset '{name}' is not strictly increasing at sample {k}: "
            f"{name}[{k}] = {t[k]!r} <= {name}[{k - 1}] = {t[k - 1]!r}")


#: What h5py raises for a damaged file, besides OSError: a KeyError ('Unable to open object
#: (incorrect metadata checksum ...)'), RuntimeError, ValueError, TypeError, ...
H5PY_ERRORS = (OSError, KeyError, RuntimeError, ValueError, TypeError, AttributeError, IndexError,
                UnicodeDecodeError)


def plain_attribute(value):
    """HDF5 attribute -> plain Python (str for strings, scalars for 0-d arrays)."""
    if isinstance(value, bytes):
        return value.decode("utf-8")
    if isinstance(value, np.generic):
        return value.item()
    return value


def utc_now() -> str:
    return datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="milliseconds")


def chunk_samples(rate_hz: float) -> int:
    # One chunk per second of recording: the commit unit, 56 kB for a pose stream at 1 kHz.
    return max(1, int(round(rate_hz)))


def write_root_attributes(f: h5py.File, scene_json: str, rate_hz: float, version: str, created: str) -> None:
    f.attrs["schema_version"] = np.int64(SCHEMA_VERSION)
    f.attrs["rate_hz"] = np.float64(rate_hz)
    f.attrs["dlomimic_version"] = version
    f.attrs["scene"] = scene_json
    f.attrs["created"] = created


def create_stream(f: h5py.File, path: str, cols: int | None, chunk: int, data: np.ndarray | None = None):
    n = 0 if data is None else data.shape[0]
    shape, maxshape = expected_shape(n, cols), expected_shape(None, cols)
    # NaN fill: a sample whose size was committed but whose data never reached the disk reads as
    # NaN, never as a plausible 0. fletcher32: corrupted chunks are detected on read.
    return f.create_dataset(path, shape=shape, maxshape=maxshape, chunks=expected_shape(chunk, cols),
                            dtype=np.float64, fillvalue=np.nan, fletcher32=True, data=data)


def create_camera(f: h5py.File, rgb_shape, depth_shape, data: CameraStreams | None = None):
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


def create_sim(f: h5py.File, nodes: int, data: SimStreams | None = None):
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


def create_sim_state(f: h5py.File, nq: int, rate_hz: float, data: SimStateStreams | None = None):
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


def append_rows(dataset, k: int, values: np.ndarray) -> None:
    """Writes rows k.. of a resizable dataset (growing it) and flushes it to the file."""
    dataset.resize(k + values.shape[0], axis=0)
    dataset[k:] = values
    dataset.flush()


def append_row(dataset, k: int, value) -> None:
    """Writes row k of a resizable dataset (growing it to k + 1 rows) and flushes it to the file."""
    dataset.resize(k + 1, axis=0)
    dataset[k] = value
    dataset.flush()
