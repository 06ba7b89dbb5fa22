"""task=optimize (the default): search a gait with a registered optimiser (Section 4).

Writes, into the job's directory, ``history.parquet`` (one row per generation),
``best_trajectory.parquet`` (the best gait's cycle) and ``summary.parquet`` (one row). In a
multirun, the summary row also goes to ``<sweep dir>/results/<job key>.parquet`` and the
history to ``<sweep dir>/history/<job key>.parquet``: one file per job, so parallel jobs
never share a file. The results file is written last and atomically: its presence means the
job is complete. ``write_results_table`` joins the results files into
``<sweep dir>/results.parquet``, one table with every column of every config (gaitlab's
sweeper calls it as the sweep ends), which pandas, pyarrow, DuckDB and polars read whole.
A rerun into the same sweep directory skips every job whose results file exists for the
same config (same ``config_hash``). File names and keys come from ``gaitlab.layout``.
``run`` returns the best score (a :class:`gaitlab.layout.JobScore`), so Hydra's sweepers
(e.g. Optuna's) can tune on it.
"""

from __future__ import annotations

import dataclasses
import json
import logging
import shutil
import time
from collections.abc import Callable, Container, Iterable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
import pyarrow.parquet as pq
from hydra.core.hydra_config import HydraConfig
from hydra.types import RunMode
from omegaconf import DictConfig, OmegaConf

from gaitlab import progress
from gaitlab.components import naming_the_key
from gaitlab.errors import one_line
from gaitlab.io import (
    exclusive,
    read_table,
    remove_stale_temporaries,
    union_tables,
    write_atomic,
    write_parquet,
)
from gaitlab.layout import (
    PRESENTATION_KEYS,
    JobScore,
    SweepPaths,
    config_hash,
    job_key,
    results_table,
    results_table_lock,
    setup_hash,
    sweep_files,
)
from gaitlab.objective import PaperObjective
from gaitlab.optim.base import Optimizer, OptimizeResult
from gaitlab.optim.staged import REFINE_FROM, two_stage
from gaitlab.records import (
    SIMULATION_SETTINGS,
    history_frame,
    param_columns,
    terms_row,
    trajectory_columns,
    vector_columns,
)
from gaitlab.registry import optimizers
from gaitlab.tasks.common import (
    Components,
    UserError,
    budget_words,
    build,
    build_components,
    check_benchmark_memory,
    check_config,
    check_search_memory,
    format_terms,
    progress_line,
)

if TYPE_CHECKING:
    import pandas as pd

log = logging.getLogger(__name__)


@dataclass
class OptimizePlan:
    """A checked optimisation job."""

    components: Components
    optimizer: Optimizer
    optimizer_name: str
    seed: int
    progress_every: int | None
    plots: bool
    config_hash: str
    setup_hash: str
    label: str
    extra_columns: dict[str, Any] = field(default_factory=dict)
    #: The job's files in its sweep directory (None: a single run).
    sweep: SweepPaths | None = None
    #: search=two_stage: the model search before the run's objective (None: one search).
    two_stage: TwoStagePlan | None = None


@dataclass
class TwoStagePlan:
    """search=two_stage (conf/search/two_stage.yaml, gaitlab.optim.staged)."""

    model_objective: Any
    refine_generations: int
    refine_from: str
    refine_step: float


def two_stage_plan(cfg: DictConfig, components: Components, optimizer: Optimizer) -> TwoStagePlan:
    """The checked search=two_stage settings and the first stage's objective."""
    section = cfg.search
    generations = section.get("refine_generations")
    if isinstance(generations, bool) or not isinstance(generations, int) or generations < 1:
        raise UserError(f"search.refine_generations must be a whole number >= 1, got {generations}")
    refine_from = section.get("refine_from")
    if refine_from not in REFINE_FROM:
        raise UserError(
            f"search.refine_from {refine_from!r} unknown; allowed: {', '.join(REFINE_FROM)}"
        )
    step = section.get("refine_step")
    if isinstance(step, bool) or not isinstance(step, (int, float)) or not 0 < step <= 1:
        raise UserError(f"search.refine_step must be a number in (0, 1] box widths, got {step}")
    if components.generator is None:
        raise UserError(
            "search=two_stage needs a gait objective (objective=mujoco), not a benchmark"
        )
    try:
        optimizer.warm_start(np.zeros((1, 11)), float(step))
    except ValueError as exc:
        raise UserError(f"search=two_stage: {one_line(exc)}") from None
    finally:
        optimizer.initial = None
    model = build(
        section.get("model_objective"),
        "search.model_objective",
        robot=components.robot,
        generator=components.generator,
        dt=float(cfg.dt),
    )
    return TwoStagePlan(model, generations, str(refine_from), float(step))


def overridden_columns(overrides: Iterable[str], value_of: Callable[[str], Any]) -> dict[str, Any]:
    """Each overridden config value (``overrides``: the job's command line) as its own column.

    ``value_of`` gives the plain value at a dotted key (a dict or list for a config node,
    which gets no column).
    """
    columns: dict[str, Any] = {}
    for text in overrides:
        key = text.split("=", 1)[0].lstrip("+~")
        if key.startswith("hydra") or key in PRESENTATION_KEYS:
            continue
        value = value_of(key)
        if not isinstance(value, (dict, list)):  # a node: a group choice has its own column
            columns[key] = value
    return columns


def _plain_value(cfg: Mapping[str, Any], key: str) -> Any:
    """The value at the dotted ``key`` of a config's plain container."""
    value: Any = cfg
    for part in key.split("."):
        value = value.get(part) if isinstance(value, dict) else None
    return value


def prepare(cfg: DictConfig) -> OptimizePlan:
    """Build the components and the optimiser (no files touched); they validate their own
    values, and ``gaitlab.tasks.validation.prepare`` runs the schema's checks (seed, dt,
    progress_every) first."""
    for key in ("params", "source", "step_length", "pick"):  # task=evaluate's: name the mistake
        if cfg.get(key) is not None:
            raise UserError(
                f"{key} is set but the optimize task searches the gait; allowed: {key} with "
                "task=evaluate (gaitlab task=evaluate ...)"
            )
    check_config(cfg)
    optimizer = build(cfg.optimizer, "optimizer")
    components = build_components(
        cfg, optimizer.pop_size, optimizer.generations, "optimizer.pop_size"
    )
    check_start(cfg, optimizer, components)
    staged = two_stage_plan(cfg, components, optimizer) if cfg.get("search") else None
    plan = OptimizePlan(  # the job's own fields are set by with_identity
        components=components,
        optimizer=optimizer,
        optimizer_name=optimizers.name_of(optimizer),
        seed=0,
        progress_every=None,
        plots=False,
        config_hash="",
        setup_hash="",
        label="",
        two_stage=staged,
    )
    if not HydraConfig.initialized():
        return with_identity(plan, cfg, (), None, {})
    hydra_cfg = HydraConfig.get()
    multirun = hydra_cfg.mode == RunMode.MULTIRUN
    return with_identity(
        plan,
        cfg,
        hydra_cfg.overrides.task,
        Path(hydra_cfg.sweep.dir) if multirun else None,
        hydra_cfg.runtime.choices,
    )


def with_identity(
    plan: OptimizePlan,
    cfg: DictConfig | Mapping[str, Any],
    overrides: Iterable[str],
    sweep_dir: Path | None,
    choices: Mapping[str, Any],
) -> OptimizePlan:
    """``plan`` as the job of the config ``cfg`` (or its plain container), given on the
    command line by ``overrides``, in the sweep ``sweep_dir`` (None: a single run) where
    Hydra's group ``choices`` name it: its seed, hashes, label, override columns and sweep
    files. The components and the optimiser are ``plan``'s: they do not depend on the seed
    (``Optimizer.minimize`` starts afresh from it), so the jobs of a sweep that differ only
    in seed or presentation keys can share them (``hydra_plugins.gaitlab_sweeper``)."""
    if OmegaConf.is_config(cfg):  # resolved once for the hashes and the columns
        keys = [key for key in cfg if key != "hydra"]
        cfg = OmegaConf.to_container(OmegaConf.masked_copy(cfg, keys), resolve=True)
    seed = int(cfg["seed"])
    digest = config_hash(cfg)
    paths = None
    if sweep_dir is not None:
        key = job_key(choices["optimizer"], choices["generator"], seed, digest)
        paths = SweepPaths.of(sweep_dir, key)
    # A config of the group (e.g. optimizer=cma_published_start) is named by its choice.
    name = str(choices.get("optimizer") or plan.optimizer_name)
    return dataclasses.replace(
        plan,
        optimizer_name=name,
        seed=seed,
        progress_every=int(cfg["progress_every"]) if cfg["progress"] else None,
        plots=bool(cfg["plots"]),
        config_hash=digest,
        setup_hash=setup_hash(cfg),
        label=f"{name}/{_searched(plan.components)}/seed{seed}",
        extra_columns=overridden_columns(overrides, lambda key: _plain_value(cfg, key)),
        sweep=paths,
    )


def _searched(components: Components) -> str:
    """What a search's progress lines name: the generator, or a benchmark's name."""
    if components.generator is None:
        return str(components.objective.name)
    return components.generator_name


def check_start(cfg: DictConfig, optimizer: Optimizer, components: Components) -> None:
    """Start the optimiser on the objective's box (no evaluation) so that what its values
    imply for this problem (L-SHADE's initial population of init_pop_factor x D against its
    budget) is checked now, and the memory of that first population too; ``minimize``
    starts it afresh."""
    objective = components.objective
    try:
        optimizer.start(objective.lower, objective.upper, np.random.default_rng(0))
        size = int(optimizer.initial_size())
    except (ValueError, OverflowError, ArithmeticError) as exc:
        raise UserError(naming_the_key(one_line(exc), cfg.optimizer, "optimizer")) from None
    if size <= optimizer.pop_size:
        return
    if components.generator is None:
        check_benchmark_memory(cfg, size, optimizer.generations, "optimizer.init_pop_factor")
    else:
        check_search_memory(
            cfg, components.generator, size, optimizer.generations, "optimizer.init_pop_factor"
        )


@dataclass
class OptimizeOutcome:
    """What a search produced, before anything is written: the optimiser's result and the
    terms of its reported candidate (the best feasible one when found, see OptimizeResult)."""

    result: OptimizeResult
    terms: dict[str, np.ndarray]
    history: pd.DataFrame
    wall_s: float
    #: search=two_stage: the model search's result and wall time (s).
    model: OptimizeResult | None = None
    model_wall_s: float = 0.0

    @property
    def x(self) -> np.ndarray:
        """The reported candidate."""
        return self.result.x


def progress_text(row: Mapping[str, Any], generations: int | None, evaluations: int) -> str:
    """A plain progress line's text for one generation's record: ``gen g/G`` where the run
    ends at generation G (``generations``, None: it has no fixed count), and the
    evaluations spent of the budget."""
    gen = f"{row['generation']:>4}" + ("" if generations is None else f"/{generations}")
    return (
        f"gen {gen}  evals {row['evaluations']:>6}/{evaluations}  "
        f"best {row['best']:.3f}  mean {row['mean']:.3f}"
    )


def search(plan: OptimizePlan, echo: bool = True) -> OptimizeOutcome:
    """Run the optimiser on the objective (no files); progress lines every few generations.

    The optimiser sees the objective's terms (score and feasible), so its result holds the
    best feasible candidate as well as the best-scoring one (``Optimizer.minimize``).
    """
    objective = plan.components.objective
    budget = plan.optimizer.evaluation_budget()
    total = plan.optimizer.generation_budget()
    # the bar counts generations where they end the run, else evaluations
    unit, key = ("gen", "generation") if total is not None else ("eval", "evaluations")
    bar_total = total if total is not None else budget
    gens = progress.bar(bar_total, plan.label, echo and bool(plan.progress_every), unit)

    def report(row: dict[str, Any]) -> None:
        gen = row["generation"]
        left = budget - row["evaluations"]  # the last line too where the evaluations end it
        last = gen == total or left <= 0 or (total is not None and left < plan.optimizer.pop_size)
        if gens is not None:
            gens.set_postfix(best=f"{row['best']:.3f}", refresh=False)
            gens.update(min(row[key], bar_total) - gens.n)
        elif echo and plan.progress_every and (gen % plan.progress_every == 0 or last):
            progress_line(plan.label, progress_text(row, total, budget))

    start = time.perf_counter()
    model, model_wall = None, 0.0
    try:
        if plan.two_stage is None:
            result = plan.optimizer.minimize(
                objective.evaluate,
                objective.lower,
                objective.upper,
                seed=plan.seed,
                callback=report,
            )
        else:
            staged = plan.two_stage
            searched = two_stage(
                plan.optimizer,
                staged.model_objective.evaluate,
                objective.evaluate,
                objective.lower,
                objective.upper,
                plan.seed,
                staged.refine_generations,
                staged.refine_from,
                staged.refine_step,
                callback=report,
            )
            result, model, model_wall = searched.result, searched.model, searched.model_wall_s
    finally:
        if gens is not None:
            gens.close()
    wall = time.perf_counter() - start
    return OptimizeOutcome(
        result=result,
        terms=objective.evaluate(result.x[None, :]),
        history=history_frame(result.history),
        wall_s=wall,
        model=model,
        model_wall_s=model_wall,
    )


def summary_row(plan: OptimizePlan, outcome: OptimizeOutcome) -> dict[str, Any]:
    """The one row of summary.parquet (see gaitlab.records)."""
    comp = plan.components
    row: dict[str, Any] = {
        "optimizer": plan.optimizer_name,
        "generator": comp.generator_name,
        "robot": comp.robot.name if comp.robot is not None else "none",
        "objective": comp.objective.name,
        "seed": plan.seed,
        "status": "complete",
        "dt": comp.objective.dt if isinstance(comp.objective, PaperObjective) else np.nan,
        "pop_size": plan.optimizer.pop_size,
        "config_hash": plan.config_hash,
        "setup_hash": plan.setup_hash,
    }
    for key, value in plan.extra_columns.items():
        row.setdefault(key, value)
    result = outcome.result
    row.update(terms_row(outcome.terms))
    if outcome.model is not None:  # search=two_stage: the model search's share
        row.update(
            search="two_stage",
            model_objective=plan.two_stage.model_objective.name,
            model_score=outcome.model.score,
            model_evaluations=outcome.model.evaluations,
            model_wall_s=outcome.model_wall_s,
        )
    simulation = getattr(comp.objective, "simulation_settings", None)
    if simulation is not None:  # objective=mujoco: what task=simulate replays it with
        row[SIMULATION_SETTINGS] = json.dumps(simulation)
    row.update(
        evaluations=result.evaluations,
        generations=result.generations,
        wall_s=outcome.wall_s,
        evaluations_to_feasible=result.evaluations_to_feasible,
        best_score=result.best_score,
        best_score_feasible=result.best_feasible,
    )
    row.update(vector_columns(param_columns(result.x.size), result.x))
    row.update(vector_columns(param_columns(result.x.size, "best_x"), result.best_x))
    return row


#: The columns of a result file that tell whether it is complete and for which config.
COMPLETED_COLUMNS = ("status", "config_hash", "score")


def footer_row(file: Path, columns: Iterable[str]) -> dict[str, Any] | None:
    """The values of ``columns`` in the one-row Parquet ``file``, read from its footer's
    column statistics (the table itself is not read); None where the footer does not hold
    them (several rows, a null or NaN value, a column missing)."""
    footer = pq.read_metadata(file)
    if footer.num_rows != 1 or footer.num_row_groups != 1:
        return None
    group, names = footer.row_group(0), footer.schema.names
    row = {}
    for name in columns:  # only these columns' statistics are decoded
        if names.count(name) != 1:
            return None
        chunk = group.column(names.index(name))
        column = chunk.statistics if chunk.path_in_schema == name else None
        if column is None or not column.has_min_max or column.min != column.max:
            return None
        row[name] = column.min
    return row


def completed_score(results_file: Path, config_hash_: str) -> float | None:
    """The score of a complete result for the same config, if one is already there (a
    one-row result file is judged from its footer, ``footer_row``)."""
    if not results_file.is_file():
        return None
    try:
        row = footer_row(results_file, COMPLETED_COLUMNS)
        if row is not None:
            complete = row["status"] == "complete" and row["config_hash"] == config_hash_
            return float(row["score"]) if complete else None
        import pandas as pd  # only for a table of several rows: see gaitlab.io's docstring

        done = pd.read_parquet(results_file, columns=list(COMPLETED_COLUMNS))
    except Exception:  # an unreadable file is not a result
        return None
    same = done[(done.status == "complete") & (done.config_hash == config_hash_)]
    return float(same.score.iloc[0]) if len(same) else None


def skip_complete(
    paths: SweepPaths, config_hash_: str, with_temporaries: Container[Path] | None = None
) -> float | None:
    """The score of the sweep job's complete result for the same config (None: the job is
    to run), after removing the temporary files of a killed write of this very job (never
    a live process's). ``with_temporaries``, the files that had temporaries beside them
    when the sweep started (``gaitlab.io.with_temporaries``), spares a sweep a directory
    listing per job."""
    for path in (paths.results, paths.history, paths.failed):
        if with_temporaries is None or path in with_temporaries:
            remove_stale_temporaries(path)
    return completed_score(paths.results, config_hash_)


def write_results_table(sweep: Path) -> Path | None:
    """Rewrite ``<sweep>/results.parquet`` (``gaitlab.layout.results_table``) from every
    ``results/*.parquet`` file of the sweep: one row per complete job, every column of any
    job (null where a job's config has no such key), atomically, while holding the sweep's
    lock, so that of two sweeps ending into one directory the later one writes every job of
    both. None (nothing written) when the sweep has no results yet."""
    sweep = Path(sweep)
    if not sweep_files(sweep)[0]:
        return None
    with exclusive(results_table_lock(sweep)):
        files = sweep_files(sweep)[0]
        table = union_tables([read_table(path, check_values=False) for path in files])
        return write_atomic(results_table(sweep), lambda tmp: pq.write_table(table, tmp))


def run(
    plan: OptimizePlan, out_dir: Path, with_temporaries: Container[Path] | None = None
) -> JobScore:
    """Search, log the best gait, write the run's Parquet files; return the best score.

    ``with_temporaries`` as in ``skip_complete`` (a sweeper that has just checked the job
    passes what it found)."""
    import pandas as pd  # here, not at the top: see gaitlab.io's module docstring

    paths = plan.sweep
    if paths is not None:
        done = skip_complete(paths, plan.config_hash, with_temporaries)
        if done is not None:
            log.info("skipping %s: a complete result for this config exists", paths.results.stem)
            return JobScore(done, "skipped")
    comp = plan.components
    gait = isinstance(comp.objective, PaperObjective)
    where = f"{comp.generator_name} ({comp.robot.name})" if gait else comp.objective.name
    log.info(
        f"{plan.optimizer_name} on {where}, seed {plan.seed}, {budget_words(plan.optimizer)}"
        + (f", dt = {comp.objective.dt} s" if gait else "")
    )
    outcome = search(plan)
    row = summary_row(plan, outcome)
    columns = {k: [v] for k, v in row.items()}
    # A nullable integer, so that files with and without a feasible gait share one schema.
    columns["evaluations_to_feasible"] = pd.array(columns["evaluations_to_feasible"], "Int64")
    written = [write_parquet(outcome.history, out_dir / "history.parquet")]
    if gait:  # the reported gait's cycle (the best feasible one when found)
        trajectory = trajectory_columns(comp.objective.simulate(outcome.x[None, :]))
        written.append(write_parquet(trajectory, out_dir / "best_trajectory.parquet"))
    if plan.plots:
        from gaitlab.plots import gait_figures, optimization_figures

        written += optimization_figures(outcome.history, out_dir)
        if gait:
            frame = pd.DataFrame(trajectory)
            written += gait_figures(frame, comp.robot, out_dir, prefix="best_", animation=True)
    summary_file = write_parquet(columns, out_dir / "summary.parquet")
    written.append(summary_file)
    if paths is not None:
        rows = len(outcome.history)
        history = {name: outcome.history[name].to_numpy() for name in outcome.history.columns}
        for name, value in (
            ("optimizer", plan.optimizer_name),
            ("generator", comp.generator_name),
            ("seed", plan.seed),
            ("config_hash", plan.config_hash),
        ):
            history[name] = np.full(rows, value, dtype=object if isinstance(value, str) else None)
        written.append(write_parquet(history, paths.history))
        # Last: marks the job complete. The same row, so the same file.
        written.append(write_atomic(paths.results, lambda tmp: shutil.copyfile(summary_file, tmp)))
        paths.failed.unlink(missing_ok=True)
    if gait:
        found = "the best feasible one" if outcome.result.feasible else "none was feasible"
        head, terms = f"best gait after %d evaluations (%.2f s), {found}:", format_terms(row)
    else:  # a benchmark: every point is feasible, the score is the error f - f_opt
        head = "best point after %d evaluations (%.2f s):"
        terms = f"  score {row['score']:.6g} (the error f - f_opt)"
    log.info(
        head + "\n%s\nx = [%s]\nresults in %s",
        outcome.result.evaluations,
        outcome.wall_s,
        terms,
        ", ".join(f"{v:.4f}" for v in outcome.x),
        out_dir if paths is None else f"{out_dir} and {paths.results}",
    )
    return JobScore(float(row["score"]), "complete")
