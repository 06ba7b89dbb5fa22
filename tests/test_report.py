"""task=report builds the paper's Sections 6.1-6.7 from a fresh directory, then reuses them."""

from __future__ import annotations

import subprocess
import sys

import pandas as pd
import pytest
from conftest import one_error_line

from gaitlab.errors import UserError
from gaitlab.plots.notes import gait_figure_numbers, walk_figure_numbers
from gaitlab.tasks import report


def test_report_builds_then_reuses(tmp_path, run_cli) -> None:
    target = tmp_path / "report"
    args = ("task=report", "report.seeds=1", "report.launcher=basic", f"report.dir={target}")
    first = run_cli(tmp_path, *args, timeout=600)
    assert first.returncode == 0, first.stderr
    report = (target / "report.md").read_text()
    for heading in (
        "Section 6.1-6.4",
        "Section 6.5",
        "Section 6.6",
        "Section 6.7",
        "Where gaitlab agrees with the paper",
    ):
        assert heading in report
    assert "| score | -1163.5 | -1163.887 |" in report  # the paper's vector, dt = 0.01 s
    assert "(Table 4)" in report and "beside Table 5" in report
    for image in (
        "evaluate_modified/zmp.png",
        "walk_fis/zmp_step_changes.png",
        "step_lengths/r_factors.png",
        "analyze/convergence.png",
    ):
        assert f"({image})" in report and (target / image).is_file()
    assert "Report built in" in report and "report:" in first.stdout
    # Each caption quotes its own figure's data: Fig. 17 the original gait's landing.
    original = pd.read_parquet(target / "evaluate_original" / "trajectory.parquet")
    modified = pd.read_parquet(target / "evaluate_modified" / "trajectory.parquet")
    fig17 = next(line for line in report.splitlines() if line.startswith("*Fig. 17:"))
    assert gait_figure_numbers("landing.png", original) in fig17
    assert gait_figure_numbers("landing.png", modified) not in fig17
    walk = target / "walk_fis"
    fig29 = next(line for line in report.splitlines() if line.startswith("*Fig. 29:"))
    numbers = walk_figure_numbers(
        "walk_swing_height.png",
        pd.read_parquet(walk / "walk.parquet"),
        pd.read_parquet(walk / "walk_steps.parquet"),
    )
    assert numbers in fig29
    second = run_cli(tmp_path, *args, timeout=120)
    assert second.returncode == 0, second.stderr
    assert second.stdout.count("reusing") == 8
    # A reused part is read back checked: an edited score is one line, not "score nan".
    edited = target / "evaluate_modified" / "evaluation.parquet"
    frame = pd.read_parquet(edited)
    frame["score"] = float("nan")
    frame.to_parquet(edited, index=False)
    third = run_cli(tmp_path, *args, timeout=120)
    assert third.returncode == 2 and "Traceback" not in third.stderr, third.stderr
    assert f"gaitlab: error: {edited}: score = " in third.stderr, third.stderr


def test_a_part_is_reused_only_with_its_config(tmp_path, monkeypatch, caplog, request) -> None:
    """No marker files: a part's saved config decides, and another config reruns it in a
    cleared directory; each seed count has its own grid directory."""
    monkeypatch.chdir(tmp_path)
    caplog.set_level("INFO")
    plan = report.ReportPlan(root=tmp_path / "r", seeds=2, launcher="basic", seed=0)
    request.addfinalizer(plan.commands.close)
    out = report.part(plan, "ev", "evaluation.parquet", "task=evaluate")
    (out / "left_over.txt").write_text("from this config")
    report.part(plan, "ev", "evaluation.parquet", "task=evaluate")
    assert "ev: reusing" in caplog.text and (out / "left_over.txt").is_file()
    caplog.clear()
    report.part(plan, "ev", "evaluation.parquet", "task=evaluate", "generator=original")
    assert "reusing" not in caplog.text and not (out / "left_over.txt").exists()
    assert (out.with_name("ev.previous-1") / "left_over.txt").is_file()  # moved, not deleted
    assert pd.read_parquet(out / "evaluation.parquet").generator.item() == "original"
    assert not report.same_config(out, ["task=evaluate", "seed=0", "progress=false"])
    three = report.ReportPlan(root=tmp_path / "r", seeds=3, launcher="basic", seed=0)
    assert report.grid_dir(plan) != report.grid_dir(three)
    # A part that fails puts the directory it moved aside back in its place ...
    with pytest.raises(UserError, match="dt"):
        report.part(plan, "ev", "evaluation.parquet", "task=evaluate", "dt=-1")
    assert pd.read_parquet(out / "evaluation.parquet").generator.item() == "original"
    assert not out.with_name("ev.previous-2").exists()

    # ... also when interrupted after its run made its directory, which goes aside.
    def interrupted(*args: str) -> None:
        (out / ".hydra").mkdir(parents=True)
        raise KeyboardInterrupt

    monkeypatch.setattr(plan.commands, "run", interrupted)
    with pytest.raises(KeyboardInterrupt):
        report.part(plan, "ev", "evaluation.parquet", "task=evaluate", "generator=modified")
    assert pd.read_parquet(out / "evaluation.parquet").generator.item() == "original"
    assert (out.with_name("ev.failed-1") / ".hydra").is_dir()


def test_report_rejects_bad_settings(tmp_path, run_cli) -> None:
    proc = run_cli(tmp_path, "task=report", "report.seeds=0")
    assert proc.returncode != 0
    assert proc.stderr.strip().startswith("gaitlab: error: report.seeds")
    assert not (tmp_path / "outputs").exists()


@pytest.mark.parametrize("name", ["${oc.env:HOME}", "a,b", "x[1]", 'q"x', "b\\\\s", "(p)"])
def test_report_dir_that_hydra_would_read_as_syntax_is_refused(tmp_path, run_cli, name) -> None:
    """The report hands its directory to its commands on their command lines, where Hydra
    reads ``${...}`` (the environment's values, into paths and files) and commas, brackets
    and quotes as its syntax."""
    escaped = name.replace("${", "\\${")
    proc = run_cli(tmp_path, "task=report", f"report.dir='{tmp_path / escaped}'", "report.seeds=1")
    assert one_error_line(proc).startswith("gaitlab: error: report.dir = "), proc.stderr
    assert report.PLAIN_PATH in proc.stderr
    assert list(tmp_path.iterdir()) == []
    report.check_command_line_path(tmp_path / "a b" / "c-d_e.f")  # spaces are plain text


def test_commands_run_in_one_process_and_a_failure_names_its_command(tmp_path, monkeypatch):
    """The parts' commands share one child process; a failing one is a UserError with the
    command and its one-line error, and the process goes on with the next."""
    monkeypatch.chdir(tmp_path)
    commands = report.Commands()
    try:
        commands.run("task=evaluate", "hydra.run.dir=a")
        child = commands._process.pid
        with pytest.raises(UserError, match=r"`gaitlab optimizer.F=7` failed: .*optimizer.F"):
            commands.run("optimizer.F=7")
        commands.run("task=evaluate", "hydra.run.dir=b")
        assert commands._process.pid == child
    finally:
        commands.close()
    assert commands._process is None
    assert (tmp_path / "a" / "evaluation.parquet").is_file()
    assert (tmp_path / "b" / "evaluation.parquet").is_file()


@pytest.mark.skipif(sys.version_info < (3, 11), reason="safe-path mode is Python 3.11's")
def test_the_reports_child_never_imports_from_the_working_directory(tmp_path) -> None:
    """The report's commands run in ``python -m gaitlab.commands``, which would put the
    working directory first on sys.path; its environment starts it in safe-path mode."""
    (tmp_path / "planted.py").write_text("print('imported')")
    env = report.child_environment()
    command = [sys.executable, "-c", "import planted"]
    proc = subprocess.run(command, cwd=tmp_path, env=env, capture_output=True, text=True)
    assert proc.returncode == 1 and "No module named 'planted'" in proc.stderr
    assert "imported" not in proc.stdout
    unsafe = {k: v for k, v in env.items() if k != "PYTHONSAFEPATH"}
    proc = subprocess.run(command, cwd=tmp_path, env=unsafe, capture_output=True, text=True)
    assert proc.stdout == "imported\n"  # without it, the file would run
