"""task=evaluate: every term of the paper's objective for one gait, its time series and figures."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd
from omegaconf import DictConfig

from gaitlab.io import write_parquet
from gaitlab.records import (
    PARAM_COLUMNS,
    R_COLUMNS,
    terms_row,
    trajectory_frame,
    vector_columns,
)
from gaitlab.tasks.common import (
    Components,
    build_components,
    check_config,
    format_terms,
    gait_parameters,
    r_factors,
)


@dataclass
class EvaluatePlan:
    """A checked evaluate job: components, the gait vector and its R factors."""

    components: Components
    params: np.ndarray
    R: np.ndarray
    plots: bool


def prepare(cfg: DictConfig) -> EvaluatePlan:
    """Validate the config and build what the evaluation needs (no files touched)."""
    check_config(cfg)
    components = build_components(cfg)
    params = gait_parameters(cfg, components.generator)
    return EvaluatePlan(components, params, r_factors(cfg.R), bool(cfg.plots))


def evaluation_row(plan: EvaluatePlan, terms: dict[str, np.ndarray]) -> dict[str, object]:
    """The one row of evaluation.parquet."""
    comp = plan.components
    return {
        "generator": comp.generator_name,
        "robot": comp.robot.name,
        "dt": comp.objective.dt,
        **terms_row(terms),
        **vector_columns(PARAM_COLUMNS, plan.params),
        **vector_columns(R_COLUMNS, plan.R),
    }


def run(plan: EvaluatePlan, out_dir: Path) -> list[Path]:
    """Evaluate, print the table and write the Parquet files (and figures)."""
    objective = plan.components.objective
    terms = objective.evaluate(plan.params[None, :], plan.R)
    row = evaluation_row(plan, terms)
    sim = objective.simulate(plan.params[None, :], plan.R[None, :])
    trajectory = trajectory_frame(sim)
    print(
        f"gait {plan.components.generator_name} on {row['robot']} at dt = {row['dt']} s, "
        f"R = {plan.R.tolist()}\n{format_terms(row)}"
    )
    written = [
        write_parquet(pd.DataFrame([row]), out_dir / "evaluation.parquet"),
        write_parquet(trajectory, out_dir / "trajectory.parquet"),
    ]
    if plan.plots:
        from gaitlab.plots import gait_figures

        written += gait_figures(trajectory, plan.components.robot, out_dir)
    return written
