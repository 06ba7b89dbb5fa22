"""The typed config schema: the top-level keys and each task's section (Hydra structured configs).

This is the config layer of gaitlab's flow (config -> instantiate -> run -> records -> Parquet
-> analysis): it imports nothing of gaitlab's, and every task reads its section from here.
Component groups (robot, generator, objective, optimizer, mapper) are typed by their own
structured configs, made from the components' ``__init__`` signatures (``gaitlab.config``).
"""

from __future__ import annotations

import dataclasses
import math
from typing import Any, Optional


def _positive(key: str, value: Any, kind: str = "number") -> None:
    """A one-line ValueError unless ``value`` is a finite positive number."""
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise ValueError(f"{key}={value!r} is not allowed; allowed: a positive {kind}")
    if value <= 0:
        raise ValueError(f"{key}={value!r} is not allowed; allowed: a positive {kind}")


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

    def __post_init__(self) -> None:
        _positive("report.seeds", self.seeds, "integer")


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
class GaitlabConfig:
    """Top-level keys shared by the tasks (component groups are typed by their own schemas)."""

    task: str = "optimize"
    # An integer >= 0, checked in __post_init__ rather than typed, so that a sweep's integer
    # range (``-m seed=0-9``) reaches gaitlab's sweeper, which expands it.
    seed: Any = 0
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

    def __post_init__(self) -> None:
        if isinstance(self.seed, bool) or not isinstance(self.seed, int) or self.seed < 0:
            raise ValueError(
                f"seed={self.seed!r} is not allowed; allowed: an integer >= 0 "
                "(or, with -m, a sweep such as 0-9 or 1,2,5)"
            )
        _positive("dt", self.dt, "number of seconds")
        _positive("progress_every", self.progress_every, "integer")
