"""Where a recording is written: the checks before it starts, its temporary name, the move into
place when it is complete, and the registry of recordings that did not finish."""
from __future__ import annotations

import os
import weakref
from typing import TYPE_CHECKING

from .._core import Error
from .schema import DemonstrationError

if TYPE_CHECKING:
    from .writer import DemonstrationWriter

__all__ = ["check_target", "partial_path_for", "move_into_place", "close_unfinished_recordings"]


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


def move_into_place(source: str, target: str, overwrite: bool) -> None:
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
UNFINISHED: dict[str, "weakref.ReferenceType[DemonstrationWriter] | None"] = {}


def close_unfinished_recordings() -> list[str]:
    """Closes (as interrupted, committing what is buffered) every writer of this process that is
    still open, and returns the temporary paths of all recordings that did not finish, still on
    disk; forgets them. The `dlomimic` command calls it after Ctrl-C or an error to say where
    the unfinished recording is."""
    paths = []
    for path, ref in list(UNFINISHED.items()):
        writer = ref() if ref is not None else None
        if writer is not None and not writer.closed:
            try:
                writer.close(complete=False)
            except Error:
                pass  # the buffer had an invalid sample: what was committed stays
        if os.path.exists(path):
            paths.append(path)
        UNFINISHED.pop(path, None)
    return paths
