"""SaDE as Yu, Fung and Jing (2014) describe it in Sections 4.3-4.7.

Four mutation strategies compete: each trial picks one with probability p_j, draws its own
CR and F around that strategy's means, and the strategies' probabilities and means are
re-estimated from their successes after every learning period. This follows the paper, which
differs from the original SaDE of Qin, Huang and Suganthan (2009): there F ~ N(0.5, 0.3) is
fixed, CR comes from the median of a sliding memory and the learning period is 50.
"""

from __future__ import annotations

import numpy as np

from gaitlab.errors import check_number
from gaitlab.optim import operators as op
from gaitlab.optim.base import Optimizer
from gaitlab.registry import optimizers

N_STRATEGIES = 4
F_FLOOR = 0.01
"""Smallest scale factor a trial may use; draws of F below it are raised to it."""
#: The keys of ``SaDE.record``: p_j, then mean CR_j, then mean F_j.
RECORD_KEYS = tuple(f"{name}{j + 1}" for name in ("p", "CR", "F") for j in range(N_STRATEGIES))


@optimizers.register("sade")
class SaDE(Optimizer):
    """Self-adaptive differential evolution, Yu, Fung and Jing (2014), Sections 4.3-4.7.

    Per generation and per target vector x_i (population of ``pop_size``, default 30):

    1. Strategy j in {1, 2, 3, 4} is drawn with probabilities p_j (initially 0.25 each,
       Section 4.3). The strategies are eqs. (27)-(30) in the printed order:

       1. eq. (27): v = X_r1 + F (X_r2 - X_r3)                              (DE/rand/1)
       2. eq. (28): v = X_r1 + F (X_r2 - X_r3) + F (X_r4 - X_r5)            (DE/rand/2)
       3. eq. (29): v = X_i + F (X_best - X_i) + F (X_r1 - X_r2) + F (X_r3 - X_r4)
       4. eq. (30): v = X_i + F (X_r1 - X_i) + F (X_r2 - X_r3)

       with r1..r5 mutually distinct and different from i, X_best the best current target.
       (The paper labels eq. 29 "rand-to-best/2" although it starts from X_i.)
    2. CR ~ N(mean CR_j, sigma) and F ~ N(mean F_j, sigma), eq. (26), sigma = 0.1 and both
       means 0.5 initially. CR is clipped to [0, 1]; F is raised to ``F_FLOOR`` = 0.01 if
       the draw is below it (no upper clip). The clipped values are the ones used and stored.
    3. Binomial crossover, eq. (31), with one guaranteed component q_rand from the mutant;
       components outside the bounds are reset uniformly in the initialisation box
       (``repair``; Section 4.5 uses rand() in [0, 1], here the box defaults to the bounds).
    4. Selection, eq. (32): the trial replaces x_i if its score is <= x_i's. That counts as a
       success ST_j of the trial's strategy (and its CR and F are stored), otherwise as a
       failure FT_j.
    5. At the end of every learning period (generations that are multiples of
       ``learning_period``, default 5), eq. (33) with Qin et al.'s (2009) epsilon::

           SR_j = ST_j / (ST_j + FT_j) + epsilon     (SR_j = epsilon if ST_j + FT_j = 0)
           p_j  = SR_j / sum_k SR_k

       so that a strategy never chosen or never successful keeps a small chance and the
       probabilities stay defined when nothing succeeded. Mean CR_j and mean F_j become the
       means of the stored successful values of strategy j (unchanged if it had none); then
       the counts and stores are cleared.

    ``record()`` reports p1..p4 and the means CR1..CR4, F1..F4 in force for the next
    generation.

    Parameters
    ----------
    learning_period:
        Generations between updates of the strategy probabilities and means (eq. 33).
    sigma:
        Standard deviation of the CR and F draws around their means (eq. 26).
    cr_init, f_init:
        Initial means of CR and F of every strategy (Section 4.3: 0.5).
    epsilon:
        Added to every success rate of eq. (33), as in Qin et al. (2009).
    """

    compiled_functions = ("sade_trials", "sade_tally", "reset")

    def __init__(
        self,
        pop_size: int = 30,
        generations: int = 200,
        learning_period: int = 5,
        sigma: float = 0.1,
        cr_init: float = 0.5,
        f_init: float = 0.5,
        epsilon: float = 0.01,
        max_evaluations: int | None = None,
        init_low: float | None = None,
        init_high: float | None = None,
        constraints: str = "penalty",
        polish: float = 0.0,
        restart_spread: float | None = None,
    ) -> None:
        check_number("learning_period", learning_period, 1, integer=True)
        check_number("sigma", sigma, 0, 2)
        check_number("cr_init", cr_init, 0, 1)
        check_number("f_init", f_init, F_FLOOR, 2)
        check_number("epsilon", epsilon, 0, 1, low_open=True)
        if int(learning_period) != learning_period or learning_period < 1:
            raise ValueError(f"learning_period must be an integer >= 1, got {learning_period}")
        if not sigma >= 0:
            raise ValueError(f"sigma must be >= 0, got {sigma}")
        if not 0 <= cr_init <= 1:
            raise ValueError(f"cr_init must be in [0, 1], got {cr_init}")
        if not F_FLOOR <= f_init <= 2:
            raise ValueError(f"f_init must be in [{F_FLOOR}, 2], got {f_init}")
        if not epsilon > 0:
            raise ValueError(f"epsilon must be > 0, got {epsilon}")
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
        self.learning_period = int(learning_period)
        self.sigma = float(sigma)
        self.cr_init = float(cr_init)
        self.f_init = float(f_init)
        self.epsilon = float(epsilon)

    @classmethod
    def min_pop_size(cls) -> int:
        """DE/rand/2 (eq. 28) needs five vectors besides the target."""
        return 6

    def _start(self) -> None:
        self.p = np.full(N_STRATEGIES, 1.0 / N_STRATEGIES)
        self.cr_mean = np.full(N_STRATEGIES, self.cr_init)
        self.f_mean = np.full(N_STRATEGIES, self.f_init)
        self._clear_period()

    def _clear_period(self) -> None:
        # per strategy: successes ST_j, failures FT_j, sums of the successful CR and F
        self.tallies = np.zeros((4, N_STRATEGIES))
        self._record: dict[str, float] | None = None  # the values in force change here only

    def _ask(self) -> np.ndarray:
        rng, n, pop = self.rng, self.pop_size, self.population
        best = int(self.scores.argmin())
        if self.steps is not None:  # the draws below, in their order
            u, normal = rng.random(n), rng.standard_normal((2, n))
            means = (self.p, self.cr_mean, self.f_mean, self.sigma, F_FLOOR)
            draws = (*self.crossover_draws(), self.lower, self.upper)
            trials, outside, self._strategy, self._cr, self._f = self.steps.sade_trials(
                pop, best, *means, u, normal, *draws
            )
            return self.reset_outside(trials, outside)
        strategy = op.strategies(self.p, rng.random(n))  # Step 5
        # CR and F per trial, eq. (26)
        normal = rng.standard_normal((2, n)) * self.sigma
        cr = np.clip(self.cr_mean[strategy] + normal[0], 0.0, 1.0)
        f = np.maximum(self.f_mean[strategy] + normal[1], F_FLOOR)
        # mutation, eqs. (27)-(30)
        rows = np.arange(n)
        xr = pop[op.distinct_indices(rng, n, rows, 5)]
        # every strategy for every row costs less than masking at this size
        candidates = np.stack(
            [
                op.rand_1(xr, f),
                op.rand_2(xr, f),
                op.current_to_best_2(pop, pop[best], xr, f),
                op.current_to_rand_2(pop, xr, f),
            ]
        )
        self._strategy, self._cr, self._f = strategy, cr, f
        # crossover, eq. (31), then reset of out-of-range components (Section 4.5)
        return self.repair(op.binomial_crossover(rng, pop, candidates[strategy, rows], cr))

    def _tell(self, trials: np.ndarray, scores: np.ndarray) -> None:
        """Selection, eq. (32), counting each trial's success or failure for its strategy
        and summing the CR and F of the successes."""
        s, cr, f = self._strategy, self._cr, self._f
        if self.steps is not None:
            self.steps.sade_tally(
                self.population, self.scores, trials, scores, s, cr, f, self.tallies
            )
        else:
            won = self.select(trials, scores)
            self.tallies[0] += np.bincount(s[won], minlength=N_STRATEGIES)
            self.tallies[1] += np.bincount(s[~won], minlength=N_STRATEGIES)
            self.tallies[2] += np.bincount(s[won], weights=cr[won], minlength=N_STRATEGIES)
            self.tallies[3] += np.bincount(s[won], weights=f[won], minlength=N_STRATEGIES)
        if (self.generation + 1) % self.learning_period == 0:  # this generation ends an LP
            self._adapt()

    def _adapt(self) -> None:
        """End of a learning period: eq. (33) with epsilon, new means, cleared stores."""
        successes, failures, cr_sum, f_sum = self.tallies
        tries = successes + failures
        rate = np.divide(successes, tries, out=np.zeros(N_STRATEGIES), where=tries > 0)
        rate += self.epsilon
        self.p = rate / rate.sum()
        had = successes > 0
        self.cr_mean[had] = cr_sum[had] / successes[had]
        self.f_mean[had] = f_sum[had] / successes[had]
        self._clear_period()

    def record(self) -> dict[str, float]:
        """p1..p4, CR1..CR4 and F1..F4: the probabilities and means in force."""
        if self._record is None:
            values = [*self.p.tolist(), *self.cr_mean.tolist(), *self.f_mean.tolist()]
            self._record = dict(zip(RECORD_KEYS, values, strict=True))
        return dict(self._record)
