"""The per-trial result cache: an append-only JSON-lines file (`trials.jsonl`).

One line per finished trial: `{"key", "condition", "seed", "spec", "result", "wall_s", "cpu_s",
"finished"}`.
Only the process that schedules the trials writes it; each line goes out in one `write`, then
`flush` + `fsync`, so a finished trial survives a kill or a power cut. A kill in the middle of a
write leaves at most a truncated LAST line: `TrialCache` detects it (not valid JSON or no final
newline), warns, and cuts the file back to the last complete line before appending again. A bad
line anywhere else is not a kill's signature and raises `ExperimentError`.

A file stops growing at `PART_BYTES`: the line that would take it past goes into the next part
(`trials.2.jsonl`, `trials.3.jsonl`, ...), and the cache reads every part in order, so a long
study's committed lines stay under the repository's 2 MiB per file. Only the last part is
appended to, so only its last line can be torn.
"""
from __future__ import annotations

import contextlib
import datetime
import json
import os
import warnings
from pathlib import Path
from typing import Any, Mapping

from .._core import Error
from .trials import TrialSpec

__all__ = ["ExperimentError", "TruncatedCacheWarning", "PART_BYTES", "TrialCache", "TrialRecord", "record_line"]


class ExperimentError(Error, RuntimeError):
    """A trial failed with an exception, or a results file is corrupt; the message names which."""


class TruncatedCacheWarning(UserWarning):
    """The cache's last line was cut by an interrupted write and has been dropped."""


class TrialRecord(dict):
    """One finished trial as stored (a dict: key, condition, seed, spec, result, wall_s, cpu_s,
    finished) with a one-line repr; `to_dict()` gives the plain dict."""

    def __repr__(self) -> str:
        result = self.get("result", {})

        def flag(name: str) -> str:
            return "?" if name not in result else ("yes" if result[name] else "no")

        def number(name: str, unit: str) -> str:
            value = result.get(name)
            return f"{value:.1f} {unit}" if isinstance(value, (int, float)) else f"? {unit}"

        return (f"TrialRecord({self.get('condition')} seed {self.get('seed')}: constraint 1 "
                f"{flag('constraint_1')}, constraint 2 {flag('constraint_2')}, {number('time_s', 's')}, "
                f"peak force {number('peak_force_n', 'N')}, {result.get('status', '?')}; wall "
                f"{self.get('wall_s', float('nan')):.1f} s)")

    def to_dict(self) -> dict:
        return dict(self)


def _plain(value: Any) -> Any:
    """NumPy scalars and arrays in a result become JSON numbers, booleans and lists."""
    if hasattr(value, "tolist"):
        return value.tolist()
    raise TypeError(f"trial result field of type {type(value).__name__} is not JSON-serialisable: {value!r}")


#: The size a cache file may reach [bytes] before the next line starts a new part.
PART_BYTES = 1_800_000


class TrialCache:
    """Finished trials by key, backed by an append-only JSON-lines file (and its parts, see the
    module). `read_only`: for reading the lines of a file another run may be appending to (a report
    of a running study): an incomplete last line is left alone (it may be a write in progress)
    instead of being cut."""

    def __init__(self, path: str | Path, *, read_only: bool = False, part_bytes: int = PART_BYTES):
        self.path = Path(path)
        self.read_only = read_only
        self.part_bytes = part_bytes
        self.records: dict[str, dict] = {}
        parts = self.parts()
        for part in parts:
            self._load(part, last=part == parts[-1])

    def parts(self) -> list[Path]:
        """The files holding the lines, in order: `path`, then `<stem>.2<suffix>`, ... while they exist."""
        parts = [self.path] if self.path.exists() else []
        while parts and (part := self._part(len(parts) + 1)).exists():
            parts.append(part)
        return parts

    def _part(self, number: int) -> Path:
        return self.path if number == 1 else self.path.with_name(f"{self.path.stem}.{number}{self.path.suffix}")

    def _load(self, path: Path, last: bool) -> None:
        lines = path.read_bytes().splitlines(keepends=True)
        final = max((i for i, line in enumerate(lines) if line.strip()), default=-1) if last else -1
        good_end = 0  # byte offset just after the last good line
        for index, line in enumerate(lines):
            if line.strip():
                record = None
                if line.endswith(b"\n"):
                    try:
                        record = json.loads(line)
                    except ValueError:
                        record = None
                if not (isinstance(record, dict) and "key" in record and "result" in record):
                    if index == final and self.read_only:
                        return
                    if index == final:
                        warnings.warn(
                            f"{path}: line {index + 1} is incomplete (interrupted write); dropping "
                            f"it ({len(line)} bytes) and re-running that trial",
                            TruncatedCacheWarning, stacklevel=3)
                        with open(path, "r+b") as stream:
                            stream.truncate(good_end)
                            stream.flush()
                            os.fsync(stream.fileno())
                        return
                    raise ExperimentError(
                        f"{path}: line {index + 1} is not a trial record (corrupt file?): {line[:80]!r}")
                self.records[record["key"]] = TrialRecord(record)
            good_end += len(line)

    @contextlib.contextmanager
    def exclusive(self):
        """Hold an exclusive lock (`<cache>.lock`, flock) while a run appends: two runs on the same
        output directory would otherwise both run the missing trials."""
        import fcntl

        self.path.parent.mkdir(parents=True, exist_ok=True)
        with open(self.path.with_name(self.path.name + ".lock"), "w") as lock:
            try:
                fcntl.flock(lock, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except BlockingIOError:
                raise ExperimentError(f"{self.path} is in use by another run (locked); wait for it or use "
                                      "another --out") from None
            try:
                yield self
            finally:
                fcntl.flock(lock, fcntl.LOCK_UN)

    def __contains__(self, key: str) -> bool:
        return key in self.records

    def __len__(self) -> int:
        return len(self.records)

    def get(self, key: str) -> dict | None:
        return self.records.get(key)

    def append(self, spec: TrialSpec, result: Mapping[str, Any], wall_s: float, cpu_s: float = float("nan")) -> dict:
        """Store one finished trial durably (one write, flush, fsync) and return its record."""
        if self.read_only:
            raise ExperimentError(f"{self.path} was opened read-only")
        line = record_line(spec, result, wall_s, cpu_s)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        parts = self.parts() or [self.path]
        target = parts[-1]
        size = target.stat().st_size if target.exists() else 0
        if 0 < size and size + len(line) > self.part_bytes:
            target = self._part(len(parts) + 1)
        append_line(target, line)
        record = TrialRecord(json.loads(line))
        self.records[record["key"]] = record
        return record


def append_line(path, line: bytes) -> None:
    """Appends one line durably (write, fsync) or not at all: a failed write (a full disk) is cut
    off again, so the file never ends in a torn line, and raises an OSError naming the file
    ("no space left on device"; dlomimic.recording.write_errors)."""
    from ..recording.write_errors import write_error

    fd = os.open(path, os.O_WRONLY | os.O_APPEND | os.O_CREAT, 0o644)
    try:
        end = os.lseek(fd, 0, os.SEEK_END)
        try:
            view = memoryview(line)
            while view:
                view = view[os.write(fd, view):]
            os.fsync(fd)
        except OSError as error:
            try:
                os.ftruncate(fd, end)
            except OSError:
                pass
            raise write_error(path, error, "the trial lines before it are kept, none is torn") from None
    finally:
        os.close(fd)


def record_line(spec: TrialSpec, result: Mapping[str, Any], wall_s: float, cpu_s: float = float("nan")) -> bytes:
    """The cache line of a finished trial (JSON + newline). A record is always read back from its
    line, so a resumed run sees exactly the values the run that computed them saw."""
    record = {
        "key": spec.key,
        "condition": spec.condition,
        "seed": spec.seed,
        "spec": spec.to_dict(),
        "result": dict(result),
        "wall_s": float(wall_s),  # wall-clock time of the trial in its worker [s]
        "cpu_s": float(cpu_s),  # CPU time of the worker process during the trial [s]
        "finished": datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds"),
    }
    return (json.dumps(record, sort_keys=True, allow_nan=True, default=_plain) + "\n").encode()
