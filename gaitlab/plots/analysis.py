"""Figures of an ablation (``task=analyze``) across the seeds of each group.

* ``convergence.png``: best score against evaluations, median line and inter-quartile band
  per group (cf. the paper's Figs 5 and 15, which show one run), with the gaps to the lowest
  score on a log axis; for benchmark functions the error to the optimum on a log axis;
* ``strategy_probabilities.png``: SaDE's strategy probabilities p1..p4 per generation,
  median and IQR across seeds, one panel per SaDE group (cf. Fig. 14);
* ``score_f1_boxes.png``: best score and f1 per group as box plots with every run overlaid
  (filled: feasible, hollow: infeasible);
* ``ecdf_evaluations_to_feasible.png``: the fraction of a group's runs (failed ones
  included) that had found a feasible gait within a number of evaluations.

Inputs are the frames of ``gaitlab.analysis``: ``runs`` (one row per run, with the ``by``
columns) and the history rows with their group values (``history_with_groups``). Figures
are pyplot-free ``matplotlib.figure.Figure`` objects, written with ``gaitlab.io.save_figure``.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
from matplotlib import colormaps
from matplotlib.figure import Figure

from gaitlab.analysis import group_label, groups, step_quantiles
from gaitlab.io import save_figure
from gaitlab.plots.common import gap_axis, gaps_to_lowest

STRATEGIES = ("rand/1", "rand/2", "current-to-best/2", "current-to-rand/2")
COLORS = (
    "tab:blue",
    "tab:orange",
    "tab:green",
    "tab:red",
    "tab:purple",
    "tab:brown",
    "tab:pink",
    "tab:gray",
    "tab:olive",
    "tab:cyan",
)
LINE_STYLES = ("-", "--", "-.", ":")
"""The groups' line styles in the convergence figure, cycled with the colours."""
SYMLOG_RATIO = 20.0
"""Use a symmetric-log axis when the values' range exceeds this many times their IQR."""


def _color(k: int) -> str:
    return COLORS[k % len(COLORS)]


def distinct_colors(n: int) -> list:
    """``n`` colours, all different: ``COLORS`` for up to 10, else evenly spaced on a
    perceptually ordered colour map (matplotlib's turbo)."""
    if n <= len(COLORS):
        return list(COLORS[:n])
    return [tuple(c) for c in colormaps["turbo"](np.linspace(0.05, 0.95, n))]


def palette(runs: pd.DataFrame, by: Sequence[str]) -> dict[str, Any]:
    """One colour per group label, all different, in the groups' sorted order (the same in
    every figure)."""
    parts = groups(runs, by)
    colours = distinct_colors(len(parts))
    return {group_label(values): colours[k] for k, (values, _) in enumerate(parts)}


def _group_color(colors: dict[str, Any] | None, values: tuple, k: int) -> Any:
    return (colors or {}).get(group_label(values), _color(k))


def _run_curves(frame: pd.DataFrame, x: str, y: str) -> list[tuple[np.ndarray, np.ndarray]]:
    curves = []
    for _, run in frame.groupby("key", sort=True):
        run = run.sort_values(x)
        curves.append((run[x].to_numpy(float), run[y].to_numpy(float)))
    return curves


def _needs_symlog(values: np.ndarray) -> bool:
    values = values[np.isfinite(values)]
    if values.size < 2:
        return False
    q1, q3 = np.quantile(values, [0.25, 0.75])
    return bool(np.ptp(values) > SYMLOG_RATIO * max(q3 - q1, 1e-12))


def _empty(ax, text: str) -> None:
    ax.text(0.5, 0.5, text, ha="center", va="center", transform=ax.transAxes, fontsize=10)
    ax.set_xticks([])
    ax.set_yticks([])


def is_benchmark(runs: pd.DataFrame) -> bool:
    """True when every run solved a benchmark function (``gaitlab.benchmarks``: no generator,
    recorded as "none"), whose score is the error f(x) - f_opt >= 0."""
    return "generator" in runs and len(runs) > 0 and bool((runs["generator"] == "none").all())


def _convergence_curves(history: pd.DataFrame, by: Sequence[str], colors) -> list[tuple]:
    """(colour, line style, label, grid, q1, median, q3) per group with history rows."""
    curves = []
    for k, (values, frame) in enumerate(groups(history, by) if len(history) else []):
        grid, (q1, med, q3) = step_quantiles(_run_curves(frame, "evaluations", "best"))
        if grid.size:
            label = f"{group_label(values)} (n={frame['key'].nunique()})"
            style = LINE_STYLES[k % len(LINE_STYLES)]
            curves.append((_group_color(colors, values, k), style, label, grid, q1, med, q3))
    return curves


def _draw_quantiles(ax, curves: list[tuple], lowest: float | None = None) -> float | None:
    """Each group's median (line) and inter-quartile range (band); with ``lowest``, their gaps
    to it (``gaps_to_lowest``), and the log axis' floor is returned."""
    floor = None
    if lowest is not None:
        stacked = np.concatenate([np.concatenate(c[4:]) for c in curves])
        floor = gaps_to_lowest(stacked, lowest)[1]
    for color, style, label, grid, q1, med, q3 in curves:
        if lowest is not None:
            q1, med, q3 = (np.maximum(v - lowest, floor) for v in (q1, med, q3))
        ax.fill_between(grid, q1, q3, color=color, alpha=0.2, lw=0, step="post")
        ax.step(grid, med, where="post", color=color, ls=style, lw=1.5, label=label)
    return floor


def convergence(
    history: pd.DataFrame,
    by: Sequence[str],
    path: Path,
    colors: dict[str, Any] | None = None,
    benchmark: bool = False,
) -> Path:
    """``convergence_plot`` written to ``path``."""
    return save_figure(convergence_plot(history, by, colors, benchmark), path)


def convergence_plot(
    history: pd.DataFrame,
    by: Sequence[str],
    colors: dict[str, Any] | None = None,
    benchmark: bool = False,
) -> Figure:
    """Best score against evaluations: per group, the median across its runs (line, one
    colour and line style per group) and the inter-quartile range (band).

    A gait objective: the full run on a symmetric-log axis and, below it, every value's gap
    to the lowest value drawn on a log axis, where the end of the runs stays visible. A
    benchmark (``benchmark``): the score is the error f(x) - f_opt, on one log axis (errors of
    exactly 0, solved, leave the axis)."""
    fig = Figure(figsize=(8.0, 4.6 if benchmark else 7.0), layout="constrained")
    axes = [fig.add_subplot()] if benchmark else list(fig.subplots(2, 1))
    curves = _convergence_curves(history, by, colors)
    if not curves:
        _empty(axes[0], "no history rows")
        for ax in axes[1:]:
            ax.set_visible(False)
        return fig
    top = axes[0]
    _draw_quantiles(top, curves)
    everything = np.concatenate([np.concatenate([c[4], c[6]]) for c in curves])
    everything = everything[np.isfinite(everything)]
    if benchmark:
        top.set_yscale("log", nonpositive="mask")
        top.set_ylabel("error $f(x) - f_{opt}$ (log scale)")
        top.set_title("Error to the optimum across seeds: median and inter-quartile range")
    else:
        if everything.size and np.ptp(everything) > 0:
            top.set_yscale("symlog", linthresh=max(10.0, float(np.min(np.abs(everything)))))
            top.set_ylabel("best score (symlog)")
        else:
            top.set_ylabel("best score")
        top.set_title(
            "Best score across seeds: median and inter-quartile range (cf. paper Figs 5 / 15)"
        )
        lowest = float(everything.min()) if everything.size else 0.0
        bottom = axes[1]
        floor = _draw_quantiles(bottom, curves, lowest)
        title = f"gap to the lowest score drawn, {lowest:.2f}"
        gap_axis(bottom, floor, "best score - lowest (log scale)", title)
    top.legend(fontsize=8)
    for ax in axes:
        ax.grid(alpha=0.3)
        ax.set_xlabel("evaluations")
        ax.set_xlim(0, max(c[3][-1] for c in curves))
    return fig


def strategy_probabilities(history: pd.DataFrame, by: Sequence[str], path: Path) -> Path | None:
    """SaDE's p1..p4 per generation: median and IQR across seeds, one panel per group that
    recorded them (None, and no file, when no group did)."""
    p = [f"p{j}" for j in range(1, 5)]
    if not len(history) or not all(c in history for c in p):
        return None
    panels = [(v, f) for v, f in groups(history, by) if f[p].notna().any().any()]
    if not panels:
        return None
    fig = Figure(figsize=(7.5, 3.2 * len(panels)), layout="constrained")
    axes = np.atleast_1d(fig.subplots(len(panels), 1, squeeze=False)[:, 0])
    for ax, (values, frame) in zip(axes, panels, strict=True):
        for j, name in enumerate(STRATEGIES):
            grid, (q1, med, q3) = step_quantiles(_run_curves(frame, "generation", p[j]))
            ax.fill_between(grid, q1, q3, color=_color(j), alpha=0.2, lw=0)
            ax.plot(grid, med, color=_color(j), lw=1.5, label=f"strategy {j + 1}: {name}")
        ax.set_ylim(0, 1)
        ax.set_ylabel("probability $p_j$")
        ax.set_title(
            f"{group_label(values)}: median and IQR over {frame['key'].nunique()} "
            "runs (cf. paper Fig. 14)",
            fontsize=9,
        )
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7, loc="upper right")
    axes[-1].set_xlabel("generation")
    return save_figure(fig, path)


def score_boxes(
    runs: pd.DataFrame,
    by: Sequence[str],
    path: Path,
    colors: dict[str, Any] | None = None,
    benchmark: bool = False,
) -> Path:
    """``score_boxes_plot`` written to ``path``."""
    return save_figure(score_boxes_plot(runs, by, colors, benchmark), path)


def score_boxes_plot(
    runs: pd.DataFrame,
    by: Sequence[str],
    colors: dict[str, Any] | None = None,
    benchmark: bool = False,
) -> Figure:
    """Best score and f1 of each group's completed runs: box plots with the runs overlaid
    (filled dots feasible, hollow infeasible). Failed runs have no score; their count is in
    the tick label. A benchmark (``benchmark``) has no f1: one panel of the error
    f(x) - f_opt on a log axis."""
    panels = (
        [("score", "error $f(x) - f_{opt}$ (log scale)")]
        if benchmark
        else [("score", "best score (lower is better)"), ("f1", "f1 [m/s]")]
    )
    fig = Figure(
        figsize=(
            max(6.0, 1.4 * runs.groupby(list(by), dropna=False).ngroups + 2),
            3.75 * len(panels),
        ),
        layout="constrained",
    )
    axes = np.atleast_1d(fig.subplots(len(panels), 1, sharex=True, squeeze=False)[:, 0])
    parts = groups(runs, by)
    rng = np.random.default_rng(0)
    labels = []
    for ax, (column, title) in zip(axes, panels, strict=True):
        data = []
        for _, frame in parts:
            done = frame[frame["status"] == "complete"]
            data.append(done[column].dropna().to_numpy(float))
        ax.boxplot(
            data,
            positions=np.arange(len(data)),
            widths=0.5,
            showfliers=False,
            medianprops={"color": "k"},
        )
        for k, (values, frame) in enumerate(parts):
            color = _group_color(colors, values, k)
            done = frame[(frame["status"] == "complete") & frame[column].notna()]
            x = k + rng.uniform(-0.15, 0.15, len(done))
            ok = done["feasible"].to_numpy(bool)
            y = done[column].to_numpy(float)
            ax.scatter(x[ok], y[ok], s=18, color=color, zorder=3)
            ax.scatter(x[~ok], y[~ok], s=18, facecolors="none", edgecolors=color, zorder=3)
        pooled = np.concatenate(data) if data else np.empty(0)
        if benchmark:
            ax.set_yscale("log", nonpositive="mask")
        elif _needs_symlog(pooled):
            ax.set_yscale("symlog", linthresh=max(1e-3, float(np.median(np.abs(pooled))) / 10))
        ax.set_ylabel(title)
        ax.grid(alpha=0.3, axis="y")
    for values, frame in parts:
        failed = int((frame["status"] != "complete").sum())
        labels.append(
            group_label(values).replace(" / ", "\n") + (f"\n({failed} failed)" if failed else "")
        )
    axes[-1].set_xticks(np.arange(len(parts)), labels, fontsize=8)
    axes[0].set_title("Per-run results (filled: feasible, hollow: infeasible)")
    return fig


def ecdf_evaluations_to_feasible(
    runs: pd.DataFrame, by: Sequence[str], path: Path, colors: dict[str, Any] | None = None
) -> Path:
    """Per group, the fraction of its runs (all of them, failed ones included) that had
    found a feasible gait within x evaluations; the curve ends at the group's rate."""
    fig = Figure(figsize=(7.5, 4.5), layout="constrained")
    ax = fig.add_subplot()
    found_all = runs["evaluations_to_feasible"].dropna()
    if found_all.empty:
        _empty(ax, "no run found a feasible gait")
        return save_figure(fig, path)
    right = float(np.nanmax([runs["evaluations"].max(skipna=True), found_all.max()]))
    for k, (values, frame) in enumerate(groups(runs, by)):
        found = np.sort(frame["evaluations_to_feasible"].dropna().to_numpy(float))
        n = len(frame)
        x = np.concatenate([[0.0], found, [right]])
        y = np.concatenate([np.arange(found.size + 1) / n, [found.size / n]])
        ax.step(
            x,
            y,
            where="post",
            color=_group_color(colors, values, k),
            lw=1.6,
            label=f"{group_label(values)} ({found.size}/{n})",
        )
    ax.set_xlim(0, right)
    ax.set_ylim(0, 1.02)
    ax.set_xlabel("evaluations to the first feasible gait")
    ax.set_ylabel("fraction of runs")
    ax.set_title("ECDF of evaluations to the first feasible gait (denominator: all runs)")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8, loc="lower right")
    return save_figure(fig, path)


def analysis_figures(
    runs: pd.DataFrame, history: pd.DataFrame, by: Sequence[str], out_dir: Path
) -> list[Path]:
    """Every figure above into ``out_dir``; returns the written paths."""
    out_dir = Path(out_dir)
    colors = palette(runs, by)
    benchmark = is_benchmark(runs)
    written = [convergence(history, by, out_dir / "convergence.png", colors, benchmark)]
    strategies = strategy_probabilities(history, by, out_dir / "strategy_probabilities.png")
    if strategies is not None:
        written.append(strategies)
    written.append(score_boxes(runs, by, out_dir / "score_f1_boxes.png", colors, benchmark))
    written.append(
        ecdf_evaluations_to_feasible(runs, by, out_dir / "ecdf_evaluations_to_feasible.png", colors)
    )
    return written
