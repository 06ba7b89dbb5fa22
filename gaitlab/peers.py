"""Peer optimisers run through their own libraries on gaitlab's gait objective.

``python -m gaitlab.bench --peers`` (``gaitlab.bench.write_peers``) runs each peer of
``PEERS`` on ``objective=paper`` (modified CPG, the KHR-3HV, dt = 0.01 s, gaitlab's box)
with the paper's budget of 6,030 evaluations (``BUDGET``), and reports each run's best
feasible gait by gaitlab's own rule (``Incumbents.reported``: the best feasible candidate
evaluated, else the best-scoring one), so a peer's row means what a gaitlab run's ``score``
means. Each peer is told the objective's score (its penalties for infeasibility), as
gaitlab's optimisers are under ``constraints=penalty``.

Two starts: ``random`` (the library's own start: a uniform point of the box where the
library takes one, else its default) and ``published`` (the modified CPG's published gait,
Section 6.1, with a step of ``STEP`` box widths per coordinate, the transformation the cma
plug-in's ``optimizer=cma_published_start`` uses), for the peers that accept a start.

The libraries are imported by the peers that use them (pymoo and pygmo only in the bench
environment, the ``peers`` extra).
"""

from __future__ import annotations

import math
import time
import warnings
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np
import pandas as pd

from gaitlab.analysis import comparisons
from gaitlab.best_known import BEST_KNOWN
from gaitlab.objective import PaperObjective
from gaitlab.optim import SaDE
from gaitlab.optim.base import Incumbents

#: The paper's budget: SaDE's defaults, a population of 30 over 200 generations after the
#: initial one (6,030 evaluations).
BUDGET = SaDE().evaluation_budget()

#: The initial step of a start from the published gait, in box widths per coordinate.
STEP = 0.05

#: The two starts a peer can run from (see the module docstring).
STARTS = ("random", "published")


class BudgetedObjective:
    """The gait objective as a peer calls it: a batch (or one candidate) in, scores out.

    Every evaluation up to ``budget`` is observed by ``seen`` (an ``Incumbents``), in
    order; evaluations past it (a library's last batch that overshoots) are scored but not
    observed, so every peer is judged on its first ``budget`` evaluations."""

    def __init__(self, objective: PaperObjective, budget: int = BUDGET) -> None:
        self.objective = objective
        self.budget = int(budget)
        self.seen = Incumbents()

    @property
    def left(self) -> int:
        """Evaluations left in the budget."""
        return max(self.budget - self.seen.evaluations, 0)

    def __call__(self, X: np.ndarray) -> np.ndarray:
        """The scores (eq. 24 with its penalties) of the rows of ``X`` (or of one x)."""
        X = np.atleast_2d(np.asarray(X, dtype=float))
        terms = self.objective.evaluate(X)
        n = min(self.left, len(X))
        if n:
            self.seen.observe(X[:n], terms["score"][:n], terms["feasible"][:n])
        return np.asarray(terms["score"], dtype=float)


@dataclass(frozen=True)
class Start:
    """Where a peer starts: a mean (None: the library's own start) and a step in box
    widths (None: the library's default)."""

    x0: np.ndarray | None
    step: float | None


#: A peer's run: (objective, lower, upper, seed, start); it spends the objective's budget.
PeerRun = Callable[[BudgetedObjective, np.ndarray, np.ndarray, int, Start], None]


@dataclass(frozen=True)
class Peer:
    """One peer optimiser: its name in the table, its library (the distribution, whose
    version the table's notes give), its run (whose docstring gives its settings), and
    whether it accepts a start point and step (then it also runs from ``published``)."""

    name: str
    library: str
    run: PeerRun
    takes_start: bool

    @property
    def settings(self) -> str:
        """How the peer is run: its run's docstring, on one line."""
        return " ".join((self.run.__doc__ or "").split())


def _quiet(fn: Callable[[], object]) -> object:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return fn()


def run_pycma(
    f: BudgetedObjective, lower: np.ndarray, upper: np.ndarray, seed: int, start: Start
) -> None:
    """`CMAEvolutionStrategy` with its defaults (lambda = 4 + 3 ln D = 11, its own
    BoundTransform on the box), the step in box widths (`CMA_stds`); random start: x0
    uniform in the box, sigma0 = 0.3 box widths (the cma plug-in's default; pycma has
    none); ask/tell until the budget is spent."""
    import cma

    width = upper - lower
    rng = np.random.default_rng(seed)
    x0 = rng.uniform(lower, upper) if start.x0 is None else start.x0
    options = {
        "bounds": [list(lower), list(upper)],
        "CMA_stds": list(width),
        "seed": seed + 1,  # cma takes 0 for "from the clock"
        "verbose": -9,
        "maxfevals": f.budget,
    }
    es = _quiet(lambda: cma.CMAEvolutionStrategy(x0, start.step or 0.3, options))
    while f.left and not es.stop():
        X = es.ask()
        scores = f(np.array(X))
        _quiet(lambda X=X, scores=scores: es.tell(X, scores.tolist()))


def run_optuna(
    f: BudgetedObjective, lower: np.ndarray, upper: np.ndarray, seed: int, start: Start
) -> None:
    """`CmaEsSampler` (the cmaes library inside) with its defaults (lambda = 11; random
    start: its default, the box's centre, sigma0 = width / 6), each generation's 11 trials
    asked, evaluated as one batch, then told."""
    import optuna

    optuna.logging.set_verbosity(optuna.logging.WARNING)
    names = [f"x{k}" for k in range(len(lower))]
    space = {
        n: optuna.distributions.UniformDistribution(lo, hi)
        for n, lo, hi in zip(names, lower, upper, strict=True)
    }
    kwargs = {}
    if start.x0 is not None:
        kwargs = {
            "x0": dict(zip(names, map(float, start.x0), strict=True)),
            "sigma0": float(start.step * np.min(upper - lower)),
        }
    sampler = _quiet(lambda: optuna.samplers.CmaEsSampler(seed=seed + 1, **kwargs))
    study = optuna.create_study(sampler=sampler)
    batch = 4 + int(3 * math.log(len(lower)))  # the sampler's lambda
    while f.left:
        trials = [study.ask(space) for _ in range(min(batch, f.left))]
        X = np.array([[t.params[n] for n in names] for t in trials])
        for trial, score in zip(trials, f(X), strict=True):
            study.tell(trial, float(score))


def run_nevergrad(
    f: BudgetedObjective, lower: np.ndarray, upper: np.ndarray, seed: int, start: Start
) -> None:
    """`NGOpt` on `ng.p.Array` over the box, told the budget, with 30 workers (asked and
    told in batches of 30, as the nevergrad plug-in; with one worker NGOpt picks a
    meta-model chain that fails with numpy 2.4 in Nevergrad 1.0.12); random start: its
    default, the box's centre with the parametrisation's default step."""
    import nevergrad as ng

    x0 = 0.5 * (lower + upper) if start.x0 is None else start.x0
    param = ng.p.Array(init=x0, lower=lower, upper=upper)
    if start.step is not None:
        param.set_mutation(sigma=start.step * (upper - lower))
    param.random_state = np.random.RandomState(seed + 1)
    workers = 30
    opt = _quiet(
        lambda: ng.optimizers.NGOpt(parametrization=param, budget=f.budget, num_workers=workers)
    )
    while f.left:
        asked = _quiet(lambda: [opt.ask() for _ in range(min(workers, f.left))])
        scores = f(np.array([c.value for c in asked]))
        for candidate, score in zip(asked, scores, strict=True):
            _quiet(lambda c=candidate, s=score: opt.tell(c, float(s)))


def _pymoo_problem(f: BudgetedObjective, lower: np.ndarray, upper: np.ndarray) -> object:
    from pymoo.core.problem import Problem

    class Gait(Problem):
        def __init__(self) -> None:
            super().__init__(n_var=len(lower), n_obj=1, xl=lower, xu=upper)

        def _evaluate(self, x, out, *args, **kwargs) -> None:
            out["F"] = f(x)[:, None]

    return Gait()


def _pymoo(
    f: BudgetedObjective, lower: np.ndarray, upper: np.ndarray, seed: int, algorithm
) -> None:
    from pymoo.optimize import minimize

    _quiet(
        lambda: minimize(
            _pymoo_problem(f, lower, upper), algorithm, ("n_eval", f.budget), seed=seed + 1
        )
    )


def run_pymoo_cmaes(
    f: BudgetedObjective, lower: np.ndarray, upper: np.ndarray, seed: int, start: Start
) -> None:
    """`CMAES` (pycma inside, on the box normalised to [0, 1]) with its defaults
    (tolfun = tolx = 1e-11, no restarts; random start: x0 the best of 20 Latin hypercube
    samples, sigma 0.1 of the normalised box)."""
    from pymoo.algorithms.soo.nonconvex.cmaes import CMAES

    kwargs = {} if start.x0 is None else {"x0": start.x0, "sigma": start.step}
    _pymoo(f, lower, upper, seed, CMAES(**kwargs))


def run_pymoo_de(
    f: BudgetedObjective, lower: np.ndarray, upper: np.ndarray, seed: int, start: Start
) -> None:
    """`DE` with its defaults (population 100, DE/best/1/bin, F = 0.5, CR = 0.2, random
    initial population)."""
    from pymoo.algorithms.soo.nonconvex.de import DE

    _pymoo(f, lower, upper, seed, DE())


def _pygmo(f: BudgetedObjective, lower: np.ndarray, upper: np.ndarray, seed: int, make) -> None:
    """A pygmo algorithm on a population of 30, evolved 200 generations (the paper's
    30 x (200 + 1) evaluations), one candidate per fitness call."""
    import pygmo as pg

    class Gait:
        def fitness(self, x: np.ndarray) -> list[float]:
            return [float(f(x)[0])]

        def get_bounds(self) -> tuple[list[float], list[float]]:
            return list(lower), list(upper)

    pop = pg.population(pg.problem(Gait()), size=30, seed=seed + 1)
    generations = f.budget // 30 - 1
    pg.algorithm(make(pg, generations, seed + 1)).evolve(pop)


def run_pygmo_cmaes(
    f: BudgetedObjective, lower: np.ndarray, upper: np.ndarray, seed: int, start: Start
) -> None:
    """`cmaes` with its defaults (sigma0 = 0.5, the rates automatic), population 30 over
    200 generations, the bounds enforced (force_bounds) and ftol = xtol = 0, so that it
    spends the budget."""
    _pygmo(
        f, lower, upper, seed,
        lambda pg, gen, s: pg.cmaes(gen=gen, ftol=0, xtol=0, force_bounds=True, seed=s),
    )  # fmt: skip


def run_pygmo_de1220(
    f: BudgetedObjective, lower: np.ndarray, upper: np.ndarray, seed: int, start: Start
) -> None:
    """`de1220` with its defaults (self-adaptive over its default pool of variants),
    population 30 over 200 generations, ftol = xtol = 0."""
    _pygmo(f, lower, upper, seed, lambda pg, gen, s: pg.de1220(gen=gen, ftol=0, xtol=0, seed=s))


def run_pygmo_sade(
    f: BudgetedObjective, lower: np.ndarray, upper: np.ndarray, seed: int, start: Start
) -> None:
    """`sade` with its defaults (variant 2, DE/rand/1/exp, jDE's self-adaptation),
    population 30 over 200 generations, ftol = xtol = 0."""
    _pygmo(f, lower, upper, seed, lambda pg, gen, s: pg.sade(gen=gen, ftol=0, xtol=0, seed=s))


#: The peers, in the order of the tables.
PEERS: tuple[Peer, ...] = (
    Peer("pycma", "cma", run_pycma, True),
    Peer("optuna CmaEsSampler", "optuna", run_optuna, True),
    Peer("pymoo CMAES", "pymoo", run_pymoo_cmaes, True),
    Peer("Nevergrad NGOpt", "nevergrad", run_nevergrad, True),
    Peer("pygmo cmaes", "pygmo", run_pygmo_cmaes, False),
    Peer("pymoo DE", "pymoo", run_pymoo_de, False),
    Peer("pygmo de1220", "pygmo", run_pygmo_de1220, False),
    Peer("pygmo sade", "pygmo", run_pygmo_sade, False),
)


def start_of(start: str, objective: PaperObjective) -> Start:
    """The ``Start`` named ``start`` (one of ``STARTS``) for ``objective``'s generator."""
    if start == "random":
        return Start(None, None)
    return Start(np.array(objective.generator.paper_params, dtype=float), STEP)


def run_peer(
    peer: Peer, objective: PaperObjective, seed: int, start: str, budget: int = BUDGET
) -> dict:
    """One run of ``peer`` from ``start``: a result row as gaitlab's records name it
    (optimizer, seed, status, score, feasible, evaluations, best_score), plus start and
    cpu_s (the process's CPU time of the run), after ``budget`` evaluations."""
    f = BudgetedObjective(objective, budget)
    began = time.process_time()
    peer.run(f, objective.lower, objective.upper, seed, start_of(start, objective))
    cpu = time.process_time() - began
    x, score = f.seen.reported()
    return {
        "optimizer": peer.name,
        "start": start,
        "seed": seed,
        "status": "complete",
        "score": float(score),
        "feasible": f.seen.found_feasible,
        "evaluations": f.seen.evaluations,
        "best_score": f.seen.best_score,
        "cpu_s": cpu,
    }


def verdict(p_holm: float, own: float, other: float, alpha: float = 0.05) -> str:
    """``better``/``worse`` where the Holm-adjusted p is below ``alpha`` (by the medians:
    lower is better), else ``tied``."""
    if not p_holm < alpha:
        return "tied"
    return "better" if own < other else "worse"


def peer_comparisons(runs: pd.DataFrame, configuration: str, peers: Sequence[str]) -> pd.DataFrame:
    """gaitlab's ``configuration`` against each of ``peers`` on the runs' scores: two-sided
    Mann-Whitney U, Holm-adjusted over these comparisons (``gaitlab.analysis.comparisons``,
    with the configuration as the baseline), and the verdict (``verdict``)."""
    chosen = runs[runs["optimizer"].isin([configuration, *peers])]
    frame = comparisons(chosen, ["optimizer"], [configuration]).set_index("optimizer")
    medians = chosen.groupby("optimizer")["score"].median()
    frame["verdict"] = [
        verdict(p, medians[configuration], medians[name])
        for name, p in zip(frame.index, frame["p_holm"], strict=True)
    ]
    return frame.loc[list(peers)]


def summary_line(name: str, group: pd.DataFrame, dt: float) -> str:
    """A table row: median [IQR] of the scores, feasible n/N, the gap of the median to the
    best known gait of ``dt`` (``gaitlab.best_known``), the fewest evaluations a run spent
    and the median CPU seconds per run (blank where not measured per run)."""
    q1, med, q3 = np.quantile(group["score"].to_numpy(float), [0.25, 0.5, 0.75])
    gap = med - BEST_KNOWN[dt].score
    cpu = group["cpu_s"].median() if "cpu_s" in group else math.nan
    cpu_cell = "" if math.isnan(cpu) else f"{cpu:.1f}"
    return (
        f"| {name} | {med:.2f} [{q1:.2f}, {q3:.2f}] | {int(group['feasible'].sum())}/"
        f"{len(group)} | {gap:.2f} | {int(group['evaluations'].min()):,} | {cpu_cell} |"
    )


def _cell(row: pd.Series) -> str:
    return f"{row['verdict']} (p = {row['p']:.2g}, Holm {row['p_holm']:.2g})"


def block_tables(
    runs: pd.DataFrame, configurations: Sequence[str], peers: Sequence[str], dt: float
) -> str:
    """One start's tables: every optimiser's row (``summary_line``, by median), then each
    peer against each of gaitlab's ``configurations`` (``peer_comparisons``)."""
    names = [*configurations, *peers]
    chosen = runs[runs["optimizer"].isin(names)]
    order = chosen.groupby("optimizer")["score"].median().sort_values().index
    lines = [
        "| optimiser | median [IQR] | feasible | gap to best known | fewest evaluations "
        "| CPU s per run |",
        "|---|---|---|---|---|---|",
    ]
    for name in order:
        label = f"**{name}** (gaitlab)" if name in configurations else name
        lines.append(summary_line(label, chosen[chosen["optimizer"] == name], dt))
    frames = {c: peer_comparisons(chosen, c, peers) for c in configurations}
    lines += [
        "",
        "| peer | " + " | ".join(f"{c} against it" for c in configurations) + " |",
        "|---" * (len(configurations) + 1) + "|",
    ]
    for peer in peers:
        cells = " | ".join(_cell(frames[c].loc[peer]) for c in configurations)
        lines.append(f"| {peer} | {cells} |")
    return "\n".join(lines)
