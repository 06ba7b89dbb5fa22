"""gaitlab's sweeper: Hydra's basic sweeper with integer ranges, counts and cheap jobs.

Selected by ``hydra/sweeper: gaitlab`` in gaitlab's conf/config.yaml (so ``gaitlab -m``
uses it unless another sweeper is chosen). Against Hydra's basic sweeper it

* expands integer ranges ``key=a-b`` (inclusive): ``-m seed=0-9`` is ten jobs;
* does not compose every job's config from the config files: the jobs that differ only
  in swept values share one composition (``_jobs.SweepConfigs``), so a 1,000-job sweep
  starts at once;
* runs the jobs' part of gaitlab's validation (``gaitlab.tasks.validation.check_sweep_jobs``:
  every distinct swept value checked) itself, before it writes anything, building
  components only when some job is not complete: a re-run of a complete sweep builds none;
* skips the jobs whose complete result is in the sweep directory before launching any;
* runs task=optimize jobs itself on the basic launcher (one after another in this process)
  and on joblib (the whole sweep handed to joblib at once, so no worker waits for another),
  writing what Hydra's ``run_job`` writes and sharing components between jobs that differ
  only in their seeds (``_jobs.run_job``); other launchers, other tasks, and configs that
  Hydra would run differently (``_jobs.in_process_refusal``) get the jobs from the
  launcher: one at a time for the basic launcher, all at once for others, or
  ``max_batch_size`` at a time;
* logs "job k of n done" as results come back, then a count of complete, skipped and
  failed jobs;
* as it ends, however it ends, rewrites the sweep's ``results.parquet``: every job's results
  row in one table (``gaitlab.tasks.optimize.write_results_table``), unless every job was
  skipped as complete and the table exists;
* keeps going when a job fails on its own input (it has written its ``failed/`` record),
  stops launching after a job fails to write its files (an OSError or OutputError), and
  reports both as :class:`gaitlab.errors.SweepIncomplete` at the end;
* reports a launcher that cannot launch (Slurm's without Slurm) as SweepIncomplete;
* on joblib, runs the jobs on workers that stop with the sweep (``_loky``): when it is
  interrupted or stops after a write failure, each job in progress is interrupted and
  leaves its ``failed/`` record; when its process is killed, the workers interrupt their
  jobs the same way and end;
* on SIGINT/SIGTERM raises :class:`gaitlab.errors.Interrupted` with the count of the jobs
  whose complete result is in the sweep directory once the jobs in progress have stopped.
"""

# No ``from __future__ import annotations``: Hydra's plug-in scan executes this module
# without registering it in sys.modules, where dataclasses would look the strings up.
import logging
import os
import warnings
from collections.abc import Iterator, Sequence
from contextlib import suppress
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Dict, List, Optional, Tuple  # noqa: UP035 - OmegaConf needs typing's

from hydra._internal.core_plugins.basic_launcher import BasicLauncher
from hydra._internal.core_plugins.basic_sweeper import BasicSweeper
from hydra.core.config_store import ConfigStore
from hydra.core.override_parser.overrides_parser import OverridesParser
from hydra.core.utils import JobReturn, JobStatus, configure_log
from omegaconf import OmegaConf

from gaitlab.children import safe_path_children
from gaitlab.config import GAITLAB_SWEEPER, expand_integer_ranges
from gaitlab.errors import Interrupted, OutputError, SweepIncomplete, UserError
from gaitlab.io import file_identity, keep_link, put_back_kept, with_temporaries, write_atomic
from gaitlab.layout import JobScore, SweepPaths, results_table
from gaitlab.tasks.optimize import completed_score, skip_complete, write_results_table
from gaitlab.tasks.validation import check_sweep_jobs, exit_on_rejection, sweeper_checks_jobs
from hydra_plugins.gaitlab_sweeper._jobs import (
    NotTemplated,
    SweepConfigs,
    SweepJob,
    in_process_refusal,
    run_in_worker,
    run_job,
)

log = logging.getLogger(__name__)


@dataclass
class GaitlabSweeperConf:
    _target_: str = GAITLAB_SWEEPER
    max_batch_size: Optional[int] = None  # noqa: UP045 - null: chosen from the launcher
    params: Dict[str, str] = field(default_factory=dict)  # noqa: UP006 - (None fails merges)


ConfigStore.instance().store(
    group="hydra/sweeper", name="gaitlab", node=GaitlabSweeperConf, provider="gaitlab"
)


def _label(overrides: Sequence[str]) -> str:
    return " ".join(o for o in overrides if not o.startswith("hydra"))


class _LaunchFailed(Exception):
    """The launcher could not launch (not a job's failure)."""


class GaitlabSweeper(BasicSweeper):
    """See the module docstring."""

    def _batch_size(self) -> Optional[int]:  # noqa: UP045
        if self.max_batch_size is not None:
            return int(self.max_batch_size)
        return 1 if isinstance(self.launcher, BasicLauncher) else None

    def _launcher_kind(self) -> str:
        """ "basic", "joblib" (the launchers whose jobs gaitlab runs itself) or "other"."""
        if type(self.launcher) is BasicLauncher:
            return "basic"
        if type(self.launcher).__module__.startswith("hydra_plugins.hydra_joblib_launcher"):
            return "joblib"
        return "other"

    def _job_id(self, index: int) -> Any:
        """``hydra.job.id`` of job ``index`` as the launcher sets it."""
        if self._launcher_kind() == "joblib":
            return f"{self.config.hydra.job.name}_{index}"
        return str(index)

    def _job(self, index: int, overrides: Sequence[str]) -> SweepJob:
        """Job ``index``'s config and key (``SweepConfigs.job``), made once."""
        if index not in self.templated:
            self.templated[index] = self.configs.job(index, overrides)
        return self.templated[index]

    def _complete(self, job: SweepJob) -> bool:
        """Whether the job's complete result is in the sweep directory (looked up once)."""
        if job.index not in self.complete:
            paths = SweepPaths.of(self.sweep_dir, job.key)
            score = skip_complete(paths, job.config_hash, self.with_temporaries)
            self.complete[job.index] = score is not None
        return self.complete[job.index]

    def _skipped(self, job: SweepJob) -> bool:
        """Whether the job's complete result is there already (then counted and logged)."""
        if not self._complete(job):
            return False
        self.counts["skipped"] += 1
        self.done += 1
        log.info("job %d of %d done (skipped): %s", self.done, self.total, _label(job.overrides))
        return True

    def _a_job_to_run(self, jobs: List[List[str]]) -> bool:  # noqa: UP006
        """Whether some job of the sweep is not complete (or its config is not one the
        sweeper makes, so that it cannot tell): looked for in order, up to the first."""
        for k, overrides in enumerate(jobs):
            try:
                job = self._job(k, overrides)
            except Exception:  # told again, as before, when the job is run
                return True
            if not self._complete(job):
                return True
        return False

    def _dispatch(
        self,
        jobs: List[List[str]],  # noqa: UP006
    ) -> Iterator[Tuple[List[str], JobReturn]]:  # noqa: UP006
        """The results of the jobs that are not complete yet, as they come back.

        gaitlab runs task=optimize jobs itself on the basic launcher (each job's config
        made, checked for a complete result and run in turn, ``_jobs.run_job``) and on joblib
        (the whole sweep handed to joblib at once, so that no worker waits for another).
        The launcher runs the jobs whose configs Hydra must compose (``NotTemplated``)
        and every job where ``_jobs.in_process_refusal`` refuses or the launcher is another.
        """
        refusal = in_process_refusal(self.config)
        if refusal is not None:
            log.debug("the launcher runs the jobs: %s", refusal)
        if refusal is None and self._launcher_kind() == "basic":
            return self._run_basic(jobs)
        try:
            templated = [self._job(k, job) for k, job in enumerate(jobs)]
        except NotTemplated as reason:
            log.debug("each job's config is composed by Hydra: %s", reason)
            return self._launch(jobs)
        pending = [job for job in templated if not self._skipped(job)]
        if refusal is None and self._launcher_kind() == "joblib":
            return self._run_joblib(pending)
        return self._launch([list(job.overrides) for job in pending])

    def _launch(
        self,
        jobs: List[List[str]],  # noqa: UP006
        first: int = 0,
    ) -> Iterator[Tuple[List[str], JobReturn]]:  # noqa: UP006
        """The launcher's results of ``jobs`` (numbered from ``first``), in batches."""
        size = self._batch_size() or len(jobs) or 1
        for start in range(0, len(jobs), size):
            batch = jobs[start : start + size]
            try:
                with safe_path_children():  # (submitit's and Ray's workers: ``python -m``)
                    results = list(self.launcher.launch(batch, initial_job_idx=first + start))
            except Exception as exc:  # the launcher itself (e.g. Slurm without Slurm)
                lines = str(exc).strip().splitlines() or [type(exc).__name__]
                raise _LaunchFailed(
                    f"the {type(self.launcher).__name__} could not launch jobs ({lines[0]})"
                ) from None
            yield from zip(batch, results, strict=True)

    def _run_basic(self, jobs: List[List[str]]) -> Iterator[Tuple[List[str], JobReturn]]:  # noqa: UP006
        """The basic launcher's jobs in this process, one after another; from the first
        whose config Hydra must compose on, the launcher runs them."""
        hydra_logging, verbose = self.config.hydra.hydra_logging, self.config.hydra.verbose
        configure_log(hydra_logging, verbose)
        log.info("Running %d jobs in this process", len(jobs))
        for k, overrides in enumerate(jobs):
            try:
                job = self._job(k, overrides)
            except NotTemplated as reason:
                log.debug("job %d on: each config is composed by Hydra: %s", k, reason)
                yield from self._launch(jobs[k:], first=k)
                return
            if not self._skipped(job):
                self.own_jobs[job.overrides] = job
                result = run_job(job, self.configs.by_token[job.shape], self.sweep_dir)
                configure_log(hydra_logging, verbose)
                yield list(job.overrides), result

    def _run_joblib(self, jobs: List[SweepJob]) -> Iterator[Tuple[List[str], JobReturn]]:  # noqa: UP006
        """The jobs through joblib with the launcher's settings, all handed over at once, on
        workers that stop with the sweep (``_loky.SweepBackend``). Closing this generator
        (or an exception in it) stops the jobs in progress and waits until they have settled
        (their files removed, their ``failed/`` records written)."""
        import cloudpickle  # (joblib's): the structured configs' classes are dynamic
        from hydra_plugins.hydra_joblib_launcher._core import process_joblib_cfg
        from joblib import Parallel, delayed

        from hydra_plugins.gaitlab_sweeper._loky import SweepBackend

        configure_log(self.config.hydra.hydra_logging, self.config.hydra.verbose)
        settings = dict(self.launcher.joblib)
        settings["backend"] = SweepBackend()
        process_joblib_cfg(settings)
        log.info("Running %d jobs with joblib (n_jobs=%s)", len(jobs), settings.get("n_jobs"))
        shapes = {t: cloudpickle.dumps(shape) for t, shape in self.configs.by_token.items()}
        self.own_jobs.update((job.overrides, job) for job in jobs)
        with safe_path_children():  # the workers never import from the working directory
            results = Parallel(**settings, return_as="generator")(
                delayed(run_in_worker)(
                    job, shapes[job.shape], job.shape, str(self.sweep_dir), os.getcwd()
                )
                for job in jobs
            )
            try:
                for job, result in zip(jobs, results, strict=False):
                    yield list(job.overrides), result
            finally:
                with warnings.catch_warnings():  # joblib's about the jobs it did not return
                    warnings.simplefilter("ignore")
                    results.close()

    def _complete_count(self) -> int:
        """The jobs of this sweep whose complete result is in the sweep directory: the
        skipped ones, of the jobs the sweeper ran itself (``_jobs.run_job``, here or on
        joblib's workers) those whose result file is there (an interrupt may come between
        a job's end and its count, and joblib returns results in order, so a job may have
        completed unreported), and the other launchers' jobs counted complete."""
        done = self.counts["skipped"] + self.launched_complete
        for job in self.own_jobs.values():
            paths = SweepPaths.of(self.sweep_dir, job.key)
            if completed_score(paths.results, job.config_hash) is not None:
                done += 1
        return done

    def sweep(self, arguments: List[str]) -> Any:  # noqa: UP006
        assert self.config is not None and self.launcher is not None
        assert self.hydra_context is not None
        sweep_dir = Path(self.config.hydra.sweep.dir)
        jobs = self._plan(arguments, sweep_dir)
        sweep_dir.mkdir(parents=True, exist_ok=True)
        multirun = sweep_dir / "multirun.yaml"
        kept = keep_link(multirun)  # an earlier sweep's, put back if this one fails
        try:
            write_atomic(multirun, lambda tmp: OmegaConf.save(self.config, tmp))
            written = file_identity(multirun)
            try:
                returns = self._sweep(jobs, sweep_dir)
            except BaseException:
                if kept is not None:
                    put_back_kept(multirun, kept, written)
                with suppress(UserError, OSError):  # what stopped the sweep is what to report
                    write_results_table(sweep_dir)
                raise
        finally:
            if kept is not None:
                kept.unlink(missing_ok=True)
        # A re-run that only skipped complete jobs leaves an existing table as it is.
        ran = any(self._status(result) != "skipped" for result in returns)
        if ran or not results_table(sweep_dir).exists():
            write_results_table(sweep_dir)
        return returns

    def _plan(self, arguments: List[str], sweep_dir: Path) -> List[List[str]]:  # noqa: UP006
        """The sweep's jobs (each a command line), checked before anything is written: the
        jobs' part of gaitlab's validation (``check_sweep_jobs``) runs here, building
        components only when a job is to run."""
        params = [f"{k}={v}" for k, v in (self.params or {}).items()]
        parser = OverridesParser.create(config_loader=self.hydra_context.config_loader)
        overrides = parser.parse_overrides(expand_integer_ranges(params + list(arguments)))
        (jobs,) = self.split_arguments(overrides, None)
        self.total = len(jobs)
        self.sweep_dir = sweep_dir
        files = SweepPaths.of(sweep_dir, "any")
        self.with_temporaries = set().union(
            *(with_temporaries(f.parent) for f in (files.results, files.history, files.failed))
        )
        self.configs = SweepConfigs(self.hydra_context.config_loader, self.config, self._job_id)
        self.configs.expect(overrides)
        self.templated: Dict[int, SweepJob] = {}  # noqa: UP006
        self.complete: Dict[int, bool] = {}  # noqa: UP006
        callbacks = self.config.hydra.callbacks or {}
        if "gaitlab" in callbacks and sweeper_checks_jobs(self.config):
            name, build = self.config.hydra.job.config_name, self._a_job_to_run(jobs)
            exit_on_rejection(lambda: check_sweep_jobs(self.config, name, build=build))
        return jobs

    def _sweep(self, jobs: List[List[str]], sweep_dir: Path) -> List[JobReturn]:  # noqa: UP006
        """Run the jobs; ``multirun.yaml`` and the results table are ``sweep``'s."""
        total = self.total
        counts = self.counts = {"complete": 0, "skipped": 0, "failed": 0}
        self.done = 0
        bad_input = True
        write_failure: Optional[str] = None  # noqa: UP045
        returns: List[JobReturn] = []  # noqa: UP006
        self.own_jobs: Dict[Tuple[str, ...], SweepJob] = {}  # noqa: UP006 - by overrides
        self.launched_complete = 0  # the complete jobs of the launcher's own runs
        results = None
        try:
            results = self._dispatch(jobs)
            for job_overrides, result in results:
                status = self._status(result)
                counts[status] += 1
                self.done += 1
                if status == "complete" and tuple(job_overrides) not in self.own_jobs:
                    self.launched_complete += 1
                if status == "failed":
                    error = result._return_value
                    written = isinstance(error, (OSError, OutputError))
                    bad_input = bad_input and isinstance(error, UserError) and not written
                    if written and write_failure is None:
                        write_failure = f"{type(error).__name__}: {error}"
                log.info(
                    "job %d of %d done (%s): %s", self.done, total, status, _label(job_overrides)
                )
                returns.append(result)
                if write_failure is not None:
                    results.close()
                    break
        except _LaunchFailed as exc:
            raise SweepIncomplete(
                f"{exc}; {self.done} of {total} jobs were run", bad_input=False
            ) from None
        except KeyboardInterrupt as exc:
            signum = exc.signum if isinstance(exc, Interrupted) else 2
            if results is not None:
                results.close()  # the jobs in progress settle before they are counted
            raise Interrupted(signum, self._complete_count(), total) from None
        not_run = total - self.done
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
