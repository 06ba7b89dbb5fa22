"""task=analyze and gaitlab.analysis: hand-computed statistics on a synthetic sweep, failed
runs counted, the CLI end to end on a real tiny sweep, and one-line errors on bad input."""

from __future__ import annotations

import math
import os
import re
import shutil
from pathlib import Path

import numpy as np
import pandas as pd
import pyarrow as pa
import pyarrow.dataset as ds
import pyarrow.parquet as pq
import pytest
from omegaconf import OmegaConf
from scipy import stats

from gaitlab.analysis import (
    a12_lower_better,
    comparisons,
    gap_to_best_known,
    group_statistics,
    holm,
    resolve_baseline,
    step_quantiles,
    wilson_interval,
)
from gaitlab.best_known import BEST_KNOWN
from gaitlab.errors import UserError
from gaitlab.io import union_tables
from gaitlab.layout import config_hash
from gaitlab.sweepdata import AnalysisInputError, check_by, check_pooling, load_sweeps
from gaitlab.tasks import analyze

BY = ["optimizer", "generator"]
OPTIMIZERS = ("de", "jde", "sade")
ABLATION_FILES = ("ablation.parquet", "ablation.csv", "ablation.md")

# -- a synthetic sweep in the layout task=optimize writes ---------------------------------
#
# de/modified (the baseline: first in sorted order): 10 runs, scores 1..10, 7 feasible,
#     f1 = 0.01 k, f2 = 0.02, wall_s = k, first feasible gait after 100, 200, ..., 700
#     evaluations for the 7 feasible runs (null for the others).
# jde/modified: 10 completed runs scoring -20..-11 (all better than every baseline run), all
#     feasible, plus 2 failed jobs: one killed (a job directory with .hydra/ only) and one
#     that raised (a job directory and its failed/*.json: one run, not two).
# sade/modified: 10 completed runs with the baseline's scores (5 feasible), plus 1 failed
#     job known only from its failed/*.json.


def _result_row(
    optimizer: str,
    seed: int,
    score: float,
    feasible: bool,
    f1: float,
    wall: float,
    to_feasible: int | None,
) -> dict:
    row = {
        "optimizer": optimizer,
        "generator": "modified",
        "robot": "kondo_khr3hv",
        "seed": seed,
        "status": "complete",
        "dt": 0.01,
        "pop_size": 10,
        "config_hash": f"{seed:08x}{OPTIMIZERS.index(optimizer):08x}",
        "score": float(score),
        "f1": f1,
        "f2": 0.02,
        **{f"S{k}": 0.0 for k in range(1, 10)},
        "step_length": 0.05,
        "max_swing_height": 0.015,
        "zmp_min": -0.03,
        "zmp_max": 0.03,
        "feasible": feasible,
        "evaluations": 40,
        "generations": 3,
        "wall_s": wall,
        "evaluations_to_feasible": to_feasible,
        **{f"x{k}": 0.0 for k in range(1, 12)},
    }
    return row


def _key(row: dict) -> str:
    return f"{row['optimizer']}-{row['generator']}-seed{row['seed']}-{row['config_hash']}"


def _write_run(sweep: Path, row: dict) -> None:
    key = _key(row)
    (sweep / "results").mkdir(parents=True, exist_ok=True)
    (sweep / "history").mkdir(parents=True, exist_ok=True)
    pd.DataFrame([row]).to_parquet(sweep / "results" / f"{key}.parquet", index=False)
    g = np.arange(4)
    sade = row["optimizer"] == "sade"
    history = pd.DataFrame(
        {
            "generation": g,
            "evaluations": 10 * (g + 1),
            "best": row["score"] + 10.0 * (3 - g),
            "mean": row["score"] + 20.0 * (3 - g),
            "std": 1.0,
            "best_feasible": np.nan,
            **{
                f"{k}{j}": (0.25 if sade and k == "p" else np.nan)
                for k in ("p", "CR", "F")
                for j in range(1, 5)
            },
            "optimizer": row["optimizer"],
            "generator": row["generator"],
            "seed": row["seed"],
            "config_hash": row["config_hash"],
        }
    )
    history.to_parquet(sweep / "history" / f"{key}.parquet", index=False)


def _write_job_dir(sweep: Path, number: int, optimizer: str, seed: int) -> str:
    """A launched job's .hydra/ files (no summary): returns its key as optimize names it."""
    hydra_dir = sweep / str(number) / ".hydra"
    hydra_dir.mkdir(parents=True)
    config = {
        "task": "optimize",
        "seed": seed,
        "dt": 0.01,
        "params": None,
        "plots": False,
        "progress": False,
        "progress_every": 10,
        "robot": {"name": "kondo_khr3hv"},
        "generator": {"_target_": "gaitlab.generators.ModifiedCPG"},
        "optimizer": {"_target_": f"gaitlab.optim.{optimizer}", "pop_size": 10, "generations": 3},
    }
    OmegaConf.save(OmegaConf.create(config), hydra_dir / "config.yaml")
    OmegaConf.save(
        OmegaConf.create(
            {
                "hydra": {
                    "runtime": {
                        "choices": {
                            "optimizer": optimizer,
                            "generator": "modified",
                            "robot": "kondo_khr3hv",
                        }
                    }
                }
            }
        ),
        hydra_dir / "hydra.yaml",
    )
    overrides = [
        f"optimizer={optimizer}",
        "generator=modified",
        f"seed={seed}",
        "optimizer.generations=3",
        "progress=false",
    ]
    OmegaConf.save(OmegaConf.create(overrides), hydra_dir / "overrides.yaml")
    digest = config_hash(OmegaConf.load(hydra_dir / "config.yaml"))
    return f"{optimizer}-modified-seed{seed}-{digest}"


def make_synthetic_sweep(sweep: Path) -> Path:
    for k in range(1, 11):
        _write_run(
            sweep, _result_row("de", k, k, k <= 7, 0.01 * k, float(k), 100 * k if k <= 7 else None)
        )
        _write_run(sweep, _result_row("jde", k, -21 + k, True, 0.03, 1.0, 50))
        _write_run(
            sweep, _result_row("sade", k, k, k % 2 == 0, 0.02, 2.0, 60 if k % 2 == 0 else None)
        )
    _write_job_dir(sweep, 30, "jde", 11)  # killed: no summary, no failed/*.json
    raised = _write_job_dir(sweep, 31, "jde", 12)
    (sweep / "failed").mkdir()
    (sweep / "failed" / f"{raised}.json").write_text(
        '{"status": "failed", "error": "RuntimeError: boom"}'
    )
    (sweep / "failed" / "sade-modified-seed13-00000000deadbeef.json").write_text(
        '{"status": "failed", "error": "MemoryError: "}'
    )
    return sweep


@pytest.fixture(scope="module")
def synthetic(tmp_path_factory) -> Path:
    return make_synthetic_sweep(tmp_path_factory.mktemp("synthetic") / "sweep")


def _group(table: pd.DataFrame, optimizer: str) -> pd.Series:
    return table.set_index("optimizer").loc[optimizer]


# -- statistics ----------------------------------------------------------------------------


def test_group_statistics_by_hand(synthetic):
    table = group_statistics(load_sweeps([synthetic]).runs, BY)
    assert list(table["optimizer"]) == ["de", "jde", "sade"]
    de = _group(table, "de")
    assert (de.n_runs, de.n_failed, de.n_feasible) == (10, 0, 7)
    assert de.feasible_rate == pytest.approx(0.7)
    # Wilson 95 % interval for 7/10: (0.3968, 0.8922); scipy's binomtest agrees.
    assert (de.feasible_ci_low, de.feasible_ci_high) == pytest.approx((0.3968, 0.8922), abs=1e-4)
    ci = stats.binomtest(7, 10).proportion_ci(0.95, method="wilson")
    assert (de.feasible_ci_low, de.feasible_ci_high) == pytest.approx((ci.low, ci.high))
    # scores 1..10: median 5.5; linear quartiles 1 + 0.25*9 = 3.25 and 1 + 0.75*9 = 7.75
    assert (de.score_median, de.score_q1, de.score_q3, de.score_iqr) == pytest.approx(
        (5.5, 3.25, 7.75, 4.5)
    )
    assert de.f1_median == pytest.approx(0.055)
    assert de.f2_median == pytest.approx(0.02)
    assert de.evals_to_feasible_median == pytest.approx(400.0)  # median of 100..700
    assert de.n_found_feasible == 7
    assert de.wall_s_median == pytest.approx(5.5)
    jde = _group(table, "jde")  # 10 completed (all feasible) + 1 killed + 1 raised
    assert (jde.n_runs, jde.n_failed, jde.n_feasible) == (12, 2, 10)
    assert jde.feasible_rate == pytest.approx(10 / 12)
    assert jde.score_median == pytest.approx(-15.5)
    sade = _group(table, "sade")  # 10 completed (5 feasible) + 1 known from failed/ only
    assert (sade.n_runs, sade.n_failed, sade.n_feasible) == (11, 1, 5)
    assert sade.feasible_rate == pytest.approx(5 / 11)
    assert (sade.feasible_ci_low, sade.feasible_ci_high) == pytest.approx(wilson_interval(5, 11))


def test_comparisons_significant_and_not(synthetic):
    runs = load_sweeps([synthetic]).runs
    comp = comparisons(runs, BY).set_index("optimizer")
    assert list(comp.index) == ["jde", "sade"]
    assert set(comp["baseline"]) == {"de / modified"}
    jde, sade = comp.loc["jde"], comp.loc["sade"]
    # 10 vs 10 with no overlap: exact two-sided p = 2 / C(20, 10); Holm over 2 tests: x2
    assert jde.p == pytest.approx(2 / math.comb(20, 10))
    assert jde.p_holm == pytest.approx(2 * jde.p)
    assert jde.p_holm < 0.01
    assert jde.A12 == 1.0  # every jde run scores lower (better) than every baseline run
    assert (jde.n, jde.n_baseline) == (10, 10)  # failed runs have no score
    assert jde.median_difference == pytest.approx(-21.0)
    assert sade.p > 0.5 and sade.p_holm > 0.5  # identical distributions
    assert sade.A12 == 0.5


def test_explicit_baseline(synthetic):
    runs = load_sweeps([synthetic]).runs
    assert resolve_baseline(runs, BY, ["sade", "modified"]) == ("sade", "modified")
    comp = comparisons(runs, BY, ["jde", "modified"]).set_index("optimizer")
    assert comp.loc["de"].A12 == 0.0  # the baseline (jde) always wins
    with pytest.raises(AnalysisInputError, match="matches no group; available: "):
        resolve_baseline(runs, BY, ["pso", "modified"])
    with pytest.raises(AnalysisInputError, match="one value per column"):
        resolve_baseline(runs, BY, ["de"])


def test_holm_and_a12_by_hand():
    # sorted 0.005, 0.01, 0.03, 0.04 -> x4, x3, x2, x1 = 0.02, 0.03, 0.06, 0.04 -> monotone
    adjusted = holm([0.01, 0.04, 0.03, 0.005])
    assert adjusted == pytest.approx([0.03, 0.06, 0.06, 0.02])
    with_nan = holm([0.02, np.nan, 0.5])
    assert with_nan[0] == pytest.approx(0.04) and np.isnan(with_nan[1])
    assert with_nan[2] == pytest.approx(0.5)
    assert holm([0.6, 0.7]) == pytest.approx([1.0, 1.0])  # capped at 1
    # pairs (1,2) (1,3) (2,3) lower, (2,2) a tie: (3 + 0.5) / 4
    assert a12_lower_better(np.array([1.0, 2.0]), np.array([2.0, 3.0])) == 0.875


def test_step_quantiles_across_runs():
    grid, (low, med, high) = step_quantiles(
        [(np.array([10, 20]), np.array([5.0, 1.0])), (np.array([10, 30]), np.array([3.0, 2.0]))],
        (0.0, 0.5, 1.0),
    )
    assert grid.tolist() == [10, 20, 30]
    assert med.tolist() == [4.0, 2.0, 1.5]  # the value of each run's last point at or before x
    assert low.tolist() == [3.0, 1.0, 1.0] and high.tolist() == [5.0, 3.0, 2.0]


def test_failed_jobs_are_failed_runs(synthetic):
    data = load_sweeps([synthetic])
    failed = data.failed.set_index("seed").sort_index()
    assert list(failed.index) == [11, 12, 13]
    assert list(failed["status"]) == ["incomplete", "failed", "failed"]
    assert list(failed["optimizer"]) == ["jde", "jde", "sade"]  # from .hydra / the file name
    assert (failed["generator"] == "modified").all()
    assert not failed["feasible"].any() and failed["score"].isna().all()
    assert failed.loc[11, "job"] == "30" and failed.loc[12, "job"] == "31"
    assert failed.loc[12, "error"] == "RuntimeError: boom"
    assert failed.loc[11, "optimizer.generations"] == 3  # an overridden value, recovered
    assert len(data.runs) == 33 and data.runs["key"].is_unique


def test_task_writes_tables_and_figures(synthetic, tmp_path, caplog):
    cfg = OmegaConf.create(
        {"analyze": {"sweeps": [str(synthetic)], "by": BY, "baseline": None, "figures": True}}
    )
    caplog.set_level("INFO")
    written = analyze.run(analyze.prepare(cfg), tmp_path)
    names = {p.name for p in written}
    assert set(ABLATION_FILES) <= names
    assert {
        "convergence.png",
        "strategy_probabilities.png",
        "score_f1_boxes.png",
        "ecdf_evaluations_to_feasible.png",
    } <= names
    table = pd.read_parquet(tmp_path / "ablation.parquet")
    assert pd.read_csv(tmp_path / "ablation.csv").shape == table.shape == (3, table.shape[1])
    assert table["is_baseline"].tolist() == [True, False, False]
    text = (tmp_path / "ablation.md").read_text()
    assert "| de *" in text and "7/10 (70%)" in text and "[0.40, 0.89]" in text
    # scores and their quartiles to five digits: near -1200 they read -1191.4, -1190.0
    assert "10/12 (83%)" in text and "4.500 [3.2500, 7.7500]" in text
    assert "## Best score against the baseline (de / modified)" in text
    assert text in caplog.text


def test_input_errors_in_process(synthetic, tmp_path):
    with pytest.raises(AnalysisInputError, match="does not exist"):
        load_sweeps([tmp_path / "missing"])
    (tmp_path / "empty").mkdir()
    with pytest.raises(AnalysisInputError, match="holds no sweep results"):
        load_sweeps([tmp_path / "empty"])
    broken = tmp_path / "broken"
    shutil.copytree(synthetic, broken)
    victim = sorted((broken / "results").glob("*.parquet"))[0]
    victim.write_bytes(victim.read_bytes()[: victim.stat().st_size // 2])
    with pytest.raises(AnalysisInputError, match=f"cannot read {victim}"):
        load_sweeps([broken])
    pd.read_parquet(sorted((synthetic / "results").glob("*.parquet"))[0]).drop(
        columns=["score", "f1"]
    ).to_parquet(victim, index=False)
    with pytest.raises(AnalysisInputError, match=f"{victim} lacks required columns score, f1"):
        load_sweeps([broken])
    cfg = OmegaConf.create(
        {
            "analyze": {
                "sweeps": [str(synthetic)],
                "by": ["optimiser"],
                "baseline": None,
                "figures": False,
            }
        }
    )
    with pytest.raises(
        ValueError,
        match="unknown analyze.by column 'optimiser'; available: optimizer, generator, robot, seed",
    ):
        analyze.prepare(cfg)


def test_markdown_numbers():
    assert [analyze.fmt(v) for v in (983.7291, -1180.28, 0.0123456, 14.7251, 0.0, 1234567.0)] == [
        "983.7",
        "-1180",
        "0.01235",
        "14.73",
        "0",
        "1.235e+06",
    ]
    assert analyze.fmt(float("nan")) == "-" and analyze.fmt(7) == "7"
    assert [analyze.fmt(v, analyze.SCORE_DIGITS) for v in (-1191.42, -1190.03)] == [
        "-1191.4",
        "-1190.0",
    ]
    assert analyze.fmt_p(2.2e-5) == "< 1e-04" and analyze.fmt_p(0.01726) == "0.0173"


# -- the CLI on a real sweep ---------------------------------------------------------------


@pytest.fixture(scope="module")
def real_sweep(tmp_path_factory, run_cli) -> Path:
    """2 optimisers x 2 seeds x 10 generations, by the gaitlab command."""
    root = tmp_path_factory.mktemp("real")
    result = run_cli(
        root,
        "-m",
        "optimizer=sade,de",
        "generator=modified",
        "seed=0-1",
        "optimizer.generations=10",
        "optimizer.pop_size=10",
        "progress=false",
        "hydra.sweep.dir=sweep",
    )
    assert result.returncode == 0, result.stderr
    return root / "sweep"


def test_cli_end_to_end(real_sweep, tmp_path, run_cli):
    result = run_cli(
        tmp_path,
        "task=analyze",
        f"analyze.sweeps=[{real_sweep}]",
        "analyze.by=[optimizer,generator]",
        "hydra.run.dir=out",
    )
    assert result.returncode == 0, result.stderr
    for name in ABLATION_FILES:
        assert (tmp_path / "out" / name).is_file(), name
    table = pd.read_parquet(tmp_path / "out" / "ablation.parquet")
    assert table["group"].tolist() == ["de / modified", "sade / modified"]
    assert table["n_runs"].tolist() == [2, 2]
    assert "## Ablation by optimizer, generator" in result.stdout
    assert "| de *" in result.stdout
    assert (tmp_path / "out" / "convergence.png").is_file()
    assert (tmp_path / "out" / "strategy_probabilities.png").is_file()


@pytest.fixture(scope="module")
def mixed_sweep(tmp_path_factory, run_cli) -> Path:
    """One sweep directory holding three configs' runs, as the README's reruns make them:
    DE and CMA-ES (different keys), then DE with optimizer.F=0.7 (a column the others lack)
    and a benchmark (x1..x10 against x1..x11, no gait terms)."""
    root = tmp_path_factory.mktemp("mixed")
    common = ("optimizer.generations=3", "optimizer.pop_size=10", "progress=false")
    for extra in (
        ("optimizer=de,cma", "seed=0-1"),
        ("optimizer=de", "optimizer.F=0.7", "seed=0"),
        ("optimizer=de", "objective=sphere", "seed=0"),
    ):
        result = run_cli(root, "-m", *extra, *common, "hydra.sweep.dir=sweep")
        assert result.returncode == 0, result.stderr
    return root / "sweep"


def _sorted(frame: pd.DataFrame) -> pd.DataFrame:
    return frame.sort_values("config_hash").reset_index(drop=True)


def test_sweep_results_table_read_whole_by_every_reader(mixed_sweep):
    """results.parquet of a sweep of different configs: every row and every column of every
    job (null where a job's config has none), by each reader's plain call."""
    duckdb = pytest.importorskip("duckdb")
    polars = pytest.importorskip("polars")
    table = mixed_sweep / "results.parquet"
    per_job = [pd.read_parquet(f) for f in sorted((mixed_sweep / "results").glob("*.parquet"))]
    columns = set().union(*(f.columns for f in per_job))
    assert len(per_job) == 6 and {"optimizer.F", "x11", "S1"} <= columns
    frames = {
        "pandas": pd.read_parquet(table),
        "pyarrow": ds.dataset(table).to_table().to_pandas(),
        "duckdb": duckdb.sql(f"select * from '{table}'").df(),
        "polars": polars.read_parquet(table).to_pandas(),
        "polars scan": polars.scan_parquet(table).collect().to_pandas(),
    }
    for reader, frame in frames.items():
        assert len(frame) == 6 and set(frame.columns) == columns, reader
        frame = _sorted(frame)
        assert sorted(frame["optimizer.F"].dropna()) == [0.7], reader
        assert frame["optimizer.F"].isna().sum() == 5, reader
        assert frame["x11"].isna().sum() == 1, reader  # the 10-dimensional sphere's
        for job in per_job:
            row = frame[frame["config_hash"] == job["config_hash"][0]].iloc[0]
            for name in job.columns:
                want, got = job[name][0], row[name]
                assert (pd.isna(want) and pd.isna(got)) or want == got, (reader, name)
    ours = load_sweeps([mixed_sweep]).runs
    assert sorted(ours["config_hash"]) == sorted(frames["pandas"]["config_hash"])


def test_union_tables_keeps_every_column_and_value():
    """A column of numbers in one table and text in another becomes text; integers meeting
    floats become floats; a column missing from a table is null there."""
    a = pa.table({"seed": [0], "key": [1], "F": [1]})
    b = pa.table({"seed": [1], "key": ["[1, 2]"], "CR": [0.9], "F": [0.7]})
    union = union_tables([a, b, a.set_column(0, "seed", pa.array([2]))])
    assert union.column_names == ["seed", "key", "F", "CR"]
    assert union.to_pydict() == {  # the rows in the tables' order
        "seed": [0, 1, 2],
        "key": ["1", "[1, 2]", "1"],
        "F": [1.0, 0.7, 1.0],
        "CR": [None, 0.9, None],
    }


def test_union_tables_of_one_schema_is_their_concatenation_in_order():
    """Tables that differ only in their metadata (a sweep of one config) are concatenated
    as they are: the same rows and types as the general path gives, without metadata."""
    a = pa.table({"seed": [0, 1], "F": [0.5, None]}).replace_schema_metadata({"k": "v"})
    b = pa.table({"seed": [2], "F": [0.7]})
    union = union_tables([a, b])
    assert union.schema == pa.schema([("seed", pa.int64()), ("F", pa.float64())])
    assert union.schema.metadata is None
    assert union.to_pydict() == {"seed": [0, 1, 2], "F": [0.5, None, 0.7]}
    general = union_tables([a, b, pa.table({"seed": [3]})]).slice(0, 3)
    assert general.equals(union)


# -- bad input: one line, non-zero exit, nothing written -----------------------------------


def _bad_sweep(root: Path, synthetic: Path, damage: str) -> Path:
    sweep = root / "sweep"
    shutil.copytree(synthetic, sweep)
    victim = sorted((sweep / "results").glob("*.parquet"))[0]
    if damage == "truncated":
        victim.write_bytes(victim.read_bytes()[:100])
    elif damage == "columns":
        pd.read_parquet(victim).drop(columns=["feasible"]).to_parquet(victim, index=False)
    return sweep


BAD_INPUT = {
    "missing directory": ("analyze.sweeps=[no_such_dir]", "does not exist"),
    "empty directory": ("analyze.sweeps=[empty]", "holds no sweep results"),
    "truncated parquet": ("analyze.sweeps=[sweep]", "not a readable Parquet file"),
    "missing columns": ("analyze.sweeps=[sweep]", "lacks required column feasible"),
    "unknown by column": (
        "analyze.sweeps=[sweep] analyze.by=[optimizer,colour]",
        "unknown analyze.by column 'colour'; available: optimizer",
    ),
    "unknown baseline": (
        "analyze.sweeps=[sweep] analyze.baseline=[pso,modified]",
        "matches no group",
    ),
    "no sweeps": ("analyze.sweeps=[]", "analyze.sweeps is empty"),
}


@pytest.fixture(scope="module")
def bad_runs(synthetic, tmp_path_factory, run_cli):
    """Every bad-input case, each in its own working directory."""
    done = {}
    for name, (args, _) in BAD_INPUT.items():
        root = tmp_path_factory.mktemp("bad")
        if name == "empty directory":
            (root / "empty").mkdir()
        elif "sweep" in args:
            _bad_sweep(
                root,
                synthetic,
                {"truncated parquet": "truncated", "missing columns": "columns"}.get(name, ""),
            )
        proc = run_cli(root, "task=analyze", *args.split())
        done[name] = (root, proc.returncode, proc.stdout, proc.stderr)
    return done


@pytest.mark.parametrize("case", list(BAD_INPUT))
def test_bad_input_is_one_line(bad_runs, case):
    root, code, _, stderr = bad_runs[case]
    lines = stderr.strip().splitlines()
    assert code != 0
    assert len(lines) == 1, stderr
    assert lines[0].startswith("gaitlab: error: ")
    assert BAD_INPUT[case][1] in lines[0]
    assert "Traceback" not in stderr
    assert not (root / "outputs").exists()
    assert not [p for name in ABLATION_FILES for p in root.rglob(name)]


def test_pooling_error_suggests_only_config_columns():
    """Runs of two configs differ in their results too; only config columns are offered."""
    runs = pd.DataFrame(
        {
            "optimizer": ["de"] * 4,
            "generator": ["modified"] * 4,
            "seed": [0, 1, 0, 1],
            "setup_hash": ["a", "a", "b", "b"],
            "best_score": [-1190.0, -1185.0, -1170.0, -1160.0],
            "best_x1": [0.1, 0.2, 0.3, 0.4],
            "x12": [0.0, 0.1, 0.2, 0.3],
            "optimizer.F": [0.5, 0.5, 0.9, 0.9],
            "config_hash": ["h0", "h1", "h2", "h3"],
            "generations": [5, 6, 7, 8],
            "sole_penetration": [0.0, 1e-4, 2e-4, 3e-4],  # objective=walkable's term
            "model_score": [-1.0, -2.0, -3.0, -4.0],  # search=two_stage's model search
        }
    )
    with pytest.raises(AnalysisInputError) as info:
        check_pooling(runs, ["optimizer", "generator"])
    message = str(info.value)
    assert "they differ in optimizer.F)" in message
    assert "analyze.by=[optimizer, generator, optimizer.F]" in message
    assert "best_" not in message and "x12" not in message
    with pytest.raises(AnalysisInputError) as info:
        check_by(runs, ["colour"])
    assert str(info.value).endswith("available: optimizer, generator, seed, optimizer.F")


def _delimiter_cells(markdown: str) -> list[str]:
    """The cells of every delimiter row (the second line of each table) of ``markdown``."""
    lines = markdown.splitlines()
    rows = [
        lines[k + 1]
        for k in range(len(lines) - 1)
        if lines[k].startswith("|") and (k == 0 or not lines[k - 1].startswith("|"))
    ]
    return [cell.strip() for row in rows for cell in row.strip("|").split("|")]


def test_markdown_table_narrow_right_aligned_column_renders():
    """A one-character column (U = 0) still gets a dash in its delimiter: '--:', not ':'."""
    text = analyze.markdown_table(["g", "U"], [["a", "0"], ["b", "1"]], ["l", "r"])
    cells = _delimiter_cells(text)
    assert cells == ["---", "--:"]


def test_benchmark_sweep_analysis_within_each_function(tmp_path, run_cli):
    """A benchmark sweep (SaDE's jobs fail: it needs 6 candidates): each group against the
    baseline optimiser on its own function, failed jobs in their function's group, no
    gait-only columns, and tables that render."""
    sweep = tmp_path / "sweep"
    run_cli(
        tmp_path,
        "-m",
        "optimizer=de,cma,sade",
        "objective=sphere,ackley",
        "seed=0-1",
        "optimizer.pop_size=4",
        "optimizer.generations=3",
        "progress=false",
        f"hydra.sweep.dir={sweep}",
    )
    result = run_cli(
        tmp_path,
        "task=analyze",
        f"analyze.sweeps=[{sweep}]",
        "analyze.by=[optimizer,objective]",
        "analyze.baseline=[de,sphere]",
        "analyze.figures=false",
        "hydra.run.dir=out",
    )
    assert result.returncode == 0, result.stderr
    text = (tmp_path / "out" / "ablation.md").read_text()
    assert all(re.fullmatch(r":?-+:?", cell) for cell in _delimiter_cells(text))
    assert "baseline group (de, within each objective)" in text
    for gait_only in ("feasible", "f1 median", "f2 median", "gap to best known", "95 % CI"):
        assert f"| {gait_only}" not in text, gait_only
    table = pd.read_parquet(tmp_path / "out" / "ablation.parquet").set_index("group")
    assert table.loc["sade / sphere", ["n_runs", "n_failed"]].tolist() == [2, 2]
    assert table["baseline"].to_dict() == {
        f"{o} / {f}": f"de / {f}" for o in ("cma", "de", "sade") for f in ("ackley", "sphere")
    }
    assert table["is_baseline"].sum() == 2


def test_benchmark_groups_are_compared_within_their_function():
    """sphere's runs against sphere's baseline, ackley's against ackley's: never across."""
    rows = [
        {
            "objective": f,
            "optimizer": o,
            "seed": s,
            "status": "complete",
            "score": scale * (base + s),
        }
        for f, scale in (("sphere", 1e-9), ("ackley", 1.0))
        for o, base in (("lshade", 0.0), ("shade", 10.0))
        for s in range(5)
    ]
    comp = comparisons(pd.DataFrame(rows), ["objective", "optimizer"], ["ackley", "lshade"])
    assert sorted(zip(comp["group"], comp["baseline"], strict=True)) == [
        ("ackley / shade", "ackley / lshade"),
        ("sphere / shade", "sphere / lshade"),
    ]
    assert (comp["A12"] == 0.0).all()  # shade is worse than lshade on both functions


# -- a handed sweep is data ------------------------------------------------------------------


def test_stored_configs_are_read_without_resolving(synthetic, tmp_path, monkeypatch):
    """A crafted .hydra/config.yaml with ``${oc.env:...}`` never puts the environment's value
    into any output: the interpolation is shown as written."""
    secret = "s3cret-value-of-the-environment"
    monkeypatch.setenv("GAITLAB_PROBE_SECRET", secret)
    sweep = tmp_path / "sweep"
    shutil.copytree(synthetic, sweep)
    config = sweep / "30" / ".hydra" / "config.yaml"
    text = config.read_text().replace(
        "generations: 3", "generations: ${oc.env:GAITLAB_PROBE_SECRET}"
    )
    config.write_text(text)
    cfg = OmegaConf.create(
        {
            "analyze": {
                "sweeps": [str(sweep)],
                "by": [*BY, "optimizer.generations"],
                "baseline": None,
                "figures": False,
            }
        }
    )
    out = tmp_path / "out"
    out.mkdir()
    written = analyze.run(analyze.prepare(cfg), out)
    assert written
    for path in out.rglob("*"):
        if path.is_file():
            assert secret.encode() not in path.read_bytes(), path
    assert "${oc.env:GAITLAB_PROBE_SECRET}" in (out / "ablation.csv").read_text()


def _edited_copy(synthetic: Path, tmp_path: Path, files: str, column: str, value) -> tuple:
    """A copy of the synthetic sweep whose first ``files`` (results or history) Parquet file
    has ``column`` set to ``value`` in every row: (the sweep, the edited file)."""
    sweep = tmp_path / "sweep"
    shutil.copytree(synthetic, sweep)
    victim = sorted((sweep / files).glob("*.parquet"))[0]
    frame = pd.read_parquet(victim)
    frame[column] = value
    pq.write_table(pa.Table.from_pandas(frame, preserve_index=False), victim)
    return sweep, victim


@pytest.mark.parametrize(
    "column, value",
    [
        ("score", np.inf),
        ("f2", -np.inf),
        ("x3", np.nan),
        ("best_score", np.inf),
        ("wall_s", np.inf),
        ("evaluations", -5),
        ("evaluations_to_feasible", np.inf),
        ("status", "weird"),
        ("feasible", 7.0),
        ("score", 1e308),
    ],
)
def test_results_values_are_checked_when_read_back(synthetic, tmp_path, column, value):
    sweep, victim = _edited_copy(synthetic, tmp_path, "results", column, value)
    with pytest.raises(AnalysisInputError, match=f"{victim}: {column} = "):
        load_sweeps([sweep])


@pytest.mark.parametrize(
    "column, value",
    [
        ("F_mean", np.inf),
        ("CR1", -np.inf),
        ("p2", 1.5),
        ("population", -3),
        ("generation", -1),
        ("evaluations", None),  # (a figure's axis of null evaluations gave a traceback)
    ],
)
def test_history_values_are_checked_when_read_back(synthetic, tmp_path, column, value):
    sweep, victim = _edited_copy(synthetic, tmp_path, "history", column, value)
    with pytest.raises(AnalysisInputError, match=f"{victim}: {column} = "):
        load_sweeps([sweep])


def test_a_table_of_more_rows_than_gaitlab_reads_is_refused(synthetic, tmp_path, monkeypatch):
    """A well-compressed table of millions of rows held the figures for minutes: its row
    count is read from the footer and refused before the table is."""
    import gaitlab.io

    monkeypatch.setattr(gaitlab.io, "READ_BACK_ROWS", 3)  # the synthetic histories have 4
    sweep, victim = _edited_copy(synthetic, tmp_path, "history", "best", 1.0)
    with pytest.raises(AnalysisInputError, match=f"{victim} has 4 rows; allowed: at most 3"):
        load_sweeps([sweep])


@pytest.mark.parametrize(
    "column, value",
    [("seed", -1), ("config_hash", "deadbeef"), ("generator", "original"), ("optimizer", "pso")],
)
def test_a_results_row_of_another_job_than_its_file_is_refused(synthetic, tmp_path, column, value):
    """An edited seed, config hash, generator or optimizer would count the job twice (its
    row and its directory's summary): one line naming the file."""
    sweep, victim = _edited_copy(synthetic, tmp_path, "results", column, value)
    with pytest.raises(AnalysisInputError, match=f"{victim}: its row is job .*, not {victim.stem}"):
        load_sweeps([sweep])


def test_a_stored_config_that_is_an_alias_bomb_is_refused(synthetic, tmp_path):
    """About 1 KB of YAML aliases standing for 9^9 values: one line, before any load."""
    from test_validation import ALIAS_BOMB

    sweep = tmp_path / "sweep"
    shutil.copytree(synthetic, sweep)
    config = sweep / "30" / ".hydra" / "config.yaml"
    config.write_text(config.read_text() + ALIAS_BOMB + "\n")
    with pytest.raises(AnalysisInputError, match="values once its aliases are expanded"):
        load_sweeps([sweep])


def test_non_regular_and_empty_files_are_refused(synthetic, tmp_path):
    sweep = tmp_path / "sweep"
    shutil.copytree(synthetic, sweep)
    fifo = sweep / "results" / "de-modified-seed99-00000000000000ff.parquet"
    os.mkfifo(fifo)  # reading a FIFO would wait for a writer for ever
    with pytest.raises(AnalysisInputError, match="not a regular file"):
        load_sweeps([sweep])
    fifo.unlink()
    empty = sorted((sweep / "results").glob("*.parquet"))[0]
    pd.read_parquet(empty).iloc[:0].to_parquet(empty, index=False)
    with pytest.raises(AnalysisInputError, match="no rows"):
        load_sweeps([sweep])


def test_gap_to_best_known_only_for_its_setup() -> None:
    runs = pd.DataFrame(
        {"objective": ["paper"] * 2, "generator": ["modified"] * 2, "robot": ["kondo_khr3hv"] * 2}
    )
    for dt, known in BEST_KNOWN.items():
        frame = runs.assign(dt=dt)
        assert gap_to_best_known(frame, -1190.0) == pytest.approx(-1190.0 - known.score)
        assert np.isnan(gap_to_best_known(frame.assign(generator="original"), -1190.0))
    assert np.isnan(gap_to_best_known(runs.assign(dt=0.005), -1190.0))  # no best known there
    assert np.isnan(gap_to_best_known(runs.assign(dt=[0.01, 0.001]), -1190.0))


def test_a_sweep_named_with_an_escaped_interpolation_is_read_as_named(synthetic, tmp_path):
    """``analyze.sweeps=[x\\${oc.env:NAME}]`` names the directory ``x${oc.env:NAME}`` (Hydra's
    escape), as every other path key reads it, never a path with the backslash in it."""
    named = tmp_path / "x${oc.env:HOME}"
    shutil.copytree(synthetic, named)
    escaped = str(named).replace("${", "\\${")
    section = {"sweeps": [escaped], "by": BY, "baseline": None, "figures": False}
    cfg = OmegaConf.create({"analyze": section})
    plan = analyze.prepare(cfg)
    assert len(plan.runs) and set(plan.data.runs["sweep"]) == {str(named)}
    cfg.analyze.sweeps = [str(named)]  # as written, it would resolve (and is refused)
    with pytest.raises(UserError, match="reads the environment variable HOME"):
        analyze.prepare(cfg)


def test_a_history_of_another_job_than_its_file_is_refused(synthetic, tmp_path):
    """A history/ file holding another job's rows would count that job's convergence twice
    and this one's not at all."""
    sweep, victim = _edited_copy(synthetic, tmp_path, "history", "seed", 77)
    with pytest.raises(AnalysisInputError, match=f"{victim}: its rows are job .*seed77"):
        load_sweeps([sweep])


def test_a_failed_record_of_another_job_or_status_is_refused(synthetic, tmp_path):
    """A failed/ record whose key or status is not its file's would count a job that never
    ran as failed (a phantom group, which could become the baseline)."""
    sweep = tmp_path / "sweep"
    shutil.copytree(synthetic, sweep)
    planted = sweep / "failed" / "de-original-seed7-0123456789abcdef.json"
    planted.write_text('{"status": "failed", "key": "sade-modified-seed0-1", "error": "boom"}')
    with pytest.raises(AnalysisInputError, match=f"{planted}: a record of job 'sade-modified"):
        load_sweeps([sweep])
    planted.write_text(f'{{"status": "complete", "key": "{planted.stem}"}}')
    with pytest.raises(AnalysisInputError, match="with status 'complete'"):
        load_sweeps([sweep])


def test_a_summary_of_another_job_than_its_directorys_is_refused(real_sweep, tmp_path):
    """A job directory's summary.parquet stands in for a missing results file: one of
    another job would count that job twice and make this one vanish."""
    sweep = tmp_path / "sweep"
    shutil.copytree(real_sweep, sweep)
    first, second = sorted(p for p in sweep.iterdir() if (p / "summary.parquet").is_file())[:2]
    (sweep / "results" / f"{second.name}.parquet").unlink()
    shutil.copyfile(first / "summary.parquet", second / "summary.parquet")
    with pytest.raises(AnalysisInputError, match=f"its row is job {first.name}, not"):
        load_sweeps([sweep])


def test_a_simulation_of_another_job_or_without_its_columns_is_refused(tmp_path):
    """simulation/<key>.parquet of another job would give that job this one's walk; one
    without the columns the analysis reads gave a KeyError's traceback."""
    from gaitlab.sim.results import SIMULATION_COLUMNS, load_simulations, simulation_path

    row = {"key": ["de-modified-seed0-00"], "fell": [False], "distance": [0.3]}
    path = simulation_path(tmp_path, "de-modified-seed1-00")
    path.parent.mkdir()
    pd.DataFrame({**row, "distance_ratio": [0.9]}).to_parquet(path)
    with pytest.raises(UserError, match=f"{path}: its row is job de-modified-seed0-00, not"):
        load_simulations([tmp_path])
    pd.DataFrame({**row, "key": ["de-modified-seed1-00"]}).to_parquet(path)
    with pytest.raises(UserError, match="distance_ratio"):
        load_simulations([tmp_path])
    assert "distance_ratio" in SIMULATION_COLUMNS


@pytest.mark.parametrize("value", ["abc", "${oc.env:HOME}", "true"])
def test_a_stored_number_that_is_no_number_is_refused(synthetic, tmp_path, value):
    """A failed job's group values come from its stored config; a dt that is no number
    (edited, or an interpolation shown as written) is one line naming the file, where the
    analysis by dt computed with it and gave a ValueError's traceback."""
    sweep = tmp_path / "sweep"
    shutil.copytree(synthetic, sweep)
    config = sweep / "30" / ".hydra" / "config.yaml"
    text = config.read_text()
    assert "\ndt: " in text
    config.write_text(
        re.sub(r"\ndt: .*", f"\ndt: '{value}'" if value != "true" else "\ndt: true", text)
    )
    with pytest.raises(AnalysisInputError, match=f"{config}: dt = "):
        load_sweeps([sweep])
