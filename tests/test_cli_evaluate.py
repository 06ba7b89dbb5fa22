"""``gaitlab task=evaluate`` (and ``task=list``) end to end, each run in a subprocess with its
own working directory, so that its outputs land in that directory's ``outputs/``."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from conftest import COMPILES, one_error_line

from gaitlab.generators import ModifiedCPG
from gaitlab.objective import PaperObjective

JOINTS = ("rhs", "rks", "ras", "lhs", "lks", "las")
EVALUATION_COLUMNS = [
    "generator",
    "robot",
    "dt",
    "score",
    "f1",
    "f2",
    *(f"S{k}" for k in range(1, 10)),
    "step_length",
    "max_swing_height",
    "zmp_min",
    "zmp_max",
    "feasible",
    "violation",
    "finite",
    *(f"x{k}" for k in range(1, 12)),
    "R_hs_support",
    "R_ks_support",
    "R_hs_swing",
    "R_ks_swing",
    "peak_tau_hip",
    "peak_tau_knee",
    "peak_tau_ankle",
    "energy_per_step",
    "net_work_per_step",
    "velocity_jumps",
    "max_ground_impulse",
]
TRAJECTORY_COLUMNS = [
    "t",
    *(f"{q}_{j}" for j in JOINTS for q in ("theta", "omega", "alpha")),
    "zmp_y",
    "swing_foot_y",
    "swing_foot_z",
    "trunk_vy",
    "support",
    *(f"{q}_{j}" for j in JOINTS for q in ("tau", "power")),
]
PAPER_VECTOR = "[" + ",".join(repr(v) for v in ModifiedCPG.paper_params) + "]"


def outputs(cwd: Path) -> tuple[pd.DataFrame, pd.DataFrame]:
    """evaluation.parquet and trajectory.parquet of the single run in ``cwd``."""
    runs = sorted((cwd / "outputs" / "evaluate").iterdir())
    assert len(runs) == 1, runs
    return (
        pd.read_parquet(runs[0] / "evaluation.parquet"),
        pd.read_parquet(runs[0] / "trajectory.parquet"),
    )


def succeed(run_cli, cwd: Path, *args: str):
    proc = run_cli(cwd, "task=evaluate", *args)
    assert proc.returncode == 0, proc.stderr
    assert "Traceback" not in proc.stdout + proc.stderr
    evaluation, trajectory = outputs(cwd)
    return proc, evaluation, trajectory


@pytest.fixture(scope="module")
def default_run(run_cli, tmp_path_factory):
    return succeed(run_cli, tmp_path_factory.mktemp("evaluate_default"))


@pytest.fixture(scope="module")
def fine_run(run_cli, tmp_path_factory):
    return succeed(run_cli, tmp_path_factory.mktemp("evaluate_fine"), "dt=0.001")


def check_run(run, dt: float) -> None:
    proc, evaluation, trajectory = run
    assert list(evaluation.columns) == EVALUATION_COLUMNS
    assert len(evaluation) == 1
    row = evaluation.iloc[0]
    assert row["generator"] == "modified" and row["robot"] == "kondo_khr3hv"
    assert row["dt"] == dt
    assert row["score"] == pytest.approx(-1163.5, abs=2.0)
    assert row["step_length"] == pytest.approx(0.050, abs=0.001)
    assert bool(row["feasible"])
    np.testing.assert_array_equal(
        row[[f"x{k}" for k in range(1, 12)]].to_numpy(float), ModifiedCPG.paper_params
    )
    np.testing.assert_array_equal(
        row[["R_hs_support", "R_ks_support", "R_hs_swing", "R_ks_swing"]].to_numpy(float),
        [1.0, 1.0, 1.0, 1.0],
    )
    # the printed table carries the score
    match = re.search(r"^\s*score\s+(\S+)", proc.stdout, re.MULTILINE)
    assert match, proc.stdout
    assert float(match[1]) == pytest.approx(row["score"], abs=0.01)

    n = int(round(2.0 / dt))
    assert list(trajectory.columns) == TRAJECTORY_COLUMNS
    assert len(trajectory) == n
    np.testing.assert_allclose(trajectory["t"], dt * np.arange(n), atol=1e-12)
    assert set(trajectory["support"]) == {"right", "left"}
    # one step each: right support (t2, t5], left support the rest
    counts = trajectory["support"].value_counts()
    assert counts["right"] == counts["left"] == n // 2
    assert np.isfinite(trajectory.drop(columns="support").to_numpy(float)).all()
    assert trajectory["zmp_y"].abs().max() <= 0.061


def test_evaluate_defaults(default_run):
    check_run(default_run, 0.01)


@COMPILES
def test_evaluate_fine_grid(fine_run, default_run):
    check_run(fine_run, 0.001)
    coarse, fine = default_run[1].iloc[0], fine_run[1].iloc[0]
    # landing terms are evaluated at the landing instant: independent of dt
    for key in ("step_length", "f2", "S6", "S9"):
        assert fine[key] == pytest.approx(coarse[key], rel=1e-9, abs=1e-12)


def test_evaluate_original(run_cli, tmp_path, default_run):
    _, evaluation, trajectory = succeed(run_cli, tmp_path, "generator=original")
    row = evaluation.iloc[0]
    assert row["generator"] == "original"
    assert row["step_length"] == pytest.approx(0.050, abs=0.002)
    assert row["f1"] > default_run[1].iloc[0]["f1"]
    assert len(trajectory) == 200


def test_explicit_paper_vector_equals_default(run_cli, tmp_path, default_run):
    _, evaluation, trajectory = succeed(run_cli, tmp_path, f"params={PAPER_VECTOR}", "R=[1,1,1,1]")
    pd.testing.assert_frame_equal(evaluation, default_run[1])
    pd.testing.assert_frame_equal(trajectory, default_run[2])


BAD_INPUTS = {
    "params_length": (["params=[0.1,0.2,0.3]"], ["params", "3"]),
    "params_not_a_number": (["params=" + PAPER_VECTOR.replace("0.0619", "abc")], ["params", "abc"]),
    "params_nan": (["params=" + PAPER_VECTOR.replace("0.0619", "nan")], ["params", "nan"]),
    "unknown_generator": (["generator=nosuchgen"], ["generator", "nosuchgen", "modified"]),
    "unknown_robot": (["robot=nosuchrobot"], ["robot", "nosuchrobot", "kondo_khr3hv"]),
    "negative_dt": (["dt=-0.01"], ["dt", "-0.01"]),
    "R_length": (["R=[1,1,1]"], ["R ", "3"]),
}


@pytest.mark.parametrize("case", list(BAD_INPUTS))
def test_bad_input_is_one_line_error(run_cli, tmp_path, case):
    args, words = BAD_INPUTS[case]
    proc = run_cli(tmp_path, "task=evaluate", *args)
    assert proc.returncode != 0
    assert "Traceback" not in proc.stdout + proc.stderr
    lines = proc.stderr.splitlines()
    assert len(lines) == 1, proc.stderr
    assert lines[0].startswith("gaitlab: error:"), lines[0]
    for word in words:
        assert word in lines[0], (word, lines[0])
    out = tmp_path / "outputs"
    assert not out.exists() or not [p for p in out.rglob("*") if p.is_file()], sorted(
        out.rglob("*")
    )


def test_list(run_cli, tmp_path):
    proc = run_cli(tmp_path, "task=list")
    assert proc.returncode == 0, proc.stderr
    for name in ("sade", "de", "jde", "modified", "original", "fis", "lookup", "kondo_khr3hv"):
        assert re.search(rf"(?<![\w-]){name}(?![\w-])", proc.stdout), name
    assert not (tmp_path / "outputs").exists()


# -- daily use -----------------------------------------------------------------------------

TABLE4_4CM = "R=[0.8391,0.9419,0.7923,0.9714]"


def test_table4_row_is_judged_against_its_own_step(run_cli, tmp_path):
    """A Table 4 row is a 4 cm step with Table 3's 0.009 m band, feasible with no overrides;
    step_length= sets both explicitly, and then the 4 cm row misses a 3 cm target."""
    for sub in ("row", "explicit", "a", "b"):
        (tmp_path / sub).mkdir()
    proc, evaluation, _ = succeed(run_cli, tmp_path / "row", TABLE4_4CM)
    row = evaluation.iloc[0]
    assert bool(row["feasible"]) and row["S6"] < 1e-4 and row["S7"] == 0
    assert row["step_length"] == pytest.approx(0.04, abs=1e-4)
    assert "judged against a 0.04 m step and swing height in [0.009, 0.02] m" in proc.stdout
    assert "Table 4 row for 4 cm" in proc.stdout
    assert re.search(r"^results in .*outputs/evaluate/", proc.stdout, re.MULTILINE)
    proc, evaluation, _ = succeed(run_cli, tmp_path / "explicit", TABLE4_4CM, "step_length=0.03")
    assert not bool(evaluation.iloc[0]["feasible"])
    assert evaluation.iloc[0]["S6"] == pytest.approx(0.01, abs=1e-4)
    assert "0.03 m step" in proc.stdout and "(step_length=0.03 m)" in proc.stdout


def fake_result(
    path: Path,
    seed: int,
    generator: str = "modified",
    X=None,
    score: float | None = None,
    feasible: bool | None = None,
    optimizer: str = "sade",
) -> Path:
    """A one-row results file holding a gait (as optimize writes it, the columns needed)."""
    X = ModifiedCPG.paper_params if X is None else X
    row = {"optimizer": optimizer, "generator": generator, "seed": seed}
    if score is not None:
        row |= {"score": score, "feasible": feasible}
    row |= {f"x{k + 1}": float(v) for k, v in enumerate(X)}
    path.parent.mkdir(parents=True, exist_ok=True)
    pd.DataFrame([row]).to_parquet(path, index=False)
    return path


def test_source_summary_and_sweep(run_cli, tmp_path, default_run):
    for sub in ("a", "b"):
        (tmp_path / sub).mkdir()
    summary = fake_result(tmp_path / "run" / "summary.parquet", 0)
    _, evaluation, _ = succeed(run_cli, tmp_path / "a", f"source={summary.parent}")
    pd.testing.assert_frame_equal(evaluation, default_run[1])
    sweep = tmp_path / "sweep"
    fake_result(sweep / "results" / "sade-modified-seed0-a.parquet", 0, X=np.zeros(11))
    fake_result(sweep / "results" / "sade-modified-seed1-b.parquet", 1)
    proc, evaluation, _ = succeed(run_cli, tmp_path / "b", f"source={sweep}", "seed=1")
    pd.testing.assert_frame_equal(evaluation, default_run[1])
    assert "job seed=1, generator=modified, optimizer=sade" in proc.stdout


def scored_sweep(sweep: Path, feasible_best: bool = True) -> None:
    """Three jobs: the lowest score infeasible, the paper's gait the best feasible one."""
    near = np.array(ModifiedCPG.paper_params) * 0.9
    fake_result(sweep / "results" / "de-modified-seed0-a.parquet", 0, X=near, score=-2000.0,
                feasible=False, optimizer="de")  # fmt: skip
    fake_result(sweep / "results" / "sade-modified-seed0-b.parquet", 0, score=-1100.0,
                feasible=feasible_best)  # fmt: skip
    fake_result(sweep / "results" / "sade-modified-seed1-c.parquet", 1, X=near, score=-900.0,
                feasible=feasible_best)  # fmt: skip


def test_pick_best_evaluates_the_best_feasible_gait_of_a_sweep(run_cli, tmp_path, default_run):
    sweep = tmp_path / "sweep"
    scored_sweep(sweep)
    (tmp_path / "a").mkdir()
    proc, evaluation, _ = succeed(run_cli, tmp_path / "a", f"source={sweep}", "pick=best")
    pd.testing.assert_frame_equal(evaluation, default_run[1])
    assert (
        f"from {sweep}, its best feasible job of generator modified: sade-modified-seed0-b "
        "(sade, seed 0, score -1100)"
    ) in proc.stdout


SOURCE_ERRORS = {
    "missing": (["source=nowhere"], ["source", "nowhere", "no such file"]),
    "seed": (["source=SWEEP", "seed=7"], ["no job with seed=7", "sade/modified/seed 1"]),
    "generator": (["source=SWEEP", "seed=1", "generator=original"], ["generator=original"]),
    "params": (["source=SWEEP", f"params={PAPER_VECTOR}"], ["params and source"]),
    "step_length": ([TABLE4_4CM, "step_length=0.2"], ["step_length=0.2", "Table 3"]),
    "pick_value": (["source=SWEEP", "pick=worst"], ["pick = 'worst'; allowed: null or best"]),
    "pick_without_source": (["pick=best"], ["pick=best", "source is null"]),
    "pick_of_a_file": (
        ["source=SWEEP/results/sade-modified-seed1-b.parquet", "pick=best"],
        ["is not a sweep directory", "allowed: pick=null, or source=<sweep dir>"],
    ),
    "pick_no_feasible": (
        ["source=SCORED", "pick=best"],
        ["none of the 3 jobs of generator modified found a feasible gait", "de/modified/seed 0"],
    ),
    "pick_other_generator": (
        ["source=SCORED", "pick=best", "generator=original"],
        ["no job of generator original; the sweep's generators: modified"],
    ),
    "not_a_run_dir": (["source=."], ["neither a run directory", "nor a sweep directory"]),
}


@pytest.mark.parametrize("case", list(SOURCE_ERRORS))
def test_source_and_step_errors(run_cli, tmp_path, case):
    fake_result(tmp_path / "sweep" / "results" / "sade-modified-seed1-b.parquet", 1)
    scored_sweep(tmp_path / "scored", feasible_best=False)
    args, words = SOURCE_ERRORS[case]
    args = [
        a.replace("SWEEP", str(tmp_path / "sweep")).replace("SCORED", str(tmp_path / "scored"))
        for a in args
    ]
    proc = run_cli(tmp_path, "task=evaluate", *args)
    assert proc.returncode == 2
    lines = proc.stderr.splitlines()
    assert len(lines) == 1 and lines[0].startswith("gaitlab: error:"), proc.stderr
    for word in words:
        assert word in lines[0], (word, lines[0])
    assert not (tmp_path / "outputs").exists()


def test_params_under_optimize_is_an_error(run_cli, tmp_path):
    proc = run_cli(tmp_path, "params=[1,2,3]")
    assert proc.returncode == 2
    assert proc.stderr.startswith("gaitlab: error: params is set but the optimize task")
    assert not (tmp_path / "outputs").exists()


def test_conflicting_mapper_is_an_error(run_cli, tmp_path):
    from gaitlab.mappers import PAPER_TABLE4, FuzzyMapper

    saved = FuzzyMapper().fit(PAPER_TABLE4.step_lengths, PAPER_TABLE4.R).save(tmp_path / "m.json")
    proc = run_cli(tmp_path, "task=walk", f"walk.mapper_file={saved}", "mapper=lookup")
    assert proc.returncode == 2
    assert "holds a fis mapper but mapper=lookup" in proc.stderr, proc.stderr
    assert not (tmp_path / "outputs").exists()


@pytest.mark.parametrize(
    ("field", "value"),
    [("consequents_", 1e308), ("sigma", 1e-320), ("consequents_", 1e300)],
    ids=["huge", "tiny", "beyond R's range"],
)
def test_a_mapper_file_whose_predictions_are_no_r_factors_is_an_error(
    run_cli, tmp_path, field, value
):
    """A handed mapper.json of valid shape whose numbers make its predictions infinite or
    NaN or outside R's range [0, 2]: one line before anything runs (a traceback of the
    walk, or R factors of 1e300 in walk_steps.parquet, before)."""
    import json

    from gaitlab.mappers import PAPER_TABLE4, FuzzyMapper

    saved = FuzzyMapper().fit(PAPER_TABLE4.step_lengths, PAPER_TABLE4.R).save(tmp_path / "m.json")
    state = json.loads(saved.read_text())
    section = "fitted" if field.endswith("_") else "params"
    state[section][field] = np.full(np.shape(state[section][field]), value).tolist()
    saved.write_text(json.dumps(state))
    proc = run_cli(tmp_path, "task=walk", f"walk.mapper_file={saved}", "mapper=fis")
    line = one_error_line(proc)
    assert "predicts R factors" in line and "allowed: R factors in [0, 2]" in line, line
    assert not (tmp_path / "outputs").exists()


def test_mapper_file_mode_matches_other_outputs(tmp_path):
    import os
    import stat

    from gaitlab.io import write_parquet
    from gaitlab.mappers import PAPER_TABLE4, FuzzyMapper

    old = os.umask(0o022)
    try:
        saved = (
            FuzzyMapper().fit(PAPER_TABLE4.step_lengths, PAPER_TABLE4.R).save(tmp_path / "m.json")
        )
        table = write_parquet(pd.DataFrame({"a": [1]}), tmp_path / "t.parquet")
    finally:
        os.umask(old)
    assert stat.S_IMODE(saved.stat().st_mode) == 0o644
    assert stat.S_IMODE(table.stat().st_mode) == 0o644


def test_no_negative_zeros_in_printed_tables():
    from gaitlab.records import TERM_COLUMNS
    from gaitlab.tasks.common import format_number, format_terms
    from gaitlab.tasks.walk import format_steps

    row = {key: -0.0 for key in TERM_COLUMNS} | {"feasible": True, "zmp_min": -1e-7}
    negative_zero = re.compile(r"(?<![\de])-0(\.0+)?(?![.\de])")
    assert not negative_zero.search(format_terms(row)) and "-1e-07" in format_terms(row)
    assert format_number(-1e-9, "+6.3f") == "+0.000" and format_number(-0.0011, ".3f") == "-0.001"
    steps = pd.DataFrame(
        [
            {
                "step": 0,
                "support": "left",
                "commanded_step": 0.0,
                "achieved_step": -1e-12,
                "step_error": -1e-9,
                "max_swing_height": 0.0,
                "swing_height_lower": 0.0,
                "min_clearance": -2e-8,
                "zmp_min": -1e-6,
                "zmp_max": -0.0,
                "premature_landing": False,
            }
        ]
    )
    assert not negative_zero.search(format_steps(steps)), format_steps(steps)


def test_torque_objective_records_and_prints_its_terms(run_cli, tmp_path, robot, paper_modified):
    """objective=paper_torque's score adds up from what it prints and records."""
    args = ("objective=paper_torque", "objective.torque_limit=0.3", "objective.energy_weight=2")
    search = run_cli(tmp_path, *args, "optimizer.generations=3", "hydra.run.dir=search")
    assert search.returncode == 0, search.stderr
    summary = pd.read_parquet(tmp_path / "search" / "summary.parquet").iloc[0]
    evaluated = run_cli(tmp_path, "task=evaluate", *args, "hydra.run.dir=evaluate")
    assert evaluated.returncode == 0, evaluated.stderr
    row = pd.read_parquet(tmp_path / "evaluate" / "evaluation.parquet").iloc[0]
    for terms, printed in ((summary, search.stderr + search.stdout), (row, evaluated.stdout)):
        for key in ("S_tau", "peak_tau_knee", "energy_per_step"):
            assert key in terms.index and f"  {key} " in printed, key
    # the paper's gait needs 0.40 N m at the ankle: S_tau sums the excess over 0.3 N m, and
    # the score is the paper's plus 10,000 S_tau plus the energy's weight times the energy
    excess = sum(max(row[f"peak_tau_{k}"] - 0.3, 0) for k in ("hip", "knee", "ankle"))
    assert row["S_tau"] == pytest.approx(excess) and row["S_tau"] > 0
    paper = PaperObjective(robot, ModifiedCPG(), dt=0.01).evaluate(paper_modified[None, :])
    added = 10_000 * row["S_tau"] + 2 * row["energy_per_step"]
    assert row["score"] == pytest.approx(paper["score"][0] + added)


def test_a_mapper_out_of_range_names_the_first_step_it_fails(run_cli, tmp_path) -> None:
    """The message shows the R factors of the first step whose prediction leaves [0, 2],
    not the first rows, which may be in range."""
    from gaitlab.mappers import PAPER_TABLE4, FuzzyMapper

    mapper = FuzzyMapper().fit(PAPER_TABLE4.step_lengths, PAPER_TABLE4.R)
    consequents = mapper.consequents_.copy()
    consequents[0, 4, :] = 50.0  # the longest steps' rule: in range at 0 and 0.01 m only
    mapper.consequents_ = consequents
    saved = mapper.save(tmp_path / "m.json")
    steps = "walk.steps=[0.0,0.01,0.03]"
    line = one_error_line(run_cli(tmp_path, "task=walk", f"walk.mapper_file={saved}", steps))
    assert "for walk.steps[2] = 0.03 m; allowed: R factors in [0, 2]" in line, line
