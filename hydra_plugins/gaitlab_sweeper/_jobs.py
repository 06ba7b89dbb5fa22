"""A sweep's optimize jobs from configs composed once: the dispatch of gaitlab's sweeper.

Hydra's launchers compose every job's config from the config files and copy and save it as
OmegaConf nodes several times, about 0.3 s of CPU a job, more than a short search. The jobs
of a sweep differ only in the values it sweeps, so here the jobs that share everything else
(group choices, ``+key``/``~key`` overrides, dict values and ``hydra.*`` keys: a
:class:`Shape`) are composed once, by Hydra, and a job's config is that composition's plain
container with the job's values set, each value converted once by OmegaConf as Hydra's
composition converts it. A job (:func:`run_job`) then

* writes what Hydra's ``run_job`` writes: its directory ``<sweep dir>/<job key>``, the same
  ``.hydra/config.yaml``, ``hydra.yaml`` and ``overrides.yaml``, and its log through the
  job's logging config (``hydra.job_logging``);
* runs task=optimize on components built once per setup (everything but the seed,
  ``gaitlab.tasks.optimize.with_identity``) under the guard of Hydra's job
  (``gaitlab.cli.run_guarded``: partial files removed, a ``failed/`` record, one line);
* returns Hydra's ``JobReturn``.

:meth:`SweepConfigs.job` gives a job's config and key (the sweeper skips complete jobs
with them before launching); :func:`in_process_refusal` says why a sweep must go through
its launcher instead (a config or callback that Hydra's own run of a job would treat
differently).
"""

# Named with a leading underscore so that Hydra's plug-in scan, which executes every other
# module of hydra_plugins again, leaves it alone: its classes stay the ones the sweeper
# imported (``except NotTemplated`` must catch what it raises).
import copy
import json
import os
import pickle
import re
import uuid
from collections import OrderedDict
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Dict, List, Optional, Tuple  # noqa: UP035

import yaml
from hydra._internal.config_loader_impl import get_overrides_dirname
from hydra.core.override_parser.overrides_parser import OverridesParser
from hydra.core.override_parser.types import Override, OverrideType, ValueType
from hydra.core.utils import JobReturn, JobStatus, _flush_loggers, configure_log
from hydra.errors import HydraException
from omegaconf import DictConfig, OmegaConf, open_dict, read_write
from omegaconf._utils import get_omega_conf_dumper
from omegaconf.errors import OmegaConfBaseException

from gaitlab.cli import optimize_job_label, record_failure, run_guarded
from gaitlab.errors import Interrupted
from gaitlab.io import check_no_linked_entries
from gaitlab.layout import SweepPaths, config_hash, job_key
from gaitlab.tasks import optimize
from gaitlab.tasks.optimize import completed_score

#: ``hydra.sweep.subdir`` of gaitlab's config: each job's directory is its key.
JOB_KEY_SUBDIR = "${gaitlab_job_key:}"
#: The keys of the hydra node that differ between the jobs of a shape.
_PER_JOB = (
    ("overrides", "task"),
    ("job", "override_dirname"),
    ("job", "id"),
    ("job", "num"),
    ("runtime", "output_dir"),
)
#: Prepared components kept per process (a sweep's setups usually come one after another).
PLANS_KEPT = 4


class NotTemplated(Exception):
    """A job whose config cannot be made from its shape's (Hydra composes it instead)."""


def to_yaml(container: Any) -> str:
    """``OmegaConf.to_yaml`` of the config whose plain container this is."""
    return yaml.dump(
        container,
        default_flow_style=False,
        allow_unicode=True,
        sort_keys=False,
        Dumper=get_omega_conf_dumper(),
    )


#: A mapping key that YAML writes as it is (so "key:" heads its block).
_PLAIN_KEY = re.compile(r"[a-z_][a-z0-9_]*")


class CachedYaml:
    """``to_yaml`` of configs that differ only at the ``varying`` paths (tuples of keys).

    Block-style YAML writes each item of a mapping on its own lines, independently of its
    siblings, so the text of every item off those paths is made once and kept.
    """

    def __init__(self, varying: Any) -> None:
        self.varying = {tuple(path) for path in varying}
        self.parents = {
            path[:k]
            for path in self.varying
            for k in range(1, len(path))
            if all(_PLAIN_KEY.fullmatch(key) for key in path[:k])
        }
        self.kept: Dict[Tuple[str, ...], str] = {}  # noqa: UP006

    def dump(self, container: Dict[str, Any]) -> str:  # noqa: UP006
        """The YAML text of ``container``."""
        return self._mapping(container, ())

    def _mapping(self, node: Dict[str, Any], path: Tuple[str, ...]) -> str:  # noqa: UP006
        parts = []
        for key, value in node.items():
            item = (*path, key)
            if item in self.parents and isinstance(value, dict) and value:
                parts.append("  " * len(path) + f"{key}:\n" + self._mapping(value, item))
            elif item in self.varying or any(item == p[: len(item)] for p in self.varying):
                parts.append(self._item(item, value))
            else:
                if item not in self.kept:
                    self.kept[item] = self._item(item, value)
                parts.append(self.kept[item])
        return "".join(parts)

    @staticmethod
    def _item(path: Tuple[str, ...], value: Any) -> str:  # noqa: UP006
        """The lines of the item at ``path`` as the whole config's YAML holds them."""
        for key in reversed(path):
            value = {key: value}
        return to_yaml(value).split("\n", len(path) - 1)[-1]


@dataclass
class Shape:
    """What the jobs of a sweep that differ only in swept values share (their first job's
    composition by Hydra)."""

    token: str
    task_cfg: DictConfig  # the task config, to prepare a new setup from
    container: Dict[str, Any]  # noqa: UP006 - its plain container
    hydra: Dict[str, Any]  # noqa: UP006 - the plain hydra node (hydra.yaml), unresolved
    choices: Dict[str, Any]  # noqa: UP006
    job_logging: Optional[DictConfig]  # noqa: UP045 - resolved, its files in log_dir
    log_dir: str
    verbose: Any
    config_yaml: CachedYaml  # writes .hydra/config.yaml
    hydra_yaml: CachedYaml  # writes .hydra/hydra.yaml


@dataclass
class SweepJob:
    """One job: its number, command line, config (plain) and directory."""

    index: int
    overrides: Tuple[str, ...]  # noqa: UP006
    shape: str
    container: Dict[str, Any]  # noqa: UP006
    values: Tuple[Tuple[str, Any], ...]  # noqa: UP006 - its swept values, converted
    config_hash: str
    key: str
    output_dir: str
    hydra: Dict[str, Any]  # noqa: UP006 - its hydra node, as hydra.yaml shows it


def _plain(cfg: DictConfig, key: str) -> Any:
    value = OmegaConf.select(cfg, key)
    return OmegaConf.to_container(value, enum_to_str=False) if OmegaConf.is_config(value) else value


def _replaced(tree: Dict[str, Any], path: List[str], value: Any) -> Dict[str, Any]:  # noqa: UP006
    """``tree`` with the value at ``path`` replaced; every other node is shared."""
    head, *rest = path
    return {**tree, head: _replaced(tree[head], rest, value) if rest else value}


def _is_plain(value: Any) -> bool:
    if isinstance(value, dict):
        return all(isinstance(k, str) and _is_plain(v) for k, v in value.items())
    if isinstance(value, list):
        return all(_is_plain(v) for v in value)
    return value is None or type(value) in (bool, int, float, str)


class SweepConfigs:
    """The configs of a sweep's jobs, composed once per :class:`Shape` (see the module).

    ``job_id`` gives ``hydra.job.id`` of job number k as the launcher sets it.
    """

    def __init__(self, config_loader: Any, master: DictConfig, job_id: Any) -> None:
        self.loader = config_loader
        self.master = master
        self.job_id = job_id
        self.sweep_dir = Path(str(master.hydra.sweep.dir))
        self.shapes: Dict[Tuple[str, ...], Shape] = {}  # noqa: UP006
        self.by_token: Dict[str, Shape] = {}  # noqa: UP006
        self._parsed: Dict[str, Override] = {}  # noqa: UP006
        self._groups: Dict[str, bool] = {}  # noqa: UP006
        self._kinds: Dict[str, bool] = {}  # noqa: UP006 - _is_value of each override
        self._values: Dict[Tuple[str, str], Any] = {}  # noqa: UP006
        self._scratch: Dict[str, DictConfig] = {}  # noqa: UP006 - a copy per shape
        self._parser = OverridesParser.create(config_loader=config_loader)

    def expect(self, overrides: Sequence[Override]) -> None:
        """Know the job overrides of the sweep's parsed ``overrides`` that need no parse:
        ``key=<int>`` of a swept range or list of integers (a seed range), made as Hydra's
        parser makes them (``BasicSweeper.split_arguments`` writes their texts). A parse
        costs about 0.2 ms, as much as the rest of a skipped job."""
        for override in overrides:
            if not (override.is_sweep_override() and override.is_discrete_sweep()):
                continue
            if override.type != OverrideType.CHANGE or override.package is not None:
                continue
            values = list(override.sweep_iterator())
            if not all(type(value) is int for value in values):
                continue
            key = override.get_key_element()
            for value in values:
                text = f"{key}={value}"
                self._parsed.setdefault(
                    text,
                    Override(
                        type=OverrideType.CHANGE,
                        key_or_group=override.key_or_group,
                        value_type=ValueType.ELEMENT,
                        _value=value,
                        input_line=text,
                        config_loader=override.config_loader,
                    ),
                )

    def _parse(self, text: str) -> Override:
        if text not in self._parsed:
            (self._parsed[text],) = self._parser.parse_overrides([text])
        return self._parsed[text]

    def _is_value(self, override: Override) -> bool:
        """A plain ``key=value`` that Hydra applies after composing (not a group choice)."""
        text = override.input_line
        if text not in self._kinds:
            self._kinds[text] = self._judge_value(override)
        return self._kinds[text]

    def _judge_value(self, override: Override) -> bool:
        key = override.key_or_group
        if override.is_hydra_override() or key.startswith("hydra") or override.package:
            return False
        if override.is_add() or override.is_force_add() or override.is_delete():
            return False
        if key not in self._groups:
            self._groups[key] = bool(self.loader.get_group_options(key))
        return not self._groups[key] and not isinstance(override.value(), dict)

    def job(self, index: int, overrides: Sequence[str]) -> SweepJob:
        """Job number ``index`` of the command line ``overrides`` (NotTemplated if its
        config is not one a template gives as Hydra would)."""
        parsed = [self._parse(text) for text in overrides]
        values = [(o, text) for o, text in zip(parsed, overrides, strict=True) if self._is_value(o)]
        shape_key = tuple(
            text if not self._is_value(o) else f"{o.key_or_group}=*"
            for o, text in zip(parsed, overrides, strict=True)
        )
        if shape_key not in self.shapes:
            try:
                shape = self._shape(index, list(overrides), [o for o, _ in values])
            except (HydraException, OmegaConfBaseException) as exc:  # Hydra's to report
                raise NotTemplated(f"{' '.join(overrides)}: {type(exc).__name__}") from None
            self.shapes[shape_key] = self.by_token[shape.token] = shape
        shape = self.shapes[shape_key]
        container = shape.container
        converted = tuple((o.key_or_group, self._value(shape, o, text)) for o, text in values)
        for key, value in converted:
            container = _replaced(container, key.split("."), value)
        seed = container.get("seed")
        if not isinstance(seed, int):
            raise NotTemplated(f"seed {seed!r}")
        digest = config_hash(container)
        key = job_key(shape.choices["optimizer"], shape.choices["generator"], seed, digest)
        output_dir = os.path.abspath(self.sweep_dir / key)
        task = [o.input_line for o in parsed if not o.is_hydra_override()]
        dirname = shape.hydra["job"]["config"]["override_dirname"]
        hydra = {  # the shape's hydra node, its per-job keys (_PER_JOB) replaced
            **shape.hydra,
            "overrides": {**shape.hydra["overrides"], "task": task},
            "job": {
                **shape.hydra["job"],
                "override_dirname": get_overrides_dirname(
                    overrides=[o for o in parsed if not o.is_hydra_override()],
                    exclude_keys=list(dirname["exclude_keys"]),
                    item_sep=dirname["item_sep"],
                    kv_sep=dirname["kv_sep"],
                ),
                "id": self.job_id(index),
                "num": index,
            },
            "runtime": {**shape.hydra["runtime"], "output_dir": output_dir},
        }
        return SweepJob(
            index,
            tuple(overrides),
            shape.token,
            container,
            converted,
            digest,
            key,
            output_dir,
            hydra,
        )

    def _value(self, shape: Shape, override: Override, text: str) -> Any:
        """The value of ``key=value`` as Hydra's composition leaves it in the config."""
        cache_key = (shape.token, text)
        if cache_key not in self._values:
            if shape.token not in self._scratch:
                self._scratch[shape.token] = copy.deepcopy(shape.task_cfg)
            scratch = self._scratch[shape.token]
            try:
                with read_write(scratch):
                    OmegaConf.update(scratch, override.key_or_group, override.value(), merge=True)
            except OmegaConfBaseException as exc:  # Hydra's to report
                raise NotTemplated(f"{text}: {type(exc).__name__}") from None
            value = _plain(scratch, override.key_or_group)
            if not _is_plain(value):
                raise NotTemplated(f"{text}: {type(value).__name__}")
            self._values[cache_key] = value
        return self._values[cache_key]

    def _differs_in_values_only(self, overrides: List[str]) -> bool:  # noqa: UP006
        """Whether a job of the command line ``overrides`` differs from the sweep's own
        config only in values: the same other overrides (group choices, ``+``/``~`` keys),
        none of them swept, a value for every key the sweep sets, and no mandatory default
        left open (which a multirun composition skips)."""

        def split(texts: Sequence[str]) -> Tuple[set, set]:  # noqa: UP006
            parsed = [self._parse(text) for text in texts]
            values = {o.key_or_group for o in parsed if self._is_value(o)}
            others = {  # a job's overrides are never sweeps: a swept group matches none
                (o.type, o.key_or_group, o.package)
                + ((o.input_line,) if o.is_sweep_override() else (o.get_value_element_as_str(),))
                for o in parsed
                if not self._is_value(o)
            }
            return values, others

        sweep_values, sweep_others = split(self.master.hydra.overrides.task)
        job_values, job_others = split(overrides)
        choices = self.master.hydra.runtime.choices
        return (
            sweep_others == job_others
            and sweep_values <= job_values
            and all(choices[group] != "???" for group in choices)
        )

    def _shape(self, index: int, overrides: List[str], values: List[Override]) -> Shape:  # noqa: UP006
        """The config of the first job of a shape, kept as its template: Hydra's
        composition of it, or, where it differs from the sweep's own config in values
        only, that config with its values set as Hydra sets a value override (the same
        config but for the per-job keys, which every job replaces)."""
        if self._differs_in_values_only(overrides):
            cfg = copy.deepcopy(self.master)
            with read_write(cfg):
                for override in values:
                    OmegaConf.update(cfg, override.key_or_group, override.value(), merge=True)
        else:
            cfg = self.loader.load_sweep_config(self.master, overrides)
        with open_dict(cfg):
            cfg.hydra.job.id = self.job_id(index)
            cfg.hydra.job.num = index
        task_cfg = copy.deepcopy(cfg)
        with read_write(task_cfg), open_dict(task_cfg):
            del task_cfg["hydra"]
        if task_cfg.get("task") != "optimize":
            raise NotTemplated(f"task={task_cfg.get('task')}")
        container = OmegaConf.to_container(task_cfg, enum_to_str=True)
        if container != OmegaConf.to_container(task_cfg, resolve=True) or not _is_plain(container):
            raise NotTemplated("the config has interpolations or non-plain values")
        choices = OmegaConf.to_container(cfg.hydra.runtime.choices)
        first = os.path.abspath(
            self.sweep_dir
            / job_key(
                choices["optimizer"],
                choices["generator"],
                container["seed"],
                config_hash(container),
            )
        )
        with read_write(cfg.hydra.runtime), open_dict(cfg.hydra.runtime):
            cfg.hydra.runtime.output_dir = first
        logging_cfg = cfg.hydra.job_logging
        hydra = OmegaConf.to_container(cfg.hydra, enum_to_str=True)
        return Shape(
            token=uuid.uuid4().hex,
            task_cfg=task_cfg,
            container=container,
            hydra=hydra,
            choices=choices,
            job_logging=None
            if logging_cfg is None
            else OmegaConf.create(OmegaConf.to_container(logging_cfg, resolve=True)),
            log_dir=first,
            verbose=cfg.hydra.verbose,
            config_yaml=CachedYaml(o.key_or_group.split(".") for o in values),
            hydra_yaml=CachedYaml(("hydra", *path) for path in _PER_JOB),
        )


def in_process_refusal(master: DictConfig) -> Optional[str]:  # noqa: UP045
    """Why the sweep's jobs cannot run through :func:`run_job` (None: they can)."""
    hydra = master.hydra
    subdir = OmegaConf.to_container(hydra.sweep, resolve=False).get("subdir")
    if subdir != JOB_KEY_SUBDIR:
        return f"hydra.sweep.subdir is {subdir!r}"
    if hydra.job.chdir:
        return "hydra.job.chdir is set"
    if hydra.job.env_set or hydra.job.env_copy:
        return "hydra.job.env_set/env_copy is set"
    callbacks = set(hydra.callbacks or {}) - {"gaitlab"}
    if callbacks:
        return f"hydra.callbacks holds {', '.join(sorted(callbacks))}"
    return None


# What each process keeps between jobs: the shapes it has seen and prepared components.
_SHAPES: Dict[str, Shape] = {}  # noqa: UP006
_PLANS: "OrderedDict[str, optimize.OptimizePlan]" = OrderedDict()


def _setup_key(shape: Shape, container: Dict[str, Any]) -> str:  # noqa: UP006
    """Jobs of equal keys share components: their configs agree but for the seed."""
    rest = {k: v for k, v in container.items() if k != "seed"}
    return f"{shape.token}:{json.dumps(rest, sort_keys=True)}"


def _plan(job: SweepJob, shape: Shape, sweep_dir: Path) -> optimize.OptimizePlan:
    """The job's plan, on the components of an earlier job of the same setup if any."""
    setup = _setup_key(shape, job.container)
    if setup not in _PLANS:
        cfg = copy.deepcopy(shape.task_cfg)
        with read_write(cfg):
            for key, value in job.values:  # as Hydra applies a job's overrides
                OmegaConf.update(cfg, key, value, merge=True)
        _PLANS[setup] = optimize.prepare(cfg)
        while len(_PLANS) > PLANS_KEPT:
            _PLANS.popitem(last=False)
    _PLANS.move_to_end(setup)
    return optimize.with_identity(
        _PLANS[setup], job.container, job.overrides, sweep_dir, shape.choices
    )


def _save(text: str, path: Path) -> None:
    """As Hydra's ``_save_config``."""
    path.parent.mkdir(parents=True, exist_ok=True)
    with open(path, "w", encoding="utf-8") as file:
        file.write(text)


def _job_logging(shape: Shape, output_dir: str) -> None:
    """Hydra's ``configure_log`` of the job's logging config (its files in its directory)."""
    conf = shape.job_logging
    if conf is not None:
        for handler in (conf.get("handlers") or {}).values():
            name = handler.get("filename")
            if isinstance(name, str) and name.startswith(shape.log_dir):
                handler.filename = output_dir + name[len(shape.log_dir) :]
        shape.log_dir = output_dir
    configure_log(conf, shape.verbose)


def run_job(job: SweepJob, shape: Shape, sweep_dir: Path) -> JobReturn:
    """Run one job as Hydra's ``run_job`` runs ``gaitlab.cli.job`` (see the module)."""
    output_dir = Path(job.output_dir)
    failed = sweep_dir / "failed" / f"{job.key}.json"
    ret = JobReturn(
        overrides=list(job.hydra["overrides"]["task"]),
        working_dir=os.getcwd(),
        task_name=job.hydra["job"]["name"],
    )
    try:  # no link in place of the job's directory or its files
        run_guarded(
            lambda: check_no_linked_entries(
                output_dir, itself_too=True, job_name=job.hydra["job"]["name"]
            ),
            [sweep_dir],
            True,
            lambda: optimize_job_label(shape.choices, job.container),
            lambda: failed,
        )
    except Exception as exc:
        ret.return_value, ret.status = exc, JobStatus.FAILED
        return ret
    output_dir.mkdir(parents=True, exist_ok=True)
    _job_logging(shape, job.output_dir)
    subdir = job.hydra.get("output_subdir")
    if subdir is not None:
        hydra_dir = output_dir / subdir
        _save(shape.config_yaml.dump(job.container), hydra_dir / "config.yaml")
        _save(shape.hydra_yaml.dump({"hydra": job.hydra}), hydra_dir / "hydra.yaml")
        _save(to_yaml(job.hydra["overrides"]["task"]), hydra_dir / "overrides.yaml")
    try:
        ret.return_value = run_guarded(
            # The sweeper has removed the job's stale temporaries when it checked the job.
            lambda: optimize.run(_plan(job, shape, sweep_dir), output_dir, with_temporaries=()),
            [output_dir, sweep_dir],
            True,
            lambda: optimize_job_label(shape.choices, job.container),
            lambda: failed,
        )
        ret.status = JobStatus.COMPLETED
    except Exception as exc:
        ret.return_value = exc
        ret.status = JobStatus.FAILED
    _flush_loggers()
    return ret


def run_in_worker(
    job: SweepJob, shape_pickle: bytes, token: str, sweep_dir: str, cwd: str
) -> JobReturn:
    """:func:`run_job` in a joblib worker, which unpickles each shape once, in the
    launching process's working directory ``cwd`` (joblib reuses its workers across
    sweeps, which may have been launched from other directories).

    In a worker stopped by SIGINT or SIGTERM (``_loky``) the job is not started; one that
    the signal interrupts leaves its ``failed/`` record unless its result is complete (its
    guard writes it for an interruption of the task, this function for one before or after
    it). Both come back as a failed JobReturn holding the Interrupted error.
    """
    from hydra_plugins.gaitlab_sweeper import _loky

    if _loky.stopped():
        return _interrupted(job, Interrupted(_loky.stopped()))
    try:
        with _loky.job_running():
            os.chdir(cwd)
            if token not in _SHAPES:
                from hydra.core.utils import setup_globals

                setup_globals()
                _SHAPES[token] = pickle.loads(shape_pickle)
            return run_job(job, _SHAPES[token], Path(sweep_dir))
    except KeyboardInterrupt as exc:
        if not _loky.in_worker():  # joblib ran the job in the sweep's own process
            raise
        paths = SweepPaths.of(Path(sweep_dir), job.key)
        if completed_score(paths.results, job.config_hash) is None and not paths.failed.exists():
            record_failure(paths.failed, exc)
        _flush_loggers()
        _loky.exit_if_orphaned()
        return _interrupted(job, exc)


def _interrupted(job: SweepJob, exc: BaseException) -> JobReturn:
    """The failed JobReturn of a job a stop signal interrupted or kept from starting."""
    ret = JobReturn(overrides=list(job.overrides), working_dir=os.getcwd())
    ret.return_value = exc
    ret.status = JobStatus.FAILED
    return ret
