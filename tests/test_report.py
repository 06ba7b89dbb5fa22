"""task=report builds the paper's Sections 6.1-6.7 from a fresh directory, then reuses them."""

from __future__ import annotations

import pandas as pd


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
    second = run_cli(tmp_path, *args, timeout=120)
    assert second.returncode == 0, second.stderr
    assert second.stdout.count("reusing") == 8
    # Another seed count: the grid and everything built on it run again, in their own
    # directory; the parts that do not depend on it are reused.
    third = run_cli(tmp_path, *args, "report.seeds=2", timeout=600)
    assert third.returncode == 0, third.stderr
    assert "analyze: reusing" not in third.stdout and "grid: reusing" not in third.stdout
    assert "evaluate_modified: reusing" in third.stdout
    report = (target / "report.md").read_text()
    assert "seeds 0-1;" in report and "over 2 seed(s)" in report
    ablation = pd.read_parquet(target / "analyze" / "ablation.parquet")
    assert (ablation.n_runs == 2).all()


def test_report_rejects_bad_settings(tmp_path, run_cli) -> None:
    proc = run_cli(tmp_path, "task=report", "report.seeds=0")
    assert proc.returncode != 0
    assert proc.stderr.strip().startswith("gaitlab: error: report.seeds")
    assert not (tmp_path / "outputs").exists()
