"""Benchmark objectives (gaitlab.benchmarks) and their runs through task=optimize, -m and
task=analyze: the six standard functions and BBOB through coco-experiment."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest
from conftest import one_error_line

from gaitlab.benchmarks import BBOB, FUNCTIONS, StandardFunction
from gaitlab.optim import LSHADE


def loop_value(name: str, x: np.ndarray) -> float:
    """Each function written out term by term, one point at a time."""
    d = len(x)
    if name == "sphere":
        return sum(v * v for v in x)
    if name == "rosenbrock":
        return sum(100 * (x[i + 1] - x[i] ** 2) ** 2 + (1 - x[i]) ** 2 for i in range(d - 1))
    if name == "rastrigin":
        return 10 * d + sum(v * v - 10 * np.cos(2 * np.pi * v) for v in x)
    if name == "ackley":
        a = -20 * np.exp(-0.2 * np.sqrt(sum(v * v for v in x) / d))
        return a - np.exp(sum(np.cos(2 * np.pi * v) for v in x) / d) + 20 + np.e
    if name == "griewank":
        prod = np.prod([np.cos(x[i] / np.sqrt(i + 1)) for i in range(d)])
        return 1 + sum(v * v for v in x) / 4000 - prod
    return 418.9828872724338 * d - sum(v * np.sin(np.sqrt(abs(v))) for v in x)


@pytest.mark.parametrize("name", list(FUNCTIONS))
def test_functions_batched_match_the_formulas_and_vanish_at_the_optimum(name: str) -> None:
    problem = StandardFunction(name, dim=7)
    X = np.random.default_rng(0).uniform(problem.lower, problem.upper, (20, 7))
    out = problem.evaluate(X)
    expected = np.array([loop_value(name, x) for x in X])
    np.testing.assert_allclose(out["score"] + problem.f_opt, expected, rtol=1e-12, atol=1e-9)
    assert np.all(out["feasible"]) and np.all(out["score"] > 0)
    x_opt = np.full((1, 7), FUNCTIONS[name][3])
    assert abs(problem(x_opt)[0]) < 1e-9
    assert problem.terms == ("score", "feasible") and problem.name == name


def test_bad_benchmark_settings_raise() -> None:
    for kwargs, key in (
        ({"function": "nope"}, "function"),
        ({"dim": 0}, "dim"),
        ({"function": "rosenbrock", "dim": 1}, "dim"),
        ({"dim": 2.5}, "dim"),
    ):
        with pytest.raises(ValueError, match=key) as info:
            StandardFunction(**kwargs)
        assert "\n" not in str(info.value)
    for kwargs, key in (
        ({"function": 25}, "function"),
        ({"dim": 7}, "dim"),
        ({"instance": 0}, "instance"),
    ):
        with pytest.raises(ValueError, match=key):
            BBOB(**kwargs)


@pytest.mark.parametrize("function", [1, 8, 15, 24])
def test_bbob_error_is_cocos_value_minus_f_opt(function: int) -> None:
    problem = BBOB(function=function, dim=5, instance=2)
    assert problem.name == f"bbob_f{function}_i2"
    assert np.all(problem.lower == -5) and np.all(problem.upper == 5)
    X = np.random.default_rng(0).uniform(-5, 5, (50, 5))
    errors = problem(X)
    assert np.all(errors > 0)
    assert errors[7] == problem.problem(X[7]) - problem.f_opt


def test_bbob_f_opt_is_reached() -> None:
    """On f1 (sphere) L-SHADE converges to f_opt: the error goes to 0, never below."""
    problem = BBOB(function=1, dim=5, instance=3)
    result = LSHADE(max_evaluations=5000).minimize(problem, problem.lower, problem.upper, seed=0)
    assert 0 <= result.score < 1e-8


def test_optimisers_solve_the_functions() -> None:
    problem = StandardFunction("rastrigin", dim=5)
    result = LSHADE(max_evaluations=10_000).minimize(
        problem.evaluate, problem.lower, problem.upper, seed=0
    )
    assert result.score < 1e-8 and result.feasible


def test_optimize_task_on_a_function(tmp_path, run_cli) -> None:
    proc = run_cli(
        tmp_path,
        "objective=ackley",
        "objective.dim=4",
        "optimizer=shade",
        "optimizer.generations=100",
        "progress=false",
        "hydra.run.dir=run",
    )
    assert proc.returncode == 0, proc.stderr
    summary = pd.read_parquet(tmp_path / "run" / "summary.parquet")
    row = summary.iloc[0]
    assert (row.objective, row.generator, row.robot) == ("ackley", "none", "none")
    assert row.feasible and row.best_score == row.score and row.score < 1e-3
    assert [c for c in summary if c.startswith("x")] == ["x1", "x2", "x3", "x4"]
    assert np.isnan(row["f1"]) and np.isnan(row["dt"])
    assert not (tmp_path / "run" / "best_trajectory.parquet").exists()
    assert (tmp_path / "run" / "history.parquet").exists()


@pytest.mark.parametrize(
    ("args", "header", "last"),
    [
        (
            ("optimizer=de", "optimizer.max_evaluations=300"),
            "de on sphere, seed 0, 30 x 200, at most 300 evaluations",
            "[de/sphere/seed0] gen    9/200  evals    300/300",
        ),
        # L-SHADE's population shrinks: its generations have no fixed count
        (("optimizer=lshade",), "lshade on sphere, seed 0, 6030 evaluations", "evals   6030/6030"),
    ],
)
def test_a_benchmark_search_says_its_budget_in_its_own_words(
    tmp_path, run_cli, args, header, last
) -> None:
    proc = run_cli(tmp_path, "objective=sphere", "objective.dim=4", *args, "hydra.run.dir=run")
    assert proc.returncode == 0, proc.stderr
    lines = proc.stdout.splitlines()
    assert lines[0] == header
    progress = [line for line in lines if "] gen " in line]
    assert last in progress[-1] and all("/200" not in p for p in progress) == ("lshade" in header)
    assert "best point after" in proc.stdout and "(the error f - f_opt)" in proc.stdout
    assert "gait" not in proc.stdout and "feasible" not in proc.stdout
    assert lines[-1] == f"results in {tmp_path / 'run'}"


@pytest.mark.parametrize(
    ("args", "expected"),
    [
        (("objective=sphere", "objective.dim=0"), "dim must be an integer >= 1"),
        (("objective=bbob", "objective.function=30"), "function must be an integer in 1..24"),
        (("task=evaluate", "objective=rastrigin"), "needs a gait objective"),
    ],
)
def test_bad_benchmark_input_is_one_line(tmp_path, run_cli, args, expected) -> None:
    proc = run_cli(tmp_path, *args)
    assert expected in one_error_line(proc)
    assert not (tmp_path / "outputs").exists()


def test_bbob_sweep_through_multirun_and_analyze(tmp_path, run_cli) -> None:
    """f1-f24 in 10-D, instance 1, a small budget: one sweep, one ablation table."""
    sweep = tmp_path / "bbob"
    proc = run_cli(
        tmp_path,
        "-m",
        "objective=bbob",
        "objective.function=1-24",
        "objective.dim=10",
        "optimizer=lshade",
        "optimizer.pop_size=20",
        "optimizer.generations=19",
        "optimizer.init_pop_factor=2",
        "progress=false",
        f"hydra.sweep.dir={sweep}",
        timeout=300,
    )
    assert proc.returncode == 0, proc.stderr
    results = pd.read_parquet(sweep / "results")
    assert sorted(results["objective.function"]) == list(range(1, 25))
    assert set(results.objective) == {f"bbob_f{f}_i1" for f in range(1, 25)}
    assert (results.evaluations == 400).all() and (results.score > 0).all()
    analyze = run_cli(
        tmp_path,
        "task=analyze",
        f"analyze.sweeps=[{sweep}]",
        "analyze.by=[objective.function]",
        "analyze.baseline=[1]",
        "analyze.figures=false",
        "hydra.run.dir=analysis",
    )
    assert analyze.returncode == 0, analyze.stderr
    table = pd.read_parquet(tmp_path / "analysis" / "ablation.parquet")
    assert len(table) == 24 and (table.n_runs == 1).all() and (table.n_feasible == 1).all()
    by_function = results.set_index("objective.function").score
    medians = table.set_index("objective.function").score_median
    np.testing.assert_allclose(medians.sort_index(), by_function.sort_index())


def test_bench_pages_are_their_tables_under_their_command(tmp_path, monkeypatch) -> None:
    """``--bbob`` and ``--published-budget`` write the tables they print into
    docs/generated, headed by the command (here at a tiny budget)."""
    from gaitlab import bench

    monkeypatch.setattr(bench, "GENERATED", tmp_path)
    table = bench.bench_bbob(seeds=range(2), dim=2, budget=400, functions=range(1, 3))
    lines = table.splitlines()
    assert lines[0].startswith("BBOB f1-f2, D = 2, instance 1, 400 evaluations")
    assert lines[2].startswith("| function | jso | lshade |")
    assert [line.split(" | ")[0] for line in lines[4:]] == [
        "| f1",
        "| f2",
        "| solved (median <= 1e-08)",
    ]
    solved = lines[-1].split(" | ")[1:]
    assert all(cell.rstrip(" |").endswith("/2") for cell in solved)
    path = bench.write_generated("bbob", "python -m gaitlab.bench --bbob", table)
    assert path.read_text() == f"`python -m gaitlab.bench --bbob`\n\n{table}\n"
    defaults = bench.bench_lshade_defaults(seeds=range(1), dim=2, budget=300).splitlines()
    assert defaults[2] == "| optimizer | function | median | worst |"
    assert [row.split(" | ")[:2] for row in defaults[4:6]] == [
        ["| lshade", "sphere"], ["| lshade", "rosenbrock"]
    ]  # fmt: skip
    assert len(defaults) == 4 + 10
