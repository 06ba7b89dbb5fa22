"""Atomic file output: a result file is either complete or absent, never half-written.

``write_atomic`` writes to a temporary file ``.<name>.<host>.<pid>.<random>.tmp`` beside the
target and renames it into place. Any OS error on the way (a read-only or missing directory,
a full disk, a name too long) becomes an ``OutputError`` naming the path and the problem, and
leaves no temporary file. A process killed during a write (SIGKILL) leaves its temporary file
behind; the next write of the same name removes it once it is stale: written by a process of
this host that is no longer running, or, from another host, older than ``STALE_AFTER_S``. Only
a writer of the same name can remove it, and a running process's temporary files are never
touched (two identical sweeps into one directory write the same names side by side).

Reading back: ``read_table`` is the one reader of every table gaitlab reads back (a
handed sweep's results, a summary, a Table 4, a walk); ``read_text`` reads configs and JSON.
Both read regular files only, up to a size limit (a device or FIFO would hang or never end),
and ``read_table`` checks every value it knows (``gaitlab.records.READ_BACK``).
``union_tables`` joins tables of different columns into one (a sweep's results of different
configs), so that a file of it reads whole in any Parquet reader.

``recording_writes`` records what a block writes (each file ``write_atomic`` puts into place,
each directory ``ensure_directory`` creates); ``remove_written`` removes exactly those, so a
failed run takes back its own files and nothing else, whatever else appeared meanwhile.

pandas is imported by the functions that use it (here, in ``gaitlab.records`` and in the
optimize task), not at the top of the module: importing it costs about 0.8 s of CPU, as much
as the rest of a command's start, and a sweep that only skips its complete jobs, or a job
until it writes its records, never needs it.
"""

from __future__ import annotations

import errno
import fcntl
import os
import socket
import stat as stat_mode
import tempfile
import time
from collections.abc import Callable, Iterable, Iterator, Mapping, Sequence
from contextlib import contextmanager, suppress
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any
from uuid import uuid4

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq
import yaml

from gaitlab.errors import OutputError, UserError, os_problem

if TYPE_CHECKING:
    import pandas as pd
from gaitlab.records import (
    READ_BACK,
    READ_BACK_BOOLEAN,
    READ_BACK_MAGNITUDE,
    READ_BACK_REQUIRED,
    READ_BACK_ROWS,
    READ_BACK_TEXT,
)

#: Temporary files of another host older than this (s) are stale.
STALE_AFTER_S = 3600.0
#: Files Hydra writes directly into a run or sweep directory (besides the job's log,
#: ``<hydra.job.name>.log``).
LINKED_WRITES = (".hydra", "multirun.yaml")
#: The files Hydra writes into a run's, job's or sweep's directory (besides the log,
#: ``<hydra.job.name>.log``): each must be a regular file where it exists.
HYDRA_CONFIG_FILES = ("config.yaml", "hydra.yaml", "overrides.yaml")  # in .hydra/
HYDRA_FILES = ("multirun.yaml", *(f".hydra/{name}" for name in HYDRA_CONFIG_FILES))
#: Longest file or directory name (bytes) accepted: the limit of ext4, XFS, btrfs, tmpfs.
NAME_MAX = 255


#: Largest table (bytes) gaitlab reads back.
MAX_TABLE_BYTES = 2**30
#: Largest config or JSON file (bytes) gaitlab reads back.
MAX_TEXT_BYTES = 16 * 2**20
#: The deepest nesting of mappings and lists a YAML file may have: Hydra's YAML loader
#: recurses once a level, and Python's stack ends at about a thousand.
MAX_YAML_DEPTH = 100
#: The most values (scalars, mappings, lists) a YAML file may stand for once its aliases
#: are expanded: nine levels of nine aliases of the level below stand for 9^9.
MAX_YAML_NODES = 100_000
#: The nesting at which libyaml's scanner stops ("exceeded maximum nesting depth").
LIBYAML_MAX_DEPTH = 1000


def yaml_problem(text: str) -> str | None:
    """What makes the YAML ``text`` unfit to load (nested deeper than ``MAX_YAML_DEPTH``,
    or standing for more than ``MAX_YAML_NODES`` values once its aliases are expanded), as
    '<problem>; allowed: ...', or None. From the parse events alone: no recursion, nothing
    constructed; a text that does not parse is its loader's to report."""
    loader = getattr(yaml, "CSafeLoader", yaml.SafeLoader)
    too_deep = (
        f"mappings and lists nested more than {MAX_YAML_DEPTH} levels deep; allowed: at "
        f"most {MAX_YAML_DEPTH}"
    )
    sizes: dict[str, int] = {}  # an anchor's node: how many values it stands for
    open_nodes: list[list[Any]] = [[None, 0]]  # [anchor, values] of each open collection
    try:
        for event in yaml.parse(text, Loader=loader):
            if isinstance(event, yaml.CollectionStartEvent):
                open_nodes.append([event.anchor, 1])
                if len(open_nodes) - 1 > MAX_YAML_DEPTH:
                    return too_deep
                continue
            if isinstance(event, yaml.CollectionEndEvent):
                anchor, values = open_nodes.pop()
            elif isinstance(event, yaml.ScalarEvent):
                anchor, values = event.anchor, 1
            elif isinstance(event, yaml.AliasEvent):
                anchor, values = None, sizes.get(event.anchor, 1)
            else:
                continue
            if anchor is not None:
                sizes[anchor] = values
            open_nodes[-1][1] += values
            if open_nodes[-1][1] > MAX_YAML_NODES:
                return (
                    f"more than {MAX_YAML_NODES:,} values once its aliases are expanded; "
                    f"allowed: at most {MAX_YAML_NODES:,}"
                )
    except yaml.YAMLError as exc:
        if "nesting depth" in str(getattr(exc, "problem", "")):  # libyaml's own limit
            return too_deep
    return None


def _open_regular(path: Path, limit: int) -> int:
    """A read-only descriptor of ``path`` if it is a regular file (after links) of at most
    ``limit`` bytes, else a UserError; opened without blocking, so a FIFO cannot hang."""
    try:
        fd = os.open(path, os.O_RDONLY | os.O_NONBLOCK)
    except OSError as exc:
        raise UserError(f"cannot read {os_problem(exc, path)}") from None
    info = os.fstat(fd)
    problem = None
    if not stat_mode.S_ISREG(info.st_mode):
        problem = "not a regular file (a device, FIFO, socket or directory); allowed: a file"
    elif info.st_size > limit:
        problem = f"{info.st_size} bytes; allowed: at most {limit} bytes"
    if problem is not None:
        os.close(fd)
        raise UserError(f"cannot read {path}: {problem}")
    return fd


def read_text(path: Path, limit: int = MAX_TEXT_BYTES) -> str:
    """The UTF-8 text of a regular file of at most ``limit`` bytes, or a one-line UserError."""
    with os.fdopen(_open_regular(Path(path), limit), "rb") as handle:
        data = handle.read(limit + 1)
    if len(data) > limit:
        raise UserError(f"cannot read {path}: more than {limit} bytes")
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise UserError(f"cannot read {path}: not UTF-8 text ({exc.reason})") from None


def read_table(
    path: Path,
    required: tuple[str, ...] | list[str] = (),
    columns: list[str] | None = None,
    check_values: bool = True,
) -> pa.Table:
    """A table gaitlab reads back, checked: a regular Parquet file of at most
    ``MAX_TABLE_BYTES`` and at most ``READ_BACK_ROWS`` rows, with the ``required`` columns
    and at least one row, whose known
    columns hold what ``gaitlab.records.READ_BACK`` allows (unless not ``check_values``: a
    table only copied, not used); else a one-line UserError naming the file, the column,
    the row and the value. ``columns``: read only these."""
    path = Path(path)
    fd = _open_regular(path, MAX_TABLE_BYTES)
    try:
        with os.fdopen(fd, "rb") as handle:
            parquet = pq.ParquetFile(handle)
            names = parquet.schema_arrow.names
            if parquet.metadata.num_rows > READ_BACK_ROWS:  # (its columns may compress well)
                raise UserError(
                    f"{path} has {parquet.metadata.num_rows} rows; allowed: at most "
                    f"{READ_BACK_ROWS}"
                )
            missing = [c for c in required if c not in names]
            if missing:
                raise UserError(
                    f"{path} lacks required column{'s' if len(missing) > 1 else ''} "
                    f"{', '.join(missing)}"
                )
            table = parquet.read(columns=list(columns) if columns is not None else None)
    except UserError:
        raise
    except Exception as exc:  # truncated, corrupt or not Parquet at all
        lines = str(exc).strip().splitlines() or [type(exc).__name__]
        raise UserError(f"cannot read {path}: not a readable Parquet file ({lines[0]})") from None
    if table.num_rows == 0:
        raise UserError(f"{path}: no rows; allowed: a table with at least one row")
    problem = table_problem(table) if check_values else None
    if problem is not None:
        raise UserError(f"{path}: {problem}")
    return table


def table_problem(table: pa.Table) -> str | None:
    """The first value of ``table`` that ``gaitlab.records.READ_BACK`` (for text
    ``READ_BACK_TEXT``, for true or false ``READ_BACK_BOOLEAN``) does not allow, as
    '<column> = <value> in row <k>; allowed: ...', or None."""
    import pandas as pd  # here, not at the top: see the module docstring

    names = table.column_names
    for name in (n for n in names if n in READ_BACK_TEXT):
        allowed_text = READ_BACK_TEXT[name]
        for row, value in enumerate(table.column(name).to_pylist()):
            if value not in allowed_text:
                return f"{name} = {value!r} in row {row}; allowed: {', '.join(allowed_text)}"
    for name in (n for n in names if n in READ_BACK_BOOLEAN):
        kind = table.schema.field(name).type
        if pa.types.is_boolean(kind) or pa.types.is_null(kind):
            continue
        values = table.column(name).to_pylist()  # (NaN where the objective has no such term)
        row = next((k for k, v in enumerate(values) if not _is_missing(v)), None)
        if row is not None:
            return f"{name} = {values[row]!r} in row {row}; allowed: true or false (or null)"
    gait_rows = np.ones(table.num_rows, dtype=bool)
    if "generator" in names:
        generator = table.column("generator").to_pylist()
        gait_rows = np.array([g != "none" for g in generator], dtype=bool)
    for name in (n for n in names if n in READ_BACK):
        column = table.column(name)
        try:
            values = np.asarray(
                pd.to_numeric(pd.Series(column.to_pylist(), dtype=object), errors="coerce"),
                dtype=float,
            )
        except (TypeError, ValueError):
            values = np.full(table.num_rows, np.nan)
        null = np.array([v is None for v in column.to_pylist()], dtype=bool)
        low, high = READ_BACK[name] or (-READ_BACK_MAGNITUDE, READ_BACK_MAGNITUDE)
        bad = ~np.isfinite(values) & ~(null & (name not in READ_BACK_REQUIRED))
        rows = gait_rows if name.startswith("x") else np.ones_like(gait_rows)
        with np.errstate(invalid="ignore"):
            bad |= rows & ~null & ~((values >= low) & (values <= high))
        if bad.any():
            row = int(np.argmax(bad))
            value = column[row].as_py()
            shown = "null" if value is None else repr(value)
            nullable = "" if name in READ_BACK_REQUIRED else " or null"
            allowed = f"finite numbers in [{low:g}, {high:g}]{nullable}"
            return f"{name} = {shown} in row {row}; allowed: {allowed}"
    return None


def _is_missing(value: Any) -> bool:
    """None, or a float NaN."""
    return value is None or (isinstance(value, float) and value != value)


def union_tables(tables: Sequence[pa.Table]) -> pa.Table:
    """``tables`` as one table: every column of any of them, in the order they first appear,
    null in the rows of a table without it. A column's types are promoted (integer to
    float, string to large string; a table where it is all null does not count); where they
    cannot be (a number in one table, text in another) the column becomes text."""
    same_schema: dict[pa.Schema, list[int]] = {}  # tables of one schema concatenate at once
    bare = [table.replace_schema_metadata(None) for table in tables]
    for index, table in enumerate(bare):
        same_schema.setdefault(table.schema, []).append(index)
    if len(same_schema) == 1:  # one schema (a sweep of one config): no cast, no reordering
        return pa.concat_tables(bare)  # (Arrow's first compute call costs about 0.2 s)
    parts = [pa.concat_tables([bare[k] for k in group]) for group in same_schema.values()]
    columns = [dict(zip(part.column_names, part.columns, strict=True)) for part in parts]
    names = list(dict.fromkeys(name for part in parts for name in part.column_names))
    types = {}
    for name in names:
        present = [c[name] for c in columns if name in c]
        valued = [c for c in present if c.null_count < len(c)] or present[:1]
        try:
            schemas = [pa.schema([(name, c.type)]) for c in valued]
            types[name] = pa.unify_schemas(schemas, promote_options="permissive").field(0).type
        except (pa.ArrowTypeError, pa.ArrowInvalid):
            types[name] = pa.large_string()

    def column(part: pa.Table, present: dict[str, pa.ChunkedArray], name: str) -> Any:
        if name not in present or present[name].null_count == part.num_rows:
            return pa.nulls(part.num_rows, types[name])
        return present[name].cast(types[name])

    aligned = [
        pa.table({name: column(part, present, name) for name in names})
        for part, present in zip(parts, columns, strict=True)
    ]
    if not aligned:
        return pa.table({})
    rows = np.concatenate(  # each row's place: the rows of ``tables`` in their order
        [np.repeat(group, [bare[k].num_rows for k in group]) for group in same_schema.values()]
    )
    return pa.concat_tables(aligned).take(np.argsort(rows, kind="stable"))


@contextmanager
def exclusive(path: Path) -> Iterator[None]:
    """The block holds an exclusive lock on the file ``path`` (created if missing; never
    through a symbolic link), which other processes wait for; the lock goes with the block
    or the process (``flock``)."""
    try:
        fd = os.open(path, os.O_RDWR | os.O_CREAT | os.O_NOFOLLOW, 0o666)
    except OSError as exc:
        raise OutputError(f"cannot lock {os_problem(exc, path)}") from None
    try:
        fcntl.flock(fd, fcntl.LOCK_EX)
        yield
    finally:
        os.close(fd)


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


def with_temporaries(directory: Path) -> set[Path]:
    """The files of ``directory`` that have ``.<name>.<host>.<pid>.<random>.tmp`` files
    beside them (one listing: where ``remove_stale_temporaries`` has anything to do)."""
    found = set()
    try:
        names = os.listdir(directory)
    except OSError:  # no such directory: no temporaries
        return found
    for name in names:
        if name.startswith(".") and name.endswith(".tmp"):
            target, *parts = name[1 : -len(".tmp")].rsplit(".", 3)
            if len(parts) == 3:
                found.add(Path(directory) / target)
    return found


def remove_stale_temporaries(path: Path) -> list[Path]:
    """Remove stale ``.<name>.*.tmp`` files beside ``path`` (see the module docstring)."""
    removed = []
    host = _host()
    for tmp in path.parent.glob(f".{path.name}.*.tmp"):
        parts = tmp.name[len(path.name) + 2 : -len(".tmp")].split(".")
        if len(parts) != 3:
            continue  # another file's temporary (``.a.parquet.*`` beside ``a``), or not ours
        try:
            stale = (
                not _pid_running(int(parts[1]))
                if parts[0] == host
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


@dataclass
class WriteRecord:
    """What one block wrote: files (path, device, inode) and the directories it created,
    the output directories (``roots``) it writes into, and for each file it replaced that
    it had not written itself, a link to the file replaced (path, kept) until the block
    ends."""

    roots: tuple[Path, ...] = ()
    files: list[tuple[Path, int, int]] = field(default_factory=list)
    directories: list[Path] = field(default_factory=list)
    replaced: list[tuple[Path, Path]] = field(default_factory=list)
    # hold_before_replacing's: (path, kept, the file at path when the block began)
    held: list[tuple[Path, Path, tuple[int, int] | None]] = field(default_factory=list)

    def wrote(self, path: Path) -> bool:
        """Whether the file now at ``path`` is one this block wrote."""
        try:
            stat = path.lstat()
        except OSError:
            return False
        return any((p, d, i) == (path, stat.st_dev, stat.st_ino) for p, d, i in self.files)


_RECORDS: list[WriteRecord] = []
#: Files kept (path, kept link) before a writer other than gaitlab's replaces them, for the
#: next ``recording_writes`` block to adopt (``hold_before_replacing``).
_HELD: list[tuple[Path, Path]] = []


@contextmanager
def recording_writes(*roots: Path) -> Iterator[WriteRecord]:
    """Record every file and directory this process writes while the block runs.

    ``roots`` are the output directories of the block (a run's directory, a sweep's): a
    write below one may not pass through a symbolic link inside it (``check_no_link``).

    A file the block replaces that it had not written itself (a user's, an earlier run's)
    is kept, linked under a hidden name beside it, until the block ends: ``remove_written``
    puts it back, and the end of the block removes the link.
    """
    held = [(path, kept, file_identity(path)) for path, kept in _HELD]  # (Hydra's, now)
    record = WriteRecord(tuple(Path(os.path.abspath(r)) for r in roots), held=held)
    _HELD.clear()
    _RECORDS.append(record)
    try:
        yield record
    finally:
        _RECORDS.remove(record)
        for kept in [kept for _, kept in record.replaced] + [h[1] for h in record.held]:
            kept.unlink(missing_ok=True)


def hold_before_replacing(paths: Iterable[Path]) -> None:
    """Move each file of ``paths`` that a writer other than gaitlab's is about to rewrite
    (Hydra's ``.hydra/*.yaml`` of a run into an existing directory) to a hidden name: the
    next ``recording_writes`` block (the run's job) adopts the links, and ``remove_written``
    puts the files back; ``restore_held`` puts back those no block adopted (the command
    ended before its job)."""
    for path in paths:
        kept = keep_link(path, move=True)  # Hydra rewrites the file itself, not a new one
        if kept is not None:
            _HELD.append((path, kept))


def restore_held(put_back: bool = True) -> None:
    """Put back the files ``hold_before_replacing`` kept that no block adopted (with
    ``put_back`` False, only drop their links: the command succeeded without a job)."""
    if put_back:
        for path, kept in reversed(_HELD):
            put_back_kept(path, kept, file_identity(path))
    for _, kept in _HELD:
        kept.unlink(missing_ok=True)
    _HELD.clear()


def file_identity(path: Path) -> tuple[int, int] | None:
    """(device, inode) of the file at ``path`` (None: none there)."""
    try:
        info = path.lstat()
    except OSError:
        return None
    return info.st_dev, info.st_ino


def put_back_kept(path: Path, kept: Path, written: tuple[int, int] | None) -> None:
    """Put the file ``kept`` (``keep_link``) back at ``path``, unless ``path`` is no longer
    the file ``written`` (``file_identity`` of what replaced it): another process's since,
    which stays."""
    if file_identity(path) == written:
        with suppress(OSError):
            os.replace(kept, path)


def remove_written(record: WriteRecord) -> None:
    """Remove the files of ``record`` that are still the very files written (same inode),
    putting back each file one of them replaced, then the directories it created, if
    empty; never anything else."""
    for path, device, inode in reversed(record.files):
        try:
            stat = path.lstat()
            if (stat.st_dev, stat.st_ino) == (device, inode):
                path.unlink()
        except OSError:
            pass
    for path, kept in reversed(record.replaced):
        if not path.exists() and not path.is_symlink():  # (our file, removed above)
            with suppress(OSError):
                os.link(kept, path)
    for path, kept, written in reversed(record.held):
        put_back_kept(path, kept, written)
    for directory in reversed(record.directories):
        with suppress(OSError):  # only when empty: another process's files keep it
            directory.rmdir()


def _keep_replaced(path: Path) -> None:
    """Before ``path`` is replaced: a hidden link to the file there (``recording_writes``),
    unless no block records writes, there is none, or the block wrote it itself."""
    if not _RECORDS or all(record.wrote(path) for record in _RECORDS):
        return
    kept = keep_link(path)
    if kept is None:
        return
    for record in _RECORDS:
        if not record.wrote(path):
            record.replaced.append((path, kept))


def keep_link(path: Path, move: bool = False) -> Path | None:
    """A hidden hard link to the regular file at ``path``, which a write to ``path`` by
    ``write_atomic`` (a new file renamed into place) leaves as it was, or with ``move`` the
    file itself moved to that name, for a writer that rewrites the file in place;
    ``put_back_kept`` puts it back (None: no such file, or a file system without hard
    links, where the file is replaced as before)."""
    if not path.is_file() or path.is_symlink():
        return None
    kept = path.with_name(f".{path.name}.{_host()}.{os.getpid()}.{uuid4().hex[:8]}.kept")
    try:
        (os.rename if move else os.link)(path, kept)
    except OSError:
        return None
    return kept


def check_no_link(directory: Path) -> None:
    """OutputError when writing into ``directory`` would follow a symbolic link out of the
    directory being written: any link from ``directory`` up to the output directory that
    holds it (a root of ``recording_writes``; the root itself may be a link, as the user
    named it), or, outside every root, ``directory`` itself being a link."""
    directory = Path(os.path.abspath(directory))
    roots = [r for rec in _RECORDS for r in rec.roots if r == directory or r in directory.parents]
    stop = max(roots, key=lambda r: len(r.parts)) if roots else directory.parent
    for part in (directory, *directory.parents):
        if part == stop or part == part.parent:
            return
        if part.is_symlink():
            raise OutputError(
                f"cannot write into {directory}: {part} is a symbolic link; allowed: a real "
                "directory (gaitlab never follows a link out of the directory it writes)"
            )


def ensure_directory(directory: Path) -> Path:
    """Create ``directory`` (and parents), or OutputError naming it and the problem.

    Refuses a path through a symbolic link (``check_no_link``); the directories it creates
    are recorded (``recording_writes``).
    """
    directory = Path(directory)
    check_no_link(directory)
    missing = [p for p in (directory, *directory.parents) if not p.exists()]
    for part in reversed(missing):
        try:
            os.mkdir(part)
        except FileExistsError:
            if not part.is_dir():
                raise OutputError(
                    f"cannot write into {directory}: {part} exists and is not a directory"
                ) from None
            continue  # another process made it meanwhile: not ours to remove
        except OSError as exc:
            raise OutputError(f"cannot create {os_problem(exc, directory)}") from None
        for record in _RECORDS:
            record.directories.append(part)
    if not directory.is_dir():
        raise OutputError(f"cannot write into {directory}: it exists and is not a directory")
    return directory


def check_output_dir(directory: Path, job_name: str = "gaitlab") -> None:
    """OutputError unless ``directory`` can be created and written (nothing is created).

    Checks every component's length against the file system's limit (255 bytes on most),
    that an existing ``directory`` holds no symbolic link to a directory or in place of a
    file Hydra writes there (``check_no_linked_entries``), then makes and removes a probe
    directory in the deepest existing ancestor.
    """
    directory = Path(directory).absolute()
    try:
        str(directory).encode("utf-8")
    except UnicodeEncodeError:  # bytes that are no UTF-8 text (the tables cannot hold them)
        raise OutputError(
            f"cannot create {ascii(str(directory))}: the path is not UTF-8 text; allowed: a "
            "path of UTF-8 text"
        ) from None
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
    if existing == directory:
        check_no_linked_entries(directory, job_name=job_name)
    try:
        tempfile.TemporaryDirectory(dir=existing, prefix=".gaitlab-probe-").cleanup()
    except OSError as exc:
        code = errno.EROFS if _read_only_fs(existing) else (exc.errno or errno.EACCES)
        if existing == directory:
            problem = os_problem(OSError(code, os.strerror(code)), "")
            raise OutputError(f"cannot write into {directory}: {problem}") from None
        problem = os_problem(OSError(code, os.strerror(code)), existing)
        raise OutputError(f"cannot create {directory}: {problem}") from None


def check_no_linked_entries(
    directory: Path, itself_too: bool = False, job_name: str = "gaitlab"
) -> None:
    """OutputError when the existing ``directory`` holds a symbolic link to a directory or
    in place of a file Hydra writes there (``LINKED_WRITES``, ``HYDRA_FILES``, the log
    ``<job_name>.log``), one of those files that is not a regular file (a directory, a FIFO
    that would hold the run) or, with
    ``itself_too``, is one itself (a sweep's job directory; a run directory may be a link,
    as the user named it). A directory that does not exist holds none."""
    directory = Path(directory).absolute()
    if itself_too and directory.is_symlink():
        raise OutputError(
            f"cannot write into {directory}: it is a symbolic link; allowed: a real directory "
            "(gaitlab never follows a link out of the directory it writes)"
        )
    if not directory.is_dir():
        return
    log_name = f"{job_name}.log"
    for entry in directory.iterdir():
        written = entry.name in LINKED_WRITES or entry.name == log_name
        if entry.is_symlink() and (entry.is_dir() or written):
            raise _linked(directory, entry)
    for name in (*HYDRA_FILES, log_name):
        path = directory / name
        try:
            info = path.lstat()
        except (FileNotFoundError, NotADirectoryError):
            continue
        if stat_mode.S_ISLNK(info.st_mode):
            raise _linked(directory, path)
        if not stat_mode.S_ISREG(info.st_mode):
            raise OutputError(
                f"cannot write into {directory}: {path} is not a regular file; allowed: a "
                f"regular file or nothing at {name} (Hydra writes it; a FIFO would hold the "
                "run)"
            )
        if name == log_name and info.st_nlink > 1:  # appended to in place, all its names
            raise OutputError(
                f"cannot write into {directory}: {path} has {info.st_nlink} names (hard "
                "links); allowed: a log of one name (the run appends to it, which would "
                "change the file under its other names)"
            )


def _linked(directory: Path, entry: Path) -> OutputError:
    return OutputError(
        f"cannot write into {directory}: {entry} is a symbolic link; allowed: a real "
        "directory or file (gaitlab never follows a link out of the directory it writes)"
    )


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
        _keep_replaced(path)
        os.replace(tmp, path)
        stat = path.lstat()
        for record in _RECORDS:
            record.files.append((path, stat.st_dev, stat.st_ino))
    except OSError as exc:
        raise OutputError(f"cannot write {os_problem(exc, path)}") from None
    finally:
        tmp.unlink(missing_ok=True)
    return path


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


#: The schemas ``columns_table`` has made, by column names and kinds (``_column_kind``).
_SCHEMAS: dict[tuple[tuple[str, str], ...], pa.Schema] = {}


def _column_kind(values: Any) -> str:
    """What decides a column's type in a DataFrame: its dtype, or its values' Python types."""
    dtype = getattr(values, "dtype", None)
    if dtype is not None:
        return str(dtype)
    return ",".join(sorted({type(value).__name__ for value in values}))


def columns_table(columns: Mapping[str, Any]) -> pa.Table:
    """``pa.Table.from_pandas(pd.DataFrame(columns), preserve_index=False)``, the same table
    with the same schema and pandas metadata, without building the DataFrame once the
    schema is known: pandas makes it once per column names and kinds (dtypes, or the
    values' Python types), then each column is converted by itself (NaN as null, as
    pandas'), several times faster than through a DataFrame for a job's few rows."""
    key = tuple((name, _column_kind(values)) for name, values in columns.items())
    schema = _SCHEMAS.get(key)
    if schema is None:
        import pandas as pd  # here, not at the top: see the module docstring

        table = pa.Table.from_pandas(pd.DataFrame(columns), preserve_index=False)
        _SCHEMAS[key] = table.schema
        return table
    arrays = [
        pa.array(values, type=column.type, from_pandas=True)
        for values, column in zip(columns.values(), schema, strict=True)
    ]
    return pa.Table.from_arrays(arrays, schema=schema)


def write_parquet(data: pd.DataFrame | Mapping[str, Any], path: Path) -> Path:
    """Write ``data`` to ``path`` atomically: a DataFrame (without its index), or columns
    (``columns_table``) as the DataFrame of them would be written."""
    if isinstance(data, Mapping):
        table = columns_table(data)
    elif data.attrs or not all(isinstance(name, str) for name in data.columns):
        frame = data
        return write_atomic(path, lambda tmp: frame.to_parquet(tmp, index=False))
    else:  # what ``frame.to_parquet(path, index=False)`` writes, without pandas' path handling
        table = pa.Table.from_pandas(data, preserve_index=False)
    return write_atomic(path, lambda tmp: pq.write_table(table, tmp, compression="snappy"))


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
