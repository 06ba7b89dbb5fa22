"""Hydra wiring: structured configs generated from the registries, and the config directory.

Every registered generator, optimiser and mapper (built-in or from an installed plugin) gets
a structured config in Hydra's ConfigStore under its group (``generator/``, ``optimizer/``,
``mapper/``), made from its ``__init__`` signature: one typed field per hyperparameter plus
``_target_``. So ``optimizer=pso`` works as soon as a plugin declares ``pso``, and
``optimizer.pop_size=abc`` is rejected by OmegaConf before anything runs. Robots and the
objective are data (YAML files in ``conf/``), instantiated through their ``_target_``.
"""

from __future__ import annotations

import dataclasses
import inspect
import types
import typing
from pathlib import Path
from typing import Any, Optional

from hydra.core.config_store import ConfigStore

import gaitlab.generators  # noqa: F401 - registers the built-in generators
import gaitlab.mappers  # noqa: F401 - registers the built-in mappers
import gaitlab.optim  # noqa: F401 - registers the built-in optimisers
from gaitlab.registry import Registry, generators, mappers, optimizers
from gaitlab.schema import GaitlabConfig

GROUPS: dict[str, Registry] = {
    "generator": generators,
    "optimizer": optimizers,
    "mapper": mappers,
}


def config_dir() -> Path:
    """The directory holding ``config.yaml``: inside the installed package, else the checkout."""
    here = Path(__file__).resolve().parent
    for candidate in (here / "conf", here.parent / "conf"):
        if (candidate / "config.yaml").is_file():
            return candidate
    raise FileNotFoundError("gaitlab's conf/ directory is missing from the installation")


def _field_type(annotation: Any) -> Any:
    """A type OmegaConf understands for one ``__init__`` annotation."""
    origin = typing.get_origin(annotation)
    if origin in (typing.Union, types.UnionType):
        args = [a for a in typing.get_args(annotation) if a is not type(None)]
        inner = _field_type(args[0]) if len(args) == 1 else Any
        return Optional[inner]  # noqa: UP045 - OmegaConf needs typing.Optional
    if origin in (list, tuple):
        args = typing.get_args(annotation)
        return list[_field_type(args[0])] if args else list[Any]
    if annotation in (int, float, bool, str):
        return annotation
    return Any


def structured_config(cls: type) -> type:
    """A dataclass mirroring ``cls.__init__``: typed fields with the same defaults."""
    hints = typing.get_type_hints(cls.__init__)
    fields: list[tuple[str, Any, Any]] = [
        ("_target_", str, dataclasses.field(default=f"{cls.__module__}.{cls.__qualname__}"))
    ]
    for name, param in list(inspect.signature(cls.__init__).parameters.items())[1:]:
        if param.kind in (param.VAR_POSITIONAL, param.VAR_KEYWORD):
            continue
        if param.default is inspect.Parameter.empty:
            raise TypeError(f"{cls.__qualname__}.__init__ parameter {name!r} needs a default")
        default = param.default
        if isinstance(default, (list, tuple)):
            spec = dataclasses.field(default_factory=lambda d=default: list(d))
        else:
            spec = dataclasses.field(default=default)
        fields.append((name, _field_type(hints.get(name, Any)), spec))
    return dataclasses.make_dataclass(f"{cls.__name__}Config", fields)


def register_configs() -> None:
    """Store a structured config for every registered component (idempotent)."""
    store = ConfigStore.instance()
    for group, registry in GROUPS.items():
        for entry in registry.entries():
            store.store(group=group, name=entry.name, node=structured_config(entry.obj))
    store.store(name="gaitlab_schema", node=GaitlabConfig)


def group_options(group: str) -> list[str]:
    """The choices of one config group: YAML files in conf/ and registry entries."""
    names = {p.stem for p in (config_dir() / group).glob("*.yaml")}
    if group in GROUPS:
        names.update(GROUPS[group].names())
    return sorted(names)
