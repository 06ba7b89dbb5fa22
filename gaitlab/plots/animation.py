"""Animated GIFs of the stick figure: one gait cycle (``gait.gif``) or a whole walk
(``walk.gif``).

Both are drawn by ``stick_animation`` from world joint positions keyed as
``PlanarBiped.link_positions`` (support/swing chains, hip, trunk top), so the cycle and the
walk look the same: support leg solid, swing leg dashed, right leg red, left leg blue, the
ZMP as a purple triangle on the ground. The static background (axes, ground, legend) is
rendered once and each frame blits only the moving artists onto it (matplotlib's Agg
``copy_from_bbox`` / ``draw_artist``); Pillow writes the GIF, atomically
(``gaitlab.io.write_atomic``).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from pathlib import Path

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from PIL import Image

from gaitlab.io import write_atomic
from gaitlab.plots.common import forward_label

SIDE_COLOURS = {"right": "tab:red", "left": "tab:blue"}
ROLE_STYLE = {"support": "-", "swing": "--"}
#: Width of the animations in pixels (at ``DPI``): at least 800, readable on a slide.
WIDTH_PX = 960
DPI = 96


def frame_indices(t: np.ndarray, fps: float) -> np.ndarray:
    """Sample indices one every 1 / fps s of ``t`` (so the GIF plays in real time)."""
    dt = float(np.median(np.diff(t))) if len(t) > 1 else 1.0 / fps
    return np.arange(0, len(t), max(1, int(round(1.0 / (fps * dt)))))


def legend_handles() -> list[Line2D]:
    """The legs' legend: side by colour, role by line style, trunk and ZMP."""
    return [
        Line2D([], [], color=SIDE_COLOURS["right"], lw=2.5, label="right leg"),
        Line2D([], [], color=SIDE_COLOURS["left"], lw=2.5, label="left leg"),
        Line2D([], [], color="0.3", lw=2.5, ls=ROLE_STYLE["support"], label="support leg"),
        Line2D([], [], color="0.3", lw=2.5, ls=ROLE_STYLE["swing"], label="swing leg"),
        Line2D([], [], color="k", lw=4.0, label="trunk"),
        Line2D([], [], color="tab:purple", marker="v", ls="none", ms=9, label="ZMP"),
    ]


def stick_animation(
    pos: Mapping[str, np.ndarray],
    support_right: np.ndarray,
    t: np.ndarray,
    path: Path,
    caption: Callable[[int], str],
    zmp_world_y: np.ndarray | None = None,
    half_foot: float = 0.061,
    fps: float = 10.0,
) -> Figure:
    """Write an animated GIF of the stick figure to ``path``; returns the (closed) figure.

    ``pos`` maps support_/swing_ sole, ankle, knee, and hip, trunk_top to world (y, z)
    arrays of shape (T, 2); ``support_right`` says which side supports at each sample;
    ``caption(k)`` is the title of sample k. The GIF is ``WIDTH_PX`` pixels wide.
    """
    frames = frame_indices(t, fps)
    y_all = np.concatenate([v[:, 0] for v in pos.values()])
    xlim = (y_all.min() - half_foot - 0.01, y_all.max() + half_foot + 0.01)
    ylim = (-0.015, pos["trunk_top"][:, 1].max() + 0.02)
    width = WIDTH_PX / DPI
    # The scene has equal axes: size the height so that it fills the width left of the legend.
    aspect = (ylim[1] - ylim[0]) / (xlim[1] - xlim[0])
    height = float(np.clip(0.72 * width * aspect + 1.2, 4.5, 9.0))
    fig = Figure(figsize=(width, height), dpi=DPI)
    # Fixed margins (inches): tick labels and y label left, title above, legend right.
    fig.subplots_adjust(
        left=0.9 / width, right=1 - 2.0 / width, bottom=0.7 / height, top=1 - 0.5 / height
    )
    ax = fig.add_subplot()
    ax.set_xlim(*xlim)
    ax.set_ylim(*ylim)
    ax.set_aspect("equal", adjustable="box")
    ax.axhline(0.0, color="0.45", lw=1.2)
    ax.set_xlabel(forward_label(), fontsize=12)
    ax.set_ylabel("height z (m)", fontsize=12)
    ax.tick_params(labelsize=10)
    ax.grid(alpha=0.25)
    fig.legend(
        handles=legend_handles(),
        loc="center right",
        bbox_to_anchor=(1 - 0.1 / width, 0.5),
        fontsize=11,
        frameon=False,
    )
    lines = {}
    for role in ("support", "swing"):
        lines[role] = ax.plot([], [], ls=ROLE_STYLE[role], lw=2.5)[0]
        lines[f"{role}_foot"] = ax.plot([], [], ls=ROLE_STYLE[role], lw=3.5)[0]
    trunk = ax.plot([], [], "-", color="k", lw=4.0, solid_capstyle="round")[0]
    hip = ax.plot([], [], "o", color="k", ms=6)[0]
    zmp = ax.plot([], [], "v", color="tab:purple", ms=9)[0]
    title = ax.set_title("", fontsize=13)

    def draw(k: int) -> None:
        sides = {"support": "right", "swing": "left"}
        if not support_right[k]:
            sides = {"support": "left", "swing": "right"}
        for role, side in sides.items():
            chain = np.array([pos[f"{role}_{j}"][k] for j in ("sole", "ankle", "knee")])
            chain = np.vstack([chain, pos["hip"][k]])
            lines[role].set_data(chain[:, 0], chain[:, 1])
            sole = pos[f"{role}_sole"][k]
            lines[f"{role}_foot"].set_data(
                [sole[0] - half_foot, sole[0] + half_foot], [sole[1], sole[1]]
            )
            lines[role].set_color(SIDE_COLOURS[side])
            lines[f"{role}_foot"].set_color(SIDE_COLOURS[side])
        top = np.array([pos["hip"][k], pos["trunk_top"][k]])
        trunk.set_data(top[:, 0], top[:, 1])
        hip.set_data([pos["hip"][k][0]], [pos["hip"][k][1]])
        if zmp_world_y is not None:
            zmp.set_data([zmp_world_y[k]], [0.0])
        title.set_text(caption(k))

    moving = [*lines.values(), trunk, hip, zmp, title]
    for artist in moving:
        artist.set_animated(True)
    canvas = FigureCanvasAgg(fig)
    canvas.draw()  # the background once: axes, ground, legend (not the moving artists)
    background = canvas.copy_from_bbox(fig.bbox)
    images: list[Image.Image] = []
    palette = None  # one palette for all frames, from the first (the legend has every colour)
    for k in frames:
        draw(int(k))
        canvas.restore_region(background)
        for artist in moving:
            fig.draw_artist(artist)
        rgb = Image.frombuffer("RGBA", canvas.get_width_height(), canvas.buffer_rgba())
        rgb = rgb.convert("RGB")
        if palette is None:
            palette = rgb.quantize(colors=64, method=Image.Quantize.FASTOCTREE)
        images.append(rgb.quantize(palette=palette, dither=Image.Dither.NONE))

    def write(tmp: Path) -> None:
        images[0].save(
            tmp,
            format="GIF",
            save_all=True,
            append_images=images[1:],
            duration=int(1000 / fps),
            loop=0,
        )

    write_atomic(Path(path), write)
    return fig
