"""The optimiser plug-ins under plugins/: CMA-ES (gaitlab-cma), Nevergrad (gaitlab-nevergrad)
and the PSO example (gaitlab-pso), registered through entry points only.

The README's test command installs every plugins/* package, so these import them directly.
"""

from __future__ import annotations

import ast
from pathlib import Path

import gaitlab_cma
import gaitlab_nevergrad
import gaitlab_pso
import numpy as np
import pandas as pd
import pytest
import tomllib
from conftest import one_error_line

from gaitlab.generators import ModifiedCPG
from gaitlab.objective import PaperObjective
from gaitlab.optim.base import LibraryOptimizer, Optimizer
from gaitlab.registry import optimizers

PLUGINS = Path(__file__).resolve().parents[1] / "plugins"
PACKAGES = {
    "cma": ("gaitlab-cma", gaitlab_cma, gaitlab_cma.CMAES),
    "nevergrad": ("gaitlab-nevergrad", gaitlab_nevergrad, gaitlab_nevergrad.Nevergrad),
    "pso": ("gaitlab-pso", gaitlab_pso, gaitlab_pso.ParticleSwarm),
}
QUICK = ("optimizer.generations=3", "optimizer.pop_size=8", "progress=false")


def sphere(x: np.ndarray) -> np.ndarray:
    return (x**2).sum(axis=1)


def box(half: float, dim: int) -> tuple[np.ndarray, np.ndarray]:
    return -half * np.ones(dim), half * np.ones(dim)


@pytest.mark.parametrize("name", list(PACKAGES))
def test_registered_by_entry_point_only(name: str) -> None:
    folder, module, cls = PACKAGES[name]
    project = tomllib.loads((PLUGINS / folder / "pyproject.toml").read_text())["project"]
    target = f"{module.__name__}:{cls.__name__}"
    expected = {name: target}
    if name == "cma":  # and its restart variants
        expected |= {"cma_ipop": "gaitlab_cma:CMAIPOP", "cma_bipop": "gaitlab_cma:CMABIPOP"}
    assert project["entry-points"]["gaitlab.optimizers"] == expected
    for other in expected:
        assert optimizers.get(other) is getattr(module, expected[other].split(":")[1])
    source = Path(module.__file__).read_text()
    calls = [n for n in ast.walk(ast.parse(source)) if isinstance(n, ast.Attribute)]
    assert not any(c.attr == "register" for c in calls)  # no registry decorator in the code
    assert optimizers.get(name) is cls
    entry = next(e for e in optimizers.entries() if e.name == name)
    assert "entry point gaitlab.optimizers" in entry.origin
    assert issubclass(cls, Optimizer)


def test_cma_solves_the_sphere_within_the_bounds() -> None:
    asked: list[np.ndarray] = []

    def recorded(x: np.ndarray) -> np.ndarray:
        asked.append(x.copy())
        return sphere(x - 4.5)  # the minimum lies on the edge of the box, at 4.5 of [-5, 5]

    cls = gaitlab_cma.CMAES
    assert issubclass(cls, LibraryOptimizer)
    result = cls(pop_size=10, generations=80).minimize(recorded, *box(5.0, 5), seed=0)
    assert result.evaluations == 810 and len(asked) == 81
    assert all(x.shape == (10, 5) and np.all(np.abs(x) <= 5.0) for x in asked)
    assert result.score < 1e-5  # 6.8e-8 when written
    again = cls(pop_size=10, generations=80).minimize(recorded, *box(5.0, 5), seed=0)
    assert again.score == result.score
    other = cls(pop_size=10, generations=80).minimize(recorded, *box(5.0, 5), seed=1)
    assert not np.array_equal(other.x, result.x)


def test_cma_mirror_folds_samples_into_the_box() -> None:
    lower, upper = np.array([-1.0, 0.0]), np.array([1.0, 2.0])
    X = np.array([[0.5, 1.0], [1.25, -0.5], [-3.5, 4.5], [5.0, 2.0]])
    expected = np.array([[0.5, 1.0], [0.75, 0.5], [0.5, 0.5], [1.0, 2.0]])
    np.testing.assert_allclose(gaitlab_cma.mirror(X, lower, upper), expected)


@pytest.mark.parametrize("cls", [gaitlab_cma.CMAIPOP, gaitlab_cma.CMABIPOP])
def test_cma_restarts_split_the_budget(cls: type) -> None:
    """On the sphere cma's termination criteria end a run well within the budget, so the
    run restarts: IPOP doubles lambda each time, BIPOP also runs small populations."""
    sizes: list[int] = []

    def recorded(x: np.ndarray) -> np.ndarray:
        sizes.append(len(x))
        assert np.all(np.abs(x) <= 5.0)
        return sphere(x - 1.0)

    result = cls(max_evaluations=20_000).minimize(recorded, *box(5.0, 3), seed=0)
    assert result.evaluations == sum(sizes) == 20_000  # the last batch cut to the budget
    assert result.score < 1e-12
    runs = pd.DataFrame(result.history).groupby("restart")
    assert runs.ngroups >= 4
    popsize = runs.popsize.first()
    assert (runs.popsize.nunique() == 1).all()
    assert popsize.iloc[0] == 4 + int(3 * np.log(3))  # cma's default lambda
    large = runs.large.first().astype(bool)
    assert list(popsize[large]) == [popsize.iloc[0] * 2**k for k in range(large.sum())]
    assert (~large).any() == (cls is gaitlab_cma.CMABIPOP)
    again = cls(max_evaluations=20_000).minimize(sphere, *box(5.0, 3), seed=0)
    assert (
        again.history == cls(max_evaluations=20_000).minimize(sphere, *box(5.0, 3), seed=0).history
    )


def test_cma_starts_from_x0() -> None:
    start = [0.5, -0.25, 0.9]
    asked: list[np.ndarray] = []

    def recorded(x: np.ndarray) -> np.ndarray:
        asked.append(x.copy())
        return sphere(x)

    gaitlab_cma.CMAES(x0=start, sigma=0.01, pop_size=6, generations=1).minimize(
        recorded, *box(1.0, 3), seed=0
    )
    assert 0 < np.abs(asked[0] - start).max() < 0.1  # steps of 0.01 box widths (0.02)
    with pytest.raises(ValueError, match="x0 must hold 3 numbers within the bounds"):
        gaitlab_cma.CMAES(x0=[2.0, 0.0, 0.0]).minimize(sphere, *box(1.0, 3), seed=0)


@pytest.mark.parametrize("name", ["TwoPointsDE", "PSO", "CMA"])
def test_nevergrad_asks_whole_generations(name: str) -> None:
    sizes: list[int] = []

    def recorded(x: np.ndarray) -> np.ndarray:
        sizes.append(len(x))
        assert np.all(np.abs(x) <= 5.0)
        return sphere(x)

    opt = gaitlab_nevergrad.Nevergrad(name=name, pop_size=10, generations=15)
    result = opt.minimize(recorded, *box(5.0, 4), seed=0)
    assert sizes == [10] * 16 and result.evaluations == 160
    assert result.score < float(sphere(np.full((1, 4), 2.5))[0])  # beats a random guess
    assert result.history[-1]["best"] == result.score
    again = gaitlab_nevergrad.Nevergrad(name=name, pop_size=10, generations=15)
    assert again.minimize(sphere, *box(5.0, 4), seed=0).score == result.score


@pytest.mark.parametrize(
    ("cls", "kwargs", "expected"),
    [
        (gaitlab_nevergrad.Nevergrad, {"name": "NoSuchOptimizer"}, "NGOpt"),
        (gaitlab_cma.CMAES, {"sigma": 0.0}, "sigma"),
        (gaitlab_cma.CMAES, {"sigma": -0.5}, "sigma"),
        (gaitlab_cma.CMAES, {"pop_size": 1}, "pop_size"),
        (gaitlab_cma.CMAES, {"x0": [0.0, float("nan")]}, "x0"),
        (gaitlab_cma.CMAIPOP, {"increase": 1.0}, "increase"),
        (gaitlab_cma.CMAIPOP, {"initial_pop_size": 1}, "initial_pop_size"),
    ],
)
def test_bad_hyperparameters_are_one_line(cls: type, kwargs: dict, expected: str) -> None:
    with pytest.raises(ValueError) as info:
        cls(**kwargs)
    assert "\n" not in str(info.value) and expected in str(info.value)


@pytest.mark.parametrize(
    ("args", "expected"),
    [
        (
            ("optimizer=nevergrad", "optimizer.name=Nope"),
            "optimizer.name: name 'Nope' is not a Nevergrad optimiser",
        ),
        # a plug-in's own ValueError, named by its key
        (("optimizer=pso", "optimizer.inertia=5"), "optimizer.inertia: inertia must be in [0, 1)"),
        (("optimizer=cma", "optimizer.sigma=0"), "sigma must be a number > 0"),
        # checked on the problem's box, when the search starts, and still named by its key
        (
            ("optimizer=cma", "optimizer.x0=[1,2]"),
            "optimizer.x0: x0 must hold 11 numbers within the bounds, got [1.0, 2.0]",
        ),
    ],
)
def test_cli_rejects_bad_plugin_settings(tmp_path, run_cli, args, expected) -> None:
    proc = run_cli(tmp_path, *args)
    assert expected in one_error_line(proc)
    assert not (tmp_path / "outputs").exists()


@pytest.mark.parametrize(
    "args", [("optimizer=cma",), ("optimizer=nevergrad",), ("optimizer=cma_published_start",)]
)
def test_cli_runs_the_plugins(tmp_path, run_cli, args) -> None:
    proc = run_cli(tmp_path, *args, *QUICK)
    assert proc.returncode == 0, proc.stderr
    (out,) = (tmp_path / "outputs" / "optimize").iterdir()
    summary = pd.read_parquet(out / "summary.parquet")
    assert summary.optimizer.item() == args[0].split("=")[1]
    assert summary.evaluations.item() == 32
    history = pd.read_parquet(out / "history.parquet")
    assert history.generation.tolist() == [0, 1, 2, 3]
    if args[0].endswith("published_start"):  # 32 gaits near Section 6.1's (-1163.5), not
        assert summary.best_score.item() < -900  # random ones (scores of 1e4 and more)


def test_pso_finds_a_feasible_gait(robot) -> None:
    """Seed 0 finds a feasible gait (a velocity clamp of 0.5 finds none: score 4,585)."""
    objective = PaperObjective(robot, ModifiedCPG(), dt=0.01)
    result = gaitlab_pso.ParticleSwarm().minimize(
        objective.evaluate, objective.lower, objective.upper, seed=0
    )
    assert result.feasible and result.score < -1100
