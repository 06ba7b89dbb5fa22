"""Developer sessions: ``nox -s tests``, ``nox -s lint``, ``nox -s bench``, ``nox -s fuzz``."""

from pathlib import Path

import nox

nox.options.sessions = ["tests", "lint"]


@nox.session
def tests(session: nox.Session) -> None:
    """The test suite against an installed (non-editable) gaitlab and every plug-in."""
    session.install(".[test]", *(str(p) for p in Path("plugins").iterdir() if p.is_dir()))
    session.run("pytest", *session.posargs)


@nox.session
def fuzz(session: nox.Session) -> None:
    """The command-line fuzz test with its long Hypothesis profile (a few hundred runs)."""
    session.install(".[test]")
    env = {"GAITLAB_FUZZ_PROFILE": "long", "OPENBLAS_NUM_THREADS": "1"}
    session.run("pytest", "-q", "tests/test_fuzz.py", *session.posargs, env=env)


@nox.session
def lint(session: nox.Session) -> None:
    """ruff, lint and format."""
    session.install("ruff")
    paths = ("gaitlab", "hydra_plugins", "tests", "plugins", "examples", "noxfile.py")
    session.run("ruff", "check", *paths)
    session.run("ruff", "format", "--check", *paths)


@nox.session
def bench(session: nox.Session) -> None:
    """Benchmark figures for the README (one BLAS thread, so figures are per core)."""
    session.install(".[sim,bbob,peers]", *(str(p) for p in Path("plugins").iterdir() if p.is_dir()))
    env = {"OPENBLAS_NUM_THREADS": "1", "OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1"}
    session.run("python", "-m", "gaitlab.bench", *session.posargs, env=env)
