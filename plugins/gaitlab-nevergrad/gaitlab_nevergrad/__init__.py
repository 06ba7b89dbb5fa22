"""Nevergrad's optimisers (Rapin and Teytaud 2018) as one gaitlab optimiser, ``nevergrad``.

``gaitlab optimizer=nevergrad optimizer.name=NGOpt`` (or ``CMA``, ``TwoPointsDE``, ``PSO``,
``DE``, ``OnePlusOne``, ... any name in ``nevergrad.optimizers.registry``). Registered
through the ``gaitlab.optimizers`` entry point only. Nevergrad takes over 2 s to import, so
it is imported when this optimiser is built, not when gaitlab reads its registry.
"""

from __future__ import annotations

import warnings

import numpy as np

from gaitlab.optim.base import LibraryOptimizer

__all__ = ["Nevergrad"]
__version__ = "0.1.0"

#: Names shown when an unknown one is given (the registry holds several hundred).
EXAMPLES = ("NGOpt", "CMA", "TwoPointsDE", "PSO", "DE", "OnePlusOne", "DiagonalCMA", "RandomSearch")


class Nevergrad(LibraryOptimizer):
    """The Nevergrad optimiser ``name`` with a batch of ``pop_size`` asks per generation.

    The parametrisation is an array on the box (``ng.p.Array`` with lower and upper bounds,
    which also sets its step size from the box), starting from the box's centre, or the
    initialisation box's if one is set. The optimiser is told the
    budget (``max_evaluations``, else ``pop_size x (generations + 1)``) and ``num_workers =
    pop_size``, so that it may propose a whole generation before any score returns; each
    generation asks ``pop_size`` candidates, then tells all their scores. Its random state
    is seeded from the run's generator. Non-finite scores are told as 1e300.

    The default is ``CMA``: ``NGOpt`` chooses CMA on the gait (the same results), but on
    small problems it picks a meta-model variant that fails with numpy 2.4 in Nevergrad
    1.0.12 (``TypeError: only 0-dimensional arrays can be converted to Python scalars`` in
    nevergrad/optimization/metamodel.py).
    """

    def __init__(
        self,
        name: str = "CMA",
        pop_size: int = 30,
        generations: int = 200,
        max_evaluations: int | None = None,
        init_low: float | None = None,
        init_high: float | None = None,
        constraints: str = "penalty",
        polish: float = 0.0,
    ) -> None:
        import nevergrad as ng  # heavy: only when this optimiser is used

        if name not in ng.optimizers.registry:
            raise ValueError(
                f"name {name!r} is not a Nevergrad optimiser; allowed: any name in "
                f"nevergrad.optimizers.registry, e.g. {', '.join(EXAMPLES)}"
            )
        super().__init__(
            pop_size, generations, max_evaluations, init_low, init_high, constraints, polish
        )
        self.name = name

    @classmethod
    def min_pop_size(cls) -> int:
        """A single worker is enough for Nevergrad."""
        return 1

    def _start(self) -> None:
        import nevergrad as ng

        centre = 0.5 * (self.sample_low + self.sample_high)
        param = ng.p.Array(init=centre, lower=self.lower, upper=self.upper)
        param.random_state = np.random.RandomState(int(self.rng.integers(2**32 - 1)))
        budget = self.max_evaluations or self.pop_size * (self.generations + 1)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            self.opt = ng.optimizers.registry[self.name](
                parametrization=param, budget=budget, num_workers=self.pop_size
            )

    def _ask(self) -> np.ndarray:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            self._asked = [self.opt.ask() for _ in range(self.pop_size)]
        return np.array([c.value for c in self._asked])

    def _tell(self, trials: np.ndarray, scores: np.ndarray) -> None:
        finite = np.where(np.isfinite(scores), scores, 1e300)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            for candidate, score in zip(self._asked, finite, strict=True):
                self.opt.tell(candidate, float(score))
