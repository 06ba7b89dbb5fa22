"""task=walk: consecutive commanded steps from rest (Sections 5.3 and 6.7)."""

from __future__ import annotations

import dataclasses
from typing import Optional


@dataclasses.dataclass
class WalkConfig:
    """Settings of ``task=walk`` (the ``walk:`` config section)."""

    steps: list[float] = dataclasses.field(
        default_factory=lambda: [0.0, 0.05, 0.041, 0.033, 0.025, 0.017, 0.0]
    )
    mapper_file: Optional[str] = None  # noqa: UP045 - a fitted mapper; null: fit Table 4
