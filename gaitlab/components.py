"""Components from configs (the instantiate step of the flow): robot, generator, objective.

``build`` is ``hydra.utils.instantiate`` that reports a component's own validation message
(its constructor's ValueError) as a one-line :class:`gaitlab.errors.UserError`.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from hydra.errors import InstantiationException
from hydra.utils import get_class, instantiate
from omegaconf import DictConfig, OmegaConf

from gaitlab.benchmarks import Benchmark
from gaitlab.config import config_dir
from gaitlab.errors import UserError
from gaitlab.generators.base import Generator
from gaitlab.objective import PaperObjective
from gaitlab.registry import generators
from gaitlab.robot import PlanarBiped


def build(node: Any, **kwargs: Any) -> Any:
    """``hydra.utils.instantiate`` that surfaces the component's own validation message."""
    try:
        return instantiate(node, _convert_="all", **kwargs)
    except InstantiationException as exc:
        cause = exc.__cause__
        while isinstance(cause, InstantiationException) and cause.__cause__ is not None:
            cause = cause.__cause__
        if isinstance(cause, (ValueError, TypeError)):
            raise UserError(str(cause).splitlines()[0]) from exc
        raise UserError(str(exc).splitlines()[0]) from exc


def load_robot(name: str = "kondo_khr3hv") -> PlanarBiped:
    """A robot straight from its YAML in conf/robot (no Hydra composition)."""
    return build(OmegaConf.load(config_dir() / "robot" / f"{name}.yaml"))


@dataclass
class Components:
    """The instantiated robot, generator and objective of one config (robot and generator
    None, generator_name "none", for a benchmark objective)."""

    robot: PlanarBiped | None
    generator: Generator | None
    objective: PaperObjective | Benchmark
    generator_name: str


def _is_benchmark(node: Any) -> bool:
    """True when the objective config targets a benchmark function (gaitlab.benchmarks)."""
    try:
        target = get_class(str(node._target_))
    except Exception:  # not a class: the build below reports it
        return False
    return issubclass(target, Benchmark)


def build_components(cfg: DictConfig, **objective_overrides: Any) -> Components:
    """Robot, generator and objective from the config (config -> instantiate).

    A benchmark objective (``objective=sphere``, ``objective=bbob``, ...) needs no robot or
    generator, and only task=optimize accepts one.
    """
    if _is_benchmark(cfg.objective):
        if cfg.get("task", "optimize") != "optimize":
            raise UserError(
                f"objective {cfg.objective._target_} is a benchmark function, for "
                f"task=optimize only; task={cfg.task} needs a gait objective (objective=paper)"
            )
        return Components(None, None, build(cfg.objective), "none")
    robot = build(cfg.robot)
    generator = build(cfg.generator)
    objective = build(
        cfg.objective, robot=robot, generator=generator, dt=float(cfg.dt), **objective_overrides
    )
    return Components(robot, generator, objective, generators.name_of(generator))
