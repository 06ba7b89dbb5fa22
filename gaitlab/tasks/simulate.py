"""task=simulate: play a gait on the MuJoCo biped generated from the robot YAML (gaitlab.sim).

The gait (``simulate.source``): null -- ``params`` or the generator's published vector,
steady gait for ``simulate.cycles`` cycles; a ``summary.parquet`` of an earlier run, or a
run directory holding one, or a sweep directory, whose job ``simulate.pick`` chooses (null:
the configured seed, generator and optimizer; best: the best-scoring feasible job); a
``step_lengths.parquet`` (the row nearest ``simulate.step_length``, default the first, with
its R factors); a ``walk_steps.parquet`` of task=walk (its commanded steps and R rows,
re-planned at the simulation timestep on the base gait ``walk.base`` / ``params``). With
``simulate.walk=true`` the walk of the ``walk:`` section (walk.steps with the configured
mapper) is played.

Writes ``simulation.parquet`` (one row per recorded sample), ``simulation_summary.parquet``
(one row), ``simulation_steps.parquet`` (one row per landing: commanded, model and simulated
step length), ``simulation_cop.png``, ``simulation_base.png`` and ``simulation.gif``.
``simulate.robustness=true`` instead plays the gait over the grid of simulate.grid_* lists
and writes ``robustness.parquet`` (one row per variant). ``simulate.sweeps=[DIR, ...]``
plays the best gait of every job of each sweep and writes ``DIR/simulation/<key>.parquet``,
and all of them, each with its ``sweep``, as ``simulation_sweeps.parquet`` in the run directory.
Every run ends by printing where its results are.
"""

from __future__ import annotations

import copy
import json
import math
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
from hydra.core.hydra_config import HydraConfig
from omegaconf import DictConfig
from omegaconf.errors import OmegaConfBaseException

from gaitlab.errors import UserError
from gaitlab.generators.base import JOINTS
from gaitlab.io import read_table, write_parquet
from gaitlab.records import PARAM_COLUMNS, R_COLUMNS, SIMULATION_SETTINGS
from gaitlab.registry import generators
from gaitlab.tasks.common import (
    Components,
    build,
    build_components,
    check_config,
    configured_job,
    gait_parameters,
    read_input_table,
    reject_evaluate_keys,
    source_file,
)
from gaitlab.tasks.step_lengths import base_vector, load_base
from gaitlab.tasks.walk import prepare as prepare_walk
from gaitlab.walking import simulate_walk

WALK_COLUMNS = ["step", "commanded_step", *R_COLUMNS]


@dataclass
class Gait:
    """One gait to play: steady (X with R) or a walk (X with commanded steps and R rows)."""

    label: str
    X: np.ndarray
    R: np.ndarray | None = None
    walk_steps: np.ndarray | None = None
    walk_R: np.ndarray | None = None


@dataclass
class SweepJob:
    """A sweep job's best gait, where its simulation goes and the row already there."""

    key: str
    generator: str
    X: np.ndarray
    path: Path
    simulated: dict[str, Any] | None = None


@dataclass
class SimulatePlan:
    """A checked simulate job."""

    components: Components
    settings: Any  # gaitlab.sim.playback.SimSettings
    cycles: int
    gait: Gait | None
    robustness: bool
    grid: dict[str, list] = field(default_factory=dict)
    workers: int = 2
    sweep_jobs: list[SweepJob] = field(default_factory=list)
    figures: bool = True
    animation: bool = True


#: simulate.sweeps: the table of every job's simulation, in the run directory.
SWEEPS_TABLE = "simulation_sweeps.parquet"

#: The most gait cycles a playback may run (its reference is held in memory whole).
MAX_CYCLES = 200


def _positive(section: Any, key: str, zero_ok: bool = False) -> float:
    value = section[key]
    ok = isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value)
    if not ok or value < 0 or (value == 0 and not zero_ok):
        bound = ">= 0" if zero_ok else "> 0"
        raise UserError(f"simulate.{key} must be a number {bound}, got {value}")
    return float(value)


def _divides(step: float, duration: float) -> bool:
    n = duration / step
    return abs(n - round(n)) < 1e-6


def _settings(cfg: DictConfig, components: Components) -> Any:
    from gaitlab.sim.mjcf import (
        FEEDFORWARD,
        INERTIA_MODELS,
        SERVO_DYNAMICS,
        ContactSettings,
        ServoSettings,
    )
    from gaitlab.sim.playback import SimSettings

    section = cfg.simulate
    timestep = _positive(section, "timestep")
    g = components.generator
    if not (_divides(timestep, g.period / 2) and _divides(timestep, g.t2)):
        raise UserError(
            f"simulate.timestep {timestep} s must divide t2 = {g.t2} s and the step "
            f"duration {g.period / 2} s"
        )
    if section.inertia not in INERTIA_MODELS:
        raise UserError(
            f"simulate.inertia {section.inertia!r} unknown; allowed: {', '.join(INERTIA_MODELS)}"
        )
    limit = section.torque_limit
    if limit is None:
        limit = components.robot.servo_torque_limit
        if limit is None:
            raise UserError(
                f"simulate.torque_limit is null and robot {components.robot.name} has no "
                "servo_torque_limit; set one of them (N m)"
            )
    else:
        limit = _positive(section, "torque_limit")
    save_every = _positive(section, "save_every")
    if save_every < timestep:
        raise UserError(f"simulate.save_every {save_every} s must be >= the timestep {timestep}")
    fraction = _positive(section, "height_fraction")
    if fraction >= 1:
        raise UserError(f"simulate.height_fraction must be in (0, 1), got {fraction}")
    if section.feedforward not in FEEDFORWARD:
        raise UserError(
            f"simulate.feedforward {section.feedforward!r} unknown; allowed: "
            f"{', '.join(FEEDFORWARD)}"
        )
    if section.servo_dynamics not in SERVO_DYNAMICS:
        raise UserError(
            f"simulate.servo_dynamics {section.servo_dynamics!r} unknown; allowed: "
            f"{', '.join(SERVO_DYNAMICS)}"
        )
    walked = _positive(section, "walked_fraction")
    if walked > 1:
        raise UserError(f"simulate.walked_fraction must be in (0, 1], got {walked}")
    ensemble = section.ensemble
    if isinstance(ensemble, bool) or not isinstance(ensemble, int) or not 1 <= ensemble <= 100:
        raise UserError(f"simulate.ensemble must be a whole number in [1, 100], got {ensemble}")
    spread = _positive(section, "ensemble_spread", zero_ok=True)
    if spread >= 1:
        raise UserError(f"simulate.ensemble_spread must be in [0, 1), got {spread}")
    servo = ServoSettings(
        _positive(section, "kp"),
        _positive(section, "kv", True),
        limit,
        dynamics=SERVO_DYNAMICS[section.servo_dynamics],
        feedforward=str(section.feedforward),
    )
    return SimSettings(
        timestep=timestep,
        inertia=str(section.inertia),
        servo=servo,
        walked_fraction=walked,
        max_stance_slip=_positive(section, "max_stance_slip", zero_ok=True),
        max_unplanned_contact=_positive(section, "max_unplanned_contact", zero_ok=True),
        ensemble=ensemble,
        ensemble_spread=spread,
        contact=ContactSettings(
            _positive(section, "timeconst"),
            _positive(section, "dampratio"),
            _positive(section, "friction"),
        ),
        save_every=save_every,
        pitch_limit=_positive(section, "pitch_limit"),
        height_fraction=fraction,
    )


def _grid(section: Any) -> dict[str, list]:
    from gaitlab.sim.mjcf import INERTIA_MODELS

    grid = {}
    for axis in ("kp", "timeconst", "friction"):
        values = list(section[f"grid_{axis}"])
        if not values or any(
            isinstance(v, bool) or not isinstance(v, (int, float)) or not v > 0 for v in values
        ):
            raise UserError(
                f"simulate.grid_{axis} {values} must be a non-empty list of numbers > 0"
            )
        grid[axis] = [float(v) for v in values]
    inertia = [str(v) for v in section.grid_inertia]
    if not inertia or any(v not in INERTIA_MODELS for v in inertia):
        raise UserError(
            f"simulate.grid_inertia {inertia} must be a non-empty list of "
            f"{', '.join(INERTIA_MODELS)}"
        )
    grid["inertia"] = inertia
    return grid


def _source_gait(cfg: DictConfig, components: Components) -> Gait:
    """The gait named by simulate.source / simulate.walk / params."""

    section = cfg.simulate
    source = section.source
    if section.walk:
        walk = prepare_walk(cfg)
        return Gait("walk.steps", walk.X, walk_steps=walk.steps, walk_R=walk.R_rows)
    if source is None:
        return Gait(
            "params" if cfg.params is not None else "paper",
            gait_parameters(cfg, components.generator),
        )
    allowed = (
        "a summary.parquet (x1..x11), step_lengths.parquet (desired_step_length, R, x1..x11) "
        "or walk_steps.parquet (step, commanded_step, R)"
    )
    frame = read_input_table(source, "simulate.source", [], allowed)
    columns = set(frame.columns)
    if set(WALK_COLUMNS) <= columns:
        frame = frame.sort_values("step")
        try:
            steps = frame["commanded_step"].to_numpy(dtype=float)
            R = frame[list(R_COLUMNS)].to_numpy(dtype=float)
        except (TypeError, ValueError):
            raise UserError(f"simulate.source {source}: steps and R must be numbers") from None
        if not len(frame) or not (np.isfinite(steps).all() and np.isfinite(R).all()):
            raise UserError(f"simulate.source {source}: no finite steps; allowed: {allowed}")
        X = base_vector(cfg, cfg.walk.base, components, "walk.base")
        return Gait(str(source), X, walk_steps=steps, walk_R=R)
    if not set(PARAM_COLUMNS) <= columns:
        raise UserError(f"simulate.source {source}: neither x1..x11 nor a walk; allowed: {allowed}")
    if "desired_step_length" in columns and set(R_COLUMNS) <= columns:
        X = load_base(source, components.generator_name, "simulate.source")
        wanted = section.step_length
        lengths = frame["desired_step_length"].to_numpy(dtype=float)
        row = 0 if wanted is None else int(np.argmin(np.abs(lengths - float(wanted))))
        R = frame[list(R_COLUMNS)].to_numpy(dtype=float)[row]
        return Gait(f"{source} (step {lengths[row]:g} m)", X, R=R)
    if len(frame) != 1:
        raise UserError(f"simulate.source {source}: {len(frame)} rows; allowed: {allowed}")
    return Gait(str(source), load_base(source, components.generator_name, "simulate.source"))


def with_source_file(cfg: DictConfig) -> tuple[DictConfig, str]:
    """``cfg`` (a copy) with ``simulate.source`` the table it names, and words saying which
    ("" where it names a file): a run directory's summary.parquet, or the job of a sweep
    directory that ``simulate.pick`` chooses (``gaitlab.tasks.common.source_file``)."""
    source = cfg.simulate.source
    path = Path(str(source)).expanduser()
    if not path.exists():
        raise UserError(
            f"simulate.source {path}: no such file or directory; allowed: a summary.parquet, "
            "step_lengths.parquet or walk_steps.parquet, a run directory holding a "
            "summary.parquet, or a sweep directory (its job by simulate.pick)"
        )
    if path.is_file():
        return cfg, ""
    wanted = configured_job(cfg, generators.name_of(build(cfg.generator, "generator")))
    file, described = source_file(
        source, "simulate.source", cfg.simulate.pick, wanted, "simulate.pick"
    )
    cfg = copy.deepcopy(cfg)
    cfg.simulate.source = str(file)
    return cfg, described


def with_recorded_settings(cfg: DictConfig) -> DictConfig:
    """A summary.parquet of objective=mujoco records its playbacks' simulate: settings
    (``gaitlab.records.SIMULATION_SETTINGS``): ``cfg`` (a copy) with those the command line
    does not set."""
    source = cfg.simulate.source
    frame = read_input_table(source, "simulate.source", [], "a summary.parquet")
    if SIMULATION_SETTINGS not in frame.columns or len(frame) != 1:
        return cfg
    text = frame[SIMULATION_SETTINGS].iloc[0]
    from gaitlab.sim.objective import SIMULATE_KEYS

    allowed = sorted(SIMULATE_KEYS)
    try:
        recorded = json.loads(str(text))
    except ValueError:
        recorded = None
    if not isinstance(recorded, dict) or not set(recorded) <= set(allowed):
        raise UserError(
            f"simulate.source {source}: {SIMULATION_SETTINGS} is not a JSON object of "
            f"simulate keys; allowed keys: {', '.join(allowed)}"
        )
    given = set()
    if HydraConfig.initialized():
        given = {o.split("=", 1)[0].lstrip("+~") for o in HydraConfig.get().overrides.task}
    cfg = copy.deepcopy(cfg)
    for key, value in recorded.items():
        if f"simulate.{key}" in given:
            continue
        if "${" in json.dumps(value):  # a handed file's text is data, never resolved
            raise UserError(
                f"simulate.source {source}: {SIMULATION_SETTINGS} has {key} = {value!r}, an "
                "interpolation; allowed: values"
            )
        try:
            cfg.simulate[key] = value
        except OmegaConfBaseException:
            raise UserError(
                f"simulate.source {source}: {SIMULATION_SETTINGS} has {key} = {value!r}, "
                f"not a valid simulate.{key}"
            ) from None
    return cfg


def _sweep_jobs(cfg: DictConfig, components: Components) -> list[SweepJob]:
    from gaitlab.sim.results import simulation_path

    jobs = []
    for sweep in cfg.simulate.sweeps:
        files = sorted((Path(str(sweep)) / "results").glob("*.parquet"))
        if not files:
            raise UserError(f"simulate.sweeps {sweep}: no results/*.parquet (not a sweep)")
        for file in files:
            frame = read_input_table(
                file, "simulate.sweeps", ["generator", *PARAM_COLUMNS], "a sweep's results file"
            )
            generator = str(frame["generator"].iloc[0])
            if generator not in generators:  # a benchmark's ("none"), or an unknown one
                raise UserError(
                    f"simulate.sweeps {file}: generator {generator!r} is no gait generator; "
                    f"allowed: sweeps of gait searches ({', '.join(generators.names())})"
                )
            X = frame[list(PARAM_COLUMNS)].to_numpy(dtype=float)[0]
            path = simulation_path(sweep, file.stem)
            jobs.append(SweepJob(file.stem, generator, X, path, _simulation_row(path)))
    return jobs


def _simulation_row(path: Path) -> dict[str, Any] | None:
    """The row of a job's simulation file (None: none yet), read back as task=simulate
    writes it (``gaitlab.io.read_table``: a readable Parquet file, then one row without an
    infinite number), else a one-line UserError: the sweep may be handed, and its rows go
    into ``simulation_sweeps.parquet``."""
    if not path.is_file():
        return None
    table = read_table(path)
    if table.num_rows != 1:
        raise UserError(
            f"{path}: {table.num_rows} rows; allowed: the one row of a job's simulation"
        )
    row = table.to_pylist()[0]
    for key, value in row.items():
        if isinstance(value, float) and math.isinf(value):
            raise UserError(f"{path}: {key} = {value}; allowed: finite numbers (or null)")
    return row


def prepare(cfg: DictConfig) -> SimulatePlan:
    """Validate the config and the gait source (no files written, nothing simulated)."""
    from gaitlab.sim import require_mujoco

    check_config(cfg)
    reject_evaluate_keys(
        cfg,
        "simulate",
        {k: f"simulate.{k}" for k in ("source", "step_length", "pick")},
    )
    try:
        require_mujoco()
    except ImportError as exc:
        raise UserError(str(exc)) from None
    described = ""
    if cfg.simulate.pick is not None and (cfg.simulate.source is None or cfg.simulate.sweeps):
        raise UserError(
            f"simulate.pick={cfg.simulate.pick} chooses a job of the sweep that "
            "simulate.source names; allowed: simulate.source=<sweep dir> with it (and "
            "without simulate.sweeps, which plays every job)"
        )
    if cfg.simulate.source is not None and not cfg.simulate.walk:
        cfg, described = with_source_file(cfg)
        cfg = with_recorded_settings(cfg)
    section = cfg.simulate
    cycles = section.cycles
    if isinstance(cycles, bool) or not isinstance(cycles, int) or not 1 <= cycles <= MAX_CYCLES:
        raise UserError(
            f"simulate.cycles must be a whole number >= 1 (at most {MAX_CYCLES}), got {cycles}"
        )
    workers = section.workers
    if isinstance(workers, bool) or not isinstance(workers, int) or workers < 1:
        raise UserError(f"simulate.workers must be a whole number >= 1, got {workers}")
    components = build_components(cfg)
    settings = _settings(cfg, components)
    grid = _grid(section) if section.robustness else {}
    if section.sweeps:
        if section.robustness:
            raise UserError("simulate.sweeps and simulate.robustness=true cannot be combined")
        jobs = _sweep_jobs(cfg, components)
        return SimulatePlan(
            components, settings, cycles, None, False, workers=workers, sweep_jobs=jobs
        )
    gait = _source_gait(cfg, components)
    if described:
        gait.label = described
    return SimulatePlan(
        components,
        settings,
        cycles,
        gait,
        bool(section.robustness),
        grid,
        workers,
        figures=bool(section.figures),
        animation=bool(section.animation),
    )


# -- run ----------------------------------------------------------------------------------------


def reference_of(plan: SimulatePlan, gait: Gait, generator: Any = None) -> Any:
    """The GaitReference of a gait at the simulation timestep."""
    from gaitlab.sim.playback import steady_reference, walk_reference

    comp = plan.components
    generator = generator or comp.generator
    dt = plan.settings.timestep
    if gait.walk_steps is None:
        return steady_reference(comp.robot, generator, gait.X, gait.R, plan.cycles, dt)
    walk = simulate_walk(
        comp.robot,
        generator,
        gait.X,
        gait.walk_steps,
        gait.walk_R,
        dt,
        comp.objective.landing_tolerance,
    )
    return walk_reference(walk, generator.period)


def simulation_frame(result: Any) -> pd.DataFrame:
    """simulation.parquet (gaitlab.records)."""
    columns: dict[str, Any] = {
        "t": result.t,
        "base_x": result.base[0],
        "base_z": result.base[1],
        "base_pitch": result.base[2],
    }
    for j, joint in enumerate(JOINTS):
        columns[f"q_{joint}"] = result.q[j]
        columns[f"qdot_{joint}"] = result.qdot[j]
        columns[f"tau_{joint}"] = result.tau[j]
    columns.update(
        cop_x=result.cop_x,
        normal_force=result.normal_force,
        contact_right=result.contact[0],
        contact_left=result.contact[1],
        sole_x_right=result.sole_x[0],
        sole_x_left=result.sole_x[1],
        support=np.where(result.support_right, "right", "left"),
        model_zmp_x=result.model_zmp_x,
    )
    return pd.DataFrame(columns)


def steps_frame(reference: Any, result: Any) -> pd.DataFrame:
    """simulation_steps.parquet: per landing, commanded, model and simulated step (m)."""
    return pd.DataFrame(
        {
            "step": np.arange(reference.landings.size),
            "landing_time": reference.landings,
            "commanded_step": reference.commanded,
            "model_step": reference.model_steps,
            "simulated_step": result.steps,
            "step_error": result.steps - reference.commanded,
        }
    )


def format_summary(row: dict[str, Any]) -> str:
    """The summary for the console."""
    verdict = (
        f"FELL at t = {row['fall_time']:.3f} s ({row['fall_reason']})" if row["fell"] else "no fall"
    )
    walked = "walked" if row["walked"] else "did not walk"
    return (
        f"  {verdict}; {row['cycles_completed']}/{row['cycles']} cycles; {walked}\n"
        f"  distance {row['distance']:.4f} m of nominal {row['nominal_distance']:.4f} m "
        f"({100 * row['distance_ratio']:.1f} %; median of {row['ensemble']}, spread "
        f"{row['distance_spread'] * 1000:.1f} mm)\n"
        f"  unplanned foot contact {row['unplanned_contact_time'] * 1000:.0f} ms/step, early "
        f"touchdown {row['early_touchdown'] * 1000:.0f} ms, stance slip "
        f"{row['stance_slip'] * 1000:+.2f} mm/step\n"
        f"  max |trunk pitch| {row['max_abs_pitch']:.4f} rad; CoP - model ZMP RMS "
        f"{row['cop_rms'] * 1000:.2f} mm\n"
        f"  energy/step {row['energy_per_step']:.4f} J; peak |tau| hip {row['peak_tau_hip']:.3f}, "
        f"knee {row['peak_tau_knee']:.3f}, ankle {row['peak_tau_ankle']:.3f} N m"
    )


def _describe(plan: SimulatePlan) -> str:
    from gaitlab.sim.grid import dynamics_label

    s = plan.settings
    return (
        f"kp {s.servo.kp:g} N m/rad, kv {s.servo.kv:g}, limit {s.servo.torque_limit:g} N m, "
        f"{dynamics_label(s.servo.dynamics)} servo dynamics, {s.servo.feedforward} feed-forward, "
        f"contact {s.contact.timeconst * 1000:g} ms, friction {s.contact.friction:g}, "
        f"{s.inertia} inertia, timestep {s.timestep * 1000:g} ms"
    )


def _run_single(plan: SimulatePlan, out_dir: Path) -> list[Path]:
    from gaitlab.plots.simulation import simulation_figures
    from gaitlab.sim.grid import settings_columns
    from gaitlab.sim.playback import HIP_HEIGHT, simulate

    comp = plan.components
    reference = reference_of(plan, plan.gait)
    start = time.perf_counter()
    result = simulate(comp.robot, reference, plan.settings)
    wall = time.perf_counter() - start
    row = {
        "source": plan.gait.label,
        "generator": comp.generator_name,
        "robot": comp.robot.name,
        **settings_columns(plan.settings),
        **result.summary,
        "wall_s": wall,
    }
    steps = steps_frame(reference, result)
    print(
        f"MuJoCo playback of the {comp.generator_name} gait ({plan.gait.label}) on "
        f"{comp.robot.name}: {_describe(plan)}\n{format_summary(row)}\n"
        f"  simulated {reference.t[-1]:.2f} s in {wall:.2f} s "
        f"({reference.t[-1] / wall:.1f}x real time)"
    )
    print("  step  commanded   model  simulated (m)")
    for _, s in steps.iterrows():
        print(
            f"  {int(s['step']):>4} {s['commanded_step']:10.4f} {s['model_step']:7.4f} "
            f"{s['simulated_step']:10.4f}"
        )
    frame = simulation_frame(result)
    written = [
        write_parquet(frame, out_dir / "simulation.parquet"),
        write_parquet(steps, out_dir / "simulation_steps.parquet"),
    ]
    if plan.figures:
        written += simulation_figures(
            frame,
            reference.landings,
            comp.robot,
            out_dir,
            HIP_HEIGHT,
            plan.settings.foot_length,
            plan.animation,
        )
    written.append(write_parquet(pd.DataFrame([row]), out_dir / "simulation_summary.parquet"))
    return written


def _run_robustness(plan: SimulatePlan, out_dir: Path) -> list[Path]:
    from gaitlab.sim.grid import grid_settings, run_many, settings_columns

    comp = plan.components
    reference = reference_of(plan, plan.gait)
    variants = grid_settings(
        plan.settings, **{k: plan.grid[k] for k in ("kp", "timeconst", "friction", "inertia")}
    )
    print(
        f"robustness grid of the {comp.generator_name} gait ({plan.gait.label}): "
        f"{len(variants)} variants on {plan.workers} worker(s)"
    )
    start = time.perf_counter()
    rows = run_many([(comp.robot, reference, v) for v in variants], plan.workers)
    wall = time.perf_counter() - start
    table = pd.DataFrame(
        [{**settings_columns(v), **r} for v, r in zip(variants, rows, strict=True)]
    ).assign(source=plan.gait.label, generator=comp.generator_name, robot=comp.robot.name)
    for _, r in table.iterrows():
        print(
            f"  kp {r['kp']:>5g}  contact {r['timeconst'] * 1000:>4g} ms  "
            f"friction {r['friction']:>3g}  "
            f"{r['inertia']:<5}  {'FELL' if r['fell'] else 'ok  '}  distance {r['distance']:.3f} m"
        )
    falls = int(table["fell"].sum())
    print(
        f"falls: {falls} of {len(table)}; distance median {table['distance'].median():.3f} m "
        f"(nominal {reference.nominal_distance:.3f} m); {wall:.1f} s"
    )
    return [write_parquet(table, out_dir / "robustness.parquet")]


def _run_sweeps(plan: SimulatePlan, out_dir: Path) -> list[Path]:
    from gaitlab.sim.grid import run_many, settings_columns

    comp = plan.components
    columns = settings_columns(plan.settings)
    jobs = [j for j in plan.sweep_jobs if not _simulated_alike(j, columns)]
    print(
        f"simulating the best gaits of {len(plan.sweep_jobs)} sweep job(s) "
        f"({len(plan.sweep_jobs) - len(jobs)} already done): {_describe(plan)}"
    )
    runs = []
    for job in jobs:
        generator = generators.get(job.generator)()
        runs.append(
            (comp.robot, reference_of(plan, Gait(job.key, job.X), generator), plan.settings)
        )
    written = []

    def save(i: int, row: dict[str, Any]) -> None:
        job = jobs[i]
        record = {
            "key": job.key,
            "generator": job.generator,
            **settings_columns(plan.settings),
            **row,
        }
        written.append(write_parquet(pd.DataFrame([record]), job.path))
        print(f"  {job.key}: {'FELL' if row['fell'] else 'ok'}, distance {row['distance']:.3f} m")

    run_many(runs, plan.workers, save)
    table = pd.concat(
        [pd.read_parquet(j.path).assign(sweep=str(j.path.parent.parent)) for j in plan.sweep_jobs],
        ignore_index=True,
    )
    written.append(write_parquet(table, out_dir / SWEEPS_TABLE))
    sweeps = ", ".join(dict.fromkeys(str(j.path.parent) for j in plan.sweep_jobs))
    print(f"results in {out_dir / SWEEPS_TABLE} (every job) and {sweeps} (one file per job)")
    return written


def _simulated_alike(job: SweepJob, columns: dict[str, Any]) -> bool:
    """Whether the job's simulation has these settings (else it is simulated again)."""
    row = job.simulated
    return row is not None and all(key in row and row[key] == v for key, v in columns.items())


def run(plan: SimulatePlan, out_dir: Path) -> list[Path]:
    """Simulate, print, and write the tables and figures; the last line printed says where
    they are."""
    if plan.sweep_jobs:
        return _run_sweeps(plan, out_dir)
    written = (_run_robustness if plan.robustness else _run_single)(plan, out_dir)
    print(f"results in {out_dir}")
    return written
