"""The tasks behind ``gaitlab task=...``: each module has ``prepare(cfg)`` and ``run(plan, dir)``.

``prepare`` validates the config and builds the components without touching any file (the
CLI calls it before Hydra creates an output directory); ``run`` does the work and writes
results into the job's directory.
"""

from types import ModuleType

from gaitlab.tasks import evaluate

TASKS: dict[str, ModuleType] = {
    "evaluate": evaluate,
}
