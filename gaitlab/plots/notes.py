"""One line per figure: what gaitlab's file shows, what the paper's figure shows, where they
differ. Keyed by file name without a run's prefix (``best_``, ``modified_best_``); the report
prints ``figure_note(path)`` under each figure, after the figure's own numbers
(``gait_figure_numbers``, ``walk_figure_numbers``), computed from the data it was drawn from
with the helpers that draw them, so that no caption quotes another gait's numbers.

Each line was written after looking at the file drawn from the paper's gait (task=evaluate,
task=walk, task=mappers, task=step_lengths, a short search) beside the paper's caption and
its description in Section 6; the paper's figures themselves are images not in its text.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import numpy as np
import pandas as pd

from gaitlab.plots.gait import first_right_landing, landing_times

FIGURE_NOTES: dict[str, str] = {
    "stick_figure.png": (
        "Postures every 0.25 s and at each landing, side by side (shifted forward by a fixed "
        "spacing), support leg solid, swing leg dashed, right red, left blue; the paper's Fig. "
        "6/16 draws the walking gait as stick figures too, but gaitlab spreads them so that "
        "each posture is readable instead of overlaying them at their true positions."
    ),
    "landing.png": (
        "The posture at the right swing leg's landing with the step between the two soles "
        "dimensioned, as the paper's Fig. 7/17 shows the landing instant achieving the "
        "desired step; gaitlab also prints the landing sole's height."
    ),
    "swing_foot_height.png": (
        "Swing-sole height over one cycle with both landings and the maximum marked, as in "
        "the paper's Fig. 8/18 (maximum within Table 3's band, landing at t2 and t5); "
        "gaitlab colours the curve by the swinging leg."
    ),
    "joint_trajectories.png": (
        "Hip, knee and ankle pitch of both legs over one cycle, as in the paper's Fig. 9/19; "
        "gaitlab draws the ankle too and marks the landings."
    ),
    "hip_phase.png": (
        "Hip angular velocity against angle, one closed loop per leg, as in the paper's Fig. "
        "10/20 (which calls it continuous for the modified CPG, discontinuous for the "
        "original); in a symmetric gait the left leg traces the right one's loop half a "
        "cycle later, drawn over it as dots."
    ),
    "knee_phase.png": (
        "Knee angular velocity against angle, one closed loop per leg, as in the paper's Fig. "
        "11/21; in a symmetric gait the left leg's loop, drawn as dots, lies on the right's."
    ),
    "trunk_velocity.png": (
        "The trunk's forward velocity over one cycle with its mean and standard deviation "
        "(f1), as in the paper's Fig. 12/22 (smooth except at landings for the modified CPG)."
    ),
    "zmp.png": (
        "ZMP_y from the support sole's centre in the support polygon +-0.061 m (and S1's "
        "limit when a safety factor applies), as in the paper's Fig. 13/23, which claims a "
        "margin of at least 0.03 m for the modified gait and S1 = 0.0002 m (the ZMP leaving "
        "the sole) for the original."
    ),
    "gait.gif": (
        "One gait cycle animated (960 px wide, 25 frames a second played in real time), "
        "legs styled as in the stick figure, the ZMP on the ground; the paper has no "
        "animation."
    ),
    "convergence.png": (
        "Best and mean score per generation (of one run, or for a sweep the median and IQR "
        "across seeds), as in the paper's Fig. 5/15 for its single run; below, the gap to "
        "the lowest score on a log axis, where the last generations' differences show (for "
        "benchmark functions, the error to the optimum on a log axis)."
    ),
    "strategy_probabilities.png": (
        "SaDE's probability of each mutation strategy per generation (one run, or across "
        "seeds for a sweep), as in the paper's Fig. "
        "14; gaitlab numbers the strategies in the printed order of eqs. 27-30, so the "
        "paper's 'strategy 1, with the best vector' is gaitlab's strategy 3."
    ),
    "score_f1_boxes.png": (
        "Best score and f1 per optimiser and generator across seeds (beyond the paper, which "
        "reports one run per generator)."
    ),
    "ecdf_evaluations_to_feasible.png": (
        "The share of runs that found a feasible gait within a number of evaluations, per "
        "group (beyond the paper)."
    ),
    "r_factors.png": (
        "R factors by desired step length: gaitlab's search (filled), the paper's Table 4 "
        "(open squares) and the fitted mapper's curves; the paper has only the table. Where "
        "a fitted R dips below 0 its lowest value is written beside it: a negative R mirrors "
        "that joint's small swing and is kept (gaitlab.mappers.fis)."
    ),
    "walk_steps.png": (
        "Swing-foot forward position over the walk with the commanded and achieved step at "
        "each landing, and the error per step on a scale fitted to the errors, as in the "
        "paper's Figs 24/28 (steps achieved as commanded)."
    ),
    "walk_swing_height.png": (
        "Swing-foot height over the walk with each step's Table 3 band and the steps with a "
        "premature landing hatched, their lowest point crossed, as in the paper's Figs "
        "25/29, which show no premature landing."
    ),
    "walk_zmp.png": (
        "ZMP_y over the walk inside the support polygon, as in the paper's Fig. 26 "
        "(within +-0.061 m for every step length)."
    ),
    "zmp_step_changes.png": (
        "ZMP_y of walks from rest whose step changes to 1..5 cm at t2 = 0.7 s, as in the "
        "paper's Fig. 27: the larger the change the larger the ZMP swing, all inside the "
        "polygon (each curve's largest |ZMP_y| in the legend)."
    ),
    "walk.gif": (
        "The walk animated (960 px wide) with the commanded step of each frame; the paper "
        "has no animation."
    ),
    "mappers.png": (
        "Step error, maximum swing height against Table 3's band, and R factors of the FIS "
        "and the lookup table over the commanded steps (beyond the paper, which shows "
        "four commanded steps); the infeasible commands are crossed."
    ),
}


def figure_note(path: str | Path) -> str | None:
    """The note of a figure file, matching its name without a run's prefix; None if none."""
    key = _prefix_match(path, FIGURE_NOTES)
    return FIGURE_NOTES[key] if key else None


def _prefix_match(path: str | Path, table: dict) -> str | None:
    name = Path(path).name
    matches = [key for key in table if name == key or name.endswith(f"_{key}")]
    return max(matches, key=len) if matches else None


def _landing_numbers(trajectory: pd.DataFrame) -> str:
    landing = first_right_landing(trajectory)
    return (
        f"The {landing.swing_side} sole lands at t = {landing.time:.2f} s, "
        f"{landing.step:.5f} m ahead of the support sole, at {landing.sole_height * 1000:+.4f} "
        "mm."
    )


def _swing_height_numbers(trajectory: pd.DataFrame) -> str:
    t, z = trajectory["t"].to_numpy(), trajectory["swing_foot_z"].to_numpy()
    k = int(np.argmax(z))
    times = ", ".join(f"{tl:.2f} s" for tl in landing_times(trajectory))
    return f"Landings at {times}; highest {z[k]:.4f} m at {t[k]:.2f} s."


def _trunk_numbers(trajectory: pd.DataFrame) -> str:
    v = trajectory["trunk_vy"].to_numpy()
    return f"Mean {v.mean():.4f} m/s, standard deviation {v.std():.4f} m/s."


def _zmp_numbers(frame: pd.DataFrame) -> str:
    y = frame["zmp_y"].to_numpy()
    k = int(np.argmax(np.abs(y)))
    return f"Largest |ZMP_y| {abs(y[k]):.4f} m, at t = {frame['t'].iloc[k]:.2f} s."


GAIT_NUMBERS: dict[str, Callable[[pd.DataFrame], str]] = {
    "landing.png": _landing_numbers,
    "swing_foot_height.png": _swing_height_numbers,
    "trunk_velocity.png": _trunk_numbers,
    "zmp.png": _zmp_numbers,
}


def gait_figure_numbers(path: str | Path, trajectory: pd.DataFrame) -> str | None:
    """The numbers of a gait figure (``gaitlab.plots.gait``) from the trajectory it was drawn
    from (``trajectory.parquet``); None for a figure without numbers."""
    key = _prefix_match(path, GAIT_NUMBERS)
    return GAIT_NUMBERS[key](trajectory.reset_index(drop=True)) if key else None


def _walk_steps_numbers(walk: pd.DataFrame, steps: pd.DataFrame) -> str:
    error = (steps["achieved_step"] - steps["commanded_step"]).to_numpy() * 1000
    k = int(np.argmax(np.abs(error)))
    return (
        f"Largest step error {error[k]:+.4f} mm (step {int(steps['step'].iloc[k])}, commanded "
        f"{steps['commanded_step'].iloc[k] * 100:.1f} cm) over {len(steps)} steps."
    )


def _walk_swing_numbers(walk: pd.DataFrame, steps: pd.DataFrame) -> str:
    z = walk["swing_foot_z"].to_numpy() * 1000
    k = int(np.argmin(z))
    bad = steps.loc[steps["premature_landing"].to_numpy(dtype=bool), "step"].astype(int)
    landings = (
        "no premature landing"
        if bad.empty
        else "a premature landing in step(s) " + ", ".join(str(n) for n in bad)
    )
    return (
        f"The swing sole comes lowest at {z[k]:+.3f} mm (t = {walk['t'].iloc[k]:.2f} s, step "
        f"{int(walk['step'].iloc[k])}); {landings}."
    )


WALK_NUMBERS: dict[str, Callable[[pd.DataFrame, pd.DataFrame], str]] = {
    "walk_steps.png": _walk_steps_numbers,
    "walk_swing_height.png": _walk_swing_numbers,
    "walk_zmp.png": lambda walk, steps: _zmp_numbers(walk),
}


def walk_figure_numbers(path: str | Path, walk: pd.DataFrame, steps: pd.DataFrame) -> str | None:
    """The numbers of a walk figure (``gaitlab.plots.walk``) from the walk it was drawn from
    (``walk.parquet``, ``walk_steps.parquet``); None for a figure without numbers."""
    key = _prefix_match(path, WALK_NUMBERS)
    return WALK_NUMBERS[key](walk, steps) if key else None
