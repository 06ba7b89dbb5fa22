"""SHADE (Tanabe and Fukunaga 2013) and L-SHADE (Tanabe and Fukunaga 2014).

Success-history based adaptive DE: the scale factor F and crossover rate CR of each trial are
drawn around one of H remembered pairs (M_F, M_CR), the mutation is DE/current-to-pbest/1
with an external archive of replaced parents (JADE, Zhang and Sanderson 2009), and after each
generation one memory slot (in turn) takes the weighted means of the values that produced
strictly better trials. L-SHADE adds a linear population-size reduction (LPSR) over the
evaluation budget.
"""

from __future__ import annotations

import numpy as np

from gaitlab.errors import check_number
from gaitlab.optim import operators as op
from gaitlab.optim.base import Optimizer
from gaitlab.registry import optimizers


@optimizers.register("shade")
class SHADE(Optimizer):
    """SHADE, Tanabe and Fukunaga (2013), "Success-history based parameter adaptation for DE".

    Per generation, for each target x_i of the N = ``pop_size`` vectors:

    1. A memory slot r is drawn uniformly from the H = ``memory_size`` slots (all 0.5 at
       the start). CR_i ~ N(M_CR[r], 0.1) clipped to [0, 1]; F_i ~ Cauchy(M_F[r], 0.1),
       redrawn while <= 0 and cut to 1 above 1.
    2. Mutation DE/current-to-pbest/1: v = x_i + F_i (x_pbest - x_i) + F_i (x_r1 - x~_r2),
       x_pbest one of the max(2, round(p_i N)) best targets with p_i ~ U[2/N, ``p_best``]
       per trial, x_r1 from the population (r1 != i), x~_r2 from the population joined
       with the archive (r2 != i, r1). A component outside the bounds moves half way from
       x_i's to the bound (JADE); binomial crossover with CR_i (one component from v).
    3. Selection: the trial replaces x_i if its score is <= x_i's. A strictly better trial
       is a success: its F_i, CR_i enter S_F, S_CR with weight w = |f(x_i) - f(u_i)|
       (normalised), and the replaced parent enters the archive, whose size is kept at
       round(``archive_rate`` N) by random removal.
    4. If there were successes, slot k (k = 0, 1, ..., H - 1, 0, ... in turn) becomes
       M_CR[k] = sum w S_CR (weighted arithmetic mean) and M_F[k] = sum w S_F^2 / sum w S_F
       (weighted Lehmer mean).

    Defaults: H = 10 (the paper uses H = N = 100 for its population of 100), p_i up to
    0.2, archive of N, and gaitlab's 30 x 200. On the gait, H = 5, 10 or 30 and p_best = 0.1
    or 0.2 gave medians within 5 of each other over seeds 100-109 (H = 10, p_best = 0.2:
    -1190.3; -1188.5 over seeds 110-119), N = 40 or 50 at the same budget no better.

    ``record()`` reports F_mean and CR_mean, the means of the memories in force.

    Parameters
    ----------
    memory_size:
        H, the number of (M_F, M_CR) pairs in the success history (>= 1).
    p_best:
        Upper end of the per-trial p-best rate p_i ~ U[2/N, p_best], in (0, 1].
    archive_rate:
        Archive size as a multiple of the population (>= 0; 1 in SHADE, 2.6 in L-SHADE).
    """

    #: p is drawn per trial in [2/N, p_best] (SHADE); L-SHADE fixes it to p_best.
    random_p = True

    def __init__(
        self,
        memory_size: int = 10,
        p_best: float = 0.2,
        archive_rate: float = 1.0,
        pop_size: int = 30,
        generations: int = 200,
        max_evaluations: int | None = None,
        init_low: float | None = None,
        init_high: float | None = None,
    ) -> None:
        check_number("memory_size", memory_size, 1, integer=True)
        check_number("p_best", p_best, 0, 1, low_open=True)
        check_number("archive_rate", archive_rate, 0)
        super().__init__(
            pop_size=pop_size,
            generations=generations,
            max_evaluations=max_evaluations,
            init_low=init_low,
            init_high=init_high,
        )
        self.memory_size = int(memory_size)
        self.p_best = float(p_best)
        self.archive_rate = float(archive_rate)

    def _start(self) -> None:
        self.M_F = np.full(self.memory_size, 0.5)
        self.M_CR = np.full(self.memory_size, 0.5)
        self.slot = 0
        self.archive = np.empty((0, self.lower.size))

    def _draw_cr(self, r: np.ndarray) -> np.ndarray:
        return np.clip(self.M_CR[r] + 0.1 * self.rng.standard_normal(r.size), 0.0, 1.0)

    def _draw_f(self, r: np.ndarray) -> np.ndarray:
        loc = self.M_F[r]
        f = loc + 0.1 * self.rng.standard_cauchy(r.size)
        while (low := f <= 0).any():
            f[low] = loc[low] + 0.1 * self.rng.standard_cauchy(int(low.sum()))
        return np.minimum(f, 1.0)

    def _ask(self) -> np.ndarray:
        rng, pop = self.rng, self.population
        n = len(pop)
        p_low, p_high = (
            (2.0 / n, max(self.p_best, 2.0 / n)) if self.random_p else (0.0, self.p_best)
        )
        if self.steps is not None:
            memory = (self.M_F, self.M_CR, p_low, p_high, self.random_p)
            trials, self._cr, self._f = self.steps.shade_ask(
                rng, pop, self.scores, self.archive, *memory, self.lower, self.upper
            )
            return trials
        rows = np.arange(n)
        r = rng.integers(self.memory_size, size=n)
        cr, f = self._draw_cr(r), self._draw_f(r)
        p = rng.uniform(p_low, p_high, n) if self.random_p else self.p_best
        top = np.maximum(np.rint(np.broadcast_to(p, (n,)) * n).astype(int), 2)
        pbest = np.argsort(self.scores, kind="stable")[(rng.random(n) * top).astype(int)]
        r1 = op.other_indices(rng, n, [rows])
        union = np.concatenate([pop, self.archive]) if len(self.archive) else pop
        r2 = op.other_indices(rng, len(union), [rows, r1])
        mutants = op.current_to_pbest_1(pop, pop[pbest], pop[r1], union[r2], f)
        mutants = op.midpoint_repair(mutants, pop, self.lower, self.upper)
        self._cr, self._f = cr, f
        return op.binomial_crossover(rng, pop, mutants, cr)

    def _tell(self, trials: np.ndarray, scores: np.ndarray) -> None:
        m = len(trials)  # L-SHADE's last generation may evaluate fewer trials than targets
        if self.steps is not None:
            pop, cr, f = self.population, self._cr[:m], self._f[:m]
            s_cr, s_f, gain, replaced = self.steps.shade_select(
                pop, self.scores, trials, scores, cr, f
            )
        else:
            parents = self.scores[:m]
            better = scores < parents
            s_cr, s_f = self._cr[:m][better], self._f[:m][better]
            gain, replaced = parents[better] - scores[better], self.population[:m][better]
            won = np.flatnonzero(scores <= parents)
            self.population[won], self.scores[won] = trials[won], scores[won]
        if gain.size:
            infinite = np.isinf(gain)
            weights = infinite.astype(float) if infinite.any() else gain
            self._update_memory(s_cr, s_f, weights / weights.sum())
            self.archive = np.concatenate([self.archive, replaced])
        self._trim_archive(len(self.population))

    def _update_memory(self, s_cr: np.ndarray, s_f: np.ndarray, w: np.ndarray) -> None:
        """Step 4: slot ``slot`` takes mean_WA(S_CR) and mean_WL(S_F)."""
        self.M_CR[self.slot] = float(np.dot(w, s_cr))
        self.M_F[self.slot] = op.weighted_lehmer_mean(s_f, w)
        self.slot = (self.slot + 1) % self.memory_size

    def _trim_archive(self, n: int) -> None:
        size = int(round(self.archive_rate * n))
        if len(self.archive) <= size:
            return
        if self.steps is not None and len(self.archive) < 10_000:  # numpy's Floyd range
            self.archive = self.steps.trim_archive(self.rng, self.archive, size)
        else:
            keep = self.rng.choice(len(self.archive), size=size, replace=False)
            self.archive = self.archive[np.sort(keep)]

    def record(self) -> dict[str, float]:
        """F_mean and CR_mean: the means of the memories M_F and M_CR in force."""
        cr = np.where(np.isnan(self.M_CR), 0.0, self.M_CR)  # terminal slots as 0
        return {"F_mean": float(self.M_F.sum() / cr.size), "CR_mean": float(cr.sum() / cr.size)}


@optimizers.register("lshade")
class LSHADE(SHADE):
    """L-SHADE, Tanabe and Fukunaga (2014): SHADE with linear population-size reduction.

    Differences from ``SHADE``: p is fixed (``p_best``, 0.11 in the paper); M_CR[k] takes the
    weighted Lehmer mean of S_CR, or the terminal value (CR = 0 from then on for that slot)
    when max S_CR = 0; and the population starts at N_init = round(``init_pop_factor`` D)
    (18 D in the paper) and shrinks after each generation to

        N_{g+1} = round(N_init + (N_min - N_init) NFE / MAX_NFE)

    with N_min = ``final_pop_size`` (4), NFE the evaluations so far and MAX_NFE the budget,
    by removing the worst targets; the archive holds round(``archive_rate`` N) vectors (2.6 N).
    The budget is ``max_evaluations`` if set, else ``pop_size x (generations + 1)``: the
    evaluations that every other optimiser with the same settings spends, so the default
    30 x 200 gives 6,030 evaluations. ``pop_size`` and ``generations`` matter only through
    that product; the run ends when the budget is spent (the last generation evaluates only as
    many trials as fit, for the first targets).

    Defaults: the paper's H = 6, p = 0.11, archive rate 2.6 and N_min = 4, but N_init = 4 D
    rather than 18 D (44 rather than 198 on the gait). The paper tuned 18 D for budgets of
    10,000 D evaluations (CEC 2014); the gait's 6,030 are 548 D, and with 198 initial
    vectors L-SHADE spends a third of them on a near-random start (median -1172.7 over
    seeds 100-109 against -1182.4 with 4 D, and -1185.1 over seeds 110-119; seeds 0-9,
    the README's, were not used for tuning). Pass ``init_pop_factor=18`` for the paper's.

    ``record()`` adds population, the number of targets in force.

    Parameters
    ----------
    memory_size:
        H, the number of (M_F, M_CR) pairs in the success history (>= 1; paper 6).
    p_best:
        The fixed p-best rate, in (0, 1] (paper 0.11).
    archive_rate:
        Archive size as a multiple of the current population (>= 0; paper 2.6).
    init_pop_factor:
        N_init = round(init_pop_factor x D) (> 0; paper 18, default 4 for the gait's budget).
    final_pop_size:
        N_min, the population at the end of the budget (>= 4).
    """

    random_p = False

    def __init__(
        self,
        memory_size: int = 6,
        p_best: float = 0.11,
        archive_rate: float = 2.6,
        init_pop_factor: float = 4.0,
        final_pop_size: int = 4,
        pop_size: int = 30,
        generations: int = 200,
        max_evaluations: int | None = None,
        init_low: float | None = None,
        init_high: float | None = None,
    ) -> None:
        check_number("init_pop_factor", init_pop_factor, 0, low_open=True)
        # current-to-pbest/1 needs x_i, two p-best candidates and r1
        check_number("final_pop_size", final_pop_size, 4, integer=True)
        super().__init__(
            memory_size=memory_size,
            p_best=p_best,
            archive_rate=archive_rate,
            pop_size=pop_size,
            generations=generations,
            max_evaluations=max_evaluations,
            init_low=init_low,
            init_high=init_high,
        )
        self.init_pop_factor = float(init_pop_factor)
        self.final_pop_size = int(final_pop_size)
        self.budget = int(max_evaluations or pop_size * (generations + 1))

    def initial_size(self) -> int:
        """N_init = round(init_pop_factor D), at least N_min."""
        size = max(int(round(self.init_pop_factor * self.lower.size)), self.final_pop_size)
        if size > self.budget:
            raise ValueError(
                f"L-SHADE's initial population of {size} (init_pop_factor x {self.lower.size} "
                f"dimensions) exceeds the budget of {self.budget} evaluations"
            )
        return size

    def _start(self) -> None:
        super()._start()
        self.n_init = self.initial_size()

    def _ask(self) -> np.ndarray:
        trials = super()._ask()
        return trials[: self.budget - self.evaluations]

    def _update_memory(self, s_cr: np.ndarray, s_f: np.ndarray, w: np.ndarray) -> None:
        """M_CR[k] = mean_WL(S_CR), or terminal (NaN) once max S_CR = 0; M_F[k] = mean_WL(S_F)."""
        terminal = np.isnan(self.M_CR[self.slot]) or s_cr.max() == 0
        self.M_CR[self.slot] = np.nan if terminal else op.weighted_lehmer_mean(s_cr, w)
        self.M_F[self.slot] = op.weighted_lehmer_mean(s_f, w)
        self.slot = (self.slot + 1) % self.memory_size

    def _draw_cr(self, r: np.ndarray) -> np.ndarray:
        return np.where(np.isnan(self.M_CR[r]), 0.0, super()._draw_cr(r))

    def _tell(self, trials: np.ndarray, scores: np.ndarray) -> None:
        super()._tell(trials, scores)
        progress = min(self.evaluations / self.budget, 1.0)
        target = int(round(self.n_init + (self.final_pop_size - self.n_init) * progress))
        if target < len(self.population):
            keep = np.sort(np.argsort(self.scores, kind="stable")[:target])
            self.population, self.scores = self.population[keep], self.scores[keep]
            self._trim_archive(target)

    def finished(self) -> bool:
        """The budget of evaluations is spent."""
        return self.evaluations >= self.budget

    def record(self) -> dict[str, float]:
        """F_mean, CR_mean (terminal slots as 0) and the population size in force."""
        return {**super().record(), "population": float(len(self.population))}
