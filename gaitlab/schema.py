"""The typed config schema: the top-level keys and each task's section (Hydra structured configs).

This is the config layer of gaitlab's flow (config -> instantiate -> run -> records -> Parquet
-> analysis): it imports nothing of gaitlab's, and every task reads its section from here.
Component groups (robot, generator, objective, optimizer, mapper) are typed by their own
structured configs, made from the components' ``__init__`` signatures (``gaitlab.config``).
"""

from __future__ import annotations

import dataclasses
from typing import Any, Optional


@dataclasses.dataclass
class AnalyzeConfig:
    """Settings of ``task=analyze`` (the ``analyze:`` config section)."""

    # Sweep directories (made by ``gaitlab -m ...``), relative to the working directory.
    sweeps: list[str] = dataclasses.field(default_factory=list)
    # Columns of the results to group the runs by (any run-describing column, e.g. a
    # dotted override such as optimizer.generations).
    by: list[str] = dataclasses.field(default_factory=lambda: ["optimizer", "generator"])
    # The group the others are compared with: one value per ``by`` column; null: the first
    # group in sorted order.
    baseline: Optional[list[str]] = None  # noqa: UP045 - OmegaConf needs typing.Optional
    # Write the figures (convergence, strategy probabilities, box plots, ECDF).
    figures: bool = True


@dataclasses.dataclass
class MappersConfig:
    """Settings of ``task=mappers`` (the ``mappers:`` config section)."""

    names: list[str] = dataclasses.field(default_factory=lambda: ["fis", "lookup"])
    mapper_file: Optional[str] = None  # noqa: UP045 - a saved mapper, compared as well
    table: Optional[str] = None  # noqa: UP045 - a step_lengths.parquet; null: paper's Table 4
    base: Optional[str] = None  # noqa: UP045 - a summary.parquet; null: ``params`` / paper's
    step: float = 0.001  # spacing of the commanded step lengths (m)


@dataclasses.dataclass
class ReportConfig:
    """Settings of ``task=report`` (the ``report:`` config section)."""

    dir: str = "outputs/paper-report"
    seeds: int = 10
    launcher: str = "joblib"  # the Hydra launcher of the optimisation grid


@dataclasses.dataclass
class StepLengthsConfig:
    """Settings of ``task=step_lengths`` (the ``step_lengths:`` config section)."""

    lengths: list[float] = dataclasses.field(default_factory=lambda: [0.04, 0.03, 0.02, 0.01])
    base: Optional[str] = None  # noqa: UP045 - a summary.parquet; null: ``params`` / paper's
    lower: float = 0.0  # search box of every R factor (Table 4 lies in [0, 1])
    upper: float = 1.0


@dataclasses.dataclass
class WalkConfig:
    """Settings of ``task=walk`` (the ``walk:`` config section)."""

    steps: list[float] = dataclasses.field(
        default_factory=lambda: [0.0, 0.05, 0.041, 0.033, 0.025, 0.017, 0.0]
    )
    mapper_file: Optional[str] = None  # noqa: UP045 - a fitted mapper; null: fit Table 4
    base: Optional[str] = None  # noqa: UP045 - a summary.parquet; null: ``params`` / paper's
    animation: bool = True  # write walk.gif


@dataclasses.dataclass
class SimulateConfig:
    """Settings of ``task=simulate`` (the ``simulate:`` config section, gaitlab.sim)."""

    # The gait: null: ``params`` / the generator's published vector; or a summary.parquet,
    # step_lengths.parquet (its row nearest ``step_length``) or walk_steps.parquet (a walk,
    # re-planned at the simulation timestep with the file's commanded steps and R rows).
    source: Optional[str] = None  # noqa: UP045 - OmegaConf needs typing.Optional
    step_length: Optional[float] = None  # noqa: UP045 - row of a step_lengths source
    walk: bool = False  # play the walk of the walk: section (walk.steps, mapper) instead
    cycles: int = 5  # gait cycles of a steady gait
    timestep: float = 0.00025  # s
    kp: float = 40.0  # servo stiffness, N m/rad
    kv: float = 0.5  # servo damping, N m s/rad
    torque_limit: Optional[float] = None  # noqa: UP045 - N m; null: robot's servo_torque_limit
    timeconst: float = 0.004  # contact time constant (s), MuJoCo solref
    dampratio: float = 1.0  # contact damping ratio
    friction: float = 1.0  # sliding friction coefficient
    inertia: str = "rods"  # link inertia model: point, rods, boxes
    save_every: float = 0.001  # s between the samples of simulation.parquet
    pitch_limit: float = 0.5  # rad: |trunk pitch| beyond this is a fall
    height_fraction: float = 0.5  # hip below this fraction of its initial height is a fall
    figures: bool = True  # CoP/ZMP and base figures
    animation: bool = True  # simulation.gif
    # The robustness grid (simulate.robustness=true): every combination of these lists.
    robustness: bool = False
    grid_kp: list[float] = dataclasses.field(default_factory=lambda: [20.0, 40.0, 80.0, 160.0])
    grid_timeconst: list[float] = dataclasses.field(default_factory=lambda: [0.002, 0.004, 0.01])
    grid_friction: list[float] = dataclasses.field(default_factory=lambda: [0.5, 1.0])
    grid_inertia: list[str] = dataclasses.field(default_factory=lambda: ["rods", "boxes"])
    workers: int = 2  # processes for the grid and for sweeps
    # Sweep directories: simulate the best gait of every job into DIR/simulation/.
    sweeps: list[str] = dataclasses.field(default_factory=list)


@dataclasses.dataclass
class GaitlabConfig:
    """Top-level keys shared by the tasks (component groups are typed by their own schemas)."""

    task: str = "optimize"
    seed: int = 0
    dt: float = 0.01
    params: Optional[list[float]] = None  # noqa: UP045 - null: the generator's published vector
    R: list[float] = dataclasses.field(default_factory=lambda: [1.0, 1.0, 1.0, 1.0])
    plots: bool = False
    progress: bool = True
    progress_every: int = 10
    robot: Any = None
    generator: Any = None
    objective: Any = None
    optimizer: Any = None
    mapper: Any = None
    step_lengths: StepLengthsConfig = dataclasses.field(default_factory=StepLengthsConfig)
    walk: WalkConfig = dataclasses.field(default_factory=WalkConfig)
    mappers: MappersConfig = dataclasses.field(default_factory=MappersConfig)
    report: ReportConfig = dataclasses.field(default_factory=ReportConfig)
    analyze: AnalyzeConfig = dataclasses.field(default_factory=AnalyzeConfig)
    simulate: SimulateConfig = dataclasses.field(default_factory=SimulateConfig)
