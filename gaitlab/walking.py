"""Step-length adjustment (Section 5): Table 3, the R-factor search and walks from rest.

Pure numerics: no Hydra, no files.

* ``TABLE3`` and :func:`swing_height_lower` -- the lower bound of the maximum swing height per
  desired step length (Table 3), linearly interpolated; the upper bound stays 0.02 m.
* :class:`RFactorProblem` -- the batched objective of the R search (Section 5.1): the paper's
  objective of the steady gait of a fixed base vector X, scaled by the population's R rows.
* :func:`simulate_walk` -- consecutive commanded steps from rest (Sections 5.3 and 6.7), each
  with its own R factors (from a step-length mapper or given rows), the R values moving along
  the quintic of eqs. (34)-(35) at every landing.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from gaitlab import paper
from gaitlab.generators.base import Generator, RProfile
from gaitlab.objective import PaperObjective, simulate
from gaitlab.robot import LegAngles, PlanarBiped
from gaitlab.transitions import smooth_steps

#: Table 3: (step length, lower bound of the maximum swing height), both in metres.
TABLE3 = paper.TABLE3
#: The upper bound of the maximum swing height, the same for every step length (Section 5.2).
SWING_HEIGHT_UPPER = 0.02
#: Table 4's standing row: a 0 m step (R all 0) has no swing, so no lower bound. Between 0 and
#: 0.01 m the bound is interpolated linearly between this point and Table 3's first row.
STANDING = (0.0, 0.0)

#: Swing-foot heights (m) at or below this count as on the ground, below its negative as
#: through it (premature-landing test of ``simulate_walk``).
CONTACT_TOLERANCE = 1e-9
#: The swing foot has lifted off once its height exceeds this (m).
LIFT_OFF_HEIGHT = 1e-6
#: An R row whose factors are all at most this is standing at rest (Table 4's 0 m row).
REST_R = 1e-9


def swing_height_lower(step_length: Any) -> np.ndarray | float:
    """Table 3's lower bound of the maximum swing height (m) for step lengths in [0, 0.05] m.

    Linear interpolation of Table 3 (exactly 0.005 + 0.1 * step on [0.01, 0.05]), with the
    standing row 0 m -> 0 m below 0.01 m. Returns a float for a scalar input. Raises
    ValueError outside [0, 0.05] m.
    """
    x = np.asarray(step_length, dtype=float)
    points = np.array((STANDING, *TABLE3))
    lo, hi = points[0, 0], points[-1, 0]
    if not np.all(np.isfinite(x)) or np.any((x < lo - 1e-12) | (x > hi + 1e-12)):
        bad = x[~(np.isfinite(x) & (x >= lo - 1e-12) & (x <= hi + 1e-12))].ravel()[0]
        raise ValueError(f"step length {bad:.6g} m is outside Table 3's range [{lo:g}, {hi:g}] m")
    out = np.interp(x, points[:, 0], points[:, 1])
    return float(out) if out.ndim == 0 else out


def step_objective_settings(step_length: float) -> dict[str, float]:
    """Objective keyword arguments for a desired step length: S6's target and Table 3's lower
    bound of S7's band (the upper bound stays the objective's, 0.02 m in the paper)."""
    return {
        "desired_step_length": float(step_length),
        "swing_height_lower": swing_height_lower(step_length),
    }


# -- the R search ---------------------------------------------------------------------------


class RFactorProblem:
    """The batched objective of the R search for one desired step length (Section 5.1).

    ``objective`` is a ``PaperObjective`` built for the desired step length (S6) and its
    swing-height band (S7; see ``step_objective_settings``). Calling the problem on a
    population of R rows (P, 4), in Table 4's order (hs_support, ks_support, hs_swing,
    ks_swing), returns the P scores of the steady gait of the base vector ``X`` with those
    factors; rows whose support and swing values differ move along the quintic transitions
    at each landing (``Generator.steady_profile``). ``lower`` and ``upper`` are the search box
    of every R factor.
    """

    def __init__(
        self, objective: PaperObjective, X: Any, lower: float = 0.0, upper: float = 1.0
    ) -> None:
        X = np.asarray(X, dtype=float)
        if X.shape != (11,) or not np.all(np.isfinite(X)):
            raise ValueError(f"X must hold 11 finite gait parameters, got shape {X.shape}")
        if not (np.isfinite(lower) and np.isfinite(upper) and lower < upper):
            raise ValueError(f"the R search box needs finite lower < upper, got [{lower}, {upper}]")
        self.objective = objective
        self.X = X
        self.lower = np.full(4, float(lower))
        self.upper = np.full(4, float(upper))
        self.evaluations = 0
        self.first_feasible: int | None = None

    @property
    def desired_step_length(self) -> float:
        """S6's target (m)."""
        return self.objective.desired_step_length

    @property
    def band(self) -> tuple[float, float]:
        """S7's band of the maximum swing height (m)."""
        return self.objective.swing_height_lower, self.objective.swing_height_upper

    def evaluate(self, R: Any) -> dict[str, np.ndarray]:
        """Every term of the objective for each R row (see ``PaperObjective.evaluate``)."""
        R = np.atleast_2d(np.asarray(R, dtype=float))
        if R.ndim != 2 or R.shape[1] != 4:
            raise ValueError(f"R must have shape (P, 4), got {R.shape}")
        X = np.broadcast_to(self.X, (R.shape[0], 11))
        return self.objective.evaluate(X, R)

    def __call__(self, R: np.ndarray) -> np.ndarray:
        """Scores of a population of R rows (P x 4 -> P), for the optimisers."""
        terms = self.evaluate(R)
        feasible = terms["feasible"]
        if self.first_feasible is None and feasible.any():
            self.first_feasible = self.evaluations + int(np.argmax(feasible)) + 1
        self.evaluations += len(feasible)
        return terms["score"]


# -- walks from rest ------------------------------------------------------------------------


@dataclass
class StepRecord:
    """One step of a walk. Lengths in m, times in s.

    ``start`` is the landing (or t0 = 0 for step 0) that begins the step, ``end`` the landing
    that ends it. ``achieved`` is the swing foot's forward position relative to the support
    sole at ``end``; ``landing_height`` its height there. ``max_swing_height`` and
    ``min_clearance`` are the swing foot's highest and lowest heights at the samples strictly
    between ``start`` and ``end`` (nan if there are none). ``lifted`` says whether the swing
    foot rose above ``LIFT_OFF_HEIGHT``; ``premature_landing`` is defined in the function of
    that name.
    """

    step: int
    support: str
    start: float
    end: float
    commanded: float
    R: np.ndarray
    achieved: float
    landing_height: float
    max_swing_height: float
    min_clearance: float
    lifted: bool
    premature_landing: bool
    zmp_min: float
    zmp_max: float

    @property
    def max_abs_zmp(self) -> float:
        """The largest |ZMP_y| of the step (m, from the support foot's centre)."""
        return max(abs(self.zmp_min), abs(self.zmp_max))

    @property
    def error(self) -> float:
        """Achieved minus commanded step length (m)."""
        return self.achieved - self.commanded


@dataclass
class WalkResult:
    """A simulated walk: per-sample arrays (length T) and one ``StepRecord`` per step.

    ``theta``, ``omega``, ``alpha`` have shape (6, T) (joints in ``JOINTS`` order); ``zmp_y``
    is measured from the support foot's centre, ``swing_y`` / ``swing_z`` from the support
    sole. World positions (y forward from the initial support foot's sole): ``support_world_y``
    of the support sole, ``swing_world_y`` of the swing sole, ``zmp_world_y``, ``hip_world_y``.
    ``support_right`` is True where the right foot supports; ``step`` the index of the step in
    progress, ``commanded`` and ``achieved`` its commanded and achieved lengths. ``R`` holds
    the R factors of the right hip, right knee, left hip and left knee (4, T).
    """

    t: np.ndarray
    theta: np.ndarray
    omega: np.ndarray
    alpha: np.ndarray
    R: np.ndarray
    zmp_y: np.ndarray
    swing_y: np.ndarray
    swing_z: np.ndarray
    trunk_vy: np.ndarray
    support_right: np.ndarray
    step: np.ndarray
    commanded: np.ndarray
    achieved: np.ndarray
    support_world_y: np.ndarray
    swing_world_y: np.ndarray
    zmp_world_y: np.ndarray
    hip_world_y: np.ndarray
    steps: list[StepRecord]

    @property
    def achieved_steps(self) -> np.ndarray:
        """Achieved step length of each step (m)."""
        return np.array([s.achieved for s in self.steps])

    @property
    def max_swing_heights(self) -> np.ndarray:
        """Maximum swing-foot height of each step (m)."""
        return np.array([s.max_swing_height for s in self.steps])

    @property
    def min_clearances(self) -> np.ndarray:
        """Minimum swing-foot height strictly inside each step (m)."""
        return np.array([s.min_clearance for s in self.steps])

    @property
    def max_abs_zmp(self) -> float:
        """The largest |ZMP_y| of the whole walk (m)."""
        return float(np.abs(self.zmp_y).max())

    @property
    def premature_landing(self) -> bool:
        """Whether any step lands prematurely."""
        return any(s.premature_landing for s in self.steps)


def _samples(duration: float, dt: float, what: str) -> int:
    n = duration / dt
    if abs(n - round(n)) > 1e-6 or round(n) < 1:
        raise ValueError(f"dt = {dt} s must divide {what} ({duration:g} s)")
    return int(round(n))


def walk_samples(generator: Generator, dt: float) -> tuple[int, int]:
    """Samples of the initial phase [0, t2] and of one step; ValueError unless dt divides both."""
    if not (np.isfinite(dt) and dt > 0):
        raise ValueError(f"dt must be a positive number of seconds, got {dt}")
    return (
        _samples(generator.t2, dt, "t2"),
        _samples(0.5 * generator.period, dt, "the step duration"),
    )


def premature_landing(
    heights: np.ndarray,
    forward: np.ndarray,
    toe_off_height: float,
    landing_position: float,
    landing_tolerance: float = 1e-3,
) -> tuple[bool, bool]:
    """Whether a swing lands prematurely, and whether the foot lifted off at all.

    ``heights`` and ``forward`` are the swing foot's height and forward position (m, from
    the support sole) at the samples strictly between the step's start and its landing
    instant; ``toe_off_height`` its height when the step starts (minus the previous
    landing's height error; 0 from rest), ``landing_position`` where it lands.

    Until lift-off (the first height above ``LIFT_OFF_HEIGHT``) the foot must not sink below
    the ground and below its toe-off height (by more than ``CONTACT_TOLERANCE``); after
    lift-off it must not be on the ground (height at or below ``CONTACT_TOLERANCE``) while it
    is more than ``landing_tolerance`` short of (or past) its landing position. Either is a
    premature landing. A foot that lands up to the landing tolerance below the ground crosses
    the ground just before the landing instant, within a fraction of a millimetre of its
    landing position: that is the landing error of S9, not a premature landing, and the
    verdict does not depend on the sampling period there. A foot that never lifts (a 0 m
    step, R all 0) lands prematurely only if it sinks into the ground.
    """
    heights = np.asarray(heights, dtype=float)
    forward = np.asarray(forward, dtype=float)
    if heights.size == 0:
        return False, False
    lifted_at = np.flatnonzero(heights > LIFT_OFF_HEIGHT)
    first = int(lifted_at[0]) if lifted_at.size else heights.size
    sinking = heights[:first] < min(0.0, toe_off_height) - CONTACT_TOLERANCE
    short = np.abs(forward[first:] - landing_position) > landing_tolerance
    contact = (heights[first:] <= CONTACT_TOLERANCE) & short
    return bool(sinking.any() or contact.any()), bool(lifted_at.size)


def walk_R_rows(mapper_or_R_rows: Any, steps: np.ndarray) -> np.ndarray:
    """The R row (hs_support, ks_support, hs_swing, ks_swing) of each commanded step.

    ``mapper_or_R_rows`` is a fitted step-length mapper (anything with ``predict``; its
    ValueError for a step outside its range propagates) or an (n, 4) array of rows.
    """
    if hasattr(mapper_or_R_rows, "predict"):
        rows = np.asarray(mapper_or_R_rows.predict(steps), dtype=float)
    else:
        rows = np.atleast_2d(np.asarray(mapper_or_R_rows, dtype=float))
    if rows.shape != (steps.size, 4) or not np.all(np.isfinite(rows)):
        raise ValueError(
            f"need one finite R row of 4 values per step ({steps.size} x 4), got {rows.shape}"
        )
    return rows


@dataclass(frozen=True)
class StartStop:
    """When each leg's R transition runs in a step from rest and in the step back to rest.

    Times in s from the step's start (the landing that begins it). From rest (the previous
    step's R row all 0: both legs straight at ch, ck), moving every joint at once pushes the
    swing foot 0.8 mm into the ground before it lifts (at rest the shank leans forward,
    ch + ck < 0, so the first knee flexion lengthens the leg). So the first step runs each
    joint's quintic (eqs. 34-35) with its own (delay, duration): the support knee at once,
    then the swing knee, then both hips -- the swing foot stays on or above the ground until
    it lifts. Back to rest (the step's row all 0), the swing leg keeps its swing R and folds
    to rest over the step's last ``generator.transition`` seconds, ending at the landing, so
    it does not touch down early. Other steps: every joint at the step's start (Section 5.3).
    The defaults were tuned on the paper's gait with the FIS fitted on Table 4 (checked at
    dt = 0.01, 0.001 and 0.00025 s; tests/test_walking.py).
    """

    support_hip: tuple[float, float] = (0.2, 0.4)
    support_knee: tuple[float, float] = (0.0, 0.4)
    swing_hip: tuple[float, float] = (0.2, 0.4)
    swing_knee: tuple[float, float] = (0.11, 0.205)
    fold_at_stop: bool = True

    def __post_init__(self) -> None:
        for name in ("support_hip", "support_knee", "swing_hip", "swing_knee"):
            delay, duration = getattr(self, name)
            if not (delay >= 0 and duration > 0):
                raise ValueError(f"start-from-rest {name} needs delay >= 0 and duration > 0")


def _schedule(
    t: np.ndarray, values: np.ndarray, starts: np.ndarray, durations: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """values[0], then a quintic to values[j] from starts[j - 1] over durations[j - 1]."""
    total = [np.full(t.shape, values[0]), np.zeros(t.shape), np.zeros(t.shape)]
    for j in range(1, values.size):
        step = smooth_steps(t, starts[j - 1 : j], values[None, j - 1 : j + 1], durations[j - 1])
        total[0] += step[0][0] - values[j - 1]
        total[1] += step[1][0]
        total[2] += step[2][0]
    return total[0], total[1], total[2]


def walk_profile(
    generator: Generator, t: np.ndarray, R_rows: np.ndarray, start_stop: StartStop | None = None
) -> RProfile:
    """R(t) of right hip, right knee, left hip and left knee over a walk (shape (4, 1, T)).

    Step j's support leg takes (R_hs_support, R_ks_support) of row j, its swing leg
    (R_hs_swing, R_ks_swing); the right leg supports in odd steps. At the start of every step
    j >= 1 (t2 + (j - 1) T/2) each leg moves along the quintic to its new values, timed by
    ``start_stop`` in a step from rest and a step back to rest (None: all at the start).
    """
    n = R_rows.shape[0]
    odd = (np.arange(n) % 2 == 1)[:, None]
    support, swing = R_rows[:, :2], R_rows[:, 2:]
    right = np.where(odd, support, swing)  # (n, 2): hip, knee
    left = np.where(odd, swing, support)
    switches = generator.t2 + 0.5 * generator.period * np.arange(n - 1)
    at_rest = np.all(np.abs(R_rows) <= REST_R, axis=1)
    rows = []
    for side, leg in (("right", right), ("left", left)):
        for k, joint in enumerate(("hip", "knee")):
            starts = switches.copy()
            durations = np.full(n - 1, generator.transition)
            for j in range(1, n):
                supports = (j % 2 == 1) == (side == "right")
                if start_stop is None:
                    continue
                if at_rest[j - 1] and not at_rest[j]:
                    role = "support" if supports else "swing"
                    delay, durations[j - 1] = getattr(start_stop, f"{role}_{joint}")
                    starts[j - 1] += delay
                elif at_rest[j] and not supports and start_stop.fold_at_stop:
                    starts[j - 1] += 0.5 * generator.period - generator.transition
            rows.append(_schedule(t, leg[:, k], starts, durations))
    value, d1, d2 = (np.stack([row[i] for row in rows])[:, None, :] for i in range(3))
    return RProfile(value, d1, d2)


def simulate_walk(
    robot: PlanarBiped,
    generator: Generator,
    X: Any,
    steps: Any,
    mapper_or_R_rows: Any,
    dt: float = 0.01,
    landing_tolerance: float = 1e-3,
    start_stop: StartStop | None = StartStop(),  # noqa: B008 - frozen, shared safely
) -> WalkResult:
    """Consecutive commanded steps from rest, with the support foot accumulated in the world.

    Timeline: ``steps[0]`` is the initial phase [0, t2] (left support; the right foot lands
    at t2). ``steps[0] = 0`` starts at rest: R all 0, both legs at ch, ck, feet together.
    Step j >= 1 spans (t2 + (j - 1) T/2, t2 + j T/2] and ends with a landing; the right leg
    supports in odd steps, the left in even ones (as in the steady cycle). At the start of
    step j each leg's R values move along the quintic (``generator.transition``, 0.4 s) to
    step j's R row (``walk_R_rows``): the support leg to the support values, the swing leg
    to the swing values; a step from rest and a step back to rest are timed by
    ``start_stop`` (``StartStop``; None moves every joint at the step's start). At a
    landing instant the landing foot is still the swing foot; after it, it is the support
    foot, whose world position is the old support's plus the swing foot's forward position
    at the landing.

    Premature landing (per step, see ``premature_landing``): before the landing instant the
    swing foot sinks into the ground before lifting off, or is on the ground after lift-off
    while more than ``landing_tolerance`` (the objective's S6/S9 tolerance, 1 mm) from its
    landing position. The landing instant itself is judged by ``landing_height`` (S9).
    Samples are every ``dt``, so a contact shorter than dt can go unseen;
    ``min_clearance`` reports the margin.
    """
    X = np.asarray(X, dtype=float)
    if X.shape != (11,):
        raise ValueError(f"X must hold the 11 gait parameters, got shape {X.shape}")
    steps = np.atleast_1d(np.asarray(steps, dtype=float))
    if steps.ndim != 1 or steps.size == 0:
        raise ValueError("the walk needs at least one commanded step")
    if not np.all(np.isfinite(steps)):
        raise ValueError("commanded step lengths must be finite")
    R_rows = walk_R_rows(mapper_or_R_rows, steps)
    n = steps.size
    n0, m = walk_samples(generator, dt)
    n_samples = n0 + (n - 1) * m + 1
    idx = np.arange(n_samples)
    t = dt * idx
    step = np.where(idx <= n0, 0, -((n0 - idx) // m))  # ceil((i - n0) / m) after t2
    support_right = step % 2 == 1
    ends = n0 + m * np.arange(n)  # the landing sample of each step
    starts = np.concatenate([[0], ends[:-1]])

    profile = walk_profile(generator, t, R_rows, start_stop)
    sim = simulate(robot, generator, X[None, :], t, support_right, profile)
    traj, kin = sim.trajectories, sim.kinematics
    zmp, swing_y, swing_z = kin.zmp_y[0], kin.swing_y[0], kin.swing_z[0]

    achieved_steps = swing_y[ends]
    support_y = np.concatenate([[0.0], np.cumsum(achieved_steps)[:-1]])  # per step
    support_world_y = support_y[step]
    # The hip relative to the support sole, from the support leg's shank and thigh.
    hip_idx, knee_idx = np.where(support_right, 0, 3), np.where(support_right, 1, 4)
    cols = np.arange(n_samples)
    thigh = traj.theta[hip_idx, 0, cols]
    shank = thigh + traj.theta[knee_idx, 0, cols]
    hip_y = robot.segment_length("shank") * np.sin(shank) + robot.segment_length("thigh") * np.sin(
        thigh
    )

    records = []
    for j in range(n):
        inside = slice(starts[j] + 1, ends[j])  # strictly between the step's landings
        heights = swing_z[inside]
        window = slice(starts[j] if j == 0 else starts[j] + 1, ends[j] + 1)
        landing_height = float(swing_z[ends[j]])
        toe_off = 0.0 if j == 0 else -float(swing_z[starts[j]])
        premature, lifted = premature_landing(
            heights, swing_y[inside], toe_off, float(achieved_steps[j]), landing_tolerance
        )
        records.append(
            StepRecord(
                step=j,
                support="right" if j % 2 == 1 else "left",
                start=float(t[starts[j]]),
                end=float(t[ends[j]]),
                commanded=float(steps[j]),
                R=R_rows[j].copy(),
                achieved=float(achieved_steps[j]),
                landing_height=landing_height,
                max_swing_height=float(heights.max()) if heights.size else float("nan"),
                min_clearance=float(heights.min()) if heights.size else float("nan"),
                lifted=lifted,
                premature_landing=premature,
                zmp_min=float(zmp[window].min()),
                zmp_max=float(zmp[window].max()),
            )
        )

    return WalkResult(
        t=t,
        theta=traj.theta[:, 0],
        omega=traj.omega[:, 0],
        alpha=traj.alpha[:, 0],
        R=profile.value[:, 0],
        zmp_y=zmp,
        swing_y=swing_y,
        swing_z=swing_z,
        trunk_vy=kin.trunk_vy[0],
        support_right=support_right,
        step=step,
        commanded=steps[step],
        achieved=achieved_steps[step],
        support_world_y=support_world_y,
        swing_world_y=support_world_y + swing_y,
        zmp_world_y=support_world_y + zmp,
        hip_world_y=support_world_y + hip_y,
        steps=records,
    )


def world_link_positions(
    robot: PlanarBiped, theta: np.ndarray, support_right: np.ndarray, support_world_y: Any
) -> dict[str, np.ndarray]:
    """Joint positions (y, z) in the world over a walk, shape (T, 2) each, for stick figures.

    ``theta`` is (6, T) in ``JOINTS`` order; keys as ``PlanarBiped.link_positions``, shifted
    forward by the support sole's world position.
    """
    theta = np.asarray(theta, dtype=float)
    support_right = np.asarray(support_right, dtype=bool)

    def leg(hip: int, knee: int) -> tuple[np.ndarray, np.ndarray]:
        return theta[hip], theta[hip] + theta[knee]

    (r_thigh, r_shank), (l_thigh, l_shank) = leg(0, 1), leg(3, 4)
    zero = np.zeros((1, theta.shape[1]))

    def angles(thigh: np.ndarray, shank: np.ndarray) -> LegAngles:
        return LegAngles(thigh[None, :], zero, zero, shank[None, :], zero, zero)

    support = angles(
        np.where(support_right, r_thigh, l_thigh), np.where(support_right, r_shank, l_shank)
    )
    swing = angles(
        np.where(support_right, l_thigh, r_thigh), np.where(support_right, l_shank, r_shank)
    )
    offset = np.stack([np.asarray(support_world_y, dtype=float), np.zeros(theta.shape[1])], axis=-1)
    return {k: v[0] + offset for k, v in robot.link_positions(support, swing).items()}
