"""Step-length mappers: desired step length -> (R_hs,support, R_ks,support, R_hs,swing, R_ks,swing).

Built-in mappers, registered in ``gaitlab.registry.mappers`` on import:

* ``"fis"`` - :class:`FuzzyMapper`, the paper's four Takagi-Sugeno FISs (Section 5.4);
* ``"lookup"`` - :class:`LookupTableMapper`, Yang et al.'s (2007) lookup table.

A fitted mapper is saved with ``mapper.save(path)`` and read back with :func:`load_mapper`.
``PAPER_TABLE4`` holds the paper's training data (Table 4).
"""

import json
import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from gaitlab import paper
from gaitlab.errors import UserError
from gaitlab.io import read_text
from gaitlab.mappers.base import (
    FORMAT_VERSION,
    OUTPUT_NAMES,
    MapperFileError,
    NotFittedError,
    StepLengthMapper,
)
from gaitlab.mappers.fis import FuzzyMapper
from gaitlab.mappers.lookup import LookupTableMapper
from gaitlab.registry import UnknownComponentError, mappers

__all__ = [
    "FORMAT_VERSION",
    "OUTPUT_NAMES",
    "PAPER_TABLE4",
    "PAPER_TABLE5",
    "FuzzyMapper",
    "LookupTableMapper",
    "MapperFileError",
    "NotFittedError",
    "PaperTable",
    "StepLengthMapper",
    "load_mapper",
]


def _frozen(values: list) -> np.ndarray:
    a = np.array(values, dtype=float)
    a.flags.writeable = False
    return a


@dataclass(frozen=True, eq=False)
class PaperTable:
    """Step lengths (m, shape (N,)) and R rows (shape (N, 4), columns ``columns``)."""

    step_lengths: np.ndarray
    R: np.ndarray
    columns: tuple[str, ...] = OUTPUT_NAMES


#: Table 4: R factors searched by SaDE for desired step lengths 5, 4, 3, 2, 1 and 0 cm, in the
#: paper's row order; columns hs_support, ks_support, hs_swing, ks_swing. Read-only arrays.
PAPER_TABLE4 = PaperTable(step_lengths=_frozen(paper.TABLE4_STEPS), R=_frozen(paper.TABLE4_R))


def load_mapper(path: str | os.PathLike[str]) -> StepLengthMapper:
    """Read a mapper written by ``StepLengthMapper.save`` and rebuild it, fitted.

    The class is looked up in ``gaitlab.registry.mappers`` by the file's ``"mapper"`` name.
    Raises MapperFileError (a ValueError), with a one-line message naming the file, if the
    file is missing or unreadable, not JSON, of another format version, declares its outputs
    in another order than Table 4's (``OUTPUT_NAMES``; a file without ``"outputs"`` is read
    in that order), names an unknown mapper, or has missing or ill-shaped hyperparameters
    or fitted fields.
    """
    path = Path(path)
    if not path.exists():
        raise MapperFileError(f"mapper file {path}: no such file")
    try:
        text = read_text(path)  # a regular file of bounded size only
    except UserError as exc:
        problem = str(exc).removeprefix(f"cannot read {path}: ")
        raise MapperFileError(f"mapper file {path}: cannot read it ({problem})") from None
    try:
        state = json.loads(text)
    except json.JSONDecodeError as exc:
        raise MapperFileError(
            f"mapper file {path}: invalid JSON ({exc.msg} at line {exc.lineno} column {exc.colno})"
        ) from None
    except RecursionError:
        raise MapperFileError(f"mapper file {path}: JSON nested too deeply") from None
    if not isinstance(state, dict):
        raise MapperFileError(
            f"mapper file {path}: expected a JSON object, got {type(state).__name__}"
        )
    for key in ("format_version", "mapper", "params", "fitted"):
        if key not in state:
            raise MapperFileError(f"mapper file {path}: field {key!r} is missing")
    version = state["format_version"]
    if version != FORMAT_VERSION or isinstance(version, bool):
        raise MapperFileError(
            f"mapper file {path}: unsupported format_version {version!r} "
            f"(this gaitlab reads {FORMAT_VERSION})"
        )
    outputs = state.get("outputs", list(OUTPUT_NAMES))
    if outputs != list(OUTPUT_NAMES):
        raise MapperFileError(
            f"mapper file {path}: outputs {outputs!r}; allowed: {list(OUTPUT_NAMES)} (Table "
            "4's order, the one gaitlab applies R in)"
        )
    name = state["mapper"]
    if not isinstance(name, str):
        raise MapperFileError(f"mapper file {path}: field 'mapper' must be a string")
    try:
        cls = mappers.get(name)
    except UnknownComponentError as exc:
        raise MapperFileError(f"mapper file {path}: {exc}") from None
    if not (isinstance(cls, type) and issubclass(cls, StepLengthMapper)):
        raise MapperFileError(
            f"mapper file {path}: registered mapper {name!r} is not a StepLengthMapper"
        )
    try:
        return cls.from_state(state["params"], state["fitted"])
    except RecursionError:
        raise MapperFileError(f"mapper file {path}: fields nested too deeply") from None
    except ValueError as exc:
        raise MapperFileError(f"mapper file {path}: {exc}") from None


#: Table 5 as printed: consequents (k_m1, k_m2) of rules m = 1..5 (shape (4, 5, 2)), outputs
#: in Table 4's order. Its (k_41, k_42) of FLS_hs,support repeat k_31 = 7.3103: a misprint.
PAPER_TABLE5 = _frozen(paper.TABLE5)
