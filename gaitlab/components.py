"""Components from configs (the instantiate step of the flow): robot, generator, objective.

``build`` is ``hydra.utils.instantiate`` that reports a component's own validation message
(its constructor's ValueError) as a one-line :class:`gaitlab.errors.UserError`. A config
file is data: every ``_target_`` in a component's config must name a component that one
of gaitlab's registries holds (built in or by entry point, ``gaitlab.registry``), and is
checked against them before anything is imported or instantiated (``check_targets``).
"""

from __future__ import annotations

import inspect
import re
import sys
from collections.abc import Iterable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from typing import Any

from hydra.core.global_hydra import GlobalHydra
from hydra.errors import InstantiationException
from hydra.utils import instantiate
from omegaconf import DictConfig, ListConfig, OmegaConf
from omegaconf.basecontainer import BaseContainer
from omegaconf.errors import OmegaConfBaseException
from omegaconf.nodes import Node

from gaitlab import limits
from gaitlab.benchmarks import Benchmark
from gaitlab.config import COMPONENT_GROUPS, config_dir
from gaitlab.errors import InvalidValue, UserError, one_line
from gaitlab.generators.base import PARAMETERS, Generator
from gaitlab.objective import PaperObjective
from gaitlab.registry import ALL, generators
from gaitlab.robot import PlanarBiped
from gaitlab.sim.rollouts import rollout_bytes


def _registered() -> dict[str, Any]:
    """Every registered component by its dotted path (``module.qualname``)."""
    return {
        f"{entry.obj.__module__}.{entry.obj.__qualname__}": entry.obj
        for registry in ALL.values()
        for entry in registry.entries()
    }


def registered_target(target: str) -> Any | None:
    """The registered component that the dotted path ``target`` names, or None.

    ``target`` is its own path or another name of it in a module that is already imported
    (``gaitlab.generators.ModifiedCPG``); nothing is imported and no attribute code runs
    (only the modules' and classes' dictionaries are read).
    """
    known = _registered()
    if target in known:
        return known[target]
    parts = target.split(".")
    for split in range(len(parts) - 1, 0, -1):
        module = sys.modules.get(".".join(parts[:split]))
        if module is None:
            continue
        obj: Any = module
        for name in parts[split:]:
            obj = vars(obj).get(name) if hasattr(obj, "__dict__") else None
            if obj is None:
                break
        if obj is not None and any(obj is known_obj for known_obj in known.values()):
            return obj
        return None
    return None


#: An interpolation that reads an environment variable (OmegaConf's ``oc.env``).
READS_ENVIRONMENT = re.compile(r"(?<!\\)\$\{\s*oc\.env\s*:")  # not an escaped \${
#: Hydra's instantiation keys other than ``_target_``, which gaitlab's components never use.
INSTANTIATION_KEYS = ("_args_", "_partial_", "_recursive_", "_convert_")


#: What a value may be instead of one that reads the environment.
ENVIRONMENT_ALLOWED = (
    "values and interpolations of the config (a run's values go into its files, which are "
    "shared; let the shell expand a variable: key=$NAME)"
)


class _ReadsEnvironment(Exception):
    """Raised by ``oc.env`` inside ``environment_refused``."""


@contextmanager
def environment_refused() -> Iterator[list[str]]:
    """While active, OmegaConf's ``oc.env`` resolver raises instead of reading the
    environment and notes each variable asked for in the list it yields: a config resolved
    inside tells whether any of its values reads the environment, directly or through other
    interpolations (``${key}`` where ``key: ${oc.env:NAME}``)."""
    asked: list[str] = []
    resolvers = BaseContainer._resolvers
    reader = resolvers["oc.env"]

    def refuse(config: Any, parent: Any, node: Any, args: Any, args_str: Any) -> Any:
        asked.append(str(args_str[0]) if args_str else "")
        raise _ReadsEnvironment()

    resolvers["oc.env"] = refuse
    try:
        yield asked
    finally:
        resolvers["oc.env"] = reader


def check_no_environment(cfg: DictConfig, keys: Iterable[str]) -> None:
    """UserError where a value under the top-level ``keys`` of ``cfg`` reads the environment
    when resolved, directly or through other interpolations: its value would go into the
    run's files, which are shared. Other failures to resolve are left to the checks that
    name them."""
    for key in keys:
        with environment_refused() as asked:
            try:
                value = cfg[key]  # a leaf resolved, or a node whose values resolve in cfg
                if OmegaConf.is_config(value):
                    OmegaConf.to_container(value, resolve=True)
            except OmegaConfBaseException as exc:
                if not asked:
                    continue
                where = getattr(exc, "full_key", None) or key
                raise UserError(
                    f"{where} reads the environment variable {asked[0]} (${{oc.env:...}}, "
                    f"directly or through an interpolation); allowed: {ENVIRONMENT_ALLOWED}"
                ) from None


def check_targets(node: Any, config_key: str) -> None:
    """UserError naming the key unless ``node`` is a mapping with a ``_target_`` and every
    ``_target_`` in it (at any depth) names a registered component (``registered_target``);
    nothing is imported before.

    No value may read the environment (``oc.env``): its value would go into the run's
    files. Both as written and with its interpolations resolved, as ``instantiate`` would
    resolve them: a resolver such as ``oc.create`` makes a node with a ``_target_`` from a string,
    and a resolved string that is an interpolation again (``\\${...}`` as written) would
    be resolved once more. Neither Hydra's other instantiation keys (``INSTANTIATION_KEYS``)
    nor such a string may appear."""
    if not isinstance(node, DictConfig | dict) or "_target_" not in node:
        what = "a list" if isinstance(node, ListConfig | list) else "a mapping without _target_"
        raise UserError(
            f"{config_key or 'a component'} is {what} (an empty or partial file?); allowed: "
            "a mapping with _target_ and the component's keys"
        )

    def walk(value: Any, key: str, resolved: bool) -> None:
        written = value._value() if isinstance(value, Node) else value
        if not resolved and isinstance(written, str) and READS_ENVIRONMENT.search(written):
            raise UserError(
                f"{key} = {written[:80]!r} reads the environment; allowed: values and "
                "interpolations of the config (what builds a component is written into the "
                "run's files, which are shared)"
            )
        if resolved and isinstance(value, str) and "${" in value:
            raise UserError(
                f"{key} = {value[:80]!r} is an interpolation once resolved; allowed: values "
                "and interpolations that resolve to values"
            )
        if isinstance(value, DictConfig):
            items = [(str(k), value._get_node(k)) for k in value]
        elif isinstance(value, ListConfig):
            items = [(str(k), value._get_node(k)) for k in range(len(value))]
        elif isinstance(value, dict):
            items = [(str(k), v) for k, v in value.items()]
        elif isinstance(value, list):
            items = [(str(k), v) for k, v in enumerate(value)]
        else:
            return
        for name, child in items:
            where = f"{key}.{name}" if key else name
            if name in INSTANTIATION_KEYS:
                raise UserError(
                    f"{where} is an instantiation key of Hydra's; allowed: _target_ and the "
                    "component's keys"
                )
            if name == "_target_":
                # As written: an interpolation is not resolved, and not a component's name.
                target = child._value() if OmegaConf.is_config(value) else child
                if not isinstance(target, str) or registered_target(target) is None:
                    shown = target if isinstance(target, str) else repr(target)
                    raise UserError(
                        f"{where} = {shown[:80]!r} is not a registered component; allowed: a "
                        "class of gaitlab's registries or of an installed plug-in's entry "
                        "points (gaitlab task=list shows them)"
                    )
            else:
                walk(child, where, resolved)

    walk(node, config_key, False)
    if OmegaConf.is_config(node):
        try:
            plain = OmegaConf.to_container(node, resolve=True)
        except OmegaConfBaseException as exc:
            raise UserError(f"{config_key or 'a component'}: {one_line(exc)}") from None
        walk(plain, config_key, True)


def check_config_targets(cfg: DictConfig) -> None:
    """``check_targets`` for every component of the job config (not ``hydra``), built by
    the task or not: the component groups' nodes (``COMPONENT_GROUPS``, unless null) and
    any other mapping with a ``_target_`` (``search.model_objective``; ``++analyze._target_``
    is refused there). A config is written into the run's files as it was given, so it may
    not name code the task happens not to build."""

    def visit(node: Any, where: str) -> None:
        if isinstance(node, DictConfig):
            if "_target_" in node:
                check_targets(node, where)
                return
            children = [(str(k), node._get_node(k)) for k in node]
        elif isinstance(node, ListConfig):
            children = [(str(k), node._get_node(k)) for k in range(len(node))]
        else:
            return
        for name, child in children:
            if name in INSTANTIATION_KEYS:
                raise UserError(
                    f"{where}.{name} is an instantiation key of Hydra's; allowed: _target_ "
                    "and a component's keys, in a component"
                )
            visit(child, f"{where}.{name}")

    for key in cfg:
        if key == "hydra":
            continue
        node = cfg._get_node(key)
        if key in COMPONENT_GROUPS and not (isinstance(node, Node) and node._is_none()):
            check_targets(cfg[key], str(key))
        else:
            visit(node, str(key))


def build(node: Any, config_key: str = "", **kwargs: Any) -> Any:
    """``hydra.utils.instantiate`` that surfaces the component's own validation message.

    ``config_key`` (e.g. ``objective``) names the config group in the messages.
    """
    if node is None:
        hydra = GlobalHydra.instance()
        names = (
            sorted(set(hydra.config_loader().get_group_options(config_key)))
            if (config_key and hydra.is_initialized())
            else []
        )
        allowed = ", ".join(names) or f"{config_key}=<name> (gaitlab task=list shows the names)"
        raise UserError(
            f"{config_key or 'a component'} is missing (deleted with ~{config_key}?); "
            f"allowed: {allowed}"
        )
    check_targets(node, config_key)
    try:
        return instantiate(node, _convert_="all", **kwargs)
    except InstantiationException as exc:
        cause = exc.__cause__
        while isinstance(cause, InstantiationException) and cause.__cause__ is not None:
            cause = cause.__cause__
        if isinstance(cause, InvalidValue):
            raise UserError(cause.message(config_key)) from None
        unknown = _unknown_key(cause, node, config_key, kwargs)
        if unknown is not None:
            raise UserError(unknown) from None
        if isinstance(cause, (ValueError, TypeError)):
            raise UserError(naming_the_key(one_line(cause), node, config_key)) from None
        prefix = f"{config_key}: " if config_key else ""
        raise UserError(f"{prefix}{one_line(exc)}") from None


def constructor_keys(component: Any) -> list[str]:
    """The named parameters of a component's constructor, in order (none without one)."""
    try:
        parameters = inspect.signature(component).parameters.values() if component else []
    except (ValueError, TypeError):
        return []
    kinds = (inspect.Parameter.POSITIONAL_OR_KEYWORD, inspect.Parameter.KEYWORD_ONLY)
    return [p.name for p in parameters if p.kind in kinds]


def component_keys(node: Any) -> list[str]:
    """The keys a component's config may set: the constructor's named parameters of the
    registered component its ``_target_`` names (none for any other target)."""
    return constructor_keys(registered_target(str(node.get("_target_", ""))))


def _unknown_key(
    error: BaseException | None, node: Any, config_key: str, given: Iterable[str] = ()
) -> str | None:
    """The one-line message for a key the component does not take (``++optimizer.FF=0.5``:
    ``got an unexpected keyword argument 'FF'``), listing the keys it does (but ``given``,
    those the caller passes itself); else None."""
    if not isinstance(error, TypeError):
        return None
    found = re.search(r"unexpected keyword argument '(\w+)'", str(error))
    keys = [k for k in component_keys(node) if k not in set(given)]
    if found is None or not keys:
        return None
    where = f"{config_key}.{found.group(1)}" if config_key else found.group(1)
    target = str(node.get("_target_", "")).rsplit(".", 1)[-1]
    return f"{where} is not a key of {target}; allowed: {', '.join(keys)}"


def naming_the_key(message: str, node: Any, config_key: str) -> str:
    """A constructor's message prefixed with the config key it is about: the first of the
    component's parameters that the message names (``optimizer.spread: spread must be ...``),
    else the group (``optimizer: ...``); unchanged where it names a config key already."""
    if not config_key or message.startswith(f"{config_key}.") or f" {config_key}." in message:
        return message
    parameters = set(component_keys(node))
    named = next((w for w in re.findall(r"\w+", message) if w in parameters), None)
    return f"{config_key}.{named}: {message}" if named else f"{config_key}: {message}"


def load_robot(name: str = "kondo_khr3hv") -> PlanarBiped:
    """A robot straight from its YAML in conf/robot (no Hydra composition)."""
    return build(OmegaConf.load(config_dir() / "robot" / f"{name}.yaml"), "robot")


@dataclass
class Components:
    """The instantiated robot, generator and objective of one config (robot and generator
    None, generator_name "none", for a benchmark objective)."""

    robot: PlanarBiped | None
    generator: Generator | None
    objective: PaperObjective | Benchmark
    generator_name: str


def benchmark_name(node: Any) -> str | None:
    """The name of the benchmark problem an objective config (a node or its plain
    container) makes (``sphere``, ``bbob_f3_i1``, as the built objective names itself),
    without building it; None for a gait objective or a config that does not say (the
    build reports it)."""
    try:
        target = registered_target(str(node.get("_target_")))
        if not (isinstance(target, type) and issubclass(target, Benchmark)):
            return None
        params = OmegaConf.to_container(node, resolve=True) if OmegaConf.is_config(node) else node
        return target.name_of(**params)
    except Exception:  # a key missing or not a value: the build reports it
        return None


def _is_benchmark(node: Any) -> bool:
    """True when the objective config targets a benchmark function (gaitlab.benchmarks)."""
    try:
        target = registered_target(str(node._target_))
    except Exception:  # no _target_: the build below reports it
        return False
    return isinstance(target, type) and issubclass(target, Benchmark)


def build_components(
    cfg: DictConfig,
    candidates: int = 1,
    generations: int = 0,
    population_key: str = "",
    **objective_overrides: Any,
) -> Components:
    """Robot, generator and objective from the config (config -> instantiate).

    ``objective_overrides`` replace keys of the objective's config. Before the objective
    allocates its time grid, the memory of one evaluation of ``candidates`` gaits (the
    population, whose key ``population_key`` names) and of a history of ``generations`` rows
    is checked against the limit (``gaitlab.limits``). A benchmark objective
    (``objective=sphere``, ``objective=bbob``, ...) needs no robot or generator, and only
    task=optimize accepts one.
    """
    if _is_benchmark(cfg.objective):
        if cfg.get("task", "optimize") != "optimize":
            raise UserError(
                f"objective {cfg.objective._target_} is a benchmark function, for "
                f"task=optimize only; task={cfg.task} needs a gait objective (objective=paper)"
            )
        check_benchmark_memory(cfg, candidates, generations, population_key)
        return Components(None, None, build(cfg.objective, "objective"), "none")
    robot = build(cfg.robot, "robot")
    generator = build(cfg.generator, "generator")
    check_search_memory(cfg, generator, candidates, generations, population_key)
    objective = build(
        cfg.objective,
        "objective",
        robot=robot,
        generator=generator,
        dt=float(cfg.dt),
        **objective_overrides,
    )
    return Components(robot, generator, objective, generators.name_of(generator))


def check_benchmark_memory(
    cfg: DictConfig, candidates: int, generations: int, population_key: str
) -> None:
    """UserError when a benchmark's bounds, population or history of ``objective.dim``
    variables would exceed the memory limit (checked before the benchmark allocates them)."""
    dim = cfg.objective.get("dim")
    if isinstance(dim, bool) or not isinstance(dim, int) or dim < 1:
        return  # the benchmark's constructor names the bad value
    parts = limits.search_bytes(1.0, max(candidates, 1), dim, generations)
    parts["evaluation"] = 0.0
    message = limits.search_message(parts, 0.0, candidates, generations, population_key)
    if parts["population"] == max(parts.values()):
        message = f"objective.dim={dim} {message.split(' ', 1)[1]}"
    limits.check_memory(sum(parts.values()), message, cfg.get("memory_limit_gb"))


def _is_number(value: Any) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool) and value == value


def check_search_memory(
    cfg: DictConfig, generator: Generator, candidates: int, generations: int, population_key: str
) -> None:
    """UserError when a search's evaluation, population or history would exceed the limit;
    for an objective with simulation settings (``cycles``, ``timestep``: objective=mujoco)
    also its playbacks of a population (``gaitlab.sim.rollouts.rollout_bytes``)."""
    dt = float(cfg.dt)
    samples = limits.cycle_samples(generator.period, dt)
    parts = limits.search_bytes(samples, candidates, len(PARAMETERS), generations)
    sim = cfg.objective
    if all(_is_number(sim.get(k)) for k in ("cycles", "timestep", "save_every", "ensemble")):
        timestep = float(sim.timestep)
        if timestep > 0 and sim.save_every > 0:
            parts["playbacks"] = rollout_bytes(
                candidates * max(1, int(sim.ensemble)),
                timestep,
                int(sim.cycles) * generator.period,
                float(sim.save_every),
            )
    message = limits.search_message(parts, dt, candidates, generations, population_key)
    limits.check_memory(sum(parts.values()), message, cfg.get("memory_limit_gb"))
