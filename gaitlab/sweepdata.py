"""Loading optimisation sweeps for analysis: every run, complete or failed, and its history.

A sweep directory has the layout of ``gaitlab.layout`` (written by ``task=optimize`` in a
multirun)::

    <sweep>/results/<key>.parquet   one summary row per completed job
    <sweep>/history/<key>.parquet   per-generation rows of that job
    <sweep>/failed/<key>.json       jobs that raised
    <sweep>/<job dir>/.hydra/       every launched job's config (and summary.parquet if done)

where ``<key>`` is ``<optimizer>-<generator>-seed<seed>-<config_hash>`` and the job's
directory is named by its key (older sweeps: by its job number).

Every launched job is one *run*. A job that raised or was killed is a *failed run*: it is
kept, with the group values recovered from its ``.hydra`` files (or from its failed/*.json
name), as infeasible and without a score -- never silently dropped. So a group's feasible
rate counts failed runs in its denominator, while the score, f1, f2 and wall-time medians
are over the runs that completed. Runs are pooled into one group only when their configs
agree outside the grouping columns and the seed (``check_pooling``).
"""

from __future__ import annotations

import json
import re
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
import pyarrow as pa
import yaml
from omegaconf import OmegaConf

from gaitlab.components import benchmark_name
from gaitlab.errors import UserError
from gaitlab.io import read_table as checked_table
from gaitlab.io import read_text, union_tables, yaml_problem
from gaitlab.layout import (
    IDENTITY,
    PRESENTATION_KEYS,
    config_hash,
    job_dirs,
    job_key,
    setup_hash,
    sweep_files,
)
from gaitlab.records import ADDED_TERM_COLUMNS, PARAM_COLUMNS, TERM_COLUMNS
from gaitlab.sim.results import attach_simulations

RESULT_COLUMNS = (
    "optimizer",
    "generator",
    "seed",
    "config_hash",
    "score",
    "f1",
    "f2",
    "feasible",
    "evaluations",
    "wall_s",
    "evaluations_to_feasible",
)

HISTORY_COLUMNS = (
    "generation",
    "evaluations",
    "best",
    "optimizer",
    "generator",
    "seed",
    "config_hash",
)

OUTCOME_COLUMNS = frozenset(
    (
        *TERM_COLUMNS,
        *ADDED_TERM_COLUMNS,
        "evaluations",
        "generations",
        "wall_s",
        "evaluations_to_feasible",
        "model_score",
        "model_evaluations",
        "model_wall_s",
        *PARAM_COLUMNS,
        "source",
        "error",
        "job",
        "key",
        "status",
        "setup_hash",
        "sweep",
    )
)

KEY = re.compile(r"^(?P<optimizer>.+)-(?P<generator>.+)-seed(?P<seed>\d+)-(?P<hash>[0-9a-f]+)$")


class AnalysisInputError(ValueError):
    """Bad analysis input (missing directory, unreadable file, unknown column): one line."""


@dataclass
class SweepData:
    """Every run of one or more sweeps, and their per-generation history.

    ``runs`` has one row per launched job: the results columns plus ``status``
    ("complete", "failed": the job raised, "incomplete": killed or vanished), ``error``,
    ``sweep``, ``job`` (its directory's name, when it exists), ``key`` and ``source``.
    Failed runs have ``feasible`` False and null scores. ``notes`` lists anything the
    loader reconciled (e.g. a run present in two sweeps), for the report.
    """

    runs: pd.DataFrame
    history: pd.DataFrame
    notes: list[str] = field(default_factory=list)

    @property
    def failed(self) -> pd.DataFrame:
        """The failed and incomplete runs."""
        return self.runs[self.runs["status"] != "complete"]


def _first_line(exc: BaseException) -> str:
    text = str(exc).strip().splitlines()
    return text[0] if text else type(exc).__name__


def read_table(
    path: Path, required: Sequence[str], columns: Sequence[str] | None = None
) -> pa.Table:
    """One Parquet file (optionally some columns) read by ``gaitlab.io.read_table``, or an
    AnalysisInputError naming it (not a regular file, truncated, corrupt, not Parquet,
    missing a required column, no rows, or a value out of its range: a score of inf)."""
    try:
        return checked_table(path, required, columns)
    except UserError as exc:
        raise AnalysisInputError(str(exc)) from None


def _concat(tables: list[pa.Table]) -> pd.DataFrame:
    """Tables with possibly different columns/types (a null column in one file, integers
    in another, text in a third) as one frame (``gaitlab.io.union_tables``)."""
    return union_tables(tables).to_pandas() if tables else pd.DataFrame()


def _names_its_row(stem: str, key: str) -> bool:
    """Whether a results file named ``stem`` holds the row of job ``key``: the same key,
    but for a benchmark's row, whose generator is ``none`` where its file has the config's
    choice."""
    if stem == key:
        return True
    head, seed, tail = key.rpartition("-seed")
    if not head.endswith("-none"):
        return False
    optimizer = head.removesuffix("-none")
    generator = stem.removeprefix(f"{optimizer}-").removesuffix(f"{seed}{tail}")
    return stem == f"{optimizer}-{generator}{seed}{tail}" and bool(generator)


def _table_keys(path: Path, table: pa.Table) -> list[str]:
    """The run key of each row of a results/history table; null identity values are an
    AnalysisInputError naming the file."""
    identity = table.select(list(IDENTITY))
    if any(identity.column(name).null_count for name in IDENTITY):
        raise AnalysisInputError(f"{path} has null values in {', '.join(IDENTITY)}")
    try:
        rows = identity.to_pylist()
        return [job_key(*(row[c] for c in IDENTITY)) for row in rows]
    except (TypeError, ValueError):
        raise AnalysisInputError(f"{path} has a non-integer seed") from None


def _keys(frame: pd.DataFrame) -> list[str]:
    return [
        job_key(*k)
        for k in zip(
            frame["optimizer"], frame["generator"], frame["seed"], frame["config_hash"], strict=True
        )
    ]


def _yaml_text(path: Path) -> str:
    """The text of a handed sweep's YAML file, checked: a regular UTF-8 file of bounded size
    (``read_text``), not nested too deep nor an alias bomb (``yaml_problem``)."""
    text = read_text(path)
    problem = yaml_problem(text)
    if problem is not None:
        raise AnalysisInputError(f"cannot read {path}: {problem}")
    return text


def _yaml(path: Path) -> Any:
    """A YAML file of a handed sweep as plain data (safe loader: no tags, no code; not
    too deep and no alias bomb: ``gaitlab.io.yaml_problem``)."""
    loader = getattr(yaml, "CSafeLoader", yaml.SafeLoader)
    text = _yaml_text(path)
    try:
        return yaml.load(text, Loader=loader)
    except Exception as exc:
        raise AnalysisInputError(f"cannot read {path}: {_first_line(exc)}") from None


_CONFIGS: dict[tuple[str, int, int], Any] = {}


def _job_config(job_dir: Path) -> dict[str, Any]:
    """A job's .hydra/config.yaml as plain data, its interpolations and resolvers never
    resolved (``${oc.env:NAME}`` stays that text), read once per process while the file is
    unchanged (the CLI prepares a task twice, before and inside Hydra)."""
    path = job_dir / ".hydra" / "config.yaml"
    try:
        stat = path.stat()
        signature = (str(path.resolve()), stat.st_mtime_ns, stat.st_size)
        if signature not in _CONFIGS:
            config = OmegaConf.to_container(OmegaConf.create(_yaml_text(path)), resolve=False)
            if not isinstance(config, dict):
                raise AnalysisInputError(f"cannot read {path}: not a mapping of config keys")
            _CONFIGS[signature] = config
        return _CONFIGS[signature]
    except AnalysisInputError:
        raise
    except Exception as exc:
        raise AnalysisInputError(f"cannot read {path}: {_first_line(exc)}") from None


def _select(config: Any, key: str, default: Any = None) -> Any:
    """The value at the dotted ``key`` of a plain config (``_job_config``), or ``default``."""
    value = config
    for part in key.split("."):
        if isinstance(value, dict) and part in value:
            value = value[part]
        elif isinstance(value, list) and part.isdigit() and int(part) < len(value):
            value = value[int(part)]
        else:
            return default
    return value


def _plain(value: Any) -> Any:
    """A config value as the results' column would hold it (lists as JSON text)."""
    if isinstance(value, (list, tuple)):
        return json.dumps(list(value))
    return value


@dataclass
class _Job:
    """A launched job's directory, its config identity and what it left behind."""

    path: Path
    name: str
    key: str | None = None
    has_summary: bool = False  # its summary.parquet belongs to this very config
    config: Any = None
    choices: dict[str, Any] = field(default_factory=dict)


def _load_job_identity(job: _Job) -> None:
    """The job's key: from a summary.parquet written after its .hydra/config.yaml (so by
    this config), else by hashing the config as task=optimize does (a summary left from an
    earlier config in a reused directory then no longer matches)."""
    hydra_dir = job.path / ".hydra"
    summary_path = job.path / "summary.parquet"
    config_path = hydra_dir / "config.yaml"
    if summary_path.is_file() and summary_path.stat().st_mtime_ns > config_path.stat().st_mtime_ns:
        job.key = _table_keys(summary_path, read_table(summary_path, RESULT_COLUMNS, IDENTITY))[0]
        if KEY.match(job.name) and not _names_its_row(job.name, job.key):  # another's
            raise AnalysisInputError(
                f"{summary_path}: its row is job {job.key}, not {job.name} (its directory); "
                "allowed: the summary of the job that ran there"
            )
        job.has_summary = True
        return
    job.config = _job_config(job.path)
    if job.config.get("task", "optimize") != "optimize":
        return
    hydra_yaml = _yaml(hydra_dir / "hydra.yaml") if (hydra_dir / "hydra.yaml").is_file() else {}
    try:
        job.choices = dict(hydra_yaml["hydra"]["runtime"]["choices"])
    except (KeyError, TypeError):
        job.choices = {}
    digest = config_hash(job.config)
    optimizer = job.choices.get("optimizer", "?")
    generator = job.choices.get("generator", "?")
    try:
        job.key = job_key(optimizer, generator, job.config.get("seed", 0), digest)
    except (TypeError, ValueError):
        raise AnalysisInputError(f"{config_path}: seed is not an integer") from None
    if summary_path.is_file():
        row = read_table(summary_path, RESULT_COLUMNS, IDENTITY).to_pylist()[0]
        job.has_summary = row["config_hash"] == digest


def _failed_job_row(job: _Job, status: str, error: str | None) -> dict[str, Any]:
    """A failed run's row, its group values recovered from the job's .hydra files."""
    cfg = job.config if job.config is not None else _job_config(job.path)
    match = KEY.match(job.key or "")
    problem = benchmark_name(cfg.get("objective") or {})  # as its results would name it
    row: dict[str, Any] = {
        "optimizer": job.choices.get("optimizer", match["optimizer"] if match else None),
        "generator": "none"
        if problem
        else job.choices.get("generator", match["generator"] if match else None),
        "robot": "none"
        if problem
        else _select(cfg, "robot.name", default=job.choices.get("robot")),
        "objective": problem or job.choices.get("objective"),
        "seed": cfg.get("seed"),
        "dt": cfg.get("dt"),
        "pop_size": _select(cfg, "optimizer.pop_size"),
        "config_hash": match["hash"] if match else None,
        "setup_hash": setup_hash(cfg),
    }
    for name in ("seed", "dt", "pop_size"):  # group columns the analysis computes with
        value = row[name]
        if value is not None and (isinstance(value, bool) or not isinstance(value, int | float)):
            raise AnalysisInputError(
                f"{job.path / '.hydra' / 'config.yaml'}: {name} = {value!r}; allowed: a number"
            )
    overrides_path = job.path / ".hydra" / "overrides.yaml"
    overrides = _yaml(overrides_path) if overrides_path.is_file() else []
    for text in overrides or []:
        key = str(text).split("=", 1)[0].lstrip("+~")
        if key.startswith("hydra") or key in PRESENTATION_KEYS or key in row:
            continue
        value = _select(cfg, key)
        if isinstance(value, dict):
            continue  # a group choice, recorded in its own column
        row[key] = _plain(value)
    row.update(status=status, error=error, job=job.name, source=str(job.path))
    return row


def _failure_message(path: Path) -> str | None:
    """The error of the ``failed/<key>.json`` record at ``path`` (None: unreadable); a
    record naming another job than its file (its ``key``, where it has one) or of another
    status than failed is an AnalysisInputError (it would count a job that never ran as
    failed)."""
    try:
        record = json.loads(read_text(path))
    except Exception:  # RecursionError (JSON nested too deeply) included
        return None
    if not isinstance(record, dict):
        return None
    if record.get("key", path.stem) != path.stem or record.get("status") != "failed":
        raise AnalysisInputError(
            f"{path}: a record of job {record.get('key')!r} with status "
            f"{record.get('status')!r}; allowed: a failed record of the job it is named after"
        )
    return str(record.get("error"))


def _blank_outcomes(row: dict[str, Any]) -> dict[str, Any]:
    row.update(
        score=np.nan,
        f1=np.nan,
        f2=np.nan,
        feasible=False,
        evaluations=np.nan,
        wall_s=np.nan,
        evaluations_to_feasible=np.nan,
    )
    return row


def load_sweep(sweep: str | Path) -> SweepData:
    """One sweep directory's runs (complete and failed) and histories."""
    sweep = Path(sweep).expanduser()
    if not sweep.is_dir():
        what = "is not a directory" if sweep.exists() else "does not exist"
        raise AnalysisInputError(f"sweep directory {sweep} {what}")
    result_files, history_files, failed_files = sweep_files(sweep)
    jobs = [_Job(path=p, name=p.name) for p in job_dirs(sweep)]
    if not (result_files or failed_files or jobs):
        raise AnalysisInputError(
            f"{sweep} holds no sweep results: no results/*.parquet, failed/*.json or job "
            "directories with .hydra/ (expected the directory of a 'gaitlab -m ...' sweep)"
        )
    tables = [read_table(p, RESULT_COLUMNS) for p in result_files]
    sources = [str(p) for p, t in zip(result_files, tables, strict=True) for _ in range(t.num_rows)]
    keys = [k for p, t in zip(result_files, tables, strict=True) for k in _table_keys(p, t)]
    for path, key in zip((Path(s) for s in sources), keys, strict=True):
        if not _names_its_row(path.stem, key):  # an edited row would count a job twice
            raise AnalysisInputError(
                f"{path}: its row is job {key}, not {path.stem}; allowed: the results of "
                "the job the file is named after"
            )
    histories = [read_table(p, HISTORY_COLUMNS) for p in history_files]
    for path, table in zip(history_files, histories, strict=True):
        for key in set(_table_keys(path, table)):
            if not _names_its_row(path.stem, key):  # another job's: counted twice
                raise AnalysisInputError(
                    f"{path}: its rows are job {key}'s, not {path.stem}'s; allowed: the "
                    "history of the job the file is named after"
                )
    results = _concat(tables)
    if len(results):
        results["source"] = sources
        results["key"] = keys
        results = results.drop_duplicates("key")
    done = set(results["key"]) if len(results) else set()
    failures = {p.stem: p for p in failed_files}
    job_names: dict[str, str] = {}
    rescued: list[pa.Table] = []
    rescued_sources: list[str] = []
    failed_rows: dict[str, dict[str, Any]] = {}
    notes: list[str] = []
    for job in jobs:
        _load_job_identity(job)
        if job.key is None:  # not an optimisation job
            continue
        job_names[job.key] = job.name
        if job.key in done:
            continue
        if job.has_summary:  # completed, but stopped before writing its results file
            summary_path = job.path / "summary.parquet"
            table = read_table(summary_path, RESULT_COLUMNS)
            rescued.append(table)
            rescued_sources += [str(summary_path)] * table.num_rows
            history_path = job.path / "history.parquet"
            if history_path.is_file():
                row = table.select(list(IDENTITY)).to_pylist()[0]
                history = read_table(history_path, HISTORY_COLUMNS[:3])
                for name in IDENTITY:
                    if name not in history.column_names:
                        history = history.append_column(
                            name, pa.array([row[name]] * history.num_rows)
                        )
                histories.append(history)
            notes.append(
                f"job {job.path} completed but left no results file; its summary.parquet was used"
            )
            done.add(job.key)
            continue
        failure = failures.get(job.key)
        status = "failed" if failure is not None else "incomplete"
        error = _failure_message(failure) if failure is not None else None
        failed_rows[job.key] = _blank_outcomes(_failed_job_row(job, status, error))
    for key, path in failures.items():
        if key in done or key in failed_rows:
            continue  # a later rerun completed it, or its job directory was counted
        match = KEY.match(key)
        failed_rows[key] = _blank_outcomes(
            {
                "optimizer": match["optimizer"] if match else None,
                "generator": match["generator"] if match else None,
                "seed": int(match["seed"]) if match else None,
                "config_hash": match["hash"] if match else None,
                "status": "failed",
                "error": _failure_message(path),
                "source": str(path),
            }
        )
    frames = [results.assign(status="complete")] if len(results) else []
    if rescued:
        extra = _concat(rescued)
        extra["source"] = rescued_sources
        extra["key"] = _keys(extra)
        frames.append(extra.assign(status="complete"))
    if failed_rows:
        frames.append(
            pd.DataFrame.from_records([{**row, "key": key} for key, row in failed_rows.items()])
        )
    runs = pd.concat(frames, ignore_index=True) if len(frames) > 1 else frames[0]
    runs["job"] = runs["key"].map(job_names)
    runs["sweep"] = str(sweep)
    if "error" not in runs:
        runs["error"] = None
    history = _concat(histories) if histories else pd.DataFrame(columns=list(HISTORY_COLUMNS))
    return SweepData(_tidy(runs), history.assign(sweep=str(sweep)), notes)


def _tidy(runs: pd.DataFrame) -> pd.DataFrame:
    """Uniform dtypes: numbers as floats (null as NaN), feasible as bool."""
    for column in ("score", "f1", "f2", "evaluations", "wall_s", "evaluations_to_feasible"):
        runs[column] = pd.to_numeric(runs[column], errors="coerce").astype(float)
    runs["feasible"] = runs["feasible"].fillna(False).astype(bool)
    return runs.reset_index(drop=True)


def load_sweeps(sweeps: Sequence[str | Path]) -> SweepData:
    """Every run of several sweeps; a run (same config and seed) in two sweeps counts once."""
    if not sweeps:
        raise AnalysisInputError("no sweep directories given")
    seen: dict[Path, None] = {}
    for sweep in sweeps:
        seen.setdefault(Path(sweep).expanduser().resolve(), None)
    parts = [load_sweep(s) for s in seen]
    runs = pd.concat([p.runs for p in parts], ignore_index=True)
    history = pd.concat([p.history for p in parts], ignore_index=True)
    notes = [n for p in parts for n in p.notes]
    runs["complete_first"] = runs["status"] != "complete"
    runs = runs.sort_values("complete_first", kind="stable")
    duplicated = runs["key"].duplicated()
    if duplicated.any():
        notes.append(
            f"{int(duplicated.sum())} run(s) appear in more than one sweep (same "
            "config and seed); each is counted once, from the first sweep listed"
        )
    runs = runs[~duplicated].drop(columns="complete_first").sort_index().reset_index(drop=True)
    runs = attach_simulations(runs, list(seen))  # sim_* columns where task=simulate ran
    history["key"] = _keys(history) if len(history) else []
    first_sweep = dict(zip(runs["key"], runs["sweep"], strict=True))
    history = history[history["sweep"] == history["key"].map(first_sweep)]
    return SweepData(runs, history.reset_index(drop=True), notes)


OUTCOME_PATTERN = re.compile(r"^(sim_|best_).*|^x\d+$")


def is_outcome(column: str) -> bool:
    """True for a column that records a run's result (the terms, the best-scoring gait's
    ``best_*``, the parameters ``x<k>`` of any dimension, the simulations' ``sim_*``)."""
    return column in OUTCOME_COLUMNS or bool(OUTCOME_PATTERN.match(column))


def grouping_columns(runs: pd.DataFrame) -> list[str]:
    """The columns that describe a run's configuration (offered for ``by``): not its
    outcomes, nor ``config_hash``, which names one config's runs, not a setting."""
    return [c for c in runs.columns if not is_outcome(c) and c != "config_hash"]


def check_by(runs: pd.DataFrame, by: Sequence[str]) -> list[str]:
    """``by`` as a list, or an AnalysisInputError naming the unknown column."""
    by = list(by)
    if not by:
        raise AnalysisInputError(
            "analyze.by is empty; name one or more columns, e.g. [optimizer, generator]"
        )
    if len(set(by)) != len(by):
        raise AnalysisInputError(f"analyze.by names a column twice: {by}")
    for column in by:
        if is_outcome(column):
            raise AnalysisInputError(
                f"analyze.by column {column!r} is an outcome, not a run-describing column; "
                f"available: {', '.join(grouping_columns(runs))}"
            )
        if column not in runs.columns:
            raise AnalysisInputError(
                f"unknown analyze.by column {column!r}; available: "
                f"{', '.join(grouping_columns(runs))}"
            )
    return by


def fill_group_values(data: SweepData, by: Sequence[str]) -> pd.DataFrame:
    """The runs, where a null ``by`` value (a sweep that did not override that key) is
    taken from the job's .hydra/config.yaml when that job's directory is there; whole-number
    float columns (integers mixed with nulls) become integers again."""
    runs = data.runs.copy()
    dotted = [c for c in by if "." in c and runs[c].isna().any()]
    if dotted:
        values = {c: runs[c].astype(object).tolist() for c in dotted}
        missing = runs[dotted].isna().any(axis=1) & runs["job"].notna()
        for position in np.flatnonzero(missing.to_numpy()):
            row = runs.iloc[position]
            cfg = _job_config(Path(row["sweep"]) / str(row["job"]))
            for column in dotted:
                if isna(values[column][position]):
                    value = _select(cfg, column)
                    if value is not None and not isinstance(value, dict):
                        values[column][position] = _plain(value)
        for column in dotted:
            runs[column] = pd.Series(values[column], index=runs.index).infer_objects()
    for column in by:
        series = runs[column]
        if pd.api.types.is_float_dtype(series) and series.notna().any():
            finite = series.dropna()
            if np.all(np.isfinite(finite)) and np.all(finite == np.round(finite)):
                runs[column] = series.astype("Int64")
    return runs


def isna(value: Any) -> bool:
    try:
        return bool(pd.isna(value))
    except (TypeError, ValueError):
        return False


def check_pooling(runs: pd.DataFrame, by: Sequence[str]) -> None:
    """An AnalysisInputError when a group would pool runs whose configs differ in more than
    the seed (their ``setup_hash`` differs), naming the columns that differ."""
    if "setup_hash" not in runs:
        return  # results written before setup hashes: nothing to compare
    for values, frame in runs.groupby(list(by), sort=True, dropna=False):
        hashes = frame["setup_hash"].dropna().unique()
        if len(hashes) <= 1:
            continue
        shown = [c for c in grouping_columns(runs) if c not in (*by, *IDENTITY)]
        differing = [c for c in shown if frame[c].map(str).nunique() > 1]
        label = " / ".join(str(v) for v in (values if isinstance(values, tuple) else (values,)))
        what = ", ".join(differing) if differing else "keys not recorded as columns"
        split = (
            f"split them with analyze.by=[{', '.join([*by, differing[0]])}], or "
            if differing
            else ""
        )
        raise AnalysisInputError(
            f"group {label} would pool runs of {len(hashes)} different configs (they differ "
            f"in {what}); {split}analyze the sweeps separately"
        )
