"""The tasks behind ``gaitlab task=...``: each module has ``prepare(cfg)`` and ``run(plan, dir)``.

``prepare`` validates the config and builds the components without writing any file (the
``gaitlab`` Hydra callback, ``gaitlab.tasks.validation``, calls it before Hydra creates an
output directory, and each job calls it again); ``run`` does the work and writes results
into the job's directory. Modules are imported when their task is used.
"""

from __future__ import annotations

import importlib
from collections.abc import Iterator, Mapping
from types import ModuleType

_MODULES = {
    "optimize": "gaitlab.tasks.optimize",
    "evaluate": "gaitlab.tasks.evaluate",
    "step_lengths": "gaitlab.tasks.step_lengths",
    "walk": "gaitlab.tasks.walk",
    "mappers": "gaitlab.tasks.mappers",
    "analyze": "gaitlab.tasks.analyze",
    "report": "gaitlab.tasks.report",
    "simulate": "gaitlab.tasks.simulate",
    "config": "gaitlab.tasks.describe",
}


class _Tasks(Mapping[str, ModuleType]):
    """Task name -> module, imported on first use."""

    def __getitem__(self, name: str) -> ModuleType:
        return importlib.import_module(_MODULES[name])

    def __iter__(self) -> Iterator[str]:
        return iter(_MODULES)

    def __len__(self) -> int:
        return len(_MODULES)


TASKS: Mapping[str, ModuleType] = _Tasks()
