"""task=optimize through the CLI: the user's sweep command, Parquet datasets, resume, launchers.

Budgets are cut down (``optimizer.generations``) except for the user's literal command.
"""

from __future__ import annotations

import os
import signal
import socket
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np
import pandas as pd
import pyarrow as pa
import pyarrow.dataset as ds
import pytest
from conftest import one_error_line

from gaitlab.config import expand_integer_ranges
from gaitlab.errors import UserError
from gaitlab.io import columns_table, exclusive
from gaitlab.layout import results_table, results_table_lock
from gaitlab.tasks.optimize import write_results_table

ROOT = Path(__file__).resolve().parents[1]
QUICK = ("optimizer.generations=15", "progress=false")


def test_integer_ranges_expand_and_other_sweeps_stay() -> None:
    assert expand_integer_ranges(["seed=0-9"]) == ["seed=range(0,10)"]
    assert expand_integer_ranges(["seed=3-3", "x.y=1,2"]) == ["seed=range(3,4)", "x.y=1,2"]
    assert expand_integer_ranges(["seed=range(0,4)", "dt=0.01"]) == ["seed=range(0,4)", "dt=0.01"]
    assert expand_integer_ranges(["hydra.run.dir=a-b", "name=x-1"]) == [
        "hydra.run.dir=a-b",
        "name=x-1",
    ]
    with pytest.raises(UserError, match="a <= b"):
        expand_integer_ranges(["seed=5-2"])


def test_users_sweep_command_gives_one_dataset_of_ten_seeds(tmp_path, run_cli) -> None:
    """`gaitlab optimizer=sade generator=modified -m seed=0-9`, exactly as written."""
    proc = run_cli(tmp_path, "optimizer=sade", "generator=modified", "-m", "seed=0-9", timeout=300)
    assert proc.returncode == 0, proc.stderr
    (sweep,) = (tmp_path / "outputs" / "multirun").iterdir()
    results = pd.read_parquet(sweep / "results")
    assert sorted(results.seed) == list(range(10))
    assert set(results.optimizer) == {"sade"} and set(results.generator) == {"modified"}
    assert (results.evaluations == 30 * 201).all() and (results.generations == 200).all()
    # The paper's single run (-1163.5) is matched or beaten; most runs are feasible.
    assert results.score.median() <= -1150
    assert results.score.min() <= -1163.5
    assert results.feasible.sum() >= 6
    job_dirs = sorted(p for p in sweep.iterdir() if p.name.startswith("sade-modified-seed"))
    assert len(job_dirs) == 10  # one directory per job, named by its key
    for job in job_dirs:
        for name in ("summary.parquet", "history.parquet", "best_trajectory.parquet"):
            assert (job / name).is_file()
        assert (sweep / "results" / f"{job.name}.parquet").is_file()
        assert "gen  200/200" in (job / "gaitlab.log").read_text()  # the job's log
    history = pd.read_parquet(sweep / "history")
    assert len(history) == 10 * 201
    probabilities = history[["p1", "p2", "p3", "p4"]].sum(axis=1)
    assert ((probabilities - 1).abs() < 1e-9).all()
    # pyarrow reads the same dataset in one call.
    table = ds.dataset(sweep / "results", format="parquet").to_table()
    assert table.num_rows == 10


def test_summary_holds_overrides_and_the_terms(tmp_path, run_cli) -> None:
    proc = run_cli(tmp_path, "optimizer=de", "optimizer.F=0.6", *QUICK)
    assert proc.returncode == 0, proc.stderr
    assert "best gait after" in proc.stdout
    (run,) = (tmp_path / "outputs" / "optimize").iterdir()
    summary = pd.read_parquet(run / "summary.parquet")
    assert len(summary) == 1
    row = summary.iloc[0]
    assert row.optimizer == "de" and row["optimizer.F"] == 0.6
    assert row["optimizer.generations"] == 15 and row.generations == 15
    for column in (
        "score",
        "f1",
        "f2",
        *(f"S{k}" for k in range(1, 10)),
        "step_length",
        "feasible",
        "evaluations",
        "wall_s",
        *(f"x{k}" for k in range(1, 12)),
    ):
        assert column in summary.columns
    history = pd.read_parquet(run / "history.parquet")
    assert list(history.generation) == list(range(16))
    assert history.best.is_monotonic_decreasing
    assert history.p1.isna().all()  # SaDE's columns are present but empty for DE


def test_progress_lines_and_silence(tmp_path, run_cli) -> None:
    loud = run_cli(tmp_path, "optimizer.generations=20", "progress_every=5")
    assert loud.returncode == 0, loud.stderr
    lines = [line for line in loud.stdout.splitlines() if " gen " in line]
    assert len(lines) == 5
    assert all(line.startswith("[sade/modified/seed0] gen ") for line in lines)
    (run,) = (tmp_path / "outputs" / "optimize").iterdir()
    log = (run / "gaitlab.log").read_text()  # the run's log, through Hydra's job logging
    assert "[sade/modified/seed0] gen   20/20" in log and "best gait after" in log
    quiet = run_cli(tmp_path, *QUICK)
    assert not any(" gen " in line for line in quiet.stdout.splitlines())


def test_resumed_sweep_skips_complete_jobs_without_duplicates(tmp_path, run_cli) -> None:
    sweep = tmp_path / "sweep"
    first = run_cli(tmp_path, "-m", "seed=0-1", *QUICK, f"hydra.sweep.dir={sweep}")
    assert first.returncode == 0, first.stderr
    logs = {path: path.stat().st_mtime_ns for path in sweep.glob("*/gaitlab.log")}
    second = run_cli(tmp_path, "-m", "seed=0-2", *QUICK, f"hydra.sweep.dir={sweep}")
    assert second.returncode == 0, second.stderr
    assert second.stdout.count("done (skipped)") == 2
    assert "1 complete, 2 skipped, 0 failed of 3 jobs" in second.stdout
    # The complete jobs were skipped before launching: nothing of theirs was run or written.
    assert {path: path.stat().st_mtime_ns for path in logs} == logs
    results = pd.read_parquet(sweep / "results")
    assert sorted(results.seed) == [0, 1, 2]
    # A different config is not "the same job": it runs.
    third = run_cli(
        tmp_path,
        "-m",
        "seed=0",
        "optimizer.generations=16",
        "progress=false",
        f"hydra.sweep.dir={sweep}",
    )
    assert "done (skipped)" not in third.stdout
    assert len(pd.read_parquet(sweep / "results")) == 4


def test_killed_job_leaves_no_result_and_reruns(tmp_path) -> None:
    sweep = tmp_path / "sweep"
    proc = subprocess.Popen(
        [
            sys.executable,
            "-m",
            "gaitlab.cli",
            "-m",
            "seed=5",
            "optimizer.generations=200000",
            "progress=false",
            f"hydra.sweep.dir={sweep}",
        ],
        cwd=tmp_path,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    deadline = time.monotonic() + 60
    while not list(sweep.glob("*/.hydra")) and time.monotonic() < deadline:
        time.sleep(0.2)
    time.sleep(1.0)
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    assert not list(sweep.glob("results/*.parquet"))
    assert not list(sweep.glob("*/summary.parquet"))
    rerun = subprocess.run(
        [sys.executable, "-m", "gaitlab.cli", "-m", "seed=5", *QUICK, f"hydra.sweep.dir={sweep}"],
        cwd=tmp_path,
        capture_output=True,
        text=True,
        check=False,
    )
    assert rerun.returncode == 0, rerun.stderr
    assert len(pd.read_parquet(sweep / "results")) == 1
    # A temporary file a SIGKILL left mid-write (named by this host and the killed process,
    # as gaitlab.io.write_atomic names them) is removed by a rerun of its own job only.
    (result,) = (sweep / "results").glob("*.parquet")
    killed = f"{socket.gethostname().replace('.', '_') or 'host'}.{proc.pid}.x1y2z3.tmp"
    stale = result.with_name(f".{result.name}.{killed}")
    other = result.with_name(f".de-modified-seed1-0123456789abcdef.parquet.{killed}")
    for path in (stale, other):
        path.write_bytes(b"")
    again = subprocess.run(
        [sys.executable, "-m", "gaitlab.cli", "-m", "seed=5", *QUICK, f"hydra.sweep.dir={sweep}"],
        cwd=tmp_path,
        capture_output=True,
        text=True,
        check=False,
    )
    assert again.returncode == 0 and "done (skipped)" in again.stdout, again.stderr
    assert not stale.exists() and other.exists()


def test_same_seed_same_score_with_joblib_launcher(tmp_path, run_cli) -> None:
    basic = run_cli(tmp_path, "-m", "seed=3,4", *QUICK, f"hydra.sweep.dir={tmp_path / 'a'}")
    joblib = run_cli(
        tmp_path,
        "-m",
        "seed=3,4",
        *QUICK,
        "hydra/launcher=joblib",
        "hydra.launcher.n_jobs=2",
        f"hydra.sweep.dir={tmp_path / 'b'}",
    )
    assert basic.returncode == 0 and joblib.returncode == 0, joblib.stderr
    a = pd.read_parquet(tmp_path / "a" / "results").sort_values("seed")
    b = pd.read_parquet(tmp_path / "b" / "results").sort_values("seed")
    assert a.score.tolist() == b.score.tolist()  # bit-identical
    assert a.x1.tolist() == b.x1.tolist()


def test_joblib_sweeps_from_two_directories_write_each_into_its_own(tmp_path, run_cli) -> None:
    """joblib reuses its worker processes: a relative sweep directory is each sweep's own
    working directory's, whichever directory the workers first ran in."""
    for name in ("first", "second"):
        (tmp_path / name).mkdir()
        proc = run_cli(
            tmp_path / name,
            "-m",
            "seed=0,1",
            *QUICK,
            "hydra/launcher=joblib",
            "hydra.launcher.n_jobs=2",
            "hydra.sweep.dir=sweep",
        )
        assert proc.returncode == 0, proc.stderr
        assert len(list((tmp_path / name / "sweep" / "results").glob("*.parquet"))) == 2


@pytest.mark.parametrize(
    ("args", "expected"),
    [
        (("optimizer=nope",), "de, jde, jso, lshade"),
        (("optimizer=sade", "optimizer.pop_size=4"), "pop_size"),
        (("optimizer.generations=0",), "generations"),
        (("optimizer=de", "optimizer.F=2.5"), "F"),
        (("optimizer=jde", "optimizer.pop_size=2"), "pop_size"),
        (("optimizer=de", "optimizer.CR=-0.1"), "CR"),
        (("seed=abc",), "seed"),
        (("-m", "seed=0,abc"), "seed"),
    ],
)
def test_bad_optimizer_input_is_one_line(tmp_path, run_cli, args, expected) -> None:
    line = one_error_line(run_cli(tmp_path, *args))
    assert expected in line
    assert not (tmp_path / "outputs").exists()
    assert not list(tmp_path.rglob("*.parquet"))


def test_example_plugin_installs_registers_and_runs(tmp_path, run_cli) -> None:
    """plugins/gaitlab-pso, installed with pip, is found through its entry point alone."""
    target = tmp_path / "site"
    install = subprocess.run(
        [
            sys.executable,
            "-m",
            "pip",
            "install",
            "--quiet",
            "--no-deps",
            "--target",
            str(target),
            str(ROOT / "plugins" / "gaitlab-pso"),
        ],
        capture_output=True,
        text=True,
        check=False,
    )
    assert install.returncode == 0, install.stderr
    env = {**os.environ, "PYTHONPATH": str(target)}
    listing = subprocess.run(
        [sys.executable, "-m", "gaitlab.cli", "task=list"],
        cwd=tmp_path,
        env=env,
        capture_output=True,
        text=True,
        check=False,
    )
    assert "pso" in listing.stdout and "entry point gaitlab.optimizers" in listing.stdout
    run = subprocess.run(
        [sys.executable, "-m", "gaitlab.cli", "optimizer=pso", *QUICK],
        cwd=tmp_path,
        env=env,
        capture_output=True,
        text=True,
        check=False,
    )
    assert run.returncode == 0, run.stderr
    (out,) = (tmp_path / "outputs" / "optimize").iterdir()
    assert pd.read_parquet(out / "summary.parquet").optimizer.item() == "pso"
    unknown = subprocess.run(
        [sys.executable, "-m", "gaitlab.cli", "optimizer=nope"],
        cwd=tmp_path,
        env=env,
        capture_output=True,
        text=True,
        check=False,
    )
    assert "pso" in one_error_line(unknown)


def test_results_table_of_two_sweeps_ending_at_once_has_both(tmp_path) -> None:
    """A sweep rewriting results.parquet waits for the lock another holds, then joins every
    results file, also one written meanwhile: the later writer leaves both sweeps' jobs."""
    results = tmp_path / "results"
    results.mkdir()
    pd.DataFrame({"seed": [0], "config_hash": ["a"]}).to_parquet(results / "a.parquet")
    with exclusive(results_table_lock(tmp_path)):
        writer = threading.Thread(target=write_results_table, args=(tmp_path,))
        writer.start()
        writer.join(timeout=0.5)
        assert writer.is_alive() and not results_table(tmp_path).exists()
        frame = pd.DataFrame({"seed": [1], "config_hash": ["b"], "optimizer.F": [0.7]})
        frame.to_parquet(results / "b.parquet")
    writer.join(timeout=30)
    table = pd.read_parquet(results_table(tmp_path))
    assert table["config_hash"].tolist() == ["a", "b"]
    assert table["optimizer.F"].isna().tolist() == [True, False]


def test_rerun_of_a_complete_sweep_reads_no_result_table(tmp_path, monkeypatch) -> None:
    """A complete job is told from its result file's footer (``footer_row``), and the
    sweep's directories are listed once, not per job."""
    from gaitlab import cli, io
    from gaitlab.tasks import optimize

    monkeypatch.chdir(tmp_path)
    command = ["-m", "seed=0-2", "optimizer.generations=2", "progress=false", "hydra.sweep.dir=s"]
    cli.main(command)
    tables, listings = [], []
    read_parquet, glob = pd.read_parquet, Path.glob
    monkeypatch.setattr(
        pd, "read_parquet", lambda *a, **k: tables.append(a) or read_parquet(*a, **k)
    )
    monkeypatch.setattr(Path, "glob", lambda self, p: listings.append(p) or glob(self, p))
    cli.main(command)
    # (one listing for the sweep's own file, multirun.yaml, written beside its temporaries)
    assert tables == [] and listings == [".multirun.yaml.*.tmp"]
    # A result file whose footer does not tell (two rows) is read as a table.
    (results,) = (tmp_path / "s" / "results").glob("*seed0-*.parquet")
    row = read_parquet(results)
    pd.concat([row, row]).to_parquet(results, index=False)
    assert optimize.footer_row(results, optimize.COMPLETED_COLUMNS) is None
    score = optimize.completed_score(results, row.config_hash[0])
    assert score == row.score[0] and len(tables) == 1
    assert optimize.completed_score(results, "another") is None
    assert io.with_temporaries(tmp_path / "none") == set()


def test_rerun_of_a_complete_sweep_builds_no_component_and_a_job_to_run_is_checked(
    tmp_path, monkeypatch, capsys
) -> None:
    """gaitlab's sweeper checks the jobs' configs (``check_sweep_jobs``, which prepares each
    setup's components) only once it has found a job that is not complete, and before it
    writes anything."""
    from gaitlab import cli
    from gaitlab.tasks import optimize

    monkeypatch.chdir(tmp_path)
    command = ["-m", "seed=0-2", "optimizer.generations=2", "progress=false", "hydra.sweep.dir=s"]
    prepared = []
    prepare = optimize.prepare
    monkeypatch.setattr(optimize, "prepare", lambda *a, **k: prepared.append(1) or prepare(*a, **k))
    cli.main(command)
    assert prepared  # the first run checks its jobs
    prepared.clear()
    cli.main(command)
    assert prepared == []  # every job complete: nothing to check, nothing built
    with pytest.raises(SystemExit) as stop:  # but values outside the hash are still checked
        cli.main([*command, "progress_every=-1"])
    assert stop.value.code == 2 and prepared == []
    assert "progress_every = -1; allowed:" in capsys.readouterr().err
    multirun = (tmp_path / "s" / "multirun.yaml").stat().st_mtime_ns
    with pytest.raises(SystemExit) as stop:
        cli.main([*command[:1], "seed=0,1,2,-1", *command[2:]])
    assert stop.value.code == 2 and prepared
    assert capsys.readouterr().err.splitlines()[-1:] == [
        "gaitlab: error: seed = -1; allowed: an integer in [0, 9223372036854775807]"
    ]
    assert (tmp_path / "s" / "multirun.yaml").stat().st_mtime_ns == multirun


def test_an_interrupt_between_a_jobs_end_and_its_count_still_counts_it(
    tmp_path, monkeypatch, capsys
) -> None:
    """The interrupted line's count is of the result files there: here the interrupt comes
    as the basic launcher's sweep sets its logging back after job 0, before it counts it."""
    from hydra._internal import logging_config

    from gaitlab import cli

    monkeypatch.chdir(tmp_path)
    results = tmp_path / "s" / "results"
    configure = logging_config.configure_logging

    def interrupted_once_a_result_exists(config: dict) -> None:
        if results.is_dir() and any(results.glob("*.parquet")):
            monkeypatch.setattr(logging_config, "configure_logging", configure)
            raise KeyboardInterrupt
        configure(config)

    monkeypatch.setattr(logging_config, "configure_logging", interrupted_once_a_result_exists)
    command = ["-m", "seed=0-2", "optimizer.generations=2", "progress=false", "hydra.sweep.dir=s"]
    with pytest.raises(SystemExit) as stop:
        cli.main(command)
    assert stop.value.code == 130
    assert len(list(results.glob("*.parquet"))) == 1
    assert capsys.readouterr().err.splitlines()[-1] == (
        "gaitlab: interrupted; 1 of 3 jobs complete, rerun the same command to resume"
    )


def _record_columns(score: float, name: str | None, first: int | None) -> dict[str, object]:
    """Columns of each kind a job's records hold: numbers (NaN among them), text (or None),
    a nullable integer and arrays."""
    return {
        "optimizer": [name],
        "seed": [3],
        "score": [score],
        "feasible": [bool(np.isfinite(score))],
        "evaluations_to_feasible": pd.array([first], "Int64"),
        "config_hash": np.full(1, "abc", dtype=object),
        "best": np.array([score]),
    }


@pytest.mark.parametrize(
    ("first", "second"),
    [((-1.5, "sade", 30), (np.nan, "de", None)), ((np.nan, None, None), (2.0, None, 60))],
)
def test_columns_table_is_the_dataframes_table(first, second) -> None:
    """A job's records go to Parquet without a DataFrame (``columns_table``): the same
    values, schema and pandas metadata as through one, when it makes the schema and when it
    reuses it; pandas reads the nullable integer back as one."""
    for values in (first, second, first):
        columns = _record_columns(*values)
        through_pandas = pa.Table.from_pandas(pd.DataFrame(columns), preserve_index=False)
        table = columns_table(columns)
        assert table.equals(through_pandas)
        assert table.schema.equals(through_pandas.schema, check_metadata=True)
        assert str(table.to_pandas()["evaluations_to_feasible"].dtype) == "Int64"
