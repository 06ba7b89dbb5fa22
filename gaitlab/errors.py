"""The errors a user's input or environment causes, at every layer of gaitlab, and their one-line
messages.

Components check every configurable number where it is declared (``check_number``,
``check_numbers``) and raise ``InvalidValue``, a ValueError naming the key, the value and the
allowed range; the tasks turn it into a ``UserError`` with the config section in front of the
key (``objective.safety_factor = 'abc'; allowed: ...``). ``one_line`` turns any exception that
reaches the command line into one line.
"""

from __future__ import annotations

import errno
import math
import numbers
from collections.abc import Sequence
from typing import Any


class UserError(ValueError):
    """Bad input from the user: reported as one line, with a non-zero exit."""


class OutputError(UserError):
    """A file or directory cannot be written (read-only, missing, full disk, name too long)."""


class Interrupted(KeyboardInterrupt):
    """SIGINT or SIGTERM ended the run; ``done`` of ``total`` jobs were complete by then."""

    def __init__(self, signum: int, done: int | None = None, total: int | None = None) -> None:
        super().__init__(signum)
        self.signum = signum
        self.done = done
        self.total = total


def interrupted_message(
    done: int | None = None, total: int | None = None, sweep: bool = False
) -> str:
    """The line a run or sweep ended by SIGINT or SIGTERM prints (after ``gaitlab: ``): the
    count of the sweep's complete jobs where known, for a sweep stopped before it counted
    them that it was, else a single run's."""
    if total is not None:
        counts = f"{done or 0} of {total} jobs complete"
    elif sweep:
        counts = "the sweep stopped before it counted its jobs"
    else:
        counts = "0 of 1 jobs complete"
    return f"interrupted; {counts}, rerun the same command to resume"


def is_sweep_command(argv: list[str]) -> bool:
    """Whether the command line ``argv`` (without the program) asks for a sweep: Hydra's
    ``-m`` or ``--multirun``, which argparse also takes abbreviated (``--multi``)."""
    return any(arg == "-m" or (len(arg) > 2 and "--multirun".startswith(arg)) for arg in argv)


class SweepIncomplete(Exception):
    """Some jobs of a sweep failed or were not run; the message says how many and why."""

    def __init__(self, message: str, bad_input: bool) -> None:
        super().__init__(message)
        self.bad_input = bad_input


class InvalidValue(ValueError):
    """A configurable value out of its type or range: ``key = value; allowed: allowed``."""

    def __init__(self, key: str, value: Any, allowed: str, note: str = "") -> None:
        self.key, self.value, self.allowed, self.note = key, value, allowed, note
        super().__init__(self.message())

    def message(self, prefix: str = "") -> str:
        """The one-line message, with ``prefix`` (a config section) before the key."""
        key = f"{prefix}.{self.key}" if prefix else self.key
        note = f" ({self.note})" if self.note else ""
        return f"{key} = {_show(self.value)}{note}; allowed: {self.allowed}"


def _show(value: Any) -> str:
    text = repr(value) if isinstance(value, str) else str(value)
    return text if len(text) <= 60 else text[:57] + "..."


def _fmt(x: float) -> str:
    return str(x) if isinstance(x, int) else f"{x:g}"


def describe_range(
    low: float | None,
    high: float | None,
    *,
    low_open: bool = False,
    high_open: bool = False,
    integer: bool = False,
    unit: str = "",
) -> str:
    """Words for an allowed range: 'a finite number in (0, 0.5] s', 'an integer >= 1'."""
    kind = "an integer" if integer else "a finite number"
    if low is not None and high is not None:
        text = (
            f"{kind} in {'(' if low_open else '['}{_fmt(low)}, {_fmt(high)}"
            f"{')' if high_open else ']'}"
        )
    elif low is not None:
        text = f"{kind} {'>' if low_open else '>='} {_fmt(low)}"
    elif high is not None:
        text = f"{kind} {'<' if high_open else '<='} {_fmt(high)}"
    else:
        text = kind
    return f"{text} {unit}".rstrip()


def check_number(
    key: str,
    value: Any,
    low: float | None = None,
    high: float | None = None,
    *,
    low_open: bool = False,
    high_open: bool = False,
    integer: bool = False,
    optional: bool = False,
    unit: str = "",
) -> Any:
    """``value`` as a float (int if ``integer``), or InvalidValue naming key, value and range.

    Rejects bools, strings and other non-numbers, NaN and infinities, non-integral values
    where an integer is wanted, and values outside [low, high] (open ends with ``low_open`` /
    ``high_open``). ``optional`` lets None through (returned as None).
    """
    if value is None and optional:
        return None
    allowed = describe_range(
        low, high, low_open=low_open, high_open=high_open, integer=integer, unit=unit
    )
    if optional:
        allowed = f"null or {allowed}"
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise InvalidValue(key, value, allowed)
    if not math.isfinite(value) or (integer and value != int(value)):
        raise InvalidValue(key, value, allowed)
    if (low is not None and (value < low or (low_open and value == low))) or (
        high is not None and (value > high or (high_open and value == high))
    ):
        raise InvalidValue(key, value, allowed)
    return int(value) if integer else float(value)


def check_numbers(
    key: str,
    values: Any,
    length: int | None = None,
    low: float | None = None,
    high: float | None = None,
    unit: str = "",
) -> list[float]:
    """A list of finite floats in [low, high] (of ``length`` items if given), or InvalidValue."""
    allowed = describe_range(low, high, unit=unit).replace("a finite number", "finite numbers")
    allowed = f"{length if length is not None else 'a list of'} {allowed}"
    if isinstance(values, (str, bytes)) or not isinstance(values, Sequence):
        raise InvalidValue(key, values, allowed)
    if length is not None and len(values) != length:
        raise InvalidValue(key, list(values), allowed, f"{len(values)} values")
    for k, item in enumerate(values):
        try:
            check_number(f"{key}[{k}]", item, low, high)
        except InvalidValue:
            raise InvalidValue(f"{key}[{k}]", item, allowed.replace(f"{length} ", "", 1)) from None
    return [float(v) for v in values]


def one_line(exc: BaseException) -> str:
    """One line saying what went wrong, for the command line (no traceback).

    OS errors name the path and the problem; YAML errors the file, line and column;
    Hydra's override-parser errors the override; anything else its first line.
    """
    if isinstance(exc, InvalidValue):
        return exc.message()
    if isinstance(exc, OSError) and not isinstance(exc, UserError):
        return os_problem(exc)
    yaml_line = _yaml_problem(exc)
    if yaml_line:
        return yaml_line
    text = str(exc).strip()
    name = type(exc).__name__
    if name == "LexerNoViableAltException" or "LexerNoViableAltException" in text:
        override = text.splitlines()[0].split(":", 1)[-1].strip()
        return (
            f"cannot parse the override {override!r}: quote values with spaces or non-ASCII "
            "characters, e.g. 'hydra.run.dir=\"outputs/é\"'"
        )
    first = text.splitlines()[0] if text else name
    return first if isinstance(exc, UserError | ValueError) else f"{name}: {first}"


def os_problem(exc: OSError, path: Any = None) -> str:
    """'<path>: <problem>' for an OS error, with a hint for the common ones."""
    path = path if path is not None else (exc.filename or "")
    problem = exc.strerror or str(exc) or type(exc).__name__
    hints = {
        errno.EACCES: "no permission to write there; choose another directory",
        errno.EROFS: "choose another directory",
        errno.ENOSPC: "the disk is full; free space or choose another directory",
        errno.EFBIG: "the file exceeds the allowed size (disk quota or file-size limit)",
        errno.EDQUOT: "the disk quota is exhausted",
        errno.ENAMETOOLONG: "a name is longer than the file system allows, usually 255 bytes",
        errno.ENOENT: "no such file or directory",
    }
    hint = hints.get(exc.errno)
    text = f"{problem} ({hint})" if hint and hint != problem.lower() else problem
    return f"{path}: {text}" if path else text


def _yaml_problem(exc: BaseException) -> str | None:
    """'<file>: invalid YAML (<problem> at line L column C)' for a yaml error in the chain."""
    seen = set()
    while exc is not None and id(exc) not in seen:
        seen.add(id(exc))
        mark = getattr(exc, "problem_mark", None)
        if type(exc).__module__.startswith("yaml") and mark is not None:
            problem = getattr(exc, "problem", None) or "syntax error"
            return (
                f"{mark.name}: invalid YAML ({problem} at line {mark.line + 1} "
                f"column {mark.column + 1})"
            )
        exc = exc.__cause__ or exc.__context__
    return None
