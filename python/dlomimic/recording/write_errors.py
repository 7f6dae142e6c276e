"""Write errors of the recorders, one way for every writer (the demonstration writer, run_plan's
recording, an experiment's trial line, `render`): a full disk or any other failed write becomes an
`OSError` whose filename is the file and whose text says what failed ("no space left on device")
and what was kept; the `dlomimic` command prints it as one line and exits with status 2.

HDF5 and a failed write: with its chunk cache on, HDF5 (1.10, Debian 12) keeps the chunk it could
not write dirty in the cache; closing the dataset tries again, fails, and leaves the dataset's id
half released, and the library's exit handler (H5_term_library) then dereferences it: SIGSEGV
after the Python error (`dlomimic demo record` onto a full disk). The recorders therefore open
their files with the chunk cache off (`H5_WRITE_OPTIONS`): a write goes to the file at once, a
failed one raises where it happened and leaves nothing behind, and the file closes with every
earlier commit intact. The commit unit is one chunk (one second of samples), so nothing is
written twice.
"""
from __future__ import annotations

import errno as _errno
import os
import re

__all__ = ["H5_WRITE_OPTIONS", "write_error", "is_write_error"]

#: h5py.File keywords of every file a recorder writes: no chunk cache (see the module).
H5_WRITE_OPTIONS = {"rdcc_nbytes": 0}

_ERRNO = re.compile(r"errno = (\d+)")


def _errno_of(error: BaseException) -> int | None:
    code = getattr(error, "errno", None)
    if isinstance(code, int) and code > 0:
        return code
    match = _ERRNO.search(str(error))  # HDF5's text: "... errno = 28, error message = ..."
    return int(match.group(1)) if match else None


def is_write_error(error: BaseException) -> bool:
    """True for what a failed write raises: an OSError, or h5py's RuntimeError around one."""
    return isinstance(error, OSError) or (isinstance(error, RuntimeError) and _errno_of(error) is not None)


def write_error(path: str | os.PathLike, error: BaseException, kept: str = "") -> OSError:
    """The OSError to raise for a failed write of `path`: errno and its text (ENOSPC: "no space
    left on device"), then `kept` (what is on disk); one line."""
    code = _errno_of(error)
    if code is not None:
        text = os.strerror(code).lower()
    else:
        text = "write failed: " + " ".join(str(error).split())
    if kept:
        text += f"; {kept}"
    return OSError(code if code is not None else _errno.EIO, text, os.fspath(path))
