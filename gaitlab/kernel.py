"""Compiled evaluation of the paper's objective (eqs. 1 and 13-24) with numba.

The same computation as ``PaperObjective``'s numpy path (the reference), candidate by
candidate in a few flat passes over the samples of the right-support step, so that LLVM
vectorises each of them:

1. the hip and knee angles of the right leg with both derivatives, from the generator's time
   basis times each candidate's Fourier coefficients, scaled by the R factors (constant, or
   the steady schedule of eqs. 34-35, which is linear in the R factors) plus ch and ck;
2. sin and cos of the thigh and shank angles in one pass (reduction by pi / 2 and a
   polynomial, accurate to about 1 ulp for |angle| <= ``TRIG_LIMIT``);
3. kinematics and ZMP_y (eq. 1) of the four segment directions, sample by sample, and in
   the same loop, for the torque objective only (``TorqueLimitedObjective``: torque
   constants given, else None and numba compiles none of it), the six role torques of
   gaitlab.dynamics joint by joint along ``gaitlab.dynamics.chain_coefficients``' chain,
   whose steps are eq. (1)'s direction moments: a few additions a joint, into their peaks
   per joint kind and the energy per step (``TORQUE_OUTPUTS``);
4. the sums, means, extrema and the standard deviation of eqs. (13)-(22).

It returns the raw terms (f1, f2, S1..S9, the gait measures and the torque terms); the score
(eq. 23), S_tau and feasibility are left to the objective, for both paths alike. A candidate
whose intermediate values (torques included) are not all finite, or whose angles exceed
``TRIG_LIMIT``, is flagged so that the objective evaluates it with numpy instead: non-finite
inputs then give exactly numpy's outputs.
"""

from __future__ import annotations

import math
import os
from concurrent.futures import ThreadPoolExecutor
from typing import Any

import numpy as np
from llvmlite import ir as llvm_ir
from numba import njit, types
from numba.core import cgutils
from numba.extending import intrinsic

from gaitlab.continuous import control_points, hermite_value
from gaitlab.dynamics import CHAIN_INERTIA, CHAIN_SIZE, CHAIN_TRUNK, STEP_SIGNS
from gaitlab.numba_cache import use_cache_dir

use_cache_dir()  # before the first @njit(cache=True)


def _inner(**options: Any) -> Any:
    """numba's ``njit`` for a function that only the kernel's compiled code calls: cached,
    numpy's error model, and neither the CPython nor the C wrapper that a call from Python
    needs (making them took about 0.3 s of a first compile)."""
    return njit(
        cache=True, error_model="numpy", no_cpython_wrapper=True, no_cfunc_wrapper=True, **options
    )


#: Rows of the kernel's output, in order (``landing_penetration`` is the penetration at the
#: landing sample, which feasibility leaves to S9; ``fallback`` flags candidates for numpy).
OUTPUTS = (
    "f1",
    "f2",
    "S1",
    "S2",
    "S3",
    "S4",
    "S5",
    "S6",
    "S7",
    "S8",
    "S9",
    "step_length",
    "max_swing_height",
    "zmp_min",
    "zmp_max",
    "landing_penetration",
    "fallback",
)

#: Largest |angle| (rad) the polynomial sin/cos handles; beyond it the candidate goes to numpy.
TRIG_LIMIT = 1.0e5

# pi / 2 in three parts of 33 bits (fdlibm's split), so that k * _PIO2_1 and k * _PIO2_2 are
# exact for |k| < 2^20 and the reduction r = x - k pi / 2 loses nothing for |x| <= TRIG_LIMIT.
_PIO2_1 = 1.57079632673412561417e00
_PIO2_2 = 6.07710050630396597660e-11
_PIO2_3 = 2.02226624871116645580e-21
_TWO_OVER_PI = 6.36619772367581382433e-01


def _taylor(first: int, terms: int) -> tuple[float, ...]:
    """Taylor coefficients (-1)^n / (2n + first)! of sin r / r (first = 1) or cos r (0)."""
    return tuple((-1.0) ** n / math.factorial(2 * n + first) for n in range(terms))


# sin r / r to r^16 and cos r to r^16 in r^2: truncation below 1e-16 for |r| <= pi / 4.
_S0, _S1, _S2, _S3, _S4, _S5, _S6, _S7, _S8 = _taylor(1, 9)
_C0, _C1, _C2, _C3, _C4, _C5, _C6, _C7, _C8 = _taylor(0, 9)

# Layout of the robot's constants (``robot_constants``): W row by row at 0:16, then b, e, ...
_B, _E = 16, 20
_GRAVITY, _MASS, _SHANK, _THIGH = 24, 25, 26, 27


def robot_constants(
    W: np.ndarray,
    b: np.ndarray,
    e: np.ndarray,
    gravity: float,
    mass: float,
    shank: float,
    thigh: float,
) -> np.ndarray:
    """The robot's ZMP sums (eq. 1) and segment lengths packed in one array for the kernel."""
    return np.concatenate([np.ravel(W), b, e, [gravity, mass, shank, thigh]]).astype(float)


@_inner(fastmath={"contract"})
def sincos(x, s, c) -> int:
    """s, c = sin x, cos x elementwise; returns how many |x| exceed ``TRIG_LIMIT``.

    x = k pi / 2 + r with |r| <= pi / 4; the quadrant k mod 4 swaps and signs sin r, cos r.
    One flat loop that LLVM vectorises.
    """
    over = 0
    for i in range(x.size):
        v = x[i]
        over += abs(v) > TRIG_LIMIT
        k = np.rint(v * _TWO_OVER_PI)
        r = ((v - k * _PIO2_1) - k * _PIO2_2) - k * _PIO2_3
        r2 = r * r
        sr = r * (
            _S0
            + r2
            * (
                _S1
                + r2
                * (_S2 + r2 * (_S3 + r2 * (_S4 + r2 * (_S5 + r2 * (_S6 + r2 * (_S7 + r2 * _S8))))))
            )
        )
        cr = _C0 + r2 * (
            _C1
            + r2 * (_C2 + r2 * (_C3 + r2 * (_C4 + r2 * (_C5 + r2 * (_C6 + r2 * (_C7 + r2 * _C8))))))
        )
        q = np.int64(k) & 3
        odd = q & 1
        sq = cr if odd else sr
        cq = sr if odd else cr
        s[i] = sq * (1 - (q & 2))
        c[i] = cq * (1 - ((q + 1) & 2))
    return over


# Rows of a candidate's work array ``legs`` (3 derivatives x 3 rows x samples).
_THIGH_ROW, _KNEE_ROW, _SHANK_ROW = 0, 1, 2


def aligned(values: np.ndarray, alignment: int = 64) -> np.ndarray:
    """A C-contiguous float64 copy of ``values`` whose data start on an ``alignment``-byte
    boundary (a cache line).

    numpy aligns its arrays to 16 bytes, so a kernel input's rows may start anywhere in a
    cache line and every other vector load of a pass over them split across two lines; which
    happens depends on where the allocator puts the array, so the kernel's speed varied from
    process to process by up to a fifth. numba's own arrays are 32-byte aligned.
    """
    values = np.asarray(values, dtype=float)
    buffer = np.empty(values.size + alignment // 8)
    start = (-buffer.ctypes.data % alignment) // 8
    out = buffer[start : start + values.size].reshape(values.shape)
    out[...] = values
    return out


def basis_segments(basis: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The runs of samples over which the same rows of a (3, rows, T) time basis are nonzero.

    Returns ``(bounds, rows, counts)``: run s covers samples bounds[s]:bounds[s + 1], where
    rows[s, :counts[s]] are the nonzero rows (a piecewise basis, such as the hip's theta_h-
    and theta_h+ pieces, is zero on about half of the samples).
    """
    active = np.any(basis != 0, axis=0)  # (rows, T)
    change = np.flatnonzero(np.any(active[:, 1:] != active[:, :-1], axis=0)) + 1
    bounds = np.concatenate([[0], change, [active.shape[1]]]).astype(np.int64)
    rows = np.zeros((len(bounds) - 1, active.shape[0]), dtype=np.int64)
    counts = np.zeros(len(bounds) - 1, dtype=np.int64)
    for k, start in enumerate(bounds[:-1]):
        nonzero = np.flatnonzero(active[:, start])
        rows[k, : nonzero.size] = nonzero
        counts[k] = nonzero.size
    return bounds, rows, counts


@_inner(fastmath={"contract"})
def _series(coef, basis, bounds, rows, counts, f0, f1, f2, factor, offset) -> None:
    """f_d = factor coef @ basis[d], plus ``offset`` for the angle f0 (d = 0, 1, 2).

    Run by run of ``basis_segments``, over the nonzero basis rows only, four at a time.
    (Loops index views from 0, which LLVM can prove non-negative and so vectorise.)
    """
    for d in range(3):
        shift = offset if d == 0 else 0.0
        f = f0 if d == 0 else (f1 if d == 1 else f2)
        for s in range(counts.size):
            lo, hi, r = bounds[s], bounds[s + 1], rows[s]
            o = f[lo:hi]
            o[:] = 0.0
            i = 0
            while i < counts[s]:
                left = counts[s] - i
                if left >= 4:
                    c0, c1, c2, c3 = coef[r[i]], coef[r[i + 1]], coef[r[i + 2]], coef[r[i + 3]]
                    b0, b1 = basis[d, r[i], lo:hi], basis[d, r[i + 1], lo:hi]
                    b2, b3 = basis[d, r[i + 2], lo:hi], basis[d, r[i + 3], lo:hi]
                    for j in range(o.size):
                        o[j] += c0 * b0[j] + c1 * b1[j] + c2 * b2[j] + c3 * b3[j]
                    i += 4
                elif left == 3:
                    c0, c1, c2 = coef[r[i]], coef[r[i + 1]], coef[r[i + 2]]
                    b0, b1 = basis[d, r[i], lo:hi], basis[d, r[i + 1], lo:hi]
                    b2 = basis[d, r[i + 2], lo:hi]
                    for j in range(o.size):
                        o[j] += c0 * b0[j] + c1 * b1[j] + c2 * b2[j]
                    i += 3
                elif left == 2:
                    c0, c1 = coef[r[i]], coef[r[i + 1]]
                    b0, b1 = basis[d, r[i], lo:hi], basis[d, r[i + 1], lo:hi]
                    for j in range(o.size):
                        o[j] += c0 * b0[j] + c1 * b1[j]
                    i += 2
                else:
                    c0, b0 = coef[r[i]], basis[d, r[i], lo:hi]
                    for j in range(o.size):
                        o[j] += c0 * b0[j]
                    i += 1
            for j in range(o.size):
                o[j] = o[j] * factor + shift


@_inner(fastmath={"contract"})
def _scale_profile(f0, f1, f2, support, swing, profile, offset) -> None:
    """R(t) = support p_support(t) + swing p_swing(t) (eqs. 34-35), by the product rule.

    ``profile`` is (2, 3, T): the unit schedules of the support and swing factors with their
    two derivatives.
    """
    for j in range(f0.size):
        r = support * profile[0, 0, j] + swing * profile[1, 0, j]
        r1 = support * profile[0, 1, j] + swing * profile[1, 1, j]
        r2 = support * profile[0, 2, j] + swing * profile[1, 2, j]
        a, a1, a2 = f0[j], f1[j], f2[j]
        f0[j] = r * a + offset
        f1[j] = r1 * a + r * a1
        f2[j] = r2 * a + 2.0 * r1 * a1 + r * a2


#: Columns of the kernel's torque output (``evaluate_rows`` given torque constants).
TORQUE_OUTPUTS = ("peak_tau_hip", "peak_tau_knee", "peak_tau_ankle", "energy_per_step")

# The torque constants: gaitlab.dynamics' chain coefficients, then dt.
_T_DT = CHAIN_SIZE
_SIGN0, _SIGN1, _SIGN2, _SIGN3 = STEP_SIGNS


def _llvm_float_pair(name: str) -> Any:
    """An intrinsic calling LLVM's ``llvm.<name>.f64`` on two float64 with no-NaN flags."""

    def typer(typingctx, a, b):
        signature = types.float64(types.float64, types.float64)

        def codegen(context, builder, sig, args):
            double = llvm_ir.DoubleType()
            function = cgutils.get_or_insert_function(
                builder.module, llvm_ir.FunctionType(double, [double, double]), f"llvm.{name}.f64"
            )
            return builder.call(function, args, fastmath=("nnan", "nsz"))

        return signature, codegen

    typer.__name__ = f"_{name}"
    return intrinsic(typer)


#: max(a, b) as LLVM's ``maxnum``, which LLVM vectorises as a running maximum (numba's
#: ``max`` it does not). For finite values only: a NaN gives an undefined result, so callers
#: check finiteness by other means.
_maxnum = _llvm_float_pair("maxnum")
#: min(a, b) as LLVM's ``minnum``, as ``_maxnum``: for finite values only.
_minnum = _llvm_float_pair("minnum")


@_inner(fastmath={"contract"}, inline="always")
def _unit_acceleration(acc, rate, sin, cos):
    """(a_y, -a_z) of a direction's unit vector u = (sin psi, cos psi): u'' = psi'' (cos psi,
    -sin psi) - psi'^2 u (``gaitlab.robot.unit_accelerations``), for one sample."""
    square = rate * rate
    return acc * cos - square * sin, acc * sin + square * cos


@_inner(fastmath={"contract"})
def _kinematics(legs, trig, robot, torque, continuous, kin) -> tuple[float, float, float]:
    """ZMP_y (eq. 1), trunk velocity, swing sole height and velocity at the step's samples,
    and with ``torque`` (else None: numba compiles none of it) the joint torques.

    As ``PlanarBiped.kinematics``: u = (sin psi, cos psi) of the four directions (support
    shank, support thigh, swing thigh, swing shank: samples j and n + j of the right leg's
    shank and thigh), u'' = psi'' (cos psi, -sin psi) - psi'^2 u, and eq. (1) through the
    robot's mass sums W, b, e and the direction moments M_k. ``kin`` rows: zmp_y, trunk_vy,
    swing_z, swing_vy, for the torques the power sum |tau omega| over the six joints, and
    with ``continuous`` (else None) the swing sole's vertical velocity.
    The six role torques follow ``gaitlab.dynamics.chain_coefficients``' chain from the
    same M_k; returns max |tau| of hip, knee and ankle over both roles and the samples
    (zeros without ``torque``), valid where the power row is finite (a torque that is not
    makes its sample's power non-finite). omega: the role's hip, knee and ankle (= hip +
    knee) rate, the knee's as shank - thigh rate.
    """
    n = legs.shape[2] // 2
    w00, w01, w02, w03 = robot[0], robot[1], robot[2], robot[3]
    w10, w11, w12, w13 = robot[4], robot[5], robot[6], robot[7]
    w20, w21, w22, w23 = robot[8], robot[9], robot[10], robot[11]
    w30, w31, w32, w33 = robot[12], robot[13], robot[14], robot[15]
    b0, b1, b2, b3 = robot[_B], robot[_B + 1], robot[_B + 2], robot[_B + 3]
    e0, e1, e2, e3 = robot[_E], robot[_E + 1], robot[_E + 2], robot[_E + 3]
    g = robot[_GRAVITY]
    gb0, gb1, gb2, gb3 = g * b0, g * b1, g * b2, g * b3
    weight = g * robot[_MASS]
    ls, lt = robot[_SHANK], robot[_THIGH]
    sin_t, sin_s, cos_t, cos_s = trig[0, 0], trig[0, 1], trig[1, 0], trig[1, 1]
    rate_t, rate_s = legs[1, _THIGH_ROW], legs[1, _SHANK_ROW]
    acc_t, acc_s = legs[2, _THIGH_ROW], legs[2, _SHANK_ROW]
    zmp, trunk_vy, swing_z, swing_vy = kin[0], kin[1], kin[2], kin[3]
    if torque is not None:
        f0, f1, f2, f3 = torque[0], torque[1], torque[2], torque[3]
        h = torque[CHAIN_TRUNK : CHAIN_TRUNK + 4]
        h0, h1, h2, h3 = h[0], h[1], h[2], h[3]
        inertia = torque[CHAIN_INERTIA : CHAIN_INERTIA + 4]
        i0, i1, i2, i3 = inertia[0], inertia[1], inertia[2], inertia[3]
        power = kin[4]
    peak_hip, peak_knee, peak_ankle = 0.0, 0.0, 0.0
    for j in range(n):
        m = n + j
        s0, s1, s2, s3 = sin_s[j], sin_t[j], sin_t[m], sin_s[m]
        c0, c1, c2, c3 = cos_s[j], cos_t[j], cos_t[m], cos_s[m]
        w0, w1, w2, w3 = rate_s[j], rate_t[j], rate_t[m], rate_s[m]
        a0, a1, a2, a3 = acc_s[j], acc_t[j], acc_t[m], acc_s[m]
        ay0, nz0 = _unit_acceleration(a0, w0, s0, c0)
        ay1, nz1 = _unit_acceleration(a1, w1, s1, c1)
        ay2, nz2 = _unit_acceleration(a2, w2, s2, c2)
        ay3, nz3 = _unit_acceleration(a3, w3, s3, c3)
        # M_k = cos psi_k (W a_y)_k + sin psi_k ((W (-a_z))_k - g b_k)
        m0 = c0 * (w00 * ay0 + w01 * ay1 + w02 * ay2 + w03 * ay3) + s0 * (
            w00 * nz0 + w01 * nz1 + w02 * nz2 + w03 * nz3 - gb0
        )
        m1 = c1 * (w10 * ay0 + w11 * ay1 + w12 * ay2 + w13 * ay3) + s1 * (
            w10 * nz0 + w11 * nz1 + w12 * nz2 + w13 * nz3 - gb1
        )
        m2 = c2 * (w20 * ay0 + w21 * ay1 + w22 * ay2 + w23 * ay3) + s2 * (
            w20 * nz0 + w21 * nz1 + w22 * nz2 + w23 * nz3 - gb2
        )
        m3 = c3 * (w30 * ay0 + w31 * ay1 + w32 * ay2 + w33 * ay3) + s3 * (
            w30 * nz0 + w31 * nz1 + w32 * nz2 + w33 * nz3 - gb3
        )
        numerator = -(m0 + m1 + m2 + m3) - (e0 * ay0 + e1 * ay1 + e2 * ay2 + e3 * ay3)
        denominator = weight - (b0 * nz0 + b1 * nz1 + b2 * nz2 + b3 * nz3)
        zmp[j] = numerator / denominator
        tv = ls * w0 * c0 + lt * w1 * c1
        trunk_vy[j] = tv
        swing_z[j] = ls * (c0 - c3) + lt * (c1 - c2)
        swing_vy[j] = tv - lt * w2 * c2 - ls * w3 * c3
        if continuous is not None:
            kin[5, j] = lt * w2 * s2 + ls * w3 * s3 - (ls * w0 * s0 + lt * w1 * s1)
        if torque is not None:
            # Swing ankle -> swing knee -> swing hip; support hip -> knee -> ankle.
            t5 = f0 * ay0 + f1 * ay1 + f2 * ay2 + f3 * ay3
            t4 = t5 + (_SIGN3 * m3 + i3 * a3)
            t3 = t4 + (_SIGN2 * m2 + i2 * a2)
            t0 = h0 * ay0 + h1 * ay1 + h2 * ay2 + h3 * ay3 - t3
            t1 = t0 + (_SIGN1 * m1 + i1 * a1)
            t2 = t1 + (_SIGN0 * m0 + i0 * a0)
            t0, t1, t2, t3, t4, t5 = abs(t0), abs(t1), abs(t2), abs(t3), abs(t4), abs(t5)
            peak_hip = _maxnum(peak_hip, _maxnum(t0, t3))
            peak_knee = _maxnum(peak_knee, _maxnum(t1, t4))
            peak_ankle = _maxnum(peak_ankle, _maxnum(t2, t5))
            power[j] = (
                t0 * abs(w1)
                + t1 * abs(w0 - w1)
                + t2 * abs(w0)
                + t3 * abs(w2)
                + t4 * abs(w3 - w2)
                + t5 * abs(w3)
            )
    return peak_hip, peak_knee, peak_ankle


@_inner(fastmath={"reassoc"}, inline="always")
def _total(values) -> float:
    """The sum of ``values`` (in any order: vectorised), inlined into its callers (numba's
    IR inlining) so that the order is fixed with theirs. As a function of its own, a caller
    compiled in the process and the same caller loaded from numba's cache summed in
    different orders, one rounding apart (tests/test_kernel.py)."""
    total = 0.0
    for v in values:
        total += v
    return total


@_inner(fastmath={"nnan", "ninf", "nsz", "reassoc"})
def _extrema(zmp, swing_z) -> tuple[float, float, float]:
    """min and max of ZMP_y and max of the swing sole height.

    Compiled on the assumption of finite values: any other candidate is evaluated with numpy
    (``_reduce``'s check), so what this returns for it is never used.
    """
    z_lo, z_hi, hmax = np.inf, -np.inf, -np.inf
    for j in range(zmp.size):
        z_lo = min(z_lo, zmp[j])
        z_hi = max(z_hi, zmp[j])
        hmax = max(hmax, swing_z[j])
    return z_lo, z_hi, hmax


@_inner(fastmath={"reassoc", "contract"})
def _reduce(
    legs, trig, kin, ch, hip_side, robot, limit, upper, step, lower, desired, band_max, out
) -> None:
    """The sums and extrema of eqs. (13)-(22) into ``out`` (``OUTPUTS`` order); S7's band
    judges ``band_max`` (the continuous maximum) where it is not NaN, else the samples'."""
    n = kin.shape[1]
    T2 = 2 * n
    zmp, trunk_vy, swing_z, swing_vy = kin[0], kin[1], kin[2], kin[3]
    check = 0.0  # non-finite if any summand is
    s1 = 0.0
    tsum = 0.0
    vsum = 0.0
    dev = 0.0
    pen = 0.0
    for j in range(n):
        z = zmp[j]
        h = swing_z[j]
        check += z
        s1 += max(abs(z) - limit, 0.0)
        tsum += trunk_vy[j]
        vsum += swing_vy[j]
        dev += abs(desired - h)
        pen += max(-h, 0.0)
    check += tsum + vsum + dev + pen
    z_lo, z_hi, hmax = _extrema(zmp, swing_z)
    mean = tsum / n
    var = 0.0
    for j in range(n):
        d = trunk_vy[j] - mean
        var += d * d
    s4 = 0.0
    s5 = 0.0
    thigh, knee = legs[0, _THIGH_ROW], legs[0, _KNEE_ROW]
    for j in range(T2):
        wrong = (thigh[j] - ch) * hip_side[j]  # eq. (17): > 0 on the wrong side of ch
        check += wrong + knee[j]
        s4 += max(wrong, 0.0)
        s5 += max(-knee[j], 0.0)
    # The landing sample (the last of each half): swing sole position and velocity.
    ls, lt = robot[_SHANK], robot[_THIGH]
    j, m = n - 1, T2 - 1
    sin_t, sin_s = trig[0, 0], trig[0, 1]
    land_y = ls * (sin_s[j] - sin_s[m]) + lt * (sin_t[j] - sin_t[m])
    land_z = swing_z[j]
    rate_t, rate_s = legs[1, _THIGH_ROW], legs[1, _SHANK_ROW]
    trunk_vz = -(ls * rate_s[j] * sin_s[j] + lt * rate_t[j] * sin_t[j])
    land_vz = trunk_vz + lt * rate_t[m] * sin_t[m] + ls * rate_s[m] * sin_s[m]
    check += land_y + land_vz
    out[0] = np.sqrt(var / n)  # eq. (13)
    out[1] = np.hypot(swing_vy[j], land_vz)  # eq. (14)
    out[2] = 2.0 * s1  # eq. (15)
    out[3] = max(-mean, 0.0)  # eq. (16)
    out[4] = max(-(vsum / n), 0.0)
    out[5] = 2.0 * s4  # eq. (17)
    out[6] = s5  # eq. (18)
    out[7] = abs(step - land_y)  # eq. (19)
    top = hmax if np.isnan(band_max) else band_max
    out[8] = 0.0 if lower <= top <= upper else 2.0 * dev  # eqs. (20)-(21)
    out[9] = 2.0 * pen  # eq. (22)
    out[10] = 2.0 * abs(land_z)
    out[11] = land_y
    out[12] = hmax
    out[13] = z_lo
    out[14] = z_hi
    out[15] = max(-land_z, 0.0)
    out[16] = 0.0 if np.isfinite(check) else 1.0


#: The continuous-time terms (gaitlab.continuous), in ``continuous_out``'s order: the swing
#: sole's maximum height, its penetration beyond the landing's depth, the knee's extension
#: beyond straight and the clearance deficit (0 where no clearance window is given).
CONTINUOUS_OUTPUTS = (
    "max_swing_height",
    "sole_penetration",
    "knee_overextension",
    "clearance_deficit",
)
#: What ``continuous`` holds: dt, the clearance (m), and the clearance window's intervals
#: (``gaitlab.continuous.window_intervals``: first and last index, none if first > last,
#: and the fractions of those two inside the window).
CONTINUOUS_INPUTS = ("dt", "clearance", "first", "last", "first_fraction", "last_fraction")


#: The cubic Hermite interpolant at a fraction of an interval (``gaitlab.continuous``).
_hermite = _inner(fastmath={"contract"})(hermite_value)


@_inner(fastmath={"contract"})
def _interval_extrema(p0, m0, p1, m1, h, lo, hi) -> tuple[float, float]:
    """Minimum and maximum of the interpolant on the fractions [lo, hi] of an interval, as
    ``gaitlab.continuous.interval_extrema``."""
    a = p0 - p1
    qa = 6 * a + 3 * h * (m0 + m1)
    qb = -6 * a - h * (4 * m0 + 2 * m1)
    qc = h * m0
    v0 = _hermite(p0, m0, p1, m1, h, lo)
    v1 = _hermite(p0, m0, p1, m1, h, hi)
    low, high = min(v0, v1), max(v0, v1)
    disc = qb * qb - 4 * qa * qc
    if disc >= 0:
        q = -0.5 * (qb + math.copysign(math.sqrt(disc), qb))
        roots = (
            q / qa if qa != 0 else (-qc / qb if qb != 0 else np.nan),
            qc / q if qa != 0 and q != 0 else np.nan,
        )
        for r in roots:
            if lo < r < hi:
                v = _hermite(p0, m0, p1, m1, h, r)
                low, high = min(low, v), max(high, v)
    return low, high


#: Intervals a block of the bounds: a block's control points are reduced in one vectorised
#: pass, and only a block that reaches past a threshold is scanned interval by interval.
_BLOCK = 64


@_inner(fastmath={"nnan", "ninf", "nsz"})
def _lowest(values) -> float:
    """The minimum of ``values`` (vectorised; finite values, like ``_extrema``)."""
    low = np.inf
    for v in values:
        low = _minnum(low, v)
    return low


#: The inner Bezier control points next to a sample (``gaitlab.continuous``).
_control_points = _inner(fastmath={"contract", "nnan", "ninf", "nsz"}, inline="always")(
    control_points
)


@_inner(fastmath={"contract", "nnan", "ninf", "nsz"})
def _block_bounds(p, m, h, lower, upper) -> tuple[float, float]:
    """For each ``_BLOCK`` block of the intervals from sample j to j + 1 of (values p, rates
    m), the lowest inner control point (``_control_points``) into ``lower`` and, unless
    ``upper`` is None, the highest into ``upper``, one vectorised reduction a block;
    returns the lowest and the highest sample.

    Compiled on the assumption of finite values, like ``_extrema``."""
    count = p.size - 1
    ends_low, ends_high = p[0], p[0]
    for b in range(lower.size):
        # slices indexed from 0, which LLVM vectorises (indices from j0 it does not)
        j0, j1 = b * _BLOCK, min((b + 1) * _BLOCK, count)
        p0, m0, p1, m1 = p[j0:j1], m[j0:j1], p[j0 + 1 : j1 + 1], m[j0 + 1 : j1 + 1]
        low, high = np.inf, -np.inf
        for i in range(p0.size):
            after, _ = _control_points(p0[i], m0[i], h)
            _, before = _control_points(p1[i], m1[i], h)
            low = _minnum(low, _minnum(after, before))
            ends_low = _minnum(ends_low, p1[i])
            if upper is not None:
                high = _maxnum(high, _maxnum(after, before))
                ends_high = _maxnum(ends_high, p1[i])
        lower[b] = low
        if upper is not None:
            upper[b] = high
    return ends_low, ends_high


@_inner()
def _solve_past(
    p, m, h, lower, upper, floor, top, w0, w1, window_floor, low, high, window
) -> tuple[float, float, float]:
    """The exact extremes of the intervals (sample j to j + 1 of values p, rates m) whose
    inner control points reach below ``floor`` (below the higher of it and ``window_floor``
    for w0 <= j < w1) or, unless ``upper`` is None, above ``top``, scanning only the blocks
    whose bounds (``_block_bounds``) do: returns ``low`` and ``high`` lowered and raised by
    them, and ``window`` by those of the window's intervals."""
    inside = max(floor, window_floor)
    count = p.size - 1
    for b in range(lower.size):
        j0, j1 = b * _BLOCK, min((b + 1) * _BLOCK, count)
        threshold = inside if j0 < w1 and w0 < j1 else floor
        if lower[b] >= threshold and (upper is None or upper[b] <= top):
            continue
        for j in range(j0, j1):
            after, _ = _control_points(p[j], m[j], h)
            _, before = _control_points(p[j + 1], m[j + 1], h)
            in_window = w0 <= j < w1
            threshold = inside if in_window else floor
            if min(after, before) < threshold or (upper is not None and max(after, before) > top):
                value, peak = _interval_extrema(p[j], m[j], p[j + 1], m[j + 1], h, 0.0, 1.0)
                low, high = min(low, value), max(high, peak)
                if in_window:
                    window = min(window, value)
    return low, high, window


@_inner()
def _between_samples(legs, kin, continuous, result) -> None:
    """The continuous-time terms of one candidate into ``result`` (``CONTINUOUS_OUTPUTS``),
    as ``PaperObjective._between_samples``: the swing sole from lift-off (its state mirrored
    from the landing's) to the landing, the knee over the whole cycle, wrapping around.

    As there (``gaitlab.continuous``), one pass bounds every interval by its inner control
    points, a block at a time, and the quadratic is solved only where a control point
    reaches past what matters (scanning only the ``_BLOCK`` blocks that do): below the
    floor, the clearance or straight knee and the lowest sample, above the highest sample.
    The sole's intervals run from each sample to the next of a copy with lift-off's first,
    the knee's over its own row and from its last sample to the first."""
    dt, clearance = continuous[0], continuous[1]
    k0, k1 = int(continuous[2]), int(continuous[3])
    first, last = continuous[4], continuous[5]
    z, vz = kin[2], kin[5]
    n = z.size
    knee, knee_rate = legs[0, _KNEE_ROW], legs[1, _KNEE_ROW]
    T2 = knee.size
    sole = np.empty((2, n + 1))  # the sole's values and rates
    sole[0, 0], sole[1, 0] = -z[n - 1], -vz[n - 1]
    for i in range(n):  # element by element: a slice assignment compiles numba's shape checks
        sole[0, i + 1], sole[1, i + 1] = z[i], vz[i]
    bounds = np.empty((3, (T2 + _BLOCK - 2) // _BLOCK))  # the sole's lower, upper; the knee's
    blocks = (n + _BLOCK - 1) // _BLOCK
    lower, upper = bounds[0, :blocks], bounds[1, :blocks]
    lowest, highest = _block_bounds(sole[0], sole[1], dt, lower, upper)
    window, window_floor, w0, w1 = np.inf, -np.inf, 0, 0
    if k0 <= k1:
        window, w0, w1 = _window_ends(sole[0], sole[1], dt, k0, k1, first, last)
        window_floor = min(window, clearance)
    lowest, highest, window = _solve_past(
        sole[0],
        sole[1],
        dt,
        lower,
        upper,
        min(lowest, 0.0),
        highest,
        w0,
        w1,
        window_floor,
        lowest,
        highest,
        window,
    )
    # The knee's intervals from each sample to the next, and from the last to the first.
    knee_low, _ = _block_bounds(knee, knee_rate, dt, bounds[2], None)
    floor = min(knee_low, 0.0)
    after, _ = _control_points(knee[T2 - 1], knee_rate[T2 - 1], dt)
    _, before = _control_points(knee[0], knee_rate[0], dt)
    if min(after, before) < floor:
        value, _ = _interval_extrema(
            knee[T2 - 1], knee_rate[T2 - 1], knee[0], knee_rate[0], dt, 0.0, 1.0
        )
        knee_low = min(knee_low, value)
    knee_low, _, _ = _solve_past(
        knee, knee_rate, dt, bounds[2], None, floor, np.inf, 0, 0, -np.inf, knee_low, 0.0, 0.0
    )
    result[0] = highest
    result[1] = max(-lowest - max(-z[n - 1], 0.0), 0.0)
    result[2] = max(-knee_low, 0.0)
    result[3] = max(clearance - window, 0.0)


@_inner()
def _window_ends(p, m, h, k0, k1, first, last) -> tuple[float, int, int]:
    """The clearance window over the intervals k0..k1 (sample j to j + 1 of values p, rates
    m), the first from the fraction ``first``, the last to ``last``: the minimum of its
    partial ends, solved exactly, and of the samples of its whole intervals w0..w1 - 1,
    with w0 and w1."""
    low = np.inf
    if first > 0.0 or (k0 == k1 and last < 1.0):
        hi = last if k0 == k1 else 1.0
        low, _ = _interval_extrema(p[k0], m[k0], p[k0 + 1], m[k0 + 1], h, first, hi)
    if k1 != k0 and last < 1.0:
        value, _ = _interval_extrema(p[k1], m[k1], p[k1 + 1], m[k1 + 1], h, 0.0, last)
        low = min(low, value)
    w0, w1 = k0 + (first > 0.0), k1 + (last == 1.0)
    if w0 < w1:
        low = min(low, _lowest(p[w0 : w1 + 1]))
    return low, w0, w1


@njit(cache=True, error_model="numpy", nogil=True)
def evaluate_rows(
    start,
    stop,
    hip_coef,
    X,
    R,
    hip_basis,
    hip_segments,
    knee_basis,
    knee_segments,
    profile,
    hip_side,
    robot,
    limit,
    upper,
    targets,
    torque,
    torque_out,
    continuous,
    continuous_out,
    out,
) -> None:
    """Raw terms of candidates ``start`` to ``stop - 1`` into their rows of ``out`` (P x
    ``OUTPUTS``); with torque constants (else None for both) also the torque terms into
    ``torque_out`` (P x ``TORQUE_OUTPUTS``), with continuous-time inputs (else None for both,
    ``CONTINUOUS_INPUTS``) the continuous-time terms into ``continuous_out`` (P x
    ``CONTINUOUS_OUTPUTS``). Releases the GIL, so that ``evaluate`` runs row ranges on
    threads of its own."""
    T2 = hip_side.size
    # Work arrays, each of whose rows a candidate writes before it reads them.
    legs = np.empty((3, 3, T2))
    trig = np.empty((2, 2, T2))
    kin = np.empty((6, T2 // 2))
    hb, hr, hn = hip_segments
    kb, kr, kn = knee_segments
    for c in range(start, stop):
        thigh = legs[0, _THIGH_ROW], legs[1, _THIGH_ROW], legs[2, _THIGH_ROW]
        knee = legs[0, _KNEE_ROW], legs[1, _KNEE_ROW], legs[2, _KNEE_ROW]
        knee_coef = X[c, 6:9]
        # The steady R schedule where the candidate's support and swing factors differ.
        if R[c, 0] != R[c, 2] or R[c, 1] != R[c, 3]:
            _series(hip_coef[c], hip_basis, hb, hr, hn, *thigh, 1.0, 0.0)
            _series(knee_coef, knee_basis, kb, kr, kn, *knee, 1.0, 0.0)
            _scale_profile(*thigh, R[c, 0], R[c, 2], profile[0], X[c, 9])
            _scale_profile(*knee, R[c, 1], R[c, 3], profile[1], X[c, 10])
        else:
            _series(hip_coef[c], hip_basis, hb, hr, hn, *thigh, R[c, 0], X[c, 9])
            _series(knee_coef, knee_basis, kb, kr, kn, *knee, R[c, 1], X[c, 10])
        for d in range(3):
            thigh, knee, shank = legs[d, _THIGH_ROW], legs[d, _KNEE_ROW], legs[d, _SHANK_ROW]
            for j in range(T2):
                shank[j] = thigh[j] + knee[j]
        over = sincos(legs[0, _THIGH_ROW], trig[0, 0], trig[1, 0])
        over += sincos(legs[0, _SHANK_ROW], trig[0, 1], trig[1, 1])
        peaks = _kinematics(legs, trig, robot, torque, continuous, kin)
        band_max = np.nan
        if continuous is not None:
            _between_samples(legs, kin, continuous, continuous_out[c])
            band_max = continuous_out[c, 0]
        if torque is not None:
            energy = _total(kin[4])
            torque_out[c, 0], torque_out[c, 1], torque_out[c, 2] = peaks
            torque_out[c, 3] = energy * torque[_T_DT]
        _reduce(
            legs,
            trig,
            kin,
            X[c, 9],
            hip_side,
            robot,
            limit,
            upper,
            targets[0, c],
            targets[1, c],
            targets[2, c],
            band_max,
            out[c],
        )
        inputs = 0.0
        for v in hip_coef[c]:
            inputs += v
        for v in X[c]:
            inputs += v
        for v in R[c]:
            inputs += v
        if torque is not None:
            inputs += energy
        if over or not np.isfinite(inputs):
            out[c, -1] = 1.0


#: Thread pools of ``evaluate``, by process and number of threads, made when first needed (a
#: process forked from one with a pool has none of its threads).
_POOLS: dict[tuple[int, int], ThreadPoolExecutor] = {}
#: The least work (candidates x samples of a cycle) ``evaluate`` gives a range: about 0.3 ms
#: of the kernel's, some six times what handing a range to a thread costs (so a population of
#: 30 on the 10 ms grid, 6,000, runs in one range whatever ``threads``).
MIN_RANGE_WORK = 20_000


def evaluate(
    threads: int,
    hip_coef: np.ndarray,
    X: np.ndarray,
    R: np.ndarray,
    hip_basis: np.ndarray,
    *rest: Any,
) -> None:
    """``evaluate_rows`` over every candidate (the arguments: its own after ``start`` and
    ``stop``), in up to ``threads`` ranges of rows at once (at most one a core, each of at
    least ``MIN_RANGE_WORK``): one range in this thread, the others on a pool's threads.
    Each candidate's terms are computed by the same compiled code on any number of threads,
    so they are bit-identical to one thread's.
    """
    arrays = (hip_coef, X, R, hip_basis, *rest)
    count = X.shape[0]
    work = count * hip_basis.shape[2]  # the basis: 3 x rows x samples
    ranges = min(threads, os.cpu_count() or 1, count, max(1, work // MIN_RANGE_WORK))
    if ranges <= 1:
        evaluate_rows(0, count, *arrays)
        return
    key = (os.getpid(), ranges)
    pool = _POOLS.get(key)
    if pool is None:
        pool = _POOLS[key] = ThreadPoolExecutor(ranges - 1, "gaitlab-kernel")
    bounds = np.linspace(0, count, ranges + 1).astype(np.int64)
    others = [
        pool.submit(evaluate_rows, bounds[k], bounds[k + 1], *arrays) for k in range(1, ranges)
    ]
    evaluate_rows(bounds[0], bounds[1], *arrays)
    for other in others:
        other.result()
