"""Explore a finished sweep with pandas: a results table, a convergence plot and the best
gait's stick figure, read straight from the sweep's Parquet files.

Run a sweep, then this script on its directory::

    gaitlab -m optimizer=sade,de seed=0-4 hydra.sweep.dir=outputs/my_sweep
    python examples/explore_sweep.py outputs/my_sweep

It writes ``convergence.png`` and ``best_stick_figure.png`` into the sweep directory (or
``--out``) and prints the median best score per optimizer and generator.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import pandas as pd
from hydra.utils import instantiate
from matplotlib.figure import Figure
from omegaconf import OmegaConf

from gaitlab.config import config_dir
from gaitlab.plots.gait import stick_figure_plot


def convergence_figure(history: pd.DataFrame) -> Figure:
    """Best score per generation: median across seeds with the interquartile band, one line
    per optimizer and generator."""
    fig = Figure(figsize=(7, 4.2), layout="constrained")
    ax = fig.add_subplot()
    for (optimizer, generator), group in history.groupby(["optimizer", "generator"]):
        by_generation = group.groupby("generation")["best"]
        median = by_generation.median()
        ax.fill_between(
            median.index, by_generation.quantile(0.25), by_generation.quantile(0.75), alpha=0.2
        )
        ax.plot(median.index, median, label=f"{optimizer} / {generator}")
    ax.set_yscale("symlog", linthresh=1000)
    ax.set_xlabel("generation")
    ax.set_ylabel("best score (median, IQR across seeds)")
    ax.grid(alpha=0.3)
    ax.legend()
    return fig


def best_job(sweep: Path, results: pd.DataFrame) -> Path:
    """The job directory of the sweep's best run (its summary has the best config hash)."""
    best = results.sort_values("score").iloc[0]
    for summary in sweep.glob("*/summary.parquet"):
        if pd.read_parquet(summary, columns=["config_hash"]).config_hash.item() == best.config_hash:
            return summary.parent
    raise SystemExit(f"no job directory in {sweep} holds the best run {best.config_hash}")


def main(argv: list[str] | None = None) -> list[Path]:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("sweep", type=Path, help="a sweep directory (hydra.sweep.dir)")
    parser.add_argument("--out", type=Path, help="where to write the figures (default: sweep)")
    args = parser.parse_args(argv)
    out = args.out or args.sweep
    out.mkdir(parents=True, exist_ok=True)

    results = pd.read_parquet(args.sweep / "results.parquet")  # one row per job
    history = pd.read_parquet(args.sweep / "history")  # one row per job and generation
    table = results.groupby(["optimizer", "generator"]).agg(
        runs=("score", "size"), feasible=("feasible", "sum"), median_score=("score", "median")
    )
    print(table.to_string())

    written = [out / "convergence.png", out / "best_stick_figure.png"]
    convergence_figure(history).savefig(written[0], dpi=110)
    job = best_job(args.sweep, results)
    trajectory = pd.read_parquet(job / "best_trajectory.parquet")
    robot_yaml = config_dir() / "robot" / f"{results.robot.iloc[0]}.yaml"  # the sweep's robot
    robot = instantiate(OmegaConf.load(robot_yaml), _convert_="all")
    stick_figure_plot(trajectory, robot).savefig(written[1], dpi=110)
    print(f"best run: {job}; figures: {', '.join(map(str, written))}")
    return written


if __name__ == "__main__":
    main()
