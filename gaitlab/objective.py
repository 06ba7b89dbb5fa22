"""The paper's objective (Section 4.1): fitness f1, f2, constraints S1-S9 and the score.

``PaperObjective`` scores a whole population at once (a P x 11 array in, arrays of length P
out), in the manner of pymoo's ``Problem._evaluate``. One gait cycle sampled every ``dt``
seconds is the evaluation window; dt must divide the step duration t5 - t2, so the landing
instants are samples and step length, strike velocity and landing height do not depend on
dt. At a landing sample the landing foot is still the swing foot (as in S9 of eq. 22). The
sums of S1, S4, S5, S7 and S8 run over the samples, as printed, and so scale with 1/dt for an
infeasible gait.

Feasibility: S1-S5 and S7 at most ``feasibility_tolerance``; S8 too, leaving out the landing
samples, where a foot below the ground is a landing error judged (with S9) against
``landing_tolerance``, like the step-length error S6.

The steady gait is symmetric: the left leg repeats the right one half a cycle later, and the
second step of the cycle (left support) repeats the first (right support) with the legs'
roles swapped. The objective therefore simulates the right-support step (t2, t5] alone --
the right leg over the whole cycle provides both its support and, shifted by half a cycle,
the left leg's swing -- and obtains each full-cycle sum as twice the step's. ``simulate``
computes the whole cycle with both legs (for trajectories, plots and tests).

Two paths compute the terms: a compiled kernel (``gaitlab.kernel``, numba,
``backend="numba"``) and numpy (``backend="numpy"``), the reference, which the kernel matches
to about 1e-12 relative. Both hand the same raw terms to one function that forms the score
and feasibility. The default, ``backend="auto"``, takes the kernel on grids of at least
``KERNEL_MIN_SAMPLES`` samples a cycle (dt <= 0.002 s), where it is 7-11 times faster, and
numpy on coarser ones, where a whole search takes less time than loading numba (about 0.45 s
a process). Without numba the objective falls back to numpy and logs it once.
"""

from __future__ import annotations

import functools
import logging
from dataclasses import dataclass
from types import ModuleType

import numpy as np

from gaitlab.continuous import control_reach, interval_extrema, window_intervals
from gaitlab.errors import InvalidValue, check_number, check_numbers
from gaitlab.generators.base import GaitTrajectories, Generator, RProfile
from gaitlab.limits import PARAMETER_RANGE
from gaitlab.registry import objectives
from gaitlab.robot import Kinematics, PlanarBiped
from gaitlab.terms import (
    CONSTRAINT_WEIGHTS,
    CONTINUOUS,
    CONTINUOUS_WEIGHTS,
    FITNESS_WEIGHTS,
    MEASURES,
    TERMS,
)

#: The score of a gait whose evaluation is not finite (NaN or infinite terms): worse than any
#: finite gait's with weights within ``MAX_WEIGHT``. Such a gait is infeasible, ``finite`` is
#: False, and its non-finite terms hold this value too, so no result table holds a NaN.
NONFINITE_SCORE = 1e30
#: Largest accepted weight of eq. (24) and |offset| of eq. (23).
MAX_WEIGHT = 1e12
#: Largest accepted length (m) of the objective's targets, bands and foot.
MAX_LENGTH = 1.0
#: What ``PaperObjective(backend=...)`` accepts.
BACKENDS = ("auto", "numba", "numpy")
#: ``backend="auto"`` compiles from this many samples a cycle (dt <= 0.002 s) on.
KERNEL_MIN_SAMPLES = 1000
#: The constraints of eqs. (15)-(22) that are sums over the samples, and so scale with 1/dt.
SAMPLED_SUMS = ("S1", "S4", "S5", "S7", "S8")
#: The sampling period (s) on which the paper's weights were set (Section 4); in continuous
#: time the sums of ``SAMPLED_SUMS`` are taken as Riemann sums on it, sum * dt / REFERENCE_DT.
REFERENCE_DT = 0.01

logger = logging.getLogger(__name__)


@functools.cache
def compiled_kernel() -> ModuleType | None:
    """``gaitlab.kernel`` (importing numba), or None, logged once, where numba is missing."""
    try:
        from gaitlab import kernel
    except ImportError as exc:
        logger.warning("numba is not available (%s); the objective evaluates with numpy", exc)
        return None
    return kernel


@dataclass
class CycleSimulation:
    """A whole cycle of a population: trajectories, kinematics and the support leg."""

    trajectories: GaitTrajectories
    kinematics: Kinematics
    support_right: np.ndarray


@dataclass(frozen=True)
class IntervalLayout:
    """Where the continuous-time checks of ``PaperObjective`` find each interval in their
    array of a population's sole and knee samples: the lengths of each row's segments of
    samples of one threshold (the sole's before, in and after the clearance window, the
    knee's), which of the array's intervals are ones (not from a row's last sample to the
    next row's first), where each row starts, the window's whole intervals w0..w1 - 1 and
    where its samples w0..w1 (and w0 + 1..w1) start and end in each sole row (``reduceat``
    spans), the starts of its partial ends in every row, and their fractions, followed by
    those of whole intervals."""

    segments: np.ndarray
    intervals: np.ndarray
    row_starts: np.ndarray
    window: tuple[int, int]
    window_spans: np.ndarray
    edge_starts: np.ndarray
    fractions: np.ndarray


def simulate(
    robot: PlanarBiped,
    generator: Generator,
    X: np.ndarray,
    t: np.ndarray,
    support_right: np.ndarray,
    R: np.ndarray | RProfile | None = None,
) -> CycleSimulation:
    """Trajectories and kinematics of a population at the samples ``t`` (both legs).

    ``support_right`` (T,) says which foot is on the ground at each sample; the other foot
    is the swing foot, and the kinematics are relative to the support sole.
    """
    traj = generator.trajectories(X, t, R)
    right, left = traj.leg("right"), traj.leg("left")
    pick = {
        k: (
            np.where(support_right, getattr(right, k), getattr(left, k)),
            np.where(support_right, getattr(left, k), getattr(right, k)),
        )
        for k in vars(right)
    }
    support = type(right)(**{k: v[0] for k, v in pick.items()})
    swing = type(right)(**{k: v[1] for k, v in pick.items()})
    return CycleSimulation(traj, robot.kinematics(*robot.directions(support, swing)), support_right)


def step_directions(leg: np.ndarray, n_step: int) -> np.ndarray:
    """The (3, 4, P, n_step) directions (angle, rate, acceleration) of the step from the right
    leg's (3, 2, P, 2 n_step) hip/knee trajectory over ``right_leg_times`` (its support half,
    then its swing half): support shank, support thigh, swing thigh, swing shank (a shank's
    direction is hip + knee), as ``PlanarBiped.kinematics`` takes them."""
    support, swing = leg[..., :n_step], leg[..., n_step:]
    directions = np.empty((3, 4, *support.shape[2:]))
    np.add(support[:, 0], support[:, 1], out=directions[:, 0])
    directions[:, 1] = support[:, 0]
    directions[:, 2] = swing[:, 0]
    np.add(swing[:, 0], swing[:, 1], out=directions[:, 3])
    return directions


def finite_terms(terms: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
    """Mark gaits whose terms are not all finite: ``finite`` False, infeasible, and each of
    their non-finite values (score included) replaced by ``NONFINITE_SCORE``.

    The score and the paper's terms are checked; a term an objective adds must enter its
    score (as the torque objective's do), so that a non-finite one shows there, and is
    replaced alike.
    """
    values = np.stack([terms[key] for key in ("score", *TERMS, *MEASURES[:4])])
    finite = np.isfinite(values).all(axis=0)
    terms["finite"] = finite
    if not finite.all():
        for key, value in terms.items():
            if key not in ("feasible", "finite"):
                terms[key] = np.where(np.isfinite(value), value, NONFINITE_SCORE)
        terms["feasible"] = terms["feasible"] & finite
    return terms


@objectives.register("paper")
class PaperObjective:
    """Eqs. (13)-(24) over one gait cycle, batched over a population.

    Parameters
    ----------
    robot, generator:
        The biped model and the trajectory generator.
    dt:
        Sampling period of the evaluation grid (s); must divide the gait period.
    desired_step_length:
        Desired step length of S6 (m); 0.05 in Section 4.
    swing_height_lower, swing_height_upper:
        The band of the maximum swing-foot height of S7 (m); [0.01, 0.02] in Section 4,
        Table 3's lower bounds for shorter steps.
    swing_height_desired:
        H_desired of eq. (21), which the paper leaves undefined (m); null takes the middle
        of the band.
    safety_factor:
        Margin of S1 (eq. 15), m; None takes the generator's ``paper_safety_factor``
        (0.01 for the modified CPG, 0 for the original GAOFSF, Section 6.5).
    foot_length:
        Length of the foot sole (m); the support polygon is +-foot_length/2 (Section 6.3).
    fitness_weights, constraint_weights:
        omega_o and omega_p of eq. (24).
    offset:
        The constant of eq. (23), -1200.
    feasibility_tolerance:
        S1-S5, S7 and S8 at or below this count as zero.
    landing_tolerance:
        S6 and S9 (m) at or below this count as met (default 1 mm).
    lower, upper:
        The search box of every parameter ([-1, 1] in Section 4.3).
    backend:
        ``"numba"``: the compiled kernel (numpy where numba is unavailable); ``"numpy"``: the
        reference implementation; ``"auto"``: the kernel from ``KERNEL_MIN_SAMPLES`` samples
        a cycle on, numpy below.
    threads:
        Threads of the compiled kernel, over candidates (1: sweeps scale by processes).
    continuous_time:
        False (the paper's definition): every constraint is judged at the samples. True: the
        swing sole and the knee are also judged between the samples (gaitlab.continuous),
        so that neither feasibility nor the score depends on dt: ``max_swing_height`` (S7's
        band) is the continuous maximum; the constraints ``sole_penetration`` (the sole's
        deepest point below the floor beyond the landing's own depth, eq. 22; it judges S8's
        feasibility) and ``knee_overextension`` (the knee's most negative angle, eq. 18)
        enter the score with ``continuous_weights`` and must be 0 for a feasible gait; and
        the sums over samples (``SAMPLED_SUMS``) are scaled by dt / ``REFERENCE_DT``, so
        they are the paper's at dt = 0.01 s and converge to its integrals as dt shrinks.
        S1 (the ZMP) and S4 (the hips' sides) stay judged at the samples.
    continuous_weights:
        Score per unit of each continuous-time constraint (``gaitlab.terms.CONTINUOUS``
        order: sole_penetration per m, knee_overextension per rad, clearance_deficit per m).
    """

    #: Candidates x samples per block of ``evaluate`` (keeps the arrays in cache).
    BLOCK_SAMPLES = 4096
    #: The objective's name in summary.parquet.
    name = "paper"

    def __init__(
        self,
        robot: PlanarBiped,
        generator: Generator,
        dt: float = 0.01,
        desired_step_length: float = 0.05,
        swing_height_lower: float = 0.01,
        swing_height_upper: float = 0.02,
        swing_height_desired: float | None = None,
        safety_factor: float | None = None,
        foot_length: float = 0.122,
        fitness_weights: tuple[float, ...] = FITNESS_WEIGHTS,
        constraint_weights: tuple[float, ...] = CONSTRAINT_WEIGHTS,
        offset: float = -1200.0,
        feasibility_tolerance: float = 1e-9,
        landing_tolerance: float = 1e-3,
        lower: float = -1.0,
        upper: float = 1.0,
        backend: str = "auto",
        threads: int = 1,
        continuous_time: bool = False,
        continuous_weights: tuple[float, ...] = tuple(CONTINUOUS_WEIGHTS.values()),
    ) -> None:
        if backend not in BACKENDS:
            raise ValueError(f"backend must be one of {', '.join(BACKENDS)}, got {backend!r}")
        if isinstance(threads, bool) or not isinstance(threads, int) or threads < 1:
            raise ValueError(f"threads must be an integer >= 1, got {threads!r}")
        period = generator.period
        dt = check_number("dt", dt, 0, period / 4, low_open=True, unit="s")
        steps = period / dt
        if abs(steps - round(steps)) > 1e-6:
            raise ValueError(f"dt must divide the gait period {period} s, got {dt}")
        m = MAX_LENGTH
        desired_step_length = check_number("desired_step_length", desired_step_length, 0, m)
        swing_height_lower = check_number("swing_height_lower", swing_height_lower, 0, m)
        swing_height_upper = check_number(
            "swing_height_upper", swing_height_upper, swing_height_lower, m, unit="m (>= lower)"
        )
        swing_height_desired = check_number(
            "swing_height_desired", swing_height_desired, 0, m, optional=True, unit="m"
        )
        foot_length = check_number("foot_length", foot_length, 0, m, low_open=True, unit="m")
        if safety_factor is None:
            safety_factor = generator.paper_safety_factor
        safety_factor = check_number(
            "safety_factor", safety_factor, 0, foot_length / 2, high_open=True, unit="m"
        )
        weights = (0, MAX_WEIGHT)
        fitness_weights = check_numbers("fitness_weights", fitness_weights, 2, *weights)
        constraint_weights = check_numbers("constraint_weights", constraint_weights, 9, *weights)
        self.robot = robot
        self.generator = generator
        self.dt = dt
        self.desired_step_length = desired_step_length
        self.swing_height_lower = swing_height_lower
        self.swing_height_upper = swing_height_upper
        self.swing_height_desired = (
            0.5 * (swing_height_lower + swing_height_upper)
            if swing_height_desired is None
            else swing_height_desired
        )
        self._desired_height_is_band_middle = swing_height_desired is None
        self.safety_factor = safety_factor
        self.foot_length = foot_length
        self.fitness_weights = np.asarray(fitness_weights, dtype=float)
        self.constraint_weights = np.asarray(constraint_weights, dtype=float)
        self.offset = check_number("offset", offset, -MAX_WEIGHT, MAX_WEIGHT)
        self.feasibility_tolerance = check_number(
            "feasibility_tolerance", feasibility_tolerance, 0, 1
        )
        self.landing_tolerance = check_number(
            "landing_tolerance", landing_tolerance, 0, m, unit="m"
        )
        lower = check_number("lower", lower, *PARAMETER_RANGE, unit="rad")
        upper = check_number("upper", upper, *PARAMETER_RANGE, unit="rad")
        if not lower < upper:
            raise InvalidValue("lower/upper", [lower, upper], f"lower < upper in {PARAMETER_RANGE}")
        self.lower = np.full(11, lower)
        self.upper = np.full(11, upper)
        self.backend = backend
        self.threads = threads
        self.continuous_time = bool(continuous_time)
        self.continuous_weights = dict(
            zip(
                CONTINUOUS,
                check_numbers("continuous_weights", continuous_weights, len(CONTINUOUS), *weights),
                strict=True,
            )
        )
        #: The clearance the swing sole must keep (m) over the part of the swing that starts
        #: and ends this long (s) after lift-off and before landing: none in the paper's
        #: objective (``WalkableObjective`` sets them).
        self.clearance = 0.0
        self.clearance_time: float | None = None
        self._kernel_inputs: dict[str, np.ndarray] | None = None
        self._layouts: dict[int, IntervalLayout] = {}

        g = generator
        if abs((g.t5 - g.t2) / dt - round((g.t5 - g.t2) / dt)) > 1e-6:
            raise ValueError(f"dt must divide the step duration t5 - t2 = {g.t5 - g.t2} s")
        n_step = int(round((g.t5 - g.t2) / dt))
        # The right leg over (t2, t5] (support) and (t2, t5] + T/2 (the left leg's swing);
        # the last sample of each half is the landing instant t5.
        support_times = g.t2 + dt * np.arange(1, n_step + 1)
        self.right_leg_times = np.concatenate([support_times, support_times + g.period / 2])
        self.n_step = n_step
        phase = np.mod(self.right_leg_times, g.period)
        # Eq. (17): on [t0, t3] the right hip must stay at or below ch, above it afterwards.
        self._hip_side = np.where(phase <= g.t3, 1.0, -1.0)

    @property
    def support_half_length(self) -> float:
        """L_y of eq. (15): half the foot sole (m)."""
        return 0.5 * self.foot_length

    def cycle_times(self) -> np.ndarray:
        """The regular samples of one whole cycle, [t0, t6) every dt."""
        return self.dt * np.arange(int(round(self.generator.period / self.dt)))

    def simulate(
        self, X: np.ndarray, R: np.ndarray | RProfile | None = None, t: np.ndarray | None = None
    ) -> CycleSimulation:
        """Both legs over the whole cycle (default ``cycle_times``), support switching at
        t2 and t5."""
        t = self.cycle_times() if t is None else np.asarray(t, dtype=float)
        support = self.generator.support_is_right(t)
        return simulate(self.robot, self.generator, X, t, support, R)

    def step_kinematics(
        self, X: np.ndarray, R: np.ndarray | None = None
    ) -> tuple[np.ndarray, Kinematics]:
        """The right leg over ``right_leg_times`` and the kinematics of the step [t2, t5].

        Returns the right leg's (3, 2, P, 2 n_step) hip/knee trajectory and the kinematics
        at the n_step samples of the step (the last is the landing at t5).
        """
        leg = self.generator.leg_trajectory(X, self.right_leg_times, "right", R)
        return leg, self.robot.kinematics(*step_directions(leg, self.n_step))

    def evaluate(
        self,
        X: np.ndarray,
        R: np.ndarray | None = None,
        desired_step_length: float | np.ndarray | None = None,
        swing_height_lower: float | np.ndarray | None = None,
    ) -> dict[str, np.ndarray]:
        """Every term of eqs. (13)-(24) for each candidate (rows of X), plus gait measures.

        ``R`` holds the four R factors (Table 4's order) for all candidates, shape (4,) or
        (P, 4); None means all 1 (Section 4). ``desired_step_length`` (S6) and
        ``swing_height_lower`` (S7) override the objective's own, per candidate (shape (P,))
        or for all; H_desired then follows the band's middle unless it was set explicitly.
        Returns arrays of length P: score, f1, f2, S1..S9, step_length, max_swing_height,
        zmp_min, zmp_max, feasible.
        """
        X = np.atleast_2d(np.asarray(X, dtype=float))
        if R is not None:
            R = np.broadcast_to(np.asarray(R, dtype=float), (X.shape[0], 4))
        targets = None
        if desired_step_length is not None or swing_height_lower is not None:
            targets = self._targets(X.shape[0], desired_step_length, swing_height_lower)
        if self._uses_kernel():
            terms = self._kernel_terms(X, R, targets)
        else:
            terms = self._numpy_terms(X, R, targets)
        return finite_terms(self._finish(terms))

    def _finish(self, terms: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
        """The score (eq. 23) and feasibility from the raw terms, alike for both paths."""
        S = np.stack([terms[f"S{k}"] for k in range(1, 10)])
        f = np.stack([terms["f1"], terms["f2"]])
        score = self.offset + self.fitness_weights @ f + self.constraint_weights @ S
        tol = self.feasibility_tolerance
        feasible = (
            (S[[0, 1, 2, 3, 4, 6]] <= tol).all(axis=0)
            & (self.landing_tolerance >= terms["S6"])
            & (self.landing_tolerance >= terms["S9"])
        )
        excess = np.maximum(S[[0, 1, 2, 3, 4, 6]] - tol, 0.0).sum(axis=0)
        excess += np.maximum(S[[5, 8]] - self.landing_tolerance, 0.0).sum(axis=0)
        if not self.continuous_time:  # else sole_penetration judges S8 between the samples
            feasible &= terms["S8"] - 2 * terms["landing_penetration"] <= tol
            excess += np.maximum(terms["S8"] - 2 * terms["landing_penetration"] - tol, 0.0)
        out = {"score": score}
        out.update({key: terms[key] for key in TERMS})
        out.update({key: terms[key] for key in MEASURES[:4]})
        if self.continuous_time:
            beyond = 0.0  # how far the continuous-time constraints exceed the tolerance
            for key in self._continuous_terms():
                out[key] = terms[key]
                out["score"] = out["score"] + self.continuous_weights[key] * terms[key]
                beyond = beyond + np.maximum(terms[key] - tol, 0.0)
            feasible = feasible & (beyond == 0.0)  # and NaN is not
            excess = excess + beyond
        out["feasible"] = feasible
        out["violation"] = excess
        return out

    def _continuous_terms(self) -> tuple[str, ...]:
        """The continuous-time constraints this objective adds (``gaitlab.terms``)."""
        if not self.continuous_time:
            return ()
        return CONTINUOUS if self.clearance_time is not None else CONTINUOUS[:2]

    def _targets(
        self, P: int, desired_step_length: object, swing_height_lower: object
    ) -> np.ndarray:
        """Per-candidate (desired step, band lower bound, H_desired), shape (3, P)."""

        def per_candidate(value: object, default: float) -> np.ndarray:
            value = default if value is None else value
            return np.broadcast_to(np.asarray(value, dtype=float), (P,))

        step = per_candidate(desired_step_length, self.desired_step_length)
        lower = per_candidate(swing_height_lower, self.swing_height_lower)
        if not np.all((lower >= 0) & (lower <= self.swing_height_upper)):
            raise ValueError("swing height band needs 0 <= lower <= upper")
        if self._desired_height_is_band_middle:
            desired = 0.5 * (lower + self.swing_height_upper)
        else:
            desired = np.full(P, self.swing_height_desired)
        return np.stack([step, lower, desired])

    # -- the numpy path (the reference) ----------------------------------------------------

    def _numpy_terms(
        self, X: np.ndarray, R: np.ndarray | None, targets: np.ndarray | None
    ) -> dict[str, np.ndarray]:
        """The raw terms by numpy, in blocks of candidates small enough for the CPU cache."""
        block = max(1, self.BLOCK_SAMPLES // self.n_step)
        if X.shape[0] <= block:
            return self._numpy_block(X, R, targets)
        parts = [
            self._numpy_block(
                X[i : i + block],
                None if R is None else R[i : i + block],
                None if targets is None else targets[:, i : i + block],
            )
            for i in range(0, X.shape[0], block)
        ]
        return {key: np.concatenate([part[key] for part in parts]) for key in parts[0]}

    def _numpy_block(
        self, X: np.ndarray, R: np.ndarray | None, targets: np.ndarray | None = None
    ) -> dict[str, np.ndarray]:
        if targets is None:
            step, lower = self.desired_step_length, self.swing_height_lower
            desired = self.swing_height_desired
        else:
            step, lower, desired = targets[0], targets[1], targets[2][:, None]
        leg, kin = self.step_kinematics(X, R)
        zmp, trunk_vy, height = kin.zmp_y, kin.trunk_vy, kin.swing_z
        land_y, land_z = kin.swing_y[:, -1], kin.swing_z[:, -1]

        # S7's band judges the continuous maximum (the samples' still in cache)
        terms = self._between_samples(leg, kin) if self.continuous_time else {}
        terms["f1"] = trunk_vy.std(axis=1)  # eq. (13)
        terms["f2"] = np.hypot(kin.swing_vy[:, -1], kin.swing_vz[:, -1])  # eq. (14)
        limit = self.support_half_length - self.safety_factor
        terms["S1"] = 2 * np.maximum(np.abs(zmp) - limit, 0).sum(axis=1)  # eq. (15)
        terms["S2"] = np.maximum(-trunk_vy.mean(axis=1), 0)  # eq. (16)
        terms["S3"] = np.maximum(-kin.swing_vy.mean(axis=1), 0)
        # Eq. (17): each hip on its own side of ch in each half-cycle. By symmetry the left
        # hip's share equals the right hip's, so the right hip over the cycle counts twice.
        hip = (leg[0, 0] - X[:, 9:10]) * self._hip_side  # > 0 where the hip is on the wrong side
        terms["S4"] = 2 * np.maximum(hip, 0).sum(axis=1)
        # Eq. (18): the left knee over the cycle is the right knee shifted by half a cycle.
        terms["S5"] = np.maximum(-leg[0, 1], 0).sum(axis=1)
        terms["S6"] = np.abs(step - land_y)  # eq. (19)
        penetration = np.maximum(-height, 0)
        terms["S8"] = 2 * penetration.sum(axis=1)  # eq. (22): the support sole is at 0
        terms["S9"] = 2 * np.abs(land_z)  # both landings, t2 and t5
        terms.update(
            step_length=land_y,
            zmp_min=zmp.min(axis=1),
            zmp_max=zmp.max(axis=1),
            # A foot below the ground at landing is a landing error (S9), not an S8 violation.
            landing_penetration=penetration[:, -1],
        )
        if not self.continuous_time:
            terms["max_swing_height"] = height.max(axis=1)
        max_height = terms["max_swing_height"]
        in_band = (max_height >= lower) & (max_height <= self.swing_height_upper)
        terms["S7"] = np.where(  # eqs. (20)-(21)
            in_band, 0.0, 2 * np.abs(desired - height).sum(axis=1)
        )
        if self.continuous_time and self.dt != REFERENCE_DT:
            for key in SAMPLED_SUMS:  # Riemann sums on the paper's grid
                terms[key] = terms[key] * (self.dt / REFERENCE_DT)
        return terms

    def _between_samples(self, leg: np.ndarray, kin: Kinematics) -> dict[str, np.ndarray]:
        """The continuous-time terms of the step (``continuous_time``), by cubic Hermite
        interpolation of the samples' values and closed-form rates (gaitlab.continuous).

        The swing sole over the step (t2, t5]: its intervals run from lift-off at t2, where
        by the gait's symmetry the lifting sole sits where the landing one lands, mirrored
        (position and velocity -(y, z)(t5) relative to the new support sole), to the landing
        at t5. The knee: the right leg's 2 n samples cover the whole cycle in order and
        wrap around (the sample after the last is the first, one period on).

        Every interval of the population is one column of one array (the sole's n, then
        the knee's 2 n); each sample's bound (its value -+ ``control_reach``, past which
        neither inner control point next to it lies) is compared with its row's threshold
        in one pass, and the quadratic is solved, in one call, only for the intervals with a
        sample whose bound reaches past what matters (below the floor and the lowest sample,
        above the highest sample, below straight knee, below the clearance) and for the
        clearance window's partial ends.
        """
        dt = self.dt
        z = kin.swing_z
        P, n = z.shape
        # The samples' values and rates, the sole's of every candidate (n + 1 a row, from
        # lift-off), then the knee's (2 n + 1, the first again at the end). Each interval
        # runs from a sample to the next of the flattened rows, so that every pass is over
        # one contiguous array; those from a row's last sample to the next one's first are
        # none, and never solved.
        T2 = leg.shape[-1]
        S = P * (n + 1)
        samples = np.empty((2, S + P * (T2 + 1)))
        sole = samples[:, :S].reshape(2, P, n + 1)
        knee = samples[:, S:].reshape(2, P, T2 + 1)
        sole[0, :, 1:] = z
        sole[1, :, 1:] = kin.swing_vz
        np.negative(z[:, -1], out=sole[0, :, 0])
        np.negative(kin.swing_vz[:, -1], out=sole[1, :, 0])
        knee[:, :, :T2] = leg[:2, 1]
        knee[:, :, T2] = leg[:2, 1, :, 0]
        value, rate = samples[0], samples[1]
        layout = self._interval_layout(P, n, T2)
        # Solve where an inner control point reaches below the floor and the lowest sample,
        # above the highest sample, below straight knee and its lowest sample, below the
        # clearance: none of these thresholds is above an interval's lower end or below its
        # upper end, so the interpolant passes them only where a control point does, and
        # that only where the bound of one of its samples (``control_reach``) does. Each
        # row's thresholds by its segments of samples (``_interval_layout``).
        lower = control_reach(rate, dt)
        upper = value[:S] + lower[:S]
        np.subtract(value, lower, out=lower)
        # Each row's lowest sample (the sole's, then the knee's), the sole's highest.
        lowest = np.minimum.reduceat(value, layout.row_starts)
        sole_high = np.maximum.reduceat(value[:S], layout.row_starts[:P])
        floors = np.minimum(lowest, 0.0)
        thresholds = np.empty(layout.segments.size)
        by_row = thresholds[: 3 * P].reshape(P, 3)
        by_row[:] = floors[:P, None]
        thresholds[3 * P :] = floors[P:]
        w0, w1 = layout.window
        if self.clearance_time is not None and w0 < w1:  # the window's samples w0..w1
            window_low = np.minimum.reduceat(value, layout.window_spans[0])[::2]
            np.maximum(floors[:P], np.minimum(window_low, self.clearance), out=by_row[:, 1])
        past = lower < np.repeat(thresholds, layout.segments)  # a sample's bound reaches
        past[:S] |= upper > np.repeat(sole_high, n + 1)
        need = past[:-1] | past[1:]  # an interval's, at either end
        need &= layout.intervals
        index = need.nonzero()[0]
        soles = np.count_nonzero(need[:S])  # the sole's intervals come first
        # the window's partial ends (with their fractions), then the intervals found
        edges = layout.edge_starts.size
        start = np.concatenate([layout.edge_starts, index]) if edges else index
        ends = start + 1
        p0, m0, p1, m1 = value[start], rate[start], value[ends], rate[ends]
        fractions = layout.fractions[:, : start.size] if edges else (None, None)
        solved_low, solved_high = interval_extrema(p0, m0, p1, m1, dt, *fractions)
        # Each solved interval's extremes to its row: its minimum in place of the sample
        # that ends it (no higher), its maximum by row.
        found = slice(edges, edges + soles)
        np.maximum.at(sole_high, index[:soles] // (n + 1), solved_high[found])
        if self.clearance_time is not None:  # the window's first sample, before it is lowered
            window = sole[0, :, w0].copy() if w0 < w1 else np.inf
            for e in range(0, edges, P):
                window = np.minimum(window, solved_low[e : e + P])
        value[ends[edges:]] = solved_low[edges:]
        # A sole below the floor at the landing is S9's landing error; so is the part of a
        # dip before it that is no deeper. (A sole landing above the floor lifts off from
        # below the new support sole, by symmetry: that counts, as S8's samples count it.)
        depth = np.negative(np.minimum.reduceat(value, layout.row_starts))  # the sole's, the knee's
        depth[:P] -= np.maximum(sole[0, :, 0], 0.0)  # the landing's
        np.maximum(depth, 0.0, out=depth)
        out = {
            "max_swing_height": sole_high,
            "sole_penetration": depth[:P],
            "knee_overextension": depth[P:],
        }
        if self.clearance_time is not None:
            if w0 < w1:
                window = np.minimum(window, np.minimum.reduceat(value, layout.window_spans[1])[::2])
            out["clearance_deficit"] = np.maximum(self.clearance - window, 0.0)
        return out

    def _interval_layout(self, P: int, n: int, T2: int) -> IntervalLayout:
        """The interval array's layout for ``_between_samples`` (P candidates, n sole and
        T2 knee intervals a row), made once per population size."""
        layout = self._layouts.get(P)
        if layout is not None:
            return layout
        w0 = w1 = 0
        edges: list[tuple[int, float, float]] = []
        if self.clearance_time is not None:
            # The window's whole intervals w0..w1 - 1 are found by their control points,
            # its partial ends (the fractions lo, hi of intervals k0 and k1) always solved.
            k0, k1, first, last = self._clearance_window()
            w0, w1 = k0 + (first > 0.0), k1 + (last == 1.0)
            if first > 0.0:
                edges.append((k0, first, last if k0 == k1 else 1.0))
            if last < 1.0 and (k1 != k0 or first == 0.0):
                edges.append((k1, 0.0, last))
        rows = np.arange(0, P * (n + 1), n + 1)
        size = P * (n + 1 + T2 + 1)
        fractions = np.zeros((2, len(edges) * P + size))
        fractions[1] = 1.0
        for e, (_, lo, hi) in enumerate(edges):
            fractions[:, e * P : (e + 1) * P] = ((lo,), (hi,))
        sole_segments = (w0, w1 + 1 - w0, n - w1) if w0 < w1 else (n + 1, 0, 0)  # around the window
        intervals = np.ones(size, dtype=bool)  # each row's last sample starts none
        intervals[n : P * (n + 1) : n + 1] = False
        intervals[P * (n + 1) + T2 :: T2 + 1] = False
        layout = IntervalLayout(
            segments=np.array([*sole_segments * P, *(T2 + 1,) * P]),
            intervals=intervals[:-1],
            row_starts=np.concatenate([rows, np.arange(P * (n + 1), size, T2 + 1)]),
            window=(w0, w1),
            window_spans=np.array([[rows + w0, rows + w1 + 1], [rows + w0 + 1, rows + w1 + 1]])
            .transpose(0, 2, 1)
            .reshape(2, -1),
            edge_starts=np.concatenate([np.empty(0, dtype=int), *(rows + k for k, _, _ in edges)]),
            fractions=fractions,
        )
        self._layouts[P] = layout
        return layout

    # -- the compiled path -----------------------------------------------------------------

    def _uses_kernel(self) -> bool:
        """Whether ``evaluate`` runs the compiled kernel; prepares its inputs the first time."""
        if self.backend == "numpy":
            return False
        if self.backend == "auto" and self.generator.period / self.dt < KERNEL_MIN_SAMPLES - 0.5:
            return False
        if self._kernel_inputs is None:
            if compiled_kernel() is None:
                return False
            self._kernel_inputs = self._prepare_kernel()
        return bool(self._kernel_inputs)

    def _prepare_kernel(self) -> dict[str, np.ndarray]:
        """The kernel's constant inputs (empty, logged, if the model is one it cannot run)."""
        robot, generator = self.robot, self.generator
        if not (
            isinstance(robot, PlanarBiped)
            and type(robot).kinematics is PlanarBiped.kinematics
            and type(generator).leg_trajectory is Generator.leg_trajectory
        ):
            logger.warning(
                "the compiled kernel supports PlanarBiped robots and Fourier-basis generators "
                "only; %s with %s evaluates with numpy",
                type(robot).__name__,
                type(generator).__name__,
            )
            return {}
        kernel = compiled_kernel()
        t = self.right_leg_times
        hip = kernel.aligned(generator.hip_basis(t, "right"))
        knee = kernel.aligned(generator.knee_basis(t, "right"))
        # R(t) of eqs. (34)-(35) is linear in the R factors: the schedules of unit support
        # and unit swing factors, (hip, knee) x (support, swing) x derivative x sample.
        units = np.array([[1.0, 1.0, 0.0, 0.0], [0.0, 0.0, 1.0, 1.0]])
        unit = generator.steady_profile(units, t, ("right",))
        W, b, e, mass = robot.zmp_sums
        return {
            "hip_basis": hip,
            "hip_segments": kernel.basis_segments(hip),
            "knee_basis": knee,
            "knee_segments": kernel.basis_segments(knee),
            "profile": kernel.aligned(np.stack([unit.value, unit.d1, unit.d2], axis=2)),
            "hip_side": kernel.aligned(self._hip_side),
            "robot": kernel.robot_constants(
                W,
                b,
                e,
                robot.gravity,
                mass,
                robot.segment_length("shank"),
                robot.segment_length("thigh"),
            ),
        }

    def _kernel_terms(
        self, X: np.ndarray, R: np.ndarray | None, targets: np.ndarray | None
    ) -> dict[str, np.ndarray]:
        """The raw terms by the compiled kernel (with the torque terms where the inputs hold
        torque constants); candidates it flags go through numpy."""
        kernel = compiled_kernel()
        inputs = self._kernel_inputs
        P = X.shape[0]
        # C-contiguous and writeable, whatever the caller's arrays: each combination of
        # array flags would be a kernel of its own for numba to compile.
        hip_coef = np.require(self.generator.hip_coefficients(X), float, ["C", "W"])
        X = np.require(X, float, ["C", "W"])
        factors = np.ones((P, 4)) if R is None else np.require(R, float, ["C", "W"])
        if targets is None:
            defaults = [self.desired_step_length, self.swing_height_lower]
            defaults.append(self.swing_height_desired)
            goals = np.repeat(np.array(defaults)[:, None], P, axis=1)
        else:
            goals = np.require(targets, float, ["C", "W"])
        out = np.empty((P, len(kernel.OUTPUTS)))
        torque = inputs.get("torque")  # the torque objective's constants, if any
        torque_out = None if torque is None else np.empty((P, len(kernel.TORQUE_OUTPUTS)))
        continuous = continuous_out = None
        if self.continuous_time:
            continuous = self._continuous_inputs()
            continuous_out = np.empty((P, len(kernel.CONTINUOUS_OUTPUTS)))
        kernel.evaluate(
            self.threads,
            hip_coef,
            X,
            factors,
            inputs["hip_basis"],
            inputs["hip_segments"],
            inputs["knee_basis"],
            inputs["knee_segments"],
            inputs["profile"],
            inputs["hip_side"],
            inputs["robot"],
            self.support_half_length - self.safety_factor,
            self.swing_height_upper,
            goals,
            torque,
            torque_out,
            continuous,
            continuous_out,
            out,
        )
        columns = out.T.copy()
        terms = dict(zip(kernel.OUTPUTS[:-1], columns[:-1], strict=True))
        if torque is not None:
            terms.update(zip(kernel.TORQUE_OUTPUTS, torque_out.T.copy(), strict=True))
        if continuous is not None:
            terms.update(zip(kernel.CONTINUOUS_OUTPUTS, continuous_out.T.copy(), strict=True))
            for key in SAMPLED_SUMS:  # Riemann sums on the paper's grid, as numpy's
                terms[key] *= self.dt / REFERENCE_DT
            if self.clearance_time is None:
                del terms["clearance_deficit"]
        redo = np.flatnonzero(columns[-1])
        if redo.size:  # non-finite values or huge angles: numpy's own outputs
            again = self._numpy_terms(
                X[redo],
                None if R is None else R[redo],
                None if targets is None else targets[:, redo],
            )
            for key, values in terms.items():
                values[redo] = again[key]
        return terms

    def _clearance_window(self) -> tuple[int, int, float, float]:
        """The swing's intervals over which the clearance is kept (``window_intervals``):
        from ``clearance_time`` after lift-off to ``clearance_time`` before landing."""
        swing = self.n_step * self.dt
        return window_intervals(
            self.n_step, self.dt, self.clearance_time, swing - self.clearance_time
        )

    def _continuous_inputs(self) -> np.ndarray:
        """The kernel's continuous-time inputs (gaitlab.kernel.CONTINUOUS_INPUTS)."""
        if self.clearance_time is None:
            return np.array([self.dt, 0.0, 1.0, 0.0, 0.0, 1.0])  # no window: k0 > k1
        return np.array([self.dt, self.clearance, *self._clearance_window()])

    def __call__(self, X: np.ndarray) -> np.ndarray:
        """Scores of a population (P x 11 -> P), for the optimisers."""
        return self.evaluate(X)["score"]
