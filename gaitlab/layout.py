"""Where runs and sweeps put their files: config hash, job key, per-job and sweep paths.

The one place that names a run's files, used by the writer (``task=optimize``) and the
readers (``gaitlab.analysis``, ``task=report``). A sweep directory holds::

    <sweep>/<job key>/                one directory per job (.hydra/, gaitlab.log, its files)
    <sweep>/results/<job key>.parquet one summary row per completed job (written last)
    <sweep>/history/<job key>.parquet per-generation rows of that job
    <sweep>/failed/<job key>.json     jobs that raised (removed when the job completes)
    <sweep>/results.parquet           every results/ row in one table, all columns of all
                                      configs (rewritten by gaitlab's sweeper as it ends)

The job key ``<optimizer>-<generator>-seed<seed>-<config hash>`` (``<task>-<config hash>``
for tasks other than optimize) names a job by everything that can change its result, so a
rerun of the same job finds its own directory and files again and a different job never
reuses them. Hydra's ``hydra.sweep.subdir`` is set to it through the ``gaitlab_job_key``
resolver (conf/config.yaml).
"""

from __future__ import annotations

import hashlib
import json
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from omegaconf import DictConfig, OmegaConf

#: Config keys that do not change a run's result (left out of its hash).
PRESENTATION_KEYS = ("progress", "progress_every", "plots", "memory_limit_gb")
#: The columns naming a run, in the order of its key.
IDENTITY = ("optimizer", "generator", "seed", "config_hash")


def config_hash(cfg: DictConfig | dict[str, Any], leave_out: tuple[str, ...] = ()) -> str:
    """A stable hash of everything in the config that can change the result (but the
    top-level keys ``leave_out``)."""
    keys = [k for k in cfg if k not in ("hydra", *PRESENTATION_KEYS, *leave_out)]
    if OmegaConf.is_config(cfg):
        container = OmegaConf.to_container(OmegaConf.masked_copy(cfg, keys), resolve=True)
    else:
        container = {k: cfg[k] for k in keys}
    text = json.dumps(container, sort_keys=True, default=str)
    return hashlib.sha256(text.encode()).hexdigest()[:16]


def setup_hash(cfg: DictConfig | dict[str, Any]) -> str:
    """The config hash without the seed: one value for all the seeds of one setup, so that
    analysis pools exactly the runs whose configs agree but for the seed."""
    return config_hash(cfg, leave_out=("seed",))


def job_key(optimizer: Any, generator: Any, seed: Any, digest: str) -> str:
    """The key of an optimisation job: its results/history/failed file names and directory."""
    return f"{optimizer}-{generator}-seed{int(seed)}-{digest}"


def config_job_key(cfg: DictConfig, choices: dict[str, Any]) -> str:
    """The job key of a composed config (``choices``: Hydra's runtime group choices)."""
    digest = config_hash(cfg)
    task = cfg.get("task", "optimize")
    if task != "optimize":
        return f"{task}-{digest}"
    return job_key(choices.get("optimizer"), choices.get("generator"), cfg.seed, digest)


def _resolve_job_key(*, _root_: DictConfig) -> str:
    return config_job_key(_root_, dict(_root_.hydra.runtime.choices))


OmegaConf.register_new_resolver("gaitlab_job_key", _resolve_job_key, replace=True)


@dataclass(frozen=True)
class SweepPaths:
    """A job's files in its sweep directory."""

    results: Path
    history: Path
    failed: Path

    @classmethod
    def of(cls, sweep: Path, key: str) -> SweepPaths:
        """The results/, history/ and failed/ files of the job ``key`` in ``sweep``."""
        sweep = Path(sweep)
        return cls(
            sweep / "results" / f"{key}.parquet",
            sweep / "history" / f"{key}.parquet",
            sweep / "failed" / f"{key}.json",
        )


def results_table(sweep: Path) -> Path:
    """The file holding every row of the sweep's results/ files as one table."""
    return Path(sweep) / "results.parquet"


def results_table_lock(sweep: Path) -> Path:
    """The lock file (``gaitlab.io.exclusive``) of the sweep's ``results_table``."""
    return Path(sweep) / ".results.parquet.lock"


def sweep_files(sweep: Path) -> tuple[list[Path], list[Path], list[Path]]:
    """The results, history and failed files of a sweep directory, sorted."""
    sweep = Path(sweep)
    return (
        sorted((sweep / "results").glob("*.parquet")),
        sorted((sweep / "history").glob("*.parquet")),
        sorted((sweep / "failed").glob("*.json")),
    )


def job_dirs(sweep: Path) -> list[Path]:
    """Every launched job's directory in a sweep (any subdirectory with .hydra/config.yaml)."""
    return sorted(p for p in Path(sweep).iterdir() if (p / ".hydra" / "config.yaml").is_file())


class JobScore(float):
    """A job's best score (what Hydra's sweepers optimise) that also says how the job ended:
    ``status`` is "complete" (it ran) or "skipped" (a complete result was already there)."""

    status: str

    def __new__(cls, value: float, status: str) -> JobScore:
        score = super().__new__(cls, value)
        score.status = status
        return score

    def __reduce__(self) -> tuple[Any, tuple[float, str]]:
        return (JobScore, (float(self), self.status))
