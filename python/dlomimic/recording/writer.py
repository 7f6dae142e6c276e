"""Recording a demonstration incrementally and crash-safely (`DemonstrationWriter`)."""
from __future__ import annotations

import json
import math
import os
import weakref
from typing import Any, Callable, Mapping

import h5py
import numpy as np

from .._core import __version__
from .files import UNFINISHED, check_target, move_into_place, partial_path_for
from .schema import (NOT_MEASURED, STREAMS, DemonstrationError, append_row, append_rows, check_finite, chunk_samples,
                     create_camera, create_sim, create_sim_state, create_stream, expected_shape, shape_text, utc_now,
                     write_root_attributes)
from .write_errors import H5_WRITE_OPTIONS, is_write_error, write_error

__all__ = ["DemonstrationWriter"]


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
        UNFINISHED[self.partial_path] = weakref.ref(self)
        write_root_attributes(self._file, self.scene_json, self.rate_hz, dlomimic_version, created or utc_now())
        chunk = chunk_samples(rate_hz)
        self._datasets = {p: create_stream(self._file, p, cols, chunk) for p, cols in STREAMS}
        self._camera = (create_camera(self._file, camera_rgb_shape, camera_depth_shape)
                        if camera_rgb_shape is not None or camera_depth_shape is not None else None)
        self._sim = create_sim(self._file, centerline_nodes) if centerline_nodes is not None else None
        if self._sim is None:
            self._file.require_group("sim")  # groups cannot be created in SWMR mode
        self._sim_state = (create_sim_state(self._file, int(sim_state_nq), float(sim_state_rate_hz))
                           if sim_state_nq is not None else None)
        self._sim_attrs: dict[str, Any] = {}
        self._file.swmr_mode = True
        self._buffer = {p: np.empty(expected_shape(self._capacity, cols)) for p, cols in STREAMS}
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
                                         f"{shape_text(np.shape(sample[p]))}, expected "
                                         f"{shape_text(() if cols is None else (cols,))}") from None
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
            raise DemonstrationError(f"'t' of the block has shape {shape_text(t.shape)}, expected (n,)")
        n = t.shape[0]
        arrays = {}
        for p, cols in STREAMS:
            if p not in block:
                raise DemonstrationError(f"block is missing '{p}'")
            a = np.asarray(block[p], dtype=np.float64)
            if a.shape != expected_shape(n, cols):
                raise DemonstrationError(f"'{p}' of the block has shape {shape_text(a.shape)}, expected "
                                         f"{shape_text(expected_shape(n, cols))}")
            arrays[p] = a
        if n == 0:
            return
        for p, a in arrays.items():
            if p != "t":
                check_finite(p, a, offset=self.samples_written)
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
                    raise DemonstrationError(f"camera/{name} frame {k} has shape {shape_text(frame.shape)}, "
                                             f"expected {shape_text(ds.shape[1:])}")
                self._write(append_row, ds, k, frame)
        self._write(append_row, ds_t, k, float(t))  # t last: its length says how many samples are complete

    def append_sim(self, t: float, tube_centerline: np.ndarray) -> None:
        """Appends one ground-truth centerline sample (N, 3) [m]."""
        self._check_open()
        if self._sim is None:
            raise DemonstrationError("this writer has no sim datasets (pass centerline_nodes)")
        ds, ds_t = self._sim["tube_centerline"], self._sim["t"]
        c = np.asarray(tube_centerline, dtype=np.float64)
        if c.shape != ds.shape[1:]:
            raise DemonstrationError(f"sim/tube_centerline sample {ds_t.shape[0]} has shape "
                                     f"{shape_text(c.shape)}, expected {shape_text(ds.shape[1:])}")
        k = ds_t.shape[0]
        self._write(append_row, ds, k, c)
        self._write(append_row, ds_t, k, float(t))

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
                raise DemonstrationError(f"sim_state/{name} of samples {k}.. has shape {shape_text(value.shape)}, "
                                         f"expected {shape_text(shape)}")
        if n == 0:
            return
        last = self._sim_state_t_last
        if not (t[0] > last and (np.diff(t) > 0).all()):
            raise DemonstrationError(f"dataset 'sim_state/t' is not strictly increasing at sample {k}: "
                                     f"{t.tolist()} after {last!r}")
        check_finite("sim_state/qpos", qpos, offset=k)
        check_finite("sim_state/base_offset", base_offset, offset=k)
        self._write(append_rows, ds["qpos"], k, qpos.astype(np.float32))
        self._write(append_rows, ds["base_offset"], k, base_offset)
        self._write(append_rows, ds["t"], k, t)  # t last: its length says how many samples are complete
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
            check_finite(bad_path, arrays[bad_path], offset=offset)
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
            move_into_place(self.partial_path, self.path, self.overwrite)
            UNFINISHED.pop(self.partial_path, None)

    def __enter__(self) -> "DemonstrationWriter":
        return self

    def __exit__(self, exc_type, exc, tb) -> None:
        # An exception interrupts the recording: keep what was recorded, unmarked as complete.
        self.close(complete=exc_type is None)
