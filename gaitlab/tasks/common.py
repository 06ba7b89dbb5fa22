"""What the tasks share: building components from a config and checking user input."""

from __future__ import annotations

import dataclasses
import math
import typing
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from hydra.errors import InstantiationException
from hydra.utils import instantiate
from omegaconf import DictConfig, OmegaConf
from omegaconf.errors import OmegaConfBaseException

from gaitlab import limits
from gaitlab.errors import InvalidValue, UserError, one_line
from gaitlab.generators.base import PARAMETERS, R_FACTORS, Generator
from gaitlab.objective import PaperObjective
from gaitlab.registry import generators
from gaitlab.robot import PlanarBiped
from gaitlab.schema import GaitlabConfig


def check_config(cfg: DictConfig) -> None:
    """The composed config against the schema (``gaitlab.schema``), or a one-line UserError.

    Refuses unknown top-level keys (``+foo=1``), deleted ones (``~dt``) and any value the
    schema's ``__post_init__`` checks refuse (type, finiteness, range). A config not made
    from the schema (e.g. ``OmegaConf.create`` in Python) has each of its sections checked.
    """
    fields = {f.name: f for f in dataclasses.fields(GaitlabConfig)}
    if OmegaConf.get_type(cfg) is not GaitlabConfig:
        hints = typing.get_type_hints(GaitlabConfig)
        for name in (n for n in cfg if dataclasses.is_dataclass(hints.get(n))):
            _to_object(OmegaConf.merge(OmegaConf.structured(hints[name]), cfg[name]))
        return
    unknown = sorted(set(cfg.keys()) - set(fields) - {"hydra"})
    if unknown:
        raise UserError(
            f"unknown config key {unknown[0]!r}; known keys: {', '.join(sorted(fields))}"
        )
    for name, spec in fields.items():
        if name not in cfg and spec.default is not dataclasses.MISSING:
            raise UserError(
                f"{name} was deleted (~{name}); set a value instead (default {spec.default!r})"
            )
    _to_object(cfg)


def _to_object(cfg: DictConfig) -> None:
    """Instantiate the schema's dataclasses (running their ``__post_init__`` checks)."""
    try:
        OmegaConf.to_object(cfg)
    except InvalidValue as exc:
        raise UserError(exc.message()) from None
    except (OmegaConfBaseException, ValueError, TypeError) as exc:
        raise UserError(one_line(exc.__cause__ or exc)) from None


def build(node: Any, config_key: str, **kwargs: Any) -> Any:
    """``hydra.utils.instantiate`` that surfaces the component's own validation message.

    ``config_key`` (e.g. ``objective``) names the config group in the messages.
    """
    if node is None:
        from gaitlab.config import group_options

        options = ", ".join(group_options(config_key)) if "." not in config_key else "a config"
        raise UserError(
            f"{config_key} is missing (deleted with ~{config_key}?); allowed: {options}"
        )
    try:
        return instantiate(node, _convert_="all", **kwargs)
    except InstantiationException as exc:
        cause = exc.__cause__
        while isinstance(cause, InstantiationException) and cause.__cause__ is not None:
            cause = cause.__cause__
        if isinstance(cause, InvalidValue):
            raise UserError(cause.message(config_key)) from None
        if isinstance(cause, (ValueError, TypeError)):
            raise UserError(one_line(cause)) from None
        raise UserError(f"{config_key}: {one_line(exc)}") from None


def load_robot(name: str = "kondo_khr3hv") -> PlanarBiped:
    """A robot straight from its YAML in conf/robot (no Hydra composition)."""
    from gaitlab.config import config_dir

    return build(OmegaConf.load(config_dir() / "robot" / f"{name}.yaml"), "robot")


@dataclass
class Components:
    """The instantiated robot, generator and objective of one config."""

    robot: PlanarBiped
    generator: Generator
    objective: PaperObjective
    generator_name: str


def build_components(
    cfg: DictConfig,
    candidates: int = 1,
    generations: int = 0,
    population_key: str = "",
    **objective_overrides: Any,
) -> Components:
    """Robot, generator and objective from the config (config -> instantiate).

    ``objective_overrides`` replace keys of the objective's config. Before the objective
    allocates its time grid, the memory of one evaluation of ``candidates`` gaits (the
    population, whose key ``population_key`` names) and of a history of ``generations`` rows
    is checked against the limit (``gaitlab.limits``).
    """
    robot = build(cfg.robot, "robot")
    generator = build(cfg.generator, "generator")
    check_search_memory(cfg, generator, candidates, generations, population_key)
    objective = build(
        cfg.objective,
        "objective",
        robot=robot,
        generator=generator,
        dt=float(cfg.dt),
        **objective_overrides,
    )
    return Components(robot, generator, objective, generators.name_of(generator))


def check_search_memory(
    cfg: DictConfig, generator: Generator, candidates: int, generations: int, population_key: str
) -> None:
    """UserError when a search's evaluation, population or history would exceed the limit."""
    dt = float(cfg.dt)
    samples = limits.cycle_samples(generator.period, dt)
    parts = limits.search_bytes(samples, candidates, len(PARAMETERS), generations)
    message = limits.search_message(parts, dt, candidates, generations, population_key)
    limits.check_memory(sum(parts.values()), message, cfg.get("memory_limit_gb"))


def number_vector(
    value: Any, length: int, what: str, names: tuple[str, ...], bounds: tuple[float, float]
) -> np.ndarray:
    """A float vector of ``length`` numbers in ``bounds`` from a config value, or a UserError."""
    low, high = bounds
    allowed = f"{length} finite numbers in [{low:g}, {high:g}] [{', '.join(names)}]"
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
        if not (math.isfinite(item) and low <= item <= high):
            raise UserError(f"{what} holds {item}; allowed: {allowed}")
        numbers.append(float(item))
    return np.array(numbers)


def gait_parameters(cfg: DictConfig, generator: Generator) -> np.ndarray:
    """The ``params`` vector (eq. 25), defaulting to the generator's published one."""
    if cfg.params is None:
        return np.array(generator.paper_params, dtype=float)
    return number_vector(cfg.params, len(PARAMETERS), "params", PARAMETERS, limits.PARAMETER_RANGE)


def r_factors(value: Any) -> np.ndarray:
    """The four R factors in Table 4's order."""
    return number_vector(value, 4, "R", R_FACTORS, limits.R_RANGE)


#: Ranges of the numeric columns gaitlab reads back from user-given files.
INPUT_RANGES: dict[str, tuple[float, float]] = {
    **{f"x{k + 1}": limits.PARAMETER_RANGE for k in range(len(PARAMETERS))},
    **{f"R_{name}": limits.R_RANGE for name in R_FACTORS},
    "desired_step_length": (0.0, 0.05),
}


def read_input_table(path: Any, where: str, needed: list[str], allowed: str) -> Any:
    """A user-given Parquet file with the ``needed`` columns, or a one-line UserError.

    ``where`` names the config key and ``allowed`` says what the file should be. Needed
    columns listed in ``INPUT_RANGES`` must hold finite numbers in their ranges.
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
    for column in (c for c in needed if c in INPUT_RANGES):
        low, high = INPUT_RANGES[column]
        values = pd.to_numeric(frame[column], errors="coerce").to_numpy(dtype=float)
        bad = ~(np.isfinite(values) & (values >= low) & (values <= high))
        if bad.any():
            row = int(np.argmax(bad))
            value = frame[column].iloc[row]
            value = value.item() if isinstance(value, np.generic) else value
            raise UserError(
                f"{where} {file}: {column} = {value!r} in row {row}; "
                f"allowed: finite numbers in [{low:g}, {high:g}]"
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
