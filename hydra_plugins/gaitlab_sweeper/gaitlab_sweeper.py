"""gaitlab's sweeper: Hydra's basic sweeper with integer ranges, counts and fast start-up.

Selected by ``hydra/sweeper: gaitlab`` in gaitlab's conf/config.yaml (so ``gaitlab -m``
uses it unless another sweeper is chosen). Against Hydra's basic sweeper it

* expands integer ranges ``key=a-b`` (inclusive): ``-m seed=0-9`` is ten jobs;
* does not compose every job's config before launching (the ``gaitlab`` callback has
  checked every distinct value already, see ``gaitlab.tasks.validation``), so a 100-job
  sweep starts at once;
* launches in batches (one job at a time with the basic launcher, ``n_jobs`` at a time
  with joblib, everything at once with other launchers, or ``max_batch_size``) and logs
  "job k of n done" as results come back, then a count of complete, skipped and failed
  jobs;
* keeps going when a job fails on its own input (it has written its ``failed/`` record),
  stops launching after a job fails to write its files (an OSError), and reports both as
  :class:`gaitlab.errors.SweepIncomplete` at the end;
* reports a launcher that cannot launch (Slurm's without Slurm) as SweepIncomplete;
* on SIGINT/SIGTERM raises :class:`gaitlab.errors.Interrupted` with the count of
  completed jobs.
"""

# No ``from __future__ import annotations``: Hydra's plug-in scan executes this module
# without registering it in sys.modules, where dataclasses would look the strings up.
import logging
import os
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Dict, List, Optional  # noqa: UP035 - OmegaConf needs typing's

from hydra._internal.core_plugins.basic_launcher import BasicLauncher
from hydra._internal.core_plugins.basic_sweeper import BasicSweeper
from hydra.core.config_store import ConfigStore
from hydra.core.override_parser.overrides_parser import OverridesParser
from hydra.core.utils import JobReturn, JobStatus
from omegaconf import OmegaConf

from gaitlab.config import expand_integer_ranges
from gaitlab.errors import Interrupted, SweepIncomplete, UserError
from gaitlab.layout import JobScore

log = logging.getLogger(__name__)


@dataclass
class GaitlabSweeperConf:
    _target_: str = "hydra_plugins.gaitlab_sweeper.gaitlab_sweeper.GaitlabSweeper"
    max_batch_size: Optional[int] = None  # noqa: UP045 - null: chosen from the launcher
    params: Optional[Dict[str, str]] = None  # noqa: UP006, UP045


ConfigStore.instance().store(
    group="hydra/sweeper", name="gaitlab", node=GaitlabSweeperConf, provider="gaitlab"
)


def _label(overrides: List[str]) -> str:  # noqa: UP006
    return " ".join(o for o in overrides if not o.startswith("hydra"))


class GaitlabSweeper(BasicSweeper):
    """See the module docstring."""

    def _batch_size(self) -> Optional[int]:  # noqa: UP045
        if self.max_batch_size is not None:
            return int(self.max_batch_size)
        if isinstance(self.launcher, BasicLauncher):
            return 1
        n_jobs = getattr(self.launcher, "joblib", {}).get("n_jobs") if self.launcher else None
        if isinstance(n_jobs, int):
            return n_jobs if n_jobs > 0 else os.cpu_count() or 1
        return None

    def sweep(self, arguments: List[str]) -> Any:  # noqa: UP006
        assert self.config is not None and self.launcher is not None
        assert self.hydra_context is not None
        params = [f"{k}={v}" for k, v in (self.params or {}).items()]
        parser = OverridesParser.create(config_loader=self.hydra_context.config_loader)
        overrides = parser.parse_overrides(expand_integer_ranges(params + list(arguments)))
        (jobs,) = self.split_arguments(overrides, None)
        size = self._batch_size() or len(jobs)
        self.overrides = [jobs[i : i + size] for i in range(0, len(jobs), size)]
        sweep_dir = Path(self.config.hydra.sweep.dir)
        sweep_dir.mkdir(parents=True, exist_ok=True)
        OmegaConf.save(self.config, sweep_dir / "multirun.yaml")
        total = len(jobs)
        counts = {"complete": 0, "skipped": 0, "failed": 0}
        bad_input = True
        write_failure: Optional[str] = None  # noqa: UP045
        returns: List[List[JobReturn]] = []  # noqa: UP006
        start = 0
        try:
            while not self.is_done() and write_failure is None:
                batch = self.get_job_batch()
                try:
                    results = list(self.launcher.launch(batch, initial_job_idx=start))
                except Exception as exc:  # the launcher itself (e.g. Slurm without Slurm)
                    lines = str(exc).strip().splitlines() or [type(exc).__name__]
                    raise SweepIncomplete(
                        f"the {type(self.launcher).__name__} could not launch jobs "
                        f"({lines[0]}); {start} of {total} jobs were run",
                        bad_input=False,
                    ) from None
                for k, result in enumerate(results):
                    status = self._status(result)
                    counts[status] += 1
                    if status == "failed":
                        error = result._return_value
                        bad_input = bad_input and isinstance(error, UserError)
                        if isinstance(error, OSError) and write_failure is None:
                            write_failure = f"{type(error).__name__}: {error}"
                    log.info(
                        "job %d of %d done (%s): %s",
                        start + k + 1,
                        total,
                        status,
                        _label(list(batch[k])),
                    )
                start += len(batch)
                returns.append(results)
        except KeyboardInterrupt as exc:
            signum = exc.signum if isinstance(exc, Interrupted) else 2
            raise Interrupted(signum, counts["complete"] + counts["skipped"], total) from None
        not_run = total - start
        log.info(
            "sweep done: %d complete, %d skipped, %d failed%s of %d jobs in %s",
            counts["complete"],
            counts["skipped"],
            counts["failed"],
            f", {not_run} not run" if not_run else "",
            total,
            sweep_dir,
        )
        if write_failure is not None:
            raise SweepIncomplete(
                f"stopped after a job could not write its files ({write_failure}); "
                f"{not_run} of {total} jobs not run",
                bad_input=False,
            )
        if counts["failed"]:
            raise SweepIncomplete(
                f"{counts['failed']} of {total} jobs failed; their errors are in "
                f"{sweep_dir / 'failed'} and their logs",
                bad_input=bad_input,
            )
        return returns

    @staticmethod
    def _status(result: JobReturn) -> str:
        if result.status != JobStatus.COMPLETED:
            return "failed"
        value = result._return_value
        return value.status if isinstance(value, JobScore) else "complete"
