"""Figures of a MuJoCo playback (task=simulate): CoP against the model's ZMP, the base's
trajectory, and an animated GIF of the simulated robot (drawn like gait.gif and walk.gif),
from ``simulation.parquet``."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd
from matplotlib.figure import Figure

from gaitlab.generators.base import JOINTS
from gaitlab.io import save_figure
from gaitlab.plots.animation import SIDE_COLOURS, stick_animation
from gaitlab.plots.common import FORWARD, forward_label, legend_below, mark_landings, new_figure
from gaitlab.robot import PlanarBiped

#: The CoP figure's two curves, which mostly coincide: the simulated CoP a broad pale line,
#: the model's ZMP a thin dashed line over it.
COP_STYLE = {"color": "tab:orange", "lw": 3.0, "alpha": 0.6, "zorder": 2}
MODEL_ZMP_STYLE = {"color": "indigo", "lw": 1.0, "ls": (0, (4, 2)), "zorder": 3}


def cop_plot(frame: pd.DataFrame, landings: np.ndarray) -> Figure:
    """Simulated centre of pressure and the model's ZMP along the walking direction (the
    paper's y, MuJoCo's x), and their difference."""
    fig = new_figure(8.0, 5.6)
    top, bottom = fig.subplots(2, 1, sharex=True, height_ratios=(2, 1))
    t = frame["t"].to_numpy()
    cop = frame["cop_x"].to_numpy()
    zmp = frame["model_zmp_x"].to_numpy()
    top.plot(t, cop, **COP_STYLE, label="simulated centre of pressure")
    top.plot(t, zmp, **MODEL_ZMP_STYLE, label="model ZMP (eq. 1) on the simulated foot")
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
    top.set_ylabel(forward_label())
    top.set_title("Centre of pressure in MuJoCo against the model's ZMP")
    bottom.plot(t, (cop - zmp) * 1000, color="k", lw=0.7)
    bottom.axhline(0, color="0.5", lw=0.6)
    bottom.set_ylabel("CoP - ZMP (mm)")
    bottom.set_xlabel("time t (s)")
    legend_below(fig, top, ncols=3)
    return fig


def cop_figure(frame: pd.DataFrame, landings: np.ndarray, path: Path) -> Path:
    """``cop_plot`` written to ``path``."""
    return save_figure(cop_plot(frame, landings), path)


def base_plot(frame: pd.DataFrame, landings: np.ndarray, hip_height: float) -> Figure:
    """The hip's forward position, its height above the floor (``base_z`` plus the MJCF's
    ``hip_height``) and the trunk's pitch over time, one panel each, landings dotted."""
    fig = new_figure(8.0, 7.0)
    axes = fig.subplots(3, 1, sharex=True)
    t = frame["t"].to_numpy()
    panels = (
        (frame["base_x"].to_numpy(), forward_label("hip")),
        (frame["base_z"].to_numpy() + hip_height, "hip height z (m)"),
        (frame["base_pitch"].to_numpy(), "trunk pitch (rad)"),
    )
    for ax, (values, label) in zip(axes, panels, strict=True):
        ax.plot(t, values, color="k", lw=1.0)
        ax.set_ylabel(label, fontsize=9)
        mark_landings(ax, landings[landings <= t[-1]], label=ax is axes[0])
        ax.grid(alpha=0.3)
    axes[0].set_title("Base trajectory in MuJoCo")
    axes[-1].set_xlabel("time t (s)")
    legend_below(fig, axes[0], ncols=1)
    return fig


def base_figure(frame: pd.DataFrame, landings: np.ndarray, path: Path, hip_height: float) -> Path:
    """``base_plot`` written to ``path``."""
    return save_figure(base_plot(frame, landings, hip_height), path)


def stick_positions(frame: pd.DataFrame, robot: PlanarBiped, hip_height: float) -> dict:
    """World (x, z) joint positions (S, 2) of the simulated robot keyed as
    ``PlanarBiped.link_positions`` (support_/swing_ sole, ankle, knee; hip; trunk_top), the
    support leg being the model's (``frame['support']``)."""
    pitch = frame["base_pitch"].to_numpy()
    hip = np.stack([frame["base_x"].to_numpy(), frame["base_z"].to_numpy() + hip_height], -1)

    def unit(psi: np.ndarray) -> np.ndarray:
        return np.stack([np.sin(psi), np.cos(psi)], -1)

    top = robot.segment_length("pelvis") + robot.trunk_length
    legs = {}
    for side, (h, k, a) in (("right", JOINTS[:3]), ("left", JOINTS[3:])):
        thigh = pitch + frame[f"q_{h}"].to_numpy()
        shank = thigh + frame[f"q_{k}"].to_numpy()
        foot = shank + frame[f"q_{a}"].to_numpy()
        knee = hip - robot.segment_length("thigh") * unit(thigh)
        ankle = knee - robot.segment_length("shank") * unit(shank)
        legs[side] = {"knee": knee, "ankle": ankle, "sole": ankle - robot.ankle_height * unit(foot)}
    right = (frame["support"].to_numpy() == "right")[:, None]
    pos = {"hip": hip, "trunk_top": hip + top * unit(pitch)}
    for joint in ("knee", "ankle", "sole"):
        pos[f"support_{joint}"] = np.where(right, legs["right"][joint], legs["left"][joint])
        pos[f"swing_{joint}"] = np.where(right, legs["left"][joint], legs["right"][joint])
    return pos


def simulation_animation(
    frame: pd.DataFrame,
    robot: PlanarBiped,
    path: Path,
    hip_height: float,
    foot_length: float = 0.122,
    fps: float = 10.0,
) -> Figure:
    """An animated GIF of the simulated robot (``gaitlab.plots.animation.stick_animation``,
    played in real time) with the model's ZMP on the floor; returns the (closed) figure."""
    t = frame["t"].to_numpy()
    x = frame["base_x"].to_numpy()
    return stick_animation(
        stick_positions(frame, robot, hip_height),
        frame["support"].to_numpy() == "right",
        t,
        Path(path),
        lambda k: f"MuJoCo playback   t = {t[k]:.1f} s   hip {FORWARD} = {x[k]:.3f} m",
        zmp_world_y=frame["model_zmp_x"].to_numpy(),
        half_foot=0.5 * foot_length,
        fps=fps,
    )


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
        base_figure(frame, landings, out_dir / "simulation_base.png", hip_height),
    ]
    if animation:
        simulation_animation(frame, robot, out_dir / "simulation.gif", hip_height, foot_length)
        written.append(out_dir / "simulation.gif")
    return written
