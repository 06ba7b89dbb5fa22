"""CMA-ES (Hansen and Ostermeier 2001) from Hansen's ``cma`` package as a gaitlab optimiser.

Registered through the ``gaitlab.optimizers`` entry point as ``cma``:
``gaitlab optimizer=cma optimizer.sigma=0.3``. ``cma`` takes over 2 s to import, so it is
imported when a run starts, not when gaitlab reads its registry.
"""

from __future__ import annotations

import warnings

import numpy as np

from gaitlab.optim.base import LibraryOptimizer

__all__ = ["CMAES", "mirror"]
__version__ = "0.1.0"


def mirror(X: np.ndarray, lower: np.ndarray, upper: np.ndarray) -> np.ndarray:
    """Reflect every component into [lower, upper] at the bounds, repeatedly (a triangle wave)."""
    width = upper - lower
    t = np.mod(X - lower, 2 * width)
    return lower + np.where(t > width, 2 * width - t, t)


class CMAES(LibraryOptimizer):
    """``cma.CMAEvolutionStrategy`` with ``pop_size`` offspring per generation (lambda).

    The initial mean is uniform in the initialisation box (``init_low``/``init_high``, by
    default the bounds) and the initial step size is ``sigma`` times each coordinate's box
    width (cma's ``CMA_stds``). cma samples without bounds and each sample is mirrored into
    the box (``mirror``), so every candidate lies in it and cma learns f(mirror(x)): the
    same idea as cma's own BoundTransform, vectorised, which cuts cma's time per generation
    of 30 from about 4.7 ms to 1.4 ms. cma's termination criteria are switched off: the run
    spends its budget, like every gaitlab optimiser. Non-finite scores go to cma as 1e300.
    """

    def __init__(
        self,
        sigma: float = 0.3,
        pop_size: int = 30,
        generations: int = 200,
        max_evaluations: int | None = None,
        init_low: float | None = None,
        init_high: float | None = None,
    ) -> None:
        if not 0 < sigma < np.inf:
            raise ValueError(
                f"sigma must be a number > 0 (a fraction of the box width), got {sigma}"
            )
        super().__init__(pop_size, generations, max_evaluations, init_low, init_high)
        self.sigma = float(sigma)

    @classmethod
    def min_pop_size(cls) -> int:
        """CMA-ES needs at least two offspring (mu >= 1)."""
        return 2

    def _start(self) -> None:
        import cma  # heavy: only when a run starts

        options = {
            "popsize": self.pop_size,
            "CMA_stds": list(self.upper - self.lower),
            "seed": int(self.rng.integers(1, 2**31 - 1)),
            "verbose": -9,
            "tolfun": 0,
            "tolfunhist": 0,
            "tolflatfitness": np.inf,
            "tolx": 0,
            "tolstagnation": np.inf,
            "tolconditioncov": np.inf,
            "maxiter": np.inf,
        }
        x0 = self.sample((self.lower.size,))
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            self.es = cma.CMAEvolutionStrategy(x0, self.sigma, options)

    def _ask(self) -> np.ndarray:
        self._asked = self.es.ask()
        return mirror(np.array(self._asked), self.lower, self.upper)

    def _tell(self, trials: np.ndarray, scores: np.ndarray) -> None:
        finite = np.where(np.isfinite(scores), scores, 1e300)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            self.es.tell(self._asked, finite.tolist())
