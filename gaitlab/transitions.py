"""Smooth changes of the R factors at landings: the quintic of eqs. (34)-(35).

When a leg changes role at a landing its R factors move from the old value to the new one
along R(t) = c0 + c1 t + ... + c5 t^5 over ``duration`` seconds (0.4 s in Section 5.3), with
zero first and second derivatives at both ends (eq. 35). In normalised time s in [0, 1]
that polynomial is R0 + (R1 - R0) (10 s^3 - 15 s^4 + 6 s^5).
"""

from __future__ import annotations

import numpy as np


def quintic_blend(s: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The rest-to-rest quintic on [0, 1] and its first two derivatives (eqs. 34-35).

    ``s`` outside [0, 1] is clipped, so the blend holds 0 before and 1 after.
    """
    s = np.clip(s, 0.0, 1.0)
    s2 = s * s
    value = s2 * s * (10.0 + s * (-15.0 + 6.0 * s))
    d1 = 30.0 * s2 * (1.0 - s) ** 2
    d2 = 60.0 * s * (1.0 - s) * (1.0 - 2.0 * s)
    return value, d1, d2


def smooth_steps(
    t: np.ndarray, switch_times: np.ndarray, values: np.ndarray, duration: float
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """A piecewise-constant schedule whose jumps are quintic transitions.

    Parameters
    ----------
    t:
        Sample times, shape (T,).
    switch_times:
        Start of each transition, shape (K,), increasing and at least ``duration`` apart.
    values:
        The value before the first switch and after each one, shape (P, K + 1).
    duration:
        Length of each transition in seconds (> 0).

    Returns
    -------
    The schedule and its first and second time derivatives, each of shape (P, T).
    """
    t = np.asarray(t, dtype=float)
    switch_times = np.asarray(switch_times, dtype=float)
    values = np.atleast_2d(np.asarray(values, dtype=float))
    s = (t[None, :] - switch_times[:, None]) / duration  # (K, T)
    blend, d1, d2 = quintic_blend(s)
    jumps = np.diff(values, axis=1)  # (P, K)
    return (
        values[:, :1] + jumps @ blend,
        (jumps @ d1) / duration,
        (jumps @ d2) / duration**2,
    )
