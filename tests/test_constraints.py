"""Tests of the shared constraint handling (``optimizer.constraints``) and the feasible-side
polish (``optimizer.polish``) on a tiny constrained problem.

``bounded``: minimise (x - 0.3)^2 summed over three components subject to x_0 >= 0.5, with a
weak penalty (0.2 times the violation) in the score, so that, as for the gait, the best
penalised score lies outside the feasible set (x_0 = 0.4, score 0.03) while the constrained
optimum is on its boundary (x_0 = 0.5, score 0.04).
"""

from __future__ import annotations

import hashlib

import numpy as np
import pytest
from conftest import one_error_line

import gaitlab.optim  # noqa: F401 - registers the built-in optimisers
from gaitlab.optim.base import (
    CONSTRAINT_RULES,
    EPSILON_POWER,
    EPSILON_UNTIL,
    ConstraintKeys,
)
from gaitlab.registry import optimizers

LOWER, UPPER = np.full(3, -1.0), np.full(3, 1.0)
#: The optimisers of the DE family, the PSO plug-in and the CMA-ES plug-ins.
NAMES = ["de", "jde", "sade", "sade_qin2009", "shade", "lshade", "jso", "pso", "cma", "cma_bipop"]


def bounded(X: np.ndarray) -> dict[str, np.ndarray]:
    """The tiny constrained problem of the module docstring."""
    violation = np.maximum(0.5 - X[:, 0], 0.0)
    return {
        "score": ((X - 0.3) ** 2).sum(axis=1) + 0.2 * violation,
        "feasible": violation == 0,
        "violation": violation,
    }


def digest(name: str, **options: object) -> str:
    """A run's reported and best candidates and its history's means, hashed."""
    opt = optimizers.get(name)(pop_size=10, generations=20, **options)
    r = opt.minimize(bounded, LOWER, UPPER, seed=1)
    means = [row["mean"] for row in r.history]
    return hashlib.sha256(np.concatenate([r.x, r.best_x, means]).tobytes()).hexdigest()[:16]


#: ``digest`` of each default run, as the code before the constraint options gave it.
BEFORE = {
    "de": "06d2aa9f10fbc2e5",
    "jde": "1ecb36a1541ed4db",
    "sade": "f85dc3cf6f3c7ad5",
    "sade_qin2009": "e17b35f49f447910",
    "shade": "705991bba7f0664c",
    "lshade": "8dcee252874a7fe1",
    "jso": "0e9c8c181ccc80bf",
    "pso": "f575df9aca9ab64c",
    "cma": "501ffd5766d6d189",
    "cma_bipop": "36873426d393a970",
}


@pytest.mark.parametrize("name", NAMES)
def test_the_default_runs_are_bit_identical_to_the_penalty_runs_before(name: str) -> None:
    assert digest(name) == BEFORE[name]
    assert digest(name, constraints="penalty", polish=0.0) == BEFORE[name]


def test_feasibility_rules_order_feasible_first_then_violation() -> None:
    keys = ConstraintKeys("feasibility", budget=100)
    scores = np.array([5.0, -1.0, -2.0, np.inf])
    feasible = np.array([True, False, False, False])
    violation = np.array([0.0, 0.3, 0.1, 0.0])
    got = keys(scores, feasible, violation, evaluations=0)
    # the feasible candidate (worst score) beats both infeasible ones, the lesser violation
    # wins among them, and a failed evaluation stays the worst
    assert got[0] == 5.0 and got[0] < got[2] < got[1] < got[3] == np.inf
    # without a violation measure, an infeasible candidate counts 1
    assert keys(scores[:2], feasible[:2], None, 0)[1] == 5.0 + 1.0


def test_keys_kept_from_earlier_batches_move_with_the_ceiling() -> None:
    """A DE population keeps its keys between generations: when the ceiling (the worst
    feasible score so far) moves, a kept infeasible key must stay above every feasible one
    and keep its order by violation against the new batch's."""
    keys = ConstraintKeys("feasibility", budget=100)
    kept = keys(np.array([50.0, 60.0]), np.array([False, False]), np.array([0.2, 0.4]), 0)
    assert np.array_equal(kept, [0.2, 0.4])  # no feasible candidate yet: by violation
    batch = keys(np.array([900.0, 70.0]), np.array([True, False]), np.array([0.0, 0.3]), 2, kept)
    assert batch[0] == 900.0 and np.all(kept > batch[0])
    assert kept[0] < batch[1] < kept[1]
    later = keys(np.array([1000.0]), np.array([True]), np.array([0.0]), 4, kept)
    assert np.all(kept > later[0]) and kept[0] == pytest.approx(1000.2)


def test_penalty_keys_are_the_scores_themselves() -> None:
    scores = np.array([1.0, 2.0])
    assert ConstraintKeys("penalty", 10)(scores, np.array([True, False]), None, 0) is scores


def test_epsilon_compares_small_violations_by_score_until_the_schedule_ends() -> None:
    keys = ConstraintKeys("epsilon", budget=100)
    violation = np.array([0.0, 0.1, 0.2, 0.4, 0.8])
    scores = np.array([4.0, 3.0, 2.0, 1.0, 0.0])
    first = keys(scores, violation == 0, violation, evaluations=0)
    # epsilon(0): the violation a fifth of the way through the sorted initial population
    assert keys.epsilon0 == 0.1 and np.array_equal(first[:2], scores[:2])
    assert first[2] > first[0]
    half = EPSILON_UNTIL * 100 / 2
    assert keys.epsilon(half) == pytest.approx(0.1 * 0.5**EPSILON_POWER)
    assert keys.epsilon(EPSILON_UNTIL * 100) == 0.0
    late = keys(scores, violation == 0, violation, evaluations=int(EPSILON_UNTIL * 100))
    assert late[1] > late[0]  # epsilon = 0: the feasibility rules


@pytest.mark.parametrize("name", ["shade", "lshade", "jso", "de"])
def test_feasibility_rules_end_on_the_feasible_side(name: str) -> None:
    """Under the penalty the best-scoring candidate is infeasible; under the feasibility
    rules the final population is feasible and its best is near the constrained optimum."""
    penalty = optimizers.get(name)(pop_size=20, generations=60)
    rules = optimizers.get(name)(pop_size=20, generations=60, constraints="feasibility")
    by_penalty = penalty.minimize(bounded, LOWER, UPPER, seed=0)
    by_rules = rules.minimize(bounded, LOWER, UPPER, seed=0)
    assert not by_penalty.best_feasible and by_penalty.best_x[0] < 0.45
    assert bounded(rules.population)["feasible"].all()
    assert by_rules.feasible and by_rules.score < 0.04 + 1e-3


@pytest.mark.parametrize("name", NAMES)
@pytest.mark.parametrize("rule", CONSTRAINT_RULES)
def test_polish_is_inside_the_budget_and_never_worsens_the_feasible_best(
    name: str, rule: str
) -> None:
    calls = []

    def counted(X: np.ndarray) -> dict[str, np.ndarray]:
        calls.append(len(X))
        return bounded(X)

    opt = optimizers.get(name)(pop_size=10, generations=20, constraints=rule, polish=0.3)
    result = opt.minimize(counted, LOWER, UPPER, seed=2)
    budget = opt.evaluation_budget()
    assert sum(calls) == result.evaluations == budget
    search = budget - int(0.3 * budget)
    # the optimiser stopped before the polish's share; the polish spent the rest
    before = [row for row in result.history if row["evaluations"] <= search][-1]
    assert result.history[-1]["evaluations"] > before["evaluations"]
    assert result.feasible and result.score <= before["best_feasible"]
    assert np.all((result.x >= LOWER) & (result.x <= UPPER))


def test_polish_moves_only_to_better_feasible_candidates() -> None:
    opt = optimizers.get("shade")(pop_size=10, generations=10, polish=0.4)
    result = opt.minimize(bounded, LOWER, UPPER, seed=0)
    polish = [row for row in result.history if row["generation"] > opt.generation]
    assert polish and np.all(np.diff([row["best_feasible"] for row in polish]) <= 0)
    assert bounded(result.x[None])["feasible"][0]


@pytest.mark.parametrize(
    ("options", "key"),
    [({"constraints": "lagrange"}, "constraints"), ({"polish": 0.5}, "polish")],
)
@pytest.mark.parametrize("name", NAMES)
def test_bad_values_are_refused_in_one_line(name: str, options: dict, key: str) -> None:
    with pytest.raises(ValueError) as info:
        optimizers.get(name)(**options)
    assert "\n" not in str(info.value) and str(info.value).startswith(key)


@pytest.mark.parametrize(
    ("args", "expected"),
    [
        (
            ("optimizer=jso", "optimizer.constraints=lagrange"),
            "optimizer.constraints = 'lagrange'; allowed: penalty, feasibility, epsilon",
        ),
        (
            ("optimizer=cma", "optimizer.polish=0.7"),
            "optimizer.polish = 0.7; allowed: a finite number in [0, 0.5) of the budget",
        ),
    ],
)
def test_cli_refuses_bad_values_in_one_line(tmp_path, run_cli, args, expected) -> None:
    proc = run_cli(tmp_path, *args)
    assert one_error_line(proc) == f"gaitlab: error: {expected}"
    assert not (tmp_path / "outputs").exists()


def sphere(X: np.ndarray) -> np.ndarray:
    return (X**2).sum(axis=1)


@pytest.mark.parametrize("name", ["de", "jde", "sade", "sade_qin2009", "shade", "lshade", "jso"])
def test_restart_when_the_spread_collapses_keeps_the_best_and_the_budget(name: str) -> None:
    opt = optimizers.get(name)(pop_size=10, generations=150, restart_spread=1e-3)
    result = opt.minimize(sphere, LOWER, UPPER, seed=0)
    restarts = [row["restarts"] for row in result.history]
    assert opt.restarts > 0 and restarts[-1] == opt.restarts and restarts[0] == 0
    # the run after a restart goes on from the best candidate, which it keeps
    first = restarts.index(1.0)
    assert result.history[first]["std"] > 100 * result.history[first - 1]["std"]
    assert result.score <= result.history[first - 1]["best"]
    assert result.evaluations <= opt.evaluation_budget()
    without = optimizers.get(name)(pop_size=10, generations=150).minimize(sphere, LOWER, UPPER)
    assert "restarts" not in without.history[-1]


@pytest.mark.parametrize("name", ["shade", "jso"])
def test_restarts_are_bit_identical_on_the_compiled_and_numpy_steps(name: str) -> None:
    runs = []
    for compiled in (True, False):
        opt = optimizers.get(name)(pop_size=10, generations=120, restart_spread=1e-3)
        opt.compiled = compiled
        runs.append(opt.minimize(sphere, LOWER, UPPER, seed=4))
    assert runs[0].history == runs[1].history and np.array_equal(runs[0].x, runs[1].x)


@pytest.mark.parametrize("value", [0.0, 2.0, "wide"])
def test_bad_restart_spreads_are_refused_in_one_line(value: object) -> None:
    with pytest.raises(ValueError) as info:
        optimizers.get("lshade")(restart_spread=value)
    assert "\n" not in str(info.value) and str(info.value).startswith("restart_spread")
