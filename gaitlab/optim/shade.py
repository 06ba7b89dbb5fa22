"""SHADE (Tanabe and Fukunaga 2013) and L-SHADE (Tanabe and Fukunaga 2014).

Success-history based adaptive DE: the scale factor F and crossover rate CR of each trial are
drawn around one of H remembered pairs (M_F, M_CR), the mutation is DE/current-to-pbest/1
with an external archive of replaced parents (JADE, Zhang and Sanderson 2009), and after each
generation one memory slot (in turn) takes the weighted means of the values that produced
strictly better trials. L-SHADE adds a linear population-size reduction (LPSR) over the
evaluation budget.
"""

from __future__ import annotations

import math

import numpy as np

from gaitlab.errors import check_number
from gaitlab.optim import operators as op
from gaitlab.optim.base import Optimizer
from gaitlab.registry import optimizers

#: jSO's fixed last memory slot: M_F = M_CR = 0.9.
FIXED_SLOT = 0.9
#: Uniforms per target besides its crossover's: memory slot, p, p-best pick, r1, r2 and the
#: component every trial takes from its mutant.
TRIAL_UNIFORMS = 6


def cauchy_pairs(n: int) -> int:
    """Pairs of normals drawn at a time for the n Cauchy F draws and their redraws."""
    return 2 * n + 16


def truncated_cauchy(loc: np.ndarray, normals: np.ndarray, cap: float = 1.0) -> np.ndarray | None:
    """F ~ Cauchy(loc, 0.1) redrawn while <= 0, cut to ``cap`` (SHADE's step 1: 1; jSO's
    0.7 for the first 60 % of the budget).

    Each Cauchy variate is the ratio of two consecutive ``normals`` (numpy's own
    construction); row k takes pair k, and the rows with F <= 0 take the next pairs in
    index order, round after round. None if the pairs run out (the caller draws more).
    """
    n = loc.size
    cauchy = normals[0::2][: normals.size // 2] / normals[1::2][: normals.size // 2]
    if cauchy.size < n:
        return None
    f = loc + 0.1 * cauchy[:n]
    used = n
    while (low := np.flatnonzero(f <= 0)).size:
        if used + low.size > cauchy.size:
            return None
        f[low] = loc[low] + 0.1 * cauchy[used : used + low.size]
        used += low.size
    return np.minimum(f, cap)


def donor_indices(
    u1: np.ndarray, u2: np.ndarray, rows: np.ndarray, n: int, size: int
) -> tuple[np.ndarray, np.ndarray]:
    """r1 uniform over the n targets other than ``rows``, r2 uniform over the ``size``
    rows of population and archive other than ``rows`` and r1, from uniforms u1 and u2:
    floor(u (count of allowed values)), stepped over the excluded ones."""
    r1 = (u1 * (n - 1)).astype(np.int64)
    r1 += r1 >= rows
    r2 = (u2 * (size - 2)).astype(np.int64)
    r2 += r2 >= np.minimum(rows, r1)
    r2 += r2 >= np.maximum(rows, r1)
    return r1, r2


def pbest_trials(
    pop: np.ndarray,
    scores: np.ndarray,
    archive: np.ndarray,
    M_F: np.ndarray,
    M_CR: np.ndarray,
    p_low: float,
    p_high: float,
    random_p: bool,
    stage: tuple[float, float, bool, float],
    uniforms: np.ndarray,
    normals: np.ndarray,
    lower: np.ndarray,
    upper: np.ndarray,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, bool]:
    """SHADE's steps 1-2 for the N targets ``pop`` from one generation's random numbers.

    ``uniforms`` holds N each of: memory slot r (floor(u H)), p (p_low + (p_high - p_low) u
    if ``random_p``), the p-best pick (floor(u top)), r1 (floor(u (N - 1)), skipping i) and
    r2 (floor(u (N + A - 2)), skipping i and r1), the forced crossover component
    (floor(u D)); then N x D crossover uniforms. ``normals``: N for CR, then pairs for F
    (``truncated_cauchy``). Every index is uniform over its allowed values with no redraw.
    ``stage`` = (CR floor, F cap, weighted, F_w / F): CR is raised to the floor, F cut to
    the cap, and with ``weighted`` the mutation is current-to-pBest-w/1 (jSO; SHADE's
    stage is (0, 1, False, 1)). Returns (trials, CR, F, True), or False last if the pairs
    for F ran out.
    """
    n, d = pop.shape
    cr_floor, f_cap, weighted, f_weight = stage
    u = uniforms[: TRIAL_UNIFORMS * n].reshape(TRIAL_UNIFORMS, n)
    slot = (u[0] * M_F.size).astype(np.int64)
    m_cr = M_CR[slot]  # NaN: an L-SHADE slot that has reached its terminal value
    cr = np.where(np.isnan(m_cr), 0.0, np.clip(m_cr + 0.1 * normals[:n], 0.0, 1.0))
    cr = np.maximum(cr, cr_floor)
    f = truncated_cauchy(M_F[slot], normals[n:], f_cap)
    if f is None:
        return pop, cr, cr, False
    p = p_low + (p_high - p_low) * u[1] if random_p else np.full(n, p_high)
    top = np.maximum(np.rint(p * n).astype(np.int64), 2)
    pbest = np.argsort(scores, kind="stable")[(u[2] * top).astype(np.int64)]
    rows = np.arange(n)
    union = np.concatenate([pop, archive]) if len(archive) else pop
    r1, r2 = donor_indices(u[3], u[4], rows, n, len(union))
    if weighted:
        mutants = op.current_to_pbest_w_1(pop, pop[pbest], pop[r1], union[r2], f, f_weight * f)
    else:
        mutants = op.current_to_pbest_1(pop, pop[pbest], pop[r1], union[r2], f)
    mutants = op.midpoint_repair(mutants, pop, lower, upper)
    crossover = uniforms[TRIAL_UNIFORMS * n : (TRIAL_UNIFORMS + d) * n].reshape(n, d)
    forced = (u[5] * d).astype(np.int64)
    return op.crossover_from(crossover, forced, pop, mutants, cr), cr, f, True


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
    or 0.2 gave medians within 6.2 of each other over seeds 100-109 (H = 10, p_best = 0.2:
    -1190.1, the best; -1183.9 over seeds 110-119), N = 40 or 50 at the same budget no better
    (-1186.6, -1182.7).

    Random numbers: each generation draws its uniforms and its normals in one call each
    (``pbest_trials`` says which number is which; Cauchy variates are ratios of normals, as
    numpy makes them), so that one generation costs a few microseconds of the optimiser's
    own time; the archive's random removal keeps the rows with the smallest of uniform keys
    drawn with them.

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

    compiled_functions = ("shade_trials", "shade_tell")

    #: p is drawn per trial in [2/N, p_best] (SHADE); L-SHADE fixes it to p_best.
    random_p = True
    #: M_CR takes the weighted arithmetic mean (SHADE) or the weighted Lehmer mean with a
    #: terminal value (L-SHADE).
    lehmer_cr = False
    #: The memories' initial M_F and M_CR.
    memory_init = (0.5, 0.5)
    #: jSO's: the last slot is fixed at M_F = M_CR = 0.9, slots are updated to the mean of
    #: their old value and the new one, and the mutation is current-to-pBest-w/1.
    fixed_last_slot = False
    averaged_memory = False
    weighted_pbest = False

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
        constraints: str = "penalty",
        polish: float = 0.0,
        restart_spread: float | None = None,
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
            constraints=constraints,
            polish=polish,
            restart_spread=restart_spread,
        )
        self.memory_size = int(memory_size)
        self.p_best = float(p_best)
        self.archive_rate = float(archive_rate)

    def _start(self) -> None:
        self.M_F = np.full(self.memory_size, self.memory_init[0])
        self.M_CR = np.full(self.memory_size, self.memory_init[1])
        if self.fixed_last_slot:
            self.M_F[-1] = self.M_CR[-1] = FIXED_SLOT
        self.slot = 0
        self.updated_slots = self.memory_size - int(self.fixed_last_slot)
        self.archive = np.empty((0, self.lower.size))
        self._record = self.memory_means()

    def memory_means(self) -> tuple[float, float]:
        """The means of the memories M_F and M_CR in force (terminal M_CR slots as 0; the
        compiled tell returns them itself)."""
        cr = np.where(np.isnan(self.M_CR), 0.0, self.M_CR)
        return float(self.M_F.sum() / self.M_F.size), float(cr.sum() / cr.size)

    def _ask(self) -> np.ndarray:
        """One generation's trials from two draws (``pbest_trials``); the archive's trim keys
        are drawn with the uniforms, for ``_tell``."""
        pop, rng = self.population, self.rng
        n, d = pop.shape
        p_low, p_high = self._p_range(n)
        uniforms = rng.random(n * (TRIAL_UNIFORMS + d) + len(self.archive) + n)
        self._keys = uniforms[n * (TRIAL_UNIFORMS + d) :]
        normals = rng.standard_normal(n + 2 * cauchy_pairs(n))
        trials_of = pbest_trials if self.steps is None else self.steps.shade_trials
        memory = (self.M_F, self.M_CR, p_low, p_high, self.random_p, self._stage())
        while True:
            trials, self._cr, self._f, drawn = trials_of(
                pop, self.scores, self.archive, *memory, uniforms, normals, self.lower, self.upper
            )
            if drawn:
                return trials
            normals = np.concatenate([normals, rng.standard_normal(2 * cauchy_pairs(n))])

    def _p_range(self, n: int) -> tuple[float, float]:
        """(p_low, p_high) of the p-best rate: U[2/N, p_best] (SHADE), or p_best fixed."""
        return (2.0 / n, max(self.p_best, 2.0 / n)) if self.random_p else (0.0, self.p_best)

    def _stage(self) -> tuple[float, float, bool, float]:
        """This generation's (CR floor, F cap, weighted mutation, F_w / F) for
        ``pbest_trials``: none of jSO's stage rules."""
        return 0.0, 1.0, self.weighted_pbest, 1.0

    def _population_after(self) -> int:
        """The number of targets kept after this generation (L-SHADE reduces it)."""
        return len(self.population)

    def _tell(self, trials: np.ndarray, scores: np.ndarray) -> None:
        m = len(trials)  # L-SHADE's last generation may evaluate fewer trials than targets
        n_after = self._population_after()
        size = int(round(self.archive_rate * n_after))
        cr, f = self._cr[:m], self._f[:m]
        if self.steps is not None:
            memory = (
                self.M_F,
                self.M_CR,
                self.slot,
                self.updated_slots,
                self.lehmer_cr,
                self.averaged_memory,
            )
            self.population, self.scores, self.archive, self.slot, *means = self.steps.shade_tell(
                self.population,
                self.scores,
                trials,
                scores,
                cr,
                f,
                *memory,
                self.archive,
                self._keys,
                n_after,
                size,
            )
            self._record = tuple(means)
            return
        parents = self.scores[:m]
        better = scores < parents
        gain, replaced = parents[better] - scores[better], self.population[:m][better]
        won = np.flatnonzero(scores <= parents)
        self.population[won], self.scores[won] = trials[won], scores[won]
        if gain.size:
            infinite = np.isinf(gain)
            weights = infinite.astype(float) if infinite.any() else gain
            self._update_memory(cr[better], f[better], weights / weights.sum())
            self.archive = np.concatenate([self.archive, replaced])
        if n_after < len(self.population):  # the best n_after, in their order
            keep = np.sort(np.argsort(self.scores, kind="stable")[:n_after])
            self.population, self.scores = self.population[keep], self.scores[keep]
        if len(self.archive) > size:  # the rows with the smallest keys, in their order
            keep = np.argsort(self._keys[: len(self.archive)], kind="stable")[:size]
            self.archive = self.archive[np.sort(keep)]
        self._record = self.memory_means()

    def _update_memory(self, s_cr: np.ndarray, s_f: np.ndarray, w: np.ndarray) -> None:
        """Step 4: slot ``slot`` takes mean_WA(S_CR) (L-SHADE: mean_WL(S_CR), or the
        terminal NaN once max S_CR = 0) and mean_WL(S_F); jSO's slots take the mean of
        their old value and the new one, and its fixed last slot is skipped."""
        k = self.slot
        old_f, old_cr = self.M_F[k], self.M_CR[k]
        if not self.lehmer_cr:
            self.M_CR[k] = float((w * s_cr).sum())
        elif np.isnan(old_cr) or s_cr.max() == 0:
            self.M_CR[k] = np.nan
        else:
            self.M_CR[k] = op.weighted_lehmer_mean(s_cr, w)
        self.M_F[k] = op.weighted_lehmer_mean(s_f, w)
        if self.averaged_memory:
            self.M_F[k], self.M_CR[k] = (self.M_F[k] + old_f) / 2, (self.M_CR[k] + old_cr) / 2
        self.slot = (k + 1) % self.updated_slots

    def record(self) -> dict[str, float]:
        """F_mean and CR_mean: the means of the memories M_F and M_CR in force."""
        f_mean, cr_mean = self._record
        return {"F_mean": f_mean, "CR_mean": cr_mean}


#: The budget-aware initial population (``initial_population``) takes the tuned N_init where
#: the budget is the paper's gait search (30 x 201 evaluations over 11 parameters, 548 a
#: dimension) or less, the published one from 10,000 evaluations a dimension (the CEC budget
#: the published values were set for) on, and their geometric interpolation in log budget
#: between.
TUNED_BUDGET_PER_DIM = 30 * 201 / 11
PUBLISHED_BUDGET_PER_DIM = 10_000.0
#: The tuned N_init / D: 4 (44 on the gait); the published L-SHADE's is 18.
TUNED_POP_FACTOR = 4.0


def initial_population(tuned: float, published: float, budget: int, dim: int) -> int:
    """N_init for a budget of ``budget`` evaluations in ``dim`` dimensions: ``tuned`` at up to
    ``TUNED_BUDGET_PER_DIM`` evaluations a dimension, ``published`` from
    ``PUBLISHED_BUDGET_PER_DIM`` on, and between them tuned^(1 - t) published^t rounded, t the
    position of log(budget / dim) between the two logs."""
    t = math.log(budget / dim / TUNED_BUDGET_PER_DIM) / math.log(
        PUBLISHED_BUDGET_PER_DIM / TUNED_BUDGET_PER_DIM
    )
    t = min(max(t, 0.0), 1.0)
    return int(round(tuned ** (1.0 - t) * published**t))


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

    Defaults: the paper's H = 6, p = 0.11, archive rate 2.6 and N_min = 4, and N_init that
    follows the budget (``initial_population``): the paper's 18 D from 10,000 D evaluations
    (its CEC 2014 budget) on, 4 D at the gait's 6,030 evaluations (548 D; 44 rather than 198
    initial vectors), geometric in between (D = 10: 96 at 30,000 evaluations). With 198
    initial vectors L-SHADE spends a third of the gait's budget on a near-random start
    (median -1167.0 over seeds 100-109 against -1185.0 with 4 D, and -1184.6 over seeds
    110-119; seeds 0-9, the README's, were not used for tuning). ``init_pop_factor`` fixes
    N_init = round(init_pop_factor D) whatever the budget (18 for the paper's).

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
        N_init = round(init_pop_factor x D) (> 0; paper 18), or null: from the budget (see
        Defaults).
    final_pop_size:
        N_min, the population at the end of the budget (>= 4).
    """

    random_p = False
    lehmer_cr = True

    def __init__(
        self,
        memory_size: int = 6,
        p_best: float = 0.11,
        archive_rate: float = 2.6,
        init_pop_factor: float | None = None,
        final_pop_size: int = 4,
        pop_size: int = 30,
        generations: int = 200,
        max_evaluations: int | None = None,
        init_low: float | None = None,
        init_high: float | None = None,
        constraints: str = "penalty",
        polish: float = 0.0,
        restart_spread: float | None = None,
    ) -> None:
        check_number("init_pop_factor", init_pop_factor, 0, low_open=True, optional=True)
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
            constraints=constraints,
            polish=polish,
            restart_spread=restart_spread,
        )
        self.init_pop_factor = None if init_pop_factor is None else float(init_pop_factor)
        self.final_pop_size = int(final_pop_size)
        self.budget = int(max_evaluations or pop_size * (generations + 1))

    @staticmethod
    def published_size(dim: int) -> float:
        """The published N_init for ``dim`` dimensions: 18 D."""
        return 18.0 * dim

    def initial_size(self) -> int:
        """N_init = round(init_pop_factor D), or from the budget (``initial_population``),
        at least N_min."""
        dim = self.lower.size
        if self.init_pop_factor is None:
            tuned, published = TUNED_POP_FACTOR * dim, self.published_size(dim)
            size = initial_population(tuned, published, self.budget, dim)
        else:
            scaled = self.init_pop_factor * dim
            if not scaled <= self.budget:  # an infinite product too
                raise ValueError(
                    f"{type(self).__name__}'s initial population of {scaled:g} (init_pop_factor "
                    f"x {dim} dimensions) exceeds the budget of {self.budget} evaluations"
                )
            size = int(round(scaled))
        if self.final_pop_size > max(size, self.budget):
            raise ValueError(
                f"final_pop_size {self.final_pop_size} (the least initial population) exceeds "
                f"the budget of {self.budget} evaluations"
            )
        size = max(size, self.final_pop_size)
        if size > self.budget:
            raise ValueError(
                f"{type(self).__name__}'s initial population of {size} (init_pop_factor x "
                f"{dim} dimensions) exceeds the budget of {self.budget} evaluations"
            )
        return size

    def _start(self) -> None:
        super()._start()
        self.n_init = self.initial_size()

    def _ask(self) -> np.ndarray:
        trials = super()._ask()
        return trials[: self.budget - self.evaluations]

    def _population_after(self) -> int:
        """LPSR: N_{g+1} = round(N_init + (N_min - N_init) NFE / MAX_NFE), at most N_g."""
        progress = min(self.evaluations / self.budget, 1.0)
        target = int(round(self.n_init + (self.final_pop_size - self.n_init) * progress))
        return min(target, len(self.population))

    def finished(self) -> bool:
        """The budget of evaluations is spent."""
        return self.evaluations >= self.budget

    def evaluation_budget(self) -> int:
        """``max_evaluations``, else ``pop_size x (generations + 1)``."""
        return self.budget

    def generation_budget(self) -> None:
        """None: the population shrinks with the evaluations spent, so the generations vary."""
        return None

    def record(self) -> dict[str, float]:
        """F_mean, CR_mean (terminal slots as 0) and the population size in force."""
        return {**super().record(), "population": float(len(self.population))}


@optimizers.register("jso")
class JSO(LSHADE):
    """jSO, Brest, Maucec and Boskovic (2017), "Single objective real-parameter optimization:
    algorithm jSO" (CEC 2017, second): L-SHADE by way of iL-SHADE, with

    - H = ``memory_size`` (5) slots, M_F = 0.3 and M_CR = 0.8 at the start, the last slot
      fixed at M_F = M_CR = 0.9 and never updated; a slot takes the mean of its old value
      and the new weighted Lehmer mean (M_CR's terminal value as in L-SHADE);
    - stage rules by the fraction of the budget spent: CR >= 0.7 in the first quarter,
      CR >= 0.6 until half; F <= 0.7 until 60 %;
    - DE/current-to-pBest-w/1: v = x_i + F_w (x_pbest - x_i) + F (x_r1 - x~_r2), with
      F_w = 0.7 F for the first 20 % of the budget, 0.8 F until 40 %, 1.2 F after;
    - p = ``p_best`` (1 - NFE / (2 MAX_NFE)), linear from 0.25 to 0.125;
    - an archive of N (rate 1) and L-SHADE's linear population-size reduction to 4 from
      N_init = 25 ln(D) sqrt(D) (182 at D = 10), which follows the budget like L-SHADE's:
      the published value from 10,000 D evaluations on, 4 D at the gait's 548 D
      (``initial_population``).

    The stage is that of the evaluations spent when a generation is asked (the authors'
    code checks it per trial). ``record()`` as L-SHADE's.

    Parameters
    ----------
    memory_size:
        H, the number of (M_F, M_CR) pairs, the fixed one included (>= 2; paper 5).
    p_best:
        p_max, the p-best rate at the start, halved by the end of the budget (paper 0.25).
    archive_rate:
        Archive size as a multiple of the current population (>= 0; paper 1).
    init_pop_factor:
        N_init = round(init_pop_factor x D) (> 0), or null: from the budget.
    final_pop_size:
        N_min, the population at the end of the budget (>= 4).
    """

    memory_init = (0.3, 0.8)
    fixed_last_slot = True
    averaged_memory = True
    weighted_pbest = True

    def __init__(
        self,
        memory_size: int = 5,
        p_best: float = 0.25,
        archive_rate: float = 1.0,
        init_pop_factor: float | None = None,
        final_pop_size: int = 4,
        pop_size: int = 30,
        generations: int = 200,
        max_evaluations: int | None = None,
        init_low: float | None = None,
        init_high: float | None = None,
        constraints: str = "penalty",
        polish: float = 0.0,
        restart_spread: float | None = None,
    ) -> None:
        check_number("memory_size", memory_size, 2, integer=True)
        super().__init__(
            memory_size=memory_size,
            p_best=p_best,
            archive_rate=archive_rate,
            init_pop_factor=init_pop_factor,
            final_pop_size=final_pop_size,
            pop_size=pop_size,
            generations=generations,
            max_evaluations=max_evaluations,
            init_low=init_low,
            init_high=init_high,
            constraints=constraints,
            polish=polish,
            restart_spread=restart_spread,
        )

    @staticmethod
    def published_size(dim: int) -> float:
        """jSO's N_init for ``dim`` dimensions: 25 ln(D) sqrt(D)."""
        return 25.0 * math.log(dim) * math.sqrt(dim)

    def _progress(self) -> float:
        """NFE / MAX_NFE: the fraction of the budget spent."""
        return self.evaluations / self.budget

    def _p_range(self, n: int) -> tuple[float, float]:
        """p = p_max (1 - NFE / (2 MAX_NFE)), the same for every trial."""
        return 0.0, self.p_best * (1.0 - 0.5 * self._progress())

    def _stage(self) -> tuple[float, float, bool, float]:
        """jSO's stage rules: CR floor 0.7 (first quarter), 0.6 (to half), then none; F cap
        0.7 until 60 %; F_w = 0.7 F, 0.8 F (from 20 %), 1.2 F (from 40 %)."""
        progress = self._progress()
        cr_floor = 0.7 if progress < 0.25 else 0.6 if progress < 0.5 else 0.0
        f_cap = 0.7 if progress < 0.6 else 1.0
        f_weight = 0.7 if progress < 0.2 else 0.8 if progress < 0.4 else 1.2
        return cr_floor, f_cap, self.weighted_pbest, f_weight
