"""task=step_lengths: R factors searched per desired step length (Section 5, Table 4)."""

from __future__ import annotations

import dataclasses
from typing import Optional


@dataclasses.dataclass
class StepLengthsConfig:
    """Settings of ``task=step_lengths`` (the ``step_lengths:`` config section)."""

    lengths: list[float] = dataclasses.field(default_factory=lambda: [0.04, 0.03, 0.02, 0.01])
    base: Optional[str] = None  # noqa: UP045 - a summary.parquet; null: the paper's vector
