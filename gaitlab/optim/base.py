"""The optimiser interface: ask/tell over a box, minimisation of a batched objective.

An objective here is any function from a P x D array of candidates to P scores (lower is
better), in the style of pymoo's ``Problem._evaluate``. An optimiser proposes a whole
population with ``ask``, receives its scores with ``tell``, and ``minimize`` runs that loop
for a budget of generations (and optionally evaluations), keeping one record per generation.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from gaitlab.errors import check_number

BatchObjective = Callable[[np.ndarray], np.ndarray]


@dataclass
class OptimizeResult:
    """What ``minimize`` returns: the best point, its score and the per-generation records."""

    x: np.ndarray
    score: float
    evaluations: int
    generations: int
    history: list[dict[str, Any]] = field(default_factory=list)


class Optimizer(ABC):
    """Population-based minimiser with an ask/tell interface.

    Subclasses set hyperparameters in ``__init__`` (validated there, no other work), create
    their state in ``_start`` and implement ``ask`` / ``tell``. Generation 0 is the initial
    population; each later generation is one ask/tell round of ``pop_size`` evaluations.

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
    """

    def __init__(
        self,
        pop_size: int = 30,
        generations: int = 200,
        max_evaluations: int | None = None,
        init_low: float | None = None,
        init_high: float | None = None,
    ) -> None:
        check_number("pop_size", pop_size, self.min_pop_size(), integer=True)
        check_number("generations", generations, 1, integer=True)
        check_number("max_evaluations", max_evaluations, pop_size, integer=True, optional=True)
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

    @classmethod
    def min_pop_size(cls) -> int:
        """The smallest population the variation operators can work with."""
        return 4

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
        self.population: np.ndarray | None = None
        self.scores: np.ndarray | None = None
        self.generation = 0
        self._start()

    def _start(self) -> None:  # noqa: B027 (an optional hook, empty by default)
        """Create the optimiser's own state (called at the end of ``start``)."""

    def sample(self, shape: tuple[int, ...]) -> np.ndarray:
        """Uniform samples in the initialisation box (also used to reset stray components)."""
        return self.rng.uniform(self.sample_low, self.sample_high, size=shape)

    def repair(self, trial: np.ndarray) -> np.ndarray:
        """Reset components outside the bounds by uniform resampling (Section 4.5)."""
        outside = (trial < self.lower) | (trial > self.upper)
        if outside.any():
            trial = trial.copy()
            trial[outside] = self.sample(trial.shape)[outside]
        return trial

    def ask(self) -> np.ndarray:
        """The next population to evaluate (P x D)."""
        if self.population is None:
            return self.sample((self.pop_size, self.lower.size))
        return self._ask()

    def tell(self, candidates: np.ndarray, scores: np.ndarray) -> None:
        """Scores (lower is better) for the candidates of the last ``ask``."""
        scores = np.asarray(scores, dtype=float)
        scores = np.where(np.isnan(scores), np.inf, scores)
        if self.population is None:
            self.population, self.scores = np.array(candidates, dtype=float), scores
        else:
            self._tell(candidates, scores)
            self.generation += 1

    @abstractmethod
    def _ask(self) -> np.ndarray:
        """Trial vectors for one generation."""

    @abstractmethod
    def _tell(self, trials: np.ndarray, scores: np.ndarray) -> None:
        """Selection and adaptation after one generation."""

    def record(self) -> dict[str, float]:
        """Optimiser-specific values to store with the current generation (e.g. SaDE's p_j)."""
        return {}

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

        ``fun`` takes a P x D array and returns P scores. ``callback`` receives each
        generation's record as it is made.
        """
        rng = seed if isinstance(seed, np.random.Generator) else np.random.default_rng(seed)
        self.start(lower, upper, rng)
        history: list[dict[str, Any]] = []
        evaluations = 0
        while True:
            candidates = self.ask()
            if self.max_evaluations is not None:
                room = self.max_evaluations - evaluations
                if room < len(candidates):
                    break
            scores = np.asarray(fun(candidates), dtype=float)
            evaluations += len(candidates)
            self.tell(candidates, scores)
            finite = self.scores[np.isfinite(self.scores)]
            row: dict[str, Any] = {
                "generation": self.generation,
                "evaluations": evaluations,
                "best": float(self.scores.min()),
                "mean": float(finite.mean()) if finite.size else float("nan"),
                "std": float(finite.std()) if finite.size else float("nan"),
                **self.record(),
            }
            history.append(row)
            if callback is not None:
                callback(row)
            if self.generation >= self.generations:
                break
        best = int(np.argmin(self.scores))
        return OptimizeResult(
            x=self.population[best].copy(),
            score=float(self.scores[best]),
            evaluations=evaluations,
            generations=self.generation,
            history=history,
        )
