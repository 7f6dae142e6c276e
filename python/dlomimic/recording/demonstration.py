"""One demonstration as a versioned, crash-safe HDF5 file (docs/demonstration_format.md).

`Demonstration.load` reads, validates and, after a crash of the recorder, recovers a file
(`dlomimic.recording.reader`); `DemonstrationWriter` (`dlomimic.recording.writer`) records one
incrementally. `Demonstration.from_arrays` builds one in memory (tests, plan extraction) and
`Demonstration.save` writes it back losslessly.
"""
from __future__ import annotations

import dataclasses
import json
import math
import os
from dataclasses import dataclass
from typing import Any, Mapping

import h5py
import numpy as np

from .._core import __version__
from .reader import open_file, read_file
from .schema import (ARM_DATASETS, ARMS, H5PY_ERRORS, SCHEMA_VERSION, STREAMS, ArmStreams, CameraStreams,
                     DemonstrationError, RecoveryReport, SimStateStreams, SimStreams, check_finite, check_increasing,
                     chunk_samples, create_camera, create_sim, create_sim_state, create_stream, expected_shape,
                     shape_text, utc_now, write_root_attributes)

__all__ = ["Demonstration"]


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
            created=created or utc_now(),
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
            raise DemonstrationError(f"dataset 't' has shape {shape_text(self.t.shape)}, expected (T,)")
        n = self.t.shape[0]
        for path, cols in STREAMS:
            array = self.stream(path)
            if array.shape != expected_shape(n, cols):
                raise DemonstrationError(
                    f"dataset '{path}' has shape {shape_text(array.shape)}, expected "
                    f"{shape_text(expected_shape(n, cols))} (T = {n} samples of 't')")
        check_increasing("t", self.t)
        for path, _ in STREAMS:
            check_finite(path, self.stream(path))
        if self.camera is not None:
            c = self.camera
            check_increasing("camera/t", c.t)
            k = c.t.shape[0]
            if c.rgb is not None and (c.rgb.ndim != 4 or c.rgb.shape[0] != k or c.rgb.shape[3] != 3
                                      or c.rgb.dtype != np.uint8):
                raise DemonstrationError(f"dataset 'camera/rgb' has shape {shape_text(c.rgb.shape)} "
                                         f"and dtype {c.rgb.dtype}, expected ({k}, H, W, 3) uint8")
            if c.depth is not None:
                if c.depth.ndim != 3 or c.depth.shape[0] != k:
                    raise DemonstrationError(f"dataset 'camera/depth' has shape "
                                             f"{shape_text(c.depth.shape)}, expected ({k}, H, W)")
        if self.sim is not None and self.sim.tube_centerline is not None:
            s = self.sim
            if s.t is None:
                raise DemonstrationError("missing dataset 'sim/t' (needed by 'sim/tube_centerline')")
            check_increasing("sim/t", s.t)
            c = s.tube_centerline
            if c.ndim != 3 or c.shape[0] != s.t.shape[0] or c.shape[2] != 3:
                raise DemonstrationError(f"dataset 'sim/tube_centerline' has shape {shape_text(c.shape)}, "
                                         f"expected ({s.t.shape[0]}, N, 3)")
            check_finite("sim/tube_centerline", c)
        if self.sim_state is not None:
            st = self.sim_state
            k = st.t.shape[0]
            check_increasing("sim_state/t", st.t)
            if st.qpos.ndim != 2 or st.qpos.shape[0] != k:
                raise DemonstrationError(f"dataset 'sim_state/qpos' has shape {shape_text(st.qpos.shape)}, "
                                         f"expected ({k}, nq) (K = {k} samples of 'sim_state/t')")
            if st.base_offset.shape != (k, 3):
                raise DemonstrationError(f"dataset 'sim_state/base_offset' has shape "
                                         f"{shape_text(st.base_offset.shape)}, expected ({k}, 3)")
            check_finite("sim_state/qpos", st.qpos)
            check_finite("sim_state/base_offset", st.base_offset)

    # ---- files -------------------------------------------------------------------------------
    def save(self, path: str | os.PathLike) -> None:
        """Writes the demonstration (a complete, non-SWMR file with the same layout as the
        recorder's). load(save(d)) is bitwise equal to d."""
        with h5py.File(path, "w", libver="latest") as f:
            write_root_attributes(f, self.scene_json, self.rate_hz, self.dlomimic_version, self.created)
            chunk = chunk_samples(self.rate_hz)
            for p, cols in STREAMS:
                create_stream(f, p, cols, chunk, data=self.stream(p))
            if self.camera is not None:
                create_camera(f, self.camera.rgb.shape[1:3] if self.camera.rgb is not None else None,
                               self.camera.depth.shape[1:3] if self.camera.depth is not None else None,
                               data=self.camera)
            if self.sim is not None:
                g = f.require_group("sim")
                if self.sim.tube_centerline is not None:
                    create_sim(f, self.sim.tube_centerline.shape[1], data=self.sim)
                for key, value in self.sim.attrs.items():
                    g.attrs[key] = value
            if self.sim_state is not None:
                create_sim_state(f, self.sim_state.nq, self.sim_state.rate_hz, data=self.sim_state)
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
        f = open_file(path)
        try:
            with f:
                return read_file(cls, f, path, recover)
        except DemonstrationError:
            raise
        except H5PY_ERRORS as e:
            # Damaged metadata (object headers, B-trees, heaps) surfaces as KeyError, RuntimeError,
            # ValueError, ... from any access.
            raise DemonstrationError(f"{path}: cannot read the file structure (truncated or corrupted?): "
                                     f"{type(e).__name__}: {e}") from None
