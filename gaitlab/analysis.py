"""Ablation statistics over loaded sweeps (``gaitlab.sweepdata``): groups and comparisons.

Pure numerics on pandas frames (no Hydra runtime needed).

* feasible rate with the 95 % Wilson score interval (Wilson 1927, JASA 22:209-212), from
  ``scipy.stats.binomtest(...).proportion_ci(method="wilson")``;
* median and inter-quartile range of the best score (quartiles by linear interpolation,
  numpy's default), its gap to the best known gait's score (``gaitlab.best_known``, for
  groups of its setup and sampling period), medians of f1 and f2, median wall time;
* median evaluations to the first feasible gait over the runs that found one, and their
  count;
* against a baseline group: two-sided Mann-Whitney U test of the best scores
  (``scipy.stats.mannwhitneyu``; exact p for untied samples of up to 100 runs, else the
  normal approximation with tie correction), p-values adjusted across the comparisons with
  Holm's step-down method (Holm 1979, Scand. J. Statist. 6:65-70), and the Vargha-Delaney
  A12 effect size (Vargha & Delaney 2000, J. Educ. Behav. Stat. 25:101-132) in the
  convention A12 = P(a run of the group scores LOWER, i.e. better, than a baseline run)
  + 0.5 P(equal scores): 1.0 means every run of the group beats every baseline run, 0.5
  means no difference, 0.0 means the baseline always wins.
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Sequence
from typing import Any

import numpy as np
import pandas as pd
from scipy import stats

from gaitlab.best_known import BEST_KNOWN, SETUP
from gaitlab.layout import job_key
from gaitlab.sweepdata import AnalysisInputError, SweepData, isna


def group_label(values: Any) -> str:
    """A group's values as one label: ``sade / modified``."""
    if not isinstance(values, tuple):
        values = (values,)
    return " / ".join("<NA>" if isna(v) else str(v) for v in values)


def groups(runs: pd.DataFrame, by: Sequence[str]) -> list[tuple[tuple, pd.DataFrame]]:
    """(values, runs) of each group in sorted order (null values form their own group)."""
    out = []
    for values, frame in runs.groupby(list(by), sort=True, dropna=False):
        out.append((values if isinstance(values, tuple) else (values,), frame))
    return out


def wilson_interval(successes: int, n: int) -> tuple[float, float]:
    """The 95 % Wilson score interval of a binomial proportion (Wilson 1927), from scipy."""
    if n <= 0:
        return (math.nan, math.nan)
    ci = stats.binomtest(int(successes), int(n)).proportion_ci(0.95, method="wilson")
    return (float(ci.low), float(ci.high))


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


def gap_to_best_known(frame: pd.DataFrame, median: float) -> float:
    """The median best score minus the best known one (``gaitlab.best_known``) when every run
    of the group is of the best known gait's setup and sampling period, else NaN."""
    columns = ["objective", "generator", "robot", "dt"]
    if not set(columns) <= set(frame) or frame["dt"].nunique() != 1:
        return math.nan
    known = BEST_KNOWN.get(float(frame["dt"].iloc[0]))
    setup = zip(columns[:3], SETUP, strict=True)
    same = all((frame[column] == value).all() for column, value in setup)
    return median - known.score if known is not None and same else math.nan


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
                "gap_to_best_known": gap_to_best_known(frame, float(med)),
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


#: Columns that name the problem a run solved: a group is compared only with the baseline
#: group of its own problem (sphere's runs with sphere's, BBOB f3's with f3's).
PROBLEM_COLUMNS = frozenset(
    {"objective", "objective.function", "objective.dim", "objective.instance"}
)


def baseline_of(values: tuple, by: Sequence[str], base_values: tuple) -> tuple:
    """The group that ``values``' group is compared with: the baseline's values, except in
    the problem columns (PROBLEM_COLUMNS), where they are the group's own."""
    return tuple(
        v if c in PROBLEM_COLUMNS else b for c, v, b in zip(by, values, base_values, strict=True)
    )


def baseline_description(by: Sequence[str], base_values: tuple) -> str:
    """The baseline as the report names it: its label, or, where ``by`` holds problem
    columns (PROBLEM_COLUMNS), its other values within each problem (``cma, within each
    objective``)."""
    problem = [c for c in by if c in PROBLEM_COLUMNS]
    if not problem:
        return group_label(base_values)
    others = tuple(v for c, v in zip(by, base_values, strict=True) if c not in PROBLEM_COLUMNS)
    within = "within each " + " / ".join(problem)
    return f"{group_label(others)}, {within}" if others else within


def comparisons(
    runs: pd.DataFrame, by: Sequence[str], baseline: Sequence[Any] | None = None
) -> pd.DataFrame:
    """Each other group against the baseline on the best score of its completed runs:
    two-sided Mann-Whitney U, Holm-adjusted p across the comparisons, and A12 (lower is
    better: > 0.5 means the group tends to score better than the baseline)."""
    base_values = resolve_baseline(runs, by, baseline)
    all_groups = groups(runs, by)
    rows = []
    for values, frame in all_groups:
        own_base = baseline_of(values, by, base_values)
        base_frame = next((f for v, f in all_groups if _same(v, own_base)), None)
        if _same(values, own_base) or base_frame is None:
            continue
        base = _scores(base_frame)
        scores = _scores(frame)
        if scores.size and base.size:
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
                "baseline": group_label(own_base),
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


def _mwu_method(a: np.ndarray, b: np.ndarray) -> str:
    """The exact null distribution for untied samples of up to EXACT_LIMIT runs each (the
    usual ten seeds), else the normal approximation with tie and continuity corrections."""
    pooled = np.concatenate([a, b])
    untied = np.unique(pooled).size == pooled.size
    return "exact" if untied and max(a.size, b.size) <= EXACT_LIMIT else "asymptotic"


def _same(a: tuple, b: tuple) -> bool:
    return all((isna(x) and isna(y)) or x == y for x, y in zip(a, b, strict=True))


def _scores(frame: pd.DataFrame) -> np.ndarray:
    return frame.loc[frame["status"] == "complete", "score"].dropna().to_numpy(dtype=float)


def simulation_statistics(runs: pd.DataFrame, by: Sequence[str]) -> pd.DataFrame:
    """Per group, over the runs with a MuJoCo simulation (``sim_*`` columns, added by
    ``gaitlab.sim.results.attach_simulations``): simulated runs, falls, the fall rate with
    its Wilson interval, the walking verdict's rate (``walked``) with its interval, and the
    median distance walked and its ratio to the nominal."""
    rows = []
    for values, frame in groups(runs, by):
        simulated = frame[frame["sim_fell"].notna()]
        n, falls = len(simulated), int(simulated["sim_fell"].astype(bool).sum())
        low, high = wilson_interval(falls, n)
        row = {
            "group": group_label(values),
            "n_simulated": n,
            "n_fell": falls,
            "fall_rate": falls / n if n else math.nan,
            "fall_ci_low": low,
            "fall_ci_high": high,
        }
        judged = simulated[simulated["sim_walked"].notna()] if "sim_walked" in frame else []
        walked = int(judged["sim_walked"].astype(bool).sum()) if len(judged) else 0
        low, high = wilson_interval(walked, len(judged))
        row.update(
            n_judged=len(judged),
            n_walked=walked,
            walked_rate=walked / len(judged) if len(judged) else math.nan,
            walked_ci_low=low,
            walked_ci_high=high,
            distance_median=_median(simulated["sim_distance"]),
            distance_ratio_median=_median(simulated["sim_distance_ratio"]),
        )
        rows.append(row)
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
    base_values = resolve_baseline(runs, by, baseline)
    table["is_baseline"] = [
        _same(values, baseline_of(values, by, base_values))
        for values in table[list(by)].itertuples(index=False, name=None)
    ]
    table["baseline"] = [
        group_label(baseline_of(values, by, base_values))
        for values in table[list(by)].itertuples(index=False, name=None)
    ]
    extra = comp[["group", "median_difference", "U", "p", "p_holm", "A12"]]
    return table.merge(extra, on="group", how="left")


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
                job_key(*k)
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
