"""Figure helpers shared by the gait, walk and analysis figures."""

from __future__ import annotations

import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure

LANDING_STYLE = {"color": "0.35", "ls": ":", "lw": 1.0}
FORWARD = "y"
"""The name of the forward axis in every figure: the paper's frame (y forward, z up), which
MuJoCo's world x is (``simulation.parquet``'s ``*_x`` columns)."""


def forward_label(what: str = "forward position", unit: str = "m") -> str:
    """An axis label along the walking direction, named as in the paper's frame."""
    return f"{what} {FORWARD} ({unit}, the paper's frame)"


def new_figure(width: float = 7.0, height: float = 4.2) -> Figure:
    """A pyplot-free figure (it never touches the user's pyplot backend)."""
    return Figure(figsize=(width, height), layout="constrained")


def legend_below(fig: Figure, ax, ncols: int = 4) -> None:
    """The axes' legend below the plot, outside it, so that no curve is hidden."""
    handles, labels = ax.get_legend_handles_labels()
    if handles:
        fig.legend(
            handles, labels, loc="outside lower center", ncols=ncols, fontsize=8, frameon=False
        )


def mark_landings(ax, times: np.ndarray, label: bool = True) -> None:
    """Dotted vertical lines at the landing instants."""
    for k, t in enumerate(times):
        ax.axvline(t, **LANDING_STYLE, label="landing" if label and k == 0 else None)


def support_polygon(ax, half_foot: float, safety_factor: float | None = None) -> None:
    """The support polygon +-half_foot (shaded) and, if given, S1's limit (eq. 15)."""
    ax.axhspan(
        -half_foot,
        half_foot,
        color="tab:green",
        alpha=0.12,
        label=f"support polygon $\\pm${half_foot:g} m",
    )
    for s in (-1, 1):
        ax.axhline(s * half_foot, color="tab:green", lw=1.0)
    if safety_factor:
        for s in (-1, 1):
            ax.axhline(
                s * (half_foot - safety_factor),
                color="tab:orange",
                ls="--",
                lw=0.9,
                label=f"S1 limit (safety factor {safety_factor:g} m)" if s > 0 else None,
            )


def zmp_figure(
    t: np.ndarray,
    zmp_y: np.ndarray,
    landings: np.ndarray,
    half_foot: float,
    safety_factor: float | None,
    label: str,
    title: str,
) -> Figure:
    """ZMP_y over time inside the support polygon, with the landings marked."""
    fig = new_figure()
    ax = fig.add_subplot()
    support_polygon(ax, half_foot, safety_factor)
    ax.plot(t, zmp_y, color="k", lw=1.4, label=label)
    mark_landings(ax, landings)
    bound = max(1.25 * half_foot, 1.1 * np.abs(zmp_y).max())
    ax.set_ylim(-bound, bound)
    ax.set_xlim(t[0], t[-1])
    ax.set_xlabel("time t (s)")
    ax.set_ylabel("$ZMP_y$ (m)")
    ax.set_title(title)
    ax.grid(alpha=0.3)
    legend_below(fig, ax, ncols=2)
    return fig


def gaps_to_lowest(values: np.ndarray, lowest: float) -> tuple[np.ndarray, float]:
    """``values - lowest`` for a log axis, and the axis' floor: a tenth of the smallest
    positive gap; gaps of 0 (the lowest value itself) are drawn at the floor, so that a curve
    reaching the lowest value runs along the axis' bottom edge instead of leaving it."""
    gaps = np.asarray(values, dtype=float) - lowest
    positive = gaps[np.isfinite(gaps) & (gaps > 0)]
    floor = float(positive.min()) / 10 if positive.size else 1.0
    return np.where(np.isfinite(gaps), np.maximum(gaps, floor), np.nan), floor


def gap_axis(ax: Axes, floor: float, ylabel: str, title: str) -> None:
    """A panel of gaps to the lowest score (``gaps_to_lowest``): a log axis from ``floor``."""
    ax.set_yscale("log")
    ax.set_ylim(bottom=floor)
    ax.set_ylabel(ylabel)
    ax.set_title(f"{title} (a gap of 0 runs along the bottom edge)", fontsize=9)
