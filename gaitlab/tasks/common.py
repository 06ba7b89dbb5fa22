"""What the tasks share: building components from a config (``gaitlab.components``,
re-exported here), checking user input, reading input tables and progress lines."""

from __future__ import annotations

import dataclasses
import logging
import math
import sys
from pathlib import Path
from typing import Any

import numpy as np
from hydra.core.hydra_config import HydraConfig
from omegaconf import DictConfig, OmegaConf

from gaitlab import limits
from gaitlab.components import (
    Components,
    build,
    build_components,
    check_benchmark_memory,
    check_config_targets,
    check_no_environment,
    check_search_memory,
    load_robot,
)
from gaitlab.config import check_schema
from gaitlab.errors import UserError
from gaitlab.generators.base import PARAMETERS, R_FACTORS, Generator
from gaitlab.io import read_table
from gaitlab.optim.base import Optimizer
from gaitlab.records import ADDED_TERM_COLUMNS, PARAM_COLUMNS, TERM_COLUMNS, TERM_UNITS
from gaitlab.registry import optimizers
from gaitlab.schema import GaitlabConfig

__all__ = [
    "Components",
    "UserError",
    "budget_words",
    "build",
    "build_components",
    "check_benchmark_memory",
    "check_config",
    "check_search_memory",
    "configured_job",
    "format_terms",
    "gait_parameters",
    "load_robot",
    "number_vector",
    "pick_sweep_job",
    "progress_line",
    "r_factors",
    "read_input_table",
    "source_file",
]

_progress_log = logging.getLogger("gaitlab.progress")


def progress_line(label: str, message: str) -> None:
    """One progress line of the job ``label`` (optimizer/generator/seed), through logging.

    Every task's plain progress line goes through here (a terminal gets a bar from
    ``gaitlab.progress`` instead).
    """
    _progress_log.info("[%s] %s", label, message)


def check_config(cfg: DictConfig) -> None:
    """The composed config against the schema (``gaitlab.schema``), or a one-line UserError.

    Refuses unknown top-level keys (``+foo=1``), deleted ones (``~dt``), any value the
    schema's ``__post_init__`` checks refuse (type, finiteness, range; ``check_schema``) and
    any value that reads the environment (``check_no_environment``), any string that is
    not UTF-8 text (``check_text_values``) and any ``_target_``
    that is not a registered component, built by the task or not (``check_config_targets``).
    """
    fields = {f.name: f for f in dataclasses.fields(GaitlabConfig)}
    if OmegaConf.get_type(cfg) is GaitlabConfig:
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
    check_no_environment(cfg, [key for key in cfg if key != "hydra"])
    for key in cfg:
        node = cfg._get_node(key)
        if key != "hydra":
            plain = OmegaConf.to_container(node) if OmegaConf.is_config(node) else node._value()
            check_text_values({key: plain}, "")
    check_config_targets(cfg)
    check_schema(cfg)


def _decoded_as() -> str:
    """Where Python decodes the command line other than as UTF-8 (a C locale with
    PYTHONUTF8=0), a word on it: UTF-8 bytes then arrive as lone surrogates too."""
    encoding = sys.getfilesystemencoding()
    if encoding.lower().replace("-", "") == "utf8":
        return ""
    return f" as this process reads its command line ({encoding}; PYTHONUTF8=1 reads UTF-8)"


def check_text_values(node: Any, where: str) -> None:
    """UserError naming the first string of the config ``node`` (a plain container) that is
    not UTF-8 text: a command line's bytes that are not (a path with a Latin-1 name) reach
    Python as lone surrogates, which no Parquet, YAML or log file of the run can hold."""
    items = (
        node.items()
        if isinstance(node, dict)
        else enumerate(node)
        if isinstance(node, list)
        else ()
    )
    for key, value in items:
        name = f"{where}[{key}]" if isinstance(node, list) else f"{where}.{key}" if where else key
        if isinstance(value, str):
            try:
                value.encode("utf-8")
            except UnicodeEncodeError:
                raise UserError(
                    f"{name} = {ascii(value)} is not UTF-8 text{_decoded_as()}; allowed: UTF-8 "
                    "text (a run's values, paths too, go into its files)"
                ) from None
        else:
            check_text_values(value, name)


def reject_evaluate_keys(cfg: DictConfig, task: str, instead: dict[str, str]) -> None:
    """Stop where ``source``, ``step_length`` or ``pick`` (task=evaluate's keys) is set for
    ``task``, which would otherwise ignore it; ``instead`` names the task's own key for each
    it has."""
    for key in ("source", "step_length", "pick"):
        if cfg.get(key) is not None:
            own = f"{instead[key]}, or " if key in instead else ""
            raise UserError(
                f"{key} is set but task={task} does not read it; allowed: {own}{key} with "
                "task=evaluate"
            )


#: The columns of a sweep's results file that choosing its job reads (``pick=best`` also
#: score and feasible).
JOB_COLUMNS = ["optimizer", "generator", "seed", *PARAM_COLUMNS]


def sweep_results(sweep: Path, where: str, needed: list[str]) -> tuple[list[Path], Any]:
    """The results files of the sweep directory ``sweep`` and their rows (one per file, in
    the files' order; each with the ``needed`` columns), or a UserError naming ``where``
    (the config key)."""
    import pandas as pd  # here, not at the top: see gaitlab.io's module docstring

    files = sorted((sweep / "results").glob("*.parquet"))
    if not files:
        raise UserError(
            f"{where} {sweep}: results/ holds no results; allowed: a sweep directory with "
            "results/<job>.parquet"
        )
    frames = [read_input_table(f, where, needed, "a sweep's results file") for f in files]
    for file, frame in zip(files, frames, strict=True):
        if len(frame) != 1:
            raise UserError(f"{where} {file}: {len(frame)} rows; allowed: one row per job")
    return files, pd.concat(frames, ignore_index=True)


def pick_sweep_job(
    sweep: Path, where: str, pick: str | None, wanted: dict[str, Any], pick_key: str
) -> tuple[Path, str]:
    """The results file of the job of the sweep directory ``sweep`` that ``pick`` chooses,
    and words saying which: ``pick`` null, the one job whose seed, generator and optimizer
    are ``wanted``'s; ``best``, the feasible job of ``wanted["generator"]`` with the lowest
    score (the first in key order on a tie). ``where`` and ``pick_key`` name the config
    keys in the messages."""
    extra = [] if pick is None else ["score", "feasible"]
    files, results = sweep_results(sweep, where, [*JOB_COLUMNS, *extra])
    keys = [f.stem for f in files]

    def jobs(rows: Any) -> str:
        have = sorted({f"{r.optimizer}/{r.generator}/seed {r.seed}" for r in rows.itertuples()})
        return ", ".join(have[:12]) + (" ..." if len(have) > 12 else "")

    if pick is None:
        rows = results
        for key, value in wanted.items():
            rows = rows[rows[key] == value]
        chosen = ", ".join(f"{k}={v}" for k, v in wanted.items())
        if rows.empty:
            raise UserError(
                f"{where} {sweep}: no job with {chosen}; the sweep has {jobs(results)} "
                f"(or {pick_key}=best: its best feasible gait)"
            )
        if len(rows) > 1:
            raise UserError(
                f"{where} {sweep}: {len(rows)} jobs with {chosen} (different configs); name one "
                f"file as {where}={sweep / 'results'}/<job>.parquet"
            )
        return files[rows.index[0]], f"{sweep}, job {chosen}"
    generator = wanted["generator"]
    rows = results[results["generator"] == generator]
    if rows.empty:
        others = ", ".join(sorted(set(results["generator"].astype(str))))
        raise UserError(
            f"{where} {sweep}: no job of generator {generator}; the sweep's generators: "
            f"{others} (set generator=<one of them>)"
        )
    feasible = rows[rows["feasible"].fillna(False).astype(bool)]
    if feasible.empty:
        raise UserError(
            f"{where} {sweep}: none of the {len(rows)} jobs of generator {generator} found a "
            f"feasible gait; allowed: {pick_key}=null with the seed and optimizer of one of "
            f"them ({jobs(rows)}), or a results file"
        )
    if "objective" in feasible.columns and feasible["objective"].nunique() > 1:
        names = ", ".join(sorted(set(feasible["objective"].astype(str))))
        raise UserError(
            f"{where} {sweep}: {pick_key}=best compares scores, but the jobs have different "
            f"objectives ({names}); name one file as {where}={sweep / 'results'}/<job>.parquet"
        )
    best = feasible.index[int(feasible["score"].to_numpy(dtype=float).argmin())]
    row = results.loc[best]
    return files[best], (
        f"{sweep}, its best feasible job of generator {generator}: {keys[best]} "
        f"({row['optimizer']}, seed {row['seed']}, score {float(row['score']):.6g})"
    )


def configured_job(cfg: DictConfig, generator_name: str) -> dict[str, Any]:
    """The seed, generator and optimizer of the sweep job a config names (the optimizer by
    its config-group choice where Hydra made one, as the sweep's results name it)."""
    choice = None
    if HydraConfig.initialized():
        choice = HydraConfig.get().runtime.choices.get("optimizer")
    optimizer = choice or optimizers.name_of(build(cfg.optimizer, "optimizer"))
    return {"seed": int(cfg.seed), "generator": generator_name, "optimizer": str(optimizer)}


def source_file(
    source: Any, where: str, pick: str | None, wanted: dict[str, Any], pick_key: str
) -> tuple[Path, str]:
    """The table an earlier result ``source`` names, and words saying which: a file itself;
    a run directory's ``summary.parquet``; a sweep directory's job (``pick_sweep_job``).
    ``pick`` set for anything but a sweep directory is a UserError."""
    path = Path(str(source)).expanduser()
    sweep = path.is_dir() and (path / "results").is_dir()
    if pick is not None and not sweep:
        raise UserError(
            f"{pick_key}={pick} chooses a job of a sweep, but {where} {path} is not a sweep "
            f"directory (with results/); allowed: {pick_key}=null, or {where}=<sweep dir>"
        )
    if sweep:
        return pick_sweep_job(path, where, pick, wanted, pick_key)
    if path.is_dir():
        if (path / "summary.parquet").is_file():
            return path / "summary.parquet", str(path / "summary.parquet")
        raise UserError(
            f"{where} {path}: a directory, but neither a run directory (with summary.parquet) "
            "nor a sweep directory (with results/); allowed: a result file, a run directory "
            "holding a summary.parquet, or a sweep directory"
        )
    return path, str(path)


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


def read_input_table(path: Any, where: str, needed: list[str], allowed: str) -> Any:
    """A user-given Parquet file with the ``needed`` columns, or a one-line UserError.

    ``where`` names the config key and ``allowed`` says what the file should be. The file
    is read by ``gaitlab.io.read_table``: a regular file, with rows, every known column's
    values checked (x1..x11, R factors, step lengths in range; scores and terms finite).
    """
    file = Path(str(path)).expanduser()
    if not file.exists():
        raise UserError(f"{where} {file}: no such file; allowed: {allowed}")
    try:
        return read_table(file, needed).to_pandas()
    except UserError as exc:
        text = str(exc)
        suffix = "" if "allowed:" in text else f"; allowed: {allowed}"
        raise UserError(f"{where} {text}{suffix}") from None


def format_number(value: float, spec: str) -> str:
    """``format(value, spec)`` with no negative zero: a value printed as zero has no sign
    ("-0.000" becomes "0.000", or "+0.000" with a "+" spec)."""
    text = format(value, spec)
    bare = text.strip()
    if bare.startswith("-") and bare.lstrip("-").strip("0.e+-") == "":
        return format(0.0, spec)
    return text


def _is_null(value: Any) -> bool:
    return value is None or (isinstance(value, float) and math.isnan(value))


def format_terms(row: dict[str, Any]) -> str:
    """A readable two-column table of score, fitness, constraint and gait measures, and the
    terms the objective adds to the paper's (those of ``ADDED_TERM_COLUMNS`` it has)."""
    lines = []
    added = [key for key in ADDED_TERM_COLUMNS if not _is_null(row.get(key))]
    for key in (*TERM_COLUMNS, *added):
        value = row[key]
        text = str(value) if isinstance(value, bool) else format_number(value, ".6g")
        lines.append(f"  {key:<18} {text:>12} {TERM_UNITS.get(key, '')}")
    return "\n".join(lines)


def budget_words(optimizer: Optimizer) -> str:
    """The run's budget as the header of a search says it (after ``check_start``, which
    starts the optimiser on the box): ``30 x 200`` (population x generations) where the
    generations end the run, with ``at most N evaluations`` where ``max_evaluations``
    ends it sooner, else ``N evaluations`` (L-SHADE, IPOP-CMA-ES)."""
    evaluations = optimizer.evaluation_budget()
    generations = optimizer.generation_budget()
    if generations is None:
        return f"{evaluations} evaluations"
    words = f"{optimizer.pop_size} x {generations}"
    if evaluations < optimizer.initial_size() + optimizer.pop_size * generations:
        words += f", at most {evaluations} evaluations"
    return words
