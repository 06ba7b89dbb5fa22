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
from matplotlib.animation import PillowWriter
from matplotlib.figure import Figure

from gaitlab.generators.base import JOINTS, R_FACTORS
from gaitlab.io import save_figure, write_atomic
from gaitlab.mappers import PAPER_TABLE4
from gaitlab.plots.common import (
    LANDING_STYLE,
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
SIDE_COLOURS = {"right": "tab:red", "left": "tab:blue"}


def _landing_times(steps: pd.DataFrame) -> np.ndarray:
    return steps["end"].to_numpy(dtype=float)


# -- Table 4 ----------------------------------------------------------------------------------


def r_factors_figure(table: pd.DataFrame, path: Path, mapper: Any = None) -> Path:
    """R factors against the desired step length: this table, the paper's Table 4 and, if
    given, the fitted mapper's curves over the table's range."""

    fig = new_figure(7.0, 4.6)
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
        ax.plot(x[order], y[order], "o", color=colour, ms=6, label=f"{R_LABELS[name]} gaitlab")
        ax.plot(
            PAPER_TABLE4.step_lengths * 100,
            PAPER_TABLE4.R[:, j],
            "s",
            mfc="none",
            color=colour,
            ms=8,
            label=f"{R_LABELS[name]} paper",
        )
        if grid is not None:
            ax.plot(grid * 100, curves[:, j], "-", color=colour, lw=1.0, alpha=0.8)
    if grid is not None:
        ax.plot([], [], "-", color="0.3", lw=1.0, label=f"{getattr(mapper, 'name', 'mapper')} fit")
    ax.set_xlabel("desired step length (cm)")
    ax.set_ylabel("R factor")
    ax.set_title("R factors by desired step length (cf. paper Table 4)")
    ax.grid(alpha=0.3)
    legend_below(fig, ax, ncols=3)
    return save_figure(fig, path)


# -- one walk ---------------------------------------------------------------------------------


def achieved_steps_figure(walk: pd.DataFrame, steps: pd.DataFrame, path: Path) -> Path:
    """Figs 24 / 28: the swing foot's forward position over the walk, the commanded steps and
    the achieved ones at each landing, and the error per step."""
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
    )
    top.plot(ends, steps["achieved_step"] * 100, "x", color="tab:red", ms=7, label="achieved step")
    for k, (a, b) in enumerate(zip(steps["start"], steps["end"], strict=True)):
        cmd = steps["commanded_step"].iloc[k] * 100
        top.plot([a, b], [cmd, cmd], color="tab:blue", lw=0.8, alpha=0.5)
    mark_landings(top, ends)
    top.set_ylabel("forward position (cm)")
    top.set_title("Commanded and achieved step lengths (cf. paper Figs 24 / 28)")
    top.grid(alpha=0.3)
    error = (steps["achieved_step"] - steps["commanded_step"]).to_numpy() * 1000
    bottom.bar(ends, error, width=0.15, color="tab:red")
    bottom.axhline(0, color="0.4", lw=0.8)
    for s in (-1, 1):
        bottom.axhline(s * 1.0, color="tab:orange", ls="--", lw=0.8)
    bottom.set_ylabel("error (mm)")
    bottom.set_xlabel("time t (s)")
    bottom.set_ylim(-1.5, 1.5)
    bottom.grid(alpha=0.3)
    bottom.set_xlim(t[0], t[-1])
    legend_below(fig, top, ncols=2)
    return save_figure(fig, path)


def swing_height_figure(
    walk: pd.DataFrame,
    steps: pd.DataFrame,
    path: Path,
    lower_bounds: np.ndarray | None = None,
    upper: float = 0.02,
) -> Path:
    """Figs 25 / 29: swing-foot height over the walk, with each step's swing-height band
    (``lower_bounds`` per step, Table 3) and premature landings marked."""
    fig = new_figure()
    ax = fig.add_subplot()
    t = walk["t"].to_numpy()
    z = walk["swing_foot_z"].to_numpy() * 1000
    ax.plot(t, z, color="k", lw=1.3, label="swing foot height")
    ax.axhline(0.0, color="0.3", lw=0.8)
    if lower_bounds is not None:
        for k, (a, b) in enumerate(zip(steps["start"], steps["end"], strict=True)):
            lo = lower_bounds[k] * 1000
            ax.fill_between(
                [a, b],
                [lo, lo],
                [upper * 1000] * 2,
                color="tab:green",
                alpha=0.1,
                label="Table 3 band" if k == 0 else None,
                lw=0,
            )
    bad = steps.index[steps["premature_landing"].to_numpy(dtype=bool)]
    for n, k in enumerate(bad):
        a, b = steps.loc[k, "start"], steps.loc[k, "end"]
        ax.axvspan(a, b, color="tab:red", alpha=0.08, label="premature landing" if n == 0 else None)
    mark_landings(ax, _landing_times(steps))
    ax.set_xlim(t[0], t[-1])
    ax.set_ylim(min(-1.0, z.min() * 1.2), max(upper * 1000 * 1.05, z.max() * 1.1))
    ax.set_xlabel("time t (s)")
    ax.set_ylabel("height (mm)")
    ax.set_title("Swing-foot height over the walk (cf. paper Figs 25 / 29)")
    ax.grid(alpha=0.3)
    legend_below(fig, ax, ncols=4)
    return save_figure(fig, path)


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


class _GifWriter(PillowWriter):
    """PillowWriter that names the format, so it can write to a temporary file name."""

    def finish(self) -> None:
        self._frames[0].save(
            self.outfile,
            format="GIF",
            save_all=True,
            append_images=self._frames[1:],
            duration=int(1000 / self.fps),
            loop=0,
        )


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
    dpi: int = 80,
) -> Path:
    """An animated GIF of the stick figure walking, one frame every 1 / fps s of the walk
    (played in real time), drawn with matplotlib.animation's PillowWriter."""
    t = walk["t"].to_numpy()
    pos = walk_world_positions(walk, robot)
    dt = float(np.median(np.diff(t))) if len(t) > 1 else 1.0 / fps
    frames = np.arange(0, len(t), max(1, int(round(1.0 / (fps * dt)))))
    right = walk["support"].to_numpy() == "right"
    y_all = np.concatenate([v[:, 0] for v in pos.values()])
    xlim = (y_all.min() - half_foot - 0.01, y_all.max() + half_foot + 0.01)
    ylim = (-0.01, pos["trunk_top"][:, 1].max() + 0.02)
    # Size the figure to the scene (equal axes), about 4.5 inches on its longer side.
    aspect = (ylim[1] - ylim[0]) / (xlim[1] - xlim[0])
    width = 4.5 if aspect <= 1 else max(2.5, 4.5 / aspect)
    fig = Figure(figsize=(width, min(4.5, width * aspect) + 0.7))
    ax = fig.add_axes((0.12, 0.12, 0.84, 0.8))
    ax.set_xlim(*xlim)
    ax.set_ylim(*ylim)
    ax.set_aspect("equal")
    ax.axhline(0.0, color="0.5", lw=0.8)
    ax.set_xlabel("forward position y (m)", fontsize=8)
    ax.tick_params(labelsize=7)
    lines = {
        "support": ax.plot([], [], "-", lw=2.0)[0],
        "swing": ax.plot([], [], "-", lw=2.0)[0],
        "trunk": ax.plot([], [], "-", color="k", lw=3.0, solid_capstyle="round")[0],
        "support_foot": ax.plot([], [], "-", lw=2.0)[0],
        "swing_foot": ax.plot([], [], "-", lw=2.0)[0],
        "zmp": ax.plot([], [], "v", color="tab:purple", ms=5)[0],
    }
    title = ax.set_title("", fontsize=9)
    zmp_y = walk["zmp_world_y"].to_numpy(dtype=float) if "zmp_world_y" in walk else None

    def draw(k: int) -> None:
        sup_colour = SIDE_COLOURS["right" if right[k] else "left"]
        sw_colour = SIDE_COLOURS["left" if right[k] else "right"]
        for role, colour in (("support", sup_colour), ("swing", sw_colour)):
            chain = np.array(
                [
                    pos[f"{role}_sole"][k],
                    pos[f"{role}_ankle"][k],
                    pos[f"{role}_knee"][k],
                    pos["hip"][k],
                ]
            )
            lines[role].set_data(chain[:, 0], chain[:, 1])
            lines[role].set_color(colour)
            sole = pos[f"{role}_sole"][k]
            lines[f"{role}_foot"].set_data(
                [sole[0] - half_foot, sole[0] + half_foot], [sole[1], sole[1]]
            )
            lines[f"{role}_foot"].set_color(colour)
        trunk = np.array([pos["hip"][k], pos["trunk_top"][k]])
        lines["trunk"].set_data(trunk[:, 0], trunk[:, 1])
        if zmp_y is not None:
            lines["zmp"].set_data([zmp_y[k]], [0.0])
        step = int(walk["step"].iloc[k])
        title.set_text(
            f"t = {t[k]:.1f} s   step {step}: commanded "
            f"{walk['commanded_step'].iloc[k] * 100:.1f} cm"
        )

    def write(tmp: Path) -> None:
        writer = _GifWriter(fps=fps)
        with writer.saving(fig, str(tmp), dpi):
            for k in frames:
                draw(int(k))
                writer.grab_frame()

    return write_atomic(Path(path), write)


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
        written.append(walk_animation(walk, robot, out_dir / "walk.gif", half_foot=half_foot))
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
    for s in (-1, 1):
        err_ax.axhline(s, color="tab:orange", ls="--", lw=0.8)
    err_ax.set_ylabel("achieved - commanded (mm)")
    err_ax.set_title("Mappers over commanded step lengths (paper objective, Table 3 band)")
    h_ax.set_ylabel("max swing height (mm)")
    r_ax.set_ylabel("R factor")
    r_ax.set_xlabel("commanded step length (cm)")
    for ax in (err_ax, h_ax, r_ax):
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7, ncols=2)
    return save_figure(fig, path)
