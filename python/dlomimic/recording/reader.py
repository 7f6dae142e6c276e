"""Reading a demonstration file, and recovering one whose recording was interrupted (the recorder
killed) or whose end is damaged: the part up to the last commit, or the valid prefix."""
from __future__ import annotations

import os
import warnings
from typing import Mapping

import h5py
import numpy as np

from .._core import __version__
from .schema import (ARM_DATASETS, H5PY_ERRORS, ROOT_ATTRIBUTES, SCHEMA_VERSION, STREAMS, ArmStreams,
                     CameraStreams, DemonstrationError, DemonstrationRecoveredWarning, RecoveryReport, SimStateStreams,
                     SimStreams, plain_attribute)

__all__ = ["open_file", "read_file"]


def open_file(path: str) -> h5py.File:
    """The demonstration file at `path` open for reading; a file left open for writing by a recorder
    that died in SWMR mode is opened as a SWMR reader. Raises DemonstrationError."""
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
    except H5PY_ERRORS as e:  # damaged superblock: h5py raises more than OSError
        raise DemonstrationError(f"{path}: not a readable HDF5 demonstration file "
                                 f"(corrupted?): {type(e).__name__}: {e}") from None
    return f


def read_file(cls: type, f: h5py.File, path: str, recover: bool):
    """The demonstration (a `cls`, the Demonstration type) in the open file `f` at `path`, validated;
    recovered (with a DemonstrationRecoveredWarning) when its recording did not finish. Raises
    DemonstrationError."""

    def attribute(name: str):
        try:
            return f.attrs[name]
        except H5PY_ERRORS as e:
            raise DemonstrationError(f"{path}: cannot read root attribute '{name}' (corrupted?): "
                                     f"{type(e).__name__}: {e}") from None

    def read(name: str, n: int | None) -> np.ndarray:
        try:
            ds = f[name]
            return ds[()] if n is None else ds[:n]
        except H5PY_ERRORS as e:
            raise DemonstrationError(f"{path}: cannot read dataset '{name}' (corrupted?): "
                                     f"{type(e).__name__}: {e}") from None

    def is_dataset(name: str) -> bool:
        try:
            return name in f and isinstance(f[name], h5py.Dataset)
        except H5PY_ERRORS as e:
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
        attrs = {k: plain_attribute(v) for k, v in g.attrs.items()}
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
                                    rate_hz=float(plain_attribute(f["sim_state"].attrs.get("rate_hz", np.nan))))

    def arm(name: str) -> ArmStreams:
        return ArmStreams(**{k: arrays[f"{name}/{k}"] for k in ARM_DATASETS})

    report = None
    if not complete or corruption:
        report = RecoveryReport(samples=int(t.shape[0]), duration=float(t[-1] - t[0]), t_end=float(t[-1]),
                                dropped_samples=int(dropped), camera_frames=camera_frames,
                                sim_samples=sim_samples, corruption=corruption)
    scene_json = plain_attribute(attribute("scene"))
    demo = cls(t=arrays["t"], left=arm("left"), right=arm("right"), base_pose=arrays["base_pose"],
               testbed_pose=arrays["testbed_pose"], scene_json=scene_json,
               rate_hz=float(attribute("rate_hz")), dlomimic_version=plain_attribute(attribute("dlomimic_version")),
               created=plain_attribute(attribute("created")), schema_version=version, camera=camera, sim=sim,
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
