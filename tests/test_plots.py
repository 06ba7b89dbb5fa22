"""Tests of gaitlab.plots: the paper's gait figures and the optimisation figures are written
as complete PNG files, atomically (no temporary files left behind)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from gaitlab.generators.modified import ModifiedCPG
from gaitlab.objective import PaperObjective
from gaitlab.plots import gait_figures, optimization_figures
from gaitlab.plots.gait import GAIT_FIGURES, landing_indices, world_positions
from gaitlab.records import OPTIMIZER_HISTORY, trajectory_frame

PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"
GAIT_FILES = tuple(GAIT_FIGURES)


@pytest.fixture(scope="module")
def trajectory(robot) -> pd.DataFrame:
    """The paper's modified gait (Section 6.1) over one cycle, as in task=evaluate."""
    generator = ModifiedCPG()
    objective = PaperObjective(robot, generator, dt=0.01)
    X = np.array(generator.paper_params)[None, :]
    return trajectory_frame(objective.simulate(X, np.ones((1, 4))))


def synthetic_history(generations: int = 40, sade: bool = True) -> pd.DataFrame:
    rng = np.random.default_rng(0)
    g = np.arange(generations)
    best = -1160 + 2e4 * np.exp(-g / 4.0)
    rows = {
        "generation": g,
        "evaluations": 30 * (g + 1),
        "best": best,
        "mean": best + 1e5 * np.exp(-g / 6.0) + 5.0,
        "std": np.exp(-g / 6.0) * 1e4,
        "best_feasible": np.where(g >= 20, best, np.nan),
    }
    frame = pd.DataFrame(rows)
    if sade:
        p = rng.dirichlet(np.ones(4), size=generations)
        for j in range(4):
            frame[f"p{j + 1}"] = p[:, j]
            frame[f"CR{j + 1}"] = rng.uniform(0, 1, generations)
            frame[f"F{j + 1}"] = rng.uniform(0, 1, generations)
    else:
        for column in OPTIMIZER_HISTORY:
            frame[column] = np.nan
    return frame


def assert_pngs(paths: list[Path], expected: list[Path]) -> None:
    assert sorted(paths) == sorted(expected)
    for path in expected:
        assert path.is_file(), path
        data = path.read_bytes()
        assert data[:8] == PNG_SIGNATURE, path
        assert len(data) > 5_000, (path, len(data))
        assert data[-8:-4] == b"IEND", path  # complete file


def assert_no_temporaries(directory: Path) -> None:
    leftovers = [
        p.name for p in directory.iterdir() if p.name.startswith(".") or p.suffix == ".tmp"
    ]
    assert leftovers == []


def test_gait_figures(tmp_path, robot, trajectory):
    written = gait_figures(trajectory, robot, tmp_path)
    assert_pngs(written, [tmp_path / f"{name}.png" for name in GAIT_FILES])
    written = gait_figures(trajectory, robot, tmp_path, prefix="best_", safety_factor=0.01)
    assert_pngs(written, [tmp_path / f"best_{name}.png" for name in GAIT_FILES])
    assert_no_temporaries(tmp_path)
    assert len(list(tmp_path.iterdir())) == 2 * len(GAIT_FILES)


def test_world_frame_steps_forward(robot, trajectory):
    """Support switches at t2 and t5; the figure's support foot advances by one step each
    time, and the hip moves continuously (the paper's gait lands within 0.01 mm)."""
    t = trajectory["t"].to_numpy()
    landings = landing_indices(trajectory)
    np.testing.assert_allclose(t[landings], [0.7, 1.7], atol=1e-9)
    pos = world_positions(trajectory, robot)
    right, left = pos["right_sole"], pos["left_sole"]
    # Each foot stays at one place while it supports, one step (0.05 m) ahead of the other.
    on = trajectory["support"].to_numpy() == "right"
    np.testing.assert_allclose(
        right[on], np.broadcast_to(right[on][0], right[on].shape), atol=1e-12
    )
    np.testing.assert_allclose(
        left[~on & (t > 1)], np.broadcast_to([0.10, 0.0], left[~on & (t > 1)].shape), atol=1e-4
    )
    np.testing.assert_allclose(right[on][0], [0.05, 0.0], atol=1e-4)
    np.testing.assert_allclose(left[0], [0.0, 0.0], atol=1e-12)
    hip_step = np.abs(np.diff(pos["hip"], axis=0)).max()
    assert hip_step < 0.002  # m per 0.01 s sample: no jump at the support switches
    # The trunk stays upright above the hip.
    np.testing.assert_allclose(pos["trunk_top"][:, 0], pos["hip"][:, 0], atol=1e-12)


def test_optimization_figures(tmp_path):
    written = optimization_figures(synthetic_history(), tmp_path)
    assert_pngs(written, [tmp_path / "convergence.png", tmp_path / "strategy_probabilities.png"])
    # Non-SaDE runs (p1..p4 null) get the convergence plot only.
    other = tmp_path / "de"
    written = optimization_figures(synthetic_history(sade=False), other, prefix="de_")
    assert_pngs(written, [other / "de_convergence.png"])
    # A single generation still plots.
    written = optimization_figures(synthetic_history(1), tmp_path, prefix="one_")
    assert (tmp_path / "one_convergence.png").is_file()
    assert_no_temporaries(tmp_path)
    assert_no_temporaries(other)
