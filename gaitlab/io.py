"""Atomic file output: a result file is either complete or absent, never half-written.

``write_atomic`` writes to a temporary file ``.<name>.<host>.<pid>.<random>.tmp`` beside the
target and renames it into place. Any OS error on the way (a read-only or missing directory,
a full disk, a name too long) becomes an ``OutputError`` naming the path and the problem, and
leaves no temporary file. A process killed during a write (SIGKILL) leaves its temporary file
behind; the next write of the same name removes it once it is stale: written by a process of
this host that is no longer running, or, from another host, older than ``STALE_AFTER_S``. Only
a writer of the same name can remove it, and within a sweep every job writes its own names, so
a running job's temporary files are never touched by another job.
"""

from __future__ import annotations

import errno
import os
import socket
import tempfile
import time
from collections.abc import Callable
from pathlib import Path

import pandas as pd

from gaitlab.errors import OutputError, os_problem

#: Temporary files of another host older than this (s) are stale.
STALE_AFTER_S = 3600.0
#: Longest file or directory name (bytes) accepted: the limit of ext4, XFS, btrfs, tmpfs.
NAME_MAX = 255


def _host() -> str:
    return socket.gethostname().replace(".", "_") or "host"


def _pid_running(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


def remove_stale_temporaries(path: Path) -> list[Path]:
    """Remove stale ``.<name>.*.tmp`` files beside ``path`` (see the module docstring)."""
    removed = []
    host = _host()
    for tmp in path.parent.glob(f".{path.name}.*.tmp"):
        parts = tmp.name[len(path.name) + 2 : -len(".tmp")].split(".")
        try:
            mine = len(parts) == 3 and parts[0] == host
            stale = (
                not _pid_running(int(parts[1]))
                if mine
                else time.time() - tmp.stat().st_mtime > STALE_AFTER_S
            )
        except (ValueError, OSError):
            continue
        if stale:
            try:
                tmp.unlink()
                removed.append(tmp)
            except OSError:
                pass
    return removed


def ensure_directory(directory: Path) -> Path:
    """Create ``directory`` (and parents), or OutputError naming it and the problem."""
    directory = Path(directory)
    try:
        directory.mkdir(parents=True, exist_ok=True)
    except FileExistsError:
        raise OutputError(
            f"cannot write into {directory}: it exists and is not a directory"
        ) from None
    except OSError as exc:
        raise OutputError(f"cannot create {os_problem(exc, directory)}") from None
    return directory


def check_output_dir(directory: Path) -> None:
    """OutputError unless ``directory`` can be created and written (nothing is created).

    Checks every component's length against the file system's limit (255 bytes on most),
    then makes and removes a probe directory in the deepest existing ancestor.
    """
    directory = Path(directory).absolute()
    for part in directory.parts:
        if len(os.fsencode(part)) > NAME_MAX:
            code = errno.ENAMETOOLONG
            raise OutputError(
                f"cannot create {os_problem(OSError(code, os.strerror(code)), directory)}"
            )
    existing = directory
    while not existing.exists():
        existing = existing.parent
    if not existing.is_dir():
        raise OutputError(f"cannot create {directory}: {existing} is not a directory")
    try:
        tempfile.TemporaryDirectory(dir=existing, prefix=".gaitlab-probe-").cleanup()
    except OSError as exc:
        code = errno.EROFS if _read_only_fs(existing) else (exc.errno or errno.EACCES)
        if existing == directory:
            problem = os_problem(OSError(code, os.strerror(code)), "")
            raise OutputError(f"cannot write into {directory}: {problem}") from None
        problem = os_problem(OSError(code, os.strerror(code)), existing)
        raise OutputError(f"cannot create {directory}: {problem}") from None


def _read_only_fs(path: Path) -> bool:
    try:
        return bool(os.statvfs(path).f_flag & os.ST_RDONLY)
    except OSError:
        return False


def write_atomic(path: Path, write: Callable[[Path], None]) -> Path:
    """Call ``write(tmp)`` on a temporary file beside ``path``, then rename it into place.

    Raises OutputError (one line: the path and the problem) for any OS error; neither the
    target nor a temporary file is left behind then.
    """
    path = Path(path)
    ensure_directory(path.parent)
    remove_stale_temporaries(path)
    try:
        fd, tmp_name = tempfile.mkstemp(
            prefix=f".{path.name}.{_host()}.{os.getpid()}.", suffix=".tmp", dir=path.parent
        )
    except OSError as exc:
        raise OutputError(f"cannot write {os_problem(exc, path)}") from None
    os.close(fd)
    tmp = Path(tmp_name)
    try:
        write(tmp)
        os.chmod(tmp, 0o666 & ~_umask())  # mkstemp makes files private; results are not
        with open(tmp, "rb") as handle:
            os.fsync(handle.fileno())
        os.replace(tmp, path)
    except OSError as exc:
        raise OutputError(f"cannot write {os_problem(exc, path)}") from None
    finally:
        tmp.unlink(missing_ok=True)
    return path


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def write_parquet(frame: pd.DataFrame, path: Path) -> Path:
    """Write ``frame`` (without its index) to ``path`` atomically."""
    return write_atomic(path, lambda tmp: frame.to_parquet(tmp, index=False))


def write_text(text: str, path: Path) -> Path:
    """Write ``text`` (UTF-8) to ``path`` atomically."""
    return write_atomic(path, lambda tmp: tmp.write_text(text, encoding="utf-8"))


def save_figure(figure, path: Path) -> Path:
    """Save a matplotlib figure atomically and close it."""
    import matplotlib.pyplot as plt

    try:
        return write_atomic(path, lambda tmp: figure.savefig(tmp, format=path.suffix[1:], dpi=110))
    finally:
        plt.close(figure)
