"""Standard benchmark problems as objectives: six classic functions and the BBOB suite.

They follow the objective protocol of ``PaperObjective`` that the optimisers and
task=optimize use: ``evaluate(X)`` maps a P x D array to a dict of arrays with ``score`` and
``feasible`` (always True: the problems are box-constrained only), ``lower`` and ``upper``
are the box, ``terms`` the keys of ``evaluate`` and ``name`` the name in summary.parquet.
The score is the error to the known optimum, f(x) - f_opt, so 0 is solved everywhere.

Functions (batched; bounds as in pygmo 2.20, so the results compare with its problems):

============  ==================================================================  ===============
sphere        sum x_i^2                                                          [-5.12, 5.12]
rosenbrock    sum 100 (x_{i+1} - x_i^2)^2 + (1 - x_i)^2                           [-5, 10]
rastrigin     10 D + sum x_i^2 - 10 cos(2 pi x_i)                                [-5.12, 5.12]
ackley        20 + e - 20 exp(-0.2 sqrt(mean x_i^2)) - exp(mean cos(2 pi x_i))    [-15, 30]
griewank      1 + sum x_i^2 / 4000 - prod cos(x_i / sqrt(i))                      [-600, 600]
schwefel      418.9828872724338 D - sum x_i sin(sqrt|x_i|)                         [-500, 500]
============  ==================================================================  ===============

All have f_opt = 0 at x = 0 (x = 1 for Rosenbrock), except Schwefel, whose optimum
x_i = 420.968746 gives the tiny f_opt = ``schwefel(x*)`` subtracted here.

``BBOB`` wraps one problem of the COCO platform's noiseless suite (Hansen et al. 2009,
``pip install coco-experiment``, imported as ``cocoex``): functions 1-24, any dimension COCO
supports, instance 1 and up, box [-5, 5]^D; f_opt comes from COCO's x_opt.
"""

from __future__ import annotations

import os
import tempfile
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from gaitlab.registry import objectives

SCHWEFEL_X = 420.968746


def sphere(X: np.ndarray) -> np.ndarray:
    """sum x_i^2."""
    return np.einsum("ij,ij->i", X, X)


def rosenbrock(X: np.ndarray) -> np.ndarray:
    """sum_{i<D} 100 (x_{i+1} - x_i^2)^2 + (1 - x_i)^2."""
    return (100.0 * (X[:, 1:] - X[:, :-1] ** 2) ** 2 + (1.0 - X[:, :-1]) ** 2).sum(axis=1)


def rastrigin(X: np.ndarray) -> np.ndarray:
    """10 D + sum x_i^2 - 10 cos(2 pi x_i)."""
    return 10.0 * X.shape[1] + (X**2 - 10.0 * np.cos(2.0 * np.pi * X)).sum(axis=1)


def ackley(X: np.ndarray) -> np.ndarray:
    """20 + e - 20 exp(-0.2 sqrt(mean x_i^2)) - exp(mean cos(2 pi x_i))."""
    return (
        20.0
        + np.e
        - 20.0 * np.exp(-0.2 * np.sqrt((X**2).mean(axis=1)))
        - np.exp(np.cos(2.0 * np.pi * X).mean(axis=1))
    )


def griewank(X: np.ndarray) -> np.ndarray:
    """1 + sum x_i^2 / 4000 - prod cos(x_i / sqrt(i))."""
    i = np.sqrt(np.arange(1, X.shape[1] + 1))
    return 1.0 + (X**2).sum(axis=1) / 4000.0 - np.cos(X / i).prod(axis=1)


def schwefel(X: np.ndarray) -> np.ndarray:
    """418.9828872724338 D - sum x_i sin(sqrt|x_i|)."""
    return 418.9828872724338 * X.shape[1] - (X * np.sin(np.sqrt(np.abs(X)))).sum(axis=1)


#: name: (function, lower bound, upper bound, a minimiser's coordinate)
FUNCTIONS: dict[str, tuple[Callable[[np.ndarray], np.ndarray], float, float, float]] = {
    "sphere": (sphere, -5.12, 5.12, 0.0),
    "rosenbrock": (rosenbrock, -5.0, 10.0, 1.0),
    "rastrigin": (rastrigin, -5.12, 5.12, 0.0),
    "ackley": (ackley, -15.0, 30.0, 0.0),
    "griewank": (griewank, -600.0, 600.0, 0.0),
    "schwefel": (schwefel, -500.0, 500.0, SCHWEFEL_X),
}


class Benchmark:
    """A box-constrained test problem scored by its error f(x) - f_opt (the objective protocol)."""

    terms = ("score", "feasible")
    name = "benchmark"

    @staticmethod
    def name_of(**params: Any) -> str:
        """The name a problem of these constructor arguments has (its ``name``)."""
        return "benchmark"

    def __init__(self, lower: np.ndarray, upper: np.ndarray, f_opt: float) -> None:
        self.lower = np.asarray(lower, dtype=float)
        self.upper = np.asarray(upper, dtype=float)
        self.f_opt = float(f_opt)

    @property
    def dim(self) -> int:
        """The number of variables D."""
        return self.lower.size

    def f(self, X: np.ndarray) -> np.ndarray:
        """The raw function values of a P x D population."""
        raise NotImplementedError

    def evaluate(self, X: np.ndarray) -> dict[str, np.ndarray]:
        """score = f(x) - f_opt for each row, and feasible (all True)."""
        X = np.atleast_2d(np.asarray(X, dtype=float))
        return {"score": self.f(X) - self.f_opt, "feasible": np.ones(len(X), dtype=bool)}

    def __call__(self, X: np.ndarray) -> np.ndarray:
        """Errors of a population (P x D -> P), for the optimisers."""
        return self.evaluate(X)["score"]


def _check_dim(dim: int, smallest: int = 1) -> int:
    if isinstance(dim, bool) or int(dim) != dim or dim < smallest:
        raise ValueError(f"dim must be an integer >= {smallest}, got {dim}")
    return int(dim)


@objectives.register("standard_function")
class StandardFunction(Benchmark):
    """One of ``FUNCTIONS`` in ``dim`` dimensions on its usual box (see the module table)."""

    def __init__(self, function: str = "sphere", dim: int = 10) -> None:
        if function not in FUNCTIONS:
            raise ValueError(f"function must be one of {', '.join(FUNCTIONS)}, got {function!r}")
        dim = _check_dim(dim, 2 if function == "rosenbrock" else 1)
        self.fun, low, high, x_opt = FUNCTIONS[function]
        f_opt = float(self.fun(np.full((1, dim), x_opt))[0])
        super().__init__(np.full(dim, low), np.full(dim, high), f_opt)
        self.name = self.name_of(function=function)

    @staticmethod
    def name_of(**params: Any) -> str:
        """The function's name: ``sphere``."""
        return str(params["function"])

    def f(self, X: np.ndarray) -> np.ndarray:
        """The function's values."""
        return self.fun(X)


@objectives.register("bbob")
class BBOB(Benchmark):
    """BBOB function ``function`` (1-24), instance ``instance``, in ``dim`` dimensions, via COCO."""

    #: The dimensions COCO's bbob suite provides.
    DIMS = (2, 3, 5, 10, 20, 40)

    def __init__(self, function: int = 1, dim: int = 10, instance: int = 1) -> None:
        if isinstance(function, bool) or function not in range(1, 25):
            raise ValueError(f"function must be an integer in 1..24, got {function}")
        if dim not in self.DIMS:
            raise ValueError(f"dim must be one of {', '.join(map(str, self.DIMS))}, got {dim}")
        if isinstance(instance, bool) or int(instance) != instance or instance < 1:
            raise ValueError(f"instance must be an integer >= 1, got {instance}")
        try:
            import cocoex  # optional, and slow to import: pip install coco-experiment
        except ImportError:
            raise ValueError(
                "objective=bbob needs the coco-experiment package: pip install coco-experiment"
            ) from None

        options = f"function_indices:{function} dimensions:{dim} instance_indices:{instance}"
        self.problem = cocoex.Suite("bbob", "", options)[0]
        super().__init__(self.problem.lower_bounds, self.problem.upper_bounds, self._f_opt())
        self.name = self.name_of(function=function, instance=instance)

    @staticmethod
    def name_of(**params: Any) -> str:
        """The function and instance: ``bbob_f3_i1``."""
        return f"bbob_f{params['function']}_i{params['instance']}"

    def _f_opt(self) -> float:
        """f(x_opt); COCO writes x_opt to a file in the working directory: a temporary one."""
        here = os.getcwd()
        with tempfile.TemporaryDirectory() as tmp:
            os.chdir(tmp)
            try:
                self.problem._best_parameter("print")
            finally:
                os.chdir(here)
            x_opt = np.loadtxt(Path(tmp) / "._bbob_problem_best_parameter.txt")
        return float(self.problem(x_opt))

    def f(self, X: np.ndarray) -> np.ndarray:
        """COCO's values, one row at a time (COCO evaluates single points)."""
        return np.array([self.problem(x) for x in X])
