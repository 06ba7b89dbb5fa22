"""Tests of the optimisers: SaDE, SaDE (Qin 2009), DE, jDE, SHADE, L-SHADE, jSO and the PSO plugin.

Benchmark targets (10-D, seed 0, ``TARGETS`` below). Each budget is pop_size x (generations + 1)
evaluations. Every target lies above the worst result of seeds 0-19 at the same budget, so none
is tuned to the seed used here.

=========  ==========  ===  ====  =======  ==========================================
optimiser  function    P    G     target   worst of seeds 0-19 (median) when written
=========  ==========  ===  ====  =======  ==========================================
sade       sphere      30   300   1e-6     6.3e-8 (1.2e-11)
de         sphere      30   300   1e-10    2.0e-12 (1.5e-13)
jde        sphere      30   300   1e-10    3.3e-13 (4.4e-14)
pso        sphere      30   300   1e-10    7.6e-14 (2.5e-14)
sade       rosenbrock  30   1000  10       8.4 (7.0)
de         rosenbrock  100  1500  1e-10    1.2e-22 (5.2e-27)
jde        rosenbrock  30   3000  1e-10    6.3e-19 (3.3e-23)
sade       rastrigin   30   1000  3        1.99 (0)
de         rastrigin   30   1000  10       8.8 (2.0)
jde        rastrigin   30   1000  1e-8     0 (0)
qin        sphere      30   300   1e-12    6.4e-15 (5.8e-16)
shade      sphere      30   300   1e-12    5.1e-16 (2.6e-18)
lshade     sphere      30   300   1e-12    1.1e-17 (6.0e-19)
qin        rosenbrock  30   1000  3        1.2 (0.012)
shade      rosenbrock  30   1000  1e-10    0 (0)
lshade     rosenbrock  30   1000  1e-10    2.0e-22 (2.9e-25)
jso        sphere      30   300   1e-12    9.7e-20 (1.3e-21)
jso        rosenbrock  30   1000  1e-10    6.7e-21 (4.5e-27)
=========  ==========  ===  ====  =======  ==========================================

qin is sade_qin2009. L-SHADE and jSO spend the same budget with their populations shrinking
from the budget's N_init (``shade.initial_population``: 52 at 9,030 evaluations, 96 at 30,030)
to 4, so in more generations.

Bounds: sphere and Rastrigin [-5.12, 5.12], Rosenbrock [-2.048, 2.048]. SaDE as the paper
specifies it (means of CR and F set to the means of the successful values) loses F towards
~0.1-0.2 and converges prematurely on Rosenbrock, at about 6-8 even with P = 100; with
sigma = 0 (F = CR = 0.5 fixed) the same strategy mix reaches ~1e-4. DE/rand/1/bin with
P = 30 also stagnates on Rosenbrock (about 6-7.6; scipy's differential_evolution with the same
settings gives 4-7.6), hence P = 100 for DE there.
"""

from __future__ import annotations

import ast
import inspect
import sys
import types
import typing
from pathlib import Path

import numpy as np
import pytest
from conftest import COMPILES

import gaitlab.optim as optim
from gaitlab.optim import (
    DE,
    JDE,
    JSO,
    LSHADE,
    SHADE,
    Incumbents,
    Optimizer,
    OptimizeResult,
    SaDE,
    SaDEQin2009,
)
from gaitlab.optim import operators as op
from gaitlab.optim.base import nan_as_inf as op_nan_as_inf
from gaitlab.optim.sade_qin2009 import bounded_normal
from gaitlab.optim.shade import donor_indices, initial_population, truncated_cauchy
from gaitlab.registry import optimizers

PLUGIN_DIR = Path(__file__).resolve().parents[1] / "plugins" / "gaitlab-pso"
try:
    import gaitlab_pso
except ImportError:
    sys.path.insert(0, str(PLUGIN_DIR))
    import gaitlab_pso

ParticleSwarm = gaitlab_pso.ParticleSwarm

DIM = 10


def sphere(x: np.ndarray) -> np.ndarray:
    return (x**2).sum(axis=1)


def rosenbrock(x: np.ndarray) -> np.ndarray:
    return (100.0 * (x[:, 1:] - x[:, :-1] ** 2) ** 2 + (1.0 - x[:, :-1]) ** 2).sum(axis=1)


def rastrigin(x: np.ndarray) -> np.ndarray:
    return 10.0 * x.shape[1] + (x**2 - 10.0 * np.cos(2.0 * np.pi * x)).sum(axis=1)


FUNCTIONS = {
    "sphere": (sphere, 5.12),
    "rosenbrock": (rosenbrock, 2.048),
    "rastrigin": (rastrigin, 5.12),
}
CLASSES: dict[str, type[Optimizer]] = {
    "sade": SaDE,
    "de": DE,
    "jde": JDE,
    "pso": ParticleSwarm,
    "qin": SaDEQin2009,
    "shade": SHADE,
    "lshade": LSHADE,
    "jso": JSO,
}
#: The optimisers whose every generation is pop_size evaluations (not L-SHADE's or jSO's).
FIXED = [name for name in CLASSES if name not in ("lshade", "jso")]

# (optimiser, function): (pop_size, generations, target) -- see the module docstring
TARGETS = {
    ("sade", "sphere"): (30, 300, 1e-6),
    ("de", "sphere"): (30, 300, 1e-10),
    ("jde", "sphere"): (30, 300, 1e-10),
    ("pso", "sphere"): (30, 300, 1e-10),
    ("sade", "rosenbrock"): (30, 1000, 10.0),
    ("de", "rosenbrock"): (100, 1500, 1e-10),
    ("jde", "rosenbrock"): (30, 3000, 1e-10),
    ("sade", "rastrigin"): (30, 1000, 3.0),
    ("de", "rastrigin"): (30, 1000, 10.0),
    ("jde", "rastrigin"): (30, 1000, 1e-8),
    ("qin", "sphere"): (30, 300, 1e-12),
    ("shade", "sphere"): (30, 300, 1e-12),
    ("lshade", "sphere"): (30, 300, 1e-12),
    ("qin", "rosenbrock"): (30, 1000, 3.0),
    ("shade", "rosenbrock"): (30, 1000, 1e-10),
    ("lshade", "rosenbrock"): (30, 1000, 1e-10),
    ("jso", "sphere"): (30, 300, 1e-12),
    ("jso", "rosenbrock"): (30, 1000, 1e-10),
}


def box(half_width: float, dim: int = DIM) -> tuple[np.ndarray, np.ndarray]:
    return -half_width * np.ones(dim), half_width * np.ones(dim)


# -- benchmarks ---------------------------------------------------------------------------


@pytest.mark.parametrize(("name", "function"), list(TARGETS))
def test_reaches_target(name: str, function: str) -> None:
    pop_size, generations, target = TARGETS[name, function]
    fun, half = FUNCTIONS[function]
    result = CLASSES[name](pop_size=pop_size, generations=generations).minimize(
        fun, *box(half), seed=0
    )
    assert isinstance(result, OptimizeResult)
    assert result.evaluations == pop_size * (generations + 1)
    if name in FIXED:  # L-SHADE and jSO spend the same budget in generations of other sizes
        assert result.generations == generations
    assert result.score < target
    assert result.score == pytest.approx(float(fun(result.x[None])[0]), rel=1e-12, abs=1e-300)


# -- SaDE's adaptation --------------------------------------------------------------------

P_KEYS = ["p1", "p2", "p3", "p4"]


def test_sade_record_keys() -> None:
    result = SaDE(generations=3).minimize(sphere, *box(5.12), seed=0)
    expected = {f"{k}{j}" for k in ("p", "CR", "F") for j in range(1, 5)}
    for row in result.history:
        assert expected <= set(row)
        assert {k for k in row if k[0] in "pCF"} == expected


def test_sade_probabilities_change_only_after_learning_periods() -> None:
    result = SaDE(generations=60).minimize(rastrigin, *box(5.12), seed=1)
    p = np.array([[row[k] for k in P_KEYS] for row in result.history])
    means = np.array(
        [[row[f"{k}{j}"] for k in ("CR", "F") for j in range(1, 5)] for row in result.history]
    )
    assert [row["generation"] for row in result.history] == list(range(61))
    np.testing.assert_allclose(p.sum(axis=1), 1.0, rtol=0, atol=1e-12)
    assert np.all(p > 0)
    assert np.all(p[:5] == 0.25)  # generations 0..4: the initial probabilities
    assert np.all(means[:5] == 0.5)
    for g in range(1, 61):
        if g % 5:
            assert np.array_equal(p[g], p[g - 1]), g
            assert np.array_equal(means[g], means[g - 1]), g
    changed = [g for g in range(1, 61) if not np.array_equal(p[g], p[g - 1])]
    assert changed and all(g % 5 == 0 for g in changed)


class ForcedSaDE(SaDE):
    """SaDE in which only trials made by strategy ``winner`` (0-based) can replace a target.

    Trials of the other strategies get an infinite score, so they always fail (the targets
    have finite scores); the winner's trials keep their real scores and succeed whenever
    they are no worse than their target.
    """

    winner = 0

    def _tell(self, trials: np.ndarray, scores: np.ndarray) -> None:
        scores = np.where(self._strategy == self.winner, scores, np.inf)
        self.log.append(
            (self._strategy.copy(), self._cr.copy(), self._f.copy(), scores <= self.scores)
        )
        super()._tell(trials, scores)


@pytest.mark.parametrize("winner", range(4))
def test_sade_probability_grows_for_the_successful_strategy(winner: int) -> None:
    opt = type("Forced", (ForcedSaDE,), {"winner": winner})(generations=10)
    opt.log = []
    result = opt.minimize(sphere, *box(5.12), seed=3)
    after = result.history[5]  # the first learning period has ended
    p = np.array([after[k] for k in P_KEYS])
    others = np.delete(p, winner)
    assert p[winner] > 0.25
    assert np.all(p[winner] > others)
    # the failing strategies all had SR = epsilon
    np.testing.assert_allclose(others, others[0], rtol=0, atol=1e-15)
    # means of CR and F: the means of the successful draws of the period; others unchanged
    for period, row in ((slice(0, 5), result.history[5]), (slice(5, 10), result.history[10])):
        strategy, cr, f, won = (
            np.concatenate(parts) for parts in zip(*opt.log[period], strict=True)
        )
        hit = won & (strategy == winner)
        assert hit.any()
        assert row[f"CR{winner + 1}"] == pytest.approx(cr[hit].mean(), rel=1e-12)
        assert row[f"F{winner + 1}"] == pytest.approx(f[hit].mean(), rel=1e-12)
        for j in range(4):
            if j != winner:
                assert row[f"CR{j + 1}"] == 0.5
                assert row[f"F{j + 1}"] == 0.5
        assert not (won & (strategy != winner)).any()


def test_sade_draws_are_clipped() -> None:
    opt = SaDE(sigma=2.0)  # wide draws: many fall outside [0, 1] or below the F floor
    opt.start(*box(1.0, 5), np.random.default_rng(0))
    x = opt.ask()
    opt.tell(x, sphere(x))
    crs, fs = [], []
    for _ in range(20):
        t = opt.ask()
        crs.append(opt._cr)
        fs.append(opt._f)
        opt.tell(t, sphere(t))
    crs, fs = np.concatenate(crs), np.concatenate(fs)
    assert crs.min() == 0.0 and crs.max() == 1.0
    assert fs.min() == pytest.approx(0.01) and fs.max() > 1.0


def test_sade_uses_all_four_strategies() -> None:
    opt = SaDE(generations=5)
    counts = np.zeros(4, dtype=int)
    opt.start(*box(5.12), np.random.default_rng(0))
    x = opt.ask()
    opt.tell(x, sphere(x))
    for _ in range(4):
        t = opt.ask()
        counts += np.bincount(opt._strategy, minlength=4)
        opt.tell(t, sphere(t))
    assert np.all(counts > 10)  # about 30 each of 120 trials


# -- jDE ----------------------------------------------------------------------------------


def test_jde_keeps_new_parameters_only_for_survivors() -> None:
    opt = JDE(tau1=0.5, tau2=0.5)
    opt.start(*box(5.12), np.random.default_rng(0))
    x = opt.ask()
    opt.tell(x, sphere(x))
    for _ in range(30):
        f_old, cr_old, target_scores = opt.F.copy(), opt.CR.copy(), opt.scores.copy()
        trials = opt.ask()
        scores = sphere(trials)
        won = scores <= target_scores
        opt.tell(trials, scores)
        np.testing.assert_array_equal(opt.F, np.where(won, opt._trial_F, f_old))
        np.testing.assert_array_equal(opt.CR, np.where(won, opt._trial_CR, cr_old))
        assert np.all((opt._trial_F >= 0.1) & (opt._trial_F <= 1.0))
        assert np.all((opt._trial_CR >= 0.0) & (opt._trial_CR <= 1.0))
    row = opt.record()
    assert set(row) == {"F_mean", "CR_mean"}
    assert row["F_mean"] == pytest.approx(opt.F.mean())


# -- shared behaviour ---------------------------------------------------------------------


@pytest.mark.parametrize("name", list(CLASSES))
def test_same_seed_same_result_different_seed_differs(name: str) -> None:
    def run(seed: int) -> OptimizeResult:
        return CLASSES[name](generations=40).minimize(rastrigin, *box(5.12), seed=seed)

    a, b, c = run(7), run(7), run(8)
    assert np.array_equal(a.x, b.x) and a.score == b.score
    assert a.history == b.history
    assert not np.array_equal(a.x, c.x)
    assert a.history != c.history


@pytest.mark.parametrize("name", FIXED)
@pytest.mark.parametrize("cap", [30, 100, 150])
def test_max_evaluations_caps_the_budget(name: str, cap: int) -> None:
    calls: list[int] = []

    def counted(x: np.ndarray) -> np.ndarray:
        calls.append(len(x))
        return sphere(x)

    result = CLASSES[name](generations=200, max_evaluations=cap).minimize(
        counted, *box(5.12), seed=0
    )
    assert sum(calls) == result.evaluations == 30 * (cap // 30)
    assert result.generations == cap // 30 - 1
    assert len(result.history) == cap // 30


@pytest.mark.parametrize("name", FIXED)
@pytest.mark.parametrize("init", [None, (0.0, 1.0)])
@pytest.mark.parametrize("pull", [3.0, -3.0])
def test_every_asked_population_is_inside_the_bounds(
    name: str, init: tuple | None, pull: float
) -> None:
    """The minimum lies outside the box, so trials keep leaving it and get repaired."""
    lower, upper = np.array([-1.0, -1.0, -2.0, -0.5, -1.0]), np.array([1.0, 1.0, 2.0, 1.0, 1.5])
    asked: list[np.ndarray] = []

    def outside_minimum(x: np.ndarray) -> np.ndarray:
        asked.append(x.copy())
        return ((x - pull) ** 2).sum(axis=1)

    low, high = init if init else (None, None)
    opt = CLASSES[name](pop_size=12, generations=60, init_low=low, init_high=high)
    result = opt.minimize(outside_minimum, lower, upper, seed=2)
    assert len(asked) == 61
    for x in asked:
        assert x.shape == (12, 5)
        assert np.all(x >= lower) and np.all(x <= upper)
    if init:
        assert np.all((asked[0] >= 0.0) & (asked[0] <= 1.0))
    assert np.all(np.diff([row["best"] for row in result.history]) <= 0)


@pytest.mark.parametrize(
    ("cls", "kwargs"),
    [
        (SaDE, {"pop_size": 5}),  # DE/rand/2 needs five donors besides the target
        (SaDE, {"pop_size": 0}),
        (SaDE, {"pop_size": 30.5}),
        (SaDE, {"generations": 0}),
        (SaDE, {"generations": -3}),
        (SaDE, {"learning_period": 0}),
        (SaDE, {"sigma": -0.1}),
        (SaDE, {"cr_init": 1.2}),
        (SaDE, {"f_init": 0.0}),
        (SaDE, {"epsilon": 0.0}),
        (SaDE, {"max_evaluations": 10}),  # fewer than the initial population
        (SaDE, {"init_low": 1.0, "init_high": 0.0}),
        (DE, {"F": 0.0}),
        (DE, {"F": 2.5}),
        (DE, {"F": float("nan")}),
        (DE, {"CR": -0.1}),
        (DE, {"CR": 1.1}),
        (DE, {"pop_size": 3}),
        (DE, {"generations": 0}),
        (JDE, {"tau1": 1.5}),
        (JDE, {"tau2": -0.1}),
        (JDE, {"F_l": 0.0}),
        (JDE, {"F_u": 2.0}),
        (JDE, {"CR_init": 2.0}),
        (JDE, {"pop_size": 3}),
        (ParticleSwarm, {"inertia": 1.0}),
        (ParticleSwarm, {"v_max": 0.0}),
        (ParticleSwarm, {"c1": -1.0}),
        (SHADE, {"p_best": 0.0}),
        (SHADE, {"p_best": 1.5}),
        (SHADE, {"memory_size": 0}),
        (SHADE, {"memory_size": 2.5}),
        (SHADE, {"archive_rate": -1.0}),
        (SHADE, {"pop_size": 3}),
        (LSHADE, {"p_best": -0.1}),
        (LSHADE, {"memory_size": 0}),
        (LSHADE, {"init_pop_factor": 0.0}),
        (LSHADE, {"final_pop_size": 3}),
        (JSO, {"memory_size": 1}),  # the fixed slot and at least one that learns
        (JSO, {"p_best": 0.0}),
        (JSO, {"init_pop_factor": -1.0}),
        (SaDEQin2009, {"learning_period": 0}),
        (SaDEQin2009, {"f_mean": 0.0}),
        (SaDEQin2009, {"f_sigma": -0.3}),
        (SaDEQin2009, {"cr_sigma": float("inf")}),
        (SaDEQin2009, {"epsilon": 0.0}),
        (SaDEQin2009, {"pop_size": 5}),
    ],
)
def test_invalid_hyperparameters_raise(cls: type[Optimizer], kwargs: dict) -> None:
    with pytest.raises(ValueError) as info:
        cls(**kwargs)
    message = str(info.value)
    assert "\n" not in message
    assert next(iter(kwargs)) in message


def test_smallest_valid_populations_run() -> None:
    for cls, size in ((SaDE, 6), (DE, 4), (JDE, 4)):
        assert cls.min_pop_size() == size
        result = cls(pop_size=size, generations=10).minimize(sphere, *box(1.0, 3), seed=0)
        assert np.isfinite(result.score)


def test_init_box_outside_the_bounds_is_rejected() -> None:
    with pytest.raises(ValueError, match="initialisation box"):
        SaDE(init_low=-2.0, init_high=2.0).minimize(sphere, *box(1.0, 3), seed=0)


def test_nan_scores_lose() -> None:
    def half_nan(x: np.ndarray) -> np.ndarray:
        s = sphere(x)
        s[x[:, 0] > 0] = np.nan
        return s

    for cls in CLASSES.values():
        result = cls(generations=30).minimize(half_nan, *box(1.0, 4), seed=0)
        assert np.isfinite(result.score) and result.x[0] <= 0


# -- compiled steps -------------------------------------------------------------------------

#: The optimisers with compiled generation steps (gaitlab.optim.compiled).
COMPILED = [name for name in CLASSES if name != "pso"]


def rugged(x: np.ndarray) -> dict[str, np.ndarray]:
    """Rastrigin with NaN for some candidates and a feasibility flag: exercises resets at
    the bounds (the box is tight), lost NaN trials and the best feasible candidate."""
    score = rastrigin(x)
    score[x[:, 1] > 0.9] = np.nan
    return {"score": score, "feasible": x[:, 0] > -0.5}


@COMPILES
@pytest.mark.parametrize(
    ("name", "kwargs"), [(name, {}) for name in COMPILED] + [("shade", {"archive_rate": 0.0})]
)
def test_compiled_steps_give_bit_identical_runs(name: str, kwargs: dict) -> None:
    runs = []
    for compiled in (False, True):
        opt = CLASSES[name](generations=60, **kwargs)
        opt.compiled = compiled
        runs.append(opt.minimize(rugged, *box(1.0, 6), seed=4))
        assert (opt.steps is not None) == compiled
    numpy_run, compiled_run = runs
    # what steps_ready checks is what the run compiled
    from gaitlab.optim import compiled
    from gaitlab.optim.base import SHARED_FUNCTIONS

    for function in (*SHARED_FUNCTIONS, *opt.compiled_functions):
        assert getattr(compiled, function).signatures, function
    np.testing.assert_array_equal(numpy_run.x, compiled_run.x)
    assert numpy_run.score == compiled_run.score
    assert numpy_run.evaluations == compiled_run.evaluations
    # every record alike (repr, so that NaN equals NaN)
    assert repr(numpy_run.history) == repr(compiled_run.history)


def test_compiled_steps_are_used_when_numba_is_loaded_and_they_are_ready(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    import numba  # loaded: the default takes the compiled steps that are ready

    from gaitlab.numba_cache import add_numpy_generations, numpy_generations
    from gaitlab.optim import base, compiled

    monkeypatch.setattr(numba.config, "CACHE_DIR", str(tmp_path))  # counts from 0 here
    monkeypatch.setattr(SaDE, "steps_ready", lambda self, module: True)
    assert SaDE()._compiled_steps() is compiled
    opt = SaDE()
    opt.compiled = False
    assert opt._compiled_steps() is None
    # not ready (neither compiled here nor cached): the numpy steps, until the runs on them
    # have made the generations that pay for compiling them, or when asked for
    monkeypatch.setattr(SaDE, "steps_ready", lambda self, module: False)
    assert SaDE()._compiled_steps() is None
    opt = SaDE()
    opt.compiled = True
    assert opt._compiled_steps() is compiled
    SaDE(generations=3).minimize(sphere, *box(1.0, 4), seed=0)
    SaDE(generations=4).minimize(sphere, *box(1.0, 4), seed=1)
    assert numpy_generations() == 7
    add_numpy_generations(base.COMPILE_AFTER_GENERATIONS - 8)
    assert SaDE()._compiled_steps() is None
    add_numpy_generations(1)
    assert SaDE()._compiled_steps() is compiled
    monkeypatch.setitem(sys.modules, "numba", None)  # not loaded (nor importable)
    assert SaDE()._compiled_steps() is None
    opt = SaDE()
    opt.compiled = True  # asked for, but numba is missing: the numpy steps
    monkeypatch.delitem(sys.modules, "gaitlab.optim.compiled")
    monkeypatch.delattr(optim, "compiled")
    assert opt._compiled_steps() is None


def test_a_function_is_ready_once_compiled_here_or_in_the_cache(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    import numba
    from numba import njit

    from gaitlab.numba_cache import cached

    monkeypatch.setattr(numba.config, "CACHE_DIR", str(tmp_path))

    def twice(x: float) -> float:
        return 2.0 * x

    first = njit(cache=True)(twice)
    assert not first.signatures and not cached(first)
    assert first(1.5) == 3.0
    assert first.signatures and cached(first)
    later = njit(cache=True)(twice)  # as a later process sees it: cached, not compiled here
    assert not later.signatures and cached(later)


@COMPILES
def test_a_run_on_the_kernel_takes_the_compiled_steps(monkeypatch: pytest.MonkeyPatch) -> None:
    """The choice waits for the first evaluation, which loads the kernel (and numba)."""
    from gaitlab.components import load_robot
    from gaitlab.generators import ModifiedCPG
    from gaitlab.objective import PaperObjective

    objective = PaperObjective(load_robot(), ModifiedCPG(), dt=0.01, backend="numba")
    monkeypatch.setattr(SaDE, "steps_ready", lambda self, module: True)
    opt = SaDE(generations=2)
    opt.minimize(objective.evaluate, objective.lower, objective.upper, seed=0)
    assert opt.steps is not None


def test_compiled_helpers_match_numpy_operators() -> None:
    from gaitlab.optim import compiled

    rng = np.random.default_rng(7)
    keys = rng.random((30, 29))
    np.testing.assert_array_equal(
        compiled.smallest_keys(keys, 5),
        op.distinct_indices(np.random.default_rng(7), 30, np.arange(30), 5),
    )
    p = rng.random(4)
    u = rng.random(1000)
    np.testing.assert_array_equal(compiled.strategies(p, u), op.strategies(p, u))
    # the stable argsort: numpy's mergesort order, ties, infinities and NaNs (last) included
    for size in (0, 1, 2, 7, 8, 9, 64, 181):
        values = rng.choice([0.0, 1.0, -1.0, np.inf, -np.inf, np.nan, 0.5], size=size)
        values[::3] = rng.random(values[::3].size)
        np.testing.assert_array_equal(
            compiled.stable_argsort(values), np.argsort(values, kind="mergesort")
        )
    # the incumbents' compiled search: the numpy search's indices, NaN, inf and ties included
    for seed in range(30):
        g = np.random.default_rng(seed)
        batches = []
        for _ in range(4):
            scores = g.choice([0.0, 1.0, 2.0, np.inf, np.nan], size=9, p=[0.2, 0.2, 0.2, 0.3, 0.1])
            feasible = None if seed % 3 == 0 else g.random(9) < (0.1 if seed % 3 == 1 else 0.5)
            batches.append((g.random((9, 2)), scores, feasible))
        runs = []
        for steps in (None, compiled):
            seen = Incumbents()
            for X, scores, feasible in batches:
                np.testing.assert_array_equal(
                    seen.observe(X, scores, feasible, steps), op_nan_as_inf(scores)
                )
            runs.append(repr(vars(seen)))
        assert runs[0] == runs[1]
    # SHADE's F: Cauchy ratios of normal pairs, redrawn in rounds, alike on both paths
    outcomes = set()
    for seed in range(20):
        g = np.random.default_rng(seed)
        loc, normals = g.uniform(0.0, 0.3, 25), g.standard_normal(70 + seed)
        cap = 1.0 if seed % 2 else 0.7  # SHADE's cut, jSO's in the first 60 %
        expected = truncated_cauchy(loc, normals, cap)
        f, drawn = compiled._truncated_cauchy(loc, normals, cap)
        assert drawn == (expected is not None)
        outcomes.add(drawn)
        if drawn:
            np.testing.assert_array_equal(f, expected)
            assert np.all((f > 0) & (f <= cap))
    assert outcomes == {True, False}  # the pairs suffice, or run out and say so
    # Qin's CR: N(CRm, sigma) redrawn in rounds until in [0, 1], alike on both paths
    outcomes = set()
    for seed in range(20):
        g = np.random.default_rng(seed)
        means, normals = g.choice([0.0, 0.5, 1.0], size=25), g.standard_normal(30 + seed)
        expected, enough = bounded_normal(means, 0.3, normals)
        values, drawn = compiled.bounded_normal(means, 0.3, normals)
        assert drawn == enough
        outcomes.add(drawn)
        if drawn:
            np.testing.assert_array_equal(values, expected)
            assert np.all((values >= 0) & (values <= 1))
    assert outcomes == {True, False}
    # Optimizer.sample's uniform: Generator.uniform's numbers exactly
    opt = DE()
    opt.start(np.array([-3.0, -1.0]), np.array([2.0, 7.5]), np.random.default_rng(1))
    np.testing.assert_array_equal(
        opt.sample((50, 2)),
        np.random.default_rng(1).uniform(opt.lower, opt.upper, size=(50, 2)),
    )


HYDRA_TYPES = {int, float, bool, str}


@pytest.mark.parametrize("name", list(CLASSES))
def test_signature_is_hydra_friendly(name: str) -> None:
    cls = CLASSES[name]
    hints = typing.get_type_hints(cls.__init__)
    for param in list(inspect.signature(cls.__init__).parameters.values())[1:]:
        assert param.default is not inspect.Parameter.empty, param.name
        hint = hints[param.name]
        if isinstance(hint, types.UnionType):
            args = set(typing.get_args(hint))
            assert type(None) in args and len(args) == 2 and (args - {type(None)}) <= HYDRA_TYPES
        else:
            assert hint in HYDRA_TYPES, (param.name, hint)
    defaults = cls()
    assert defaults.pop_size == 30 and defaults.generations == 200


def test_registry_and_package_exports() -> None:
    names = optimizers.names()
    assert {"sade", "de", "jde", "sade_qin2009", "shade", "lshade", "jso"} <= set(names)
    assert optimizers.get("sade_qin2009") is SaDEQin2009
    assert optimizers.get("shade") is SHADE
    assert optimizers.get("lshade") is LSHADE
    assert optimizers.get("jso") is JSO
    assert optimizers.get("sade") is SaDE
    assert optimizers.get("de") is DE
    assert optimizers.get("jde") is JDE
    assert set(optim.__all__) >= {"Optimizer", "OptimizeResult", "SaDE", "DE", "JDE", "SHADE"}


# -- SHADE and L-SHADE --------------------------------------------------------------------


def test_shade_memory_takes_weighted_means_of_successes() -> None:
    opt = SHADE(memory_size=3)
    opt.start(*box(5.12, 6), np.random.default_rng(0))
    x = opt.ask()
    opt.tell(x, sphere(x))
    for g in range(6):
        parents, slot = opt.scores.copy(), opt.slot
        m_f, m_cr = opt.M_F.copy(), opt.M_CR.copy()
        trials = opt.ask()
        assert np.all((opt._f > 0) & (opt._f <= 1)) and np.all((opt._cr >= 0) & (opt._cr <= 1))
        scores = sphere(trials)
        opt.tell(trials, scores)
        better = scores < parents
        assert better.any(), g
        w = (parents - scores)[better] / (parents - scores)[better].sum()
        s_f, s_cr = opt._f[better], opt._cr[better]
        assert opt.M_F[slot] == pytest.approx((w * s_f**2).sum() / (w * s_f).sum(), rel=1e-12)
        assert opt.M_CR[slot] == pytest.approx((w * s_cr).sum(), rel=1e-12)
        others = np.arange(3) != slot
        assert np.array_equal(opt.M_F[others], m_f[others])
        assert np.array_equal(opt.M_CR[others], m_cr[others])
        assert opt.slot == (slot + 1) % 3
        assert len(opt.archive) <= 30


def test_shade_archive_holds_replaced_parents() -> None:
    opt = SHADE(archive_rate=1.0)
    opt.start(*box(5.12, 4), np.random.default_rng(1))
    x = opt.ask()
    opt.tell(x, sphere(x))
    parents = opt.population.copy()
    trials = opt.ask()
    scores = sphere(trials)
    better = scores < opt.scores
    opt.tell(trials, scores)
    np.testing.assert_array_equal(opt.archive, parents[better])
    for _ in range(30):
        t = opt.ask()
        opt.tell(t, sphere(t))
        assert len(opt.archive) <= 30


def test_lshade_population_shrinks_linearly_and_spends_the_budget() -> None:
    dim, budget = 5, 2000
    opt = LSHADE(init_pop_factor=10, max_evaluations=budget)
    sizes: list[int] = []
    result = opt.minimize(sphere, *box(5.12, dim), seed=0, callback=lambda r: sizes.append(r))
    populations = [int(row["population"]) for row in result.history]
    evaluations = [row["evaluations"] for row in result.history]
    assert result.evaluations == evaluations[-1] == budget
    # generation 0 is the initial population; each later generation ends with the reduction
    expected = [50] + [int(round(50 + (4 - 50) * e / budget)) for e in evaluations[1:]]
    assert populations == expected
    assert populations[-1] == 4
    assert len(opt.archive) <= round(2.6 * 4)
    assert all(a >= b for a, b in zip(populations, populations[1:], strict=False))


def test_lshade_terminal_crossover_memory() -> None:
    opt = LSHADE(memory_size=2)
    opt.start(*box(1.0, 3), np.random.default_rng(0))
    opt._update_memory(np.zeros(3), np.full(3, 0.5), np.full(3, 1 / 3))
    assert np.isnan(opt.M_CR[0]) and opt.M_F[0] == pytest.approx(0.5)
    opt._update_memory(np.array([0.2, 0.6]), np.array([0.4, 0.8]), np.array([0.5, 0.5]))
    assert opt.M_CR[1] == pytest.approx((0.04 + 0.36) / (0.2 + 0.6))  # weighted Lehmer mean
    opt._update_memory(np.array([0.9]), np.array([0.9]), np.array([1.0]))
    assert np.isnan(opt.M_CR[0])  # terminal stays terminal
    x = opt.ask()
    opt.tell(x, sphere(x))
    opt.M_CR[:] = np.nan  # every slot terminal: CR = 0, each trial takes one mutant component
    trials = opt.ask()
    assert np.all(opt._cr == 0.0)
    assert np.all((trials != opt.population).sum(axis=1) <= 1)
    opt.M_CR[:] = 0.5
    opt.ask()
    assert np.all(opt._cr > 0.0)


def test_lshade_initial_population_beyond_the_budget_is_rejected() -> None:
    with pytest.raises(ValueError, match="exceeds the budget"):
        LSHADE(init_pop_factor=18, max_evaluations=100).minimize(sphere, *box(1.0, 10), seed=0)


def test_initial_population_follows_the_budget() -> None:
    # the gait's tuned 4 D at the paper's budget, the published value at 10,000 D, between
    assert initial_population(44.0, 198.0, 6030, 11) == 44
    assert initial_population(44.0, 198.0, 1000, 11) == 44
    assert initial_population(40.0, 180.0, 100_000, 10) == 180
    assert initial_population(40.0, 180.0, 10**7, 10) == 180
    # t = log(3000 / 548.2) / log(10000 / 548.2) = 0.585: 40^0.415 180^0.585
    assert initial_population(40.0, 180.0, 30_000, 10) == 96
    sizes = {}
    for cls in (LSHADE, JSO):
        for budget in (548 * 10, 100_000):
            opt = cls(max_evaluations=budget)
            opt.start(*box(1.0, 10), np.random.default_rng(0))
            sizes[cls.__name__, budget] = len(opt.ask())
    assert sizes == {
        ("LSHADE", 5480): 40,
        ("LSHADE", 100_000): 180,
        ("JSO", 5480): 40,
        ("JSO", 100_000): round(25 * np.log(10) * np.sqrt(10)),
    }
    opt = LSHADE(init_pop_factor=18, max_evaluations=5480)  # a fixed factor ignores the budget
    opt.start(*box(1.0, 10), np.random.default_rng(0))
    assert len(opt.ask()) == 180


def test_jso_memory_keeps_its_fixed_slot_and_averages() -> None:
    opt = JSO(max_evaluations=4000)
    opt.start(*box(5.12, 5), np.random.default_rng(0))
    assert list(opt.M_F) == [0.3] * 4 + [0.9] and list(opt.M_CR) == [0.8] * 4 + [0.9]
    x = opt.ask()
    opt.tell(x, sphere(x))
    slots = []
    for _ in range(12):
        m_f, m_cr, slot = opt.M_F.copy(), opt.M_CR.copy(), opt.slot
        parents = opt.scores.copy()
        trials = opt.ask()
        scores = sphere(trials)
        better = scores < parents[: len(trials)]
        f, cr = opt._f[: len(trials)][better], opt._cr[: len(trials)][better]
        opt.tell(trials, scores)
        slots.append(slot)
        assert opt.M_F[-1] == opt.M_CR[-1] == 0.9
        if better.any():
            w = (parents[: len(trials)] - scores)[better]
            w = w / w.sum()
            lehmer = (w * f**2).sum() / (w * f).sum()
            assert opt.M_F[slot] == pytest.approx((lehmer + m_f[slot]) / 2, rel=1e-12)
            lehmer = (w * cr**2).sum() / (w * cr).sum()
            assert opt.M_CR[slot] == pytest.approx((lehmer + m_cr[slot]) / 2, rel=1e-12)
    assert set(slots) == {0, 1, 2, 3}


def test_jso_stage_rules_follow_the_budget() -> None:
    opt = JSO(max_evaluations=10_000)
    opt.start(*box(5.12, 10), np.random.default_rng(0))
    x = opt.ask()
    opt.tell(x, sphere(x))
    seen = {}
    while not opt.finished():
        progress = opt.evaluations / opt.budget
        p = opt._p_range(len(opt.population))[1]
        assert p == pytest.approx(0.25 * (1 - progress / 2))
        trials = opt.ask()
        cr, f = opt._cr, opt._f
        stage = opt._stage()
        if progress < 0.25:
            assert cr.min() >= 0.7
        elif progress < 0.5:
            assert cr.min() >= 0.6
        if progress < 0.6:
            assert f.max() <= 0.7
        seen[stage[3]] = progress
        opt.tell(trials, sphere(trials))
    assert sorted(seen) == [0.7, 0.8, 1.2]
    # the weighted mutation: x + F_w (x_pbest - x) + F (x_r1 - x~_r2)
    x, pb, r1, r2 = (np.random.default_rng(k).random((3, 2)) for k in range(4))
    f = np.array([0.5, 0.6, 0.7])
    v = op.current_to_pbest_w_1(x, pb, r1, r2, f, 0.8 * f)
    expected = x + 0.8 * f[:, None] * (pb - x) + f[:, None] * (r1 - r2)
    np.testing.assert_allclose(v, expected, rtol=1e-14)


# -- SaDE of Qin, Huang and Suganthan (2009) ------------------------------------------------


def test_qin_probabilities_fixed_during_the_first_learning_period() -> None:
    result = SaDEQin2009(learning_period=10, generations=30).minimize(rastrigin, *box(5.12), seed=0)
    p = np.array([[row[k] for k in P_KEYS] for row in result.history])
    assert np.all(p[:10] == 0.25)
    assert not np.array_equal(p[10], p[9])
    assert np.all(p > 0)
    np.testing.assert_allclose(p.sum(axis=1), 1.0, rtol=0, atol=1e-12)
    assert all(np.isnan(row.get("F1", np.nan)) for row in result.history)


def test_qin_draws_and_current_to_rand_has_no_crossover() -> None:
    opt = SaDEQin2009(cr_sigma=0.0)
    opt.start(*box(5.12, 8), np.random.default_rng(0))
    x = opt.ask()
    opt.tell(x, sphere(x))
    opt.cr_m[:] = 0.0  # binomial crossover keeps only the guaranteed component
    trials = opt.ask()
    changed = (trials != opt.population).sum(axis=1)
    s = opt._strategy
    assert np.all(changed[s < 3] <= 1)
    assert np.all(changed[s == 3] >= 7)  # current-to-rand/1 changes (almost) every component
    fs = []
    for _ in range(100):
        t = opt.ask()
        fs.append(opt._f)
        opt.tell(t, sphere(t))
        assert np.all((opt._cr >= 0) & (opt._cr <= 1))
    fs = np.concatenate(fs)  # F ~ N(0.5, 0.3), not truncated
    assert abs(fs.mean() - 0.5) < 0.03 and abs(fs.std() - 0.3) < 0.03 and fs.min() < 0


# -- best feasible --------------------------------------------------------------------------


def constrained(x: np.ndarray) -> dict[str, np.ndarray]:
    """Sphere whose unconstrained minimum (0) is infeasible: feasible only for x_0 >= 0.5."""
    return {"score": sphere(x), "feasible": x[:, 0] >= 0.5}


@pytest.mark.parametrize("name", list(CLASSES))
def test_result_is_the_best_feasible_candidate(name: str) -> None:
    seen: list[tuple[np.ndarray, np.ndarray]] = []

    def observed(x: np.ndarray) -> dict[str, np.ndarray]:
        out = constrained(x)
        seen.append((x.copy(), out["score"]))
        return out

    result = CLASSES[name](generations=40).minimize(observed, *box(1.0, 4), seed=0)
    X = np.concatenate([x for x, _ in seen])
    scores = np.concatenate([s for _, s in seen])
    ok = X[:, 0] >= 0.5
    assert result.feasible and result.x[0] >= 0.5
    assert result.score == scores[ok].min()
    assert result.best_score == scores.min() < result.score
    assert not result.best_feasible
    assert result.evaluations_to_feasible == int(np.argmax(ok)) + 1
    feasible_curve = [row["best_feasible"] for row in result.history]
    assert feasible_curve[-1] == result.score
    assert [row["best"] for row in result.history][-1] == result.best_score


def test_no_feasible_candidate_reports_the_best_one() -> None:
    result = DE(generations=5).minimize(
        lambda x: {"score": sphere(x), "feasible": np.zeros(len(x), bool)}, *box(1.0, 3), seed=0
    )
    assert not result.feasible and result.evaluations_to_feasible is None
    assert result.score == result.best_score
    np.testing.assert_array_equal(result.x, result.best_x)
    assert all(np.isnan(row["best_feasible"]) for row in result.history)


def test_unconstrained_objective_counts_as_feasible() -> None:
    result = DE(generations=5).minimize(sphere, *box(1.0, 3), seed=0)
    assert result.feasible and result.best_feasible and result.evaluations_to_feasible == 1
    np.testing.assert_array_equal(result.x, result.best_x)


def test_incumbents_keep_the_first_of_equal_scores() -> None:
    seen = Incumbents()
    seen.observe(np.eye(3), np.array([2.0, 1.0, 1.0]), np.array([False, True, True]))
    seen.observe(np.ones((2, 3)), np.array([1.0, 0.5]), np.array([True, False]))
    np.testing.assert_array_equal(seen.feasible_x, np.eye(3)[1])
    assert seen.best_score == 0.5 and not seen.best_is_feasible
    assert seen.first_feasible == 2 and seen.evaluations == 5


# -- operators ----------------------------------------------------------------------------


def test_distinct_indices() -> None:
    rng = np.random.default_rng(0)
    n = 7
    targets = np.repeat(np.arange(n), 500)
    r = op.distinct_indices(rng, n, targets, 5)
    assert r.shape == (targets.size, 5)
    assert np.all(r != targets[:, None])
    assert np.all(np.sort(r, axis=1)[:, 1:] != np.sort(r, axis=1)[:, :-1])
    assert r.min() == 0 and r.max() == n - 1
    # each column is uniform over the n - 1 candidates: 500 draws per target, ~83 each
    for k in range(5):
        counts = np.bincount(r[targets == 3, k], minlength=n)
        assert counts[3] == 0
        assert np.all(np.delete(counts, 3) > 40)
    with pytest.raises(ValueError):
        op.distinct_indices(rng, 5, np.arange(5), 5)


def test_donor_indices_are_uniform_over_the_allowed_rows() -> None:
    n, size, draws = 5, 8, 40_000
    u = np.random.default_rng(3).random((2, draws))
    rows = np.arange(draws) % n
    r1, r2 = donor_indices(u[0], u[1], rows, n, size)
    assert np.all(r1 != rows) and np.all((r2 != rows) & (r2 != r1))
    assert r1.max() == n - 1 and r2.max() == size - 1
    for k in range(n):  # each allowed value about equally often
        counts = np.bincount(r2[rows == k], minlength=size)
        allowed = np.ones(size, dtype=bool)
        allowed[k] = False
        assert counts[~allowed].sum() == 0
        assert counts[allowed].min() > 0.8 * counts[allowed].mean()


def test_binomial_crossover_takes_at_least_one_mutant_component() -> None:
    rng = np.random.default_rng(0)
    targets, mutants = np.zeros((200, 11)), np.ones((200, 11))
    none = op.binomial_crossover(rng, targets, mutants, 0.0)
    assert np.all(none.sum(axis=1) == 1)
    every = op.binomial_crossover(rng, targets, mutants, 1.0)
    assert np.all(every == 1)
    half = op.binomial_crossover(rng, targets, mutants, np.full(200, 0.5))
    assert 0.45 < half.mean() < 0.6


def test_mutation_formulas() -> None:
    pop = np.arange(6 * 2, dtype=float).reshape(6, 2) ** 1.5
    r = np.array([[1, 2, 3, 4, 5]])
    xr, x, best, f = pop[r], pop[:1], pop[5], np.array([0.3])
    p = pop
    np.testing.assert_allclose(op.rand_1(xr, f)[0], p[1] + 0.3 * (p[2] - p[3]))
    np.testing.assert_allclose(
        op.rand_2(xr, f)[0], p[1] + 0.3 * (p[2] - p[3]) + 0.3 * (p[4] - p[5])
    )
    np.testing.assert_allclose(
        op.current_to_best_2(x, best, xr, f)[0],
        p[0] + 0.3 * (best - p[0]) + 0.3 * (p[1] - p[2]) + 0.3 * (p[3] - p[4]),
    )
    np.testing.assert_allclose(
        op.current_to_rand_2(x, xr, f)[0], p[0] + 0.3 * (p[1] - p[0]) + 0.3 * (p[2] - p[3])
    )


# -- the PSO plugin -----------------------------------------------------------------------


def test_plugin_imports_only_the_public_optimizer() -> None:
    source = (PLUGIN_DIR / "gaitlab_pso" / "__init__.py").read_text()
    imported = []
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, ast.ImportFrom) and node.module and node.module.startswith("gaitlab"):
            imported += [(node.module, alias.name) for alias in node.names]
        elif isinstance(node, ast.Import):
            assert not any(a.name.startswith("gaitlab") for a in node.names)
    assert imported == [("gaitlab.optim.base", "Optimizer")]
    assert issubclass(ParticleSwarm, Optimizer)
    pyproject = (PLUGIN_DIR / "pyproject.toml").read_text()
    assert '[project.entry-points."gaitlab.optimizers"]' in pyproject
    assert 'pso = "gaitlab_pso:ParticleSwarm"' in pyproject


def test_plugin_population_holds_personal_bests() -> None:
    opt = ParticleSwarm(pop_size=10)
    opt.start(*box(5.12, 4), np.random.default_rng(0))
    x = opt.ask()
    opt.tell(x, sphere(x))
    for _ in range(20):
        before = opt.scores.copy()
        moved = opt.ask()
        opt.tell(moved, sphere(moved))
        assert np.all(opt.scores <= before)
        np.testing.assert_array_equal(opt.scores, sphere(opt.population))


def test_a_printed_result_is_a_few_lines_and_keeps_its_history() -> None:
    result = SaDE(pop_size=10, generations=50).minimize(
        lambda X: (X**2).sum(axis=1), lower=np.full(5, -1.0), upper=np.full(5, 1.0), seed=0
    )
    assert len(result.history) == 51
    text = repr(result)
    assert len(text) < 600 and "history=<51 records>" in text, len(text)
    assert f"score={result.score!r}" in text and str(result) == text


def test_a_printed_result_of_many_dimensions_stays_short() -> None:
    result = DE(pop_size=10, generations=300).minimize(
        lambda X: (X**2).sum(axis=1), lower=np.full(200, -1.0), upper=np.full(200, 1.0), seed=0
    )
    text = repr(result)
    assert len(text) < 600 and text.count("...") == 2, text
    assert text.endswith("history=<301 records>)") and "\n" not in text


def test_a_warm_start_begins_from_the_given_candidates():
    from gaitlab.optim import DE

    lower, upper = -np.ones(3), np.ones(3)
    given = np.array([[0.1, 0.2, 0.3], [0.0, 0.0, 0.0]])
    de = DE(pop_size=5, generations=1)
    de.warm_start(given, 0.01)
    de.start(lower, upper, np.random.default_rng(0))
    first = de.ask()
    np.testing.assert_array_equal(first[:2], given)
    assert np.abs(first[2:] - given[0]).max() < 0.1  # the rest: small steps around the best
    with pytest.raises(ValueError, match="finite"):
        de.warm_start(np.full((1, 3), np.nan), 0.01)


def test_cma_warm_starts_its_mean_and_step():
    cma_plugin = pytest.importorskip("gaitlab_cma")
    es = cma_plugin.CMAES(pop_size=6, generations=1)
    es.warm_start(np.array([[0.5, -0.5]]), 0.01)
    es.start(-np.ones(2), np.ones(2), np.random.default_rng(0))
    assert np.abs(es.ask() - [0.5, -0.5]).max() < 0.2
