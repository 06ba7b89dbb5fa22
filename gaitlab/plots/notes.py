"""One line per figure: what gaitlab's file shows, what the paper's figure shows, where they
differ. Keyed by file name without a run's prefix (``best_``, ``modified_best_``); the report
prints ``figure_note(path)`` under each figure.

Each line was written after looking at the file drawn from the paper's gait (task=evaluate,
task=walk, task=mappers, task=step_lengths, a short search) beside the paper's caption and
its description in Section 6; the paper's figures themselves are images not in its text.
"""

from __future__ import annotations

from pathlib import Path

FIGURE_NOTES: dict[str, str] = {
    "stick_figure.png": (
        "Postures every 0.25 s and at each landing, side by side (shifted forward by a fixed "
        "spacing), support leg solid, swing leg dashed, right red, left blue; the paper's Fig. "
        "6/16 draws the walking gait as stick figures too, but gaitlab spreads them so that "
        "each posture is readable instead of overlaying them at their true positions."
    ),
    "landing.png": (
        "The posture at the right swing leg's landing with the step between the two soles "
        "dimensioned (0.05000 m for the paper's modified gait), as the paper's Fig. 7/17 "
        "shows the landing instant achieving the desired 0.05 m step; gaitlab also prints "
        "the landing sole's height (-0.0008 mm)."
    ),
    "swing_foot_height.png": (
        "Swing-sole height over one cycle with both landings (0.70 s, 1.70 s) and the "
        "maximum marked, as in the paper's Fig. 8/18 (maximum within Table 3's band, landing "
        "at t2 and t5); gaitlab colours the curve by the swinging leg."
    ),
    "joint_trajectories.png": (
        "Hip, knee and ankle pitch of both legs over one cycle, as in the paper's Fig. 9/19; "
        "gaitlab draws the ankle too and marks the landings."
    ),
    "hip_phase.png": (
        "Hip angular velocity against angle, one closed loop per leg, as in the paper's Fig. "
        "10/20 (which calls it continuous for the modified CPG, discontinuous for the "
        "original); both legs trace the same loop because the steady gait is symmetric."
    ),
    "knee_phase.png": (
        "Knee angular velocity against angle, one closed loop per leg, as in the paper's Fig. "
        "11/21; both legs trace the same loop (symmetric gait)."
    ),
    "trunk_velocity.png": (
        "The trunk's forward velocity over one cycle with its mean and standard deviation "
        "(f1), as in the paper's Fig. 12/22 (smooth except at landings for the modified CPG)."
    ),
    "zmp.png": (
        "ZMP_y from the support sole's centre in the support polygon +-0.061 m (and S1's "
        "limit when a safety factor applies), as in the paper's Fig. 13/23; gaitlab's margin "
        "for the modified gait is 0.0293 m against the paper's 'at least 0.03 m', and the "
        "original gait stays inside the polygon (the paper's S1 = 0.0002 m does not appear)."
    ),
    "gait.gif": (
        "One gait cycle animated (10 frames a second, 960 px wide), legs styled as in the "
        "stick figure, the ZMP on the ground; the paper has no animation."
    ),
    "convergence.png": (
        "Best and mean score per generation (of one run, or for a sweep the median and IQR "
        "across seeds), as in the paper's Fig. 5/15 for its single run."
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
        "(open squares) and the fitted mapper's curves; the paper has only the table. The "
        "FIS's R_hs,swing dips below 0 (about -0.03 near 0.35 cm), which mirrors that "
        "joint's small swing and is kept (gaitlab.mappers.fis)."
    ),
    "walk_steps.png": (
        "Swing-foot forward position over the walk with the commanded and achieved step at "
        "each landing, and the error per step on a scale fitted to the errors (all below "
        "0.05 mm with the FIS), as in the paper's Figs 24/28 (steps achieved as commanded)."
    ),
    "walk_swing_height.png": (
        "Swing-foot height over the walk with each step's Table 3 band and the steps with a "
        "premature landing hatched, their lowest point crossed, as in the paper's Figs 25/29; "
        "unlike the paper, the first step from rest dips 0.8 mm below the ground and the "
        "step back to rest touches down early."
    ),
    "walk_zmp.png": (
        "ZMP_y over the walk inside the support polygon, as in the paper's Fig. 26 "
        "(within +-0.061 m for every step length)."
    ),
    "zmp_step_changes.png": (
        "ZMP_y of walks from rest whose step changes to 1..5 cm at t2 = 0.7 s, as in the "
        "paper's Fig. 27: the larger the change the larger the ZMP swing, all inside the "
        "polygon (0 -> 5 cm: max |ZMP_y| 0.0317 m)."
    ),
    "walk.gif": (
        "The walk animated (960 px wide) with the commanded step of each frame; the paper "
        "has no animation."
    ),
    "mappers.png": (
        "Step error, maximum swing height against Table 3's band, and R factors of the FIS "
        "and the lookup table for commands 0-5 cm every mm (beyond the paper, which shows "
        "four commanded steps); the infeasible commands are crossed."
    ),
}


def figure_note(path: str | Path) -> str | None:
    """The note of a figure file, matching its name without a run's prefix; None if none."""
    name = Path(path).name
    matches = [key for key in FIGURE_NOTES if name == key or name.endswith(f"_{key}")]
    return FIGURE_NOTES[max(matches, key=len)] if matches else None
