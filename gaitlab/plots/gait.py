"""Figures of one gait cycle, after the paper's Figs 6 and 8-13 (modified CPG) and 16, 18-23
(original GAOFSF).

Input is a frame with the columns of ``trajectory.parquet`` (see ``gaitlab.records``): one row
per time sample of a cycle. Figures are pyplot-free ``matplotlib.figure.Figure`` objects drawn
by the Agg renderer, so no display and no interactive backend are involved; every file is
written atomically through ``gaitlab.io.save_figure``.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd
from matplotlib.figure import Figure
from matplotlib.lines import Line2D

from gaitlab.io import save_figure
from gaitlab.plots.animation import ROLE_STYLE, SIDE_COLOURS, stick_animation
from gaitlab.plots.common import (
    forward_label,
    legend_below,
    mark_landings,
    new_figure,
    zmp_figure,
)
from gaitlab.robot import LegAngles, PlanarBiped

SIDE_JOINTS = {"right": ("rhs", "rks", "ras"), "left": ("lhs", "lks", "las")}
SIDE_STYLE = {"right": {"color": "tab:red", "ls": "-"}, "left": {"color": "tab:blue", "ls": "--"}}


def switch_indices(trajectory: pd.DataFrame) -> np.ndarray:
    """Indices of the first sample of each support phase after a support switch."""
    support = trajectory["support"].to_numpy()
    return np.flatnonzero(support[1:] != support[:-1]) + 1


def landing_indices(trajectory: pd.DataFrame) -> np.ndarray:
    """The sample of each landing: of the two samples around a support switch, the one whose
    swing sole is nearer the ground.

    A sample at the landing instant itself may be listed under either support leg (the
    generator counts it as the old support, but floating-point phases such as
    0.7000000000000001 put it under the new one); the swing height, zero at a landing, tells.
    """
    switches = switch_indices(trajectory)
    z = np.abs(trajectory["swing_foot_z"].to_numpy())
    before = z[switches - 1] <= z[switches]
    return np.where(before, switches - 1, switches)


def landing_times(trajectory: pd.DataFrame) -> np.ndarray:
    return trajectory["t"].to_numpy()[landing_indices(trajectory)]


def leg_angles(trajectory: pd.DataFrame, side: str) -> LegAngles:
    """Absolute thigh and shank angles of one leg, shape (1, T), from the joint columns."""
    hip, knee, _ = SIDE_JOINTS[side]

    def col(kind: str, joint: str) -> np.ndarray:
        return trajectory[f"{kind}_{joint}"].to_numpy(dtype=float)[None, :]

    return LegAngles(
        thigh=col("theta", hip),
        thigh_d=col("omega", hip),
        thigh_dd=col("alpha", hip),
        shank=col("theta", hip) + col("theta", knee),
        shank_d=col("omega", hip) + col("omega", knee),
        shank_dd=col("alpha", hip) + col("alpha", knee),
    )


def support_swing_angles(trajectory: pd.DataFrame) -> tuple[LegAngles, LegAngles]:
    """The support and swing legs' angles at each sample, chosen by the ``support`` column."""
    right, left = leg_angles(trajectory, "right"), leg_angles(trajectory, "left")
    is_right = (trajectory["support"].to_numpy() == "right")[None, :]
    fields = vars(right)
    support = LegAngles(
        **{k: np.where(is_right, getattr(right, k), getattr(left, k)) for k in fields}
    )
    swing = LegAngles(
        **{k: np.where(is_right, getattr(left, k), getattr(right, k)) for k in fields}
    )
    return support, swing


def world_positions(trajectory: pd.DataFrame, robot: PlanarBiped) -> dict[str, np.ndarray]:
    """Joint positions (y, z) of both legs in a world frame, shape (T, 2) each.

    The world origin is the first support sole. At each support switch the origin moves to
    where the landing foot touched down: the swing sole's position relative to the old
    support sole at the landing sample (see ``landing_indices``), or, if that sample already
    belongs to the new phase, minus the old support sole's position relative to the new one.
    """
    support, swing = support_swing_angles(trajectory)
    rel = {k: v[0] for k, v in robot.link_positions(support, swing).items()}
    swing_y = rel["swing_sole"][:, 0]
    shift = np.zeros(len(trajectory))
    switches, landings = switch_indices(trajectory), landing_indices(trajectory)
    # Landing sample before the switch: the landing foot, one step ahead of the old support
    # sole, is at +swing_y there; at or after the switch the old support sole is at -swing_y.
    shift[switches] = np.where(landings < switches, swing_y[landings], -swing_y[landings])
    origin = np.cumsum(shift)[:, None] * np.array([1.0, 0.0])
    world = {k: v + origin for k, v in rel.items()}
    is_right = trajectory["support"].to_numpy() == "right"
    out = {"hip": world["hip"], "trunk_top": world["trunk_top"]}
    for side, is_support in (("right", is_right), ("left", ~is_right)):
        for joint in ("sole", "ankle", "knee"):
            out[f"{side}_{joint}"] = np.where(
                is_support[:, None], world[f"support_{joint}"], world[f"swing_{joint}"]
            )
    return out


def snapshot_indices(trajectory: pd.DataFrame, every: float = 0.25) -> np.ndarray:
    """Samples of the stick-figure sequence: one every ``every`` s and each landing, dropping
    regular ones closer than 0.4 ``every`` to a landing (so no two postures nearly repeat)."""
    t = trajectory["t"].to_numpy()
    dt = float(np.median(np.diff(t))) if len(t) > 1 else every
    regular = np.arange(0, len(t), max(1, int(round(every / dt))))
    landings = landing_indices(trajectory)
    near = np.abs(t[regular][:, None] - t[landings][None, :]).min(axis=1, initial=np.inf)
    return np.union1d(regular[near >= 0.4 * every], landings)


def _role_chains(pos: dict[str, np.ndarray], is_right: np.ndarray, k: int):
    """(side, role, chain sole..hip) of both legs at sample k."""
    for side in ("right", "left"):
        role = "support" if is_right[k] == (side == "right") else "swing"
        chain = np.array([pos[f"{side}_{j}"][k] for j in ("sole", "ankle", "knee")])
        yield side, role, np.vstack([chain, pos["hip"][k]])


def _draw_posture(
    ax, pos: dict[str, np.ndarray], is_right: np.ndarray, k: int, dy: float, half_foot: float
) -> None:
    """One posture at sample k shifted forward by ``dy``: legs coloured by side, support
    solid and swing dashed, feet as sole-length bars, the trunk thick black."""
    shift = np.array([dy, 0.0])
    for side, role, chain in _role_chains(pos, is_right, k):
        chain = chain + shift
        style = {"color": SIDE_COLOURS[side], "ls": ROLE_STYLE[role], "lw": 1.8}
        ax.plot(chain[:, 0], chain[:, 1], **style)
        sole = chain[0]
        ax.plot([sole[0] - half_foot, sole[0] + half_foot], [sole[1], sole[1]], **style)
    trunk = np.array([pos["hip"][k], pos["trunk_top"][k]]) + shift
    ax.plot(trunk[:, 0], trunk[:, 1], color="k", lw=3.0, solid_capstyle="round")
    ax.plot(*(pos["hip"][k] + shift), "o", color="k", ms=3.5)


def _leg_legend(fig: Figure, ncols: int = 5) -> None:
    handles = [
        Line2D([], [], color=SIDE_COLOURS["right"], lw=1.8, label="right leg"),
        Line2D([], [], color=SIDE_COLOURS["left"], lw=1.8, label="left leg"),
        Line2D([], [], color="0.3", lw=1.8, ls=ROLE_STYLE["support"], label="support leg (solid)"),
        Line2D([], [], color="0.3", lw=1.8, ls=ROLE_STYLE["swing"], label="swing leg (dashed)"),
        Line2D([], [], color="k", lw=3.0, label="trunk"),
    ]
    fig.legend(handles=handles, loc="outside lower center", ncols=ncols, fontsize=8, frameon=False)


def stick_figure_plot(
    trajectory: pd.DataFrame,
    robot: PlanarBiped,
    every: float = 0.25,
    half_foot: float = 0.061,
) -> Figure:
    """Fig. 6 / 16 as a figure: a sequence of postures over the cycle, left to right.

    The postures are taken every ``every`` s and at each landing (``snapshot_indices``); each
    is drawn at its world position (``world_positions``) shifted forward by n times a fixed
    spacing, so that none overlaps the next; the time (and landing) is written under each.
    """
    trajectory = trajectory.reset_index(drop=True)
    t = trajectory["t"].to_numpy()
    pos = world_positions(trajectory, robot)
    is_right = trajectory["support"].to_numpy() == "right"
    shots = snapshot_indices(trajectory, every)
    landings = set(landing_indices(trajectory).tolist())

    def extent(k: int) -> tuple[float, float]:
        ys = [pos[key][k][0] for key in pos]
        return min(ys) - half_foot, max(ys) + half_foot

    spans = [extent(int(k)) for k in shots]
    overlap = max((a[1] - b[0] for a, b in zip(spans, spans[1:], strict=False)), default=0.0)
    spacing = max(overlap, 0.0) + 0.03
    fig = new_figure(max(7.0, 1.25 * len(shots)), 3.4)
    ax = fig.add_subplot()
    ax.axhline(0.0, color="0.5", lw=0.8)
    for n, k in enumerate(shots):
        _draw_posture(ax, pos, is_right, int(k), n * spacing, half_foot)
        label = f"t = {t[k]:.2f} s" + ("\nlanding" if int(k) in landings else "")
        centre = pos["hip"][k][0] + n * spacing
        ax.text(centre, -0.012, label, ha="center", va="top", fontsize=8)
    top = pos["trunk_top"][:, 1].max()
    ax.set_ylim(-0.055, top + 0.015)
    ax.set_xlim(spans[0][0] - 0.01, spans[-1][1] + (len(shots) - 1) * spacing + 0.01)
    ax.set_aspect("equal")
    ax.set_yticks(np.arange(0.0, top + 0.01, 0.1))
    ax.set_xticks([])
    ax.set_ylabel("height z (m)")
    ax.set_xlabel(
        f"{forward_label()}: posture n drawn at its world y + n x {spacing:.3f} m "
        f"(the robot advances {pos['hip'][-1][0] - pos['hip'][0][0]:.3f} m over the cycle)"
    )
    ax.set_title(f"Walking gait over one cycle (cf. paper Fig. 6 / 16), every {every:g} s")
    _leg_legend(fig)
    return fig


def stick_figure(
    trajectory: pd.DataFrame,
    robot: PlanarBiped,
    path: Path,
    every: float = 0.25,
    half_foot: float = 0.061,
) -> Path:
    """Fig. 6 / 16: ``stick_figure_plot`` written to ``path``."""
    return save_figure(stick_figure_plot(trajectory, robot, every, half_foot), path)


@dataclass(frozen=True)
class Landing:
    """A landing of one cycle: its sample, time, the landing (swing) side, the step from the
    support sole and the landing sole's height above the ground (m)."""

    index: int
    time: float
    swing_side: str
    step: float
    sole_height: float


def first_right_landing(trajectory: pd.DataFrame) -> Landing:
    """The landing of the right swing leg (the first landing if no right leg lands): the
    instant that Fig. 7 / 17 draws."""
    trajectory = trajectory.reset_index(drop=True)
    landings = landing_indices(trajectory)
    if len(landings) == 0:
        raise ValueError("the trajectory has no landing (no support switch)")
    support = trajectory["support"].to_numpy()
    right_swing = [k for k in landings if support[k] == "left"]
    k = int(right_swing[0] if right_swing else landings[0])
    return Landing(
        index=k,
        time=float(trajectory["t"].iloc[k]),
        swing_side="right" if support[k] == "left" else "left",
        step=float(trajectory["swing_foot_y"].iloc[k]),
        sole_height=float(trajectory["swing_foot_z"].iloc[k]),
    )


def landing_plot(
    trajectory: pd.DataFrame,
    robot: PlanarBiped,
    half_foot: float = 0.061,
    desired_step: float | None = None,
) -> Figure:
    """Fig. 7 / 17: the posture at the landing of the right swing leg (the first landing if
    no right leg lands), with the step length between the two soles dimensioned."""
    trajectory = trajectory.reset_index(drop=True)
    landing = first_right_landing(trajectory)
    k, swing_side = landing.index, landing.swing_side
    support = trajectory["support"].to_numpy()
    support_side = "left" if swing_side == "right" else "right"
    pos = world_positions(trajectory, robot)
    is_right = support == "right"
    fig = new_figure(6.5, 5.5)
    ax = fig.add_subplot()
    ax.axhline(0.0, color="0.5", lw=0.8)
    _draw_posture(ax, pos, is_right, k, 0.0, half_foot)
    back, front = pos[f"{support_side}_sole"][k], pos[f"{swing_side}_sole"][k]
    step = landing.step
    z_dim = -0.02
    ax.annotate(
        "",
        xy=(front[0], z_dim),
        xytext=(back[0], z_dim),
        arrowprops={"arrowstyle": "<->", "color": "k", "lw": 1.0},
    )
    for foot in (back, front):
        ax.plot([foot[0], foot[0]], [z_dim - 0.004, 0.0], color="0.3", lw=0.6, ls=":")
    target = "" if desired_step is None else f" (desired {desired_step:g} m)"
    ax.text(
        (back[0] + front[0]) / 2,
        z_dim - 0.006,
        f"step {step:.5f} m{target}",
        ha="center",
        va="top",
        fontsize=9,
    )
    ax.text(
        front[0] + half_foot,
        0.008,
        f"{swing_side} sole {landing.sole_height * 1000:+.4f} mm",
        ha="right",
        va="bottom",
        fontsize=8,
    )
    ax.set_xlim(back[0] - half_foot - 0.03, front[0] + half_foot + 0.03)
    ax.set_ylim(-0.045, pos["trunk_top"][:, 1].max() + 0.02)
    ax.set_aspect("equal")
    ax.set_xlabel(forward_label())
    ax.set_ylabel("height z (m)")
    ax.set_title(
        f"Landing instant of the {swing_side} swing leg, t = {landing.time:.2f} s\n"
        "(cf. paper Fig. 7 / 17)"
    )
    _leg_legend(fig, ncols=3)
    return fig


def landing_figure(
    trajectory: pd.DataFrame,
    robot: PlanarBiped,
    path: Path,
    half_foot: float = 0.061,
    desired_step: float | None = None,
) -> Path:
    """Fig. 7 / 17: ``landing_plot`` written to ``path``."""
    return save_figure(landing_plot(trajectory, robot, half_foot, desired_step), path)


#: Frames a second of ``gait.gif``, played in real time: 50 frames over the paper's 2 s
#: cycle, smooth enough to follow each joint (GIF frame times are whole centiseconds).
GAIT_FPS = 25.0


def gait_animation(
    trajectory: pd.DataFrame,
    robot: PlanarBiped,
    path: Path,
    half_foot: float = 0.061,
    fps: float = GAIT_FPS,
) -> Path:
    """``gait.gif``: one gait cycle of the stick figure, ``fps`` frames a second of the cycle
    (played in real time)."""
    trajectory = trajectory.reset_index(drop=True)
    pos = world_positions(trajectory, robot)
    is_right = trajectory["support"].to_numpy() == "right"
    roles = {}
    for joint in ("sole", "ankle", "knee"):
        right, left = pos[f"right_{joint}"], pos[f"left_{joint}"]
        roles[f"support_{joint}"] = np.where(is_right[:, None], right, left)
        roles[f"swing_{joint}"] = np.where(is_right[:, None], left, right)
    roles.update(hip=pos["hip"], trunk_top=pos["trunk_top"])
    t = trajectory["t"].to_numpy()
    support = trajectory["support"].to_numpy()
    # ZMP_y is measured from the support sole's centre.
    sole_y = roles["support_sole"][:, 0]

    def caption(k: int) -> str:
        return f"one gait cycle: t = {t[k]:.2f} s, {support[k]} leg supporting"

    stick_animation(
        roles,
        is_right,
        t,
        path,
        caption,
        zmp_world_y=sole_y + trajectory["zmp_y"].to_numpy(dtype=float),
        half_foot=half_foot,
        fps=fps,
    )
    return Path(path)


def _segments(trajectory: pd.DataFrame) -> list[tuple[str, slice]]:
    """(support side, sample slice) per support phase; each slice also takes the next
    phase's first sample, so that curves join up across the landing."""
    starts = np.concatenate([[0], switch_indices(trajectory)])
    ends = np.concatenate([starts[1:] + 1, [len(trajectory)]])
    support = trajectory["support"].to_numpy()
    return [(str(support[s]), slice(s, e)) for s, e in zip(starts, ends, strict=True)]


def swing_foot_height(trajectory: pd.DataFrame, path: Path) -> Path:
    """Fig. 8 / 18: height of the swing sole above the support sole over the cycle."""
    t = trajectory["t"].to_numpy()
    z = trajectory["swing_foot_z"].to_numpy()
    fig = new_figure()
    ax = fig.add_subplot()
    labelled = set()
    for support, sl in _segments(trajectory):
        swing = "left" if support == "right" else "right"
        ax.plot(
            t[sl],
            z[sl],
            color=SIDE_STYLE[swing]["color"],
            lw=1.5,
            label=None if swing in labelled else f"{swing} foot swinging",
        )
        labelled.add(swing)
    times = landing_times(trajectory)
    mark_landings(ax, times)
    for tl in times:
        ax.annotate(
            f"landing\n{tl:.2f} s", (tl, 0), xytext=(3, 12), textcoords="offset points", fontsize=8
        )
    k = int(np.argmax(z))
    ax.plot(t[k], z[k], "k^", ms=5, label=f"max {z[k]:.4f} m at {t[k]:.2f} s")
    ax.axhline(0.0, color="0.5", lw=0.8)
    ax.set_xlabel("time t (s)")
    ax.set_ylabel("swing foot height (m)")
    ax.set_title("Height of the swing foot (cf. paper Fig. 8 / 18)")
    ax.set_xlim(t[0], t[-1])
    legend_below(fig, ax)
    return save_figure(fig, path)


def joint_trajectories(trajectory: pd.DataFrame, path: Path) -> Path:
    """Fig. 9 / 19: all six joint angles over the cycle."""
    t = trajectory["t"].to_numpy()
    times = landing_times(trajectory)
    fig = new_figure(7.5, 7.0)
    axes = fig.subplots(3, 1, sharex=True)
    names = ("hip pitch $\\theta_{hs}$", "knee pitch $\\theta_{ks}$", "ankle pitch $\\theta_{as}$")
    for row, (ax, name) in enumerate(zip(axes, names, strict=True)):
        for side, joints in SIDE_JOINTS.items():
            ax.plot(
                t,
                trajectory[f"theta_{joints[row]}"],
                lw=1.5,
                **SIDE_STYLE[side],
                label=f"{side} leg",
            )
        mark_landings(ax, times, label=row == 0)
        ax.set_ylabel(f"{name} (rad)")
        ax.grid(alpha=0.3)
    legend_below(fig, axes[0])
    axes[-1].set_xlabel("time t (s)")
    axes[-1].set_xlim(t[0], t[-1])
    axes[0].set_title("Joint trajectories (cf. paper Fig. 9 / 19)")
    return save_figure(fig, path)


def _closed(values: np.ndarray) -> np.ndarray:
    """The periodic cycle with its first sample appended, closing a phase portrait."""
    return np.append(values, values[:1])


#: Phase portraits: in a symmetric gait the two legs trace one loop, so the right leg is a
#: broad pale line under the left leg's dots, both visible where they coincide.
PHASE_STYLE = {
    "right": {"ls": "-", "lw": 5.0, "alpha": 0.45, "zorder": 2},
    "left": {"ls": "none", "marker": "o", "ms": 2.2, "zorder": 3},
}


def phase_portrait(trajectory: pd.DataFrame, path: Path, joint: str) -> Path:
    """Fig. 10 / 20 (hips, ``joint="hs"``) or Fig. 11 / 21 (knees, ``"ks"``): omega vs theta,
    ``phase_portrait_plot`` written to ``path``."""
    return save_figure(phase_portrait_plot(trajectory, joint), path)


def phase_portrait_plot(trajectory: pd.DataFrame, joint: str) -> Figure:
    """Omega against theta of one joint of both legs, each a closed loop over the cycle
    (``PHASE_STYLE``: the left leg's samples as dots over the right leg's broad line)."""
    index = {"hs": 0, "ks": 1}[joint]
    figure_no = {"hs": "10 / 20", "ks": "11 / 21"}[joint]
    name = {"hs": "hip", "ks": "knee"}[joint]
    fig = new_figure(6.5, 5.0)
    ax = fig.add_subplot()
    for side, joints in SIDE_JOINTS.items():
        j = joints[index]
        theta = _closed(trajectory[f"theta_{j}"].to_numpy())
        omega = _closed(trajectory[f"omega_{j}"].to_numpy())
        colour = SIDE_STYLE[side]["color"]
        ax.plot(theta, omega, label=f"{side} ({j})", **PHASE_STYLE[side], color=colour)
        ax.plot(theta[0], omega[0], "o", color=colour, ms=6, mfc="none", zorder=4)
    ax.plot([], [], "o", color="0.3", mfc="none", label="t = 0")
    ax.axhline(0.0, color="0.6", lw=0.6)
    ax.set_xlabel(f"$\\theta_{{{joint}}}$ (rad)")
    ax.set_ylabel(f"$\\dot\\theta_{{{joint}}}$ (rad/s)")
    ax.set_title(f"{name.capitalize()} angular velocity vs angle (cf. paper Fig. {figure_no})")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    return fig


def trunk_velocity(trajectory: pd.DataFrame, path: Path) -> Path:
    """Fig. 12 / 22: the trunk's forward velocity over the cycle."""
    t = trajectory["t"].to_numpy()
    v = trajectory["trunk_vy"].to_numpy()
    fig = new_figure()
    ax = fig.add_subplot()
    ax.plot(
        t,
        v,
        color="tab:green",
        lw=1.5,
        label=f"$V_{{trunk,y}}$ (mean {v.mean():.4f} m/s, std {v.std():.4f} m/s)",
    )
    mark_landings(ax, landing_times(trajectory))
    ax.set_xlabel("time t (s)")
    ax.set_ylabel("$V_{trunk,y}$ (m/s)")
    ax.set_title("Forward velocity of the trunk (cf. paper Fig. 12 / 22)")
    ax.set_xlim(t[0], t[-1])
    ax.grid(alpha=0.3)
    legend_below(fig, ax)
    return save_figure(fig, path)


def zmp(
    trajectory: pd.DataFrame,
    path: Path,
    half_foot: float = 0.061,
    safety_factor: float | None = None,
) -> Path:
    """Fig. 13 / 23: ZMP_y from the support foot's centre, inside the support polygon."""
    t = trajectory["t"].to_numpy()
    y = trajectory["zmp_y"].to_numpy()
    margin = half_foot - np.abs(y).max()
    fig = zmp_figure(
        t,
        y,
        landing_times(trajectory),
        half_foot,
        safety_factor,
        f"$ZMP_y$ (margin {margin:.4f} m)",
        "ZMP$_y$ relative to the support foot (cf. paper Fig. 13 / 23)",
    )
    return save_figure(fig, path)


#: The figures of ``gait_figures``, in order, with the paper's figure numbers (modified,
#: original).
GAIT_FIGURES = {
    "stick_figure": (6, 16),
    "landing": (7, 17),
    "swing_foot_height": (8, 18),
    "joint_trajectories": (9, 19),
    "hip_phase": (10, 20),
    "knee_phase": (11, 21),
    "trunk_velocity": (12, 22),
    "zmp": (13, 23),
}


def gait_figures(
    trajectory: pd.DataFrame,
    robot: PlanarBiped,
    out_dir: Path,
    prefix: str = "",
    half_foot: float = 0.061,
    safety_factor: float | None = None,
    animation: bool = False,
    desired_step: float | None = None,
    names: Iterable[str] | None = None,
) -> list[Path]:
    """Write the figures of one gait cycle into ``out_dir``; returns the written paths.

    ``{prefix}stick_figure.png`` (Fig. 6/16), ``landing.png`` (7/17),
    ``swing_foot_height.png`` (8/18), ``joint_trajectories.png`` (9/19), ``hip_phase.png``
    (10/20), ``knee_phase.png`` (11/21), ``trunk_velocity.png`` (12/22), ``zmp.png`` (13/23)
    (only those of ``names``, keys of ``GAIT_FIGURES``, if given) and, if ``animation``,
    ``gait.gif``. ``half_foot`` is half the sole length (the support polygon, m);
    ``safety_factor`` (m), if given, draws S1's limit; ``desired_step`` (m), if given, is
    written beside the achieved step on the landing figure.
    """
    out_dir = Path(out_dir)
    trajectory = trajectory.reset_index(drop=True)
    chosen = GAIT_FIGURES if names is None else list(names)
    unknown = set(chosen) - set(GAIT_FIGURES)
    if unknown:
        raise ValueError(f"no gait figure {sorted(unknown)}; the figures: {list(GAIT_FIGURES)}")

    def name(stem: str, suffix: str = ".png") -> Path:
        return out_dir / f"{prefix}{stem}{suffix}"

    drawers = {
        "stick_figure": lambda: stick_figure(
            trajectory, robot, name("stick_figure"), half_foot=half_foot
        ),
        "landing": lambda: landing_figure(
            trajectory, robot, name("landing"), half_foot, desired_step
        ),
        "swing_foot_height": lambda: swing_foot_height(trajectory, name("swing_foot_height")),
        "joint_trajectories": lambda: joint_trajectories(trajectory, name("joint_trajectories")),
        "hip_phase": lambda: phase_portrait(trajectory, name("hip_phase"), "hs"),
        "knee_phase": lambda: phase_portrait(trajectory, name("knee_phase"), "ks"),
        "trunk_velocity": lambda: trunk_velocity(trajectory, name("trunk_velocity")),
        "zmp": lambda: zmp(
            trajectory, name("zmp"), half_foot=half_foot, safety_factor=safety_factor
        ),
    }
    written = [drawers[figure]() for figure in GAIT_FIGURES if figure in chosen]
    if animation:
        written.append(gait_animation(trajectory, robot, name("gait", ".gif"), half_foot))
    return written
