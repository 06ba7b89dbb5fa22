"""What the tasks share: building components from a config (``gaitlab.components``,
re-exported here), checking user input, reading input tables and progress lines."""

from __future__ import annotations

import logging
import math
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
from omegaconf import DictConfig, OmegaConf

from gaitlab.components import Components, build, build_components, load_robot
from gaitlab.errors import UserError
from gaitlab.generators.base import PARAMETERS, R_FACTORS, Generator
from gaitlab.records import TERM_COLUMNS, TERM_UNITS

__all__ = [
    "Components",
    "UserError",
    "build",
    "build_components",
    "check_dt",
    "format_terms",
    "gait_parameters",
    "load_robot",
    "number_vector",
    "progress_line",
    "r_factors",
    "read_input_table",
]

_progress_log = logging.getLogger("gaitlab.progress")


def progress_line(label: str, message: str) -> None:
    """One progress line of the job ``label`` (optimizer/generator/seed), through logging.

    Every task's plain progress line goes through here (a terminal gets a bar from
    ``gaitlab.progress`` instead).
    """
    _progress_log.info("[%s] %s", label, message)


def number_vector(value: Any, length: int, what: str, allowed: str) -> np.ndarray:
    """A finite float vector of the given length from a config value, or a UserError."""
    if value is None:
        raise UserError(f"{what} is missing; allowed: {allowed}")
    items = OmegaConf.to_container(value) if OmegaConf.is_config(value) else value
    if not isinstance(items, (list, tuple)):
        raise UserError(f"{what} must be a list; allowed: {allowed}")
    if len(items) != length:
        raise UserError(f"{what} has {len(items)} values; allowed: {allowed}")
    numbers = []
    for item in items:
        if isinstance(item, bool) or not isinstance(item, (int, float)):
            raise UserError(f"{what} holds {item!r}, not a number; allowed: {allowed}")
        if not math.isfinite(item):
            raise UserError(f"{what} holds {item}, not a finite number; allowed: {allowed}")
        numbers.append(float(item))
    return np.array(numbers)


def gait_parameters(cfg: DictConfig, generator: Generator) -> np.ndarray:
    """The ``params`` vector (eq. 25), defaulting to the generator's published one."""
    if cfg.params is None:
        return np.array(generator.paper_params, dtype=float)
    return number_vector(
        cfg.params, len(PARAMETERS), "params", f"11 finite numbers [{', '.join(PARAMETERS)}]"
    )


def r_factors(value: Any) -> np.ndarray:
    """The four R factors in Table 4's order."""
    return number_vector(value, 4, "R", f"4 finite numbers [{', '.join(R_FACTORS)}]")


def check_dt(cfg: DictConfig) -> None:
    """dt must be a positive number (the objective checks that it divides the period)."""
    if not (isinstance(cfg.dt, (int, float)) and math.isfinite(cfg.dt) and cfg.dt > 0):
        raise UserError(f"dt must be a positive number of seconds, got {cfg.dt}")


def read_input_table(path: Any, where: str, needed: list[str], allowed: str) -> Any:
    """A user-given Parquet file with the ``needed`` columns, or a one-line UserError.

    ``where`` names the config key and ``allowed`` says what the file should be.
    """
    file = Path(str(path)).expanduser()
    if not file.is_file():
        raise UserError(f"{where} {file}: no such file; allowed: {allowed}")
    try:
        frame = pd.read_parquet(file)
    except Exception as exc:  # pyarrow raises several types for a corrupt file
        first = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        raise UserError(f"{where} {file}: not a readable Parquet file ({first})") from None
    missing = [c for c in needed if c not in frame.columns]
    if missing:
        raise UserError(
            f"{where} {file}: column(s) {', '.join(missing)} missing; allowed: {allowed}"
        )
    return frame


def format_number(value: float, spec: str) -> str:
    """``format(value, spec)`` with no negative zero: a value printed as zero has no sign
    ("-0.000" becomes "0.000", or "+0.000" with a "+" spec)."""
    text = format(value, spec)
    bare = text.strip()
    if bare.startswith("-") and bare.lstrip("-").strip("0.e+-") == "":
        return format(0.0, spec)
    return text


def format_terms(row: dict[str, Any]) -> str:
    """A readable two-column table of score, fitness, constraint and gait measures."""
    lines = []
    for key in TERM_COLUMNS:
        value = row[key]
        text = str(value) if isinstance(value, bool) else format_number(value, ".6g")
        lines.append(f"  {key:<17} {text:>12} {TERM_UNITS.get(key, '')}")
    return "\n".join(lines)
