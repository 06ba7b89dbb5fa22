"""What the tasks share: building components from a config and checking user input."""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from hydra.errors import InstantiationException
from hydra.utils import get_class, instantiate
from omegaconf import DictConfig, OmegaConf

from gaitlab.benchmarks import Benchmark
from gaitlab.errors import UserError
from gaitlab.generators.base import PARAMETERS, R_FACTORS, Generator
from gaitlab.objective import PaperObjective
from gaitlab.registry import generators
from gaitlab.robot import PlanarBiped


def build(node: Any, **kwargs: Any) -> Any:
    """``hydra.utils.instantiate`` that surfaces the component's own validation message."""
    try:
        return instantiate(node, _convert_="all", **kwargs)
    except InstantiationException as exc:
        cause = exc.__cause__
        while isinstance(cause, InstantiationException) and cause.__cause__ is not None:
            cause = cause.__cause__
        if isinstance(cause, (ValueError, TypeError)):
            raise UserError(str(cause).splitlines()[0]) from exc
        raise UserError(str(exc).splitlines()[0]) from exc


def load_robot(name: str = "kondo_khr3hv") -> PlanarBiped:
    """A robot straight from its YAML in conf/robot (no Hydra composition)."""
    from gaitlab.config import config_dir

    return build(OmegaConf.load(config_dir() / "robot" / f"{name}.yaml"))


@dataclass
class Components:
    """The instantiated robot, generator and objective of one config (robot and generator
    None, generator_name "none", for a benchmark objective)."""

    robot: PlanarBiped | None
    generator: Generator | None
    objective: PaperObjective | Benchmark
    generator_name: str


def _is_benchmark(node: Any) -> bool:
    """True when the objective config targets a benchmark function (gaitlab.benchmarks)."""
    try:
        target = get_class(str(node._target_))
    except Exception:  # not a class: the build below reports it
        return False
    return issubclass(target, Benchmark)


def build_components(
    cfg: DictConfig, benchmarks: bool = False, **objective_overrides: Any
) -> Components:
    """Robot, generator and objective from the config (config -> instantiate).

    A benchmark objective (``objective=sphere``, ``objective=bbob``, ...) needs no robot or
    generator; only tasks that pass ``benchmarks=True`` (task=optimize) accept one.
    """
    if _is_benchmark(cfg.objective):
        if not benchmarks:
            raise UserError(
                f"objective {cfg.objective._target_} is a benchmark function, for "
                f"task=optimize only; task={cfg.task} needs a gait objective (objective=paper)"
            )
        return Components(None, None, build(cfg.objective), "none")
    robot = build(cfg.robot)
    generator = build(cfg.generator)
    objective = build(
        cfg.objective, robot=robot, generator=generator, dt=float(cfg.dt), **objective_overrides
    )
    return Components(robot, generator, objective, generators.name_of(generator))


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
    import pandas as pd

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
    units = {
        "f1": "m/s",
        "f2": "m/s",
        "S1": "m",
        "S2": "m/s",
        "S3": "m/s",
        "S4": "rad",
        "S5": "rad",
        "S6": "m",
        "S7": "m",
        "S8": "m",
        "S9": "m",
        "step_length": "m",
        "max_swing_height": "m",
        "zmp_min": "m",
        "zmp_max": "m",
    }
    from gaitlab.records import TERM_COLUMNS

    lines = []
    for key in TERM_COLUMNS:
        value = row[key]
        text = str(value) if isinstance(value, bool) else format_number(value, ".6g")
        lines.append(f"  {key:<17} {text:>12} {units.get(key, '')}")
    return "\n".join(lines)
