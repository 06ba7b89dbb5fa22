"""``gaitlab task=evaluate`` (and ``task=list``) end to end, each run in a subprocess with its
own working directory, so that its outputs land in that directory's ``outputs/``."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from gaitlab.generators import ModifiedCPG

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
    "finite",
    *(f"x{k}" for k in range(1, 12)),
    "R_hs_support",
    "R_ks_support",
    "R_hs_swing",
    "R_ks_swing",
]
TRAJECTORY_COLUMNS = [
    "t",
    *(f"{q}_{j}" for j in JOINTS for q in ("theta", "omega", "alpha")),
    "zmp_y",
    "swing_foot_y",
    "swing_foot_z",
    "trunk_vy",
    "support",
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
