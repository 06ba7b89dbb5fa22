"""Checking a command line inside Hydra: a callback run before any job or directory exists.

``hydra.callbacks.gaitlab`` (conf/config.yaml) is :class:`Validation`:

* ``on_run_start`` (a single run): the task's ``prepare`` on the composed config, so bad
  input stops with one line before Hydra creates the run directory; ``task=list`` prints
  the components and config groups here and ends the run without a directory.
* ``on_multirun_start`` (any sweeper): the command line's own checks (no override reads
  the environment, at most ``MAX_JOBS`` jobs), then the jobs' checks, here or, with
  gaitlab's sweeper, by the sweeper, which builds components only when some job is not
  complete (``sweeper_checks_jobs``): the job configs that differ in their config-group choices
  (``optimizer=sade,de``) are composed and prepared once each, and every distinct value of
  every other swept key is checked cheaply against them (the schema's ``__post_init__``
  checks and the constructor of the component the key belongs to). A value (or choice)
  that is wrong for every job stops the sweep before any job runs; one that is wrong only
  with some choices fails just those jobs, each with one line and a ``failed/`` record
  (``gaitlab.cli.job``). Sweeps that are not enumerable (Optuna's
  ``interval(...)``) are left to the jobs.
"""

from __future__ import annotations

import copy
import itertools
import math
import os
import sys
from collections.abc import Callable
from contextlib import nullcontext
from pathlib import Path
from typing import Any

from hydra import compose
from hydra.core.global_hydra import GlobalHydra
from hydra.core.hydra_config import HydraConfig
from hydra.core.override_parser.overrides_parser import OverridesParser
from hydra.core.override_parser.types import ChoiceSweep, Override, RangeSweep
from hydra.errors import HydraException
from hydra.experimental.callback import Callback
from omegaconf import DictConfig, OmegaConf, open_dict, read_write
from omegaconf.errors import OmegaConfBaseException
from yaml import YAMLError

from gaitlab.components import (
    ENVIRONMENT_ALLOWED,
    READS_ENVIRONMENT,
    build,
    build_components,
    check_no_environment,
    component_keys,
    constructor_keys,
)
from gaitlab.config import (
    COMPONENT_GROUPS,
    GAITLAB_SWEEPER,
    SchemaCheck,
    config_dir,
    expand_integer_ranges,
)
from gaitlab.errors import UserError, one_line
from gaitlab.io import HYDRA_CONFIG_FILES, check_output_dir, hold_before_replacing
from gaitlab.registry import ALL
from gaitlab.tasks import TASKS
from gaitlab.tasks.common import check_config

#: Above this many combinations of swept group choices, each choice is checked on its own.
MAX_CONTEXTS = 16
#: The most jobs a sweep may have (a larger one is refused before anything is enumerated).
MAX_JOBS = 100_000


def task_module(cfg: DictConfig) -> Any:
    """The task module of ``cfg.task``, or a UserError listing the tasks."""
    if cfg.task not in TASKS:
        raise UserError(f"unknown task {cfg.task!r}; available: {', '.join(TASKS)}, list")
    return TASKS[cfg.task]


def prepare(cfg: DictConfig) -> Any:
    """The task's ``prepare``: the schema's checks (``check_config``), then the components
    are built (no files)."""
    return task_module(cfg).prepare(cfg)


#: The plan ``Validation.on_run_start`` prepared for a single run, with the command that
#: composed its config (``_command``), until the run's job takes it (``prepared``).
_handed_over: dict[str, Any] = {}


def _command(hydra_cfg: DictConfig) -> tuple[Any, ...]:
    """What composed a single run's config: the working directory and the overrides."""
    overrides = hydra_cfg.overrides
    return os.getcwd(), list(overrides.task), list(overrides.hydra)


def prepare_single_run(config: DictConfig) -> None:
    """``prepare`` a single run's config as its job would (with Hydra's config of the run
    set, as the job has it), and keep the plan for the job (``prepared``)."""
    _handed_over.clear()
    instance = HydraConfig.instance()
    before = instance.cfg
    instance.set_config(config)
    try:
        plan = prepare(config)
    finally:
        instance.cfg = before
    _handed_over.update(command=_command(config.hydra), plan=plan)


def prepared(cfg: DictConfig) -> Any:
    """The plan of a single run's job: the one its callback prepared
    (``prepare_single_run``) from the same command, else ``prepare(cfg)``; so a run builds
    its components once. (Hydra's only change to the config between the two, the run's
    ``hydra.runtime.output_dir``, is read by no task's ``prepare``.)"""
    held = dict(_handed_over)
    _handed_over.clear()
    if held and held["command"] == _command(HydraConfig.get()):
        return held["plan"]
    return prepare(cfg)


def group_options(group: str) -> list[str]:
    """The choices of one config group on Hydra's search path (incl. --config-dir)."""
    loader = GlobalHydra.instance().config_loader()
    return sorted(set(loader.get_group_options(group)))


def list_components() -> str:
    """What each registry holds and where each entry came from, the config groups, the tasks."""
    lines = []
    for kind, registry in ALL.items():
        lines.append(f"{kind} (entry-point group {registry.group}):")
        for entry in registry.entries():
            target = f"{entry.obj.__module__}.{entry.obj.__qualname__}"
            lines.append(f"  {entry.name:<14} {target:<44} from {entry.origin}")
    lines.append("config groups (search path and registries):")
    for group in (*COMPONENT_GROUPS, "experiment"):
        options = group_options(group)
        if options:
            lines.append(f"  {group:<10} {', '.join(options)}")
    lines.append(f"tasks: {', '.join(TASKS)}, list")
    return "\n".join(lines)


def _section(key: str) -> str:
    return key.split(".", 1)[0]


def cheap_check(cfg: DictConfig, key: str) -> Callable[[DictConfig], None]:
    """The check of the part of a config that the value at ``key`` can break, for configs
    that differ from ``cfg`` only there: called on each, it raises a UserError. What does
    not depend on that value is read once, here (``SchemaCheck``)."""
    section = _section(key)
    if section == "dt":  # the schema's range first: the components' estimates divide by dt
        schema = SchemaCheck(cfg, key)
        return lambda changed: (schema(changed), build_components(changed))
    if section in ("robot", "generator", "objective"):
        return build_components
    if section in COMPONENT_GROUPS:
        return lambda changed: build(changed[section])
    return SchemaCheck(cfg, key)


def _set(cfg: DictConfig, override: Override, value: Any) -> None:
    """``key=value`` applied to ``cfg`` as Hydra would (type-checked by OmegaConf)."""
    key = override.get_key_element().lstrip("+~")
    try:
        writable = read_write(cfg) if OmegaConf.is_readonly(cfg) else nullcontext()
        with writable, open_dict(cfg) if override.is_add() else nullcontext():
            OmegaConf.update(cfg, key, value, merge=True)
    except (OmegaConfBaseException, ValueError) as exc:
        raise UserError(f"invalid value {key}={value!r}: {str(exc).splitlines()[0]}") from None


def _error_in_every(
    contexts: list[DictConfig],
    checks: list[Callable[[DictConfig], None]],
    override: Override,
    value: Any,
) -> Any:
    """None if ``key=value`` passes the cheap check (``checks``, one per context) in some
    context, else the first error."""
    first: UserError | None = None
    for cfg, check in zip(contexts, checks, strict=True):
        try:
            _set(cfg, override, value)
            check(cfg)
            return None
        except UserError as exc:
            first = first or exc
    return first


class _CompositionError(UserError):
    """A swept group choice whose config cannot be composed."""


def sweep_length(override: Override) -> int:
    """How many values a discrete sweep override has, counted without enumerating them."""
    value = override.value()
    if isinstance(value, RangeSweep):
        start, stop, step = value.start, value.stop, value.step
        if not all(math.isfinite(v) for v in (start, stop, step)) or step == 0:
            return 0
        return max(0, math.ceil((stop - start) / step))
    if isinstance(value, ChoiceSweep):
        return len(value.list)
    return 1


def check_sweep_size(parsed: list[Override]) -> None:
    """UserError when the sweep has more than MAX_JOBS jobs (``seed=0-99999999``)."""
    total = 1
    for override in parsed:
        if override.is_sweep_override() and override.is_discrete_sweep():
            total *= sweep_length(override)
            if total > MAX_JOBS:
                raise UserError(
                    f"the sweep has more than {MAX_JOBS} jobs (at {override.input_line!r}); "
                    f"allowed: at most {MAX_JOBS} jobs, e.g. split the seed range"
                )


def check_sweep(config: DictConfig, config_name: str | None) -> None:
    """The multirun check (see the module docstring); a UserError stops the sweep."""
    check_sweep_line(config)
    check_sweep_jobs(config, config_name)


def _sweep_overrides(config: DictConfig) -> tuple[list[str], list[Override]]:
    """The sweep's overrides, as its sweeper makes its jobs of them: the sweeper's
    ``params`` (resolved, as the sweeper reads them) then the command line as typed (a
    ListConfig's strings would resolve, and ${oc.env:NAME} with them), integer ranges
    expanded, and parsed."""
    typed = OmegaConf.to_container(config.hydra.overrides.task, resolve=False)
    sweeper = config.hydra.get("sweeper")
    node = sweeper.get("params") if OmegaConf.is_dict(sweeper) else None
    params = OmegaConf.to_container(node, resolve=True) if OmegaConf.is_dict(node) else {}
    overrides = expand_integer_ranges([f"{k}={v}" for k, v in params.items()] + typed)
    return overrides, OverridesParser.create().parse_overrides(overrides)


def check_sweep_line(config: DictConfig) -> None:
    """The checks of the sweep's command line alone: no override (of the command line or
    the sweeper's ``params``) reads the environment, at most MAX_JOBS jobs."""
    for text in OmegaConf.to_container(config.hydra.overrides.task, resolve=False):
        if not text.lstrip("+~").startswith("hydra") and READS_ENVIRONMENT.search(text):
            raise UserError(f"{text!r} reads the environment; allowed: {ENVIRONMENT_ALLOWED}")
    sweeper = config.hydra.get("sweeper")
    if OmegaConf.is_dict(sweeper) and "params" in sweeper:  # the jobs' overrides too
        check_no_environment(sweeper, ["params"])
        node = sweeper.params
        params = OmegaConf.to_container(node, resolve=True) if OmegaConf.is_dict(node) else {}
        for key, value in params.items():  # each becomes an override, parsed again
            if isinstance(value, str) and READS_ENVIRONMENT.search(value):
                raise UserError(
                    f"hydra.sweeper.params.{key} = {value!r} reads the environment once its "
                    f"jobs' overrides are parsed; allowed: {ENVIRONMENT_ALLOWED}"
                )
    check_sweep_size(_sweep_overrides(config)[1])


def sweeper_checks_jobs(config: DictConfig) -> bool:
    """Whether the sweep's sweeper is gaitlab's, which runs ``check_sweep_jobs`` itself,
    before it writes anything, building components only when some job is not complete (a
    re-run of a complete sweep: each job's components were checked when it ran)."""
    return OmegaConf.select(config, "hydra.sweeper._target_") == GAITLAB_SWEEPER


def check_sweep_jobs(config: DictConfig, config_name: str | None, build: bool = True) -> None:
    """The checks of the sweep's jobs: each combination of swept group choices composed and
    prepared, each distinct swept value checked against them (see the module docstring).

    ``build=False`` (a sweep whose every job is complete) builds no component: the configs
    are only checked against the schema (``check_config``) and so are the swept values of
    keys outside the components (``progress_every``, which no job's config hash holds);
    every component value is in the hash, so each was checked when its job ran."""
    overrides, parsed = _sweep_overrides(config)
    loader = GlobalHydra.instance().config_loader()
    fixed: list[str] = []
    group_sweeps: list[tuple[str, list[str]]] = []
    value_sweeps: list[tuple[Override, list[Any]]] = []
    for text, override in zip(overrides, parsed, strict=True):
        key = override.get_key_element().lstrip("+~")
        if override.is_hydra_override() or key.startswith("hydra"):
            continue
        if not override.is_sweep_override():
            fixed.append(text)
        elif not override.is_discrete_sweep():
            continue  # interval(...) and the like: each job checks its own value
        elif loader.get_group_options(key):
            values = list(dict.fromkeys(override.sweep_string_iterator()))
            group_sweeps.append((override.get_key_element(), values))
        else:
            value_sweeps.append((override, list(override.sweep_iterator())))
    firsts = [(o, values[0]) for o, values in value_sweeps]

    def context(choices: tuple[str, ...]) -> DictConfig:
        if group_sweeps:
            groups = [f"{k}={c}" for (k, _), c in zip(group_sweeps, choices, strict=True)]
            try:
                cfg = compose(config_name=config_name, overrides=fixed + groups)
            except (HydraException, OmegaConfBaseException) as exc:
                # An unknown choice (a typo) or a broken config file: wrong for every job
                # that uses it, so the sweep stops here.
                raise _CompositionError(composition_message(exc, overrides)) from None
        else:
            cfg = copy.deepcopy(config)
            with read_write(cfg), open_dict(cfg):
                del cfg["hydra"]
        for override, value in firsts:
            _set(cfg, override, value)
        if build:
            prepare(cfg)
        else:
            check_config(cfg)
        return cfg

    combos = list(itertools.product(*(values for _, values in group_sweeps)))
    if len(combos) > MAX_CONTEXTS:  # vary one group at a time around the first choices
        first = tuple(values[0] for _, values in group_sweeps)
        combos = list(
            dict.fromkeys(
                first[:k] + (c,) + first[k + 1 :]
                for k, (_, values) in enumerate(group_sweeps)
                for c in values
            )
        )
    contexts: list[DictConfig] = []
    errors: list[UserError] = []
    for combo in combos:
        try:
            contexts.append(context(combo))
        except _CompositionError:
            raise
        except UserError as exc:
            errors.append(exc)
    if not contexts:
        raise errors[0]
    for override, values in value_sweeps:
        key = override.get_key_element().lstrip("+~")
        if not build and _section(key) in (*COMPONENT_GROUPS, "dt"):
            continue
        checks = [cheap_check(cfg, key) for cfg in contexts]
        for value in values[1:]:
            error = _error_in_every(contexts, checks, override, value)
            if error is not None:
                raise error
        for cfg in contexts:
            _set(cfg, override, values[0])


def _is_yaml_error(exc: BaseException) -> bool:
    return any(isinstance(e, YAMLError) for e in (exc, exc.__cause__, exc.__context__))


def option_keys(group: str, choice: str, depth: int = 0) -> list[str] | None:
    """The keys that the option ``choice`` of the component group ``group`` takes (its
    component's constructor parameters), or None where that is not known: a registered
    component's name (``optimizer=pso``) or a config file of gaitlab's conf/ with a
    registered ``_target_`` or, in its defaults list, another option of the group
    (``optimizer=cma_published_start``: ``defaults: [cma, _self_]``)."""
    registry = ALL.get(f"{group}s")
    if registry is not None and choice in registry:
        return constructor_keys(registry.get(choice))
    file = config_dir() / group / f"{choice}.yaml"
    if group not in COMPONENT_GROUPS or not file.is_file() or depth > 4:
        return None
    try:
        node = OmegaConf.load(file)
    except (OSError, YAMLError, OmegaConfBaseException):
        return None
    if not OmegaConf.is_dict(node):
        return None
    if "_target_" in node:
        return component_keys(node)
    for entry in node.get("defaults") or []:
        if isinstance(entry, str) and entry != "_self_":
            return option_keys(group, entry, depth + 1)
    return None


def _swept_choices(overrides: list[str], group: str) -> list[str]:
    """The choices of ``group`` that a sweep's command line switches (``optimizer=de,pso``)."""
    for text in overrides:
        key, _, value = text.partition("=")
        if key.lstrip("+~") == group and "," in value:
            return [c.strip() for c in value.split(",") if c.strip()]
    return []


def _swept_key_message(key: str, choices: list[str]) -> str:
    """Why ``key`` cannot be set when a sweep switches its group to ``choices``."""
    group, _, name = key.partition(".")
    keys = {c: option_keys(group, c) for c in choices}
    takers = [c for c, known in keys.items() if known is None or name in known]
    if takers:
        others = [c for c in choices if c not in takers]
        note = f"; not by {', '.join(others)}" if others else ""
        return (
            f"cannot set {key}: the config is composed before the sweep switches {group} to "
            f"{', '.join(choices)}; allowed: ++{key}=<value>, which sets it in each job "
            f"(taken by {', '.join(takers)}{note})"
        )
    listed = "; ".join(f"{c}: {', '.join(known or [])}" for c, known in keys.items())
    return f"cannot set {key}: no {group} of the sweep takes {name}; allowed: {listed}"


def composition_message(exc: BaseException, overrides: list[str] | None = None) -> str:
    """One line for an error Hydra or OmegaConf raised while composing the config;
    ``overrides``, a sweep's command line, tells a key of a swept group's options."""
    own = str(exc)
    if own.startswith("Could not override '") and "To append to your config use" in own:
        key = own.split("'", 2)[1]
        choices = _swept_choices(overrides or [], key.partition(".")[0]) if "." in key else []
        if choices:
            return _swept_key_message(key, choices)
        parent = getattr(exc.__cause__, "parent_node", None)
        known = (
            f" ({', '.join(k for k in parent if not str(k).startswith('_'))})"
            if OmegaConf.is_dict(parent)
            else ""
        )
        inner = getattr(exc.__cause__, "key", None)
        if inner is not None and str(inner) != key.rpartition(".")[2]:  # a key of the value
            if key.startswith("hydra."):  # Hydra's mappings take new keys one by one
                allowed = f"+{key}.{inner}=<value>, which adds it"
            else:
                allowed = f"a key of {key}{known}"
            return f"cannot set {key}: {str(inner)!r} is not a key of {key}; allowed: {allowed}"
        return (
            f"cannot set {key}: the config as composed has no such key; allowed: a key of "
            f"{key.rpartition('.')[0] or 'the config'}{known}, or, when a sweep switches "
            f"that group (e.g. objective=sphere,rastrigin), ++{key}=<value>"
        )
    cause = exc.__cause__ if exc.__cause__ is not None else exc
    if "LexerNoViableAlt" in str(cause) or _is_yaml_error(cause):
        return one_line(cause)
    text = str(cause)
    lines = [line.strip() for line in text.splitlines() if line.strip()]
    if "Could not find" in text and "Available options in" in text:
        missing = text.split("Could not find '", 1)[1].split("'", 1)[0]
        group, _, name = missing.rpartition("/")
        start = next(k for k, line in enumerate(lines) if line.startswith("Available options"))
        options = []
        for line in lines[start + 1 :]:
            if line.startswith("Config search path"):
                break
            options.append(line.split(" ")[0])
        return f"unknown {group} {name!r}; available: {', '.join(sorted(options))}"
    message = lines[0] if lines else type(cause).__name__
    if "is not a ListConfig, list or tuple" in message:
        message += " (write a list as [a, b, ...])"
    key = getattr(cause, "full_key", None)
    if key:
        message = f"invalid value for {key}: {message}"
    return message


def exit_on_rejection(check: Callable[[], Any]) -> None:
    """Run ``check``; any exception it raises ends the command with one line and exit code
    2, before Hydra creates a directory or runs a job.

    (Hydra turns an Exception in a callback into a warning and goes on to run the job, so
    this catches every one and exits itself; SIGINT and SIGTERM pass as the interruption.)
    """
    try:
        check()
    except (UserError, FileNotFoundError, YAMLError) as exc:
        message = one_line(exc)
    except (HydraException, OmegaConfBaseException) as exc:
        message = composition_message(exc)
    except RecursionError:
        message = "the input is nested too deeply (a config or file of runaway depth)"
    except MemoryError:
        message = "the input needs more memory than this process can allocate"
    except (OverflowError, ArithmeticError) as exc:
        message = f"a value is too large for what it sets ({one_line(exc)})"
    except Exception as exc:  # input that no check foresaw: still one line, nothing written
        message = one_line(exc)
    else:
        return
    print(f"gaitlab: error: {message}", file=sys.stderr, flush=True)
    raise SystemExit(2)


class Validation(Callback):
    """gaitlab's Hydra callback: checks the input before Hydra makes any directory."""

    def on_run_start(self, config: DictConfig, **kwargs: Any) -> None:
        if config.task == "list":
            try:
                print(list_components(), flush=True)
            except BrokenPipeError:  # ``gaitlab task=list | head``: the reader has enough
                os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
            raise SystemExit(0)
        exit_on_rejection(
            lambda: (
                check_output_dir(Path(config.hydra.run.dir), job_name(config)),
                prepare_single_run(config),
            )
        )
        # Hydra writes the run's .hydra files next: a run that fails puts the earlier ones back.
        hydra_dir = Path(config.hydra.run.dir) / str(config.hydra.output_subdir or ".hydra")
        hold_before_replacing(hydra_dir / name for name in HYDRA_CONFIG_FILES)

    def on_multirun_start(self, config: DictConfig, **kwargs: Any) -> None:
        name = kwargs.get("config_name")
        exit_on_rejection(
            lambda: (
                check_output_dir(Path(config.hydra.sweep.dir), job_name(config)),
                check_sweep_line(config),
                None if sweeper_checks_jobs(config) else check_sweep_jobs(config, name),
            )
        )


def job_name(config: DictConfig) -> str:
    """``hydra.job.name``, the name of the job's log file in its directory: a plain file
    name, or a UserError (``../x`` would put the log outside the directory)."""
    name = str(config.hydra.job.name)
    try:
        name.encode("utf-8")
    except UnicodeEncodeError:
        raise UserError(
            f"hydra.job.name = {ascii(name)} is not UTF-8 text; allowed: a plain file name of "
            "UTF-8 text (the job's log is <name>.log in its directory)"
        ) from None
    if not name or "/" in name or name in (".", "..") or "\0" in name:
        raise UserError(
            f"hydra.job.name = {name!r}; allowed: a plain file name (the job's log is "
            "<name>.log in its directory)"
        )
    return name
