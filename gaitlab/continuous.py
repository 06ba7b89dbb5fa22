"""Extrema of a trajectory between its samples, from its values and closed-form rates.

The objective's constraints (eqs. 15-22) are judged at the samples of the evaluation grid,
so a coarse grid misses what happens between them: a swing sole that dips below the floor
between two samples 10 ms apart is, as printed, feasible. Every quantity the generators
produce comes with its exact rate (the closed-form derivatives of the trajectory formulas),
so on each interval between two samples the cubic Hermite interpolant of (value, rate) at
its ends stands for the trajectory, with an error of at most h^4 max|x''''| / 384 for an
interval of length h: about 1e-9 m for the swing sole at h = 0.01 s. Its extremes on the
interval are closed-form (the roots of a quadratic), so the continuous-time minimum and
maximum cost a few operations per sample.

Most intervals cannot hold the extreme that matters (a sole below the floor, the highest
point of the swing): the interpolant lies in the convex hull of its Bezier control points
(``control_points``), so it passes below the lower end of an interval, or above the upper,
only where an inner control point does. The quadratic is solved only for the intervals whose
inner control points reach past the threshold, itself at or beyond the samples' own extreme,
and the result is exact wherever it matters. The objective's numpy path solves every such
interval of a population in one call of ``interval_extrema``; ``gaitlab.kernel`` does the
same per candidate in compiled code.
"""

from __future__ import annotations

import math

import numpy as np


def hermite_value(
    p0: np.ndarray, m0: np.ndarray, p1: np.ndarray, m1: np.ndarray, h: float, s: np.ndarray
) -> np.ndarray:
    """The cubic Hermite interpolant of values p0, p1 and rates m0, m1 at the ends of an
    interval of length h, at the fractions ``s`` in [0, 1] of the interval."""
    s2 = s * s
    s3 = s2 * s
    twice, thrice = 2 * s3, 3 * s2  # of the Hermite basis 2 s^3 - 3 s^2 + 1, 3 s^2 - 2 s^3
    return (
        (twice - thrice + 1) * p0
        + (s3 - 2 * s2 + s) * (h * m0)
        + (thrice - twice) * p1
        + (s3 - s2) * (h * m1)
    )


def interval_extrema(
    p0: np.ndarray,
    m0: np.ndarray,
    p1: np.ndarray,
    m1: np.ndarray,
    h: float,
    lo: np.ndarray | float | None = None,
    hi: np.ndarray | float | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """Minimum and maximum of the interpolant on the fractions [lo, hi] of each interval.

    Arrays broadcast together; ``lo`` and ``hi`` (default None: the whole interval)
    restrict an interval to its part inside a window.

    On an interval the interpolant is p0 + s (c1 + s (c2 + s c3)) with c1 = h m0,
    c2 = -3 (p0 - p1) - h (2 m0 + m1) and c3 = 2 (p0 - p1) + h (m0 + m1) (``hermite_value``
    in Horner's form; at s = 1 it is p1 to rounding). Its rate h^-1 (c1 + 2 c2 s + 3 c3 s^2)
    is zero at the fractions q / (-3 c3) and -c1 / q, q = c2 + sign(c2) sqrt(c2^2 - 3 c1 c3)
    (the numerically stable pair: NaN where the discriminant is negative; where c3 = 0 the
    first is infinite and the second the linear rate's root). The polynomial is evaluated
    once, at the window's ends and those stationary points inside it, for every interval
    together.
    """
    c1 = h * m0
    d = p0 - p1
    t = d + c1
    c3 = t + d + h * m1
    c2 = -(c3 + t)
    shape = np.shape(p0) if lo is None and hi is None else np.broadcast(p0, lo, hi).shape
    s = np.zeros((4, *shape))
    with np.errstate(invalid="ignore", divide="ignore"):
        q = c2 + np.copysign(np.sqrt(c2 * c2 - 3 * c1 * c3), c2)
        np.divide(q, -3 * c3, out=s[0])
        np.divide(-c1, q, out=s[1])
    if lo is not None:
        s[2] = lo
    s[3] = 1.0 if hi is None else hi
    # A root outside the window evaluates at its nearer end, whose value is there already
    # (fmin and fmax leave out the NaN of no root).
    np.minimum(np.maximum(s[:2], s[2], out=s[:2]), s[3], out=s[:2])
    value = c3 * s
    value += c2
    value *= s
    value += c1
    value *= s
    value += p0
    return np.fmin.reduce(value, axis=0), np.fmax.reduce(value, axis=0)


def control_points(p: np.ndarray, m: np.ndarray, h: float) -> tuple[np.ndarray, np.ndarray]:
    """The inner Bezier control points next to samples of values p and rates m: p + h m / 3
    of the interval that starts at each, p - h m / 3 of the one that ends there.

    The interpolant on an interval is the cubic Bezier curve of (p0, p0 + h m0 / 3,
    p1 - h m1 / 3, p1), so it stays within the least and the greatest of the four: below
    its lower end, or above its upper, only where an inner control point is.
    """
    third = h / 3
    return p + third * m, p - third * m


def control_reach(m: np.ndarray, h: float) -> np.ndarray:
    """How far the inner control points next to samples of rates m lie from the samples'
    values (``control_points``): h |m| / 3. The interpolant on an interval stays within its
    two samples' values -+ theirs."""
    reach = np.abs(m)
    reach *= h / 3
    return reach


def window_intervals(n: int, h: float, begin: float, end: float) -> tuple[int, int, float, float]:
    """The intervals [k h, (k + 1) h] of n that meet the window [begin, end] (begin <= end):
    the first and last index and the fractions of those two where the window starts and
    ends."""
    k0 = min(max(math.floor(begin / h), 0), n - 1)
    k1 = min(max(math.ceil(end / h) - 1, k0), n - 1)
    first = min(max(begin / h - k0, 0.0), 1.0)
    last = min(max(end / h - k1, 0.0), 1.0)
    return k0, k1, first, last
