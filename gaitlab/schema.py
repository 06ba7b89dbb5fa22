"""The typed config schema: the top-level keys and each task's section (Hydra structured configs).

This is the config layer of gaitlab's flow (config -> instantiate -> run -> records -> Parquet
-> analysis): it imports only gaitlab's leaf modules (errors, limits), and every task reads its
section from here. Each dataclass checks its numbers in ``__post_init__`` (type, finiteness,
range) and raises ``gaitlab.errors.InvalidValue`` naming the dotted key; the tasks run these
checks on the composed config (``OmegaConf.to_object``) before building anything.
Component groups (robot, generator, objective, optimizer, mapper) are typed by their own
structured configs, made from the components' ``__init__`` signatures (``gaitlab.config``).
"""

from __future__ import annotations

import dataclasses
from typing import Any, Optional

from gaitlab.errors import InvalidValue, check_number, check_numbers
from gaitlab.limits import PARAMETER_RANGE, R_RANGE, SEED_RANGE

#: Longest commanded step length (m): Table 3's range.
MAX_STEP = 0.05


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

    def __post_init__(self) -> None:
        check_number("mappers.step", self.step, 0, MAX_STEP, low_open=True, unit="m")


@dataclasses.dataclass
class ReportConfig:
    """Settings of ``task=report`` (the ``report:`` config section)."""

    dir: str = "outputs/paper-report"
    seeds: int = 10
    launcher: str = "joblib"  # the Hydra launcher of the optimisation grid

    def __post_init__(self) -> None:
        check_number("report.seeds", self.seeds, 1, 1000, integer=True)


@dataclasses.dataclass
class StepLengthsConfig:
    """Settings of ``task=step_lengths`` (the ``step_lengths:`` config section)."""

    lengths: list[float] = dataclasses.field(default_factory=lambda: [0.04, 0.03, 0.02, 0.01])
    base: Optional[str] = None  # noqa: UP045 - a summary.parquet; null: ``params`` / paper's
    lower: float = 0.0  # search box of every R factor (Table 4 lies in [0, 1])
    upper: float = 1.0

    def __post_init__(self) -> None:
        check_numbers("step_lengths.lengths", self.lengths, None, 0, MAX_STEP, unit="m")
        lower = check_number("step_lengths.lower", self.lower, *R_RANGE)
        upper = check_number("step_lengths.upper", self.upper, *R_RANGE)
        if not lower < upper:
            raise InvalidValue(
                "step_lengths.lower/upper", [lower, upper], f"lower < upper, both in {R_RANGE}"
            )


@dataclasses.dataclass
class WalkConfig:
    """Settings of ``task=walk`` (the ``walk:`` config section)."""

    steps: list[float] = dataclasses.field(
        default_factory=lambda: [0.0, 0.05, 0.041, 0.033, 0.025, 0.017, 0.0]
    )
    mapper_file: Optional[str] = None  # noqa: UP045 - a fitted mapper; null: fit Table 4
    base: Optional[str] = None  # noqa: UP045 - a summary.parquet; null: ``params`` / paper's
    animation: bool = True  # write walk.gif

    def __post_init__(self) -> None:
        check_numbers("walk.steps", self.steps, unit="m")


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
    # Memory (GB) a task may plan to use; null: half of what is available (gaitlab.limits).
    memory_limit_gb: Optional[float] = None  # noqa: UP045 - OmegaConf needs typing.Optional

    def __post_init__(self) -> None:
        check_number("seed", self.seed, *SEED_RANGE, integer=True)
        check_number("dt", self.dt, 0, 0.5, low_open=True, unit="s")
        check_number("progress_every", self.progress_every, 1, 10**9, integer=True)
        check_number("memory_limit_gb", self.memory_limit_gb, 0, 1e6, low_open=True, optional=True)
        if self.params is not None:
            check_numbers("params", self.params, 11, *PARAMETER_RANGE, unit="rad")
        check_numbers("R", self.R, 4, *R_RANGE)
