"""Figures of a MuJoCo playback (task=simulate): CoP against the model's ZMP, the base's
trajectory, and an animated GIF of the simulated robot, from ``simulation.parquet``."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd
from matplotlib.figure import Figure
from matplotlib.lines import Line2D

from gaitlab.generators.base import JOINTS
from gaitlab.io import save_figure, write_atomic
from gaitlab.plots.common import legend_below, mark_landings, new_figure
from gaitlab.plots.walk import SIDE_COLOURS, _GifWriter
from gaitlab.robot import PlanarBiped


def cop_figure(frame: pd.DataFrame, landings: np.ndarray, path: Path) -> Path:
    """Simulated centre of pressure and the model's ZMP (world x), and their difference."""
    fig = new_figure(8.0, 5.6)
    top, bottom = fig.subplots(2, 1, sharex=True, height_ratios=(2, 1))
    t = frame["t"].to_numpy()
    cop = frame["cop_x"].to_numpy()
    zmp = frame["model_zmp_x"].to_numpy()
    top.plot(t, zmp, color="tab:purple", lw=1.4, label="model ZMP (eq. 1) on the simulated foot")
    top.plot(t, cop, color="tab:orange", lw=0.9, label="simulated centre of pressure")
    for side in ("right", "left"):
        top.plot(
            t,
            frame[f"sole_x_{side}"],
            color=SIDE_COLOURS[side],
            lw=0.7,
            ls="--",
            label=f"{side} sole (under the ankle)",
        )
    mark_landings(top, landings[landings <= t[-1]])
    top.set_ylabel("forward position x (m)")
    top.set_title("Centre of pressure in MuJoCo against the model's ZMP")
    bottom.plot(t, (cop - zmp) * 1000, color="k", lw=0.7)
    bottom.axhline(0, color="0.5", lw=0.6)
    bottom.set_ylabel("CoP - ZMP (mm)")
    bottom.set_xlabel("time t (s)")
    legend_below(fig, top, ncols=3)
    return save_figure(fig, path)


def base_figure(frame: pd.DataFrame, landings: np.ndarray, path: Path) -> Path:
    """Forward position, height and pitch of the trunk (the base) over time."""
    fig = new_figure(8.0, 6.0)
    axes = fig.subplots(3, 1, sharex=True)
    t = frame["t"].to_numpy()
    for ax, (col, label) in zip(
        axes,
        (
            ("base_x", "hip forward x (m)"),
            ("base_z", "hip height z (m)"),
            ("base_pitch", "trunk pitch (rad)"),
        ),
        strict=True,
    ):
        ax.plot(t, frame[col], color="k", lw=1.0, label=label.split(" (")[0])
        ax.set_ylabel(label)
        mark_landings(ax, landings[landings <= t[-1]], label=ax is axes[0])
    axes[0].set_title("Base trajectory in MuJoCo")
    axes[-1].set_xlabel("time t (s)")
    legend_below(fig, axes[0], ncols=2)
    return save_figure(fig, path)


def stick_points(frame: pd.DataFrame, robot: PlanarBiped, hip_height: float) -> dict:
    """World (x, z) of the trunk top, hip and each leg's knee, ankle and sole ends, (S, 2)."""
    pitch = frame["base_pitch"].to_numpy()
    hip = np.stack([frame["base_x"].to_numpy(), frame["base_z"].to_numpy() + hip_height], -1)

    def unit(psi):
        return np.stack([np.sin(psi), np.cos(psi)], -1)

    top = robot.segment_length("pelvis") + robot.trunk_length
    out = {"hip": hip, "trunk_top": hip + top * unit(pitch)}
    for side, (h, k, a) in (("right", JOINTS[:3]), ("left", JOINTS[3:])):
        thigh = pitch + frame[f"q_{h}"].to_numpy()
        shank = thigh + frame[f"q_{k}"].to_numpy()
        foot = shank + frame[f"q_{a}"].to_numpy()
        knee = hip - robot.segment_length("thigh") * unit(thigh)
        ankle = knee - robot.segment_length("shank") * unit(shank)
        sole = ankle - robot.ankle_height * unit(foot)
        along = np.stack([np.cos(foot), -np.sin(foot)], -1)
        out[side] = (knee, ankle, sole, along)
    return out


def simulation_animation(
    frame: pd.DataFrame,
    robot: PlanarBiped,
    path: Path,
    hip_height: float,
    foot_length: float = 0.122,
    fps: float = 10.0,
    width_px: int = 960,
) -> Path:
    """An animated GIF of the simulated robot (one frame every 1 / fps s, played in real
    time), with the centre of pressure and the model's ZMP on the floor."""
    t = frame["t"].to_numpy()
    pts = stick_points(frame, robot, hip_height)
    dt = float(np.median(np.diff(t))) if len(t) > 1 else 1.0 / fps
    frames = np.arange(0, len(t), max(1, int(round(1.0 / (fps * dt)))))
    xs = np.concatenate([pts["hip"][:, 0], pts["right"][2][:, 0], pts["left"][2][:, 0]])
    lo, hi = np.nanmin(xs) - foot_length, np.nanmax(xs) + foot_length
    pad = max(0.0, 0.75 - (hi - lo)) / 2  # at least 0.75 m wide, so the figure stays wide
    xlim = (lo - pad, hi + pad)
    ylim = (-0.02, float(np.nanmax(pts["trunk_top"][:, 1])) + 0.03)
    dpi = 80
    width = width_px / dpi
    aspect = (ylim[1] - ylim[0]) / (xlim[1] - xlim[0])
    fig = Figure(figsize=(width, max(3.0, width * aspect + 0.9)), layout="constrained")
    ax = fig.add_subplot()
    ax.set_xlim(*xlim)
    ax.set_ylim(*ylim)
    ax.set_aspect("equal")
    ax.axhline(0.0, color="0.4", lw=1.0)
    ax.set_xlabel("forward position x (m)")
    ax.set_ylabel("height z (m)")
    lines = {
        side: ax.plot([], [], "-o", color=SIDE_COLOURS[side], lw=2.2, ms=3)[0]
        for side in ("right", "left")
    }
    feet = {side: ax.plot([], [], "-", color=SIDE_COLOURS[side], lw=3.5)[0] for side in lines}
    trunk = ax.plot([], [], "-", color="k", lw=4.0, solid_capstyle="round")[0]
    cop = ax.plot([], [], "^", color="tab:orange", ms=9)[0]
    zmp = ax.plot([], [], "v", color="tab:purple", ms=9)[0]
    ax.legend(
        handles=[
            Line2D([], [], color=SIDE_COLOURS["right"], lw=2.2, label="right leg"),
            Line2D([], [], color=SIDE_COLOURS["left"], lw=2.2, label="left leg"),
            Line2D([], [], color="k", lw=4.0, label="trunk"),
            Line2D([], [], marker="^", ls="", color="tab:orange", label="simulated CoP"),
            Line2D([], [], marker="v", ls="", color="tab:purple", label="model ZMP"),
        ],
        loc="upper right",
        ncols=5,
        fontsize=9,
    )
    title = ax.set_title("")
    cop_x, zmp_x = frame["cop_x"].to_numpy(), frame["model_zmp_x"].to_numpy()
    half = 0.5 * foot_length

    def draw(k: int) -> None:
        hip = pts["hip"][k]
        for side in ("right", "left"):
            knee, ankle, sole, along = (v[k] for v in pts[side])
            chain = np.array([hip, knee, ankle, sole])
            lines[side].set_data(chain[:, 0], chain[:, 1])
            ends = np.array([sole - half * along, sole + half * along])
            feet[side].set_data(ends[:, 0], ends[:, 1])
        trunk.set_data([hip[0], pts["trunk_top"][k][0]], [hip[1], pts["trunk_top"][k][1]])
        cop.set_data(
            [cop_x[k]] if np.isfinite(cop_x[k]) else [], [0.0] if np.isfinite(cop_x[k]) else []
        )
        zmp.set_data([zmp_x[k]], [0.0])
        title.set_text(f"MuJoCo playback   t = {t[k]:.1f} s   hip x = {hip[0]:.3f} m")

    def write(tmp: Path) -> None:
        writer = _GifWriter(fps=fps)
        with writer.saving(fig, str(tmp), dpi):
            for k in frames:
                draw(int(k))
                writer.grab_frame()

    return write_atomic(Path(path), write)


def simulation_figures(
    frame: pd.DataFrame,
    landings: np.ndarray,
    robot: PlanarBiped,
    out_dir: Path,
    hip_height: float,
    foot_length: float,
    animation: bool,
) -> list[Path]:
    """simulation_cop.png, simulation_base.png and, if ``animation``, simulation.gif."""
    written = [
        cop_figure(frame, landings, out_dir / "simulation_cop.png"),
        base_figure(frame, landings, out_dir / "simulation_base.png"),
    ]
    if animation:
        written.append(
            simulation_animation(frame, robot, out_dir / "simulation.gif", hip_height, foot_length)
        )
    return written
