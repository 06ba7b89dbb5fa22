"""The tutorial scripts in examples/ run on a tiny sweep and write their figures."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pandas as pd

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"


def test_explore_sweep(run_cli, tmp_path):
    sweep = tmp_path / "sweep"
    proc = run_cli(
        tmp_path,
        "-m",
        "optimizer=sade,de",
        "seed=0-1",
        "optimizer.pop_size=10",
        "optimizer.generations=5",
        "progress=false",
        f"hydra.sweep.dir={sweep}",
    )
    assert proc.returncode == 0, proc.stderr
    out = tmp_path / "figures"
    done = subprocess.run(
        [sys.executable, str(EXAMPLES / "explore_sweep.py"), str(sweep), "--out", str(out)],
        capture_output=True,
        text=True,
        check=False,
    )
    assert done.returncode == 0, done.stderr
    assert "median_score" in done.stdout and "best run:" in done.stdout
    for name in ("convergence.png", "best_stick_figure.png"):
        data = (out / name).read_bytes()
        assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 10_000, name
    assert len(pd.read_parquet(sweep / "results")) == 4
