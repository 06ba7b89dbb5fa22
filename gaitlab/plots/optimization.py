"""Figures of an optimisation run, after the paper's Figs 5 / 15 (scores) and 14 (SaDE's
strategy probabilities).

Input is a frame with the columns of ``history.parquet`` (see ``gaitlab.records``). Figures
are pyplot-free ``matplotlib.figure.Figure`` objects drawn by Agg and written atomically.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd
from matplotlib.figure import Figure

from gaitlab.io import save_figure
from gaitlab.plots.common import gap_axis, gaps_to_lowest

STRATEGIES = (
    "1: rand/1 (eq. 27)",
    "2: rand/2 (eq. 28)",
    "3: current-to-best/2 (eq. 29)",
    "4: current-to-rand/2 (eq. 30)",
)
ZOOM_RATIO = 20.0
"""Draw the scores on a symmetric-log axis when their full range exceeds this many times the
range of the last three quarters of the run."""


MEAN_STYLE = {"color": "tab:blue", "lw": 1.4}
BEST_STYLE = {"color": "tab:red", "lw": 1.6}


def _score_lines(ax, history: pd.DataFrame) -> None:
    g = history["generation"].to_numpy()
    ax.plot(g, history["mean"], **MEAN_STYLE, label="mean score")
    ax.plot(g, history["best"], **BEST_STYLE, label="best score")
    if "best_feasible" in history and history["best_feasible"].notna().any():
        ax.plot(g, history["best_feasible"], color="k", ls=":", lw=1.4, label="best feasible score")
    ax.grid(alpha=0.3)
    ax.set_ylabel("score")


def convergence_plot(history: pd.DataFrame) -> Figure:
    """Fig. 5 / 15: the best and the mean score of the population against generation.

    Early scores of infeasible populations are orders of magnitude above the final ones, so
    the full run is drawn on a symmetric-log axis when its range calls for it, and below it
    every score's gap to the run's best score on a log axis (``gaps_to_lowest``), where the
    last generations' differences stay visible.
    """
    g = history["generation"].to_numpy()
    values = history[["best", "mean"]].to_numpy(dtype=float)
    finite = values[np.isfinite(values)]
    late = values[len(values) // 4 :]
    late = late[np.isfinite(late)]
    full_range = np.ptp(finite) if finite.size else 0.0
    late_range = np.ptp(late) if late.size else 0.0
    fig = Figure(figsize=(7.0, 6.5), layout="constrained")
    top, bottom = fig.subplots(2, 1, sharex=True)
    _score_lines(top, history)
    top.set_title("Average and best scores (cf. paper Fig. 5 / 15)")
    top.legend(fontsize=8)
    if late.size and full_range > ZOOM_RATIO * max(late_range, 1e-12):
        top.set_yscale("symlog", linthresh=10.0)
        top.set_ylabel("score (symlog)")
    best = float(finite.min()) if finite.size else 0.0
    gaps, floor = gaps_to_lowest(values, best)
    bottom.plot(g, gaps[:, 1], color=MEAN_STYLE["color"], lw=MEAN_STYLE["lw"])
    bottom.plot(g, gaps[:, 0], color=BEST_STYLE["color"], lw=BEST_STYLE["lw"])
    title = f"gap to the run's best score, {best:.2f}"
    gap_axis(bottom, floor, "score - run's best (log scale)", title)
    bottom.grid(alpha=0.3)
    bottom.set_xlim(g[0], g[-1] if len(g) > 1 else g[0] + 1)
    bottom.set_xlabel("generation")
    return fig


def convergence(history: pd.DataFrame, path: Path) -> Path:
    """Fig. 5 / 15: ``convergence_plot`` written to ``path``."""
    return save_figure(convergence_plot(history), path)


def strategy_probabilities(history: pd.DataFrame, path: Path) -> Path:
    """Fig. 14: the probability p_j of each of SaDE's mutation strategies per generation."""
    g = history["generation"].to_numpy()
    fig = Figure(figsize=(7.0, 4.2), layout="constrained")
    ax = fig.add_subplot()
    for j, label in enumerate(STRATEGIES, start=1):
        ax.plot(g, history[f"p{j}"], lw=1.5, label=f"strategy {label}")
    ax.set_ylim(0, 1)
    ax.set_xlim(g[0], g[-1] if len(g) > 1 else g[0] + 1)
    ax.set_xlabel("generation")
    ax.set_ylabel("probability $p_j$")
    ax.set_title("Probability of mutation strategy j being chosen (cf. paper Fig. 14)")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8, loc="upper right")
    return save_figure(fig, path)


def optimization_figures(history: pd.DataFrame, out_dir: Path, prefix: str = "") -> list[Path]:
    """Write ``{prefix}convergence.png`` and, for SaDE histories (p1..p4 not all null),
    ``{prefix}strategy_probabilities.png`` into ``out_dir``; returns the written paths."""
    out_dir = Path(out_dir)
    history = history.sort_values("generation").reset_index(drop=True)
    written = [convergence(history, out_dir / f"{prefix}convergence.png")]
    p = [f"p{j}" for j in range(1, 5)]
    if all(c in history for c in p) and history[p].notna().any().any():
        written.append(
            strategy_probabilities(history, out_dir / f"{prefix}strategy_probabilities.png")
        )
    return written
