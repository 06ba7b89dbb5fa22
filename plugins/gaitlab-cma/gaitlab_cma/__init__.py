"""CMA-ES (Hansen and Ostermeier 2001) from Hansen's ``cma`` package as a gaitlab optimiser.

Registered through the ``gaitlab.optimizers`` entry point as ``cma``:
``gaitlab optimizer=cma optimizer.sigma=0.3``; with restarts as ``cma_ipop`` (IPOP-CMA-ES,
Auger and Hansen 2005) and ``cma_bipop`` (BIPOP-CMA-ES, Hansen 2009). ``cma`` takes over 2 s
to import, so it is imported when a run starts, not when gaitlab reads its registry.
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Sequence
from typing import Any

import numpy as np

from gaitlab.optim.base import LibraryOptimizer

__all__ = ["CMAES", "CMAIPOP", "CMABIPOP", "mirror"]
__version__ = "0.1.0"


def mirror(X: np.ndarray, lower: np.ndarray, upper: np.ndarray) -> np.ndarray:
    """Reflect every component into [lower, upper] at the bounds, repeatedly (a triangle wave)."""
    width = upper - lower
    t = np.mod(X - lower, 2 * width)
    return lower + np.where(t > width, 2 * width - t, t)


class CMAES(LibraryOptimizer):
    """``cma.CMAEvolutionStrategy`` with ``pop_size`` offspring per generation (lambda).

    The initial mean is ``x0`` if given, else uniform in the initialisation box
    (``init_low``/``init_high``, by default the bounds), and the initial step size is
    ``sigma`` times each coordinate's box width (cma's ``CMA_stds``). ``optimizer=
    cma_published_start`` (``conf/optimizer``) starts from the generator's published gait
    with sigma = 0.05. cma samples without bounds and each sample is mirrored into
    the box (``mirror``), so every candidate lies in it and cma learns f(mirror(x)): the
    same idea as cma's own BoundTransform, vectorised, which cuts cma's time per generation
    of 30 from about 4.7 ms to 1.4 ms. cma's termination criteria are switched off: the run
    spends its budget, like every gaitlab optimiser. Non-finite scores go to cma as 1e300.

    Parameters
    ----------
    sigma:
        The initial step size as a fraction of each coordinate's box width (> 0).
    x0:
        The initial mean (one number per parameter, within the bounds), or null: uniform in
        the initialisation box.
    """

    def __init__(
        self,
        sigma: float = 0.3,
        pop_size: int = 30,
        generations: int = 200,
        max_evaluations: int | None = None,
        init_low: float | None = None,
        init_high: float | None = None,
        x0: Sequence[float] | None = None,
        constraints: str = "penalty",
        polish: float = 0.0,
    ) -> None:
        if not 0 < sigma < np.inf:
            raise ValueError(
                f"sigma must be a number > 0 (a fraction of the box width), got {sigma}"
            )
        super().__init__(
            pop_size, generations, max_evaluations, init_low, init_high, constraints, polish
        )
        self.sigma = float(sigma)
        self.x0 = None if x0 is None else np.array(x0, dtype=float)
        if self.x0 is not None and not (self.x0.ndim == 1 and np.isfinite(self.x0).all()):
            raise ValueError(f"x0 must be null or a list of finite numbers, got {x0}")

    @classmethod
    def min_pop_size(cls) -> int:
        """CMA-ES needs at least two offspring (mu >= 1)."""
        return 2

    #: cma's termination criteria switched off (the run spends its budget in one run).
    NEVER_STOP: dict[str, Any] = {
        "tolfun": 0,
        "tolfunhist": 0,
        "tolflatfitness": np.inf,
        "tolx": 0,
        "tolstagnation": np.inf,
        "tolconditioncov": np.inf,
        "maxiter": np.inf,
    }

    def warm_start(self, candidates: np.ndarray, step: float) -> None:
        """Start the next run with its mean at the first candidate and sigma ``step``."""
        first = np.atleast_2d(np.asarray(candidates, dtype=float))[0]
        if not np.isfinite(first).all() or not 0 < step <= 1:
            raise ValueError("a warm start needs a finite candidate and a step in (0, 1]")
        self.x0, self.sigma = first, float(step)

    def _start(self) -> None:
        self.es = self._strategy(self.pop_size, self.sigma, self.NEVER_STOP)

    def _strategy(self, popsize: int, sigma: float, stopping: dict[str, Any]) -> Any:
        """A new ``cma.CMAEvolutionStrategy``: lambda = ``popsize``, the mean uniform in the
        initialisation box, step ``sigma`` box widths, its seed from the run's generator."""
        import cma  # heavy: only when a run starts

        options = {
            "popsize": popsize,
            "CMA_stds": list(self.upper - self.lower),
            "seed": int(self.rng.integers(1, 2**31 - 1)),
            "verbose": -9,
            **stopping,
        }
        x0 = self.sample((self.lower.size,)) if self.x0 is None else self.x0
        if x0.shape != self.lower.shape or np.any(x0 < self.lower) or np.any(x0 > self.upper):
            raise ValueError(
                f"x0 must hold {self.lower.size} numbers within the bounds, got "
                f"{[float(v) for v in x0]}"
            )
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            return cma.CMAEvolutionStrategy(x0, sigma, options)

    def _ask(self) -> np.ndarray:
        self._asked = self.es.ask()
        return mirror(np.array(self._asked), self.lower, self.upper)

    def _tell(self, trials: np.ndarray, scores: np.ndarray) -> None:
        finite = np.where(np.isfinite(scores), scores, 1e300)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            self.es.tell(self._asked, finite.tolist())


class CMAIPOP(CMAES):
    """IPOP-CMA-ES (Auger and Hansen 2005): CMA-ES restarted, from a new uniform mean, with
    its population multiplied by ``increase`` each time one of cma's own termination
    criteria (its defaults: tolfun, tolx, stagnation, flat fitness, conditioning, maxiter)
    ends a run, until gaitlab's budget is spent.

    The budget is ``max_evaluations`` if set, else ``pop_size x (generations + 1)`` (6,030
    by default, as for every optimiser); the first run's lambda is ``initial_pop_size``
    (null: cma's default 4 + floor(3 ln D)). The last batch is cut to the evaluations left.
    ``record()`` gives each generation's run (``restart``, 0 for the first), its lambda
    (``popsize``) and its regime (``large``: 1 for IPOP's runs), so the history shows how the
    budget was split.

    Parameters
    ----------
    sigma:
        The initial step size of every run, as a fraction of each coordinate's box width.
    initial_pop_size:
        The first run's lambda (>= 2), or null: cma's default 4 + floor(3 ln D).
    increase:
        The factor of lambda from one (large-regime) run to the next (> 1; 2 in IPOP).
    """

    def __init__(
        self,
        sigma: float = 0.3,
        initial_pop_size: int | None = None,
        increase: float = 2.0,
        pop_size: int = 30,
        generations: int = 200,
        max_evaluations: int | None = None,
        init_low: float | None = None,
        init_high: float | None = None,
        constraints: str = "penalty",
        polish: float = 0.0,
    ) -> None:
        if initial_pop_size is not None and not (
            int(initial_pop_size) == initial_pop_size and initial_pop_size >= 2
        ):
            raise ValueError(
                f"initial_pop_size must be null or an integer >= 2, got {initial_pop_size}"
            )
        if not 1 < increase < np.inf:
            raise ValueError(f"increase must be a number > 1, got {increase}")
        super().__init__(
            sigma,
            pop_size,
            generations,
            max_evaluations,
            init_low,
            init_high,
            constraints=constraints,
            polish=polish,
        )
        self.initial_pop_size = None if initial_pop_size is None else int(initial_pop_size)
        self.increase = float(increase)
        self.budget = int(max_evaluations or pop_size * (generations + 1))

    def _start(self) -> None:
        dim = self.lower.size
        self.default_popsize = self.initial_pop_size or 4 + int(3 * math.log(dim))
        self.restart = -1
        self.large_runs = 0  # IPOP's runs so far (BIPOP: its large-population regime's)
        self.spent = {True: 0, False: 0}  # evaluations by regime (large, small)
        self._run(self.default_popsize, self.sigma, large=True)

    def _run(self, popsize: int, sigma: float, large: bool) -> None:
        """Start the next run: lambda = popsize, step sigma, in the given regime."""
        self.es = self._strategy(popsize, sigma, {})
        self.restart += 1
        self.large = large
        self.popsize = popsize

    def _next_run(self) -> None:
        """IPOP: lambda times ``increase``, the same initial step."""
        self.large_runs += 1
        popsize = int(round(self.default_popsize * self.increase**self.large_runs))
        self._run(popsize, self.sigma, large=True)

    def _ask(self) -> np.ndarray:
        if self.es.stop():
            self._next_run()
        return super()._ask()[: self.budget - self.evaluations]

    def _tell(self, trials: np.ndarray, scores: np.ndarray) -> None:
        self.spent[self.large] += len(scores)
        if len(scores) == len(self._asked):  # else the budget's last, cut batch: the end
            super()._tell(trials, scores)

    def finished(self) -> bool:
        """The budget of evaluations is spent."""
        return self.evaluations >= self.budget

    def evaluation_budget(self) -> int:
        """``max_evaluations``, else ``pop_size x (generations + 1)``."""
        return self.budget

    def generation_budget(self) -> None:
        """None: each restart has its own lambda, so the generations vary."""
        return None

    def record(self) -> dict[str, float]:
        """The run in force (``restart``), its lambda and regime (1 large, 0 small)."""
        return {
            "restart": float(self.restart),
            "popsize": float(self.popsize),
            "large": float(self.large),
        }


class CMABIPOP(CMAIPOP):
    """BIPOP-CMA-ES (Hansen 2009, "Benchmarking a BI-population CMA-ES on the BBOB-2009
    function testbed"): after a first run with cma's default lambda, restarts alternate
    between two regimes, whichever has spent fewer evaluations going next (the first run
    counts for neither): the large regime as IPOP (lambda_l = lambda_def ``increase``^k,
    step ``sigma``), the small one with lambda_s = floor(lambda_def (lambda_l / (2
    lambda_def))^(u^2)) and step ``sigma`` 10^(-2u), u uniform in [0, 1), lambda_l the
    large regime's latest lambda. Budget, termination and records as ``CMAIPOP``.
    """

    def _tell(self, trials: np.ndarray, scores: np.ndarray) -> None:
        if self.restart > 0:  # the first run counts for neither regime
            self.spent[self.large] += len(scores)
        if len(scores) == len(self._asked):
            CMAES._tell(self, trials, scores)

    def _next_run(self) -> None:
        if self.large_runs == 0 or self.spent[False] >= self.spent[True]:
            super()._next_run()
            return
        u = float(self.rng.random())
        largest = self.default_popsize * self.increase**self.large_runs
        popsize = int(self.default_popsize * (largest / (2 * self.default_popsize)) ** (u**2))
        self._run(max(popsize, 2), self.sigma * 10 ** (-2 * u), large=False)
