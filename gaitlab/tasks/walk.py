"""task=walk: consecutive commanded steps from rest (Sections 5.3 and 6.7).

``walk.steps`` are the commanded step lengths (m): ``steps[0]`` is the initial phase [0, t2]
(0: at rest, R all 0, feet together), every later entry one step ending with a landing (see
``gaitlab.walking.simulate_walk``). Each step's R factors come from a step-length mapper:
``walk.mapper_file`` (a ``mapper.json`` saved by task=step_lengths or ``mapper.save``) or,
if null, the configured mapper (``mapper=fis`` / ``mapper=lookup``) fitted on the paper's
Table 4. The base gait is ``walk.base`` (an earlier run's summary.parquet or
step_lengths.parquet) or ``params`` (null: the generator's published vector).

Writes ``walk.parquet`` (one row per time sample), ``walk_steps.parquet`` (one row per
step), the figures ``walk_steps.png`` (Figs 24/28), ``walk_swing_height.png`` (25/29),
``walk_zmp.png`` (26), ``zmp_step_changes.png`` (27: from rest to 1..5 cm with the same
mapper) and, with ``walk.animation``, ``walk.gif``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
from omegaconf import DictConfig

from gaitlab import limits, progress
from gaitlab.generators.base import JOINTS
from gaitlab.io import write_parquet
from gaitlab.mappers import PAPER_TABLE4, MapperFileError, load_mapper
from gaitlab.records import R_COLUMNS
from gaitlab.registry import mappers
from gaitlab.tasks.common import (
    Components,
    UserError,
    build,
    build_components,
    check_config,
    format_number,
    reject_evaluate_keys,
)
from gaitlab.tasks.step_lengths import base_vector
from gaitlab.walking import simulate_walk, swing_height_lower, walk_samples

#: Fig 27's step changes from rest (m).
STEP_CHANGES = (0.01, 0.02, 0.03, 0.04, 0.05)


@dataclass
class WalkPlan:
    """A checked walk job."""

    components: Components
    X: np.ndarray
    steps: np.ndarray
    R_rows: np.ndarray
    mapper: Any
    mapper_source: str
    dt: float
    animation: bool
    show_progress: bool = True


def load_walk_mapper(cfg: DictConfig, mapper_file: Any) -> tuple[Any, str]:
    """The fitted mapper and a sentence saying where it came from."""

    if mapper_file is not None:
        try:
            mapper = load_mapper(Path(str(mapper_file)).expanduser())
        except MapperFileError as exc:
            raise UserError(str(exc)) from None
        configured = mappers.name_of(build(cfg.mapper, "mapper"))
        if mapper.name != configured:
            raise UserError(
                f"walk.mapper_file {mapper_file} holds a {mapper.name} mapper but mapper="
                f"{configured}; allowed: mapper={mapper.name} with this file, or no "
                "walk.mapper_file"
            )
        return mapper, f"{mapper.name} mapper loaded from {mapper_file}"
    mapper = build(cfg.mapper, "mapper")
    try:
        mapper.fit(PAPER_TABLE4.step_lengths, PAPER_TABLE4.R)
    except ValueError as exc:
        raise UserError(f"mapper: {exc}") from None
    return mapper, f"{mappers.name_of(mapper)} mapper fitted on the paper's Table 4"


def commanded_steps(values: Any) -> np.ndarray:
    """The commanded step lengths as a non-empty finite float array, or a UserError."""
    allowed = "a non-empty list of step lengths in m, e.g. [0.0, 0.05, 0.041]"
    steps = [] if values is None else list(values)
    if not steps:
        raise UserError(f"walk.steps is empty; allowed: {allowed}")
    for value in steps:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise UserError(f"walk.steps holds {value!r}, not a number; allowed: {allowed}")
        if not math.isfinite(value):
            raise UserError(f"walk.steps holds {value}, not a finite number; allowed: {allowed}")
    return np.array(steps, dtype=float)


def prepare(cfg: DictConfig) -> WalkPlan:
    """Validate the config, load or fit the mapper and predict every step's R (no files)."""

    check_config(cfg)
    reject_evaluate_keys(cfg, "walk", {"source": "walk.base", "step_length": "walk.steps"})
    section = cfg.walk
    steps = commanded_steps(section.steps)
    components = build_components(cfg)
    try:
        n0, m = walk_samples(components.generator, float(cfg.dt))
    except ValueError as exc:
        raise UserError(str(exc)) from None
    samples = n0 + (steps.size - 1) * m + 1
    limits.check_memory(
        limits.walk_bytes(samples),
        f"a walk of {steps.size} steps at dt={cfg.dt:g} ({samples} samples) needs about "
        "{need} GB",
        cfg.memory_limit_gb,
    )
    X = base_vector(cfg, section.base, components, "walk.base")
    mapper, source = load_walk_mapper(cfg, section.mapper_file)
    try:
        with np.errstate(all="ignore"):  # a handed file's overflow is checked just below
            R_rows = np.asarray(mapper.predict(steps), dtype=float)
    except ValueError as exc:
        raise UserError(f"walk.steps: {exc}") from None
    low, high = limits.R_RANGE
    with np.errstate(invalid="ignore"):  # (to rounding: the paper's FIS gives -3e-15 at 0 m)
        inside = (R_rows >= low - 1e-9) & (R_rows <= high + 1e-9)  # (and so finite)
    if R_rows.shape != (steps.size, 4):
        raise UserError(
            f"the {source} predicts R factors of shape {R_rows.shape} for {steps.size} steps; "
            "allowed: 4 R factors a step (a mapper fitted by task=step_lengths)"
        )
    if not np.all(inside):
        k = int(np.flatnonzero(~inside.all(axis=1))[0])  # the first step out of range
        shown = [float(f"{v:.4g}") for v in R_rows[k]]
        raise UserError(
            f"the {source} predicts R factors {shown} for walk.steps[{k}] = {steps[k]:g} m; "
            f"allowed: R factors in [{low:g}, {high:g}] (a mapper fitted by task=step_lengths)"
        )
    R_rows = np.clip(R_rows, low, high)  # (the rounding) as every R factor gaitlab reads back
    return WalkPlan(
        components,
        X,
        steps,
        R_rows,
        mapper,
        source,
        float(cfg.dt),
        bool(section.animation),
        bool(cfg.progress),
    )


def walk_frame(result: Any) -> pd.DataFrame:
    """walk.parquet: the trajectory.parquet columns plus the walk's own (gaitlab.records)."""
    columns: dict[str, Any] = {"t": result.t}
    for j, joint in enumerate(JOINTS):
        columns[f"theta_{joint}"] = result.theta[j]
        columns[f"omega_{joint}"] = result.omega[j]
        columns[f"alpha_{joint}"] = result.alpha[j]
    columns.update(
        zmp_y=result.zmp_y,
        swing_foot_y=result.swing_y,
        swing_foot_z=result.swing_z,
        trunk_vy=result.trunk_vy,
        support=np.where(result.support_right, "right", "left"),
        step=result.step.astype(np.int64),
        commanded_step=result.commanded,
        achieved_step=result.achieved,
        support_foot_world_y=result.support_world_y,
        swing_foot_world_y=result.swing_world_y,
        zmp_world_y=result.zmp_world_y,
        hip_world_y=result.hip_world_y,
    )
    for k, name in enumerate(("R_rhs", "R_rks", "R_lhs", "R_lks")):
        columns[name] = result.R[k]
    return pd.DataFrame(columns)


def steps_frame(result: Any, lower_bounds: np.ndarray) -> pd.DataFrame:
    """walk_steps.parquet: one row per step (gaitlab.records)."""
    rows = []
    for s, lower in zip(result.steps, lower_bounds, strict=True):
        rows.append(
            {
                "step": s.step,
                "support": s.support,
                "start": s.start,
                "end": s.end,
                "commanded_step": s.commanded,
                **{c: float(v) for c, v in zip(R_COLUMNS, s.R, strict=True)},
                "achieved_step": s.achieved,
                "step_error": s.error,
                "landing_height": s.landing_height,
                "max_swing_height": s.max_swing_height,
                "min_clearance": s.min_clearance,
                "swing_height_lower": lower,
                "lifted": s.lifted,
                "premature_landing": s.premature_landing,
                "zmp_min": s.zmp_min,
                "zmp_max": s.zmp_max,
                "max_abs_zmp": s.max_abs_zmp,
            }
        )
    return pd.DataFrame(rows)


def _lower_bounds(steps: np.ndarray) -> np.ndarray:

    inside = (steps >= 0) & (steps <= 0.05)
    out = np.full(steps.shape, np.nan)
    out[inside] = swing_height_lower(steps[inside])
    return out


def format_steps(frame: pd.DataFrame) -> str:
    """Per-step commanded vs achieved step, swing height, ZMP range and premature landing."""
    head = (
        f"{'step':>4} {'support':>7} {'commanded':>9} {'achieved':>9} {'error':>8} "
        f"{'h_max':>7} {'h_low':>6} {'min_clr':>8} {'ZMP range (m)':>17} {'premature':>9}"
    )
    lines = [head, "-" * len(head)]
    for _, r in frame.iterrows():
        low = "-" if not np.isfinite(r["swing_height_lower"]) else f"{r['swing_height_lower']:.4f}"
        lines.append(
            f"{int(r['step']):>4} {r['support']:>7} {r['commanded_step']:9.4f} "
            f"{format_number(r['achieved_step'], '9.5f')} "
            f"{format_number(r['step_error'] * 1000, '+6.3f')}mm "
            f"{r['max_swing_height']:7.5f} {low:>6} "
            f"{format_number(r['min_clearance'] * 1000, '+6.3f')}mm "
            f"[{format_number(r['zmp_min'], '+.4f')}, {format_number(r['zmp_max'], '+.4f')}] "
            f"{'yes' if r['premature_landing'] else 'no':>9}"
        )
    return "\n".join(lines)


def step_change_walks(plan: WalkPlan) -> dict[str, pd.DataFrame]:
    """Fig 27's walks: from rest (0 m) to each of STEP_CHANGES and one more such step."""

    comp = plan.components
    lo, hi = plan.mapper.step_length_min_, plan.mapper.step_length_max_
    walks = {}
    if not lo <= 0.0 <= hi:
        return walks
    for L in STEP_CHANGES:
        if not lo <= L <= hi:
            continue
        result = simulate_walk(
            comp.robot,
            comp.generator,
            plan.X,
            [0.0, L, L],
            plan.mapper,
            plan.dt,
            comp.objective.landing_tolerance,
        )
        walks[f"0 -> {L * 100:g} cm"] = walk_frame(result)
    return walks


def run(plan: WalkPlan, out_dir: Path) -> list[Path]:
    """Simulate the walk, print the per-step table, write the tables, figures and GIF."""
    from gaitlab.plots.walk import walk_figures, zmp_step_changes_figure

    comp = plan.components
    objective = comp.objective
    print(
        f"walk of {len(plan.steps)} step(s) with the {plan.mapper_source}; "
        f"{comp.generator_name} gait on {comp.robot.name}, dt = {plan.dt} s"
    )
    parts = progress.Steps(3, "walk", plan.show_progress)
    parts.start("simulating")
    result = simulate_walk(
        comp.robot,
        comp.generator,
        plan.X,
        plan.steps,
        plan.R_rows,
        plan.dt,
        objective.landing_tolerance,
    )
    walk = walk_frame(result)
    lower = _lower_bounds(plan.steps)
    steps = steps_frame(result, lower)
    half_foot = objective.support_half_length
    written = [
        write_parquet(walk, out_dir / "walk.parquet"),
        write_parquet(steps, out_dir / "walk_steps.parquet"),
    ]
    parts.start("figures" + (" and walk.gif" if plan.animation else ""))
    written += walk_figures(
        walk,
        steps,
        comp.robot,
        out_dir,
        half_foot=half_foot,
        safety_factor=objective.safety_factor,
        lower_bounds=lower,
        animation=plan.animation,
    )
    parts.start("Fig 27's step changes from rest")
    changes = step_change_walks(plan)
    if changes:
        written.append(
            zmp_step_changes_figure(
                changes, out_dir / "zmp_step_changes.png", half_foot, comp.generator.t2
            )
        )
    parts.close()
    print(format_steps(steps))
    print(
        f"max |ZMP_y| {result.max_abs_zmp:.4f} m (support polygon +-{half_foot:g} m); "
        f"premature landing: {'yes' if result.premature_landing else 'no'}"
    )
    if changes:
        peaks = ", ".join(f"{k}: {np.abs(v['zmp_y']).max():.4f} m" for k, v in changes.items())
        print(f"Fig 27, max |ZMP_y| when the step changes from rest: {peaks}")
    print(f"results in {out_dir}")
    return written
