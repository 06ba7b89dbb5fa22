"""Joint-trajectory generators: the 11 gait parameters of eq. (25) to six sagittal joint angles.

A generator turns a population of parameter vectors X = [A1, A2, A3, B1, B2, B3, C1, C2, C3,
ch, ck] (a P x 11 array) and R factors into hip, knee and ankle angles of both legs with
their closed-form first and second derivatives. Every term is a truncated Fourier series,
so a generator is a set of time-basis functions (computed once per time grid) and a linear
map from X to their coefficients; R factors and the offsets ch, ck are applied on top:

    theta_hs = ch + R_hs(t) F_h(t),   theta_ks = ck + R_ks(t) F_k(t),
    theta_as = -theta_hs - theta_ks                                    (eq. 12)

with derivatives by the product rule. The R factors of each leg follow the quintic of
eqs. (34)-(35) whenever that leg changes role at a landing.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass

import numpy as np

from gaitlab.robot import LegAngles
from gaitlab.transitions import smooth_steps

JOINTS = ("rhs", "rks", "ras", "lhs", "lks", "las")
PARAMETERS = ("A1", "A2", "A3", "B1", "B2", "B3", "C1", "C2", "C3", "ch", "ck")
R_FACTORS = ("hs_support", "ks_support", "hs_swing", "ks_swing")  # Table 4's column order
SIDES = ("right", "left")


@dataclass
class RProfile:
    """R factors over time for the four scaled joints, with first and second derivatives.

    Each array has shape (2 L, P, T): rows (hip, knee) for each of L legs, in the order
    right, left when both are given.
    """

    value: np.ndarray
    d1: np.ndarray
    d2: np.ndarray


@dataclass
class GaitTrajectories:
    """Joint angles (rad), velocities (rad/s) and accelerations (rad/s^2) over time.

    ``theta``, ``omega`` and ``alpha`` have shape (6, P, T) with joints in ``JOINTS`` order.
    """

    t: np.ndarray
    theta: np.ndarray
    omega: np.ndarray
    alpha: np.ndarray

    def leg(self, side: str) -> LegAngles:
        """Absolute thigh and shank angles of one leg for the kinematic model."""
        hip, knee = (0, 1) if side == "right" else (3, 4)
        return LegAngles(
            thigh=self.theta[hip],
            thigh_d=self.omega[hip],
            thigh_dd=self.alpha[hip],
            shank=self.theta[hip] + self.theta[knee],
            shank_d=self.omega[hip] + self.omega[knee],
            shank_dd=self.alpha[hip] + self.alpha[knee],
        )


class Generator(ABC):
    """The common frame of the Fourier-series generators of Section 3.

    Timing (s): one cycle runs from t0 = 0 to t6; the right foot lands at t2 and the left at
    t5; the hip switches between its theta- and theta+ pieces at t3 and t6 (t3 = t6 / 2).
    Right support is (t2, t5], left support (t5, t2 + t6].

    Parameters
    ----------
    t2, t3, t5, t6:
        The timing above (s): landings at t2 and t5, hip pieces switching at t3 and t6.
    transition:
        Duration (s) of the quintic R transition after a landing (eqs. 34-35; 0.4 s).
    """

    #: The parameter vector the paper publishes for this generator (eq. 25 order).
    paper_params: tuple[float, ...] = ()
    #: The S1 safety factor (m) the paper searched this generator with.
    paper_safety_factor: float = 0.01

    def __init__(
        self,
        t2: float = 0.7,
        t3: float = 1.0,
        t5: float = 1.7,
        t6: float = 2.0,
        transition: float = 0.4,
    ) -> None:
        if not 0 < t2 < t3 < t6 or abs(2 * t3 - t6) > 1e-12:
            raise ValueError(f"timing needs 0 < t2 < t3 = t6/2, got t2={t2}, t3={t3}, t6={t6}")
        if abs((t5 - t2) - t6 / 2) > 1e-12:
            raise ValueError(f"timing needs t5 - t2 = t6/2 (one step), got t2={t2}, t5={t5}")
        if not 0 < transition <= t5 - t2:
            raise ValueError(f"transition must be in (0, t5 - t2], got {transition}")
        self.t2, self.t3, self.t5, self.t6 = float(t2), float(t3), float(t5), float(t6)
        self.transition = float(transition)
        self._basis_cache: dict[tuple[str, bytes], tuple[np.ndarray, np.ndarray]] = {}

    @property
    def period(self) -> float:
        """Length of one gait cycle, t6 - t0 (s)."""
        return self.t6

    # -- what a concrete generator defines ------------------------------------------------

    @abstractmethod
    def hip_coefficients(self, X: np.ndarray) -> np.ndarray:
        """Coefficients of the hip's Fourier basis for each candidate, shape (P, n_hip)."""

    @abstractmethod
    def hip_basis(self, t: np.ndarray, side: str) -> np.ndarray:
        """Hip basis functions with derivatives, shape (3, n_hip, T)."""

    @abstractmethod
    def knee_basis(self, t: np.ndarray, side: str) -> np.ndarray:
        """Knee basis functions (multiplying C1..C3) with derivatives, shape (3, 3, T)."""

    # -- shared machinery ------------------------------------------------------------------

    def hip_phase(self, t: np.ndarray, side: str) -> np.ndarray:
        """Time into the cycle as the right hip sees it (the left hip lags by t3)."""
        shift = 0.0 if side == "right" else self.t3
        return np.mod(t - shift, self.t6)

    def toe_off_phase(self, t: np.ndarray, side: str) -> np.ndarray:
        """Time since the leg's own toe-off: the left leg at t2, the right at t5."""
        return np.mod(t - (self.t2 if side == "left" else self.t5), self.t6)

    def support_is_right(self, t: np.ndarray) -> np.ndarray:
        """True where the right foot supports: t in (t2, t5] modulo the cycle.

        At a landing instant the landing foot is still the swing foot, as in eq. (22)'s
        H_swing foot,t2 and H_swing foot,t5.
        """
        phase = np.mod(t, self.t6)
        return (phase > self.t2 + 1e-9) & (phase <= self.t5 + 1e-9)  # dt * k rounds off

    def _bases(self, t: np.ndarray, side: str) -> tuple[np.ndarray, np.ndarray]:
        """Hip and knee bases of one leg at ``t``, cached for the last few time grids."""
        key = (side, t.tobytes())
        bases = self._basis_cache.get(key)
        if bases is None:
            if len(self._basis_cache) > 16:
                self._basis_cache.clear()
            bases = (self.hip_basis(t, side), self.knee_basis(t, side))
            self._basis_cache[key] = bases
        return bases

    def steady_profile(
        self, R: np.ndarray, t: np.ndarray, sides: tuple[str, ...] = SIDES
    ) -> RProfile:
        """R over the steady gait: each leg's R moves along the quintic at every role change.

        ``R`` is (P, 4) in Table 4's order (hs_support, ks_support, hs_swing, ks_swing).
        Each leg takes its swing values at toe-off and its support values at landing. The
        profile has rows (hip, knee) for each of ``sides``.
        """
        R = np.atleast_2d(np.asarray(R, dtype=float))
        switches = np.array([self.t5 - self.t6, self.t2, self.t5])
        # The schedule below covers one period from t5 - t6; wrap other times into it.
        t = np.mod(np.asarray(t, dtype=float) - switches[0], self.t6) + switches[0]
        rows = []
        for side in sides:
            for support, swing in ((R[:, 0], R[:, 2]), (R[:, 1], R[:, 3])):
                # Right: support until t5 - t6, swing, support from t2, swing from t5.
                first, second = (support, swing) if side == "right" else (swing, support)
                values = np.stack([first, second, first, second], axis=1)
                rows.append(smooth_steps(t, switches, values, self.transition))
        value, d1, d2 = (np.stack([row[k] for row in rows]) for k in range(3))
        return RProfile(value, d1, d2)

    def leg_trajectory(
        self, X: np.ndarray, t: np.ndarray, side: str, R: np.ndarray | RProfile | None = None
    ) -> np.ndarray:
        """Hip and knee angles of one leg with derivatives, shape (3, 2, P, T).

        Axis 0 is (angle, velocity, acceleration), axis 1 (hip, knee). ``R`` is None (all
        factors 1, as in Section 4), a (P, 4) or (4,) array of R factors for the steady gait
        (Table 4's order), or an ``RProfile`` over ``t`` with rows (hip, knee) of this leg.
        """
        X = np.atleast_2d(np.asarray(X, dtype=float))
        t = np.asarray(t, dtype=float)
        hip_basis, knee_basis = self._bases(t, side)
        fourier = np.stack(
            [np.matmul(self.hip_coefficients(X), hip_basis), np.matmul(X[:, 6:9], knee_basis)],
            axis=1,
        )  # (3, 2, P, T): the Fourier parts F_h and F_k with their derivatives
        offsets = X[:, 9:11].T[:, :, None]  # (2, P, 1): ch, ck
        if R is not None and not isinstance(R, RProfile):
            R = np.broadcast_to(np.asarray(R, dtype=float), (X.shape[0], 4))
            if np.array_equal(R[:, :2], R[:, 2:]):
                fourier *= R[:, :2].T[None, :, :, None]  # the same R in every role
            else:
                R = self.steady_profile(R, t, (side,))
        if isinstance(R, RProfile):
            f, f1, f2 = fourier
            r, r1, r2 = R.value, R.d1, R.d2
            fourier = np.stack([r * f, r1 * f + r * f1, r2 * f + 2.0 * r1 * f1 + r * f2])
        fourier[0] += offsets
        return fourier

    def trajectories(
        self, X: np.ndarray, t: np.ndarray, R: np.ndarray | RProfile | None = None
    ) -> GaitTrajectories:
        """Joint trajectories of both legs over the time samples ``t``.

        ``R`` as for ``leg_trajectory``; an ``RProfile`` has rows (right hip, right knee,
        left hip, left knee).
        """
        legs = []
        for k, side in enumerate(SIDES):
            leg_R = R
            if isinstance(R, RProfile):
                rows = slice(2 * k, 2 * k + 2)
                leg_R = RProfile(R.value[rows], R.d1[rows], R.d2[rows])
            hip_knee = self.leg_trajectory(X, t, side, leg_R)
            # Eq. (12): the ankle keeps the foot parallel to the ground.
            ankle = -hip_knee.sum(axis=1, keepdims=True)
            legs.append(np.concatenate([hip_knee, ankle], axis=1))
        theta, omega, alpha = np.concatenate(legs, axis=1)
        return GaitTrajectories(t=np.asarray(t, dtype=float), theta=theta, omega=omega, alpha=alpha)


def sine_basis(orders: int, omega: float, tau: np.ndarray) -> np.ndarray:
    """sin(n omega tau) for n = 1..orders with its first and second derivatives in tau.

    Returns shape (3, orders, T).
    """
    n_omega = omega * np.arange(1, orders + 1)[:, None]
    arg = n_omega * tau[None, :]
    s, c = np.sin(arg), np.cos(arg)
    return np.stack([s, n_omega * c, -(n_omega**2) * s])


def piecewise_hip_basis(
    generator: Generator, t: np.ndarray, side: str, minus_orders: int
) -> np.ndarray:
    """Hip basis of eqs. (6)-(9): theta_h- on the first half-cycle, theta_h+ on the second.

    Columns multiply [A1, A2, A3, B1, ..., B_minus_orders]: the A rows are the theta_h+ piece
    (active on [t3, t6) of the right hip), the B rows the theta_h- piece (active on [t0, t3)).
    omega_h = pi / (t3 - t0) (eq. 10).
    """
    phase = generator.hip_phase(t, side)
    half = generator.t3
    first = phase < half
    omega_h = np.pi / half
    plus = sine_basis(3, omega_h, phase - half) * (~first)
    minus = sine_basis(minus_orders, omega_h, phase) * first
    return np.concatenate([plus, minus], axis=1)
