"""The baseline step-length mapper: Yang et al.'s (2007) lookup table, reference [6].

``fit`` stores the table of (step length, R row) pairs, sorted by step length; ``predict``
interpolates it, per R column, linearly (``numpy.interp``) or by taking the nearest row.
"""

import numpy as np

from gaitlab.mappers.base import N_OUTPUTS, Shape, StepLengthMapper
from gaitlab.registry import mappers

INTERPOLATIONS = ("linear", "nearest")


@mappers.register("lookup")
class LookupTableMapper(StepLengthMapper):
    """Lookup table of R rows by step length.

    Parameters
    ----------
    interpolation:
        "linear" (default): piecewise-linear interpolation between neighbouring rows, per
        column. "nearest": the row of the nearest tabulated step length; a query exactly
        half-way between two rows takes the shorter step's row.

    Fitted attributes
    -----------------
    table_step_lengths_:
        Array (N,) of the tabulated step lengths (m), strictly increasing.
    table_R_:
        Array (N, 4) of the matching R rows (hs_support, ks_support, hs_swing, ks_swing).
    step_length_min_, step_length_max_:
        The first and last tabulated step lengths (m).
    """

    name = "lookup"

    def __init__(self, interpolation: str = "linear") -> None:
        if interpolation not in INTERPOLATIONS:
            raise ValueError(
                f"interpolation must be one of {', '.join(map(repr, INTERPOLATIONS))}, "
                f"got {interpolation!r}"
            )
        self.interpolation = interpolation

    def _fit(self, x: np.ndarray, y: np.ndarray) -> None:
        order = np.argsort(x, kind="stable")
        xs, ys = x[order], y[order]
        dup = np.flatnonzero(np.diff(xs) == 0)
        if dup.size:
            raise ValueError(
                f"duplicate step length {xs[dup[0]]:.6g} m in the table; "
                "a lookup table needs one row per step length"
            )
        self.table_step_lengths_ = xs
        self.table_R_ = ys

    def _predict(self, x: np.ndarray) -> np.ndarray:
        xs, ys = self.table_step_lengths_, self.table_R_
        if self.interpolation == "linear":
            return np.column_stack([np.interp(x, xs, ys[:, j]) for j in range(N_OUTPUTS)])
        # nearest: between rows i-1 and i, take i-1 unless i is strictly closer.
        i = np.clip(np.searchsorted(xs, x), 1, xs.size - 1)
        take_right = (xs[i] - x) < (x - xs[i - 1])
        return ys[np.where(take_right, i, i - 1)].copy()

    def _fitted_shapes(self) -> dict[str, Shape]:
        return {"table_step_lengths_": (None,), "table_R_": (None, N_OUTPUTS)}

    def _check_state(self) -> None:
        xs = self.table_step_lengths_
        if self.table_R_.shape[0] != xs.size:
            raise ValueError(
                f"table_R_ has {self.table_R_.shape[0]} rows but table_step_lengths_ has "
                f"{xs.size} entries"
            )
        if xs.size < 2 or not np.all(np.diff(xs) > 0):
            raise ValueError("table_step_lengths_ must hold >= 2 strictly increasing values")
        if (xs[0], xs[-1]) != (self.step_length_min_, self.step_length_max_):
            raise ValueError("step_length_min_/step_length_max_ do not match the table's ends")
