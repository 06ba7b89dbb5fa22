"""Where numba keeps gaitlab's compiled functions: a cache directory outside the package.

numba's default cache for ``@njit(cache=True)`` is the ``__pycache__`` directory beside the
source file. For an installed gaitlab that is ``site-packages/gaitlab/__pycache__``, which
pip does not remove on uninstall: the leftover ``site-packages/gaitlab`` directory is then a
namespace package that shadows a later editable install. So gaitlab's compiled modules call
``use_cache_dir()`` before they define any function: unless the user chose a directory with
``NUMBA_CACHE_DIR``, numba caches under ``$XDG_CACHE_HOME/gaitlab/numba`` (default
``~/.cache/gaitlab/numba``), or, where that cannot be written, in a directory of this
user's alone under the system's temporary directory (``gaitlab-numba-cache-<uid>``, which
must be the user's own and written by nobody else, else a new one for the process: numba
loads its cache with pickle). numba names each source directory's cache by its full path,
so two installations never share cached code.

It imports nothing of gaitlab's, so any layer may use it.
"""

from __future__ import annotations

import atexit
import contextlib
import os
import shutil
import stat
import tempfile
from pathlib import Path
from typing import Any

import numba


def user_cache_dir() -> Path:
    """``$XDG_CACHE_HOME/gaitlab/numba``, or ``~/.cache/gaitlab/numba``."""
    base = os.environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
    return Path(base) / "gaitlab" / "numba"


def _writable(directory: Path) -> bool:
    try:
        directory.mkdir(parents=True, exist_ok=True)
    except OSError:
        return False
    return os.access(directory, os.W_OK | os.X_OK)


def use_cache_dir() -> Path:
    """Point numba's cache at gaitlab's cache directory (unless ``NUMBA_CACHE_DIR`` is set).

    Returns the directory numba caches in.
    """
    if numba.config.CACHE_DIR:  # the user's NUMBA_CACHE_DIR
        return Path(numba.config.CACHE_DIR)
    try:
        directory = user_cache_dir()
    except RuntimeError:  # no home directory
        directory = None
    if directory is None or not _writable(directory):
        directory = Path(tempfile.gettempdir()) / f"gaitlab-numba-cache-{os.getuid()}"
        if not _private(directory):
            directory = Path(tempfile.mkdtemp(prefix="gaitlab-numba-cache-"))
            atexit.register(shutil.rmtree, directory, ignore_errors=True)
    numba.config.CACHE_DIR = str(directory)
    return directory


def _private(directory: Path) -> bool:
    """Whether ``directory`` is (made, if missing) this user's alone: a real directory, not
    a link, owned by this user, that nobody else may write. numba loads its cache with
    pickle, so a cache another user could write into would run their code."""
    try:
        directory.mkdir(mode=0o700, exist_ok=True)
        info = directory.lstat()
    except OSError:
        return False
    owned = info.st_uid == os.getuid()
    return stat.S_ISDIR(info.st_mode) and owned and not info.st_mode & (stat.S_IWGRP | stat.S_IWOTH)


def cached(dispatcher: Any) -> bool:
    """Whether numba's cache holds compiled code of ``dispatcher`` (an ``@njit(cache=True)``
    function), found without loading or compiling anything: its index file
    (``<module>.<function>-<line>.py<version>.nbi`` under ``dispatcher.stats.cache_path``) is
    there. The index's path is numba's own (its cache object's), read where numba keeps it;
    where it cannot be read, False."""
    try:
        index = dispatcher._cache._cache_file._index_path
    except AttributeError:
        return False
    return Path(index).is_file()


#: The file under the cache directory that counts the generations run on numpy steps that
#: compiled ones could have run (``numpy_generations``).
NUMPY_GENERATIONS_FILE = "gaitlab-numpy-generations"


def numpy_generations() -> int:
    """The generations this installation's runs have made on the DE family's numpy steps
    with numba loaded, as ``add_numpy_generations`` counted them (0 where unreadable)."""
    try:
        return int((use_cache_dir() / NUMPY_GENERATIONS_FILE).read_text(encoding="ascii"))
    except (OSError, ValueError):
        return 0


def add_numpy_generations(count: int) -> None:
    """Add ``count`` to ``numpy_generations`` (replacing its file; where it cannot be written,
    nothing: the count only decides when to compile)."""
    directory = use_cache_dir()
    total = numpy_generations() + count
    try:
        fd, name = tempfile.mkstemp(dir=directory, prefix=f".{NUMPY_GENERATIONS_FILE}.")
    except OSError:
        return
    try:
        with os.fdopen(fd, "w", encoding="ascii") as handle:
            handle.write(str(total))
        os.replace(name, directory / NUMPY_GENERATIONS_FILE)
    except OSError:
        with contextlib.suppress(OSError):
            os.unlink(name)
