"""Files that appear only complete: atomic writes, and folders written under a lock with an INCOMPLETE marker."""

from __future__ import annotations

import os
from contextlib import contextmanager
from pathlib import Path
from typing import TYPE_CHECKING

from .formats import LogError

if TYPE_CHECKING:
    pass


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


def _remove_stale_partials(path: Path) -> None:
    """Remove ``.NAME.partial-PID`` files beside ``path`` left by processes that were killed."""
    prefix = f".{path.name}.partial-"
    try:
        candidates = list(path.parent.glob(prefix + "*"))
    except OSError:
        return
    for stale in candidates:
        pid = stale.name[len(prefix):]
        if pid.isdigit() and int(pid) != os.getpid() and not _alive(int(pid)):
            stale.unlink(missing_ok=True)


_UNFINISHED: set = set()
"""Temporary files of this process's writes in progress (`abandon_writes`); its folder locks go with it."""


def abandon_writes() -> None:
    """Remove this process's unfinished temporary files, at once (its folder locks end with the process).

    For a handler of SIGTERM that ends the process without unwinding: the outputs that were being
    written never appear, and an incomplete folder keeps its `INCOMPLETE` marker.
    """
    for path in list(_UNFINISHED):
        Path(path).unlink(missing_ok=True)
    _UNFINISHED.clear()


@contextmanager
def atomic_path(path: Path):
    """Yield a temporary path beside ``path``; rename it to ``path`` only if the block succeeds.

    Debris of a writer that was killed (its process is gone) is removed first. An error writing the
    temporary file names ``path``, not the temporary name.

    Parameters
    ----------
    path : pathlib.Path
        The file to write.

    Yields
    ------
    pathlib.Path
        ``.NAME.partial-PID`` in the same folder; removed if the block fails.

    Raises
    ------
    LogError
        The folder is missing or cannot be written.
    """
    path = Path(path)
    if not path.parent.is_dir():
        raise LogError(f"cannot write it: the folder {path.parent} does not exist; create it first", file=path,
                       parameter="out")
    _remove_stale_partials(path)
    tmp = path.with_name(f".{path.name}.partial-{os.getpid()}")
    _UNFINISHED.add(tmp)
    try:
        yield tmp
        os.replace(tmp, path)
    except OSError as exc:
        if str(tmp) not in f"{exc} {exc.filename}":
            raise
        reason = (exc.strerror or str(exc).splitlines()[0]).replace(str(tmp), str(path))
        raise LogError(f"cannot write it ({reason})", file=path) from None
    finally:
        _UNFINISHED.discard(tmp)
        if tmp.exists():
            tmp.unlink()


INCOMPLETE = ".tfgyro-incomplete"
"""The marker a folder carries while it is being written (and after its writer was killed)."""
LOCK = ".tfgyro-lock"
"""The lock file of a folder's one writer (an flock on it, `filelock.FileLock`)."""


class FolderBusyError(LogError):
    """A folder that another process is writing."""


@contextmanager
def writing_folder(folder: str | Path, what: str):
    """Hold a folder as its one writer while the block writes it; mark it incomplete until the block ends.

    Parameters
    ----------
    folder : str or pathlib.Path
        Created if absent.
    what : str
        The writer, for the marker and messages ("campaign").

    Yields
    ------
    pathlib.Path
        The folder.

    Raises
    ------
    FolderBusyError
        Another live process holds the folder (a killed writer's lock is gone with it).
    """
    from filelock import FileLock, Timeout

    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    # an operating-system lock (flock), taken atomically and let go by the kernel when its holder
    # dies: no window in which a second writer can take a half-made lock for a stale one
    path = folder / LOCK

    def own(fd: int) -> None:   # the holder's process id, for the message of a writer refused
        os.ftruncate(fd, 0)
        os.write(fd, f"{os.getpid()}\n".encode())

    lock = FileLock(path, timeout=0, thread_local=False, on_acquired=own)
    try:
        lock.acquire()
    except Timeout:
        holder = path.read_text(errors="replace").strip() if path.exists() else ""
        who = f" (process {holder})" if holder.isdigit() else ""
        raise FolderBusyError(f"another {what}{who} is writing this folder; wait for it or choose another folder",
                              file=folder) from None
    _UNFINISHED.add(path)   # a SIGTERM removes it (`abandon_writes`); the kernel lets go of the lock
    marker = folder / INCOMPLETE
    marker.write_text(f"{what} started by process {os.getpid()}; not complete until this file is gone\n")
    try:
        yield folder
        marker.unlink()
    finally:
        _UNFINISHED.discard(path)
        lock.release()


def check_complete(folder: str | Path) -> None:
    """Refuse a folder whose writer has not finished (or was killed).

    Parameters
    ----------
    folder : str or pathlib.Path
        A folder of logs.

    Raises
    ------
    LogError
        The folder carries the `INCOMPLETE` marker.
    """
    marker = Path(folder) / INCOMPLETE
    if marker.exists():
        raise LogError(f"the folder is incomplete ({marker.read_text(errors='replace').strip()}); run its writer "
                       "again to the end before using it", file=folder)
