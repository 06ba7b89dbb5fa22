"""Classic differential evolution, DE/rand/1/bin (Storn and Price 1997)."""

from __future__ import annotations

import numpy as np

from gaitlab.errors import check_number
from gaitlab.optim import operators as op
from gaitlab.optim.base import Optimizer
from gaitlab.registry import optimizers


@optimizers.register("de")
class DE(Optimizer):
    """DE/rand/1/bin with a fixed scale factor and crossover rate.

    Each generation every target x_i gets a mutant v_i = x_r1 + F (x_r2 - x_r3) with r1, r2,
    r3 distinct and different from i, a binomial crossover with rate CR (one component always
    from the mutant), and one-to-one selection (the trial replaces x_i if its score is <= x_i's).
    Components outside the bounds are reset uniformly in the initialisation box (``repair``).

    Parameters
    ----------
    F:
        Scale factor, in (0, 2] (Storn and Price 1997).
    CR:
        Crossover rate, in [0, 1].
    """

    compiled_functions = ("rand_1_trials", "reset", "greedy_selection")

    def __init__(
        self,
        F: float = 0.5,
        CR: float = 0.9,
        pop_size: int = 30,
        generations: int = 200,
        max_evaluations: int | None = None,
        init_low: float | None = None,
        init_high: float | None = None,
        constraints: str = "penalty",
        polish: float = 0.0,
        restart_spread: float | None = None,
    ) -> None:
        check_number("F", F, 0, 2, low_open=True)
        check_number("CR", CR, 0, 1)
        if not 0 < F <= 2:
            raise ValueError(f"F must be in (0, 2], got {F}")
        if not 0 <= CR <= 1:
            raise ValueError(f"CR must be in [0, 1], got {CR}")
        super().__init__(
            pop_size=pop_size,
            generations=generations,
            max_evaluations=max_evaluations,
            init_low=init_low,
            init_high=init_high,
            constraints=constraints,
            polish=polish,
            restart_spread=restart_spread,
        )
        self.F = float(F)
        self.CR = float(CR)

    def _start(self) -> None:
        self._F = np.full(self.pop_size, self.F)
        self._CR = np.full(self.pop_size, self.CR)

    def _ask(self) -> np.ndarray:
        pop, n = self.population, self.pop_size
        if self.steps is not None:
            bounds = (self.lower, self.upper)
            trials, outside = self.steps.rand_1_trials(
                pop, self._F, self._CR, *self.crossover_draws(), *bounds
            )
            return self.reset_outside(trials, outside)
        mutants = op.rand_1(pop[op.distinct_indices(self.rng, n, np.arange(n), 3)], self.F)
        return self.repair(op.binomial_crossover(self.rng, pop, mutants, self.CR))

    def _tell(self, trials: np.ndarray, scores: np.ndarray) -> None:
        self.select(trials, scores)
