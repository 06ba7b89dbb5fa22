"""The tables gaitlab writes, built from the numerics' arrays. Column names are kept stable.

Every Parquet file and its columns (units in brackets):

``evaluation.parquet`` (task=evaluate, one row)
    generator, robot, dt [s], score, f1 [m/s], f2 [m/s], S1..S9, step_length [m],
    max_swing_height [m], zmp_min [m], zmp_max [m], feasible, violation (the sum of the
    feasibility conditions' excesses over their tolerances, 0 when feasible), finite (False:
    the evaluation was not finite; the score and the non-finite terms hold 1e30), x1..x11
    (eq. 25 order),
    R_hs_support, R_ks_support, R_hs_swing, R_ks_swing; peak_tau_hip, peak_tau_knee,
    peak_tau_ankle [N m] (peak |torque| over both legs, gaitlab.dynamics), energy_per_step [J]
    (sum of |tau omega| dt over the cycle, halved), net_work_per_step [J], velocity_jumps
    (instants where the joint velocities jump), max_ground_impulse [N m s] (the largest
    ground-moment impulse a rigid robot needs at them; 0 if none).
``trajectory.parquet`` / ``best_trajectory.parquet`` (one row per time sample of a cycle)
    t [s]; theta_j [rad], omega_j [rad/s], alpha_j [rad/s^2] for j in rhs, rks, ras, lhs,
    lks, las; zmp_y [m] (from the support foot's centre), swing_foot_y, swing_foot_z [m]
    (from the support sole), trunk_vy [m/s], support ("right" or "left"); tau_j [N m] and
    power_j [W] (tau_j omega_j) for each joint j (task=evaluate).
``summary.parquet`` (task=optimize, one row per run; also a sweep's ``results/<job
key>.parquet`` and, every job's row in one table, its ``results.parquet``)
    optimizer, generator, robot, objective (``paper``, or a benchmark's name such as
    ``rastrigin`` or ``bbob_f3_i1``; generator and robot are ``none`` for benchmarks),
    seed, status ("complete"), one column per overridden config value (its dotted key),
    config_hash (everything that can change the result), setup_hash (the same without the
    seed: equal across the seeds of one setup), score and every term as in evaluation,
    evaluations, generations, wall_s, evaluations_to_feasible (null if never), x1..x11,
    best_score, best_score_feasible, best_x1..best_x11. An objective that adds terms to the
    paper's has them after ``finite``: objective=walkable sole_penetration [m],
    knee_overextension [rad], clearance_deficit [m] (gaitlab.walkable); objective=paper_torque
    S_tau [N m], peak_tau_hip, peak_tau_knee, peak_tau_ankle [N m], energy_per_step [J];
    objective=mujoco fall_share, distance_error, unplanned_contact_time [s],
    stance_slip [m], cop_rms [m], servo_energy_per_step [J] (its scored terms), distance [m],
    distance_ratio, fell, walked (gaitlab.sim.objective), and simulation_settings (JSON:
    the simulate: keys of its playbacks).
    The main columns (score, the terms, feasible, x1..x11) describe the *reported* gait: the
    best feasible gait evaluated during the run when one was found (feasible True), else the
    best-scoring one (feasible False). best_score and best_x* are the best-scoring gait
    evaluated, feasible or not (best_score_feasible says which); when it is feasible it is
    the reported gait. Benchmark objectives have every candidate feasible, null gait terms
    and x1..xD for their dimension D; their score is the error f - f_opt.
    A sweep's ``results.parquet`` has every column of any of its jobs, null in the rows of
    the jobs without it (``optimizer.F`` of a CMA-ES job, x11 of a 10-dimensional benchmark);
    a column holding numbers in some jobs and text in others holds text.
``history.parquet`` (one row per generation)
    generation, evaluations, best (the best score evaluated so far), mean, std (of the
    optimiser's current scores), best_feasible (the best score so far among feasible
    gaits, null before one), and the optimiser's own columns: p1..p4, CR1..CR4, F1..F4 for
    SaDE (p, CR for sade_qin2009; null for others), F_mean, CR_mean for jDE (the memories'
    means for SHADE and L-SHADE), population (L-SHADE's population size).
``step_lengths.parquet`` (task=step_lengths, Table 4: one row per desired step length,
longest first, including the fixed rows 0.05 m -> R all 1 and 0 m -> R all 0)
    desired_step_length [m], R_hs_support, R_ks_support, R_hs_swing, R_ks_swing, score and
    every term as in evaluation (step_length [m] is the achieved step), swing_height_lower,
    swing_height_upper [m] (S7's band: Table 3), searched (False for the fixed rows),
    evaluations, evaluations_to_feasible (null if never or not searched), wall_s [s],
    generator, optimizer (null for the fixed rows), seed, base (the base gait's source: a
    file, "params" or "paper"), x1..x11 (the base gait). ``mapper.json`` beside it is the
    configured mapper fitted on this table.
``walk.parquet`` (task=walk, one row per time sample of the walk)
    the trajectory columns (zmp_y from the current support foot's centre, swing_foot_y/z
    from its sole), plus step (index of the step in progress; 0 is the initial phase
    [0, t2]), commanded_step [m] and achieved_step [m] of that step, support_foot_world_y,
    swing_foot_world_y, zmp_world_y, hip_world_y [m] (forward from the initial support
    sole), R_rhs, R_rks, R_lhs, R_lks (the R factor of each scaled joint at that instant).
``walk_steps.parquet`` (task=walk, one row per step)
    step, support ("right"/"left"), start, end [s] (the landings around it), commanded_step
    [m], R_hs_support, R_ks_support, R_hs_swing, R_ks_swing (the mapper's row), achieved_step,
    step_error (achieved - commanded), landing_height (swing foot at the landing),
    max_swing_height, min_clearance (lowest swing-foot height strictly inside the step),
    swing_height_lower (Table 3; null outside 0..0.05 m) [m], lifted, premature_landing
    (see gaitlab.walking.premature_landing), zmp_min, zmp_max, max_abs_zmp [m].
``mappers.parquet`` (task=mappers, one row per mapper and commanded step)
    mapper, commanded_step [m], R_hs_support, R_ks_support, R_hs_swing, R_ks_swing (its
    prediction), score and every term as in evaluation (objective with S6's target = the
    commanded step and Table 3's band), step_error [m] (achieved - commanded),
    swing_height_lower, swing_height_upper [m], in_band, landing_height [m] (|height| of the
    swing foot at the landing).
``simulation.parquet`` (task=simulate, one row per recorded sample, every
``simulate.save_every`` s)
    t [s]; base_x, base_z [m] (the hip's forward position and height change from the MJCF's
    0.3 m), base_pitch [rad]; q_j [rad], qdot_j [rad/s], tau_j [N m] (actuator torque) for j
    in rhs, rks, ras, lhs, lks, las; cop_x [m] (centre of pressure of the foot-floor contact
    forces, null without contact), normal_force [N], contact_right, contact_left,
    sole_x_right, sole_x_left [m] (under each ankle), support (the model's support foot,
    "right" or "left"), model_zmp_x [m] (the model's ZMP_y placed on the simulated support
    foot).
``simulation_summary.parquet`` (task=simulate, one row)
    source, generator, robot, kp, kv, torque_limit, feedforward, servo_dynamics (robot,
    ideal or custom), timeconst, dampratio, friction, inertia, timestep, ensemble,
    ensemble_spread, fell, fall_time [s] (null if none), fall_reason, duration [s], cycles,
    cycles_completed, distance, nominal_distance [m], distance_ratio, max_abs_pitch [rad],
    cop_rms [m] (RMS of cop_x - model_zmp_x), energy_per_step [J], peak_tau_hip,
    peak_tau_knee, peak_tau_ankle [N m], unplanned_contact_time [s per step] (a foot on the
    floor outside its planned support), early_touchdown [s] (median, before the planned
    landing), stance_slip [m] (median per step; negative: backward), walked (the verdict,
    gaitlab.sim.playback.SimSettings), distance_spread [m] (max - min over the ensemble),
    walked_fraction, wall_s [s]. With an ensemble of more than one playback, distance,
    distance_ratio, the contact measures and energy are the medians over its members and
    fell says whether any member fell; the samples are the nominal member's.
``simulation_steps.parquet`` (task=simulate, one row per landing)
    step, landing_time [s], commanded_step, model_step, simulated_step, step_error [m].
``robustness.parquet`` (simulate.robustness=true, one row per variant), sweep
``simulation/<key>.parquet`` (simulate.sweeps, one row per job, with ``key`` and generator),
``simulation_sweeps.parquet`` (simulate.sweeps, in the run directory: every job's row, with
its ``sweep`` directory)
    the settings and summary columns of simulation_summary.parquet.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from gaitlab.dynamics import JointTorques
from gaitlab.generators.base import JOINTS, R_FACTORS
from gaitlab.limits import MAX_COUNT, PARAMETER_RANGE, R_RANGE
from gaitlab.objective import NONFINITE_SCORE, CycleSimulation
from gaitlab.terms import BOOLEAN_TERMS, CONTINUOUS, MEASURES, SIMULATED_COLUMNS, TERMS, UNITS

if TYPE_CHECKING:
    import pandas as pd
from gaitlab.torque import TORQUE_TERMS

PARAM_COLUMNS = tuple(f"x{k}" for k in range(1, 12))
#: summary.parquet's column (objective=mujoco) holding, as JSON, the simulate: settings of
#: the search's playbacks, which task=simulate takes when given the file.
SIMULATION_SETTINGS = "simulation_settings"
R_COLUMNS = tuple(f"R_{name}" for name in R_FACTORS)
TERM_COLUMNS = ("score", *TERMS, *MEASURES)
#: Terms that some objectives add to the paper's: the continuous-time constraints
#: (objective=walkable), the torque terms (objective=paper_torque) and the simulated walk's
#: (objective=mujoco); null where the objective has none.
ADDED_TERM_COLUMNS = (*CONTINUOUS, *TORQUE_TERMS, *SIMULATED_COLUMNS)
#: The unit of each term column (gaitlab.terms); the score has none.
TERM_UNITS = {
    "score": "",
    **UNITS,
    "S_tau": "N m",
    **{key: "N m" for key in TORQUE_TERMS if key.startswith("peak_tau")},
    "energy_per_step": "J",
}
#: A run's evaluations and generations; its wall time (s).
COUNT_RANGE = (0.0, float(MAX_COUNT))
WALL_RANGE = (0.0, 1e9)
#: What a number gaitlab reads back from a table (``gaitlab.io.read_table``) may be: in
#: ``(low, high)``, or for None any finite number of magnitude at most READ_BACK_MAGNITUDE.
#: The gait's columns (x1..x11, R, step lengths), the score, evaluations and generation
#: also may not be null; the others may (a benchmark has no gait terms). x1..x11 are in
#: PARAMETER_RANGE on a gait's rows only (a benchmark's generator is ``none``).
READ_BACK: dict[str, tuple[float, float] | None] = {
    **{name: PARAMETER_RANGE for name in PARAM_COLUMNS},
    **{name: R_RANGE for name in R_COLUMNS},
    "desired_step_length": (0.0, 0.05),
    "commanded_step": None,
    **{name: None for name in (*TERM_COLUMNS, *ADDED_TERM_COLUMNS)},
    **{f"best_{name}": None for name in PARAM_COLUMNS},
    **{name: None for name in ("best_score", "best", "mean", "std", "best_feasible")},
    **{name: COUNT_RANGE for name in ("evaluations", "generations", "evaluations_to_feasible")},
    "wall_s": WALL_RANGE,
    # a history's generations and the optimisers' own columns (OPTIMIZER_HISTORY)
    **{name: COUNT_RANGE for name in ("generation", "population")},
    **{f"p{k}": (0.0, 1.0) for k in range(1, 5)},
    **{name: None for k in range(1, 5) for name in (f"CR{k}", f"F{k}")},
    **{name: None for name in ("F_mean", "CR_mean")},
}
#: The largest magnitude of a number read back where READ_BACK allows any: the score of a
#: gait whose terms are not finite is the largest gaitlab writes.
READ_BACK_MAGNITUDE = NONFINITE_SCORE
#: What a text column gaitlab reads back may hold: a result row is always a complete run
#: (a failed job leaves a ``failed/`` record instead).
READ_BACK_TEXT: dict[str, tuple[str, ...]] = {"status": ("complete",)}
#: The columns gaitlab reads back that hold true or false (or null).
READ_BACK_BOOLEAN = frozenset((*BOOLEAN_TERMS, "best_score_feasible", "searched"))
#: The most rows of a table gaitlab reads back (a sweep's results hold at most 100,000
#: jobs' rows; a trajectory some thousands).
READ_BACK_ROWS = 1_000_000
#: The read-back columns that may not be null.
READ_BACK_REQUIRED = frozenset(
    (*PARAM_COLUMNS, *R_COLUMNS, "desired_step_length", "score", "evaluations", "generation")
)
#: Optimiser-specific history columns, present (null where unused) in every history file so
#: that a sweep's history/ directory reads as one dataset.
OPTIMIZER_HISTORY = (
    *(f"{k}{j}" for k in ("p", "CR", "F") for j in range(1, 5)),
    "F_mean",
    "CR_mean",
    "population",
)


def param_columns(n: int, prefix: str = "x") -> tuple[str, ...]:
    """Column names of an n-vector: x1..xn (PARAM_COLUMNS for the gait's 11)."""
    return tuple(f"{prefix}{k}" for k in range(1, n + 1))


def terms_row(terms: dict[str, np.ndarray], index: int = 0) -> dict[str, object]:
    """One candidate's score, terms and measures as plain Python values (NaN for a term the
    objective does not have, such as f1 of a benchmark function), then the terms of
    ``ADDED_TERM_COLUMNS`` that the objective has."""
    row: dict[str, object] = {}
    added = [key for key in ADDED_TERM_COLUMNS if key in terms]
    for key in (*TERM_COLUMNS, *added):
        if key not in terms:
            row[key] = float("nan")
            continue
        value = terms[key][index]
        row[key] = bool(value) if key in BOOLEAN_TERMS else float(value)
    return row


def vector_columns(names: tuple[str, ...], values: np.ndarray) -> dict[str, float]:
    """Named columns for the entries of a vector."""
    return {name: float(v) for name, v in zip(names, np.ravel(values), strict=True)}


def trajectory_frame(sim: CycleSimulation, index: int = 0) -> pd.DataFrame:
    """The time series of one candidate of a simulation (see the module docstring)."""
    import pandas as pd  # here, not at the top: see gaitlab.io's module docstring

    return pd.DataFrame(trajectory_columns(sim, index))


def trajectory_columns(sim: CycleSimulation, index: int = 0) -> dict[str, np.ndarray]:
    """``trajectory_frame``'s columns."""
    traj, kin = sim.trajectories, sim.kinematics
    columns: dict[str, np.ndarray] = {"t": traj.t}
    for j, joint in enumerate(JOINTS):
        columns[f"theta_{joint}"] = traj.theta[j, index]
        columns[f"omega_{joint}"] = traj.omega[j, index]
        columns[f"alpha_{joint}"] = traj.alpha[j, index]
    columns["zmp_y"] = kin.zmp_y[index]
    columns["swing_foot_y"] = kin.swing_y[index]
    columns["swing_foot_z"] = kin.swing_z[index]
    columns["trunk_vy"] = kin.trunk_vy[index]
    columns["support"] = np.where(sim.support_right, "right", "left")
    return columns


def torque_columns(torques: JointTorques, index: int = 0) -> dict[str, np.ndarray]:
    """tau_<joint> and power_<joint> columns of one candidate (trajectory.parquet)."""
    columns: dict[str, np.ndarray] = {}
    for j, joint in enumerate(JOINTS):
        columns[f"tau_{joint}"] = torques.tau[j, index]
        columns[f"power_{joint}"] = torques.power[j, index]
    return columns


def history_frame(history: list[dict[str, object]]) -> pd.DataFrame:
    """Per-generation records; the optimisers' own columns are always present (null elsewhere)."""
    import pandas as pd  # here, not at the top: see gaitlab.io's module docstring

    frame = pd.DataFrame(history)
    for column in OPTIMIZER_HISTORY:
        if column not in frame:
            frame[column] = np.nan
    return frame
