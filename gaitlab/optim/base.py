"""The optimiser interface: ask/tell over a box, minimisation of a batched objective.

An objective here is any function from a P x D array of candidates to P scores (lower is
better), in the style of pymoo's ``Problem._evaluate``, or to a mapping of arrays with at least
``"score"`` and optionally ``"feasible"`` (what ``PaperObjective.evaluate`` returns). An
optimiser proposes a whole population with ``ask``, receives its scores with ``tell``, and
``minimize`` runs that loop for a budget of generations (and optionally evaluations), keeping
one record per generation. While it runs, ``minimize`` keeps the incumbents (``Incumbents``):
the best-scoring candidate evaluated so far and the best feasible one, whatever the
optimiser's own population holds; without ``"feasible"`` every candidate counts as feasible.
"""

from __future__ import annotations

import math
import sys
from abc import ABC, abstractmethod
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from types import ModuleType
from typing import Any

import numpy as np

from gaitlab.errors import InvalidValue, check_number
from gaitlab.limits import MAX_COUNT
from gaitlab.optim import operators as op

BatchObjective = Callable[[np.ndarray], "np.ndarray | Mapping[str, np.ndarray]"]

#: The values of ``Optimizer``'s ``constraints``, the first the default (``ConstraintKeys``).
CONSTRAINT_RULES = ("penalty", "feasibility", "epsilon")
#: The epsilon-constrained schedule (Takahama and Sakai 2006): epsilon(0) is the violation
#: of the candidate this far (a fraction) through the initial population sorted by
#: violation, and epsilon(t) = epsilon(0) (1 - t / T_c)^EPSILON_POWER until T_c, this
#: fraction of the budget, then 0.
EPSILON_QUANTILE, EPSILON_POWER, EPSILON_UNTIL = 0.2, 5.0, 0.5
#: Generations an installation's runs make on the numpy steps, numba loaded, before
#: ``Optimizer.compiled`` None compiles the compiled ones that are not ready: compiling them
#: costs some 7 s of CPU once (numba caches them), and they save about 0.25 ms a generation
#: at a population of 30, so after this many generations the numpy steps have cost as much
#: as compiling (``gaitlab.numba_cache.numpy_generations`` counts them).
COMPILE_AFTER_GENERATIONS = 30_000
#: The compiled functions every optimiser's run calls (``Optimizer.compiled_functions``).
SHARED_FUNCTIONS = ("incumbent_indices", "finite_mean_std")
#: The feasible-side polish (``Optimizer.feasible_polish``): the least step (box widths) and
#: the factors of the steps after a batch that moves the centre and after one that does not.
POLISH_FLOOR, POLISH_GROW, POLISH_SHRINK = 1e-9, 1.5, 0.5


@dataclass
class OptimizeResult:
    """What ``minimize`` returns.

    ``x`` and ``score`` are the reported solution: the best feasible candidate evaluated when
    one was found (``feasible`` True), else the best-scoring one (``feasible`` False).
    ``best_x`` and ``best_score`` are the best-scoring candidate whether feasible or not
    (``best_feasible`` says which); for an unconstrained objective both pairs are the same.
    ``evaluations_to_feasible`` counts the evaluations up to and including the first feasible
    candidate (None if none was found). ``history`` holds one record per generation; the
    printed form (``repr``) stays a few lines long whatever the run: the scalars, each
    vector with at most a dozen components shown, and the history as its length.
    """

    x: np.ndarray
    score: float
    evaluations: int
    generations: int
    history: list[dict[str, Any]] = field(default_factory=list, repr=False)
    feasible: bool = True
    best_x: np.ndarray | None = None
    best_score: float = np.inf
    best_feasible: bool = True
    evaluations_to_feasible: int | None = None

    def __repr__(self) -> str:
        def vector(v: np.ndarray | None) -> str:
            if v is None:
                return "None"
            shown = np.array2string(
                np.asarray(v), precision=6, threshold=12, edgeitems=3, separator=", "
            )
            return f"array({' '.join(shown.split())})"

        fields = {
            "x": vector(self.x),
            "score": repr(self.score),
            "feasible": repr(self.feasible),
            "evaluations": repr(self.evaluations),
            "generations": repr(self.generations),
            "best_x": vector(self.best_x),
            "best_score": repr(self.best_score),
            "best_feasible": repr(self.best_feasible),
            "evaluations_to_feasible": repr(self.evaluations_to_feasible),
            "history": f"<{len(self.history)} records>",
        }
        return f"OptimizeResult({', '.join(f'{k}={v}' for k, v in fields.items())})"


def nan_as_inf(scores: np.ndarray) -> np.ndarray:
    """Scores as a float array with NaN (a failed evaluation) as +inf, the worst score.

    Without NaN this may be the caller's own array: whatever keeps it copies it.
    """
    scores = np.asarray(scores, dtype=float)
    nan = np.isnan(scores)
    return np.where(nan, np.inf, scores) if nan.any() else scores


def finite_mean_std(scores: np.ndarray) -> tuple[float, float]:
    """Mean and (population) standard deviation of the finite scores, NaN if there are none.

    The arithmetic of ``np.mean`` and ``np.std`` (sum / n, then the sum of squared
    deviations / n), without their per-call overhead.
    """
    finite = scores[np.isfinite(scores)]
    n = finite.size
    if n == 0:
        return float("nan"), float("nan")
    mean = finite.sum() / n
    deviation = finite - mean
    return float(mean), math.sqrt((deviation * deviation).sum() / n)


class Incumbents:
    """Observer of every evaluated batch: the best candidate and the best feasible one so far.

    ``observe(X, scores, feasible)`` is called by ``Optimizer.minimize`` after each
    evaluation, in order; ``feasible`` None means an unconstrained objective (all feasible).
    NaN scores count as +inf; ties keep the earlier candidate.
    """

    def __init__(self) -> None:
        self.evaluations = 0
        self.best_x: np.ndarray | None = None
        self.best_score = np.inf
        self.best_is_feasible = False
        self.feasible_x: np.ndarray | None = None
        self.feasible_score = np.inf
        self.first_feasible: int | None = None

    def observe(
        self,
        X: np.ndarray,
        scores: np.ndarray,
        feasible: np.ndarray | None,
        steps: ModuleType | None = None,
    ) -> np.ndarray:
        """Update the incumbents with one evaluated batch; returns its scores as a float
        array with NaN (a failed evaluation) as +inf (``nan_as_inf``). ``steps``: the
        optimiser's compiled steps, whose ``incumbent_indices`` searches the batch in one
        pass (the same indices as the numpy search here)."""
        scores = np.asarray(scores, dtype=float)
        ok = None if feasible is None else np.asarray(feasible, dtype=bool)
        if steps is None or (found := steps.incumbent_indices(scores, ok))[0] < 0:
            scores = nan_as_inf(scores)
            k = int(scores.argmin())
            if ok is None:  # every candidate is feasible: the best is the best feasible
                j, first = k, 0
            elif not ok.any():
                j = first = -1
            else:
                first, j = int(ok.argmax()), int(np.where(ok, scores, np.inf).argmin())
                j = j if ok[j] else first  # every feasible score is inf: the first of them
        else:
            k, j, first = found
        before, self.evaluations = self.evaluations, self.evaluations + len(X)
        if self.best_x is None or scores[k] < self.best_score:
            self.best_x, self.best_score = np.array(X[k], dtype=float), float(scores[k])
            self.best_is_feasible = True if ok is None else bool(ok[k])
        if j < 0:
            return scores
        if self.first_feasible is None:
            self.first_feasible = before + first + 1
        if self.feasible_x is None or scores[j] < self.feasible_score:
            self.feasible_x, self.feasible_score = np.array(X[j], dtype=float), float(scores[j])
        return scores

    @property
    def found_feasible(self) -> bool:
        """True once a feasible candidate has been evaluated."""
        return self.feasible_x is not None

    def reported(self) -> tuple[np.ndarray, float]:
        """The candidate a run reports and its score: the best feasible one evaluated, or,
        where none was feasible, the best-scoring one."""
        if self.found_feasible:
            return self.feasible_x, self.feasible_score
        return self.best_x, self.best_score


def evaluate(
    fun: BatchObjective, candidates: np.ndarray, seen: Incumbents, steps: ModuleType | None
) -> tuple[np.ndarray, np.ndarray | None, np.ndarray | None]:
    """One batch through ``fun``, observed by ``seen``: its scores (NaN as inf), feasibility
    and violation (None where the objective returns none)."""
    out = fun(candidates)
    feasible = violation = None
    if isinstance(out, dict | Mapping):  # dict first: the common case, checked fast
        out, feasible, violation = out["score"], out.get("feasible"), out.get("violation")
    return seen.observe(candidates, out, feasible, steps), feasible, violation


class ConstraintKeys:
    """The scores an optimiser is told under a constraint rule (``Optimizer.constraints``).

    Every optimiser compares candidates by one number each, so a rule is a key per
    candidate, from its score, feasibility and violation (``"violation"``, else 1 for an
    infeasible candidate): ``penalty`` keeps the score (the objective's own penalties);
    ``feasibility`` (Deb 2000) keeps the score of a feasible candidate and gives an
    infeasible one the ceiling, the worst feasible score evaluated so far (0 before one),
    plus its violation, so a feasible candidate beats every infeasible one and infeasible
    ones compare by violation; ``epsilon`` (Takahama and Sakai 2006) counts a candidate
    whose violation is at most epsilon as feasible, epsilon shrinking to 0 on the schedule
    ``EPSILON_*`` over the budget of evaluations. When the ceiling moves, the keys an
    optimiser keeps from earlier batches (its population's scores) move with it, so the
    comparisons stay the rule's. Non-finite scores (failed evaluations) stay +inf.
    """

    def __init__(self, rule: str, budget: int) -> None:
        self.rule, self.budget = rule, budget
        self.ceiling: float | None = None  # None: no feasible candidate yet (a ceiling of 0)
        self.epsilon0: float | None = None

    def epsilon(self, evaluations: int) -> float:
        """epsilon after ``evaluations`` evaluations (0 under ``feasibility``)."""
        if self.rule != "epsilon" or self.epsilon0 is None:
            return 0.0
        progress = evaluations / (EPSILON_UNTIL * self.budget)
        return self.epsilon0 * max(1.0 - progress, 0.0) ** EPSILON_POWER

    def __call__(
        self,
        scores: np.ndarray,
        feasible: np.ndarray | None,
        violation: np.ndarray | None,
        evaluations: int,
        kept: np.ndarray | None = None,
    ) -> np.ndarray:
        """The keys of one batch (``scores`` with NaN as inf), ``evaluations`` spent before
        it; ``kept``, the keys the optimiser holds from earlier batches, moves in place with
        the ceiling."""
        if self.rule == "penalty" or feasible is None:
            return scores
        feasible = np.asarray(feasible, dtype=bool)
        graded = np.where(feasible, 0.0, 1.0) if violation is None else violation
        graded = np.where(feasible, 0.0, np.nan_to_num(graded, nan=np.inf))
        if self.rule == "epsilon" and self.epsilon0 is None:
            ordered = np.sort(graded)
            self.epsilon0 = float(
                ordered[min(int(EPSILON_QUANTILE * len(ordered)), len(ordered) - 1)]
            )
        epsilon = self.epsilon(evaluations)
        counted = (feasible | (graded <= epsilon) if epsilon > 0 else feasible) & np.isfinite(
            scores
        )
        if counted.any():
            worst = float(scores[counted].max())
            before = 0.0 if self.ceiling is None else self.ceiling
            if self.ceiling is None or worst > self.ceiling:
                if kept is not None:  # an infeasible key is above the ceiling it was made at
                    above = (kept > before) if self.ceiling is not None else np.isfinite(kept)
                    kept[above & np.isfinite(kept)] += worst - before
                self.ceiling = worst
        ceiling = 0.0 if self.ceiling is None else self.ceiling
        keys = np.where(counted, scores, ceiling + graded)
        return np.where(np.isfinite(scores), keys, np.inf)


class Optimizer(ABC):
    """Population-based minimiser with an ask/tell interface.

    Subclasses set hyperparameters in ``__init__`` (validated there, no other work), create
    their state in ``_start`` and implement ``ask`` / ``tell``. Generation 0 is the initial
    population; each later generation is one ask/tell round of ``pop_size`` evaluations.

    ``compiled`` chooses the generation steps of the optimisers that have compiled ones
    (``gaitlab.optim.compiled``; ``steps`` is that module or None, set when the initial
    population's scores arrive): None (default) uses them when numba is loaded in the process
    by then (the objective's kernel loads it on its first evaluation) and they cost no
    compilation (``steps_ready``: compiled in this process or in numba's cache), or once the
    installation's runs have made ``COMPILE_AFTER_GENERATIONS`` generations on the numpy
    steps instead, which have then cost as much as compiling; True whenever numba imports,
    False never. Both give bit-identical runs, so the choice changes only the time.

    Parameters
    ----------
    pop_size:
        Population size (number of target vectors); 30 in Section 6.
    generations:
        Number of generations after the initial population; 200 in Section 6.
    max_evaluations:
        Stop once this many objective evaluations are spent (null: no limit).
    init_low, init_high:
        Box of the initial population and of out-of-range resets (null: the search bounds).
    constraints:
        How candidates of a constrained objective (one that returns ``"feasible"``, and
        ``"violation"`` to grade the infeasible) are compared (``ConstraintKeys``):
        ``penalty`` (the objective's own score, which penalises the constraints, eq. 23),
        ``feasibility`` (Deb's feasibility rules) or ``epsilon`` (epsilon-constrained).
    polish:
        The fraction of the evaluation budget kept for a final local search from the best
        feasible candidate that moves only to better feasible ones (``feasible_polish``);
        0: none. The budget is the same: the optimiser stops that much earlier.
    restart_spread:
        Restart when the population's spread (the largest standard deviation of a
        coordinate, in box widths) falls below this: every candidate but the best is drawn
        anew, uniform in the initialisation box, and the run goes on (``restarts`` in the
        records); null: never. Optimisers that keep their own sampling state (the library
        ones) do not take it.
    """

    def __init__(
        self,
        pop_size: int = 30,
        generations: int = 200,
        max_evaluations: int | None = None,
        init_low: float | None = None,
        init_high: float | None = None,
        constraints: str = "penalty",
        polish: float = 0.0,
        restart_spread: float | None = None,
    ) -> None:
        if constraints not in CONSTRAINT_RULES:
            raise InvalidValue("constraints", constraints, ", ".join(CONSTRAINT_RULES))
        check_number("polish", polish, 0, 0.5, high_open=True, unit="of the budget")
        check_number("restart_spread", restart_spread, 0, 1, low_open=True, optional=True)
        check_number("pop_size", pop_size, self.min_pop_size(), integer=True)
        check_number("generations", generations, 1, MAX_COUNT, integer=True)
        check_number(
            "max_evaluations", max_evaluations, pop_size, MAX_COUNT, integer=True, optional=True
        )
        check_number("init_low", init_low, optional=True)
        check_number("init_high", init_high, optional=True)
        if int(pop_size) != pop_size or pop_size < self.min_pop_size():
            raise ValueError(
                f"pop_size must be an integer >= {self.min_pop_size()} for "
                f"{type(self).__name__}, got {pop_size}"
            )
        if int(generations) != generations or generations <= 0:
            raise ValueError(f"generations must be a positive integer, got {generations}")
        if max_evaluations is not None and not (
            int(max_evaluations) == max_evaluations and max_evaluations >= pop_size
        ):
            raise ValueError(
                f"max_evaluations must be null or an integer >= pop_size ({pop_size}, the "
                f"initial population), got {max_evaluations}"
            )
        if (init_low is None) != (init_high is None):
            raise ValueError("init_low and init_high must be given together (or both null)")
        if init_low is not None and not init_low < init_high:
            raise ValueError(f"init_low must be < init_high, got [{init_low}, {init_high}]")
        self.pop_size = int(pop_size)
        self.generations = int(generations)
        self.max_evaluations = max_evaluations
        self.init_low = init_low
        self.init_high = init_high
        self.constraints = constraints
        self.polish = float(polish)
        self.restart_spread = None if restart_spread is None else float(restart_spread)

    #: None: compiled steps when numba is loaded and they are ready (see the class docstring);
    #: True: whenever numba imports; False: never.
    compiled: bool | None = None
    #: The functions of gaitlab.optim.compiled this optimiser's generations call, besides
    #: ``SHARED_FUNCTIONS``.
    compiled_functions: tuple[str, ...] = ()
    #: Candidates the next run starts from (``warm_start``); None: a uniform initial population.
    initial: np.ndarray | None = None

    def warm_start(self, candidates: np.ndarray, step: float) -> None:
        """Start the next run (``minimize``) from ``candidates`` (rows, best first) instead of
        a uniform initial population: its first ``initial_size()`` rows; if there are fewer,
        the rest are the first candidate plus Gaussian steps of ``step`` box widths (clipped
        to the box). Optimisers that do not sample their own first population override it
        (CMA-ES: the mean at the first candidate, sigma ``step``)."""
        candidates = np.atleast_2d(np.asarray(candidates, dtype=float))
        if not np.isfinite(candidates).all():
            raise ValueError("warm-start candidates must be finite")
        check_number("step", step, 0, 1, low_open=True, unit="box widths")
        self.initial = candidates
        self.warm_step = float(step)

    @classmethod
    def min_pop_size(cls) -> int:
        """The smallest population the variation operators can work with."""
        return 4

    def _compiled_steps(self) -> ModuleType | None:
        """gaitlab.optim.compiled if this run is to use it (see ``compiled``), else None."""
        wanted = sys.modules.get("numba") is not None if self.compiled is None else self.compiled
        if not wanted:
            return None
        try:
            from gaitlab.optim import compiled
        except ImportError:  # numba missing or broken: the numpy steps
            return None
        if self.compiled is None and not self.steps_ready(compiled):
            from gaitlab.numba_cache import numpy_generations

            if numpy_generations() < COMPILE_AFTER_GENERATIONS:
                self.renting = True  # minimize counts this run's generations
                return None
        return compiled

    def steps_ready(self, compiled: ModuleType) -> bool:
        """Whether this optimiser's compiled steps (``SHARED_FUNCTIONS`` and
        ``compiled_functions`` of module ``compiled``) run without compiling: each compiled
        in this process already, or in numba's cache."""
        from gaitlab.numba_cache import cached

        for name in (*SHARED_FUNCTIONS, *self.compiled_functions):
            function = getattr(compiled, name)
            if not (function.signatures or cached(function)):
                return False
        return True

    # -- the ask/tell protocol -------------------------------------------------------------

    def start(self, lower: np.ndarray, upper: np.ndarray, rng: np.random.Generator) -> None:
        """Begin a run on the box [lower, upper] with the given random generator."""
        self.lower = np.asarray(lower, dtype=float)
        self.upper = np.asarray(upper, dtype=float)
        if self.lower.shape != self.upper.shape or self.lower.ndim != 1:
            raise ValueError("lower and upper bounds must be 1-D arrays of the same length")
        if np.any(self.lower >= self.upper):
            raise ValueError("every lower bound must be below its upper bound")
        self.rng = rng
        low = self.lower if self.init_low is None else np.full_like(self.lower, self.init_low)
        high = self.upper if self.init_high is None else np.full_like(self.upper, self.init_high)
        if np.any(low < self.lower) or np.any(high > self.upper):
            raise ValueError(
                f"the initialisation box [{self.init_low}, {self.init_high}] must lie within "
                "the bounds, or initial and reset components would fall outside them"
            )
        self.sample_low, self.sample_high = low, high
        self._sample_span = high - low
        self.population: np.ndarray | None = None
        self.scores: np.ndarray | None = None
        self.generation = 0
        self.evaluations = 0
        self.steps: ModuleType | None = None  # chosen once the first population is scored
        self.renting = False  # numpy steps where compiled ones are not ready (``compiled``)
        self.restarting, self.restarts = False, 0  # see ``restart_spread``
        self._start()

    def _start(self) -> None:  # noqa: B027 (an optional hook, empty by default)
        """Create the optimiser's own state (called at the end of ``start``)."""

    def sample(self, shape: tuple[int, ...]) -> np.ndarray:
        """Uniform samples in the initialisation box (also used to reset stray components).

        ``low + (high - low) u`` with u from ``Generator.random``: the very numbers and
        arithmetic of ``Generator.uniform(low, high, shape)``, at a third of its cost.
        """
        return self.sample_low + self._sample_span * self.rng.random(shape)

    def crossover_draws(self, before: int = 0, between: int = 0) -> tuple[np.ndarray, np.ndarray]:
        """For the compiled steps, in one array: ``before`` uniforms, the keys of
        ``operators.distinct_indices`` (P x P - 1), ``between`` uniforms and those of
        ``operators.binomial_crossover`` (P x D); then its forced component per row.
        Consecutive ``Generator.random`` calls give the numbers of one call of their total
        size, so the draws are the numpy steps' own."""
        n, d = self.population.shape
        uniforms = self.rng.random(before + n * (n - 1) + between + n * d)
        return uniforms, self.rng.integers(d, size=n)

    def reset_outside(self, trials: np.ndarray, outside: bool) -> np.ndarray:
        """``repair`` for the compiled steps, which say whether any component is outside."""
        if outside:
            self.steps.reset(trials, self.lower, self.upper, self.sample(trials.shape))
        return trials

    def repair(self, trial: np.ndarray) -> np.ndarray:
        """Reset components outside the bounds by uniform resampling (Section 4.5)."""
        outside = (trial < self.lower) | (trial > self.upper)
        if outside.any():
            trial = trial.copy()
            trial[outside] = self.sample(trial.shape)[outside]
        return trial

    def select(self, trials: np.ndarray, scores: np.ndarray) -> np.ndarray:
        """One-to-one selection, eq. (32), of the population in place (``operators``'
        ``greedy_selection``, or its compiled twin); returns the mask of replacements."""
        step = op.greedy_selection if self.steps is None else self.steps.greedy_selection
        return step(self.population, self.scores, trials, scores)

    def ask(self) -> np.ndarray:
        """The next population to evaluate (P x D)."""
        if self.population is None:
            if self.initial is not None:
                return self._warm_population()
            return self.sample((self.initial_size(), self.lower.size))
        if self.restarting:
            return self.sample((len(self.population) - 1, self.lower.size))
        return self._ask()

    def _warm_population(self) -> np.ndarray:
        """The initial population of a warm start (``warm_start``)."""
        size, rows = self.initial_size(), self.initial
        if rows.shape[1] != self.lower.size:
            raise ValueError(
                f"warm-start candidates have {rows.shape[1]} components, the box {self.lower.size}"
            )
        if len(rows) >= size:
            return rows[:size].copy()
        span = self.upper - self.lower
        extra = rows[0] + self.warm_step * span * self.rng.standard_normal(
            (size - len(rows), self.lower.size)
        )
        return np.vstack([rows, np.clip(extra, self.lower, self.upper)])

    def initial_size(self) -> int:
        """Size of the initial population (``pop_size``; L-SHADE's depends on the dimension)."""
        return self.pop_size

    def tell(self, candidates: np.ndarray, scores: np.ndarray) -> None:
        """Scores (lower is better) for the candidates of the last ``ask``."""
        self._receive(candidates, nan_as_inf(scores))

    def _receive(self, candidates: np.ndarray, scores: np.ndarray) -> None:
        """``tell`` with the scores already as a float array with NaN as inf."""
        self.evaluations += len(scores)
        if self.population is None:
            self.population, self.scores = np.array(candidates, dtype=float), scores.copy()
            # after the first evaluation: an objective on its kernel has loaded numba
            self.steps = self._compiled_steps()
        elif self.restarting:  # the best candidate and the new ones
            best = int(np.argmin(self.scores))
            self.population = np.vstack([self.population[best], candidates])
            self.scores = np.concatenate([self.scores[best : best + 1], scores])
            self.restarting, self.restarts = False, self.restarts + 1
            self.generation += 1
        else:
            self._tell(candidates, scores)
            self.generation += 1
        if self.restart_spread is not None:
            spread = (self.population.std(axis=0) / (self.upper - self.lower)).max()
            room = self.evaluation_budget() - self.evaluations
            self.restarting = spread < self.restart_spread and room >= 2 * len(self.population)

    @abstractmethod
    def _ask(self) -> np.ndarray:
        """Trial vectors for one generation."""

    @abstractmethod
    def _tell(self, trials: np.ndarray, scores: np.ndarray) -> None:
        """Selection and adaptation after one generation."""

    def record(self) -> dict[str, float]:
        """Optimiser-specific values to store with the current generation (e.g. SaDE's p_j)."""
        return {}

    def finished(self) -> bool:
        """True when the run's budget is spent (by default: ``generations`` generations)."""
        return self.generation >= self.generations

    def evaluation_budget(self) -> int:
        """The most evaluations a run spends: the initial population and ``pop_size`` per
        generation, or ``max_evaluations`` where that is fewer. (An optimiser whose initial
        population depends on the box, L-SHADE's, knows it once ``start`` has run.)"""
        full = self.initial_size() + self.pop_size * self.generations
        return full if self.max_evaluations is None else min(full, int(self.max_evaluations))

    def generation_budget(self) -> int | None:
        """The generation a run ends at, ``generations``; None for an optimiser that only
        its evaluation budget stops (``finished`` overridden: L-SHADE, IPOP-CMA-ES), whose
        generations have no fixed count."""
        return self.generations

    # -- the loop --------------------------------------------------------------------------

    def minimize(
        self,
        fun: BatchObjective,
        lower: np.ndarray,
        upper: np.ndarray,
        seed: int | np.random.Generator = 0,
        callback: Callable[[dict[str, Any]], None] | None = None,
    ) -> OptimizeResult:
        """Minimise ``fun`` over the box for ``generations`` generations (or the evaluation cap).

        ``fun`` takes a P x D array and returns P scores, or a mapping with ``"score"`` and
        optionally ``"feasible"`` (see the module docstring). ``callback`` receives each
        generation's record as it is made: generation, evaluations, best (the best score
        evaluated so far), mean and std (of the optimiser's current scores, its keys under
        ``constraints``), best_feasible (the best feasible score so far, NaN before one),
        the optimiser's ``record()`` and, with ``restart_spread``, ``restarts``. The
        optimiser is told each batch's keys (``ConstraintKeys``) and stops where
        ``polish`` keeps the rest of the budget for ``feasible_polish``, whose batches add
        the last records.
        """
        rng = seed if isinstance(seed, np.random.Generator) else np.random.default_rng(seed)
        self.start(lower, upper, rng)
        history: list[dict[str, Any]] = []
        seen = Incumbents()
        budget = self.evaluation_budget()
        search = budget - int(self.polish * budget)  # the optimiser's share of the budget
        keys = ConstraintKeys(self.constraints, search)
        while True:
            candidates = self.ask()
            if search - seen.evaluations < len(candidates):
                break
            before = seen.evaluations
            scores, feasible, violation = evaluate(fun, candidates, seen, self.steps)
            self._receive(candidates, keys(scores, feasible, violation, before, self.scores))
            spread = finite_mean_std if self.steps is None else self.steps.finite_mean_std
            self._keep(self.generation, seen, spread(self.scores), history, callback)
            if self.finished():
                break
        if search < budget:
            self.feasible_polish(fun, seen, budget, history, callback)
        if self.renting:  # towards COMPILE_AFTER_GENERATIONS
            from gaitlab.numba_cache import add_numpy_generations

            add_numpy_generations(self.generation)
        x, score = seen.reported()
        return OptimizeResult(
            x=x.copy(),
            score=score,
            evaluations=seen.evaluations,
            generations=self.generation,
            history=history,
            feasible=seen.found_feasible,
            best_x=seen.best_x.copy(),
            best_score=seen.best_score,
            best_feasible=seen.best_is_feasible,
            evaluations_to_feasible=seen.first_feasible,
        )

    def feasible_polish(
        self,
        fun: BatchObjective,
        seen: Incumbents,
        budget: int,
        history: list[dict[str, Any]],
        callback: Callable[[dict[str, Any]], None] | None,
    ) -> None:
        """The final local search of ``polish``, until ``budget`` evaluations are spent.

        From the best feasible candidate (else the best-scoring one), batches of up to
        ``pop_size`` Gaussian steps, each coordinate's step the spread (standard deviation)
        of the optimiser's last population (at least ``POLISH_FLOOR`` box widths), clipped
        to the box. The centre moves to the batch's best candidate by the feasibility rules
        (feasible first, then the lower violation, then the lower score) when that beats it,
        and the steps grow by ``POLISH_GROW``; else they shrink by ``POLISH_SHRINK``. Each
        batch adds a record to ``history`` like a generation's.
        """
        width = self.upper - self.lower
        step = np.maximum(self.population.std(axis=0), POLISH_FLOOR * width)
        if seen.found_feasible:
            centre, rank = seen.feasible_x.copy(), (0.0, 0.0, seen.feasible_score)
        else:
            centre, rank = seen.best_x.copy(), (1.0, np.inf, seen.best_score)
        generation = self.generation
        while (size := min(self.pop_size, budget - seen.evaluations)) > 0:
            batch = centre + step * self.rng.standard_normal((size, centre.size))
            batch = np.clip(batch, self.lower, self.upper)
            scores, feasible, violation = evaluate(fun, batch, seen, None)
            ok = np.ones(size, bool) if feasible is None else np.asarray(feasible, dtype=bool)
            graded = np.where(ok, 0.0, 1.0 if violation is None else np.asarray(violation))
            order = np.lexsort((scores, graded, ~ok))
            best = int(order[0])
            candidate = (float(not ok[best]), float(graded[best]), float(scores[best]))
            if candidate < rank:
                centre, rank, step = batch[best].copy(), candidate, step * POLISH_GROW
            else:
                step = step * POLISH_SHRINK
            generation += 1
            self._keep(generation, seen, finite_mean_std(scores), history, callback)

    def _keep(
        self,
        generation: int,
        seen: Incumbents,
        mean_std: tuple[float, float],
        history: list[dict[str, Any]],
        callback: Callable[[dict[str, Any]], None] | None,
    ) -> None:
        """One generation's record (see ``minimize``) into ``history`` and to ``callback``."""
        row: dict[str, Any] = {
            "generation": generation,
            "evaluations": seen.evaluations,
            "best": seen.best_score,
            "mean": mean_std[0],
            "std": mean_std[1],
            "best_feasible": seen.feasible_score if seen.found_feasible else float("nan"),
            **self.record(),
        }
        if self.restart_spread is not None:
            row["restarts"] = float(self.restarts)
        history.append(row)
        if callback is not None:
            callback(row)


class LibraryOptimizer(Optimizer):
    """An optimiser whose sampling lives in another library (CMA-ES, Nevergrad, ...).

    Every batch, the first too, comes from ``_ask`` and goes back through ``_tell``; the
    library keeps its own state, and ``population`` and ``scores`` hold the last batch (for
    the per-generation records). ``minimize`` keeps the best candidates (``Incumbents``).
    """

    def ask(self) -> np.ndarray:
        """The library's next batch (P x D)."""
        return self._ask()

    def warm_start(self, candidates: np.ndarray, step: float) -> None:
        """Libraries keep their own first population: only those that take a start point
        (and override this) can be warm-started."""
        raise ValueError(
            f"{type(self).__name__} cannot be warm-started; optimisers that can: the DE "
            "family (a starting population) and CMA-ES (a start point and step)"
        )

    def _receive(self, candidates: np.ndarray, scores: np.ndarray) -> None:
        """Hand the batch's scores to the library; keep the batch as the population."""
        self._tell(candidates, scores)
        self.evaluations += len(scores)
        if self.population is not None:
            self.generation += 1
        self.population, self.scores = np.array(candidates, dtype=float), scores.copy()
