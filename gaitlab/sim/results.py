"""Simulations of a sweep's best gaits, for task=analyze (pandas only; no MuJoCo needed).

``task=simulate "simulate.sweeps=[DIR]"`` writes ``DIR/simulation/<job key>.parquet`` (one
row: the job's key and its simulation summary, see gaitlab.records), the key being that of
the job's ``results/<key>.parquet``. ``attach_simulations`` adds their columns (prefixed
``sim_``) to a runs frame of gaitlab.analysis (matched on its ``key`` column), and
``gaitlab.analysis.simulation_statistics`` gives per group the fall rate with its 95 % Wilson
interval and the median distance walked (``ablation_table`` adds them when the columns are
there).
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import pandas as pd

from gaitlab.errors import UserError
from gaitlab.io import read_table

SIMULATION_DIR = "simulation"
#: The columns of a sweep's simulation file that the analysis reads.
SIMULATION_COLUMNS = ("key", "fell", "distance", "distance_ratio")


def simulation_path(sweep: str | Path, key: str) -> Path:
    """Where the simulation of job ``key`` of ``sweep`` is written."""
    return Path(sweep) / SIMULATION_DIR / f"{key}.parquet"


def load_simulations(sweeps: Sequence[str | Path]) -> pd.DataFrame:
    """Every DIR/simulation/*.parquet of the sweeps as one frame (one row per job), read
    back checked: each file with the columns the analysis reads (``SIMULATION_COLUMNS``)
    and rows of the job it is named after (another's would count that job twice and this
    one not at all), else a one-line UserError."""
    files = [f for s in sweeps for f in sorted((Path(s) / SIMULATION_DIR).glob("*.parquet"))]
    if not files:
        return pd.DataFrame(columns=["key"])
    frames = []
    for path in files:
        frame = read_table(path, SIMULATION_COLUMNS).to_pandas()
        others = sorted({str(key) for key in frame["key"]} - {path.stem})
        if others:
            raise UserError(
                f"{path}: its row is job {others[0]}, not {path.stem}; allowed: the "
                "simulation of the job the file is named after"
            )
        frames.append(frame)
    return pd.concat(frames, ignore_index=True)


def attach_simulations(runs: pd.DataFrame, sweeps: Sequence[str | Path]) -> pd.DataFrame:
    """``runs`` with the sim_* columns of each job's simulation (null where none)."""
    sims = load_simulations(sweeps)
    columns = {c: f"sim_{c}" for c in sims.columns if c != "key"}
    sims = sims.rename(columns=columns).drop_duplicates("key", keep="last")
    return runs.merge(sims, on="key", how="left")
