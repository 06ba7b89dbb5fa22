"""Step-length adjustment (Section 5): transitions, the R search, walks and their CLI tasks."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from hydra import compose, initialize_config_dir
from hydra.core.global_hydra import GlobalHydra
from omegaconf import OmegaConf

from gaitlab.generators import ModifiedCPG
from gaitlab.mappers import PAPER_TABLE4, FuzzyMapper, load_mapper
from gaitlab.objective import PaperObjective
from gaitlab.records import R_COLUMNS
from gaitlab.transitions import smooth_steps
from gaitlab.walking import (
    RFactorProblem,
    premature_landing,
    simulate_walk,
    step_objective_settings,
    swing_height_lower,
    walk_profile,
)

TOL_STEP = 1e-3  # 1 mm
FIG28 = [0.0, 0.05, 0.041, 0.033, 0.025, 0.017, 0.0]  # walk.steps' default
TRAJECTORY_COLUMNS = (
    ["t"]
    + [
        f"{k}_{j}"
        for j in ("rhs", "rks", "ras", "lhs", "lks", "las")
        for k in ("theta", "omega", "alpha")
    ]
    + ["zmp_y", "swing_foot_y", "swing_foot_z", "trunk_vy", "support"]
)


@pytest.fixture(scope="module")
def generator() -> ModifiedCPG:
    return ModifiedCPG()


@pytest.fixture(scope="module")
def X(generator) -> np.ndarray:
    return np.array(generator.paper_params)


@pytest.fixture(scope="module")
def paper_fis() -> FuzzyMapper:
    return FuzzyMapper().fit(PAPER_TABLE4.step_lengths, PAPER_TABLE4.R)


@pytest.fixture(scope="module")
def step_lengths_run(run_cli, tmp_path_factory) -> Path:
    """task=step_lengths through the CLI at the paper's budget (SaDE, 30 x 200 per length)."""
    cwd = tmp_path_factory.mktemp("step_lengths")
    proc = run_cli(cwd, "task=step_lengths", "hydra.run.dir=run")
    assert proc.returncode == 0, proc.stderr
    assert "paper Table 4" in proc.stdout
    return cwd / "run"


# -- Table 3 and the quintic ------------------------------------------------------------------


def test_table3_interpolation():
    steps = np.array([0.01, 0.02, 0.03, 0.04, 0.05, 0.025, 0.041])
    np.testing.assert_allclose(swing_height_lower(steps), 0.005 + 0.1 * steps, atol=1e-15)
    assert swing_height_lower(0.0) == 0.0  # standing row: no swing, no bound
    assert swing_height_lower(0.005) == pytest.approx(0.003)
    with pytest.raises(ValueError, match="outside Table 3"):
        swing_height_lower(0.06)
    assert step_objective_settings(0.03) == {
        "desired_step_length": 0.03,
        "swing_height_lower": pytest.approx(0.008),
    }


def test_quintic_transition_is_c2_at_both_ends_and_takes_0_4_s(generator):
    assert generator.transition == 0.4
    t0, duration, r0, r1 = 1.7, generator.transition, 0.3, 0.9
    t = np.array(
        [t0 - 1e-3, t0, t0 + 1e-3, t0 + duration - 1e-3, t0 + duration, t0 + duration + 1e-3]
    )
    value, d1, d2 = smooth_steps(t, np.array([t0]), np.array([[r0, r1]]), duration)
    np.testing.assert_allclose(value[0, [0, 1]], r0)
    np.testing.assert_allclose(value[0, [4, 5]], r1)
    # First and second derivatives vanish at both ends, from both sides (C2 joins).
    np.testing.assert_allclose(d1[0, [0, 1, 4, 5]], 0.0, atol=1e-12)
    np.testing.assert_allclose(d2[0, [0, 1, 4, 5]], 0.0, atol=1e-12)
    # Near the ends the derivatives go to zero continuously (d2 ~ 60 s (R1 - R0) / T^2).
    assert abs(d2[0, 2]) < 60 * 1e-3 / duration * abs(r1 - r0) / duration**2 * 1.01
    assert abs(d2[0, 3]) < 60 * 1e-3 / duration * abs(r1 - r0) / duration**2 * 1.01
    # Strictly inside, the value has not yet arrived: the move takes the whole 0.4 s.
    assert r0 < value[0, 2] < value[0, 3] < r1
    # Closed-form derivatives match finite differences inside the transition.
    tt = np.linspace(t0 + 0.01, t0 + duration - 0.01, 50)
    h = 1e-4
    v, v1, v2 = smooth_steps(tt, np.array([t0]), np.array([[r0, r1]]), duration)
    vp, vp1, _ = smooth_steps(tt + h, np.array([t0]), np.array([[r0, r1]]), duration)
    vm, vm1, _ = smooth_steps(tt - h, np.array([t0]), np.array([[r0, r1]]), duration)
    np.testing.assert_allclose(v1, (vp - vm) / (2 * h), rtol=1e-6, atol=1e-6)
    np.testing.assert_allclose(v2, (vp1 - vm1) / (2 * h), rtol=1e-6, atol=1e-5)


def test_walk_R_moves_at_each_landing_for_0_4_s(generator):
    t = 0.01 * np.arange(371)
    rows = np.array([[0, 0, 0, 0], [1, 1, 1, 1], [0.8, 0.9, 0.7, 0.95], [0.5, 0.6, 0.1, 0.7]])
    R = walk_profile(generator, t, rows).value[:, 0]  # right hip, right knee, left hip, left knee
    at = {round(x, 2): k for k, x in enumerate(t)}
    # Step 2 (left support) starts at t5 = 1.7 s: the left hip goes to R_hs_support = 0.8,
    # the right (swing) hip to R_hs_swing = 0.7, arriving exactly 0.4 s later.
    assert R[2, at[1.7]] == pytest.approx(1.0) and R[2, at[2.1]] == pytest.approx(0.8)
    assert R[0, at[2.1]] == pytest.approx(0.7) and R[1, at[2.1]] == pytest.approx(0.95)
    assert 0.8 < R[2, at[2.09]] < 0.81
    # Step 3 (right support) from 2.7 s: right knee to R_ks_support, left knee to R_ks_swing.
    assert R[1, at[3.1]] == pytest.approx(0.6) and R[3, at[3.1]] == pytest.approx(0.7)


# -- the R search and the steady gait -----------------------------------------------------------


def test_batched_targets_equal_one_objective_per_step(robot, generator, X):
    """PaperObjective.evaluate's per-candidate S6 / S7 targets (used by task=mappers)."""
    L, R = PAPER_TABLE4.step_lengths, PAPER_TABLE4.R
    base = PaperObjective(robot, generator)
    batched = base.evaluate(
        np.tile(X, (6, 1)), R, desired_step_length=L, swing_height_lower=swing_height_lower(L)
    )
    for i, step in enumerate(L):
        objective = PaperObjective(robot, generator, **step_objective_settings(step))
        problem = RFactorProblem(objective, X)
        one = problem.evaluate(R[i])
        for key, value in one.items():
            assert value[0] == pytest.approx(batched[key][i], rel=1e-12, abs=1e-12), key
        assert problem(R[i][None, :])[0] == pytest.approx(batched["score"][i])


def test_paper_table4_lands_within_1mm_in_our_model(robot, generator, X):
    objective = PaperObjective(robot, generator)
    terms = objective.evaluate(
        np.tile(X, (6, 1)),
        PAPER_TABLE4.R,
        desired_step_length=PAPER_TABLE4.step_lengths,
        swing_height_lower=swing_height_lower(PAPER_TABLE4.step_lengths),
    )
    err = np.abs(terms["step_length"] - PAPER_TABLE4.step_lengths)
    assert err.max() < 5e-5  # the paper's rows land within 0.05 mm here
    assert terms["feasible"].all()


def test_constant_walk_is_the_steady_gait(robot, generator, X):
    R = PAPER_TABLE4.R[2]
    walk = simulate_walk(robot, generator, X, [0.03] * 3, np.tile(R, (3, 1)), 0.01)
    sim = PaperObjective(robot, generator).simulate(X[None], R[None], t=walk.t)
    # Compare where the steady profile is defined and past its first transition (0.1 s).
    k = (walk.t > 0.1 + 1e-9) & (walk.t < generator.period)
    np.testing.assert_allclose(walk.theta[:, k], sim.trajectories.theta[:, 0, k], atol=1e-12)
    np.testing.assert_allclose(walk.zmp_y[k], sim.kinematics.zmp_y[0, k], atol=1e-12)
    np.testing.assert_allclose(walk.swing_z[k], sim.kinematics.swing_z[0, k], atol=1e-12)
    assert walk.achieved_steps[1:] == pytest.approx([0.03, 0.03], abs=5e-5)
    # World positions accumulate one achieved step per landing.
    assert walk.support_world_y[-1] == pytest.approx(walk.achieved_steps[:2].sum())


def test_premature_landing_definition():
    y = np.linspace(-0.04, 0.04, 9)
    clean = np.array([1e-4, 3e-3, 6e-3, 8e-3, 7e-3, 5e-3, 3e-3, 1e-3, 2e-4])
    assert premature_landing(clean, y, 0.0, 0.04) == (False, True)
    dip = clean.copy()
    dip[0] = -5e-4  # sinks into the ground before lifting off
    assert premature_landing(dip, y, 0.0, 0.04) == (True, True)
    early = clean.copy()
    early[5:] = [1e-3, 0.0, -1e-4, -1e-4]  # down 2 cm short of the landing spot
    assert premature_landing(early, y, 0.0, 0.04) == (True, True)
    # Landing 0.1 mm below the ground: the last sample, within 0.1 mm of the spot, is the
    # landing error (S9), not a premature landing.
    late = clean.copy()
    late[-1] = -5e-5
    y_late = y.copy()
    y_late[-1] = 0.0399
    assert premature_landing(late, y_late, 0.0, 0.04) == (False, True)
    # A foot that never lifts (R all 0) on the ground is no premature landing.
    assert premature_landing(np.zeros(9), np.zeros(9), 0.0, 0.0) == (False, False)


# -- task=step_lengths ----------------------------------------------------------------------------


#: The tests of one task=step_lengths run share a pytest-xdist worker, which runs it once.
STEP_LENGTHS_RUN = pytest.mark.xdist_group("step_lengths_run")


@STEP_LENGTHS_RUN
def test_step_lengths_cli_finds_table4(step_lengths_run, robot, generator):
    table = pd.read_parquet(step_lengths_run / "step_lengths.parquet")
    assert table["desired_step_length"].tolist() == [0.05, 0.04, 0.03, 0.02, 0.01, 0.0]
    for column in (
        "desired_step_length",
        *R_COLUMNS,
        "step_length",
        "max_swing_height",
        "swing_height_lower",
        "score",
        "feasible",
        "searched",
        "x1",
        "x11",
    ):
        assert column in table, column
    fixed = table[~table["searched"]]
    np.testing.assert_array_equal(fixed[list(R_COLUMNS)].to_numpy(), [[1.0] * 4, [0.0] * 4])
    searched = table[table["searched"]]
    assert len(searched) == 4 and searched["feasible"].all()
    R = searched[list(R_COLUMNS)].to_numpy()
    assert ((R >= 0) & (R <= 1)).all()
    assert (searched["step_length"] - searched["desired_step_length"]).abs().max() <= TOL_STEP
    lower = swing_height_lower(searched["desired_step_length"].to_numpy())
    np.testing.assert_allclose(searched["swing_height_lower"], lower)
    assert (searched["max_swing_height"] >= lower).all()
    assert (searched["max_swing_height"] <= 0.02).all()
    # No premature landing in the steady gait of each row (full steps 1 and 2 of a walk).
    X = searched[[f"x{k}" for k in range(1, 12)]].to_numpy()[0]
    for step, row in zip(searched["desired_step_length"], R, strict=True):
        walk = simulate_walk(robot, generator, X, [step] * 3, np.tile(row, (3, 1)), 0.001)
        assert not any(s.premature_landing for s in walk.steps[1:]), step
        assert walk.achieved_steps[1:] == pytest.approx([step, step], abs=TOL_STEP)
    assert (step_lengths_run / "r_factors.png").stat().st_size > 5_000


@STEP_LENGTHS_RUN
def test_saved_mapper_reproduces_the_searched_table(step_lengths_run):
    table = pd.read_parquet(step_lengths_run / "step_lengths.parquet")
    mapper = load_mapper(step_lengths_run / "mapper.json")
    assert mapper.name == "fis"
    np.testing.assert_allclose(
        mapper.predict(table["desired_step_length"].to_numpy()),
        table[list(R_COLUMNS)].to_numpy(),
        atol=1e-6,
        rtol=0,
    )


# -- walks --------------------------------------------------------------------------------------


def _check_fig28(walk) -> None:
    for record in walk.steps[2:6]:  # 0.041, 0.033, 0.025, 0.017
        assert abs(record.error) <= TOL_STEP, (record.commanded, record.error)
        assert not record.premature_landing, record.commanded
        assert record.min_clearance > 0, record.commanded


def test_fis_on_paper_table4_walks_fig28(robot, generator, X, paper_fis):
    walk = simulate_walk(robot, generator, X, FIG28, paper_fis, 0.01)
    assert [r.commanded for r in walk.steps] == FIG28
    _check_fig28(walk)
    assert walk.max_abs_zmp < 0.061


@STEP_LENGTHS_RUN
def test_fis_on_gaitlab_table_walks_fig28(robot, generator, X, step_lengths_run):
    mapper = load_mapper(step_lengths_run / "mapper.json")
    _check_fig28(simulate_walk(robot, generator, X, FIG28, mapper, 0.01))


def test_step_change_from_rest_keeps_zmp_in_support_polygon(robot, generator, X, paper_fis):
    """Fig 27: 0 -> 5 cm in one step (the largest change) keeps ZMP_y within +-0.061 m."""
    peaks = []
    for L in (0.01, 0.02, 0.03, 0.04, 0.05):
        walk = simulate_walk(robot, generator, X, [0.0, L, L], paper_fis, 0.01)
        assert walk.achieved_steps[1] == pytest.approx(L, abs=TOL_STEP)
        peaks.append(walk.max_abs_zmp)
    assert max(peaks) == peaks[-1] < 0.061
    assert peaks[0] < peaks[-1]


def test_walk_cli_writes_parquet_and_figures(run_cli, tmp_path):
    proc = run_cli(tmp_path, "task=walk", "hydra.run.dir=run")
    assert proc.returncode == 0, proc.stderr
    assert "fitted on the paper's Table 4" in proc.stdout
    out = tmp_path / "run"
    walk = pd.read_parquet(out / "walk.parquet")
    for column in (*TRAJECTORY_COLUMNS, "step", "commanded_step", "achieved_step"):
        assert column in walk, column
    assert walk["step"].max() == len(FIG28) - 1
    assert walk.groupby("step")["commanded_step"].first().tolist() == FIG28
    steps = pd.read_parquet(out / "walk_steps.parquet")
    assert (steps["step_error"].abs() <= TOL_STEP).all()
    for name in ("walk_steps.png", "walk_swing_height.png", "walk_zmp.png", "zmp_step_changes.png"):
        assert (out / name).stat().st_size > 5_000, name
    gif = (out / "walk.gif").read_bytes()
    assert gif[:6] in (b"GIF87a", b"GIF89a") and len(gif) <= 2_000_000
    assert not list(out.glob(".*.tmp"))


# -- bad input --------------------------------------------------------------------------------


def _assert_clean_failure(proc, tmp_path: Path, needle: str) -> None:
    assert proc.returncode != 0
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1, proc.stderr
    assert lines[0].startswith("gaitlab: error:"), lines[0]
    assert needle in lines[0], lines[0]
    assert "Traceback" not in proc.stderr + proc.stdout
    assert not (tmp_path / "outputs").exists() and not (tmp_path / "run").exists()


def test_bad_input_fails_cleanly(run_cli, tmp_path):
    corrupt = tmp_path / "corrupt.json"
    corrupt.write_text("{not json")
    no_columns = tmp_path / "summary.parquet"
    pd.DataFrame({"generator": ["modified"], "x1": [0.1]}).to_parquet(no_columns)
    cases = [
        (["task=walk", "walk.steps=[0.0,0.06]"], "outside the mapper's range"),
        (["task=walk", "walk.steps=[]"], "walk.steps is empty"),
        (["task=walk", f"walk.mapper_file={tmp_path / 'missing.json'}"], "no such file"),
        (["task=walk", f"walk.mapper_file={corrupt}"], "invalid JSON"),
        (["task=step_lengths", f"step_lengths.base={no_columns}"], "x2"),
        # task=evaluate's keys would otherwise be ignored and the paper's gait walked
        (["task=walk", f"source={no_columns}"], "allowed: walk.base, or source with task=eval"),
        (["task=walk", "step_length=0.03"], "step_length is set but task=walk does not read"),
    ]
    for args, needle in cases:
        proc = run_cli(tmp_path, *args, "hydra.run.dir=run")
        _assert_clean_failure(proc, tmp_path, needle)


# -- task=mappers (through the Python API until the config section is wired) ----------------------


def _mappers_config(tmp_path: Path):
    from gaitlab.config import config_dir, register_configs
    from gaitlab.schema import MappersConfig

    register_configs()
    GlobalHydra.instance().clear()
    with initialize_config_dir(config_dir=str(config_dir()), version_base="1.3"):
        cfg = compose(config_name="config", overrides=["task=mappers"])
    if "mappers" not in cfg:
        OmegaConf.set_struct(cfg, False)
        cfg.mappers = OmegaConf.structured(MappersConfig)
    return cfg


def test_mappers_task_compares_fis_and_lookup(tmp_path):
    from gaitlab.tasks import mappers as task

    cfg = _mappers_config(tmp_path)
    written = task.run(task.prepare(cfg), tmp_path)
    assert {p.name for p in written} == {"mappers.parquet", "mappers.md", "mappers.png"}
    frame = pd.read_parquet(tmp_path / "mappers.parquet")
    assert set(frame["mapper"]) == {"fis", "lookup"}
    assert len(frame) == 2 * 51
    assert frame["step_error"].abs().max() <= TOL_STEP
    # Training points are reproduced, so every mapper is feasible there.
    on_table = frame[np.isin(np.round(frame["commanded_step"], 6), PAPER_TABLE4.step_lengths)]
    assert on_table["feasible"].all()
    assert "## Summary" in (tmp_path / "mappers.md").read_text()


@pytest.mark.parametrize("dt", [0.01, 0.001])
def test_fig28_walk_starts_and_stops_cleanly(robot, generator, X, paper_fis, dt):
    """From rest and back to rest with no premature landing at any step, first and last too."""
    walk = simulate_walk(robot, generator, X, FIG28, paper_fis, dt)
    assert not [s.step for s in walk.steps if s.premature_landing]
    assert walk.steps[1].min_clearance >= -1e-9 and walk.steps[-1].min_clearance >= -1e-9
    for record in walk.steps[1:-1]:
        assert abs(record.error) <= TOL_STEP
    assert walk.steps[-1].achieved == pytest.approx(0.0, abs=1e-9)
    # Without the start/stop timing every joint moves at once and both ends fail (the
    # behaviour before StartStop).
    plain = simulate_walk(robot, generator, X, FIG28, paper_fis, dt, start_stop=None)
    assert plain.steps[1].premature_landing and plain.steps[-1].premature_landing
