"""jDE: DE/rand/1/bin with self-adapted F and CR per individual (Brest et al. 2006)."""

from __future__ import annotations

import numpy as np

from gaitlab.errors import check_number
from gaitlab.optim import operators as op
from gaitlab.optim.base import Optimizer
from gaitlab.registry import optimizers


@optimizers.register("jde")
class JDE(Optimizer):
    """Self-adaptive DE of Brest, Greiner, Boskovic, Mernik and Zumer (2006).

    Every individual carries its own F_i and CR_i (initially ``F_init`` and ``CR_init``). Before
    its trial is made, each is regenerated with a small probability (Brest et al. 2006)::

        F_new  = F_l + rand1 * F_u   if rand2 < tau1, else F_i     (F_new in [F_l, F_l + F_u])
        CR_new = rand3               if rand4 < tau2, else CR_i    (CR_new in [0, 1])

    The trial is built with F_new and CR_new by DE/rand/1/bin; if it survives selection (score
    <= the target's), it takes F_new and CR_new with it, otherwise the target keeps its old
    values. Components outside the bounds are reset uniformly in the initialisation box.

    Parameters
    ----------
    tau1, tau2:
        Probabilities of regenerating an individual's F and CR before its trial.
    F_l, F_u:
        A regenerated F is drawn uniformly in [F_l, F_l + F_u].
    F_init, CR_init:
        Every individual's initial F and CR.
    """

    compiled_functions = ("jde_trials", "reset", "greedy_selection")

    def __init__(
        self,
        tau1: float = 0.1,
        tau2: float = 0.1,
        F_l: float = 0.1,
        F_u: float = 0.9,
        F_init: float = 0.5,
        CR_init: float = 0.9,
        pop_size: int = 30,
        generations: int = 200,
        max_evaluations: int | None = None,
        init_low: float | None = None,
        init_high: float | None = None,
        constraints: str = "penalty",
        polish: float = 0.0,
        restart_spread: float | None = None,
    ) -> None:
        for name, value in (("tau1", tau1), ("tau2", tau2), ("CR_init", CR_init)):
            check_number(name, value, 0, 1)
        for name, value in (("F_l", F_l), ("F_u", F_u), ("F_init", F_init)):
            check_number(name, value, 0, 2)
        for name, value in (("tau1", tau1), ("tau2", tau2), ("CR_init", CR_init)):
            if not 0 <= value <= 1:
                raise ValueError(f"{name} must be in [0, 1], got {value}")
        if not 0 < F_l <= 2:
            raise ValueError(f"F_l must be in (0, 2], got {F_l}")
        if not 0 <= F_u <= 2 - F_l:
            raise ValueError(f"F_u must be in [0, 2 - F_l] = [0, {2 - F_l}], got {F_u}")
        if not 0 < F_init <= 2:
            raise ValueError(f"F_init must be in (0, 2], got {F_init}")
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
        self.tau1 = float(tau1)
        self.tau2 = float(tau2)
        self.F_l = float(F_l)
        self.F_u = float(F_u)
        self.F_init = float(F_init)
        self.CR_init = float(CR_init)

    def _start(self) -> None:
        self.F = np.full(self.pop_size, self.F_init)
        self.CR = np.full(self.pop_size, self.CR_init)
        self._trial_F = self.F
        self._trial_CR = self.CR

    def _ask(self) -> np.ndarray:
        rng, n, pop = self.rng, self.pop_size, self.population
        if self.steps is not None:  # the draws below, in their order
            uniforms, forced = self.crossover_draws(before=4 * n)
            rates = (self.tau1, self.tau2, self.F_l, self.F_u)
            trials, outside, self._trial_F, self._trial_CR = self.steps.jde_trials(
                pop, self.F, self.CR, *rates, uniforms, forced, self.lower, self.upper
            )
            return self.reset_outside(trials, outside)
        u = rng.random((4, n))
        f = self._trial_F = np.where(u[1] < self.tau1, self.F_l + u[0] * self.F_u, self.F)
        cr = self._trial_CR = np.where(u[3] < self.tau2, u[2], self.CR)
        mutants = op.rand_1(pop[op.distinct_indices(rng, n, np.arange(n), 3)], f)
        return self.repair(op.binomial_crossover(rng, pop, mutants, cr))

    def _tell(self, trials: np.ndarray, scores: np.ndarray) -> None:
        won = self.select(trials, scores)
        self.F = np.where(won, self._trial_F, self.F)
        self.CR = np.where(won, self._trial_CR, self.CR)

    def record(self) -> dict[str, float]:
        """Population means of the self-adapted parameters."""
        n = self.F.size  # sum / n: the arithmetic of mean() without its overhead
        return {"F_mean": float(self.F.sum() / n), "CR_mean": float(self.CR.sum() / n)}
