"""task=evaluate: every term of the paper's objective for one gait, its time series and figures.

Also the gait's inverse dynamics (gaitlab.dynamics): peak |torque| per joint kind, the
mechanical energy per step, and, where the joint velocities jump (the original GAOFSF at
t3 and t6), the impulses a rigid robot would need there (not in the smooth torques).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd
from omegaconf import DictConfig

from gaitlab.dynamics import (
    JOINT_KINDS,
    JointTorques,
    VelocityJump,
    energy_per_step,
    joint_torques,
    net_work_per_step,
    velocity_jumps,
)
from gaitlab.generators.base import JOINTS
from gaitlab.io import write_parquet
from gaitlab.records import (
    PARAM_COLUMNS,
    R_COLUMNS,
    terms_row,
    torque_columns,
    trajectory_frame,
    vector_columns,
)
from gaitlab.tasks.common import (
    Components,
    build_components,
    check_dt,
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
    check_dt(cfg)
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


def dynamics_row(torques: JointTorques, dt: float, jumps: list[VelocityJump]) -> dict[str, object]:
    """The inverse-dynamics columns of evaluation.parquet (gaitlab.records)."""
    peak = torques.peak()
    return {
        **{f"peak_tau_{kind}": float(peak[kind][0]) for kind in JOINT_KINDS},
        "energy_per_step": float(energy_per_step(torques, dt)[0]),
        "net_work_per_step": float(net_work_per_step(torques, dt)[0]),
        "velocity_jumps": len(jumps),
        "max_ground_impulse": max((abs(j.ground_impulse) for j in jumps), default=0.0),
    }


def format_dynamics(row: dict[str, object], jumps: list[VelocityJump]) -> str:
    """Peak torques, energy per step and the impulses at velocity jumps, for the console."""
    lines = [
        "inverse dynamics (point masses, support foot fixed):",
        *(f"  {f'peak |tau_{k}|':<17} {row[f'peak_tau_{k}']:>12.4f} N m" for k in JOINT_KINDS),
        f"  {'energy/step':<17} {row['energy_per_step']:>12.4f} J (sum |tau omega| dt), "
        f"net work {row['net_work_per_step']:+.2e} J",
    ]
    for j in jumps:
        impulses = " ".join(f"{name} {v:+.4f}" for name, v in zip(JOINTS, j.impulse, strict=True))
        lines.append(
            f"  velocity jump at t = {j.t:.3f} s: ground moment impulse {j.ground_impulse:+.4f} "
            f"N m s; joint impulses (N m s) {impulses}"
        )
    return "\n".join(lines)


def run(plan: EvaluatePlan, out_dir: Path) -> list[Path]:
    """Evaluate, print the table and write the Parquet files (and figures)."""
    comp = plan.components
    objective = comp.objective
    terms = objective.evaluate(plan.params[None, :], plan.R)
    row = evaluation_row(plan, terms)
    sim = objective.simulate(plan.params[None, :], plan.R[None, :])
    torques = joint_torques(comp.robot, sim.trajectories, sim.support_right)
    jumps = velocity_jumps(
        comp.robot, comp.generator, plan.params, sim.trajectories.t, plan.R[None, :]
    )
    row.update(dynamics_row(torques, objective.dt, jumps))
    trajectory = trajectory_frame(sim).assign(**torque_columns(torques))
    print(
        f"gait {plan.components.generator_name} on {row['robot']} at dt = {row['dt']} s, "
        f"R = {plan.R.tolist()}\n{format_terms(row)}\n{format_dynamics(row, jumps)}"
    )
    written = [
        write_parquet(pd.DataFrame([row]), out_dir / "evaluation.parquet"),
        write_parquet(trajectory, out_dir / "trajectory.parquet"),
    ]
    if plan.plots:
        from gaitlab.plots import gait_figures

        written += gait_figures(trajectory, plan.components.robot, out_dir)
    return written
