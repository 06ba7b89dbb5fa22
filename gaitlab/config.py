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
import os
import re
import stat
import types
import typing
from pathlib import Path
from typing import Any, Optional

import yaml
from hydra.core.config_store import ConfigNode, ConfigStore
from hydra.core.override_parser.overrides_parser import OverridesParser
from omegaconf import DictConfig, OmegaConf
from omegaconf.errors import OmegaConfBaseException

import gaitlab.generators  # noqa: F401 - registers the built-in generators
import gaitlab.mappers  # noqa: F401 - registers the built-in mappers
import gaitlab.optim  # noqa: F401 - registers the built-in optimisers
import gaitlab.sim.objective  # noqa: F401 - registers objective=mujoco's class
import gaitlab.torque  # noqa: F401 - registers objective=paper_torque's class
import gaitlab.walkable  # noqa: F401 - registers objective=walkable's class
import hydra_plugins
import hydra_plugins.gaitlab_sweeper as gaitlab_sweeper
from gaitlab.errors import UserError, one_line
from gaitlab.io import MAX_TEXT_BYTES, read_text, yaml_problem
from gaitlab.registry import Registry, generators, mappers, optimizers, robots
from gaitlab.schema import GaitlabConfig

GROUPS: dict[str, Registry] = {
    "robot": robots,
    "generator": generators,
    "optimizer": optimizers,
    "mapper": mappers,
}
#: Config groups holding components (instantiated through their ``_target_``).
COMPONENT_GROUPS = ("robot", "generator", "objective", "optimizer", "mapper")
#: The ``_target_`` of gaitlab's sweeper (``hydra/sweeper: gaitlab``).
GAITLAB_SWEEPER = "hydra_plugins.gaitlab_sweeper.gaitlab_sweeper.GaitlabSweeper"
#: An integer range ``a-b`` (inclusive), as in ``-m seed=0-9``.
INTEGER_RANGE = re.compile(r"^(-?\d+)-(-?\d+)$")


def config_dir() -> Path:
    """The directory holding ``config.yaml``: inside the installed package, else the checkout."""
    here = Path(__file__).resolve().parent
    for candidate in (here / "conf", here.parent / "conf"):
        if (candidate / "config.yaml").is_file():
            return candidate
    raise FileNotFoundError("gaitlab's conf/ directory is missing from the installation")


def check_config_files(directory: Path, checked: set[Path] | None = None) -> None:
    """UserError when a YAML file under a config directory (``--config-dir``,
    ``--config-path``, an entry of ``hydra.searchpath``) is not a regular file (a FIFO or
    device, which Hydra would wait on or read for ever), exceeds ``MAX_TEXT_BYTES``, is not
    UTF-8 text, or nests too deep or expands too far for a loader (``yaml_problem``);
    directories reached through symbolic links are read too, as Hydra reads them, and so
    are the directories its files name in their own ``hydra.searchpath``."""
    checked = set() if checked is None else checked
    directory = Path(directory).absolute()
    if directory in checked:
        return
    checked.add(directory)
    named: list[str] = []
    for path in _yaml_files(directory):
        try:
            info = path.stat()
        except OSError:
            continue  # a dangling link: Hydra reports the choice that needs it
        if stat.S_ISDIR(info.st_mode):
            continue
        if not stat.S_ISREG(info.st_mode):
            raise UserError(f"{path}: not a regular file; allowed: YAML files in --config-dir")
        if info.st_size > MAX_TEXT_BYTES:
            raise UserError(
                f"{path}: {info.st_size} bytes; allowed: config files of at most "
                f"{MAX_TEXT_BYTES} bytes"
            )
        text = read_text(path)
        problem = yaml_problem(text)
        if problem is not None:
            raise UserError(f"{path}: {problem}")
        if "searchpath" in text:
            named += _searchpath_of(text)
    for entry in named:
        check_search_path_entry(entry, checked)


def _searchpath_of(text: str) -> list[str]:
    """The ``hydra.searchpath`` entries a config file's text sets (none where it sets none
    or is no mapping: Hydra reports that)."""
    try:
        content = yaml.safe_load(text)
    except yaml.YAMLError:
        return []
    hydra = content.get("hydra") if isinstance(content, dict) else None
    entries = hydra.get("searchpath") if isinstance(hydra, dict) else None
    return [e for e in entries if isinstance(e, str)] if isinstance(entries, list) else []


def check_search_path_entry(entry: str, checked: set[Path] | None = None) -> None:
    """``check_config_files`` of a ``hydra.searchpath`` entry that is a directory
    (``file://<dir>``; a ``pkg://`` entry is an installed package's)."""
    scheme, _, location = entry.rpartition("://")
    if scheme in ("", "file") and location and Path(location).is_dir():
        check_config_files(Path(location), checked)


def search_path_overrides(overrides: list[str]) -> list[str]:
    """The ``hydra.searchpath`` entries the command line's ``overrides`` set (parsed as
    Hydra parses them; one it cannot parse is left to Hydra)."""
    entries: list[str] = []
    parser = OverridesParser.create()
    for text in overrides:
        if not text.lstrip("+~").startswith("hydra.searchpath"):
            continue
        try:
            (override,) = parser.parse_overrides([text])
            value = override.value()
        except Exception:  # Hydra's to report
            continue
        values = value if isinstance(value, list) else [value]
        entries += [v for v in values if isinstance(v, str)]
    return entries


def _yaml_files(directory: Path) -> list[Path]:
    """The ``*.yaml`` files under ``directory``, through linked directories (each directory
    once, so that a link to an ancestor ends), sorted."""
    found, seen = [], set()
    for root, dirs, files in os.walk(directory, followlinks=True):
        info = os.stat(root)
        if (info.st_dev, info.st_ino) in seen:
            dirs[:] = []
            continue
        seen.add((info.st_dev, info.st_ino))
        found += [Path(root) / name for name in files if name.endswith(".yaml")]
    return sorted(found)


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


def published_gait(target: str) -> list[float]:
    """``${gaitlab_published_gait:${generator._target_}}``: the published gait (eq. 25) of
    the generator class ``target`` (Section 6.1 or 6.5), for configs that start from it."""
    for entry in generators.entries():
        if f"{entry.obj.__module__}.{entry.obj.__qualname__}" == target:
            return list(entry.obj.paper_params)
    raise UserError(f"generator {target} has no published gait to start from")


OmegaConf.register_new_resolver("gaitlab_published_gait", published_gait, replace=True)


def _has_defaults(obj: Any) -> bool:
    """True when every ``__init__`` parameter of ``obj`` has a default (a config preset)."""
    parameters = list(inspect.signature(obj).parameters.values())
    return all(
        p.default is not inspect.Parameter.empty or p.kind in (p.VAR_POSITIONAL, p.VAR_KEYWORD)
        for p in parameters
    )


def _expose_sweeper_plugin() -> None:
    """Make gaitlab's sweeper visible to Hydra's plug-in scan in an editable install too.

    Hydra lists ``hydra_plugins`` with pkgutil, which does not see packages that
    setuptools' editable finder maps; a wheel install needs nothing of this.
    """
    here = str(Path(gaitlab_sweeper.__file__).resolve().parent.parent)
    if here not in [str(Path(p).resolve()) for p in hydra_plugins.__path__]:
        hydra_plugins.__path__.append(here)


#: The component stored in this process's ConfigStore under (group, name).
_STORED: dict[tuple[str, str], Any] = {}


def register_configs() -> None:
    """Store a structured config for every registered component (idempotent), and make
    gaitlab's sweeper visible to Hydra.

    Robot models need their link table, so only those whose every parameter has a default
    (a plug-in's ready-made robot) become ``robot=<name>`` choices; the YAML robots in
    ``conf/robot`` (and in any ``--config-dir``) are choices by themselves.
    """
    store = ConfigStore.instance()
    for group, registry in GROUPS.items():
        for entry in registry.entries():
            if group == "robot" and not _has_defaults(entry.obj):
                continue
            if _STORED.get((group, entry.name)) is entry.obj:  # stored by an earlier call
                continue
            store.repo.setdefault(group, {})[f"{entry.name}.yaml"] = _ComponentNode(
                entry.name, group, entry.obj
            )
            _STORED[(group, entry.name)] = entry.obj
    if "gaitlab_schema.yaml" not in store.repo:  # making its structured config took ~20 ms
        store.store(name="gaitlab_schema", node=GaitlabConfig)
    ConfigStore.__deepcopy__ = _the_same_store
    _expose_sweeper_plugin()


class _ComponentNode(ConfigNode):
    """A ConfigStore entry (``<group>/<name>.yaml``) for a registered component, its
    structured config made the first time Hydra loads it.

    Hydra reads an entry's ``node`` only when a composition chooses it; a command chooses a
    handful of the registered components, and making each one's DictConfig at registration
    took about 2.5 ms (some 35 ms a command). A ``TypeError`` of ``structured_config`` (an
    ``__init__`` parameter without a default) is then Hydra's composition error for that
    choice.
    """

    def __init__(self, name: str, group: str, component: type) -> None:
        self.name, self.group, self.package, self.provider = f"{name}.yaml", group, None, None
        self.component = component
        self.made: dict[str, DictConfig] = {}  # shared by the shallow copies Hydra loads

    def __getattr__(self, key: str) -> Any:
        if key != "node":
            raise AttributeError(key)
        if "node" not in self.made:
            self.made["node"] = OmegaConf.structured(structured_config(self.component))
        return self.made["node"]


def _the_same_store(store: ConfigStore, memo: dict[int, Any]) -> ConfigStore:
    """A deep copy of Hydra's ConfigStore: the store itself.

    The store is a process-wide singleton that Hydra reads through
    ``ConfigStore.instance()`` and copies each node out of on load. Yet every composition
    (and every ``get_group_options``) deep-copies the config repository and, through its
    structured-config source, every node in the store: about a fifth of a composition's
    time, for a copy nothing writes to.
    """
    return store


def expand_integer_ranges(overrides: list[str]) -> list[str]:
    """Overrides with every integer range ``key=a-b`` written as ``key=range(a,b+1)``.

    This is the sweep grammar of gaitlab's sweeper (``hydra/sweeper=gaitlab``) on top of
    Hydra's: ``-m seed=0-9`` is ten jobs. Other overrides are returned unchanged.
    """
    parser = OverridesParser.create()
    out = []
    for text in overrides:
        override = parser.parse_override(text)
        value = override.value()
        match = INTEGER_RANGE.match(value) if isinstance(value, str) else None
        if match and not override.is_sweep_override() and not override.is_hydra_override():
            a, b = int(match[1]), int(match[2])
            if b < a:
                raise UserError(f"empty range {text!r}; allowed: a-b with a <= b")
            text = f"{override.get_key_element()}=range({a},{b + 1})"
        out.append(text)
    return out


def check_schema(cfg: DictConfig, key: str | None = None) -> None:
    """Run the schema's ``__post_init__`` checks on the config's values (a UserError).

    OmegaConf checks types when a value is set; the range checks of ``gaitlab.schema``
    run when the dataclasses are built from the values, which is what this does. With
    ``key``, only its section is built (the other sections keep their defaults): a cheap
    check of one changed value.
    """
    SchemaCheck(cfg, key)(cfg)


class SchemaCheck:
    """``check_schema(cfg, key)`` of configs that differ from ``cfg`` only in the section
    of ``key``: the values of the other sections are read once, here, so that each call
    reads and builds just that section (a sweep checks every value of a swept key so)."""

    def __init__(self, cfg: DictConfig, key: str | None = None) -> None:
        self.section = None if key is None else key.split(".", 1)[0]
        names = [spec.name for spec in dataclasses.fields(GaitlabConfig)]
        self.varying = [n for n in names if self.section in (None, n)]
        self.fixed: dict[str, Any] = {}
        self.error: UserError | None = None
        try:
            self.fixed = self._values(cfg, [n for n in names if n not in self.varying])
            for spec in dataclasses.fields(GaitlabConfig):  # the defaults, made once
                absent = spec.name not in self.fixed and spec.name not in self.varying
                if absent and spec.default_factory is not dataclasses.MISSING:
                    self.fixed[spec.name] = spec.default_factory()
        except (ValueError, TypeError, OmegaConfBaseException) as exc:
            self.error = UserError(one_line(exc.__cause__ or exc))

    def _values(self, cfg: DictConfig, names: list[str]) -> dict[str, Any]:
        """The arguments of GaitlabConfig for the fields ``names`` (dict sections other
        than the checked one keep their defaults; lists and dict sections are built, which
        runs their ``__post_init__``)."""
        values: dict[str, Any] = {}
        for name in names:
            if name in COMPONENT_GROUPS or name not in cfg:
                continue
            node = cfg[name]
            if not OmegaConf.is_config(node):
                values[name] = node
            elif not OmegaConf.is_dict(node) or self.section in (None, name):
                values[name] = OmegaConf.to_object(node)
        return values

    def __call__(self, cfg: DictConfig) -> None:
        """The check of ``cfg`` (a UserError)."""
        if self.error is not None:
            raise self.error
        try:
            GaitlabConfig(**self.fixed, **self._values(cfg, self.varying))
        except (ValueError, TypeError, OmegaConfBaseException) as exc:
            raise UserError(one_line(exc.__cause__ or exc)) from None
