"""task=analyze: ablation tables and figures from sweep directories.

``gaitlab task=analyze analyze.sweeps=[DIR, ...] analyze.by=[optimizer, generator]`` reads
every run of the sweeps (failed and killed jobs included, as failed runs; see
``gaitlab.analysis``), groups them by the ``by`` columns and writes into the run directory:

``ablation.parquet`` / ``ablation.csv``
    one row per group: the ``by`` values, ``group`` (their label), n_runs, n_failed,
    n_feasible, feasible_rate with its 95 % Wilson interval (feasible_ci_low/high),
    score_median, score_q1, score_q3, score_iqr, gap_to_best_known (score_median minus the
    best known score, ``gaitlab.best_known``; NaN for other setups), f1_median, f2_median,
    evals_to_feasible_median and n_found_feasible (runs that found a feasible gait),
    wall_s_median [s], is_baseline, baseline (the label of the group it is compared with:
    the baseline's values, in the problem columns objective, objective.function, .dim and
    .instance the group's own), and against it: median_difference (group - baseline), U,
    p (two-sided Mann-Whitney), p_holm, A12.
``ablation.md``
    the same as readable Markdown tables (groups, then comparisons), also printed; without
    the gait's columns (feasibility, f1, f2, the best known gait) when no run searched a
    gait.
figures (``analyze.figures``)
    convergence.png, strategy_probabilities.png (when SaDE ran), score_f1_boxes.png,
    ecdf_evaluations_to_feasible.png (see ``gaitlab.plots.analysis``).
"""

from __future__ import annotations

import logging
import math
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
from hydra.utils import to_absolute_path
from omegaconf import DictConfig, OmegaConf

from gaitlab.analysis import (
    ablation_table,
    baseline_description,
    comparisons,
    history_with_groups,
    resolve_baseline,
)
from gaitlab.io import write_atomic, write_parquet
from gaitlab.sweepdata import (
    AnalysisInputError,
    SweepData,
    check_by,
    check_pooling,
    fill_group_values,
    isna,
    load_sweeps,
)
from gaitlab.tasks.common import UserError, check_config

log = logging.getLogger(__name__)


@dataclass
class AnalyzePlan:
    """Checked analysis input: the loaded runs, the grouping and the baseline group."""

    data: SweepData
    runs: pd.DataFrame
    by: list[str]
    baseline: tuple
    figures: bool


def _strings(value: Any, what: str) -> list[str] | None:
    if value is None:
        return None
    items = OmegaConf.to_container(value, resolve=True) if OmegaConf.is_config(value) else value
    if isinstance(items, str) or not isinstance(items, (list, tuple)):
        raise UserError(f"{what} must be a list, e.g. {what}=[a, b]; got {items!r}")
    return [str(item) for item in items]


def _absolute(path: str) -> Path:
    return Path(to_absolute_path(str(Path(path).expanduser())))


def prepare(cfg: DictConfig) -> AnalyzePlan:
    """Read the sweeps and check the grouping, the pooling and the baseline (no files
    written)."""
    check_config(cfg)
    section = cfg.analyze
    sweeps = _strings(section.sweeps, "analyze.sweeps") or []
    if not sweeps:
        raise UserError(
            "analyze.sweeps is empty; give one or more sweep directories, e.g. "
            "analyze.sweeps=[outputs/multirun/2024-01-01_12-00-00]"
        )
    by = _strings(section.by, "analyze.by") or []
    baseline = _strings(section.baseline, "analyze.baseline")
    try:
        data = load_sweeps([_absolute(s) for s in sweeps])
        by = check_by(data.runs, by)
        runs = fill_group_values(data, by)
        check_pooling(runs, by)
        base = resolve_baseline(runs, by, baseline)
    except AnalysisInputError as exc:
        raise UserError(str(exc)) from None
    return AnalyzePlan(data=data, runs=runs, by=by, baseline=base, figures=bool(section.figures))


# -- Markdown ------------------------------------------------------------------------------


#: Significant digits of the scores and their quartiles: the gait's scores lie near -1200,
#: and medians a point apart must read apart (-1191.4 against -1190.0).
SCORE_DIGITS = 5


def fmt(value: Any, digits: int = 4) -> str:
    """A number for a table: about ``digits`` significant digits, no exponent between 1e-3
    and 1e5, "-" for null."""
    if value is None or (isinstance(value, float) and math.isnan(value)):
        return "-"
    if isinstance(value, (bool, np.bool_)):
        return "yes" if value else "no"
    if isinstance(value, (int, np.integer)):
        return str(int(value))
    if not isinstance(value, (float, np.floating)):
        return str(value)
    value = float(value)
    if value == 0:
        return "0"
    if not 1e-3 <= abs(value) < 1e5:
        return f"{value:.{digits - 1}e}"
    decimals = max(0, digits - 1 - math.floor(math.log10(abs(value))))
    return f"{value:.{decimals}f}"


def fmt_count(value: float) -> str:
    """A count or a median of counts (1994 or 1994.5), "-" for null."""
    return "-" if value is None or math.isnan(value) else f"{value:.1f}".removesuffix(".0")


def fmt_p(p: float) -> str:
    """A p-value: three significant digits, "< 1e-04" below that."""
    if p is None or math.isnan(p):
        return "-"
    return "< 1e-04" if p < 1e-4 else f"{p:.3g}"


def markdown_table(
    header: Sequence[str], rows: Sequence[Sequence[str]], align: Sequence[str]
) -> str:
    """A GitHub-flavoured Markdown table; align holds "l" or "r" per column. Columns are at
    least 3 wide, so that a right-aligned one's delimiter has its dash (``--:``)."""
    widths = [max(3, len(h), *(len(r[k]) for r in rows)) for k, h in enumerate(header)]

    def line(cells: Sequence[str]) -> str:
        padded = [
            c.ljust(w) if a == "l" else c.rjust(w)
            for c, w, a in zip(cells, widths, align, strict=True)
        ]
        return "| " + " | ".join(padded) + " |"

    rule = (
        "| "
        + " | ".join(
            ("-" * (w - 1) + ":") if a == "r" else ("-" * w)
            for w, a in zip(widths, align, strict=True)
        )
        + " |"
    )
    return "\n".join([line(header), rule, *(line(r) for r in rows)])


#: The group table's columns that describe gaits (feasibility, the paper's f1 and f2, the
#: best known gait): left out when no run searched a gait (benchmark problems, where every
#: point is feasible and the score is the error f - f_opt).
GAIT_HEADER = ("feasible", "95 % CI", "gap to best known", "f1 median", "f2 median")
GAIT_HEADER_EVALS = "evals to feasible (n)"


def ablation_markdown(
    table: pd.DataFrame,
    comp: pd.DataFrame,
    by: Sequence[str],
    baseline_label: str,
    notes: Sequence[str] = (),
    gait: bool = True,
) -> str:
    """The readable report: the group table, the comparisons table and their conventions;
    ``gait`` False (no run searched a gait) leaves out the gait's columns (GAIT_HEADER)."""
    header = [
        *by,
        "runs",
        "failed",
        "feasible",
        "95 % CI",
        "score median",
        "score IQR [Q1, Q3]",
        "gap to best known",
        "f1 median",
        "f2 median",
        GAIT_HEADER_EVALS,
        "wall s",
    ]
    simulated = "fall_rate" in table
    if simulated:
        header += [
            "falls (simulated)",
            "fall 95 % CI",
            "walked",
            "walked 95 % CI",
            "distance / nominal",
        ]
    rows = []
    for r in table.to_dict("records"):
        falls = []
        if simulated:
            done = not isna(r["n_simulated"]) and r["n_simulated"] > 0
            falls = (
                [
                    f"{int(r['n_fell'])}/{int(r['n_simulated'])}",
                    f"[{r['fall_ci_low']:.2f}, {r['fall_ci_high']:.2f}]",
                    *(
                        [
                            f"{int(r['n_walked'])}/{int(r['n_judged'])}",
                            f"[{r['walked_ci_low']:.2f}, {r['walked_ci_high']:.2f}]",
                        ]
                        if r["n_judged"]
                        else ["-", "-"]
                    ),
                    fmt(r["distance_ratio_median"], 3),
                ]
                if done
                else ["-"] * 5
            )
        rows.append(
            [
                *(
                    ("<NA>" if isna(r[c]) else str(r[c]))
                    + (" *" if r["is_baseline"] and k == 0 else "")
                    for k, c in enumerate(by)
                ),
                str(r["n_runs"]),
                str(r["n_failed"]),
                f"{r['n_feasible']}/{r['n_runs']} ({r['feasible_rate']:.0%})",
                f"[{r['feasible_ci_low']:.2f}, {r['feasible_ci_high']:.2f}]",
                fmt(r["score_median"], SCORE_DIGITS),
                f"{fmt(r['score_iqr'])} [{fmt(r['score_q1'], SCORE_DIGITS)}, "
                f"{fmt(r['score_q3'], SCORE_DIGITS)}]",
                fmt(r["gap_to_best_known"], 2),
                fmt(r["f1_median"]),
                fmt(r["f2_median"]),
                f"{fmt_count(r['evals_to_feasible_median'])} ({r['n_found_feasible']})",
                fmt(r["wall_s_median"], 3),
                *falls,
            ]
        )
    if not gait:
        kept = [k for k, h in enumerate(header) if h not in (*GAIT_HEADER, GAIT_HEADER_EVALS)]
        header = [header[k] for k in kept]
        rows = [[row[k] for k in kept] for row in rows]
    conventions = (
        "Failed runs (jobs that raised or were killed) count as infeasible; scores, f1, f2 "
        "and wall times are over completed runs. Feasible: the run's best gait is feasible; "
        "CI: Wilson score interval. Evals to feasible: median over the (n) runs that found a "
        "feasible gait. Quartiles by linear interpolation."
        if gait
        else "Score: the error f - f_opt of the best point. Failed runs are jobs that raised "
        "or were killed; scores and wall times are over completed runs. Quartiles by linear "
        "interpolation."
    )
    parts = [
        "## Ablation by " + ", ".join(by),
        "",
        markdown_table(header, rows, ["l"] * len(by) + ["r"] * (len(header) - len(by))),
        "",
        f"\\* baseline group ({baseline_label}). {conventions}",
        "",
        f"## Best score against the baseline ({baseline_label})",
        "",
    ]
    if len(comp):
        comp_rows = [
            [
                r["group"],
                f"{r['n']} vs {r['n_baseline']}",
                fmt(r["median_difference"]),
                fmt_count(r["U"]),
                fmt_p(r["p"]),
                fmt_p(r["p_holm"]),
                "-" if math.isnan(r["A12"]) else f"{r['A12']:.2f}",
            ]
            for r in comp.to_dict("records")
        ]
        parts.append(
            markdown_table(
                ["group", "n", "median diff", "U", "p", "p (Holm)", "A12 = P(group lower)"],
                comp_rows,
                ["l", "r", "r", "r", "r", "r", "r"],
            )
        )
        parts += [
            "",
            "Two-sided Mann-Whitney U test of the best scores (U of the group), p-values "
            "adjusted across these comparisons by Holm's method (Holm 1979). A12 "
            "(Vargha-Delaney) = P(a run of the group scores lower, i.e. better, than a "
            "baseline run) + 0.5 P(tie): above 0.5 the group tends to be better. Median "
            "diff = group median - baseline median (negative: better).",
        ]
    else:
        parts.append("(no group has a baseline to compare with)")
    if notes:
        parts += ["", *(f"Note: {n}" for n in notes)]
    return "\n".join(parts) + "\n"


# -- run -----------------------------------------------------------------------------------


def run(plan: AnalyzePlan, out_dir: Path) -> list[Path]:
    """Write the ablation tables (and figures) and log the Markdown."""
    by, runs = plan.by, plan.runs
    baseline = list(plan.baseline)
    table = ablation_table(runs, by, baseline)
    comp = comparisons(runs, by, baseline)
    label = baseline_description(by, plan.baseline)
    gait = "generator" not in runs or bool((runs["generator"] != "none").any())
    text = ablation_markdown(table, comp, by, label, plan.data.notes, gait)
    out_dir = Path(out_dir)
    written = []
    if plan.figures:
        from gaitlab.plots.analysis import analysis_figures

        history = history_with_groups(plan.data, runs, by)
        written += analysis_figures(runs, history, by, out_dir)
    written += [
        write_parquet(_parquet_safe(table), out_dir / "ablation.parquet"),
        write_atomic(out_dir / "ablation.csv", lambda tmp: table.to_csv(tmp, index=False)),
        write_atomic(out_dir / "ablation.md", lambda tmp: tmp.write_text(text)),
    ]
    n_runs, n_failed = len(runs), int((runs["status"] != "complete").sum())
    log.info(
        "%d runs (%d failed) from %d sweep(s)\n\n%s\nresults in %s",
        n_runs,
        n_failed,
        runs["sweep"].nunique(),
        text,
        out_dir,
    )
    return written


def _parquet_safe(table: pd.DataFrame) -> pd.DataFrame:
    """Object columns of mixed types (a group value missing in some sweeps) as text."""
    table = table.copy()
    for column in table.columns:
        if table[column].dtype == object:
            kinds = {type(v) for v in table[column] if not isna(v)}
            if len(kinds) > 1:
                table[column] = table[column].map(lambda v: None if isna(v) else str(v))
    return table
