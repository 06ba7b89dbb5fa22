"""Faults of the machine: memory caps, read-only or missing directories, a full disk, long
names and writes killed half-way. Each ends in one line and a non-zero exit, never a
traceback, an exhausted machine or a partial file."""

from __future__ import annotations

import os
import resource
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
import pytest
from conftest import one_error_line

from gaitlab import limits
from gaitlab.errors import OutputError, interrupted_message, is_sweep_command
from gaitlab.io import (
    STALE_AFTER_S,
    _host,
    recording_writes,
    remove_written,
    write_atomic,
    write_parquet,
)

#: Address-space cap of the capped runs: about 0.4 GB of it is taken by the interpreter,
#: numpy, pandas, pyarrow and Hydra, so the tasks must plan within the rest.
MEMORY_CAP = 3 * 2**30

#: The interrupted line of a command of one job.
ONE_JOB_INTERRUPTED = "gaitlab: interrupted; 0 of 1 jobs complete, rerun the same command to resume"


def run_capped(tmp_path: Path, *args: str, fsize: int | None = None, prefix: tuple = ()):
    """The CLI in a subprocess under an address-space cap (and optionally a file-size cap,
    which makes writes fail as on a full disk)."""

    def limit() -> None:
        resource.setrlimit(resource.RLIMIT_AS, (MEMORY_CAP, MEMORY_CAP))
        if fsize is not None:
            signal.signal(signal.SIGXFSZ, signal.SIG_IGN)
            resource.setrlimit(resource.RLIMIT_FSIZE, (fsize, fsize))

    env = {k: v for k, v in os.environ.items() if k != "HYDRA_FULL_ERROR"}
    env.update(MPLBACKEND="Agg", OPENBLAS_NUM_THREADS="1")
    return subprocess.run(
        [*prefix, sys.executable, "-m", "gaitlab.cli", *args],
        cwd=tmp_path,
        env=env,
        preexec_fn=limit,
        capture_output=True,
        text=True,
        timeout=120,
        check=False,
    )


def result_files(root: Path) -> list[Path]:
    """Everything but Hydra's own records (.hydra/, the log) under ``root``."""
    if not root.exists():
        return []
    return [
        p for p in root.rglob("*") if p.is_file() and ".hydra" not in p.parts and p.suffix != ".log"
    ]


# -- memory ----------------------------------------------------------------------------------


@pytest.mark.parametrize(
    "args, culprit",
    [
        (["dt=1e-9"], "dt=1e-09 needs about"),
        (["task=evaluate", "dt=1e-9"], "dt=1e-09 needs about"),
        (["optimizer.pop_size=1000000000000"], "optimizer.pop_size=1000000000000 needs about"),
        (["task=mappers", "mappers.step=1e-9"], "mappers.step=1e-09 needs about"),
    ],
)
def test_memory_is_refused_before_allocating(tmp_path, args, culprit):
    start = time.perf_counter()
    line = one_error_line(run_capped(tmp_path, *args))
    assert culprit in line and " GB for " in line and "; the limit is " in line, line
    assert "set memory_limit_gb" in line
    assert not (tmp_path / "outputs").exists()
    assert time.perf_counter() - start < 60


def test_memory_limit_is_configurable(tmp_path):
    line = one_error_line(run_capped(tmp_path, "task=evaluate", "memory_limit_gb=0.0001"))
    assert "needs about" in line and "the limit is 0.0001 GB, set by memory_limit_gb" in line


def test_work_within_the_cap_runs(tmp_path):
    proc = run_capped(tmp_path, "task=evaluate", "dt=0.001", "hydra.run.dir=run")
    assert proc.returncode == 0, proc.stderr[-2000:]
    row = pd.read_parquet(tmp_path / "run" / "evaluation.parquet").iloc[0]
    assert row["finite"] and np.isfinite(row["score"])


def test_default_limit_follows_the_address_space_cap():
    code = (
        "import resource; resource.setrlimit(resource.RLIMIT_AS, (2**31, 2**31)); "
        "from gaitlab import limits; print(limits.memory_limit(None)[0])"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert 0 < float(out.stdout) < 0.5 * 2**31
    assert limits.memory_limit(2.5) == (2.5e9, "set by memory_limit_gb")


def test_long_walk_profile_needs_memory_linear_in_its_length(robot):
    """A walk of 501 steps (50,071 samples): its R profile stays within 50 MB."""
    import tracemalloc

    from gaitlab.generators import ModifiedCPG
    from gaitlab.transitions import smooth_steps
    from gaitlab.walking import walk_profile

    generator = ModifiedCPG()
    rng = np.random.default_rng(0)
    rows = rng.uniform(0, 1, (501, 4))
    t = 0.01 * np.arange(70 + 500 * 100 + 1)
    tracemalloc.start()
    profile = walk_profile(generator, t, rows)
    peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    assert peak < 50e6  # all transitions at once would take 3 x 8 x 500 x 50071 B = 601 MB
    # It agrees with all transitions at once (on a short walk).
    short = 0.01 * np.arange(70 + 30 * 100 + 1)
    odd = (np.arange(31) % 2 == 1)[:, None]
    right = np.where(odd, rows[:31, :2], rows[:31, 2:])
    switches = generator.t2 + 0.5 * generator.period * np.arange(30)
    whole = smooth_steps(short, switches, right[:, 0][None, :], generator.transition)
    np.testing.assert_allclose(profile.value[0, 0, : short.size], whole[0][0], atol=1e-12)
    np.testing.assert_allclose(profile.d2[0, 0, : short.size], whole[2][0], atol=1e-9)


# -- file-system faults ------------------------------------------------------------------------


def read_only(directory: Path) -> tuple:
    """Make ``directory`` read-only for the CLI: chmod, or (as root, who ignores modes) a
    read-only bind mount in a private mount namespace. Returns the command prefix."""
    if os.geteuid() != 0:
        directory.chmod(0o555)
        return ()
    if shutil.which("unshare") is None:
        pytest.skip("running as root without unshare: cannot make a directory read-only")
    probe = subprocess.run(["unshare", "-m", "true"], capture_output=True, check=False)
    if probe.returncode != 0:
        pytest.skip("running as root where mount namespaces are not allowed")
    script = 'mount --bind "$0" "$0" && mount -o remount,bind,ro "$0" && exec "$@"'
    return ("unshare", "-m", "sh", "-c", script, str(directory))


@pytest.mark.parametrize("where", ["cwd", "run_dir", "sweep_dir"])
def test_read_only_directories(tmp_path, where):
    target = tmp_path / "locked"
    target.mkdir()
    prefix = read_only(target)
    args = {
        "cwd": ["task=evaluate"],
        "run_dir": ["task=evaluate", f"hydra.run.dir={target}/run"],
        "sweep_dir": ["-m", "seed=0,1", f"hydra.sweep.dir={target}"],
    }[where]
    cwd = target if where == "cwd" else tmp_path
    line = one_error_line(run_capped(cwd, *args, prefix=prefix))
    verb = "write into" if where == "sweep_dir" else "create"
    assert f"cannot {verb} {target}" in line, line
    assert "Read-only file system" in line or "Permission denied" in line, line
    assert result_files(target) == []


def test_name_too_long(tmp_path):
    long = "d" * 300
    line = one_error_line(run_capped(tmp_path, "task=evaluate", f"hydra.run.dir={long}/run"))
    assert "File name too long" in line and "255 bytes" in line
    assert list(tmp_path.iterdir()) == []


def test_full_disk_leaves_no_partial_files(tmp_path):
    # A 20 kB file-size cap: Hydra's records fit, the Parquet tables do not.
    line = one_error_line(run_capped(tmp_path, "task=evaluate", "hydra.run.dir=run", fsize=20_000))
    assert "cannot write" in line and ".parquet: " in line and "File too large" in line
    assert result_files(tmp_path / "run") == []
    assert not list((tmp_path / "run").glob(".*.tmp"))


def test_unwritable_results_dir_stops_the_sweep(tmp_path):
    sweep = tmp_path / "sweep"
    (sweep / "results").mkdir(parents=True)
    prefix = read_only(sweep / "results")
    proc = run_capped(
        tmp_path,
        "-m",
        "seed=0,1",
        "optimizer.generations=2",
        "optimizer.pop_size=6",
        f"hydra.sweep.dir={sweep}",
        prefix=prefix,
    )
    assert proc.returncode != 0
    assert "Traceback" not in proc.stderr
    errors = [line for line in proc.stderr.splitlines() if line.startswith("gaitlab: error:")]
    assert len(errors) == 1, proc.stderr[-2000:]  # the sweep's; the job's is "job failed"
    assert f"cannot write {sweep / 'results'}" in errors[0], proc.stderr[-2000:]
    assert list((sweep / "results").iterdir()) == []
    assert list((sweep / "history").glob("*.parquet")) == []  # no history without its result


# -- write_atomic ----------------------------------------------------------------------------


def test_write_atomic_errors_name_the_path(tmp_path):
    blocker = tmp_path / "file"
    blocker.write_text("x")
    with pytest.raises(OutputError, match=f"^cannot create {blocker}/sub: Not a directory"):
        write_parquet(pd.DataFrame({"a": [1]}), blocker / "sub" / "out.parquet")

    def fail(tmp: Path) -> None:
        tmp.write_text("partial")
        raise OSError(28, "No space left on device")

    with pytest.raises(OutputError, match="out.txt: No space left on device .the disk is full"):
        write_atomic(tmp_path / "out.txt", fail)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["file"]


def test_a_failed_block_puts_back_the_files_it_replaced(tmp_path):
    """A file a failed block replaced that it had not written (a user's, an earlier run's)
    is put back as it was; one it wrote itself and then replaced is removed; after a block
    that succeeds the new file stays and no kept link is left."""
    theirs, ours = tmp_path / "ablation.csv", tmp_path / "new.csv"
    theirs.write_text("the user's table")
    with pytest.raises(RuntimeError), recording_writes(tmp_path) as written:
        try:
            write_atomic(theirs, lambda tmp: tmp.write_text("the run's"))
            write_atomic(ours, lambda tmp: tmp.write_text("first"))
            write_atomic(ours, lambda tmp: tmp.write_text("second"))
            assert theirs.read_text() == "the run's"
            raise RuntimeError("the run fails")
        except BaseException:
            remove_written(written)
            raise
    assert theirs.read_text() == "the user's table"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["ablation.csv"]
    with recording_writes(tmp_path):
        write_atomic(theirs, lambda tmp: tmp.write_text("the run's"))
    assert theirs.read_text() == "the run's"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["ablation.csv"]


def test_analyze_that_fails_leaves_the_users_files_in_its_run_dir(tmp_path, run_cli):
    """A run directory holding the user's own ablation.csv and convergence.png, where the
    run cannot write ablation.md (a directory there): one line, and the user's files are as
    they were."""
    sweep = tmp_path / "s"
    done = run_cli(
        tmp_path, "-m", "seed=0,1", "optimizer.generations=2", "optimizer.pop_size=6",
        "progress=false", f"hydra.sweep.dir={sweep}",
    )  # fmt: skip
    assert done.returncode == 0, done.stderr
    out = tmp_path / "a"
    (out / "ablation.md").mkdir(parents=True)
    (out / "ablation.csv").write_text("mine")
    (out / "convergence.png").write_bytes(b"my figure")
    proc = run_cli(tmp_path, "task=analyze", f"analyze.sweeps=[{sweep}]", f"hydra.run.dir={out}")
    assert proc.returncode != 0 and "Traceback" not in proc.stderr
    assert (out / "ablation.csv").read_text() == "mine"
    assert (out / "convergence.png").read_bytes() == b"my figure"
    assert not [p for p in out.iterdir() if p.name.endswith(".kept")]


def test_a_run_that_fails_puts_back_hydras_files_of_the_run_before(tmp_path, run_cli):
    """Hydra rewrites a run directory's .hydra/*.yaml before the job starts: a run that then
    fails puts back those of the run before, so that they still describe the results there;
    one that succeeds keeps its own, with no hidden copies left."""
    out = tmp_path / "a"
    assert run_cli(tmp_path, "task=evaluate", f"hydra.run.dir={out}").returncode == 0
    hydra = {p.name: p.read_text() for p in (out / ".hydra").iterdir()}
    (out / "evaluation.parquet").unlink()
    (out / "evaluation.parquet").mkdir()  # the second run cannot write its result
    proc = run_cli(tmp_path, "task=evaluate", "generator=original", f"hydra.run.dir={out}")
    assert proc.returncode != 0 and "Traceback" not in proc.stderr
    assert {p.name: p.read_text() for p in (out / ".hydra").iterdir()} == hydra
    (out / "evaluation.parquet").rmdir()
    proc = run_cli(tmp_path, "task=evaluate", "generator=original", f"hydra.run.dir={out}")
    assert proc.returncode == 0, proc.stderr
    assert "generator=original" in (out / ".hydra" / "overrides.yaml").read_text()
    assert sorted(p.name for p in (out / ".hydra").iterdir()) == sorted(hydra)


def test_hard_links_out_of_the_directory_are_never_written_through(tmp_path, run_cli):
    """Hydra appends to the log in place, and wrote multirun.yaml in place: a hard link to
    a file outside would have changed it. The log is refused; multirun.yaml is replaced by
    a new file (and an earlier sweep's is put back when a sweep fails)."""
    outside = tmp_path / "outside.txt"
    outside.write_text("precious")
    run = tmp_path / "run"
    run.mkdir()
    os.link(outside, run / "gaitlab.log")
    line = one_error_line(run_cli(tmp_path, "task=evaluate", f"hydra.run.dir={run}"))
    assert f"{run / 'gaitlab.log'} has 2 names (hard links)" in line, line
    sweep = tmp_path / "sweep"
    sweep.mkdir()
    os.link(outside, sweep / "multirun.yaml")
    args = ("-m", "seed=0", "optimizer.generations=2", "progress=false")
    assert run_cli(tmp_path, *args, f"hydra.sweep.dir={sweep}").returncode == 0
    assert outside.read_text() == "precious"
    assert "seed=0" in (sweep / "multirun.yaml").read_text()
    # A sweep that fails (a job cannot write its result) puts the earlier one back.
    before = (sweep / "multirun.yaml").read_text()
    (job,) = [path for path in sweep.iterdir() if path.name.startswith("sade-")]
    (sweep / "results" / f"{job.name}.parquet").unlink()
    (sweep / "results" / f"{job.name}.parquet").mkdir()
    proc = run_cli(tmp_path, *args, "hydra.sweeper.max_batch_size=1", f"hydra.sweep.dir={sweep}")
    assert proc.returncode != 0 and "Traceback" not in proc.stderr
    assert (sweep / "multirun.yaml").read_text() == before
    assert not [p for p in sweep.iterdir() if p.name.endswith(".kept")]


@pytest.mark.parametrize("name", ["foo", "gaitlab"])
def test_a_run_never_logs_through_a_link_named_as_its_log(tmp_path, run_cli, name):
    """The job's log is <hydra.job.name>.log: a link of that name in the run directory is
    refused in one line, and nothing is written through it; a name with a path is refused."""
    run, victim = tmp_path / "run", tmp_path / "victim"
    run.mkdir()
    victim.touch()
    (run / f"{name}.log").symlink_to(victim)
    args = ("task=evaluate", f"hydra.job.name={name}", f"hydra.run.dir={run}")
    line = one_error_line(run_cli(tmp_path, *args))
    assert f"{run / name}.log is a symbolic link" in line, line
    assert victim.stat().st_size == 0
    line = one_error_line(run_cli(tmp_path, "task=evaluate", "hydra.job.name=../evil"))
    assert "hydra.job.name = '../evil'; allowed: a plain file name" in line, line
    line = one_error_line(run_cli(tmp_path, "task=evaluate", "hydra.job.name='caf\udce9'"))
    assert "hydra.job.name = 'caf\\udce9' is not UTF-8 text" in line, line


@pytest.mark.parametrize("name", ["gaitlab.log", ".hydra/config.yaml"])
@pytest.mark.parametrize("kind", ["directory", "fifo"])
def test_a_file_hydra_writes_that_is_no_regular_file_is_one_line(tmp_path, run_cli, kind, name):
    """A directory or FIFO where the job's log or Hydra's ``.hydra`` files go (Hydra would
    raise, or wait for a reader for ever) is refused in one line, in a run directory, a
    sweep's job's and, for ``multirun.yaml``, the sweep's."""
    make = os.mkfifo if kind == "fifo" else os.mkdir
    run = tmp_path / "run"
    (run / ".hydra").mkdir(parents=True)
    make(run / name)
    line = one_error_line(run_cli(tmp_path, "task=evaluate", f"hydra.run.dir={run}"))
    assert f"{run / name} is not a regular file" in line, line
    sweep = tmp_path / "sweep"
    args = ("-m", "seed=0", "optimizer.generations=2", "progress=false")
    assert run_cli(tmp_path, *args, f"hydra.sweep.dir={sweep}").returncode == 0
    (job,) = [path for path in sweep.iterdir() if path.name.startswith("sade-")]
    (job / name).unlink()
    make(job / name)
    (sweep / "results" / f"{job.name}.parquet").unlink()
    proc = run_cli(tmp_path, *args, f"hydra.sweep.dir={sweep}")
    assert proc.returncode == 1 and "Traceback" not in proc.stderr
    assert f"{job / name} is not a regular file" in proc.stderr.splitlines()[-1]
    (sweep / "multirun.yaml").unlink()
    make(sweep / "multirun.yaml")
    line = one_error_line(run_cli(tmp_path, *args, f"hydra.sweep.dir={sweep}"))
    assert f"{sweep / 'multirun.yaml'} is not a regular file" in line, line


def test_an_output_path_that_is_no_utf8_text_is_one_line(tmp_path, run_cli):
    """A run directory with a byte that is no UTF-8 (its tables could not hold the path)."""
    name = os.fsdecode(b"o_\xff")
    line = one_error_line(run_cli(tmp_path, "task=evaluate", f"hydra.run.dir='{name}'"))
    assert "the path is not UTF-8 text" in line, line
    assert list(tmp_path.iterdir()) == []


def _dead_pid() -> int:
    proc = subprocess.Popen([sys.executable, "-c", "pass"])
    proc.wait()
    return proc.pid


def test_stale_temporaries_are_removed_by_the_next_write(tmp_path):
    host = _host()
    dead = tmp_path / f".out.parquet.{host}.{_dead_pid()}.abc.tmp"
    alive = tmp_path / f".out.parquet.{host}.{os.getpid()}.def.tmp"
    old_remote = tmp_path / ".out.parquet.otherhost.1.ghi.tmp"
    new_remote = tmp_path / ".out.parquet.otherhost.2.jkl.tmp"
    other_name = tmp_path / f".other.parquet.{host}.{_dead_pid()}.mno.tmp"
    for path in (dead, alive, old_remote, new_remote, other_name):
        path.write_bytes(b"")
    past = time.time() - STALE_AFTER_S - 60
    os.utime(old_remote, (past, past))
    write_parquet(pd.DataFrame({"a": [1]}), tmp_path / "out.parquet")
    left = {p.name for p in tmp_path.iterdir()}
    assert left == {"out.parquet", alive.name, new_remote.name, other_name.name}


def test_sigkill_during_a_write_is_cleaned_by_the_rerun(tmp_path):
    target = tmp_path / "results" / "job.parquet"
    code = (
        "import sys, time; from pathlib import Path; from gaitlab.io import write_atomic\n"
        "def slow(tmp):\n"
        "    tmp.write_bytes(b'half'); print('writing', flush=True); time.sleep(60)\n"
        f"write_atomic(Path({str(target)!r}), slow)\n"
    )
    proc = subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE, text=True)
    assert proc.stdout.readline().strip() == "writing"
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    assert len(list(target.parent.glob(".job.parquet.*.tmp"))) == 1 and not target.exists()
    write_parquet(pd.DataFrame({"a": [1]}), target)
    assert [p.name for p in target.parent.iterdir()] == ["job.parquet"]


# -- a run removes only what it wrote; it never writes through a link -----------------------


def test_a_failed_run_removes_only_the_files_it_wrote(tmp_path, monkeypatch, capsys):
    """Files another process creates in the run directory while a run fails are kept; the
    run's own files go (by its record of them, not by comparing directory listings)."""
    from gaitlab import cli
    from gaitlab.tasks import evaluate

    run_dir = tmp_path / "run"
    run_dir.mkdir()
    (run_dir / "earlier.parquet").write_bytes(b"an earlier run's")

    def fails_half_way(plan, out_dir):
        write_parquet(pd.DataFrame({"a": [1]}), out_dir / "evaluation.parquet")
        write_parquet(pd.DataFrame({"a": [1]}), out_dir / "plots" / "one.parquet")
        (out_dir / "notes.txt").write_text("another process's")  # created meanwhile
        (out_dir / "thesis").mkdir()
        (out_dir / "thesis" / "chapter1.tex").write_text("written meanwhile")
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(evaluate, "run", fails_half_way)
    monkeypatch.chdir(tmp_path)
    with pytest.raises(SystemExit) as info:
        cli.main(["task=evaluate", f"hydra.run.dir={run_dir}"])
    assert info.value.code == 1
    assert "No space left on device" in capsys.readouterr().err
    left = sorted(p.relative_to(run_dir).as_posix() for p in run_dir.rglob("*"))
    left = [p for p in left if not p.startswith(".hydra") and p != "gaitlab.log"]
    assert left == ["earlier.parquet", "notes.txt", "thesis", "thesis/chapter1.tex"]


def test_a_live_process_temporary_is_never_removed_by_a_job(tmp_path):
    """A sweep job removes the temporaries of killed writes of its files, never one that a
    running process (an identical sweep into the same directory) is writing."""
    sweep = tmp_path / "sweep"
    sleeper = subprocess.Popen([sys.executable, "-c", "import time; time.sleep(60)"])
    try:
        args = ["-m", "seed=0", "optimizer.generations=1", "optimizer.pop_size=6"]
        first = run_capped(tmp_path, *args, f"hydra.sweep.dir={sweep}", "progress=false")
        assert first.returncode == 0, first.stderr[-2000:]
        (result,) = (sweep / "results").glob("*.parquet")
        result.unlink()  # the job runs again
        live = result.parent / f".{result.name}.{_host()}.{sleeper.pid}.abcdefgh.tmp"
        dead = result.parent / f".{result.name}.{_host()}.{_dead_pid()}.ijklmnop.tmp"
        live.write_bytes(b"being written")
        dead.write_bytes(b"killed half-way")
        again = run_capped(tmp_path, *args, f"hydra.sweep.dir={sweep}", "progress=false")
        assert again.returncode == 0, again.stderr[-2000:]
        assert live.exists() and not dead.exists() and result.exists()
    finally:
        sleeper.kill()
        sleeper.wait()


def test_two_identical_sweeps_into_one_directory(tmp_path):
    """Started together into one directory, both exit 0 and each job's result is there
    once, the same to the last bit as a single sweep's (but for the wall time)."""
    args = ["-m", "seed=0-3", "optimizer.generations=5", "optimizer.pop_size=8", "progress=false"]

    def start(sweep: Path) -> subprocess.Popen:
        env = {k: v for k, v in os.environ.items() if k != "HYDRA_FULL_ERROR"}
        env.update(OPENBLAS_NUM_THREADS="1")
        return subprocess.Popen(
            [sys.executable, "-m", "gaitlab.cli", *args, f"hydra.sweep.dir={sweep}"],
            cwd=tmp_path,
            env=env,
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
        )

    together = [start(tmp_path / "shared"), start(tmp_path / "shared")]
    outputs = [proc.communicate(timeout=120) for proc in together]
    for proc, (_, err) in zip(together, outputs, strict=True):
        assert proc.returncode == 0, err[-2000:]
        assert "Traceback" not in err
    single = start(tmp_path / "single")
    assert single.wait(timeout=120) == 0
    shared = sorted((tmp_path / "shared" / "results").iterdir())
    alone = sorted((tmp_path / "single" / "results").iterdir())
    assert [p.name for p in shared] == [p.name for p in alone] and len(alone) == 4
    for a, b in zip(shared, alone, strict=True):
        pd.testing.assert_frame_equal(
            pd.read_parquet(a).drop(columns="wall_s"), pd.read_parquet(b).drop(columns="wall_s")
        )
    assert not list((tmp_path / "shared").rglob("*.tmp"))
    assert not (tmp_path / "shared" / "failed").exists() or not any(
        (tmp_path / "shared" / "failed").iterdir()
    )


def test_writes_never_follow_a_link_out_of_the_output_directory(tmp_path):
    from gaitlab.io import recording_writes

    outside = tmp_path / "outside"
    outside.mkdir()
    sweep = tmp_path / "sweep"
    sweep.mkdir()
    (sweep / "results").symlink_to(outside)
    line = one_error_line(
        run_capped(tmp_path, "-m", "seed=0", "optimizer.generations=1", f"hydra.sweep.dir={sweep}")
    )
    assert f"{sweep / 'results'} is a symbolic link" in line
    run = tmp_path / "run"
    run.mkdir()
    (run / ".hydra").symlink_to(outside)
    line = one_error_line(run_capped(tmp_path, "task=evaluate", f"hydra.run.dir={run}"))
    assert f"{run / '.hydra'} is a symbolic link" in line
    (sweep / "simulation").symlink_to(outside)  # as task=simulate writes into a handed sweep
    with pytest.raises(OutputError, match="simulation is a symbolic link"):
        write_parquet(pd.DataFrame({"a": [1]}), sweep / "simulation" / "key.parquet")
    with recording_writes(tmp_path), pytest.raises(OutputError, match="is a symbolic link"):
        write_parquet(pd.DataFrame({"a": [1]}), sweep / "simulation" / "deeper" / "k.parquet")
    assert list(outside.iterdir()) == []


@pytest.mark.parametrize("name", [".hydra", "gaitlab.log"])
def test_a_sweep_job_never_writes_through_a_link_in_its_directory(tmp_path, run_cli, name):
    """A job directory of a handed sweep whose .hydra or gaitlab.log is a link out of it:
    the job fails in one line with its failed/ record, nothing is written outside."""
    outside = tmp_path / "outside"
    outside.mkdir()
    sweep = tmp_path / "sweep"
    args = ("-m", "seed=0", "optimizer.generations=2", "progress=false", f"hydra.sweep.dir={sweep}")
    assert run_cli(tmp_path, *args).returncode == 0
    (job,) = [p for p in sweep.iterdir() if p.name.startswith("sade-")]
    shutil.rmtree(sweep / "results")  # the job incomplete, so that it runs again
    target = outside / "log.txt" if name == "gaitlab.log" else outside
    if name == "gaitlab.log":
        target.touch()
    path = job / name
    if path.is_dir():
        shutil.rmtree(path)
    else:
        path.unlink()
    path.symlink_to(target)
    proc = run_cli(tmp_path, *args)
    assert proc.returncode != 0 and "Traceback" not in proc.stderr, proc.stderr
    lines = proc.stderr.splitlines()
    failed = [line for line in lines if line.startswith("gaitlab: job failed:")]
    assert f"{path} is a symbolic link" in failed[0], lines
    assert len([line for line in lines if line.startswith("gaitlab: error:")]) == 1, lines
    assert (sweep / "failed" / f"{job.name}.json").is_file()
    assert [p.name for p in outside.iterdir()] == (["log.txt"] if name == "gaitlab.log" else [])
    if name == "gaitlab.log":
        assert target.stat().st_size == 0  # no log line through the link


@pytest.mark.parametrize("masked_where", ["composition", "job"])
def test_an_interrupt_hidden_by_a_clean_up_error_is_still_the_interrupted_line(
    tmp_path, monkeypatch, capsys, masked_where
):
    """A SIGINT whose unwinding a library's clean-up breaks (OmegaConf's node construction
    raises AttributeError from its ``finally``) still ends with the interrupted line and
    exit 130, whether the error escapes or is worded as a composition error."""
    from hydra.errors import ConfigCompositionException

    from gaitlab import cli
    from gaitlab.tasks import evaluate

    def interrupted_then_broken(*args, **kwargs):
        try:
            os.kill(os.getpid(), signal.SIGINT)  # gaitlab's handler raises Interrupted here
        finally:
            if masked_where == "composition":
                raise ConfigCompositionException("'NoneType' object has no attribute")
            raise AttributeError("'NoneType' object has no attribute '_invalidate_flags_cache'")

    target = (cli, "register_configs") if masked_where == "composition" else (evaluate, "run")
    monkeypatch.setattr(*target, interrupted_then_broken)
    monkeypatch.chdir(tmp_path)
    with pytest.raises(SystemExit) as info:
        cli.main(["task=evaluate", "hydra.run.dir=run"])
    assert info.value.code == 130
    assert capsys.readouterr().err.strip().splitlines() == [ONE_JOB_INTERRUPTED]
    assert signal.getsignal(signal.SIGINT) is signal.default_int_handler  # given back


def _gaitlab_process(cwd: Path, *overrides: str, **popen: Any) -> subprocess.Popen:
    """``gaitlab *overrides`` in a process of its own (a user's shell: no HYDRA_FULL_ERROR),
    its output piped."""
    env = {k: v for k, v in os.environ.items() if k != "HYDRA_FULL_ERROR"}
    code = "from gaitlab.console import main; main()"
    return subprocess.Popen(
        [sys.executable, "-c", code, *overrides],
        cwd=cwd,
        env=env,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        **popen,
    )


def test_a_command_started_with_sigint_ignored_keeps_ignoring_it(tmp_path):
    """As a non-interactive shell's `gaitlab ... &`: SIGINT does not stop the command,
    SIGTERM still does, with the interrupted line."""
    proc = _gaitlab_process(
        tmp_path,
        "optimizer.generations=100000",
        "hydra.run.dir=run",
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_IGN),
    )
    try:
        deadline = time.monotonic() + 60
        while not (tmp_path / "run" / ".hydra").exists() and time.monotonic() < deadline:
            time.sleep(0.05)
        proc.send_signal(signal.SIGINT)
        time.sleep(0.5)
        assert proc.poll() is None
        proc.send_signal(signal.SIGTERM)
        _, err = proc.communicate(timeout=60)
    finally:
        proc.kill()
    assert proc.returncode == 143, err[-2000:]
    assert err.strip().splitlines()[-1:] == [ONE_JOB_INTERRUPTED]


@pytest.mark.parametrize(("signum", "delay"), [(signal.SIGINT, 0.6), (signal.SIGTERM, 0.3)])
def test_a_stop_signal_during_start_up_is_the_interrupted_line(tmp_path, signum, delay):
    """SIGINT or SIGTERM while the command imports and composes (after the interpreter's
    own start): the interrupted line and exit 130 or 143, no traceback, no directory (a
    SIGTERM during the imports ended the command without a word)."""
    proc = _gaitlab_process(tmp_path, "task=evaluate", "hydra.run.dir=run")
    time.sleep(delay)
    proc.send_signal(signum)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 128 + signum, err[-2000:]
    assert err.strip().splitlines() == [ONE_JOB_INTERRUPTED]
    assert not (tmp_path / "run").exists()


def test_a_sweep_stopped_during_start_up_does_not_count_one_job(tmp_path):
    """A sweep stopped while it starts (before gaitlab's sweeper counted its jobs) says so,
    not "0 of 1 jobs" (a single run's count); once counted, its jobs are counted."""
    proc = _gaitlab_process(tmp_path, "-m", "seed=0,1", "optimizer.generations=2")
    time.sleep(0.6)
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 130, err[-2000:]
    assert err.strip().splitlines()[-1] in (
        f"gaitlab: {interrupted_message(sweep=True)}",
        f"gaitlab: {interrupted_message(0, 2)}",
    ), err[-2000:]


@pytest.mark.parametrize(
    ("argv", "sweep"),
    [
        (["-m", "seed=0-1"], True),
        (["seed=0-1", "--multirun"], True),
        (["--multi", "seed=0-1"], True),
        (["seed=0"], False),
        (["hydra.job.name=-m", "--cfg", "job"], False),
    ],
)
def test_a_sweep_command_is_known_by_its_flag(argv, sweep):
    assert is_sweep_command(argv) is sweep
    line = interrupted_message(sweep=sweep)
    assert ("0 of 1 jobs" in line) is not sweep and line.endswith(
        "rerun the same command to resume"
    )


def test_a_terminal_that_cannot_show_a_path_gets_it_escaped(tmp_path):
    """With stdout and stderr in ASCII (PYTHONIOENCODING=ascii), a run into a non-ASCII
    directory succeeds and shows the path escaped, with no logging error."""
    env = {k: v for k, v in os.environ.items() if k != "HYDRA_FULL_ERROR"}
    env["PYTHONIOENCODING"] = "ascii"
    code = "from gaitlab.console import main; main()"
    command = [sys.executable, "-c", code, "task=evaluate", 'hydra.run.dir="é_run"']
    proc = subprocess.run(command, cwd=tmp_path, env=env, capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr[-2000:]
    assert "Logging error" not in proc.stderr and "Traceback" not in proc.stderr
    assert (tmp_path / "é_run" / "evaluation.parquet").is_file()
    assert "\\xe9_run" in proc.stdout + proc.stderr
