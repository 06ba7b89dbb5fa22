"""Shared fixtures: the paper's robot, its published gait vectors and a CLI runner."""

from __future__ import annotations

import logging
import os
import signal
import subprocess
import sys
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest
from hydra.utils import instantiate
from omegaconf import OmegaConf

from gaitlab import cli
from gaitlab.generators import ModifiedCPG, OriginalGAOFSF
from gaitlab.robot import PlanarBiped

ROOT = Path(__file__).resolve().parents[1]
ROBOT_CONF = ROOT / "conf" / "robot"

# The environment of a user's shell: no full Hydra tracebacks, figures without a display.
os.environ.pop("HYDRA_FULL_ERROR", None)
os.environ.setdefault("MPLBACKEND", "Agg")
# SIGINT handled as a terminal's Ctrl-C is (Python's KeyboardInterrupt, and the default in
# the commands the tests start), also when the suite itself was started with SIGINT ignored,
# as a non-interactive shell starts a command with `&`: the interruption tests send it.
if signal.getsignal(signal.SIGINT) is signal.SIG_IGN:
    signal.signal(signal.SIGINT, signal.default_int_handler)


@pytest.fixture(autouse=True)
def _no_log_handler_left_on_a_closed_stream():
    """After each test, the logging handlers on streams it closed are gone: a command run in
    the test's process (Hydra configures logging) leaves handlers on the test's captured
    stderr, and a later command's log line would print a logging error there."""
    yield
    loggers = [logging.getLogger(), *logging.Logger.manager.loggerDict.values()]
    for logger in (lg for lg in loggers if isinstance(lg, logging.Logger)):
        for handler in list(logger.handlers):
            if getattr(getattr(handler, "stream", None), "closed", False):
                logger.removeHandler(handler)


#: Tests that compile numba code from an empty cache (the kernel, the optimisers' compiled
#: steps) share one pytest-xdist worker (``--dist loadgroup``), so that each function is
#: compiled once, not once per worker.
COMPILES = pytest.mark.xdist_group("numba")


def load_robot_yaml(name: str) -> PlanarBiped:
    """A robot straight from its YAML file (no Hydra defaults list)."""
    return instantiate(OmegaConf.load(ROBOT_CONF / f"{name}.yaml"), _convert_="all")


@pytest.fixture(scope="session")
def robot() -> PlanarBiped:
    """The modified Kondo KHR-3HV of Section 2, from conf/robot/kondo_khr3hv.yaml."""
    return load_robot_yaml("kondo_khr3hv")


@pytest.fixture(scope="session")
def paper_modified() -> np.ndarray:
    """Section 6.1's searched vector for the modified CPG (eq. 25 order)."""
    return np.array(ModifiedCPG.paper_params, dtype=float)


@pytest.fixture(scope="session")
def paper_original() -> np.ndarray:
    """Section 6.5's searched vector for the original GAOFSF (eq. 25 order)."""
    return np.array(OriginalGAOFSF.paper_params, dtype=float)


def _run_cli(
    tmp_path: Path, *args: str, timeout: float = 120.0, in_process: bool = True
) -> subprocess.CompletedProcess:
    """``gaitlab ARGS`` with ``tmp_path`` as the working directory: in this process
    (``gaitlab.cli.run_captured``), or as ``python -m gaitlab.cli ARGS`` with
    ``in_process=False`` where a process of its own is the point (signals, what a fresh
    process imports, the installed entry points)."""
    if in_process:
        code, out, err = cli.run_captured(tmp_path, list(args))
        return subprocess.CompletedProcess(list(args), code, out, err)
    env = dict(os.environ)
    env.pop("HYDRA_FULL_ERROR", None)  # a full traceback would be the user's explicit choice
    env.setdefault("MPLBACKEND", "Agg")
    return subprocess.run(
        [sys.executable, "-m", "gaitlab.cli", *args],
        cwd=tmp_path,
        env=env,
        capture_output=True,
        text=True,
        timeout=timeout,
        check=False,
    )


def one_error_line(proc: subprocess.CompletedProcess) -> str:
    """The single stderr line of a command refused as bad input: exit 2, no traceback in
    its output, one ``gaitlab: error:`` line."""
    assert proc.returncode == 2, (proc.returncode, proc.stderr[-2000:])
    assert "Traceback" not in proc.stdout + proc.stderr
    lines = [line for line in proc.stderr.splitlines() if line.strip()]
    assert len(lines) == 1, proc.stderr
    assert lines[0].startswith("gaitlab: error: "), lines[0]
    return lines[0]


@pytest.fixture(scope="session")
def run_cli() -> Callable[..., subprocess.CompletedProcess]:
    """``run_cli(tmp_path, *args) -> CompletedProcess`` (stdout/stderr captured as text)."""
    return _run_cli
