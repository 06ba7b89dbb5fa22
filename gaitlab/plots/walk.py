"""Figures of Section 5 and 6.6-6.7: R factors by step length, walks and mapper comparisons.

* ``r_factors_figure`` -- Table 4 as found (and the paper's), with the fitted mapper's curves;
* ``achieved_steps_figure`` (Figs 24 / 28), ``swing_height_figure`` (Figs 25 / 29) and
  ``zmp_walk_figure`` (Fig 26) of one walk (``walk.parquet`` and ``walk_steps.parquet``);
* ``zmp_step_changes_figure`` (Fig 27): ZMP_y when the step changes from rest to 1..5 cm;
* ``walk_animation``: an animated GIF of the stick figure walking;
* ``mapper_comparison_figure``: ``mappers.parquet`` of task=mappers.

Figures are pyplot-free ``matplotlib.figure.Figure`` objects drawn by Agg; every file is
written atomically (``gaitlab.io.save_figure`` / ``write_atomic``).
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
from matplotlib.figure import Figure
from matplotlib.lines import Line2D

from gaitlab.generators.base import JOINTS, R_FACTORS
from gaitlab.io import save_figure
from gaitlab.mappers import PAPER_TABLE4
from gaitlab.plots.animation import stick_animation
from gaitlab.plots.common import (
    LANDING_STYLE,
    forward_label,
    legend_below,
    mark_landings,
    new_figure,
    support_polygon,
    zmp_figure,
)
from gaitlab.robot import PlanarBiped
from gaitlab.walking import world_link_positions

R_LABELS = {
    "hs_support": "$R_{hs,support}$",
    "ks_support": "$R_{ks,support}$",
    "hs_swing": "$R_{hs,swing}$",
    "ks_swing": "$R_{ks,swing}$",
}
R_COLOURS = dict(zip(R_FACTORS, ("tab:blue", "tab:orange", "tab:green", "tab:red"), strict=True))


def _landing_times(steps: pd.DataFrame) -> np.ndarray:
    return steps["end"].to_numpy(dtype=float)


# -- Table 4 ----------------------------------------------------------------------------------


def r_factors_plot(table: pd.DataFrame, mapper: Any = None) -> Figure:
    """R factors against the desired step length: this table (filled circles), the paper's
    Table 4 (open squares) and, if given, the fitted mapper's curves over the table's range.

    Two legends on the right: one colour per R factor (Table 4's column order), then one
    marker per source."""

    fig = new_figure(7.5, 4.4)
    ax = fig.add_subplot()
    x = table["desired_step_length"].to_numpy(dtype=float) * 100
    order = np.argsort(x)
    grid = None
    if mapper is not None:
        lo, hi = mapper.step_length_min_, mapper.step_length_max_
        grid = np.linspace(lo, hi, 201)
        curves = mapper.predict(grid)
    for j, name in enumerate(R_FACTORS):
        colour = R_COLOURS[name]
        y = table[f"R_{name}"].to_numpy(dtype=float)
        ax.plot(x[order], y[order], "o", color=colour, ms=6)
        ax.plot(
            PAPER_TABLE4.step_lengths * 100,
            PAPER_TABLE4.R[:, j],
            "s",
            mfc="none",
            ms=8,
            color=colour,
        )
        if grid is not None:
            ax.plot(grid * 100, curves[:, j], "-", color=colour, lw=1.0, alpha=0.8)
            low = int(np.argmin(curves[:, j]))
            if curves[low, j] < -1e-3:  # a negative R mirrors the joint's swing (mappers.fis)
                ax.annotate(
                    f"{curves[low, j]:.3f} at {grid[low] * 100:.2f} cm",
                    (grid[low] * 100, curves[low, j]),
                    xytext=(12, -4),
                    textcoords="offset points",
                    fontsize=7,
                    color=colour,
                    arrowprops={"arrowstyle": "-", "color": colour, "lw": 0.6},
                )
    factors = [Line2D([], [], color=R_COLOURS[n], lw=2, label=R_LABELS[n]) for n in R_FACTORS]
    sources = [
        Line2D([], [], color="0.3", marker="o", ls="none", ms=6, label="gaitlab"),
        Line2D([], [], color="0.3", marker="s", mfc="none", ls="none", ms=8, label="paper Table 4"),
    ]
    if grid is not None:
        name = getattr(mapper, "name", "mapper")
        sources.append(Line2D([], [], color="0.3", lw=1.0, label=f"{name} fit"))
    fig.legend(
        handles=factors,
        loc="outside right upper",
        fontsize=8,
        title="R factor",
        title_fontsize=8,
        frameon=False,
    )
    fig.legend(
        handles=sources,
        loc="outside right lower",
        fontsize=8,
        title="source",
        title_fontsize=8,
        frameon=False,
    )
    ax.axhline(0.0, color="0.5", lw=0.8)
    ax.set_xlabel("desired step length (cm)")
    ax.set_ylabel("R factor")
    ax.set_title("R factors by desired step length (cf. paper Table 4)")
    ax.grid(alpha=0.3)
    return fig


def r_factors_figure(table: pd.DataFrame, path: Path, mapper: Any = None) -> Path:
    """``r_factors_plot`` written to ``path``."""
    return save_figure(r_factors_plot(table, mapper), path)


# -- one walk ---------------------------------------------------------------------------------


def achieved_steps_plot(walk: pd.DataFrame, steps: pd.DataFrame) -> Figure:
    """Figs 24 / 28: the swing foot's forward position over the walk, the commanded steps and
    the achieved ones at each landing, and the error per step on a scale fitted to the errors
    (S6's 1 mm tolerance drawn when it is in range, else named in the panel)."""
    fig = new_figure(7.5, 5.2)
    top, bottom = fig.subplots(2, 1, height_ratios=(2.2, 1), sharex=True)
    t = walk["t"].to_numpy()
    top.plot(
        t,
        walk["swing_foot_y"].to_numpy() * 100,
        color="k",
        lw=1.2,
        label="swing foot y (from the support sole)",
    )
    ends = _landing_times(steps)
    top.plot(
        ends,
        steps["commanded_step"] * 100,
        "o",
        mfc="none",
        color="tab:blue",
        ms=8,
        label="commanded step",
        clip_on=False,
    )
    top.plot(
        ends,
        steps["achieved_step"] * 100,
        "x",
        color="tab:red",
        ms=7,
        label="achieved step",
        clip_on=False,
    )
    for k, (a, b) in enumerate(zip(steps["start"], steps["end"], strict=True)):
        cmd = steps["commanded_step"].iloc[k] * 100
        top.plot([a, b], [cmd, cmd], color="tab:blue", lw=0.8, alpha=0.5)
    mark_landings(top, ends)
    top.set_ylabel(forward_label(unit="cm"))
    top.set_title("Commanded and achieved step lengths (cf. paper Figs 24 / 28)")
    top.grid(alpha=0.3)
    error = (steps["achieved_step"] - steps["commanded_step"]).to_numpy() * 1000
    bottom.vlines(ends, 0, error, color="tab:red", lw=1.5)
    bottom.plot(
        ends, error, "o", color="tab:red", ms=5, clip_on=False, label="achieved - commanded"
    )
    bottom.axhline(0, color="0.4", lw=0.8)
    bound = max(1.3 * float(np.abs(error).max(initial=0.0)), 0.005)
    tolerance = 1.0  # mm: S6 and S9's landing tolerance
    if bound >= tolerance:
        for s in (-1, 1):
            bottom.axhline(s * tolerance, color="tab:orange", ls="--", lw=0.8)
    else:
        bottom.set_title(
            f"error per step: largest {np.abs(error).max():.3f} mm "
            f"(S6's +-{tolerance:g} mm tolerance is off this scale)",
            fontsize=8,
        )
    bottom.set_ylim(-bound, bound)
    bottom.set_ylabel("error (mm)")
    bottom.set_xlabel("time t (s)")
    bottom.grid(alpha=0.3)
    pad = 0.02 * (t[-1] - t[0])
    bottom.set_xlim(t[0], max(t[-1], ends.max(initial=t[-1])) + pad)
    legend_below(fig, top, ncols=2)
    return fig


def achieved_steps_figure(walk: pd.DataFrame, steps: pd.DataFrame, path: Path) -> Path:
    """Figs 24 / 28: ``achieved_steps_plot`` written to ``path``."""
    return save_figure(achieved_steps_plot(walk, steps), path)


def swing_height_plot(
    walk: pd.DataFrame,
    steps: pd.DataFrame,
    lower_bounds: np.ndarray | None = None,
    upper: float = 0.02,
) -> Figure:
    """Figs 25 / 29: swing-foot height over the walk, with each step's swing-height band
    (``lower_bounds`` per step, Table 3: a green fill between its lower bound, solid, and
    ``upper``, dashed) and each premature landing as a red cross where the swing sole comes
    lowest before its landing, over a red hatch across that step."""
    fig = new_figure()
    ax = fig.add_subplot()
    t = walk["t"].to_numpy()
    z = walk["swing_foot_z"].to_numpy() * 1000
    ax.plot(t, z, color="k", lw=1.3, label="swing foot height")
    ax.axhline(0.0, color="0.3", lw=0.8)
    if lower_bounds is not None:
        for k, (a, b) in enumerate(zip(steps["start"], steps["end"], strict=True)):
            lo = lower_bounds[k] * 1000
            if not np.isfinite(lo):
                continue
            first = k == 0
            ax.fill_between(
                [a, b],
                [lo, lo],
                [upper * 1000] * 2,
                color="tab:green",
                alpha=0.1,
                lw=0,
                label="Table 3 band" if first else None,
            )
            ax.plot(
                [a, b],
                [lo, lo],
                color="tab:green",
                lw=1.2,
                label="Table 3 lower bound" if first else None,
            )
            ax.plot(
                [a, b],
                [upper * 1000] * 2,
                color="tab:green",
                lw=1.0,
                ls="--",
                label="upper bound" if first else None,
            )
    step_of = walk["step"].to_numpy()
    bad = steps.index[steps["premature_landing"].to_numpy(dtype=bool)]
    for n, k in enumerate(bad):
        a, b = steps.loc[k, "start"], steps.loc[k, "end"]
        ax.axvspan(
            a,
            b,
            facecolor="none",
            edgecolor="tab:red",
            hatch="//",
            lw=0,
            alpha=0.5,
            label="step with a premature landing" if n == 0 else None,
        )
        inside = np.flatnonzero((step_of == steps.loc[k, "step"]) & (t < b))
        if inside.size:
            j = inside[np.argmin(z[inside])]
            ax.plot(
                t[j],
                z[j],
                "X",
                color="tab:red",
                ms=8,
                mec="k",
                mew=0.5,
                zorder=5,
                label="lowest point before landing" if n == 0 else None,
            )
    mark_landings(ax, _landing_times(steps))
    ax.set_xlim(t[0], t[-1])
    ax.set_ylim(min(-1.0, z.min() * 1.2), max(upper * 1000 * 1.05, z.max() * 1.1))
    ax.set_xlabel("time t (s)")
    ax.set_ylabel("height (mm)")
    ax.set_title("Swing-foot height over the walk (cf. paper Figs 25 / 29)")
    ax.grid(alpha=0.3)
    legend_below(fig, ax, ncols=3)
    return fig


def swing_height_figure(
    walk: pd.DataFrame,
    steps: pd.DataFrame,
    path: Path,
    lower_bounds: np.ndarray | None = None,
    upper: float = 0.02,
) -> Path:
    """Figs 25 / 29: ``swing_height_plot`` written to ``path``."""
    return save_figure(swing_height_plot(walk, steps, lower_bounds, upper), path)


def zmp_walk_figure(
    walk: pd.DataFrame,
    steps: pd.DataFrame,
    path: Path,
    half_foot: float = 0.061,
    safety_factor: float | None = None,
) -> Path:
    """Fig 26: ZMP_y from the support foot's centre over the walk, in the support polygon."""
    t = walk["t"].to_numpy()
    y = walk["zmp_y"].to_numpy()
    fig = zmp_figure(
        t,
        y,
        _landing_times(steps),
        half_foot,
        safety_factor,
        f"$ZMP_y$ (max |ZMP| {np.abs(y).max():.4f} m)",
        "ZMP$_y$ over the walk (cf. paper Fig. 26)",
    )
    return save_figure(fig, path)


def zmp_step_changes_figure(
    walks: Mapping[str, pd.DataFrame],
    path: Path,
    half_foot: float = 0.061,
    change_time: float = 0.7,
) -> Path:
    """Fig 27: ZMP_y of walks from rest whose step changes at ``change_time`` (t2), one curve
    per walk (``walks`` maps a label such as "0 -> 5 cm" to a walk.parquet frame)."""
    fig = new_figure()
    ax = fig.add_subplot()
    support_polygon(ax, half_foot)
    peak = 0.0
    cmap = [f"C{k}" for k in range(10)]
    for k, (label, walk) in enumerate(walks.items()):
        y = walk["zmp_y"].to_numpy()
        peak = max(peak, float(np.abs(y).max()))
        ax.plot(
            walk["t"],
            y,
            color=cmap[k % 10],
            lw=1.2,
            label=f"{label} (max |ZMP| {np.abs(y).max():.4f} m)",
        )
    ax.axvline(change_time, **LANDING_STYLE, label=f"step change at t2 = {change_time:g} s")
    bound = max(1.25 * half_foot, 1.1 * peak)
    ax.set_ylim(-bound, bound)
    ax.set_xlabel("time t (s)")
    ax.set_ylabel("$ZMP_y$ (m)")
    ax.set_title("ZMP$_y$ when the step changes from rest (cf. paper Fig. 27)")
    ax.grid(alpha=0.3)
    legend_below(fig, ax, ncols=2)
    return save_figure(fig, path)


# -- the animation ----------------------------------------------------------------------------


def walk_world_positions(walk: pd.DataFrame, robot: PlanarBiped) -> dict[str, np.ndarray]:
    """World joint positions (T, 2) of the walk: support/swing chains, hip and trunk top."""

    theta = np.stack([walk[f"theta_{j}"].to_numpy(dtype=float) for j in JOINTS])
    return world_link_positions(
        robot,
        theta,
        walk["support"].to_numpy() == "right",
        walk["support_foot_world_y"].to_numpy(dtype=float),
    )


def walk_animation(
    walk: pd.DataFrame,
    robot: PlanarBiped,
    path: Path,
    fps: float = 10.0,
    half_foot: float = 0.061,
) -> Figure:
    """An animated GIF of the stick figure walking, one frame every 1 / fps s of the walk
    (played in real time); see ``gaitlab.plots.animation.stick_animation``."""
    t = walk["t"].to_numpy()
    step = walk["step"].to_numpy()
    commanded = walk["commanded_step"].to_numpy()
    zmp_y = walk["zmp_world_y"].to_numpy(dtype=float) if "zmp_world_y" in walk else None

    def caption(k: int) -> str:
        return f"walk: t = {t[k]:.1f} s, step {int(step[k])} commanded {commanded[k] * 100:.1f} cm"

    return stick_animation(
        walk_world_positions(walk, robot),
        walk["support"].to_numpy() == "right",
        t,
        path,
        caption,
        zmp_world_y=zmp_y,
        half_foot=half_foot,
        fps=fps,
    )


def walk_figures(
    walk: pd.DataFrame,
    steps: pd.DataFrame,
    robot: PlanarBiped,
    out_dir: Path,
    half_foot: float = 0.061,
    safety_factor: float | None = None,
    lower_bounds: np.ndarray | None = None,
    animation: bool = True,
) -> list[Path]:
    """Write the walk's figures: ``walk_steps.png`` (Figs 24/28), ``walk_swing_height.png``
    (25/29), ``walk_zmp.png`` (26) and, if ``animation``, ``walk.gif``."""
    out_dir = Path(out_dir)
    written = [
        achieved_steps_figure(walk, steps, out_dir / "walk_steps.png"),
        swing_height_figure(walk, steps, out_dir / "walk_swing_height.png", lower_bounds),
        zmp_walk_figure(walk, steps, out_dir / "walk_zmp.png", half_foot, safety_factor),
    ]
    if animation:
        walk_animation(walk, robot, out_dir / "walk.gif", half_foot=half_foot)
        written.append(out_dir / "walk.gif")
    return written


# -- task=mappers -----------------------------------------------------------------------------


def mapper_comparison_figure(frame: pd.DataFrame, path: Path, upper: float = 0.02) -> Path:
    """Step error, maximum swing height (with Table 3's band) and R factors by commanded step,
    one line style per mapper (``mappers.parquet``)."""
    fig = new_figure(7.5, 8.0)
    err_ax, h_ax, r_ax = fig.subplots(3, 1, sharex=True)
    styles = ["-", "--", ":", "-."]
    for k, (name, group) in enumerate(frame.groupby("mapper", sort=False)):
        ls = styles[k % len(styles)]
        x = group["commanded_step"].to_numpy() * 100
        err_ax.plot(x, group["step_error"] * 1000, ls, color=f"C{k}", label=name)
        h_ax.plot(x, group["max_swing_height"] * 1000, ls, color=f"C{k}", label=name)
        bad = ~group["feasible"].to_numpy(dtype=bool)
        h_ax.plot(
            x[bad],
            group["max_swing_height"].to_numpy()[bad] * 1000,
            "x",
            color=f"C{k}",
            ms=5,
            label=f"{name}: infeasible",
        )
        for name_r in R_FACTORS:
            r_ax.plot(
                x,
                group[f"R_{name_r}"],
                ls,
                color=R_COLOURS[name_r],
                label=f"{R_LABELS[name_r]}" if k == 0 else None,
            )
    for k, name in enumerate(frame["mapper"].unique()):
        r_ax.plot([], [], styles[k % len(styles)], color="0.3", label=name)
    first = frame[frame["mapper"] == frame["mapper"].iloc[0]]
    x = first["commanded_step"].to_numpy() * 100
    h_ax.fill_between(
        x,
        first["swing_height_lower"] * 1000,
        upper * 1000,
        color="tab:green",
        alpha=0.12,
        label="Table 3 band",
    )
    err_ax.axhline(0, color="0.4", lw=0.8)
    r_ax.axhline(0, color="0.4", lw=0.8)  # R < 0 mirrors a joint's swing (gaitlab.mappers.fis)
    largest = float(np.abs(frame["step_error"]).max()) * 1000
    if largest >= 0.75:  # S6's 1 mm tolerance is drawn when the errors come near it
        for s in (-1, 1):
            err_ax.axhline(s, color="tab:orange", ls="--", lw=0.8)
    else:
        err_ax.set_ylim(-1.3 * max(largest, 0.004), 1.3 * max(largest, 0.004))
    err_ax.set_ylabel("achieved - commanded (mm)")
    err_ax.set_title(
        "Mappers over commanded step lengths (paper objective, Table 3 band)\n"
        f"largest step error {largest:.3f} mm (S6 tolerance 1 mm)"
    )
    h_ax.set_ylabel("max swing height (mm)")
    r_ax.set_ylabel("R factor")
    r_ax.set_xlabel("commanded step length (cm)")
    for ax in (err_ax, h_ax):
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7, ncols=2)
    # Legend rows: (hs_support, ks_support), (hs_swing, ks_swing), (mapper styles...).
    handles, labels = r_ax.get_legend_handles_labels()
    order = [0, 2, *range(4, len(handles), 2), 1, 3, *range(5, len(handles), 2)]
    r_ax.grid(alpha=0.3)
    r_ax.legend([handles[k] for k in order], [labels[k] for k in order], fontsize=7, ncols=2)
    return save_figure(fig, path)
