"""Ablation statistics over optimisation sweeps: loading, group statistics, comparisons.

Pure numerics on pandas frames (no Hydra runtime needed). A sweep directory has the layout
``task=optimize`` writes in a multirun (see ``gaitlab.tasks.optimize``)::

    <sweep>/results/<key>.parquet   one summary row per completed job
    <sweep>/history/<key>.parquet   per-generation rows of that job
    <sweep>/failed/<key>.json       jobs that raised
    <sweep>/<job number>/.hydra/    every launched job's config (and summary.parquet if done)

where ``<key>`` is ``<optimizer>-<generator>-seed<seed>-<config_hash>``.

Every launched job is one *run*. A job that raised or was killed is a *failed run*: it is
kept, with the group values recovered from its ``.hydra`` files (or from its failed/*.json
name), as infeasible and without a score -- never silently dropped. So a group's feasible
rate counts failed runs in its denominator, while the score, f1, f2 and wall-time medians
are over the runs that completed.

Statistics (``group_statistics``, ``comparisons``):

* feasible rate with the 95 % Wilson score interval (Wilson 1927, JASA 22:209-212);
* median and inter-quartile range of the best score (quartiles by linear interpolation,
  numpy's default), medians of f1 and f2, median wall time;
* median evaluations to the first feasible gait over the runs that found one, and their
  count;
* against a baseline group: two-sided Mann-Whitney U test of the best scores
  (``scipy.stats.mannwhitneyu``; exact p for untied samples of up to 100 runs, else the
  normal approximation with tie correction), p-values adjusted across the comparisons with Holm's
  step-down method (Holm 1979, Scand. J. Statist. 6:65-70), and the Vargha-Delaney A12
  effect size (Vargha & Delaney 2000, J. Educ. Behav. Stat. 25:101-132) in the
  convention A12 = P(a run of the group scores LOWER, i.e. better, than a baseline run)
  + 0.5 P(equal scores): 1.0 means every run of the group beats every baseline run, 0.5
  means no difference, 0.0 means the baseline always wins.
"""

from __future__ import annotations

import json
import math
import re
import warnings
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from statistics import NormalDist
from typing import Any

import numpy as np
import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq

from gaitlab.records import PARAM_COLUMNS, TERM_COLUMNS

#: Columns a results (or summary) Parquet file must have.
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
#: The columns naming a run (its key).
IDENTITY = ("optimizer", "generator", "seed", "config_hash")
#: Columns a history Parquet file must have.
HISTORY_COLUMNS = (
    "generation",
    "evaluations",
    "best",
    "optimizer",
    "generator",
    "seed",
    "config_hash",
)
#: Outcome columns: not offered as grouping columns in error messages.
OUTCOME_COLUMNS = frozenset(
    (
        *TERM_COLUMNS,
        "evaluations",
        "generations",
        "wall_s",
        "evaluations_to_feasible",
        *PARAM_COLUMNS,
        "source",
        "error",
        "job",
        "key",
        "status",
    )
)
KEY = re.compile(r"^(?P<optimizer>.+)-(?P<generator>.+)-seed(?P<seed>\d+)-(?P<hash>[0-9a-f]+)$")
Z95 = NormalDist().inv_cdf(0.975)  # 1.959964


class AnalysisInputError(ValueError):
    """Bad analysis input (missing directory, unreadable file, unknown column): one line."""


# -- loading -------------------------------------------------------------------------------


@dataclass
class SweepData:
    """Every run of one or more sweeps, and their per-generation history.

    ``runs`` has one row per launched job: the results columns plus ``status``
    ("complete", "failed": the job raised, "incomplete": killed or vanished), ``error``,
    ``sweep``, ``job`` (its number, when its directory exists), ``key`` and ``source``.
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


def run_key(optimizer: Any, generator: Any, seed: Any, config_hash: Any) -> str:
    """The job key used for a sweep's results/history/failed file names."""
    return f"{optimizer}-{generator}-seed{int(seed)}-{config_hash}"


def _first_line(exc: BaseException) -> str:
    text = str(exc).strip().splitlines()
    return text[0] if text else type(exc).__name__


def read_table(
    path: Path, required: Sequence[str], columns: Sequence[str] | None = None
) -> pa.Table:
    """One Parquet file (optionally some columns), or an AnalysisInputError naming it
    (truncated, corrupt, not Parquet, or missing a required column)."""
    try:
        handle = pq.ParquetFile(path)
        names = handle.schema_arrow.names
        missing = [c for c in required if c not in names]
        if missing:
            raise AnalysisInputError(
                f"{path} lacks required column{'s' if len(missing) > 1 else ''} "
                f"{', '.join(missing)}"
            )
        return handle.read(columns=list(columns) if columns is not None else None)
    except AnalysisInputError:
        raise
    except Exception as exc:  # truncated, corrupt or not Parquet at all
        raise AnalysisInputError(
            f"cannot read {path}: not a readable Parquet file ({_first_line(exc)})"
        ) from None


def _concat(tables: list[pa.Table]) -> pd.DataFrame:
    """Tables with possibly different columns/types (a null column in one file, integers
    in another) as one frame."""
    if not tables:
        return pd.DataFrame()
    return pa.concat_tables(tables, promote_options="permissive").to_pandas()


def _table_keys(path: Path, table: pa.Table) -> list[str]:
    """The run key of each row of a results/history table; null identity values are an
    AnalysisInputError naming the file."""
    identity = table.select(list(IDENTITY))
    if any(identity.column(name).null_count for name in IDENTITY):
        raise AnalysisInputError(f"{path} has null values in {', '.join(IDENTITY)}")
    try:
        rows = identity.to_pylist()
        return [run_key(*(row[c] for c in IDENTITY)) for row in rows]
    except (TypeError, ValueError):
        raise AnalysisInputError(f"{path} has a non-integer seed") from None


def _keys(frame: pd.DataFrame) -> list[str]:
    return [
        run_key(*k)
        for k in zip(
            frame["optimizer"], frame["generator"], frame["seed"], frame["config_hash"], strict=True
        )
    ]


def _yaml(path: Path) -> Any:
    import yaml

    loader = getattr(yaml, "CSafeLoader", yaml.SafeLoader)
    try:
        with open(path) as handle:
            return yaml.load(handle, Loader=loader)
    except Exception as exc:
        raise AnalysisInputError(f"cannot read {path}: {_first_line(exc)}") from None


_CONFIGS: dict[tuple[str, int, int], Any] = {}


def _job_config(job_dir: Path) -> Any:
    """A job's .hydra/config.yaml (read once per process while the file is unchanged: the
    CLI prepares a task twice, before and inside Hydra)."""
    from omegaconf import OmegaConf

    path = job_dir / ".hydra" / "config.yaml"
    try:
        stat = path.stat()
        signature = (str(path.resolve()), stat.st_mtime_ns, stat.st_size)
        if signature not in _CONFIGS:
            _CONFIGS[signature] = OmegaConf.load(path)
        return _CONFIGS[signature]
    except Exception as exc:
        raise AnalysisInputError(f"cannot read {path}: {_first_line(exc)}") from None


def _plain(value: Any) -> Any:
    """A config value as the results' column would hold it (lists as JSON text)."""
    from omegaconf import OmegaConf

    if OmegaConf.is_config(value):
        value = OmegaConf.to_container(value, resolve=True)
    if isinstance(value, (list, tuple)):
        return json.dumps(list(value))
    return value


@dataclass
class _Job:
    """A launched job's directory, its config identity and what it left behind."""

    path: Path
    number: int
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
        row = read_table(summary_path, RESULT_COLUMNS, IDENTITY).to_pylist()[0]
        job.key = run_key(*(row[c] for c in IDENTITY))
        job.has_summary = True
        return
    from gaitlab.tasks.optimize import config_hash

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
    job.key = run_key(optimizer, generator, job.config.get("seed", 0), digest)
    if summary_path.is_file():
        row = read_table(summary_path, RESULT_COLUMNS, IDENTITY).to_pylist()[0]
        job.has_summary = row["config_hash"] == digest


def _failed_job_row(job: _Job, status: str, error: str | None) -> dict[str, Any]:
    """A failed run's row, its group values recovered from the job's .hydra files."""
    from omegaconf import OmegaConf

    from gaitlab.tasks.optimize import PRESENTATION_KEYS

    cfg = job.config if job.config is not None else _job_config(job.path)
    match = KEY.match(job.key or "")
    row: dict[str, Any] = {
        "optimizer": job.choices.get("optimizer", match["optimizer"] if match else None),
        "generator": job.choices.get("generator", match["generator"] if match else None),
        "robot": OmegaConf.select(cfg, "robot.name", default=job.choices.get("robot")),
        "seed": cfg.get("seed"),
        "dt": cfg.get("dt"),
        "pop_size": OmegaConf.select(cfg, "optimizer.pop_size", default=None),
        "config_hash": match["hash"] if match else None,
    }
    overrides_path = job.path / ".hydra" / "overrides.yaml"
    overrides = _yaml(overrides_path) if overrides_path.is_file() else []
    for text in overrides or []:
        key = str(text).split("=", 1)[0].lstrip("+~")
        if key.startswith("hydra") or key in PRESENTATION_KEYS or key in row:
            continue
        value = OmegaConf.select(cfg, key, default=None)
        if OmegaConf.is_dict(value):
            continue  # a group choice, recorded in its own column
        row[key] = _plain(value)
    row.update(status=status, error=error, job=job.number, source=str(job.path))
    return row


def _failure_message(path: Path) -> str | None:
    try:
        return str(json.loads(path.read_text()).get("error"))
    except Exception:
        return None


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
    result_files = sorted((sweep / "results").glob("*.parquet"))
    history_files = sorted((sweep / "history").glob("*.parquet"))
    failed_files = sorted((sweep / "failed").glob("*.json"))
    jobs = sorted(
        (
            _Job(path=p, number=int(p.name))
            for p in sweep.iterdir()
            if p.name.isdigit() and (p / ".hydra" / "config.yaml").is_file()
        ),
        key=lambda j: j.number,
    )
    if not (result_files or failed_files or jobs):
        raise AnalysisInputError(
            f"{sweep} holds no sweep results: no results/*.parquet, failed/*.json or job "
            "directories with .hydra/ (expected the directory of a 'gaitlab -m ...' sweep)"
        )
    tables = [read_table(p, RESULT_COLUMNS) for p in result_files]
    sources = [str(p) for p, t in zip(result_files, tables, strict=True) for _ in range(t.num_rows)]
    keys = [k for p, t in zip(result_files, tables, strict=True) for k in _table_keys(p, t)]
    histories = [read_table(p, HISTORY_COLUMNS) for p in history_files]
    for path, table in zip(history_files, histories, strict=True):
        _table_keys(path, table)
    results = _concat(tables)
    if len(results):
        results["source"] = sources
        results["key"] = keys
        results = results.drop_duplicates("key")
    done = set(results["key"]) if len(results) else set()
    failures = {p.stem: p for p in failed_files}
    job_numbers: dict[str, int] = {}
    rescued: list[pa.Table] = []
    rescued_sources: list[str] = []
    failed_rows: dict[str, dict[str, Any]] = {}
    notes: list[str] = []
    for job in jobs:
        _load_job_identity(job)
        if job.key is None:  # not an optimisation job
            continue
        job_numbers[job.key] = job.number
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
    runs["job"] = runs["key"].map(job_numbers).astype("Int64")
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
    history["key"] = _keys(history) if len(history) else []
    first_sweep = dict(zip(runs["key"], runs["sweep"], strict=True))
    history = history[history["sweep"] == history["key"].map(first_sweep)]
    return SweepData(runs, history.reset_index(drop=True), notes)


# -- grouping ------------------------------------------------------------------------------


def grouping_columns(runs: pd.DataFrame) -> list[str]:
    """The columns that describe a run's configuration (offered for ``by``)."""
    return [c for c in runs.columns if c not in OUTCOME_COLUMNS]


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
        from omegaconf import OmegaConf

        values = {c: runs[c].astype(object).tolist() for c in dotted}
        missing = runs[dotted].isna().any(axis=1) & runs["job"].notna()
        for position in np.flatnonzero(missing.to_numpy()):
            row = runs.iloc[position]
            cfg = _job_config(Path(row["sweep"]) / str(int(row["job"])))
            for column in dotted:
                if _isna(values[column][position]):
                    value = OmegaConf.select(cfg, column, default=None)
                    if value is not None and not OmegaConf.is_dict(value):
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


def group_label(values: Any) -> str:
    """A group's values as one label: ``sade / modified``."""
    if not isinstance(values, tuple):
        values = (values,)
    return " / ".join("<NA>" if _isna(v) else str(v) for v in values)


def _isna(value: Any) -> bool:
    try:
        return bool(pd.isna(value))
    except (TypeError, ValueError):
        return False


def groups(runs: pd.DataFrame, by: Sequence[str]) -> list[tuple[tuple, pd.DataFrame]]:
    """(values, runs) of each group in sorted order (null values form their own group)."""
    out = []
    for values, frame in runs.groupby(list(by), sort=True, dropna=False):
        out.append((values if isinstance(values, tuple) else (values,), frame))
    return out


# -- statistics ----------------------------------------------------------------------------


def wilson_interval(successes: int, n: int, z: float = Z95) -> tuple[float, float]:
    """Wilson's score interval for a binomial proportion (Wilson 1927), 95 % by default:
    (p + z^2/2n -/+ z sqrt(p(1-p)/n + z^2/4n^2)) / (1 + z^2/n), p = successes / n."""
    if n <= 0:
        return (math.nan, math.nan)
    p = successes / n
    denom = 1.0 + z * z / n
    centre = (p + z * z / (2 * n)) / denom
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / denom
    return (max(0.0, centre - half), min(1.0, centre + half))


def holm(p_values: Sequence[float]) -> np.ndarray:
    """Holm's step-down adjusted p-values (Holm 1979); NaN entries stay NaN and are not
    counted among the m tests. Sorted ascending p_(1..m): adj_(i) = max_{j<=i}
    min(1, (m - j + 1) p_(j))."""
    p = np.asarray(p_values, dtype=float)
    out = np.full(p.shape, np.nan)
    valid = np.flatnonzero(~np.isnan(p))
    m = len(valid)
    if m == 0:
        return out
    order = valid[np.argsort(p[valid], kind="stable")]
    scaled = np.minimum(1.0, (m - np.arange(m)) * p[order])
    out[order] = np.maximum.accumulate(scaled)
    return out


def a12_lower_better(group: np.ndarray, baseline: np.ndarray) -> float:
    """Vargha-Delaney A12 with lower scores better: P(group < baseline) + 0.5 P(equal)."""
    group = np.asarray(group, dtype=float)
    baseline = np.asarray(baseline, dtype=float)
    if group.size == 0 or baseline.size == 0:
        return math.nan
    diff = group[:, None] - baseline[None, :]
    return float(((diff < 0).sum() + 0.5 * (diff == 0).sum()) / diff.size)


def _median(values: pd.Series) -> float:
    values = values.dropna()
    return float(values.median()) if len(values) else math.nan


def group_statistics(runs: pd.DataFrame, by: Sequence[str]) -> pd.DataFrame:
    """One row per group: runs, failures, feasible rate and its Wilson interval, the best
    score's median and IQR, f1/f2 medians, evaluations to the first feasible gait, wall time.
    """
    rows = []
    for values, frame in groups(runs, by):
        n = len(frame)
        complete = frame[frame["status"] == "complete"]
        feasible = int(frame["feasible"].sum())
        low, high = wilson_interval(feasible, n)
        scores = complete["score"].dropna().to_numpy(dtype=float)
        q1, med, q3 = np.quantile(scores, [0.25, 0.5, 0.75]) if scores.size else (math.nan,) * 3
        found = frame["evaluations_to_feasible"].dropna()
        rows.append(
            {
                **dict(zip(by, values, strict=True)),
                "group": group_label(values),
                "n_runs": n,
                "n_failed": int((frame["status"] != "complete").sum()),
                "n_feasible": feasible,
                "feasible_rate": feasible / n,
                "feasible_ci_low": low,
                "feasible_ci_high": high,
                "score_median": float(med),
                "score_q1": float(q1),
                "score_q3": float(q3),
                "score_iqr": float(q3 - q1),
                "f1_median": _median(complete["f1"]),
                "f2_median": _median(complete["f2"]),
                "evals_to_feasible_median": _median(found),
                "n_found_feasible": len(found),
                "wall_s_median": _median(complete["wall_s"]),
            }
        )
    return pd.DataFrame(rows)


def _matches(value: Any, wanted: str) -> bool:
    if str(value) == wanted:
        return True
    if isinstance(value, (bool, np.bool_)):
        return wanted.lower() == str(bool(value)).lower()
    if isinstance(value, (int, float, np.integer, np.floating)):
        try:
            return float(wanted) == float(value)
        except ValueError:
            return False
    return False


def resolve_baseline(
    runs: pd.DataFrame, by: Sequence[str], baseline: Sequence[Any] | None
) -> tuple:
    """The baseline group's values: the given ones (one per ``by`` column) or the first
    group in sorted order; an AnalysisInputError when they match no group."""
    keys = [values for values, _ in groups(runs, by)]
    if not keys:
        raise AnalysisInputError("the sweeps hold no runs")
    if baseline is None:
        return keys[0]
    baseline = [str(b) for b in baseline]
    if len(baseline) != len(by):
        raise AnalysisInputError(
            f"analyze.baseline has {len(baseline)} value(s) but analyze.by has {len(by)} "
            f"column(s) ({', '.join(by)}); give one value per column, e.g. "
            f"[{', '.join(str(v) for v in keys[0])}]"
        )
    for values in keys:
        if all(_matches(v, b) for v, b in zip(values, baseline, strict=True)):
            return values
    available = "; ".join(f"[{', '.join(str(v) for v in k)}]" for k in keys)
    raise AnalysisInputError(
        f"analyze.baseline [{', '.join(baseline)}] matches no group; available: {available}"
    )


def comparisons(
    runs: pd.DataFrame, by: Sequence[str], baseline: Sequence[Any] | None = None
) -> pd.DataFrame:
    """Each other group against the baseline on the best score of its completed runs:
    two-sided Mann-Whitney U, Holm-adjusted p across the comparisons, and A12 (lower is
    better: > 0.5 means the group tends to score better than the baseline)."""
    base_values = resolve_baseline(runs, by, baseline)
    all_groups = groups(runs, by)
    base_frame = next(f for v, f in all_groups if _same(v, base_values))
    base = _scores(base_frame)
    rows = []
    for values, frame in all_groups:
        if _same(values, base_values):
            continue
        scores = _scores(frame)
        if scores.size and base.size:
            from scipy import stats  # imported here: input checks need no scipy

            test = stats.mannwhitneyu(
                scores, base, alternative="two-sided", method=_mwu_method(scores, base)
            )
            u, p = float(test.statistic), float(test.pvalue)
        else:
            u, p = math.nan, math.nan
        rows.append(
            {
                **dict(zip(by, values, strict=True)),
                "group": group_label(values),
                "baseline": group_label(base_values),
                "n": int(scores.size),
                "n_baseline": int(base.size),
                "median_difference": (
                    float(np.median(scores) - np.median(base))
                    if scores.size and base.size
                    else math.nan
                ),
                "U": u,
                "p": p,
                "A12": a12_lower_better(scores, base),
            }
        )
    frame = pd.DataFrame(
        rows,
        columns=[*by, "group", "baseline", "n", "n_baseline", "median_difference", "U", "p", "A12"],
    )
    frame.insert(frame.columns.get_loc("p") + 1, "p_holm", holm(frame["p"].to_numpy(float)))
    return frame


EXACT_LIMIT = 100
"""Largest sample size for which the exact Mann-Whitney distribution is used."""


def _mwu_method(a: np.ndarray, b: np.ndarray) -> str:
    """The exact null distribution for untied samples of up to EXACT_LIMIT runs each (the
    usual ten seeds), else the normal approximation with tie and continuity corrections."""
    pooled = np.concatenate([a, b])
    untied = np.unique(pooled).size == pooled.size
    return "exact" if untied and max(a.size, b.size) <= EXACT_LIMIT else "asymptotic"


def _same(a: tuple, b: tuple) -> bool:
    return all((_isna(x) and _isna(y)) or x == y for x, y in zip(a, b, strict=True))


def _scores(frame: pd.DataFrame) -> np.ndarray:
    return frame.loc[frame["status"] == "complete", "score"].dropna().to_numpy(dtype=float)


def simulation_statistics(runs: pd.DataFrame, by: Sequence[str]) -> pd.DataFrame:
    """Per group, over the runs with a MuJoCo simulation (``sim_*`` columns, added by
    ``gaitlab.sim.results.attach_simulations``): simulated runs, falls, the fall rate with
    its Wilson interval, and the median distance walked and its ratio to the nominal."""
    rows = []
    for values, frame in groups(runs, by):
        simulated = frame[frame["sim_fell"].notna()]
        n, falls = len(simulated), int(simulated["sim_fell"].astype(bool).sum())
        low, high = wilson_interval(falls, n)
        rows.append(
            {
                "group": group_label(values),
                "n_simulated": n,
                "n_fell": falls,
                "fall_rate": falls / n if n else math.nan,
                "fall_ci_low": low,
                "fall_ci_high": high,
                "distance_median": _median(simulated["sim_distance"]),
                "distance_ratio_median": _median(simulated["sim_distance_ratio"]),
            }
        )
    return pd.DataFrame(rows)


def ablation_table(
    runs: pd.DataFrame, by: Sequence[str], baseline: Sequence[Any] | None = None
) -> pd.DataFrame:
    """Group statistics with each group's comparison against the baseline alongside (and
    the MuJoCo fall rate and distance when the runs carry simulations)."""
    table = group_statistics(runs, by)
    if "sim_fell" in runs:
        table = table.merge(simulation_statistics(runs, by), on="group", how="left")
    comp = comparisons(runs, by, baseline)
    base_label = group_label(resolve_baseline(runs, by, baseline))
    table["is_baseline"] = table["group"] == base_label
    extra = comp[["group", "median_difference", "U", "p", "p_holm", "A12"]]
    return table.merge(extra, on="group", how="left")


# -- curves for the figures ----------------------------------------------------------------


def step_quantiles(
    curves: Sequence[tuple[np.ndarray, np.ndarray]], q: Sequence[float] = (0.25, 0.5, 0.75)
) -> tuple[np.ndarray, np.ndarray]:
    """Quantiles across runs of step curves y(x) (each the value of its last point at or
    before x) on the union of their x values; NaN where no run has started yet.
    Returns (x, array of shape (len(q), len(x)))."""
    curves = [(np.asarray(x, float), np.asarray(y, float)) for x, y in curves if len(x)]
    if not curves:
        return np.empty(0), np.empty((len(q), 0))
    grid = np.unique(np.concatenate([x for x, _ in curves]))
    values = np.full((len(curves), grid.size), np.nan)
    for k, (x, y) in enumerate(curves):
        order = np.argsort(x, kind="stable")
        x, y = x[order], y[order]
        index = np.searchsorted(x, grid, side="right") - 1
        values[k] = np.where(index >= 0, y[np.clip(index, 0, None)], np.nan)
    with warnings.catch_warnings():  # all-NaN columns (no run started yet) stay NaN
        warnings.simplefilter("ignore", RuntimeWarning)
        quantiles = np.nanquantile(values, q, axis=0)
    return grid, quantiles


def history_with_groups(data: SweepData, runs: pd.DataFrame, by: Sequence[str]) -> pd.DataFrame:
    """The history rows with their run's ``by`` values (joined on the run key)."""
    history = data.history
    if "key" not in history:
        history = history.assign(
            key=[
                run_key(*k)
                for k in zip(
                    history["optimizer"],
                    history["generator"],
                    history["seed"],
                    history["config_hash"],
                    strict=True,
                )
            ]
        )
    columns = [c for c in by if c not in ("optimizer", "generator", "seed", "config_hash")]
    lookup = runs[["key", *columns]].drop_duplicates("key")
    return history.merge(lookup, on="key", how="inner")
