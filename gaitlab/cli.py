"""The ``gaitlab`` command: Hydra's own CLI, with gaitlab's task as the Hydra job.

Hydra parses the command line, composes the config from gaitlab's ``conf/`` and any
``--config-dir``/``--config-path``/``hydra.searchpath``, and runs the sweeper and launcher
chosen in the config (``hydra/sweeper=gaitlab`` by default). Input is checked inside Hydra:
types by the structured configs, ranges by their ``__post_init__`` and the components'
constructors, and the whole command line by the ``gaitlab`` callback
(``gaitlab.tasks.validation``) before any directory exists. This module only turns what
reaches it into one line on stderr and an exit code:

* bad input: ``gaitlab: error: ...``, exit 2;
* a sweep with failed jobs: the count, exit 2 (bad input) or 1;
* SIGINT/SIGTERM: ``gaitlab: interrupted; k of n jobs complete, ...``, exit 130/143 (the
  signals that follow the first are ignored while the command cleans up and ends; one the
  command was started with ignored stays ignored);
* an OSError (unwritable or full disk): one line naming the path, exit 1.

``HYDRA_FULL_ERROR=1`` set by the user shows Hydra's full traceback instead. The command
line is Hydra's parser, read with argparse's ``parse_intermixed_args`` so that overrides
may stand on both sides of a flag (``gaitlab optimizer=sade -m seed=0-9``); this (and
``--version``, gaitlab's own) and one composition of the config instead of two
(``composed_once``) are all that differ from ``@hydra.main``.
"""

from __future__ import annotations

import contextlib
import io
import json
import logging
import os
import signal
import sys
from collections.abc import Callable, Iterator, Mapping
from contextlib import suppress
from pathlib import Path
from typing import Any

import hydra
from hydra import version
from hydra._internal.config_loader_impl import ConfigLoaderImpl
from hydra._internal.hydra import Hydra
from hydra._internal.utils import _run_hydra, get_args_parser
from hydra.core.hydra_config import HydraConfig
from hydra.errors import HydraException
from hydra.types import RunMode
from omegaconf import DictConfig
from omegaconf.errors import OmegaConfBaseException
from yaml import YAMLError

import gaitlab
from gaitlab.components import benchmark_name
from gaitlab.config import (
    check_config_files,
    check_search_path_entry,
    config_dir,
    register_configs,
    search_path_overrides,
)
from gaitlab.errors import (
    Interrupted,
    SweepIncomplete,
    UserError,
    interrupted_message,
    is_sweep_command,
    one_line,
)
from gaitlab.io import recording_writes, remove_written, restore_held, write_atomic
from gaitlab.layout import SweepPaths, config_job_key
from gaitlab.tasks.validation import composition_message, prepare, prepared, task_module

log = logging.getLogger("gaitlab")


def job_label(cfg: DictConfig) -> str:
    """An optimisation job's ``optimize_job_label``, else the task's name."""
    if cfg.task != "optimize" or not HydraConfig.initialized():
        return str(cfg.task)
    return optimize_job_label(HydraConfig.get().runtime.choices, cfg)


def optimize_job_label(choices: Mapping[str, Any], cfg: Mapping[str, Any]) -> str:
    """optimizer/<what it searches>/seed of the optimisation job of the config ``cfg`` (a
    node or its plain container) and Hydra's group ``choices``, as its progress lines name
    it: the generator, or a benchmark's name (``de/sphere/seed0``)."""
    searched = benchmark_name(cfg["objective"]) or choices.get("generator")
    return f"{choices.get('optimizer')}/{searched}/seed{cfg['seed']}"


def _failed_record(cfg: DictConfig) -> Path | None:
    """Where a sweep job's ``failed/<key>.json`` goes (None: not a sweep's optimize job)."""
    hydra_cfg = HydraConfig.get()
    if hydra_cfg.mode != RunMode.MULTIRUN or cfg.task != "optimize":
        return None
    key = config_job_key(cfg, dict(hydra_cfg.runtime.choices))
    return SweepPaths.of(Path(hydra_cfg.sweep.dir), key).failed


def record_failure(path: Path | None, exc: BaseException) -> None:
    """A sweep job's ``failed/<key>.json`` at ``path``, whatever phase it failed in."""
    if path is None:
        return
    error = "interrupted" if isinstance(exc, KeyboardInterrupt) else f"{type(exc).__name__}: {exc}"
    record = json.dumps({"status": "failed", "key": path.stem, "error": error})
    with suppress(OSError):  # the failure being recorded may be this very file system's
        write_atomic(path, record_writer(record))


def record_writer(text: str) -> Callable[[Path], None]:
    """A writer for ``write_atomic`` that puts ``text`` into the file."""
    return lambda tmp: tmp.write_text(text)


def job(cfg: DictConfig) -> Any:
    """The Hydra job: prepare and run the configured task in Hydra's output directory.

    Returns what the task's ``run`` returns (task=optimize: the best score, for Hydra's
    sweepers). A failure is handled by :func:`run_guarded`.
    """
    hydra_cfg = HydraConfig.get()
    out_dir = Path(hydra_cfg.runtime.output_dir)
    multirun = hydra_cfg.mode == RunMode.MULTIRUN
    return run_guarded(
        lambda: task_module(cfg).run(prepare(cfg) if multirun else prepared(cfg), out_dir),
        [out_dir, Path(hydra_cfg.sweep.dir)] if multirun else [out_dir],
        multirun,
        lambda: job_label(cfg),
        lambda: _failed_record(cfg),
    )


def run_guarded(
    body: Callable[[], Any],
    roots: list[Path],
    multirun: bool,
    label: Callable[[], str],
    failed_record: Callable[[], Path | None],
) -> Any:
    """``body()``, a job writing under the directories ``roots``; what it returns.

    A failure removes the files the job itself wrote (by record, never anything else:
    ``gaitlab.io.recording_writes``; no write of the job follows a symbolic link inside its
    directories) and, in a sweep (``multirun``), leaves the ``failed/`` record at
    ``failed_record()`` and a ``gaitlab: job failed:`` line on stderr naming the job
    (``label()``) before the error goes back to the sweeper, whose count of the failed jobs
    is the command's one ``gaitlab: error:`` line; a single run's bad input, OSError or
    MemoryError ends the command with that line.
    """
    try:
        with recording_writes(*roots) as written:
            try:
                return body()
            except BaseException:
                remove_written(written)
                raise
    except BaseException as exc:
        if _RECEIVED and not isinstance(exc, KeyboardInterrupt):
            raise Interrupted(_RECEIVED[0]) from exc  # an error of the interrupt's unwinding
        record_failure(failed_record(), exc)
        if isinstance(exc, (UserError, OSError, MemoryError)):
            if not multirun:  # one line, not Hydra's report of the job
                log.debug("gaitlab: error: %s", one_line(exc))
                _fail(f"error: {one_line(exc)}", 2 if isinstance(exc, UserError) else 1)
            line = f"gaitlab: job failed: {label()}: {one_line(exc)}"  # the sweep's error follows
            log.debug(line)  # into the job's gaitlab.log
            print(line, file=sys.stderr, flush=True)
        raise


#: The signals that interrupt a command.
STOP_SIGNALS = (signal.SIGINT, signal.SIGTERM)

#: The stop signal the running command has received, if any (cleared by ``main``).
_RECEIVED: list[int] = []


def _raise_interrupted(signum: int, frame: Any) -> None:
    """The first SIGINT or SIGTERM: raise Interrupted; the command then cleans up (a job's
    files, a sweep's workers) and ends with one line, which further signals do not break."""
    for other in STOP_SIGNALS:
        signal.signal(other, signal.SIG_IGN)
    _RECEIVED.append(signum)
    raise Interrupted(signum)


def _version() -> str:
    return f"gaitlab {gaitlab.__version__} (Hydra {hydra.__version__})"


def _interrupted(done: int | None = None, total: int | None = None) -> str:
    """``interrupted_message`` for this command (a sweep by its command line)."""
    return interrupted_message(done, total, is_sweep_command(sys.argv[1:]))


def _fail(message: str, code: int) -> None:
    if _RECEIVED and code != 128 + _RECEIVED[0]:
        # An exception raised while the interrupt unwound (a library's clean-up failing
        # half-way, as OmegaConf's node construction can) hides it: still the interrupted line.
        message, code = _interrupted(), 128 + _RECEIVED[0]
    print(f"gaitlab: {message}", file=sys.stderr, flush=True)
    raise SystemExit(code)


def main(argv: list[str] | None = None) -> None:
    """Entry point of the ``gaitlab`` console script."""
    if argv is not None:
        sys.argv = [sys.argv[0], *argv]
    if "--version" in sys.argv[1:]:
        print(_version())
        return
    for stream in (sys.stdout, sys.stderr):  # a path the terminal's encoding cannot show
        with contextlib.suppress(AttributeError, ValueError):  # (a caller's stream)
            stream.reconfigure(errors="backslashreplace")  # is escaped, not a logging error
    user_traceback = os.environ.get("HYDRA_FULL_ERROR") == "1"
    os.environ["HYDRA_FULL_ERROR"] = "1"  # let errors reach this function, which words them
    handlers = {signum: signal.getsignal(signum) for signum in STOP_SIGNALS}
    _RECEIVED.clear()
    for signum in STOP_SIGNALS:
        # A signal the command was started with ignored stays ignored, as Python leaves an
        # ignored SIGINT: a non-interactive shell starts `gaitlab ... &` so, to keep the
        # terminal's Ctrl-C, meant for the command in the foreground, from stopping it.
        if handlers[signum] is not signal.SIG_IGN:
            signal.signal(signum, _raise_interrupted)
    try:
        _main(user_traceback)
    except Exception:
        if user_traceback or not _RECEIVED:
            raise
        _fail(_interrupted(), 128 + _RECEIVED[0])  # as in _fail
    finally:
        if not user_traceback:
            os.environ.pop("HYDRA_FULL_ERROR", None)
        if argv is not None:  # a caller in this process gets its handlers back
            for signum, handler in handlers.items():
                signal.signal(signum, handler)


#: The override Hydra adds to a command without ``-m`` whose config leaves ``hydra.mode`` unset.
RUN_MODE_OVERRIDE = "hydra.mode=RUN"


@contextlib.contextmanager
def composed_once(multirun: bool) -> Iterator[None]:
    """Compose a command's config once, where Hydra composes it twice.

    Hydra first composes the whole config only to read ``hydra.mode`` (``Hydra.get_mode``),
    then composes it again to run (about 0.3 s each). With ``-m`` the mode is a multirun
    whatever the config says (a config's ``hydra.mode: RUN`` would only add a warning),
    so no config is composed for it: ``None``, as Hydra returns for a config that leaves
    the mode unset. Without ``-m`` the config is composed once in run mode, its mode
    read from it, and the run is given that config with the ``hydra.mode=RUN`` override
    applied as Hydra applies it (the mode set, the override recorded in
    ``hydra.overrides.hydra``); ``tests/test_cli_hydra.py`` checks that the saved configs
    are the same as from two compositions. Any failure of the first composition falls
    back to Hydra's own ``get_mode``, so errors are Hydra's.
    """
    get_mode, load = Hydra.get_mode, ConfigLoaderImpl.load_configuration
    stored: dict[str, Any] = {}

    def mode_of(self: Hydra, config_name: str | None, overrides: list[str]) -> Any:
        if multirun:
            return None
        try:
            cfg = load(self.config_loader, config_name, list(overrides), RunMode.RUN)
        except Exception:  # reported by the run's own composition, as with Hydra's get_mode
            return get_mode(self, config_name, overrides)
        if cfg.hydra.mode is None:
            stored.update(name=config_name, overrides=[*overrides, RUN_MODE_OVERRIDE], cfg=cfg)
        return cfg.hydra.mode

    def load_configuration(
        self: ConfigLoaderImpl,
        config_name: str | None,
        overrides: list[str],
        run_mode: RunMode,
        from_shell: bool = True,
        validate_sweep_overrides: bool = True,
    ) -> DictConfig:
        first = stored.pop("cfg", None)
        if (
            first is not None
            and run_mode == RunMode.RUN
            and (config_name, list(overrides)) == (stored["name"], stored["overrides"])
            and from_shell
            and validate_sweep_overrides
        ):
            first.hydra.mode = RunMode.RUN
            first.hydra.overrides.hydra.append(RUN_MODE_OVERRIDE)
            return first
        return load(self, config_name, overrides, run_mode, from_shell, validate_sweep_overrides)

    Hydra.get_mode, ConfigLoaderImpl.load_configuration = mode_of, load_configuration
    try:
        yield
    finally:
        Hydra.get_mode, ConfigLoaderImpl.load_configuration = get_mode, load


def _main(user_traceback: bool) -> None:
    """Run Hydra and turn whatever ends the command into one line and an exit code."""
    # A previous command in this process (gaitlab.cli.main called again) left its Hydra
    # config behind; relative paths checked before this job starts must not resolve by it.
    HydraConfig.instance().cfg = None
    swept: list[str] | None = None  # a sweep's overrides, for the composition's messages
    try:
        register_configs()
        version.setbase("1.3")
        parser = get_args_parser()
        # Intermixed: overrides may come before and after flags, as in the documented
        # ``gaitlab optimizer=sade generator=modified -m seed=0-9``.
        args = parser.parse_intermixed_args(sys.argv[1:])
        swept = list(args.overrides) if args.multirun else None
        checked: set[Path] = set()
        for directory in (args.config_dir, args.config_path):
            if directory and Path(directory).is_dir():
                check_config_files(Path(directory), checked)
        for entry in search_path_overrides(list(args.overrides)):
            check_search_path_entry(entry, checked)
        with composed_once(args.multirun):
            try:
                _run_hydra(
                    args=args,
                    args_parser=parser,
                    task_function=job,
                    config_path=str(config_dir()),
                    config_name="config",
                )
            except BaseException:
                restore_held()  # Hydra's files of a run that ended before its job began
                raise
            restore_held(put_back=False)
    except KeyboardInterrupt as exc:
        signum = exc.signum if isinstance(exc, Interrupted) else signal.SIGINT
        done = getattr(exc, "done", None)
        total = getattr(exc, "total", None)
        _fail(_interrupted(done, total), 128 + signum)
    except SweepIncomplete as exc:
        _fail(f"error: {exc}", 2 if exc.bad_input else 1)
    except (UserError, FileNotFoundError, YAMLError) as exc:
        if user_traceback:
            raise
        _fail(f"error: {one_line(exc)}", 2)
    except (HydraException, OmegaConfBaseException) as exc:
        if user_traceback:
            raise
        _fail(f"error: {composition_message(exc, swept)}", 2)
    except RecursionError:  # Hydra's defaults tree of a config that includes itself
        if user_traceback:
            raise
        _fail(
            "error: the config is nested too deeply to compose (a defaults list that includes "
            "itself, directly or through other configs?); allowed: defaults lists without cycles",
            2,
        )
    except BrokenPipeError:  # the reader of our output went away (``gaitlab ... | head``)
        os._exit(0)
    except OSError as exc:
        if user_traceback:
            raise
        if exc.errno is None and str(exc).startswith("Invalid loaded object type"):
            # OmegaConf's word for a config file that is a scalar, not a mapping
            kind = str(exc).rsplit(" ", 1)[-1]
            _fail(
                f"error: a config file holds a {kind}, not a mapping of keys; allowed: a "
                "mapping (check the files of the chosen groups and --config-dir)",
                2,
            )
        _fail(f"error: {one_line(exc)}", 1)


def run_captured(directory: Path, args: list[str]) -> tuple[int, str, str]:
    """``gaitlab ARGS`` in this process with ``directory`` as the working directory: the
    exit code, stdout and stderr (for the tests and the docs' generated tables)."""
    out, err = io.StringIO(), io.StringIO()
    cwd = Path.cwd()
    os.chdir(directory)
    code = 0
    try:
        with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
            main(list(args))
    except SystemExit as exc:
        code = exc.code if isinstance(exc.code, int) else 1
    finally:
        os.chdir(cwd)
    return code, out.getvalue(), err.getvalue()


if __name__ == "__main__":
    main()
