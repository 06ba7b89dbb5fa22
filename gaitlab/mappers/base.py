"""The step-length mapper interface: desired step length -> the four R factors of Table 4.

A mapper learns, from a few gaits searched at fixed step lengths (Table 4), the relationship
between a desired step length and the factors (R_hs,support, R_ks,support, R_hs,swing,
R_ks,swing) that scale the joint trajectories (Section 5.4). Mappers follow scikit-learn's
conventions: hyperparameters are keyword arguments of ``__init__`` (validated there, nothing
else done), ``fit`` learns from the data and returns ``self``, learnt attributes end with an
underscore, and ``get_params`` reads the hyperparameters back from the ``__init__`` signature.

Everything shared lives here: input validation, the fitted-range check of ``predict``, the
not-fitted check and JSON save / restore. A subclass sets ``name`` (its registry name) and
implements ``_fit``, ``_predict`` and ``_fitted_shapes`` (and optionally ``_check_state``).
"""

from __future__ import annotations

import inspect
import json
import os
from abc import ABC, abstractmethod
from pathlib import Path
from typing import Any, ClassVar

import numpy as np

from gaitlab.io import write_atomic

#: Version of the JSON layout written by ``StepLengthMapper.save``.
FORMAT_VERSION = 1

#: The R columns, in Table 4's order; ``fit`` takes and ``predict`` returns them in this order.
OUTPUT_NAMES: tuple[str, ...] = ("hs_support", "ks_support", "hs_swing", "ks_swing")
N_OUTPUTS = len(OUTPUT_NAMES)

#: Commanded step lengths this close (in metres) outside the fitted range are treated as on its
#: boundary, so round-off (e.g. 0.1 * 0.5 vs 0.05) does not trip the range check.
RANGE_TOLERANCE = 1e-12

# A fitted-array shape; ``None`` matches any length along that axis.
Shape = tuple[int | None, ...]


class MapperFileError(ValueError):
    """A saved mapper file cannot be read: missing, not JSON, unknown mapper or bad fields."""


class NotFittedError(RuntimeError):
    """``predict`` or ``save`` was called on a mapper before ``fit``."""


def _fmt(x: float) -> str:
    return f"{x:.6g}"


class StepLengthMapper(ABC):
    """Base class: maps step lengths (m) to rows (hs_support, ks_support, hs_swing, ks_swing).

    Fitted attributes common to all mappers: ``step_length_min_`` and ``step_length_max_``,
    the range of the training step lengths; ``predict`` refuses step lengths outside it.
    """

    #: The mapper's name in ``gaitlab.registry.mappers``; written to and read from saved files.
    name: ClassVar[str] = ""

    # -- hyperparameters -------------------------------------------------------------------

    @classmethod
    def _param_names(cls) -> list[str]:
        sig = inspect.signature(cls.__init__)
        names = []
        for p in list(sig.parameters.values())[1:]:
            if p.kind in (p.VAR_POSITIONAL, p.VAR_KEYWORD):
                raise TypeError(f"{cls.__name__}.__init__ must not take *args or **kwargs")
            names.append(p.name)
        return names

    def get_params(self) -> dict[str, Any]:
        """The hyperparameters, by name, as given to ``__init__`` (lists are copied)."""
        out: dict[str, Any] = {}
        for name in self._param_names():
            value = getattr(self, name)
            out[name] = list(value) if isinstance(value, list) else value
        return out

    def __repr__(self) -> str:
        args = ", ".join(f"{k}={v!r}" for k, v in self.get_params().items())
        return f"{type(self).__name__}({args})"

    # -- fit / predict ---------------------------------------------------------------------

    def fit(self, step_lengths: Any, R: Any) -> StepLengthMapper:
        """Learn the mapping from N step lengths (m, shape (N,)) to R (shape (N, 4)).

        R's columns are in Table 4's order: hs_support, ks_support, hs_swing, ks_swing.
        Returns ``self``.
        """
        x = np.asarray(step_lengths, dtype=float)
        y = np.asarray(R, dtype=float)
        if x.ndim != 1:
            raise ValueError(f"step_lengths must be a 1-D array, got shape {x.shape}")
        if y.shape != (x.size, N_OUTPUTS):
            raise ValueError(
                f"R must have shape ({x.size}, {N_OUTPUTS}) (columns {', '.join(OUTPUT_NAMES)}),"
                f" got {y.shape}"
            )
        if not (np.all(np.isfinite(x)) and np.all(np.isfinite(y))):
            raise ValueError("step_lengths and R must be finite")
        if x.size < 2 or x.min() == x.max():
            raise ValueError("fit needs at least two different step lengths")
        self._fit(x, y)
        self.step_length_min_ = float(x.min())
        self.step_length_max_ = float(x.max())
        return self

    def predict(self, step_lengths: Any) -> np.ndarray:
        """R rows (shape (M, 4)) for M commanded step lengths (m; a scalar counts as M = 1).

        Raises ValueError for a step length outside the fitted range [min, max].
        """
        self._check_fitted()
        x = np.atleast_1d(np.asarray(step_lengths, dtype=float))
        if x.ndim != 1:
            raise ValueError(f"step_lengths must be a scalar or a 1-D array, got shape {x.shape}")
        if not np.all(np.isfinite(x)):
            raise ValueError("commanded step lengths must be finite")
        lo, hi = self.step_length_min_, self.step_length_max_
        outside = (x < lo - RANGE_TOLERANCE) | (x > hi + RANGE_TOLERANCE)
        if outside.any():
            bad = float(x[np.argmax(outside)])
            raise ValueError(
                f"commanded step length {_fmt(bad)} m is outside the mapper's range "
                f"[{_fmt(lo)}, {_fmt(hi)}] m"
            )
        return self._predict(np.clip(x, lo, hi))

    def is_fitted(self) -> bool:
        """Whether ``fit`` (or a load) has set the fitted attributes."""
        return hasattr(self, "step_length_max_")

    def _check_fitted(self) -> None:
        if not self.is_fitted():
            raise NotFittedError(
                f"this {type(self).__name__} is not fitted yet; call fit(step_lengths, R) first"
            )

    @abstractmethod
    def _fit(self, x: np.ndarray, y: np.ndarray) -> None:
        """Set the subclass's fitted attributes from validated x (N,) and y (N, 4)."""

    @abstractmethod
    def _predict(self, x: np.ndarray) -> np.ndarray:
        """R rows (M, 4) for validated step lengths x (M,) inside the fitted range."""

    @abstractmethod
    def _fitted_shapes(self) -> dict[str, Shape]:
        """The subclass's fitted array attributes and their shapes (None = any length)."""

    def _check_state(self) -> None:  # noqa: B027 - optional hook, empty by default
        """Cross-field checks after a restore; raise ValueError naming the problem."""

    # -- save / restore --------------------------------------------------------------------

    def _all_fitted_shapes(self) -> dict[str, Shape]:
        return {"step_length_min_": (), "step_length_max_": (), **self._fitted_shapes()}

    def to_state(self) -> dict[str, Any]:
        """The JSON-ready description of this fitted mapper (what ``save`` writes)."""
        self._check_fitted()
        if not self.name:
            raise TypeError(f"{type(self).__name__} must set its registry name in 'name'")
        fitted = {}
        for attr in self._all_fitted_shapes():
            value = np.asarray(getattr(self, attr), dtype=float)
            fitted[attr] = value.tolist()
        return {
            "format_version": FORMAT_VERSION,
            "mapper": self.name,
            "outputs": list(OUTPUT_NAMES),
            "params": self.get_params(),
            "fitted": fitted,
        }

    def save(self, path: str | os.PathLike[str]) -> Path:
        """Write the fitted mapper to ``path`` as JSON, atomically; returns the path.

        The text goes to a temporary file in the same directory, which then replaces ``path``
        (``gaitlab.io.write_atomic``), so a reader never sees a half-written file; the file
        gets the permissions of gaitlab's other outputs (0666 less the umask). Floats are
        written with ``repr`` precision, so a loaded mapper predicts bit-for-bit the same values.
        """
        text = json.dumps(self.to_state(), indent=2, allow_nan=False) + "\n"
        return write_atomic(Path(path), lambda tmp: tmp.write_text(text, encoding="utf-8"))

    @classmethod
    def from_state(cls, params: Any, fitted: Any) -> StepLengthMapper:
        """Rebuild a fitted mapper from the ``params`` and ``fitted`` parts of ``to_state``.

        Raises ValueError (one line) for missing, unexpected or ill-shaped entries.
        """
        if not isinstance(params, dict):
            raise ValueError(f"'params' must be an object, got {type(params).__name__}")
        expected = cls._param_names()
        missing = [p for p in expected if p not in params]
        extra = [p for p in params if p not in expected]
        if missing:
            raise ValueError(f"hyperparameter(s) missing from 'params': {', '.join(missing)}")
        if extra:
            raise ValueError(
                f"unexpected hyperparameter(s) in 'params': {', '.join(map(str, extra))}; "
                f"{cls.__name__} takes {', '.join(expected)}"
            )
        try:
            mapper = cls(**params)
        except (TypeError, ValueError) as exc:
            raise ValueError(f"invalid hyperparameters: {exc}") from None
        if not isinstance(fitted, dict):
            raise ValueError(f"'fitted' must be an object, got {type(fitted).__name__}")
        for attr, shape in mapper._all_fitted_shapes().items():
            if attr not in fitted:
                raise ValueError(f"fitted field {attr!r} is missing")
            try:
                value = np.array(fitted[attr], dtype=float)
            except (TypeError, ValueError):
                raise ValueError(f"fitted field {attr!r} is not a numeric array") from None
            ok = value.ndim == len(shape) and all(
                want is None or want == got for want, got in zip(shape, value.shape, strict=True)
            )
            if not ok:
                want = "(" + ", ".join("N" if s is None else str(s) for s in shape) + ")"
                raise ValueError(f"fitted field {attr!r} has shape {value.shape}, expected {want}")
            if not np.all(np.isfinite(value)):
                raise ValueError(f"fitted field {attr!r} is not finite")
            setattr(mapper, attr, float(value) if value.ndim == 0 else value)
        if not mapper.step_length_min_ < mapper.step_length_max_:
            raise ValueError("fitted range needs step_length_min_ < step_length_max_")
        mapper._check_state()
        return mapper
