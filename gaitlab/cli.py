"""The ``gaitlab`` command: Hydra's CLI with one-line errors and integer-range sweeps.

Before Hydra runs, the command line is checked: integer ranges ``key=a-b`` become
``key=range(a,b+1)`` (so ``-m seed=0-9`` is ten jobs), every override is composed and every
component built once (for each value of every sweep), so that bad input stops with one line
naming the problem and what is allowed -- before any output directory exists.
"""

from __future__ import annotations

import re
import shutil
import sys
from collections.abc import Callable
from pathlib import Path
from typing import Any

import hydra
from hydra import compose, initialize_config_dir
from hydra.core.global_hydra import GlobalHydra
from hydra.core.hydra_config import HydraConfig
from hydra.core.override_parser.overrides_parser import OverridesParser
from hydra.errors import HydraException
from omegaconf import DictConfig
from omegaconf.errors import OmegaConfBaseException
from yaml import YAMLError

import gaitlab.generators  # noqa: F401 - registers the built-in generators
import gaitlab.mappers  # noqa: F401 - registers the built-in mappers
import gaitlab.optim  # noqa: F401 - registers the built-in optimisers
from gaitlab.config import config_dir, group_options, register_configs
from gaitlab.errors import one_line
from gaitlab.io import check_output_dir
from gaitlab.registry import ALL
from gaitlab.tasks.common import UserError

RANGE = re.compile(r"^(?P<key>[A-Za-z_][\w.]*)=(?P<a>-?\d+)-(?P<b>-?\d+)$")
GROUPS = ("robot", "generator", "objective", "optimizer", "mapper")


def _tasks() -> dict[str, Any]:
    from gaitlab.tasks import TASKS

    return TASKS


def expand_ranges(args: list[str]) -> list[str]:
    """Rewrite integer ranges ``key=a-b`` (inclusive) as Hydra's ``key=range(a,b+1)``."""
    out = []
    for arg in args:
        match = RANGE.match(arg)
        if match:
            a, b = int(match["a"]), int(match["b"])
            if b < a:
                raise UserError(f"empty range in {arg!r}: write a-b with a <= b")
            arg = f"{match['key']}=range({a},{b + 1})"
        out.append(arg)
    return out


FLAGS_WITH_VALUE = (
    "-cn",
    "--config-name",
    "-cp",
    "--config-path",
    "-cd",
    "--config-dir",
    "-c",
    "--cfg",
    "-p",
    "--package",
    "--info",
    "--experimental-rerun",
)


def _split(args: list[str]) -> tuple[list[str], list[str]]:
    """Hydra flags (with their values) and overrides, in their original orders."""
    flags: list[str] = []
    overrides: list[str] = []
    expecting_value = False
    for arg in args:
        if expecting_value:
            flags.append(arg)
            expecting_value = False
        elif arg.startswith("-"):
            flags.append(arg)
            expecting_value = arg in FLAGS_WITH_VALUE
        else:
            overrides.append(arg)
    return flags, overrides


def _variants(overrides: list[str]) -> list[list[str]]:
    """Override lists that together try every value of every sweep once."""
    parser = OverridesParser.create()
    try:
        parsed = parser.parse_overrides(overrides)
    except HydraException as exc:
        raise UserError(one_line(exc)) from None
    fixed, sweeps = [], []
    for text, override in zip(overrides, parsed, strict=True):
        if override.key_or_group.startswith("hydra"):
            continue
        if override.is_sweep_override():
            values = list(override.sweep_string_iterator())
            sweeps.append((override.get_key_element(), values))
        else:
            fixed.append(text)
    firsts = [f"{key}={values[0]}" for key, values in sweeps]
    variants = [fixed + firsts]
    for k, (key, values) in enumerate(sweeps):
        for value in values[1:]:
            variants.append(fixed + firsts[:k] + [f"{key}={value}"] + firsts[k + 1 :])
    return variants


def _check_groups(overrides: list[str]) -> None:
    """Unknown group choices (``optimizer=foo``) are named with the available ones."""
    for text in overrides:
        if text.startswith("~"):
            continue  # a deleted group is reported by the task that needs it
        key, _, value = text.partition("=")
        key = key.lstrip("+~")
        if key in GROUPS:
            for choice in value.split(","):
                choice = choice.strip()
                options = group_options(key)
                if choice not in options:
                    raise UserError(f"unknown {key} {choice!r}; available: {', '.join(options)}")


def _compose(overrides: list[str]) -> DictConfig:
    try:
        return compose(config_name="config", overrides=overrides)
    except (HydraException, OmegaConfBaseException, YAMLError) as exc:
        cause = exc.__cause__ or exc
        message = one_line(cause)
        if "is not a ListConfig, list or tuple" in message:
            message += " (write a list as [a, b, ...])"
        key = getattr(cause, "full_key", None)
        if key:
            message = f"invalid value for {key}: {message}"
        raise UserError(message) from None


def preflight(overrides: list[str], multirun: bool = False) -> None:
    """Compose and prepare every variant of the command line; raise UserError on bad input."""
    _check_groups(overrides)
    tasks = _tasks()
    GlobalHydra.instance().clear()
    with initialize_config_dir(config_dir=str(config_dir()), version_base="1.3"):
        variants = _variants(overrides)
        for variant in variants:
            cfg = _compose(variant)
            if cfg.task not in tasks:
                raise UserError(f"unknown task {cfg.task!r}; available: {', '.join(tasks)}")
            tasks[cfg.task].prepare(cfg)
        hydra_cfg = _compose_hydra(variants[0] + [o for o in overrides if o.startswith("hydra")])
        check_output_dir(Path(hydra_cfg.sweep.dir if multirun else hydra_cfg.run.dir))
    GlobalHydra.instance().clear()


def _compose_hydra(overrides: list[str]) -> DictConfig:
    """The ``hydra`` node of the config with the command line's hydra overrides."""
    try:
        return compose(config_name="config", overrides=overrides, return_hydra_config=True).hydra
    except (HydraException, OmegaConfBaseException, YAMLError, ValueError) as exc:
        raise UserError(one_line(exc.__cause__ or exc)) from None


def list_components() -> str:
    """What each registry holds and where each entry came from, and the config groups."""
    lines = []
    for kind, registry in ALL.items():
        lines.append(f"{kind} (entry-point group {registry.group}):")
        for entry in registry.entries():
            target = f"{entry.obj.__module__}.{entry.obj.__qualname__}"
            lines.append(f"  {entry.name:<14} {target:<44} from {entry.origin}")
    lines.append("config groups (conf/ and registries):")
    for group in GROUPS:
        lines.append(f"  {group:<10} {', '.join(group_options(group))}")
    lines.append(f"tasks: {', '.join(_tasks())}")
    return "\n".join(lines)


def _clean_failed_run(out_dir: Path, before: set[Path]) -> None:
    """Remove what a failed job wrote, keeping nothing a reader could take for a result."""
    if not out_dir.exists():
        return
    for path in sorted(set(out_dir.iterdir()) - before):
        if path.name in (".hydra",) or path.suffix == ".log":
            continue
        if path.is_dir():
            shutil.rmtree(path)
        else:
            path.unlink()


def run_job(cfg: DictConfig) -> Any:
    """The Hydra job: run the configured task in Hydra's output directory."""
    out_dir = Path(HydraConfig.get().runtime.output_dir)
    before = set(out_dir.iterdir()) if out_dir.exists() else set()
    task = _tasks()[cfg.task]
    try:
        plan = task.prepare(cfg)
        return task.run(plan, out_dir)
    except (UserError, FileNotFoundError) as exc:
        _clean_failed_run(out_dir, before)
        print(f"gaitlab: error: {one_line(exc)}", file=sys.stderr)
        raise SystemExit(2) from None
    except BaseException:
        _clean_failed_run(out_dir, before)
        raise


def _hydra_main() -> Callable[[], Any]:
    return hydra.main(config_path=str(config_dir()), config_name="config", version_base="1.3")(
        run_job
    )


def main(argv: list[str] | None = None) -> None:
    """Entry point of the ``gaitlab`` console script."""
    args = list(sys.argv[1:] if argv is None else argv)
    try:
        register_configs()
        args = expand_ranges(args)
        flags, overrides = _split(args)
        if overrides == ["task=list"]:
            print(list_components())
            return
        if not any(a in ("--help", "-h", "--hydra-help", "--info", "-c", "--cfg") for a in args):
            preflight(overrides, multirun=any(a in ("-m", "--multirun") for a in flags))
    except (UserError, FileNotFoundError) as exc:
        print(f"gaitlab: error: {one_line(exc)}", file=sys.stderr)
        raise SystemExit(2) from None
    # Flags first: argparse takes no overrides after ``-m`` otherwise.
    sys.argv = [sys.argv[0], *flags, *overrides]
    _hydra_main()()


if __name__ == "__main__":
    main()
