"""Rendering a recording again: a still or a video of a recorded demonstration or execution.

`render_frame(path, t) -> (H, W, 3) uint8` and `render_clip(path, out, start, end) -> RenderedClip`
(the `dlomimic render` command) rebuild the scene from the recording's scene JSON, put the
simulator in each recorded state (`sim_state/`: qpos and the base offset at 25 Hz,
`dlomimic.recording.state`) and draw it with the offscreen renderer (OSMesa, `sim.Renderer`) from
the robot's head camera ("head") or the fixed overview camera ("free": the camera "overview" of
every generated scene, beyond the table's far corner, which shows both wall pairs, the tube and
both hands).
A one-line caption is burnt in: the robot time, the combined state ("G_l S_r": an execution's own
state, a demonstration's from the plan segmentation) and the constraint flags where the file has
them (an execution's judge events, a virtual-operator demonstration's constraint events).

A frame shows the recorded state NEAREST its time (no interpolation between samples: at most half
a state period, 20 ms, away). A clip's frames are at start, start + 1/fps, ... up to end: there
are floor((end - start) * fps) + 1 of them; the default fps is the state rate, one frame per
recorded state.

Errors (typed, one line in the CLI): a file without `sim_state/` (recorded before schema 2, or
not in the simulator) raises `NoSimStateError`; a time outside the recording, an unknown camera,
a bad size or fps raise `dlomimic.ParameterError`; an unwritable output an `OSError`.
"""
from __future__ import annotations

import errno
import math
import os
import re
from dataclasses import dataclass
from typing import Callable

import numpy as np

from .._core import ParameterError
from ..recording.demonstration import Demonstration
from ..recording.schema import DemonstrationError

__all__ = ["NoSimStateError", "RecordingRenderer", "RenderedClip", "render_frame", "render_clip", "CAMERAS"]

#: The render's camera choices -> the scene's camera: the robot's head camera and the fixed
#: overview ("free": not the viewer's mouse-driven free camera, a fixed one).
CAMERAS = {"head": "head", "free": "overview"}
#: Output formats: a clip is written by cv2.VideoWriter with the MPEG-4 part 2 codec (mp4v).
CLIP_SUFFIXES = (".mp4",)
STILL_SUFFIXES = (".png", ".jpg", ".jpeg")


class NoSimStateError(DemonstrationError):
    """The recording has no simulator state (`sim_state/`), so it cannot be rendered."""


@dataclass(frozen=True)
class RenderedClip:
    """What `render_clip` wrote."""

    path: str
    frames: int  #: frames written [-]
    fps: float  #: frame rate of the file [Hz]
    start: float  #: robot time of the first frame [s]
    end: float  #: robot time of the last frame [s]
    width: int  #: [px]
    height: int  #: [px]
    camera: str


class RecordingRenderer:
    """One recording, ready to render: its scene rebuilt, its states and captions loaded.

    path: a recording with `sim_state/` (schema 2). camera: "head" or "free" (CAMERAS), or the
    name of any camera of the scene. width, height [px]: default the scene's camera size."""

    def __init__(self, path: str | os.PathLike, camera: str = "head", width: int | None = None,
                 height: int | None = None):
        from . import simulator as _sim

        self.path = os.fspath(path)
        demo = Demonstration.load(self.path)
        if demo.sim_state is None or demo.sim_state.t.shape[0] == 0:
            raise NoSimStateError(
                f"{self.path}: the recording has no simulator state (sim_state/, schema_version 2), so it "
                f"cannot be rendered; record it again with this dlomimic (dlomimic demo record, "
                f"dlomimic execute --record)")
        self.demo = demo
        self.state = demo.sim_state
        params = _sim.SceneParams.from_dict(demo.scene)
        self.width = int(params.camera_width if width is None else width)
        self.height = int(params.camera_height if height is None else height)
        if not (16 <= self.width <= 4096 and 16 <= self.height <= 4096):
            raise ParameterError(f"render: width and height must be in 16..4096 px, got {self.width} x {self.height}")
        self.simulator = _sim.Simulator.from_mjcf(_with_offscreen_size(_sim.generate_mjcf(params), self.width,
                                                                       self.height), params)
        if self.simulator.nq != self.state.nq:
            raise DemonstrationError(
                f"{self.path}: sim_state/qpos has {self.state.nq} positions per sample but the scene "
                f"rebuilt from its scene JSON has nq = {self.simulator.nq}: the recording comes from "
                f"another model")
        self.renderer = _sim.Renderer(self.simulator, self.width, self.height)
        self.camera = CAMERAS.get(camera, camera)  #: the scene's camera name
        if self.camera not in self.renderer.camera_names:
            valid = [c for c in CAMERAS if CAMERAS[c] in self.renderer.camera_names]
            valid += [c for c in self.renderer.camera_names if c not in CAMERAS.values()]
            raise ParameterError(f"render: unknown camera '{camera}'; valid cameras: "
                                 f"{', '.join(repr(c) for c in valid)}")
        self._captions = _Captions(self.path, demo)

    @property
    def start(self) -> float:
        """Earliest time that can be rendered [s] (the recording's first sample)."""
        return float(min(self.demo.t[0], self.state.t[0]))

    @property
    def end(self) -> float:
        """Latest time that can be rendered [s] (the recording's last sample)."""
        return float(max(self.demo.t[-1], self.state.t[-1]))

    def check_time(self, t: float, what: str = "t") -> float:
        if not (isinstance(t, (int, float, np.floating)) and math.isfinite(t)):
            raise ParameterError(f"render: {what} must be a finite time [s], got {t!r}")
        if not self.start <= t <= self.end:
            raise ParameterError(f"render: {what} = {t:.3f} s is outside the recording "
                                 f"({self.start:.3f} to {self.end:.3f} s)")
        return float(t)

    def state_index(self, t: float) -> int:
        """The recorded state nearest time t [s]."""
        times = self.state.t
        k = int(np.searchsorted(times, t))
        if k == 0:
            return 0
        if k == times.shape[0]:
            return k - 1
        return k if times[k] - t < t - times[k - 1] else k - 1

    def pose_scene(self, t: float) -> int:
        """Puts the simulator in the state recorded nearest t [s]; returns its index."""
        k = self.state_index(self.check_time(t))
        dx, dy, dyaw = (float(v) for v in self.state.base_offset[k])
        if tuple(self.simulator.base_offset) != (dx, dy, dyaw):
            self.simulator.set_base_offset(dx, dy, dyaw)
        self.simulator.set_qpos(self.state.qpos[k].astype(np.float64))
        return k

    def caption(self, t: float) -> str:
        """The caption of time t: "t = 12.34 s  G_l S_r  c1 yes  c2 no"."""
        return self._captions.at(t)

    def frame(self, t: float, caption: bool = True) -> np.ndarray:
        """(H, W, 3) uint8 RGB image of the state recorded nearest t [s], caption burnt in."""
        self.pose_scene(t)
        rgb = np.array(self.renderer.render(self.simulator, self.camera).rgb)  # a copy of the buffer
        if caption:
            _burn_caption(rgb, self.caption(t))
        return rgb


def render_frame(path: str | os.PathLike, t: float, *, camera: str = "head", width: int | None = None,
                 height: int | None = None, caption: bool = True) -> np.ndarray:
    """(H, W, 3) uint8 RGB image of recording `path` at robot time t [s] (the nearest recorded
    state) from `camera` ("head" | "free"), with the caption burnt in unless caption=False."""
    return RecordingRenderer(path, camera, width, height).frame(t, caption)


def write_still(path: str | os.PathLike, t: float, out: str | os.PathLike, **options) -> str:
    """Renders `render_frame(path, t, **options)` into the image file `out` (.png, .jpg)."""
    import cv2

    out = os.fspath(out)
    _check_output(out, STILL_SUFFIXES, "--frame output")
    image = render_frame(path, t, **options)
    # Encoded in memory and written here: a failed write is an OSError with its errno (libpng
    # writing the file itself would print its own error and give only a False).
    encoded, data = cv2.imencode(os.path.splitext(out)[1], image[:, :, ::-1])
    if not encoded:
        raise ParameterError(f"render: OpenCV could not encode the image for {out}")
    try:
        with open(out, "wb") as stream:
            stream.write(data.tobytes())
    except OSError as error:
        _remove(out)
        from ..recording.write_errors import write_error

        raise write_error(out, error, "the incomplete file is removed") from None
    return out


def render_clip(path: str | os.PathLike, out: str | os.PathLike, *, start: float | None = None,
                end: float | None = None, camera: str = "head", fps: float | None = None,
                width: int | None = None, height: int | None = None, caption: bool = True,
                progress: Callable[[int, int], None] | None = None) -> RenderedClip:
    """Writes a video (MPEG-4, mp4v) of recording `path` from robot time `start` to `end` [s]
    (default: all of it) at `fps` frames per second (default: the recorded state rate) and
    returns what was written. progress(done, total): called after each frame written."""
    import cv2

    out = os.fspath(out)
    _check_output(out, CLIP_SUFFIXES, "clip output")
    renderer = RecordingRenderer(path, camera, width, height)
    start = renderer.start if start is None else renderer.check_time(start, "start")
    end = renderer.end if end is None else renderer.check_time(end, "end")
    if not end > start:
        raise ParameterError(f"render: end ({end:.3f} s) must be after start ({start:.3f} s)")
    fps = renderer.state.rate_hz if fps is None else fps
    if not (isinstance(fps, (int, float)) and math.isfinite(fps) and 0 < fps <= 240):
        raise ParameterError(f"render: fps must be in (0, 240] Hz, got {fps!r}")
    n = int(math.floor((end - start) * fps + 1e-9)) + 1
    # FFmpeg only: where it cannot open the file (a full disk), OpenCV would try GStreamer next,
    # which prints its own errors.
    writer = cv2.VideoWriter(out, cv2.CAP_FFMPEG, cv2.VideoWriter_fourcc(*"mp4v"), float(fps),
                             (renderer.width, renderer.height))
    if not writer.isOpened():
        raise _output_error(out, "OpenCV cannot open a video writer (FFmpeg, mp4v) for it")
    try:
        for i in range(n):
            t = min(start + i / fps, end)
            writer.write(np.ascontiguousarray(renderer.frame(t, caption)[:, :, ::-1]))
            if progress is not None:
                progress(i + 1, n)
    finally:
        writer.release()
    # OpenCV's video writer reports no write error: the file must be a whole MPEG-4 file.
    if not _mp4_complete(out):
        raise _output_error(out, f"the video of {n} frames is incomplete")
    return RenderedClip(path=out, frames=n, fps=float(fps), start=start, end=min(start + (n - 1) / fps, end),
                        width=renderer.width, height=renderer.height, camera=camera)


# ---- helpers -----------------------------------------------------------------------------------
def _with_offscreen_size(mjcf: str, width: int, height: int) -> str:
    """The MJCF with an offscreen buffer of at least width x height. The scene's buffer is the
    head camera's image size (perception renders at it); a render may ask for more. Only
    <visual> changes: the physics is the same."""
    match = re.search(r'<global offwidth="(\d+)" offheight="(\d+)"', mjcf)
    if match is None:
        raise ParameterError("render: the generated MJCF has no <visual><global offwidth offheight>")
    w, h = max(width, int(match.group(1))), max(height, int(match.group(2)))
    return mjcf[:match.start()] + f'<global offwidth="{w}" offheight="{h}"' + mjcf[match.end():]


def _mp4_complete(path: str) -> bool:
    """True if `path` is a sequence of whole MPEG-4 boxes (ISO 14496-12) ending at its end, with
    the index ('moov', written last by the mp4v writer) among them."""
    import struct

    try:
        size = os.path.getsize(path)
        with open(path, "rb") as stream:
            offset, kinds = 0, set()
            while offset < size:
                stream.seek(offset)
                head = stream.read(16)
                if len(head) < 8:
                    return False
                length, kind = struct.unpack(">I4s", head[:8])
                if length == 1:
                    if len(head) < 16:
                        return False
                    length = struct.unpack(">Q", head[8:16])[0]
                elif length == 0:
                    length = size - offset
                if length < 8 or offset + length > size:
                    return False
                kinds.add(kind)
                offset += length
    except OSError:
        return False
    return b"moov" in kinds


def _remove(path: str) -> None:
    try:
        os.unlink(path)
    except OSError:
        pass


def _output_error(out: str, what: str) -> OSError:
    """The error of a clip OpenCV failed to write (its video writer gives no errno): a folder with
    less than 1 MiB left is a full disk ("no space left on device"); the broken file is removed."""
    from ..recording.write_errors import write_error

    folder = os.path.dirname(os.path.abspath(out))
    try:
        stat = os.statvfs(folder)
        full = stat.f_bavail * stat.f_frsize < 1 << 20
    except OSError:
        full = False
    _remove(out)
    cause = OSError(errno.ENOSPC if full else errno.EIO, what)
    return write_error(out, cause, f"{what}; the incomplete file is removed")


def _check_output(out: str, suffixes: tuple[str, ...], what: str) -> None:
    """The output's suffix is one we write, and the file can be written (else an OSError naming
    it), checked before anything is rendered."""
    if os.path.splitext(out)[1].lower() not in suffixes:
        raise ParameterError(f"render: {what} '{out}' must end with {' or '.join(suffixes)}")
    if os.path.isdir(out):
        raise IsADirectoryError(errno.EISDIR, os.strerror(errno.EISDIR), out)
    folder = os.path.dirname(os.path.abspath(out))
    if not os.path.isdir(folder):
        raise FileNotFoundError(errno.ENOENT, f"{os.strerror(errno.ENOENT)} (the folder {folder})", out)
    if not os.access(out if os.path.exists(out) else folder, os.W_OK):
        raise PermissionError(errno.EACCES, os.strerror(errno.EACCES), out)


def _burn_caption(rgb: np.ndarray, text: str) -> None:
    """Draws `text` in white on a dark band along the image's bottom edge (in place)."""
    import cv2

    h, w = rgb.shape[:2]
    scale = max(0.4, w / 1100.0)
    thickness = 1 if w < 900 else 2
    (_, text_h), baseline = cv2.getTextSize(text, cv2.FONT_HERSHEY_SIMPLEX, scale, thickness)
    band = text_h + baseline + 8
    rgb[h - band:, :] = (0.35 * rgb[h - band:, :]).astype(np.uint8)
    cv2.putText(rgb, text, (6, h - baseline - 4), cv2.FONT_HERSHEY_SIMPLEX, scale, (255, 255, 255), thickness,
                cv2.LINE_AA)


class _Captions:
    """Caption text per time: robot time, combined state, constraint flags."""

    def __init__(self, path: str, demo: Demonstration):
        from ..recording.execution import read_execution

        self.t = demo.t
        self.state_names: list[str] = []
        self.step = None  # (T,) combined-state index per 1 kHz sample (execution)
        self.segments = []  # (start, end, name) (demonstration)
        events: list[dict] = []
        execution = read_execution(path)
        if execution is not None and execution["step"].shape[0] == demo.t.shape[0]:
            self.state_names = list(execution["states"])
            self.step = execution["step"]
            result = execution["result"] or {}
            events = list(result.get("constraint_events") or [])
        else:
            from ..plan import extract_plan
            from .._core import Error

            try:
                self.segments = [(s.start, s.end, f"{s.left}_l {s.right}_r") for s in extract_plan(demo).segments]
            except Error:
                self.segments = []
            attrs = demo.sim.attrs if demo.sim is not None else {}
            if "constraint_events" in attrs:
                import json

                events = list(json.loads(attrs["constraint_events"]))
        self.has_flags = bool(events) or execution is not None
        self.events = sorted(events, key=lambda e: e["t"])

    def state_at(self, t: float) -> str:
        if self.step is not None and self.state_names:
            k = min(max(int(np.searchsorted(self.t, t)), 0), self.t.shape[0] - 1)
            i = int(self.step[k])
            return self.state_names[i] if 0 <= i < len(self.state_names) else ""
        for start, end, name in self.segments:
            if start <= t <= end:
                return name
        return ""

    def flags_at(self, t: float) -> tuple[bool, bool]:
        flags = (False, False)
        for e in self.events:
            if e["t"] > t:
                break
            flags = (bool(e["constraint_1"]), bool(e["constraint_2"]))
        return flags

    def at(self, t: float) -> str:
        parts = [f"t = {t:6.2f} s"]
        state = self.state_at(t)
        if state:
            parts.append(state)
        if self.has_flags:
            c1, c2 = self.flags_at(t)
            parts.append(f"c1 {'yes' if c1 else 'no'}  c2 {'yes' if c2 else 'no'}")
        return "   ".join(parts)
