"""The original SaDE of Qin, Huang and Suganthan (2009), beside the paper's variant (``sade``).

Qin, A. K., Huang, V. L. and Suganthan, P. N. (2009), "Differential evolution algorithm with
strategy adaptation for global numerical optimization", IEEE Trans. Evol. Comput. 13(2).
Yu, Fung and Jing (2014) change it in three ways, which ``SaDE`` follows and this class does
not: their F adapts per strategy (here F ~ N(0.5, 0.3), fixed), their CR means are the means
of a learning period's successes (here medians of a sliding memory of the last LP
generations), and their learning period is 5 generations (here LP = 50) with counts cleared
after each period (here a sliding window). The strategy pools differ too (see below).
"""

from __future__ import annotations

import numpy as np

from gaitlab.errors import check_number
from gaitlab.optim import operators as op
from gaitlab.optim.base import Optimizer
from gaitlab.registry import optimizers

N_STRATEGIES = 4

#: The keys of ``SaDEQin2009.record``: p_k, then CRm_k.
RECORD_KEYS = tuple(f"{name}{k + 1}" for name in ("p", "CR") for k in range(N_STRATEGIES))


def cr_queue(n: int) -> int:
    """Normals drawn at a time for the n CR draws and their redraws."""
    return 3 * n + 16


def bounded_normal(means: np.ndarray, sigma: float, normals: np.ndarray) -> tuple[np.ndarray, bool]:
    """CR_i ~ N(means_i, sigma) redrawn until in [0, 1] (step 2), from drawn ``normals``: row
    k takes normal k, the rows outside [0, 1] take the next ones in index order, round
    after round. (values, False) if the normals run out (the caller draws more)."""
    n = means.size
    if normals.size < n:
        return means, False
    values = means + sigma * normals[:n]
    used = n
    while (out := np.flatnonzero((values < 0) | (values > 1))).size:
        if used + out.size > normals.size:
            return values, False
        values[out] = means[out] + sigma * normals[used : used + out.size]
        used += out.size
    return values, True


def qin_trials(
    pop: np.ndarray,
    best: int,
    p: np.ndarray,
    cr_m: np.ndarray,
    cr_sigma: float,
    f_mean: float,
    f_sigma: float,
    normals: np.ndarray,
    uniforms: np.ndarray,
    lower: np.ndarray,
    upper: np.ndarray,
    sample_low: np.ndarray,
    sample_span: np.ndarray,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, bool]:
    """Steps 1-3 up to selection for the targets ``pop`` from ``SaDEQin2009._ask``'s draws.

    Returns (trials, strategy, CR, F, True), or False last if the normals for CR ran out.
    """
    n, d = pop.shape
    strategy = op.strategies(p, uniforms[:n])
    cr, drawn = bounded_normal(cr_m[strategy], cr_sigma, normals[n:])
    f = f_mean + f_sigma * normals[:n]
    if not drawn:
        return pop, strategy, cr, f, False
    keys_end = n + n * (n - 1)
    rows = np.arange(n)
    xr = pop[op.indices_from_keys(uniforms[n:keys_end].reshape(n, n - 1), rows, 5)]
    k = uniforms[keys_end : keys_end + n][:, None]
    candidates = np.stack(
        [
            op.rand_1(xr, f),
            op.current_to_best_2(pop, pop[best], xr, f),
            op.rand_2(xr, f),
            pop + k * (xr[:, 0] - pop) + f[:, None] * (xr[:, 1] - xr[:, 2]),
        ]
    )
    # current-to-rand/1 has no crossover: a rate of 1 takes every component (u < 1)
    crossover_cr = np.where(strategy == 3, 1.0, cr)
    start = keys_end + n
    u = uniforms[start : start + n * d].reshape(n, d)
    forced = (uniforms[start + n * d : start + n * d + n] * d).astype(np.int64)
    trials = op.crossover_from(u, forced, pop, candidates[strategy, rows], crossover_cr)
    # components outside the bounds: uniform in the initialisation box (Optimizer.sample)
    outside = (trials < lower) | (trials > upper)
    if outside.any():
        resets = sample_low + sample_span * uniforms[start + n * d + n :].reshape(n, d)
        trials[outside] = resets[outside]
    return trials, strategy, cr, f, True


@optimizers.register("sade_qin2009")
class SaDEQin2009(Optimizer):
    """SaDE as Qin, Huang and Suganthan (2009) define it.

    Per generation G and target x_i (population ``pop_size``):

    1. Strategy k is drawn with probability p_k (1/4 each for the first LP generations):

       1. DE/rand/1/bin:          v = x_r1 + F (x_r2 - x_r3)
       2. DE/rand-to-best/2/bin:  v = x_i + F (x_best - x_i) + F (x_r1 - x_r2) + F (x_r3 - x_r4)
       3. DE/rand/2/bin:          v = x_r1 + F (x_r2 - x_r3) + F (x_r4 - x_r5)
       4. DE/current-to-rand/1:   u = x_i + K (x_r1 - x_i) + F (x_r2 - x_r3), K ~ U(0, 1),
          with no crossover.

    2. F_i ~ N(``f_mean``, ``f_sigma``) = N(0.5, 0.3), not truncated (as in the paper);
       CR_i ~ N(CRm_k, 0.1), redrawn until it lies in [0, 1]. CRm_k starts at 0.5; from
       generation LP on it is the median of the CR values of strategy k's successful trials
       in the last LP generations (unchanged while there are none).
    3. Binomial crossover (strategies 1-3), reset of components outside the bounds
       uniformly in the initialisation box (``repair``), selection: the trial replaces x_i
       if its score is <= x_i's (a success of its strategy, else a failure).
    4. From generation LP = ``learning_period`` (50) on, over the last LP generations:
       S_k = sum ns_k / (sum ns_k + sum nf_k) + epsilon (epsilon = 0.01; S_k = epsilon if
       strategy k was not tried), p_k = S_k / sum S.

    Random numbers: each generation draws its normals (F, then CR and its redraws, which
    take the next drawn values) and its uniforms in one call each (``SaDEQin2009._ask``
    lists them).

    ``record()`` reports p1..p4 and CR1..CR4 (CRm_k in force); F1..F4 are left null.

    Parameters
    ----------
    learning_period:
        LP, the generations of the sliding success/failure and CR memories (paper 50).
    f_mean, f_sigma:
        F ~ N(f_mean, f_sigma) per trial (paper 0.5 and 0.3).
    cr_sigma:
        Standard deviation of CR around CRm_k (paper 0.1).
    epsilon:
        Added to every success rate so that no strategy's probability vanishes (0.01).
    """

    compiled_functions = ("qin_ask", "qin_tally", "qin_adapt", "reset", "greedy_selection")

    def __init__(
        self,
        learning_period: int = 50,
        f_mean: float = 0.5,
        f_sigma: float = 0.3,
        cr_sigma: float = 0.1,
        epsilon: float = 0.01,
        pop_size: int = 30,
        generations: int = 200,
        max_evaluations: int | None = None,
        init_low: float | None = None,
        init_high: float | None = None,
        constraints: str = "penalty",
        polish: float = 0.0,
        restart_spread: float | None = None,
    ) -> None:
        check_number("learning_period", learning_period, 1, integer=True)
        check_number("f_sigma", f_sigma, 0)
        check_number("cr_sigma", cr_sigma, 0)
        check_number("f_mean", f_mean, 0, 2, low_open=True)
        check_number("epsilon", epsilon, 0, low_open=True)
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
        self.f_mean = float(f_mean)
        self.f_sigma = float(f_sigma)
        self.cr_sigma = float(cr_sigma)
        self.epsilon = float(epsilon)

    @classmethod
    def min_pop_size(cls) -> int:
        """DE/rand/2 needs five vectors besides the target."""
        return 6

    def _start(self) -> None:
        self.p = np.full(N_STRATEGIES, 1.0 / N_STRATEGIES)
        self.cr_m = np.full(N_STRATEGIES, 0.5)
        lp = self.learning_period
        # rings over the last LP generations: successes and failures per strategy, and
        # every trial's CR, strategy and outcome (rows of generations not yet run: no wins)
        self._ns = np.zeros((lp, N_STRATEGIES), dtype=np.int64)
        self._nf = np.zeros((lp, N_STRATEGIES), dtype=np.int64)
        self._ring_cr = np.zeros((lp, self.pop_size))
        self._ring_strategy = np.zeros((lp, self.pop_size), dtype=np.int64)
        self._ring_won = np.zeros((lp, self.pop_size), dtype=bool)

    def _ask(self) -> np.ndarray:
        """One generation's trials from two draws (more normals if the CR redraws run out):
        normals for F and CR (``bounded_normal``), then per target a uniform for its
        strategy, keys for r1..r5 (as ``operators.distinct_indices``), K, the crossover's
        uniforms and forced component (floor(u D)), and uniforms for resets."""
        rng, pop = self.rng, self.population
        n, d = pop.shape
        normals = rng.standard_normal(n + cr_queue(n))
        uniforms = rng.random(n * (n + 2 + 2 * d))
        best = int(self.scores.argmin())
        hyper = (self.p, self.cr_m, self.cr_sigma, self.f_mean, self.f_sigma)
        box = (self.lower, self.upper, self.sample_low, self._sample_span)
        trials_of = qin_trials if self.steps is None else self.steps.qin_ask
        while True:
            trials, self._strategy, self._cr, self._f, drawn = trials_of(
                pop, best, *hyper, normals, uniforms, *box
            )
            if drawn:
                return trials
            normals = np.concatenate([normals, rng.standard_normal(cr_queue(n))])

    def _tell(self, trials: np.ndarray, scores: np.ndarray) -> None:
        s, cr, slot = self._strategy, self._cr, self.generation % self.learning_period
        rings = (self._ns, self._nf, self._ring_cr, self._ring_strategy, self._ring_won)
        if self.steps is not None:
            self.steps.qin_tally(self.population, self.scores, trials, scores, s, cr, slot, *rings)
        else:
            won = self.select(trials, scores)
            self._ns[slot] = np.bincount(s[won], minlength=N_STRATEGIES)
            self._nf[slot] = np.bincount(s[~won], minlength=N_STRATEGIES)
            self._ring_cr[slot], self._ring_strategy[slot], self._ring_won[slot] = cr, s, won
        if self.generation + 1 >= self.learning_period:  # G >= LP from the next generation
            self._adapt()

    def _adapt(self) -> None:
        """Step 4 and CRm_k over the rings of the last LP generations."""
        if self.steps is not None:
            rings = (self._ring_cr, self._ring_strategy, self._ring_won)
            self.steps.qin_adapt(self._ns, self._nf, self.epsilon, self.p, *rings, self.cr_m)
            return
        ns, nf = self._ns.sum(axis=0), self._nf.sum(axis=0)
        tries = ns + nf
        rate = np.divide(ns, tries, out=np.zeros(N_STRATEGIES), where=tries > 0)
        rate += self.epsilon
        self.p = rate / rate.sum()
        for k in range(N_STRATEGIES):
            values = self._ring_cr[self._ring_won & (self._ring_strategy == k)]
            if values.size:
                self.cr_m[k] = float(np.median(values))

    def record(self) -> dict[str, float]:
        """p1..p4 and CR1..CR4 (the medians CRm_k in force)."""
        return dict(zip(RECORD_KEYS, [*self.p.tolist(), *self.cr_m.tolist()], strict=True))
