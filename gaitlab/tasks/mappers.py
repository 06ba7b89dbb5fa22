"""task=mappers: step-length mappers compared over commanded step lengths (Section 6.7).

For commanded step lengths 0 .. 0.05 m every ``mappers.step`` (1 mm), each mapper predicts
the R factors and the paper's objective scores the steady gait of the base vector with them,
with S6's target = the commanded step and S7's band from Table 3 (one batched evaluation per
mapper). Mappers: ``mappers.names`` (registered mappers with default hyperparameters, or the
configured ``mapper`` ones for its own name), fitted on ``mappers.table`` (a
step_lengths.parquet written by task=step_lengths; null: the paper's Table 4), plus
``mappers.mapper_file`` (a saved, fitted mapper) if given. The base gait is ``mappers.base``
(a summary.parquet or step_lengths.parquet) or ``params`` (null: the generator's published
vector).

Writes ``mappers.parquet`` (one row per mapper and commanded step), ``mappers.md`` (a summary
per mapper and a per-centimetre table) and ``mappers.png``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
from omegaconf import DictConfig

from gaitlab import progress
from gaitlab.io import write_atomic, write_parquet
from gaitlab.mappers import PAPER_TABLE4, MapperFileError, load_mapper
from gaitlab.records import R_COLUMNS, TERM_COLUMNS
from gaitlab.registry import UnknownComponentError, mappers
from gaitlab.tasks.common import (
    Components,
    UserError,
    build,
    build_components,
    check_dt,
    read_input_table,
)
from gaitlab.tasks.step_lengths import base_vector
from gaitlab.walking import swing_height_lower

#: The commanded range (m): Table 3's, with the standing row at 0.
RANGE = (0.0, 0.05)


@dataclass
class MappersPlan:
    """A checked mappers job: the fitted mappers and their predictions."""

    components: Components
    X: np.ndarray
    commanded: np.ndarray
    mappers: dict[str, Any]
    predictions: dict[str, np.ndarray]
    training: str
    show_progress: bool = False


def training_table(path: Any) -> tuple[np.ndarray, np.ndarray, str]:
    """Step lengths and R rows to fit on: a step_lengths.parquet, or the paper's Table 4."""

    if path is None:
        return PAPER_TABLE4.step_lengths, PAPER_TABLE4.R, "the paper's Table 4"
    file = Path(str(path)).expanduser()
    frame = read_input_table(
        file,
        "mappers.table",
        ["desired_step_length", *R_COLUMNS],
        "a step_lengths.parquet (desired_step_length, R_hs_support, ..., R_ks_swing)",
    )
    try:
        x = frame["desired_step_length"].to_numpy(dtype=float)
        y = frame[list(R_COLUMNS)].to_numpy(dtype=float)
    except (TypeError, ValueError):
        raise UserError(f"mappers.table {file}: step lengths and R must be numbers") from None
    return x, y, str(file)


def commanded_grid(step: Any) -> np.ndarray:
    """0 .. 0.05 m every ``step`` (m)."""
    lo, hi = RANGE
    if (
        isinstance(step, bool)
        or not isinstance(step, (int, float))
        or not (math.isfinite(step) and 0 < step <= hi - lo)
    ):
        raise UserError(f"mappers.step = {step}; allowed: a spacing in (0, {hi - lo:g}] m")
    n = int(math.floor((hi - lo) / step + 1e-9))
    grid = lo + step * np.arange(n + 1)
    if hi - grid[-1] > 1e-12:
        grid = np.append(grid, hi)
    return np.round(grid, 12)


def build_mappers(cfg: DictConfig, section: Any, x: np.ndarray, y: np.ndarray) -> dict[str, Any]:
    """The named mappers fitted on (x, y), plus the saved one."""

    names = list(section.names)
    if not names and section.mapper_file is None:
        raise UserError(
            f"mappers.names is empty and no mappers.mapper_file given; allowed: names from "
            f"{', '.join(mappers.names())}"
        )
    configured = build(cfg.mapper) if cfg.mapper is not None else None
    configured_name = mappers.name_of(configured) if configured is not None else None
    out: dict[str, Any] = {}
    for name in names:
        if name in out:
            raise UserError(f"mappers.names repeats {name!r}; allowed: each mapper once")
        try:
            cls = mappers.get(str(name))
        except UnknownComponentError as exc:
            raise UserError(f"mappers.names: {exc}") from None
        mapper = build(cfg.mapper) if name == configured_name else cls()
        try:
            out[name] = mapper.fit(x, y)
        except ValueError as exc:
            raise UserError(f"mappers: cannot fit {name} on the table ({exc})") from None
    if section.mapper_file is not None:
        try:
            loaded = load_mapper(Path(str(section.mapper_file)).expanduser())
        except MapperFileError as exc:
            raise UserError(str(exc)) from None
        out[f"file:{loaded.name}"] = loaded
    return out


def prepare(cfg: DictConfig) -> MappersPlan:
    """Validate the config, fit the mappers and predict every commanded step (no files)."""

    check_dt(cfg)
    if "mappers" not in cfg:
        raise UserError(
            "the mappers: config section is missing; GaitlabConfig needs "
            "mappers: MappersConfig (gaitlab.schema)"
        )
    section = cfg.mappers
    commanded = commanded_grid(section.step)
    components = build_components(cfg)
    X = base_vector(cfg, section.base, components, "mappers.base")
    x, y, training = training_table(section.table)
    fitted = build_mappers(cfg, section, x, y)
    predictions = {}
    for name, mapper in fitted.items():
        try:
            predictions[name] = np.asarray(mapper.predict(commanded), dtype=float)
        except ValueError as exc:
            raise UserError(f"mapper {name}: {exc}") from None
    return MappersPlan(components, X, commanded, fitted, predictions, training, bool(cfg.progress))


def compare(plan: MappersPlan) -> pd.DataFrame:
    """mappers.parquet: every term for each mapper and commanded step (one evaluate each)."""

    objective = plan.components.objective
    lower = swing_height_lower(plan.commanded)
    X = np.broadcast_to(plan.X, (plan.commanded.size, plan.X.size))
    frames = []
    parts = progress.Steps(len(plan.predictions), "mappers", plan.show_progress)
    for name, R in plan.predictions.items():
        parts.start(f"evaluating {name}")
        terms = objective.evaluate(
            X, R, desired_step_length=plan.commanded, swing_height_lower=lower
        )
        frame = pd.DataFrame({"mapper": name, "commanded_step": plan.commanded})
        for k, column in enumerate(R_COLUMNS):
            frame[column] = R[:, k]
        for key in TERM_COLUMNS:
            frame[key] = terms[key].astype(bool) if key == "feasible" else terms[key]
        frame["step_error"] = frame["step_length"] - frame["commanded_step"]
        frame["swing_height_lower"] = lower
        frame["swing_height_upper"] = objective.swing_height_upper
        frame["in_band"] = (frame["max_swing_height"] >= lower) & (
            frame["max_swing_height"] <= objective.swing_height_upper
        )
        frame["landing_height"] = terms["S9"] / 2  # |height| at each landing
        frames.append(frame)
    parts.close()
    return pd.concat(frames, ignore_index=True)


def summary(frame: pd.DataFrame) -> pd.DataFrame:
    """One row per mapper: step error, swing-height band and feasibility over the grid."""
    rows = []
    for name, g in frame.groupby("mapper", sort=False):
        err = g["step_error"].abs()
        rows.append(
            {
                "mapper": name,
                "commanded": len(g),
                "max_abs_step_error_mm": 1000 * err.max(),
                "mean_abs_step_error_mm": 1000 * err.mean(),
                "within_1mm": int((err <= 1e-3).sum()),
                "in_band": int(g["in_band"].sum()),
                "feasible": int(g["feasible"].sum()),
                "max_landing_height_mm": 1000 * g["landing_height"].max(),
                "max_abs_zmp_m": float(np.maximum(g["zmp_max"].abs(), g["zmp_min"].abs()).max()),
                "infeasible_at_mm": ", ".join(
                    f"{1000 * v:g}" for v in g.loc[~g["feasible"], "commanded_step"]
                )
                or "-",
            }
        )
    return pd.DataFrame(rows)


def _markdown(frame: pd.DataFrame, floatfmt: str = ".4g") -> str:
    """A plain GitHub-style markdown table (no extra dependency)."""
    cols = list(frame.columns)

    def cell(v: Any) -> str:
        if isinstance(v, (bool, np.bool_)):
            return "yes" if v else "no"
        if isinstance(v, (float, np.floating)):
            return format(float(v), floatfmt)
        return str(v)

    lines = ["| " + " | ".join(cols) + " |", "|" + "|".join("---" for _ in cols) + "|"]
    for _, row in frame.iterrows():
        lines.append("| " + " | ".join(cell(row[c]) for c in cols) + " |")
    return "\n".join(lines)


def markdown_report(plan: MappersPlan, frame: pd.DataFrame, table: pd.DataFrame) -> str:
    """mappers.md: the summary per mapper and the comparison every centimetre."""
    comp = plan.components
    per_cm = frame[
        np.isclose(np.round(frame["commanded_step"] * 100), frame["commanded_step"] * 100)
    ]
    wide = per_cm.assign(
        step_cm=lambda f: f["commanded_step"] * 100,
        error_mm=lambda f: f["step_error"] * 1000,
        h_max_mm=lambda f: f["max_swing_height"] * 1000,
        h_low_mm=lambda f: f["swing_height_lower"] * 1000,
    )[["mapper", "step_cm", "error_mm", "h_max_mm", "h_low_mm", "feasible", "score"]]
    return (
        f"# Step-length mappers compared\n\n"
        f"Commanded steps {plan.commanded[0]:g} .. {plan.commanded[-1]:g} m "
        f"({plan.commanded.size} values); mappers fitted on {plan.training}; "
        f"{comp.generator_name} base gait on {comp.robot.name}, dt = {comp.objective.dt} s. "
        f"Each R row is scored by the paper's objective with S6's target = the commanded step "
        f"and S7's band = Table 3's lower bound .. {comp.objective.swing_height_upper:g} m.\n\n"
        f"## Summary\n\n{_markdown(table)}\n\n"
        f"## Every centimetre\n\n{_markdown(wide, '.4f')}\n"
    )


def run(plan: MappersPlan, out_dir: Path) -> list[Path]:
    """Compare, print the summary, write mappers.parquet, mappers.md and mappers.png."""
    from gaitlab.plots.walk import mapper_comparison_figure

    print(
        f"comparing {', '.join(plan.mappers)} over {plan.commanded.size} commanded steps "
        f"({plan.commanded[0]:g} .. {plan.commanded[-1]:g} m), fitted on {plan.training}"
    )
    frame = compare(plan)
    table = summary(frame)
    with pd.option_context("display.width", 200, "display.max_columns", 20):
        print(table.to_string(index=False, float_format=lambda v: f"{v:.4g}"))
    text = markdown_report(plan, frame, table)
    written = [
        write_parquet(frame, out_dir / "mappers.parquet"),
        write_atomic(out_dir / "mappers.md", lambda tmp: tmp.write_text(text, encoding="utf-8")),
        mapper_comparison_figure(
            frame, out_dir / "mappers.png", plan.components.objective.swing_height_upper
        ),
    ]
    print(f"results in {out_dir}")
    return written
