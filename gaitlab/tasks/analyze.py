"""task=analyze: ablation tables and figures from sweep directories."""

from __future__ import annotations

import dataclasses


@dataclasses.dataclass
class AnalyzeConfig:
    """Settings of ``task=analyze`` (the ``analyze:`` config section)."""

    sweeps: list[str] = dataclasses.field(default_factory=list)
    by: list[str] = dataclasses.field(default_factory=lambda: ["optimizer", "generator"])
