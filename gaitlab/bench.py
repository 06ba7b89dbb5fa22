"""The benchmarks of the docs' Benchmarks page: ``nox -s bench``, ``python -m gaitlab.bench``.

Prints (1) objective evaluations per second at two sampling periods, the compiled kernel
beside the numpy path (batched, and one candidate at a time); (2) the search time of a
paper-scale SaDE run with each and the optimiser's own share of a generation; (3) the
60-job ablation grid through the CLI with the joblib launcher and
its table, beside scipy.optimize.differential_evolution at the same budget; (4) the
step_lengths task against one optimisation run; (5) task=analyze on the grid; with
``--fine-grid N`` the 60-job grid at dt = 0.001 s, best of N; and, with ``--physics`` alone or
as part of the full run, (6) the torque-limited and the walkable objective against the
paper's (``--continuous-time`` alone: the walkable one into docs/generated), (7) a 5-cycle
MuJoCo playback against real time on one core and (8) the 48-variant robustness grid of both
published gaits on 2 processes; and (9) the start-up of a 100-seed sweep and how soon a
bad value in it is reported. ``--sweeps`` alone: (10) what a sweep costs besides its
searches, CPU per job on the basic and joblib launchers, the first job of a 1,000-seed
sweep, joblib's wall time against the basic launcher's, a re-run of a complete sweep, and
the first compiled run (numba) against the second.
Run with one BLAS thread (the nox session sets it) so that figures are per core.

Optimiser sections, each behind its own flag: ``--overhead`` (every registered optimiser's
own time per generation of a 30 x 200 run at dt = 0.001 s on the kernel, with its compiled
and with its numpy steps), ``--optimizer-grid`` (every optimiser at the paper's budget,
seeds 0-9, through the CLI and task=analyze, scipy's differential_evolution beside them, and
the winner again at dt = 0.001 s), ``--published-budget`` (L-SHADE's and jSO's defaults at
100,000 evaluations on five standard functions at D = 10, into docs/generated),
``--functions`` (L-SHADE against pygmo's de1220 on the six at D = 10 and 30 with 10,000 D
evaluations), ``--peers`` (gaitlab's
``PEER_CONFIGURATIONS`` against the peer libraries of ``gaitlab.peers`` at the paper's
budget, into docs/generated/peers.md) and ``--bbob`` (BBOB f1-f24 at D = 10, 100,000
evaluations, seeds 0-4: jSO and L-SHADE against pycma with IPOP restarts, the cma plug-in's
``cma_ipop``, into docs/generated). ``--simulation``: the MuJoCo playback and
objective=mujoco's batched rollouts, into docs/generated. pygmo, pymoo and the other peer
libraries come from the ``peers`` extra and are imported only by the sections that use them.
"""

from __future__ import annotations

import argparse
import compileall
import os
import resource
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable
from contextlib import suppress
from importlib import metadata
from importlib.util import find_spec
from pathlib import Path

import numpy as np
import pandas as pd
from scipy import stats
from scipy.optimize import differential_evolution

import gaitlab
from gaitlab.benchmarks import BBOB, FUNCTIONS, StandardFunction
from gaitlab.best_known import BEST_KNOWN
from gaitlab.components import load_robot
from gaitlab.doctables import GENERATED
from gaitlab.generators import ModifiedCPG, OriginalGAOFSF
from gaitlab.layout import job_key
from gaitlab.objective import PaperObjective
from gaitlab.optim import LSHADE, Incumbents, SaDE
from gaitlab.peers import BUDGET, PEERS, STARTS, STEP, block_tables, run_peer
from gaitlab.records import PARAM_COLUMNS
from gaitlab.registry import optimizers
from gaitlab.sim.results import load_simulations
from gaitlab.torque import TorqueLimitedObjective
from gaitlab.walkable import WalkableObjective


def robot():
    """The KHR-3HV from its YAML."""
    return load_robot()


def rate(fn, repeats: int = 5, min_time: float = 0.4) -> float:
    """Calls per second of ``fn``: the best of ``repeats`` runs of at least ``min_time`` s.

    The best run, as ``timeit`` advises, since other load on a shared machine only slows
    a run down; the spread over the runs is printed by ``bench_objective``.
    """
    return max(_rates(fn, repeats, min_time))


def _rates(fn, repeats: int, min_time: float, clock=time.perf_counter) -> list[float]:
    fn()
    rates = []
    for _ in range(repeats):
        calls, start = 0, clock()
        while (elapsed := clock() - start) < min_time:
            fn()
            calls += 1
        rates.append(calls / elapsed)
    return rates


def bench_objective(cpu_time: bool = False) -> None:
    """Evaluations per second for a population of 30: the compiled kernel beside numpy.

    The two paths are timed alternately (kernel, numpy, kernel, ...) so that both see the
    same load on a shared machine; the ratio is of the best runs. ``cpu_time`` counts the
    process's CPU time instead of wall time (time spent waiting for a core left out).
    """
    clock = time.process_time if cpu_time else time.perf_counter
    rng = np.random.default_rng(0)
    X = rng.uniform(-0.5, 0.5, (30, 11))
    print("## objective: evaluations/s, population of 30, modified generator, one thread")
    what = "CPU" if cpu_time else "wall"
    print(f"(best of 5 runs of 0.4 s {what} time, the paths alternately; the range over the runs)")
    print("| dt (s) | compiled kernel (numba) | numpy, batched | ratio | numpy, one at a time |")
    print("|---|---|---|---|---|")
    for dt in (0.001, 0.01):
        kernel = PaperObjective(robot(), ModifiedCPG(), dt=dt, backend="numba")
        numpy = PaperObjective(robot(), ModifiedCPG(), dt=dt, backend="numpy")
        rates: dict[str, list[float]] = {"kernel": [], "numpy": [], "looped": []}
        calls = {
            "kernel": lambda kernel=kernel: kernel(X),
            "numpy": lambda numpy=numpy: numpy(X),
            "looped": lambda numpy=numpy: [numpy(x[None]) for x in X],
        }
        for _ in range(5):
            for name, fn in calls.items():
                rates[name] += [30 * r for r in _rates(fn, 1, 0.4, clock)]

        def cell(name: str, rates: dict = rates) -> str:
            runs = rates[name]
            return f"{max(runs):,.0f} [{min(runs):,.0f}-{max(runs):,.0f}]"

        ratio = max(rates["kernel"]) / max(rates["numpy"])
        print(f"| {dt} | {cell('kernel')} | {cell('numpy')} | {ratio:.1f} | {cell('looped')} |")


def bench_sade() -> None:
    """A paper-scale SaDE run (30 x 200) and the optimiser's own time per generation.

    A 10-generation run on each backend's objective comes before the clock starts, so the
    run's time is the search alone (compilation, on a first run, is left out: the
    ``--sweeps`` section measures it); the own time is ``own_time``'s, best of three runs.
    """
    print("\n## SaDE, 30 x 200 on the modified generator")
    print(
        "| dt (s) | objective | search time of the run (s) | evaluation per generation (ms) "
        "| optimiser per generation (ms) | optimiser share |"
    )
    print("|---|---|---|---|---|---|")
    for dt in (0.01, 0.001):
        for backend in ("numba", "numpy"):
            objective = PaperObjective(robot(), ModifiedCPG(), dt=dt, backend=backend)
            # a short run first: the kernel and the optimiser's compiled steps are loaded
            # (or compiled, on a first run) before the clock starts, so they are ready
            warm_up = SaDE(generations=10)
            warm_up.compiled = backend == "numba" or None
            warm_up.minimize(objective.evaluate, objective.lower, objective.upper, seed=1)
            start = time.perf_counter()
            SaDE().minimize(objective.evaluate, objective.lower, objective.upper, seed=0)
            wall = time.perf_counter() - start
            opt_ms, eval_ms = min(own_time("sade", objective, None) for _ in range(3))
            share = opt_ms / (opt_ms + eval_ms)
            print(f"| {dt} | {backend} | {wall:.2f} | {eval_ms:.2f} | {opt_ms:.3f} | {share:.1%} |")


def scipy_baseline(generator: str, seeds: range) -> pd.DataFrame:
    """scipy's differential_evolution at the paper's budget (30 x 200), vectorised."""
    rows = []
    gen = {"modified": ModifiedCPG, "original": OriginalGAOFSF}[generator]()
    objective = PaperObjective(robot(), gen, dt=0.01)
    bounds = list(zip(objective.lower, objective.upper, strict=True))
    for seed in seeds:
        init = np.random.default_rng(seed).uniform(-1, 1, (30, 11))
        start = time.perf_counter()
        result = differential_evolution(
            lambda x: objective(np.atleast_2d(x.T)),
            bounds,
            maxiter=200,
            init=init,
            polish=False,
            seed=seed,
            vectorized=True,
            updating="deferred",
            tol=0,
        )
        terms = objective.evaluate(result.x[None])
        rows.append(
            {
                "optimizer": "scipy_de",
                "generator": generator,
                "seed": seed,
                "score": float(terms["score"][0]),
                "f1": float(terms["f1"][0]),
                "f2": float(terms["f2"][0]),
                "feasible": bool(terms["feasible"][0]),
                "evaluations": int(result.nfev),
                "wall_s": time.perf_counter() - start,
            }
        )
    return pd.DataFrame(rows)


def ablation_table(results: pd.DataFrame) -> str:
    """Feasible count, median and IQR of the best score, median f1 and f2 per group."""
    lines = [
        "| optimizer | generator | feasible | median score | IQR | median f1 | median f2 |",
        "|---|---|---|---|---|---|---|",
    ]
    for (opt, gen), g in results.groupby(["optimizer", "generator"]):
        q1, q3 = g.score.quantile([0.25, 0.75])
        lines.append(
            f"| {opt} | {gen} | {int(g.feasible.sum())}/{len(g)} | {g.score.median():.1f} "
            f"| {q3 - q1:.1f} | {g.f1.median():.4f} | {g.f2.median():.4f} |"
        )
    return "\n".join(lines)


def gaitlab_cli(*args: str, cwd: Path) -> float:
    """Run the gaitlab CLI; return its wall time."""
    return gaitlab_usage(*args, cwd=cwd)[0]


def compile_bytecode() -> None:
    """Write the bytecode of gaitlab and its sweeper where it is missing or stale, as an
    install does (pip compiles a wheel's modules). An editable checkout with
    PYTHONDONTWRITEBYTECODE set would otherwise compile every changed module again in each
    command that the bench times."""
    sweeper = find_spec("hydra_plugins.gaitlab_sweeper")
    packages = [Path(gaitlab.__file__).parent]
    if sweeper is not None and sweeper.submodule_search_locations:
        packages += [Path(p) for p in sweeper.submodule_search_locations]
    for package in packages:
        with suppress(OSError):  # a read-only installation has its bytecode already
            compileall.compile_dir(package, quiet=1)


def gaitlab_usage(*args: str, cwd: Path, env: dict[str, str] | None = None) -> tuple[float, float]:
    """Run the gaitlab CLI; return its wall time and its CPU time (user + system, with
    its worker processes')."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    start = time.perf_counter()
    subprocess.run(
        [sys.executable, "-m", "gaitlab.cli", *args],
        cwd=cwd,
        check=True,
        stdout=subprocess.DEVNULL,
        env=env,
    )
    wall = time.perf_counter() - start
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    return wall, after.ru_utime - before.ru_utime + after.ru_stime - before.ru_stime


def bench_grid(work: Path) -> Path:
    """The 3 x 2 x 10 grid with the joblib launcher, its table and the scipy baseline."""
    sweep = work / "grid"
    wall = gaitlab_cli(
        "-m",
        "optimizer=sade,de,jde",
        "generator=original,modified",
        "seed=0-9",
        "hydra/launcher=joblib",
        "progress=false",
        f"hydra.sweep.dir={sweep}",
        cwd=work,
    )
    print(
        f"\n## ablation grid: 60 jobs (30 x 200 each), joblib launcher, {os.cpu_count()} "
        f"cores: {wall:.1f} s"
    )
    results = pd.read_parquet(sweep / "results")
    baseline = pd.concat([scipy_baseline(g, range(10)) for g in ("original", "modified")])
    print(ablation_table(pd.concat([results, baseline], ignore_index=True)))
    return sweep


def bench_fine_grid(work: Path, repeats: int) -> None:
    """The 60-job grid at dt = 0.001 s (compiled kernel), joblib launcher: best of ``repeats``."""
    walls = []
    for k in range(repeats):
        walls.append(
            gaitlab_cli(
                "-m",
                "optimizer=sade,de,jde",
                "generator=original,modified",
                "seed=0-9",
                "dt=0.001",
                "hydra/launcher=joblib",
                "progress=false",
                f"hydra.sweep.dir={work / f'fine-grid-{k}'}",
                cwd=work,
            )
        )
    runs = ", ".join(f"{w:.1f}" for w in walls)
    print(
        f"\n## 60-job grid at dt = 0.001 s, joblib launcher, {os.cpu_count()} cores: "
        f"best {min(walls):.1f} s of {repeats} ({runs} s)"
    )


def bench_step_lengths(work: Path) -> None:
    """task=step_lengths at the paper's budget against one paper-scale optimisation."""
    one = gaitlab_cli("progress=false", cwd=work)
    lengths = gaitlab_cli("task=step_lengths", cwd=work)
    print(
        f"\n## step_lengths (4 R searches, 30 x 200 each): {lengths:.1f} s; one optimisation "
        f"run: {one:.1f} s (whole CLI process each); ratio {lengths / one:.1f}"
    )


def bench_analyze(work: Path, sweep: Path) -> None:
    """task=analyze on the 60-job grid."""
    wall = gaitlab_cli("task=analyze", f"analyze.sweeps=[{sweep}]", cwd=work)
    print(f"\n## analyze on the 60-job grid: {wall:.1f} s (whole CLI process)")


def first_job_after(work: Path, seeds: int, name: str) -> float:
    """Wall time from the start of a ``seed=0-<seeds - 1>`` sweep to its first job's first
    line (the sweep is then killed)."""
    start = time.perf_counter()
    command = [
        sys.executable,
        "-m",
        "gaitlab.cli",
        "-m",
        f"seed=0-{seeds - 1}",
        "progress=false",
        "optimizer.generations=2",
        f"hydra.sweep.dir={work / name}",
    ]
    proc = subprocess.Popen(command, cwd=work, stdout=subprocess.PIPE, text=True)
    elapsed = float("nan")
    for line in proc.stdout:
        if " on modified " in line:  # the first job's first line
            elapsed = time.perf_counter() - start
            break
    proc.kill()
    proc.wait()
    return elapsed


def bench_sweep_startup(work: Path, repeats: int = 3) -> None:
    """A 100-seed sweep: time to its first job's first line, and to the one-line error for a
    bad last seed (whole CLI processes, best and worst of ``repeats``)."""
    first, bad = [], []
    seeds = ",".join(str(k) for k in range(99)) + ",-1"
    for k in range(repeats):
        first.append(first_job_after(work, 100, f"startup{k}"))
        start = time.perf_counter()
        subprocess.run(
            [sys.executable, "-m", "gaitlab.cli", "-m", f"seed={seeds}"],
            cwd=work,
            capture_output=True,
            check=False,
        )
        bad.append(time.perf_counter() - start)
    print(
        f"\n## 100-seed sweep: first job after {min(first):.2f} s [{max(first):.2f}], a bad "
        f"last seed reported after {min(bad):.2f} s [{max(bad):.2f}] (target 2 s)"
    )


def _load() -> str:
    return "load average {:.1f} {:.1f} {:.1f}".format(*os.getloadavg())


#: The launchers of the sweep figures, by name: their overrides.
SWEEP_LAUNCHERS = {
    "basic": (),
    "joblib": ("hydra/launcher=joblib", f"hydra.launcher.n_jobs={os.cpu_count()}"),
}
#: Measurements of the short rows of ``--sweeps`` (the first job's start, a re-run), whose
#: single figures move by a fifth between runs on a shared machine; and of the first
#: compiled run (about 10 s each).
REPEATS = 5
COMPILE_REPEATS = 3
#: Interleaved basic and joblib runs of the 100 paper-budget jobs (about 45 s a pair).
PAIRS = 3


def bench_sweeps(work: Path) -> Path:
    """What a sweep costs besides its searches, whole CLI processes (CPU: user + system of
    the process and its workers; each line with the machine's load average):

    * CPU per job of ``-m seed=0-499 optimizer.generations=5`` on each launcher, and the part
      of it that is not the jobs' searches (the same 500 searches timed in this process);
    * the wall time to the first job of a 1,000-seed sweep (median of ``REPEATS`` sweeps);
    * joblib's wall time over the basic launcher's for 100 jobs of the paper's budget
      (median of ``PAIRS`` interleaved pairs);
    * a re-run of a complete 60-job sweep of the paper's budget against its first run
      (median of ``REPEATS`` re-runs);
    * the first ``gaitlab dt=0.001`` with an empty numba cache against the second run
      (median of ``COMPILE_REPEATS`` caches).

    Each row is printed as it is measured; the table goes into ``docs/generated/sweeps.md``
    (run in the checkout), headed by the command that wrote it.
    """
    print("\n## sweeps: per-job cost, parallel dispatch, resume, first compiled run")
    compile_bytecode()
    rows = ["| measure | figure | target | conditions |", "|---|---|---|---|"]
    print(*rows, sep="\n")

    def row(text: str) -> None:
        rows.append(text)
        print(text, flush=True)

    tiny = ("optimizer.generations=5", "progress=false")
    objective = PaperObjective(robot(), ModifiedCPG(), dt=0.01)
    searches = time.process_time()
    for seed in range(500):  # the jobs' own work: their searches, in one process
        SaDE(generations=5).minimize(
            objective.evaluate, objective.lower, objective.upper, seed=seed
        )
    searches = time.process_time() - searches
    for name, launcher in SWEEP_LAUNCHERS.items():
        sweep = work / f"tiny-{name}"
        wall, cpu = gaitlab_usage(
            "-m", "seed=0-499", *tiny, *launcher, f"hydra.sweep.dir={sweep}", cwd=work
        )
        row(
            f"| CPU per job, 500 jobs of 30 x 5, {name} | {cpu / 500:.3f} s "
            f"({(cpu - searches) / 500:.3f} s besides the searches' {searches / 500:.3f} s) | "
            f"<= 0.05 s | {wall:.1f} s wall, {_load()} |"
        )
    starts = [first_job_after(work, 1000, f"start-1000-{k}") for k in range(REPEATS)]
    row(
        f"| first job of a 1,000-seed sweep starts (median of {REPEATS} [range]) | "
        f"{np.median(starts):.2f} s wall [{min(starts):.2f}-{max(starts):.2f}] | <= 2 s | "
        f"{_load()} |"
    )
    walls: dict[str, list[float]] = {name: [] for name in SWEEP_LAUNCHERS}
    for k in range(PAIRS):  # interleaved, so that a change of the machine's load hits both
        for name, launcher in SWEEP_LAUNCHERS.items():
            wall, cpu = gaitlab_usage(
                "-m",
                "seed=0-99",
                "progress=false",
                *launcher,
                f"hydra.sweep.dir={work / f'paper-{name}-{k}'}",
                cwd=work,
            )
            walls[name].append(wall)
            row(
                f"| 100 jobs of 30 x 200, {name} (pair {k + 1} of {PAIRS}) | {wall:.1f} s wall, "
                f"{cpu:.1f} s CPU | | {_load()} |"
            )
    ratios = np.array(walls["joblib"]) / np.array(walls["basic"])
    row(
        f"| joblib / basic wall time, 100 jobs of 30 x 200, {os.cpu_count()} cores (median of "
        f"{PAIRS} pairs [range]) | {np.median(ratios):.2f} [{ratios.min():.2f}-"
        f"{ratios.max():.2f}] | <= 0.6 | {_load()} |"
    )
    resume = ("-m", "seed=0-59", "progress=false", f"hydra.sweep.dir={work / 'resume'}")
    first = gaitlab_usage(*resume, cwd=work)
    again = np.array([gaitlab_usage(*resume, cwd=work) for _ in range(REPEATS)])  # (wall, CPU)
    cpu_share = again[:, 1] / first[1]
    row(
        f"| re-run of a complete 60-job sweep (30 x 200) / its first run (median of "
        f"{REPEATS} re-runs [range]) | {np.median(cpu_share):.1%} CPU [{cpu_share.min():.1%}-"
        f"{cpu_share.max():.1%}] ({np.median(again[:, 1]):.2f} of {first[1]:.1f} s), "
        f"{np.median(again[:, 0]) / first[0]:.1%} wall | <= 5 % | {_load()} |"
    )
    extra, pairs = [], []
    for k in range(COMPILE_REPEATS):
        env = {**os.environ, "NUMBA_CACHE_DIR": str(work / f"numba-cache-{k}")}  # empty
        fine = ("dt=0.001", "progress=false", f"hydra.run.dir={work / f'fine-{k}'}")
        compiling = gaitlab_usage(*fine, cwd=work, env=env)[1]
        cached = gaitlab_usage(*fine, cwd=work, env=env)[1]
        extra.append(compiling - cached)
        pairs.append(f"{compiling:.1f} against {cached:.1f} s")
    row(
        f"| first `gaitlab dt=0.001` (empty numba cache) - the second (median of "
        f"{COMPILE_REPEATS} [range]) | {np.median(extra):.1f} s CPU [{min(extra):.1f}-"
        f"{max(extra):.1f}] ({'; '.join(pairs)}) | <= 5 s | {_load()} |"
    )
    return write_generated(
        "sweeps", f"{ONE_THREAD} python -m gaitlab.bench --sweeps", "\n".join(rows)
    )


#: The launchers of ``--launchers`` beyond the basic one: Hydra's submitit plugin (local
#: processes, handed 2 jobs a core at a time: submitit's local executor starts every job it
#: is given at once) and its Ray plugin (a local cluster), each where installed.
SCALE_LAUNCHERS = {
    "submitit_local": (
        "hydra_plugins.hydra_submitit_launcher",
        ("hydra/launcher=submitit_local", "hydra.launcher.timeout_min=60"),
    ),
    "ray": ("hydra_plugins.hydra_ray_launcher", ("hydra/launcher=ray",)),
}


def _machine_cpu() -> float:
    """CPU seconds the whole machine has spent (user, nice, system, interrupts), from
    /proc/stat: what a launcher's processes spend, daemons and orphans included, while the
    machine does nothing else."""
    with open("/proc/stat", encoding="ascii") as stat:
        fields = stat.readline().split()[1:8]
    user, nice, system, _idle, _iowait, irq, softirq = map(int, fields)
    return (user + nice + system + irq + softirq) / os.sysconf("SC_CLK_TCK")


def bench_launchers(work: Path, jobs: int = 1000) -> Path:
    """``gaitlab -m seed=0-<jobs - 1>`` at the paper's budget through the basic launcher,
    submitit_local and Ray (``SCALE_LAUNCHERS``, where installed): wall time and the
    machine's CPU per job, and whether every job's score and gait equal the basic
    launcher's to the last bit. Into ``docs/generated/launchers.md`` (run in the checkout)."""
    seeds = f"seed=0-{jobs - 1}"
    rows = [
        f"{jobs} jobs (seeds 0-{jobs - 1}, SaDE 30 x 200 on the modified generator) on "
        f"{os.cpu_count()} cores; CPU is the whole machine's (from /proc/stat), which ran "
        "nothing else.",
        "",
        "| launcher | wall (s) | CPU per job (s) | results | conditions |",
        "|---|---|---|---|---|",
    ]
    print(*rows, sep="\n")
    launchers = {"basic": ()}
    for name, (module, overrides) in SCALE_LAUNCHERS.items():
        if find_spec(module.rsplit(".", 1)[0]) and find_spec(module):
            launchers[name] = overrides
        else:
            print(f"({name}: {module} is not installed)")
    cores = os.cpu_count() or 1
    reference = None
    for name, overrides in launchers.items():
        sweep = work / name
        batch = (f"hydra.sweeper.max_batch_size={2 * cores}",) if name == "submitit_local" else ()
        cpu = _machine_cpu()
        wall, _ = gaitlab_usage(
            "-m", seeds, "progress=false", *overrides, *batch, f"hydra.sweep.dir={sweep}",
            cwd=work,
        )  # fmt: skip
        cpu = _machine_cpu() - cpu
        table = pd.read_parquet(sweep / "results.parquet")
        table = table.sort_values("seed").reset_index(drop=True)
        found = table[["seed", "score", "feasible", *PARAM_COLUMNS]]
        if reference is None:
            reference, same = found, f"{len(found)} jobs"
        else:
            same = "bit-identical to basic" if found.equals(reference) else "DIFFER from basic"
        rows.append(f"| {name} | {wall:.0f} | {cpu / jobs:.3f} | {same} | {_load()} |")
        print(rows[-1], flush=True)
    command = f"{ONE_THREAD} python -m gaitlab.bench --launchers {jobs}"
    return write_generated("launchers", command, "\n".join(rows) + "\n")


def write_generated(name: str, command: str, body: str) -> Path:
    """``body`` into ``docs/generated/<name>.md`` (run in the checkout), headed by the
    command that wrote it."""
    target = GENERATED / f"{name}.md"
    target.write_text(f"`{command}`\n\n{body.strip()}\n")
    print(f"wrote {target}")
    return target


#: The environment every generated benchmark page is measured in (one BLAS thread).
ONE_THREAD = "OMP_NUM_THREADS=1 OPENBLAS_NUM_THREADS=1"


def _min_call_time(fns, rounds: int = 15, calls: int = 10) -> list[float]:
    """The shortest mean CPU time (s) of a call of each function over ``rounds`` interleaved
    rounds of ``calls`` calls: CPU time and the minimum are robust to other load on a shared
    machine."""
    best = [float("inf")] * len(fns)
    for fn in fns:
        fn()
    for _ in range(rounds):
        for k, fn in enumerate(fns):
            start = time.process_time()
            for _ in range(calls):
                fn()
            best[k] = min(best[k], (time.process_time() - start) / calls)
    return best


def bench_against_paper(name: str, variant: type, repeats: int = 7) -> str:
    """Evaluation time of objective=``name`` (class ``variant``) against objective=paper,
    population of 30, interleaved; prints the table and returns it (Markdown).

    Each of ``repeats`` measurements is the shortest CPU time of 15 interleaved rounds of
    10 calls of each; on a shared machine the ratio still moves from one measurement to
    the next, so the median is printed with the range.
    """
    X = np.random.default_rng(0).uniform(-0.5, 0.5, (30, 11))
    lines = [
        f"(median [range] of {repeats} measurements, each the shortest CPU time of 15 "
        f"interleaved rounds of 10 calls; objective=paper runs none of {name}'s code; "
        f"{_load()})",
        "",
        f"| dt (s) | objective path | paper (ms) | {name} (ms) | added time |",
        "|---|---|---|---|---|",
    ]
    print(f"\n## objective={name} against the paper's, population of 30")
    print(*lines[:1], *lines[2:], sep="\n")
    for dt in (0.001, 0.01):
        paper = PaperObjective(robot(), ModifiedCPG(), dt=dt)
        other = variant(robot(), ModifiedCPG(), dt=dt)
        path = "kernel" if paper._uses_kernel() else "numpy"
        times = np.array(
            [_min_call_time([lambda p=paper: p(X), lambda o=other: o(X)]) for _ in range(repeats)]
        )
        added = times[:, 1] / times[:, 0] - 1
        a, b = np.median(times, axis=0)
        lines.append(
            f"| {dt} | {path} | {a * 1e3:.2f} | {b * 1e3:.2f} | {np.median(added):.1%} "
            f"[{added.min():.1%}-{added.max():.1%}] |"
        )
        print(lines[-1])
    return "\n".join(lines) + "\n"


def bench_torque_objective(repeats: int = 7) -> None:
    """objective=paper_torque against objective=paper (``bench_against_paper``)."""
    bench_against_paper("paper_torque", TorqueLimitedObjective, repeats)


def bench_walkable_objective(repeats: int = 7) -> str:
    """objective=walkable (the continuous-time checks and the clearance) against
    objective=paper (``bench_against_paper``); returns the table."""
    return bench_against_paper("walkable", WalkableObjective, repeats)


def write_continuous_time(repeats: int = 7) -> Path:
    """``bench_walkable_objective`` into ``docs/generated/continuous_time.md`` (run in
    the checkout), headed by the command that wrote it."""
    table = bench_walkable_objective(repeats)
    command = f"{ONE_THREAD} python -m gaitlab.bench --continuous-time"
    return write_generated("continuous_time", command, table)


def bench_simulation() -> str:
    """A 5-cycle MuJoCo playback of the paper's modified gait at 0.25 ms, one core, alone
    and as task=simulate's default ensemble; returns the table."""
    from gaitlab.sim.playback import SimSettings, simulate, steady_reference

    gen = ModifiedCPG()
    reference = steady_reference(robot(), gen, np.array(gen.paper_params), None, 5, 0.00025)
    sim_time = float(reference.t[-1])
    print(f"\n## MuJoCo playback: 5 cycles ({sim_time:g} s) at 0.25 ms, one core")
    lines = ["| measure | figure | target |", "|---|---|---|"]
    print(*lines, sep="\n")
    for ensemble in (1, SimSettings().ensemble):
        settings = SimSettings(ensemble=ensemble)
        cpus = []
        for _ in range(3):
            cpu = time.process_time()
            simulate(robot(), reference, settings)
            cpus.append(time.process_time() - cpu)
        what = "one playback" if ensemble == 1 else f"the default ensemble of {ensemble}"
        lines.append(
            f"| 5-cycle playback ({sim_time:g} s simulated), {what} | {min(cpus):.2f} s CPU "
            f"(best of 3; slowest {max(cpus):.2f} s) | {'' if ensemble == 1 else '<= 3 s'} |"
        )
        print(lines[-1], flush=True)
    return "\n".join(lines) + f"\n\n({_load()})"


def bench_mujoco_objective(search: bool = False) -> str:
    """objective=mujoco: the population's playbacks batched through mujoco.rollout (the
    rollouts' cost a simulated step) and the timestep's accuracy; with ``search`` a whole
    30 x 200 CMA-ES search through the CLI at the objective's defaults, and the two-stage
    search; returns the tables (and the searches' lines)."""
    from gaitlab.sim.objective import MujocoObjective

    lines: list[str] = []

    def show(*texts: str) -> None:
        lines.extend(texts)
        print(*texts, sep="\n", flush=True)

    gen = ModifiedCPG()
    paper = np.array(gen.paper_params)
    rng = np.random.default_rng(0)
    population = paper + 0.01 * rng.standard_normal((30, 11))
    show(
        "\n## objective=mujoco: 30 walking candidates, 2 cycles at 0.5 ms\n",
        "| threads | wall per population (s) | CPU (s) | us per simulated step (CPU) |",
        "|---|---|---|---|",
    )
    for threads in (1, 2):
        objective = MujocoObjective(robot(), gen, threads=threads)
        objective.evaluate(population[:1])  # builds the model
        walls, cpus = [], []
        for _ in range(3):
            start, cpu = time.perf_counter(), time.process_time()
            terms = objective.evaluate(population)
            walls.append(time.perf_counter() - start)
            cpus.append(time.process_time() - cpu)
        steps = 30 * objective.cycles * gen.period / objective.settings.timestep
        walked = int(terms["walked"].sum())
        show(
            f"| {threads} | {min(walls):.2f} | {min(cpus):.2f} | "
            f"{1e6 * min(cpus) / steps:.1f} ({walked}/30 walked) |"
        )
    show(
        "\n## The timestep's accuracy: 10 gaits near the paper's, 5 cycles, against 0.25 ms\n",
        "| timestep (ms) | distance difference median (mm) | max (mm) | falls | walked |",
        "|---|---|---|---|---|",
    )
    from gaitlab.sim.playback import SimSettings, simulate_many, steady_reference

    gaits = population[:10]
    distances = {}
    for timestep in (0.00025, 0.0005, 0.001, 0.002):
        references = [steady_reference(robot(), gen, x, None, 5, timestep) for x in gaits]
        settings = SimSettings(timestep=timestep, save_every=max(0.001, timestep))
        rows = [r.summary for r in simulate_many(robot(), references, settings, 2)]
        distances[timestep] = np.array([r["distance"] for r in rows])
        diff = 1000 * np.abs(distances[timestep] - distances[0.00025])
        show(
            f"| {1000 * timestep:g} | {np.median(diff):.1f} | {diff.max():.1f} "
            f"| {sum(r['fell'] for r in rows)}/10 | {sum(r['walked'] for r in rows)}/10 |"
        )
    if not search:
        return "\n".join(lines)
    for search in ((), ("search=two_stage",)):
        with tempfile.TemporaryDirectory() as tmp:
            args = ["objective=mujoco", *search, "optimizer=cma", "progress=false"]
            wall, cpu = gaitlab_usage(*args, "hydra.run.dir=run", cwd=Path(tmp))
            row = pd.read_parquet(Path(tmp) / "run" / "summary.parquet").iloc[0]
        show(
            f"\ngaitlab {' '.join(args[:-1])}: {wall:.0f} s wall, {cpu:.0f} s CPU, "
            f"{int(row['evaluations'])} simulated evaluations; reported gait walked "
            f"{bool(row['walked'])}, distance ratio {row['distance_ratio']:.3f}"
        )
    return "\n".join(lines)


def bench_robustness() -> None:
    """The 48-variant grid (kp x contact time constant x friction x inertia), both gaits."""
    from gaitlab.sim.grid import grid_settings, run_many
    from gaitlab.sim.playback import SimSettings, steady_reference

    variants = grid_settings(
        SimSettings().with_(torque_limit=1.37),
        kp=[20, 40, 80, 160],
        timeconst=[0.002, 0.004, 0.01],
        friction=[0.5, 1.0],
        inertia=["rods", "boxes"],
    )
    print("\n## robustness grid: 48 variants, 5 cycles each, 2 processes")
    print("| gait | falls | distance median (m) | min | max | wall (s) | CPU (s) |")
    print("|---|---|---|---|---|---|---|")
    for name, gen in (("modified", ModifiedCPG()), ("original", OriginalGAOFSF())):
        reference = steady_reference(robot(), gen, np.array(gen.paper_params), None, 5, 0.00025)
        cpu0 = os.times()
        start = time.perf_counter()
        rows = run_many([(robot(), reference, v) for v in variants], workers=2)
        wall = time.perf_counter() - start
        cpu1 = os.times()
        cpu = (cpu1.children_user + cpu1.children_system + cpu1.user + cpu1.system) - (
            cpu0.children_user + cpu0.children_system + cpu0.user + cpu0.system
        )
        table = pd.DataFrame(rows)
        d = table["distance"]
        print(
            f"| {name} | {int(table['fell'].sum())}/48 | {d.median():.3f} | {d.min():.3f} "
            f"| {d.max():.3f} | {wall:.1f} | {cpu:.1f} |"
        )


def bench_physics() -> None:
    """Sections 6-8: the torque objective, a MuJoCo playback, the robustness grid."""
    bench_torque_objective()
    bench_walkable_objective()
    bench_simulation()
    bench_mujoco_objective(search=True)
    bench_robustness()


# -- optimiser sections ---------------------------------------------------------------------

#: The ablation grid's optimisers through the CLI (nevergrad with its default, CMA).
GRID_OPTIMIZERS = (
    "sade",
    "sade_qin2009",
    "de",
    "jde",
    "shade",
    "lshade",
    "jso",
    "cma",
    "cma_ipop",
    "cma_bipop",
    "cma_published_start",
    "nevergrad",
)


def own_time(name: str, objective: PaperObjective, compiled: bool | None) -> tuple[float, float]:
    """(own, evaluation) ms per generation of a 30 x 200 run of optimiser ``name`` on
    ``objective`` (seed 0): the objective's time is measured around each of its calls and
    the optimiser's own is the rest of the run's wall time (ask, tell, incumbents, records).
    ``compiled`` as ``Optimizer.compiled``."""
    inside = 0.0

    def timed(X: np.ndarray) -> dict[str, np.ndarray]:
        nonlocal inside
        start = time.perf_counter()
        out = objective.evaluate(X)
        inside += time.perf_counter() - start
        return out

    opt = optimizers.get(name)()
    opt.compiled = compiled
    start = time.perf_counter()
    result = opt.minimize(timed, objective.lower, objective.upper, seed=0)
    wall = time.perf_counter() - start
    generations = result.generations + 1
    return (wall - inside) / generations * 1e3, inside / generations * 1e3


def bench_overhead(repeats: int = 5) -> None:
    """Every registered optimiser's own time per generation of a 30 x 200 run at
    dt = 0.001 s on the kernel (``own_time``), with its compiled steps and with its numpy
    steps; the best of ``repeats`` runs (other load only adds time), the share from the same
    run's evaluation time."""
    objective = PaperObjective(robot(), ModifiedCPG(), dt=0.001, backend="numba")
    objective.evaluate(np.zeros((30, 11)))  # the kernel loaded (numba with it) or compiled
    print("\n## optimisers' own time per generation, 30 x 200, dt = 0.001 s, numba kernel")
    print(f"(best of {repeats} runs; share = own / (own + evaluation) per generation)")
    print(
        "| optimizer | own, compiled steps (ms) | evaluation (ms) | share | "
        "own, numpy steps (ms) | share |"
    )
    print("|---|---|---|---|---|---|")
    for name in optimizers.names():
        cells = []
        for compiled in (True, False):
            own, evaluation = min(own_time(name, objective, compiled) for _ in range(repeats))
            cells.append(f"{own:.3f} | {evaluation:.3f} | {own / (own + evaluation):.1%}")
        compiled_cell, numpy_cell = cells
        numpy_cell = numpy_cell.split(" | ", 1)[0] + " | " + numpy_cell.rsplit(" | ", 1)[1]
        print(f"| {name} | {compiled_cell} | {numpy_cell} |")


#: The gait objectives of the walking grid, by config name.
GAIT_OBJECTIVES = {"paper": PaperObjective, "walkable": WalkableObjective}


def scipy_results(seeds: range, dt: float, objective_name: str = "paper") -> list[pd.DataFrame]:
    """scipy's differential_evolution (30 x 200, modified CPG) as sweep result rows, with the
    best feasible gait it evaluated (an Incumbents observer on its vectorised calls) and its
    parameters, so that ``task=simulate`` plays it like the sweep's own."""
    objective = GAIT_OBJECTIVES[objective_name](robot(), ModifiedCPG(), dt=dt)
    bounds = list(zip(objective.lower, objective.upper, strict=True))
    rows = []
    for seed in seeds:
        seen = Incumbents()

        def fun(x: np.ndarray, seen: Incumbents = seen) -> np.ndarray:
            X = np.atleast_2d(x.T)
            terms = objective.evaluate(X)
            seen.observe(X, terms["score"], terms["feasible"])
            return terms["score"]

        init = np.random.default_rng(seed).uniform(-1, 1, (30, 11))
        start = time.perf_counter()
        differential_evolution(
            fun, bounds, maxiter=200, init=init, polish=False, seed=seed,
            vectorized=True, updating="deferred", tol=0,
        )  # fmt: skip
        wall = time.perf_counter() - start
        x = seen.reported()[0]
        terms = objective.evaluate(x[None])
        row = {
            "optimizer": "scipy_de",
            "generator": "modified",
            "seed": seed,
            "config_hash": f"scipy{dt:g}{objective_name}",
            "objective": objective_name,
            "status": "complete",
            "dt": dt,
            **{k: float(terms[k][0]) for k in ("score", "f1", "f2")},
            "feasible": bool(terms["feasible"][0]),
            "evaluations": seen.evaluations,
            "wall_s": wall,
            "evaluations_to_feasible": seen.first_feasible,
            "best_score": seen.best_score,
            **dict(zip(PARAM_COLUMNS, map(float, x), strict=True)),  # for task=simulate
        }
        rows.append(pd.DataFrame([row]).astype({"evaluations_to_feasible": "Int64"}))
    return rows


def grid_sweep(
    work: Path, name: str, optimizer_list: str, dt: float, objective: str = "paper"
) -> Path:
    """One CLI sweep of seeds 0-9 (joblib launcher) plus scipy's rows in its results/."""
    sweep = work / name
    wall = gaitlab_cli(
        "-m", f"optimizer={optimizer_list}", "seed=0-9", f"dt={dt}", "hydra/launcher=joblib",
        f"objective={objective}", "progress=false", f"hydra.sweep.dir={sweep}", cwd=work,
    )  # fmt: skip
    for frame in scipy_results(range(10), dt, objective):
        row = frame.iloc[0]
        key = job_key(row.optimizer, row.generator, row.seed, row.config_hash)
        frame.to_parquet(sweep / "results" / f"{key}.parquet")  # named as the sweep's jobs
    print(f"\n{name}: {optimizer_list} + scipy_de, seeds 0-9, dt = {dt} s: {wall:.1f} s")
    return sweep


def analyze_markdown(work: Path, sweep: Path, out: str) -> str:
    """task=analyze by optimizer against sade: its ablation.md, then the medians and IQRs to
    one decimal (``ablation_table``)."""
    gaitlab_cli(
        "task=analyze", f"analyze.sweeps=[{sweep}]", "analyze.by=[optimizer]",
        "analyze.baseline=[sade]", "analyze.figures=false", f"hydra.run.dir={work / out}",
        cwd=work,
    )  # fmt: skip
    results = pd.read_parquet(sweep / "results")
    return (work / out / "ablation.md").read_text() + "\n" + ablation_table(results)


def bench_optimizer_grid(work: Path) -> None:
    """Every optimiser at the paper's budget (modified CPG, dt = 0.01 s, seeds 0-9, the best
    feasible gait of each run), each best gait played in MuJoCo (``task=simulate``, for the
    falls and distance columns), then the winner and SaDE again at dt = 0.001 s."""
    sweep = grid_sweep(work, "optimizers", ",".join(GRID_OPTIMIZERS), 0.01)
    wall = gaitlab_cli(
        "task=simulate", f"simulate.sweeps=[{sweep}]", "progress=false",
        f"hydra.run.dir={work / 'optimizers_simulation'}", cwd=work,
    )  # fmt: skip
    jobs = len(list((sweep / "results").glob("*.parquet")))
    print(f"task=simulate of its {jobs} best gaits: {wall:.1f} s")
    print(analyze_markdown(work, sweep, "optimizers_analysis"))
    results = pd.read_parquet(sweep / "results")
    feasible = results.groupby("optimizer").feasible.mean()
    medians = results.groupby("optimizer").score.median()
    winner = medians[feasible == feasible.max()].idxmin()
    print(f"winner at dt = 0.01 s: {winner} (median {medians[winner]:.2f})")
    fine = grid_sweep(work, "winner_dt0.001", f"sade,{winner}", 0.001)
    print(analyze_markdown(work, fine, "winner_analysis"))


#: gaitlab's configurations against the peers (``--peers``), each with its start
#: (``gaitlab.peers.STARTS``): the published-gait start is compared in both blocks.
PEER_CONFIGURATIONS = {
    "cma_published_start": "published",
    "cma_bipop": "random",
    "cma": "random",
    "shade": "random",
}


def peer_runs(seeds: range, dt: float = 0.01) -> pd.DataFrame:
    """Every peer of ``gaitlab.peers.PEERS`` from each start it takes, seeds ``seeds``: one
    row per run (``run_peer``), the published-gait runs named "<peer>, published start"."""
    objective = PaperObjective(robot(), ModifiedCPG(), dt=dt)
    rows = []
    for peer in PEERS:
        for start in STARTS if peer.takes_start else STARTS[:1]:
            for seed in seeds:
                row = run_peer(peer, objective, seed, start)
                if start != "random":
                    row["optimizer"] += ", published start"
                rows.append(row)
            print(f"{peer.name} from {start}: {rows[-1]['cpu_s']:.1f} s CPU (last run)", flush=True)
    return pd.DataFrame(rows)


def _cpu_so_far() -> float:
    """CPU seconds (user + system) of this process and its finished children."""
    own, children = (
        resource.getrusage(who) for who in (resource.RUSAGE_SELF, resource.RUSAGE_CHILDREN)
    )
    return own.ru_utime + own.ru_stime + children.ru_utime + children.ru_stime


def peers_page(runs: pd.DataFrame, cpu: float, dt: float = 0.01) -> str:
    """The page of ``--peers``: its command, both starts' tables (``block_tables``) and
    notes with each peer's settings and library version."""
    names = list(PEER_CONFIGURATIONS)
    random_peers = [p.name for p in PEERS] + ["scipy DE"]
    published_peers = [f"{p.name}, published start" for p in PEERS if p.takes_start]
    warm = [c for c, start in PEER_CONFIGURATIONS.items() if start == "published"]
    sweep = (
        f"gaitlab -m optimizer={','.join(names)} seed=0-9 dt={dt} objective=paper "
        "hydra/launcher=joblib"
    )
    versions = {p.library: metadata.version(p.library) for p in PEERS}
    versions["scipy"] = metadata.version("scipy")
    notes = [f"- **{p.name}** ({p.library} {versions[p.library]}): {p.settings}" for p in PEERS]
    notes.append(
        f"- **scipy DE** (scipy {versions['scipy']}): `differential_evolution`, population 30, "
        "200 generations, polish off, tol = 0, vectorised with deferred updating, the initial "
        "population uniform from the seed (`gaitlab.bench.scipy_results`)."
    )
    return (
        "\n".join(
            [
                "`OMP_NUM_THREADS=1 OPENBLAS_NUM_THREADS=1 python -m gaitlab.bench --peers`",
                "",
                f"gaitlab's side is the sweep `{sweep}`; every peer runs through its own "
                f"library on the same objective (modified CPG, dt = {dt} s, gaitlab's box) for "
                f"{BUDGET:,} evaluations, seeds 0-9, and reports its best feasible gait by "
                "gaitlab's rule (`gaitlab.peers`). Scores: median [IQR] over the ten seeds, "
                f"gap to the best known {BEST_KNOWN[dt].score} (`gaitlab.best_known`). Each "
                "peer against each gaitlab configuration: two-sided Mann-Whitney U, "
                "Holm-adjusted over that configuration's comparisons; the verdict is the "
                "configuration's: better or worse where Holm p < 0.05, else tied. CPU time of "
                f"the whole `--peers` run: {cpu / 60:.1f} min ({_load()}).",
                "",
                "### From a random start",
                "",
                f"{', '.join(warm)} starts from the published gait: its column is not a "
                "like-for-like comparison, the next block is.",
                "",
                block_tables(runs, names, random_peers, dt),
                "",
                f"### From the published gait, step {STEP} box widths",
                "",
                block_tables(runs, warm, published_peers, dt),
                "",
                "### The peers' settings",
                "",
                *notes,
            ]
        )
        + "\n"
    )


def write_peers(work: Path, seeds: range = range(10)) -> Path:
    """gaitlab's ``PEER_CONFIGURATIONS`` (through the CLI, ``grid_sweep``, with scipy's
    differential_evolution) and every peer (``peer_runs``) at the paper's budget, into
    ``docs/generated/peers.md`` (run in the checkout)."""
    began = _cpu_so_far()
    sweep = grid_sweep(work, "peers", ",".join(PEER_CONFIGURATIONS), 0.01)
    ours = pd.read_parquet(sweep / "results")
    ours["optimizer"] = ours["optimizer"].replace({"scipy_de": "scipy DE"})
    runs = pd.concat([ours, peer_runs(seeds)], ignore_index=True)
    page = peers_page(runs, _cpu_so_far() - began)
    target = GENERATED / "peers.md"
    target.write_text(page)
    print(page)
    print(f"wrote {target}")
    return target


#: The servo models of the walking grid's playbacks: task=simulate's overrides.
SERVO_MODELS = {
    "default servos": (),
    "no feed-forward": ("simulate.feedforward=none",),
}


def _simulations(work: Path, sweep: Path, overrides: tuple[str, ...]) -> pd.DataFrame:
    """task=simulate of every best gait of a sweep; its DIR/simulation/ rows by job key."""
    gaitlab_cli(
        "task=simulate", f"simulate.sweeps=[{sweep}]", *overrides, "progress=false",
        f"hydra.run.dir={work / 'simulation_run'}", cwd=work,
    )  # fmt: skip
    return load_simulations([sweep]).set_index("key")


def bench_walking_grid(work: Path) -> None:
    """Every optimiser at the paper's budget (modified CPG, dt = 0.01 s, seeds 0-9), with
    objective=paper and with objective=walkable: the best gaits' feasibility at dt = 0.01 s
    and, by the same objective, at dt = 0.001 s; their walks in MuJoCo under each of
    ``SERVO_MODELS`` (walked, median distance ratio); and Spearman's rho between score and
    distance ratio over each sweep's best gaits (default servos)."""
    print(
        "| objective | optimizer | feasible (dt 0.01) | feasible (dt 0.001) | median score "
        + "".join(f"| walked, {m} | distance / nominal, {m} " for m in SERVO_MODELS)
        + "|\n|---|---|---|---|---|"
        + "---|---|" * len(SERVO_MODELS)
    )
    notes = []
    for name, objective in GAIT_OBJECTIVES.items():
        sweep = grid_sweep(work, name, ",".join(GRID_OPTIMIZERS), 0.01, name)
        files = sorted((sweep / "results").glob("*.parquet"))
        results = pd.concat([pd.read_parquet(f) for f in files], ignore_index=True)
        results["key"] = [f.stem for f in files]
        fine = objective(robot(), ModifiedCPG(), dt=0.001).evaluate(
            results[list(PARAM_COLUMNS)].to_numpy(dtype=float)
        )
        results["feasible_fine"] = fine["feasible"]
        for model, overrides in SERVO_MODELS.items():
            sims = _simulations(work, sweep, overrides).loc[results["key"]]
            results[f"walked {model}"] = sims["walked"].to_numpy(dtype=bool)
            results[f"ratio {model}"] = sims["distance_ratio"].to_numpy(dtype=float)
        order = results.groupby("optimizer")["score"].median().sort_values().index
        for optimizer in order:
            g = results[results["optimizer"] == optimizer]
            cells = [
                name, optimizer, f"{int(g.feasible.sum())}/{len(g)}",
                f"{int(g.feasible_fine.sum())}/{len(g)}", f"{g.score.median():.2f}",
            ]  # fmt: skip
            for model in SERVO_MODELS:
                cells += [
                    f"{int(g[f'walked {model}'].sum())}/{len(g)}",
                    f"{g[f'ratio {model}'].median():.3f}",
                ]
            print("| " + " | ".join(cells) + " |")
        rho = stats.spearmanr(results["score"], results["ratio default servos"])
        notes.append(
            f"objective={name}: Spearman's rho between score and distance ratio (default "
            f"servos) over its {len(results)} best gaits: {rho.statistic:+.2f} "
            f"(p = {rho.pvalue:.2g})"
        )
    print("\n" + "\n".join(notes))


def _time_below(height: np.ndarray, dt: float, reverse: bool) -> np.ndarray:
    """Seconds the sole stays within 1 mm of the floor after lift-off (or before landing)."""
    low = height < 0.001
    low = low[:, ::-1] if reverse else low
    return np.argmin(low, axis=1) * dt


def clearance_predictors(sweep: Path) -> None:
    """Spearman's rho, over a simulated sweep's best gaits (``task=simulate
    "simulate.sweeps=[DIR]"``), between each candidate clearance measure of the planned
    swing and the distance ratio walked in MuJoCo: the evidence behind objective=walkable's
    formulation (a clearance kept over the swing but its ends)."""
    files = sorted((sweep / "results").glob("*.parquet"))
    results = pd.concat([pd.read_parquet(f) for f in files], ignore_index=True)
    sims = load_simulations([sweep]).set_index("key").loc[[f.stem for f in files]]
    X = results[list(PARAM_COLUMNS)].to_numpy(dtype=float)
    fine = PaperObjective(robot(), ModifiedCPG(), dt=0.0005, backend="numpy")
    _, kin = fine.step_kinematics(X)
    z, t = kin.swing_z, fine.dt * np.arange(1, fine.n_step + 1)
    walkable = WalkableObjective(robot(), ModifiedCPG(), dt=0.01).evaluate(X)
    measures = {
        "clearance kept (objective=walkable: -clearance_deficit)": -walkable["clearance_deficit"],
        "time within 1 mm of the floor before landing": _time_below(z, fine.dt, True),
        "time within 1 mm of the floor after lift-off": _time_below(z, fine.dt, False),
        "sole height 30 ms before landing": z[:, np.searchsorted(t, t[-1] - 0.03)],
        "descent speed at landing": -kin.swing_vz[:, -1],
        "f2 (landing speed)": walkable["f2"],
        "score (objective=paper)": results["score"].to_numpy(dtype=float),
    }
    ratio = sims["distance_ratio"].to_numpy(dtype=float)
    servo = sims["feedforward"].iloc[0], sims["servo_dynamics"].iloc[0]
    print(
        f"\n## clearance measures against the distance walked: {len(files)} best gaits of "
        f"{sweep.name}, MuJoCo with {servo[1]} servo dynamics and {servo[0]} feed-forward"
    )
    print("| measure of the planned swing | Spearman's rho with distance / nominal | p |")
    print("|---|---|---|")
    for name, values in measures.items():
        rho = stats.spearmanr(values, ratio)
        print(f"| {name} | {rho.statistic:+.2f} | {rho.pvalue:.2g} |")


#: Errors at or below this count as solved when L-SHADE and de1220 are compared.
SOLVED = 1e-8


def pygmo_de1220(function: str, dim: int, budget: int, seed: int) -> float:
    """pygmo 2.20's de1220 (self-adaptive, pygmo's default variant pool) on gaitlab's function:
    population 20, ftol = xtol = 0 so it spends the whole budget; returns the error."""
    import pygmo as pg  # only in the bench environment

    problem = StandardFunction(function, dim)

    class Problem:
        def fitness(self, x: np.ndarray) -> list[float]:
            return [float(problem(x[None])[0])]

        def get_bounds(self) -> tuple[list[float], list[float]]:
            return list(problem.lower), list(problem.upper)

    pop = pg.population(pg.problem(Problem()), size=20, seed=seed)
    algo = pg.algorithm(pg.de1220(gen=budget // 20 - 1, ftol=0, xtol=0, seed=seed))
    return float(algo.evolve(pop).champion_f[0])


def bench_functions(seeds: range = range(10)) -> None:
    """L-SHADE (the paper's settings, N_init = 18 D) against pygmo's de1220: median error over
    seeds at 10,000 D evaluations on the six standard functions, D = 10 and 30."""
    try:
        import pygmo  # noqa: F401
    except ImportError:
        pygmo = None
    print("\n## standard functions, 10,000 x D evaluations, median error over 10 seeds")
    print(
        "| function | D | L-SHADE (18 D) | L-SHADE (defaults: N_init from the budget) "
        "| pygmo de1220 "
        "| L-SHADE (18 D) no worse |"
    )
    print("|---|---|---|---|---|---|")
    for dim in (10, 30):
        budget = 10_000 * dim
        for function in FUNCTIONS:
            problem = StandardFunction(function, dim)
            paper, default = (
                np.median(
                    [
                        LSHADE(max_evaluations=budget, **kw)
                        .minimize(problem, problem.lower, problem.upper, seed=seed)
                        .score
                        for seed in seeds
                    ]
                )
                for kw in ({"init_pop_factor": 18.0}, {})
            )
            if pygmo is None:
                theirs, verdict = "pygmo not installed", "-"
            else:
                ref = np.median([pygmo_de1220(function, dim, budget, s) for s in seeds])
                # errors below SOLVED count as 0 (COCO's final target; Schwefel's f_opt is
                # only known to about 1e-12, so its errors of +-1e-12 are rounding)
                theirs, verdict = f"{ref:.3g}", "yes" if paper <= max(ref, SOLVED) else "no"
            print(f"| {function} | {dim} | {paper:.3g} | {default:.3g} | {theirs} | {verdict} |")


def bench_bbob(
    seeds: range = range(5), dim: int = 10, budget: int = 100_000, functions: range = range(1, 25)
) -> None:
    """BBOB (instance 1): median error over ``seeds`` of gaitlab's jSO and L-SHADE (defaults:
    N_init from the budget) and of pycma with IPOP restarts (the cma plug-in's ``cma_ipop``:
    cma's own CMA-ES, restarted with lambda doubled whenever its termination criteria end a
    run), at the same budget; functions solved (median <= 1e-8). Returns the table."""
    names = ["jso", "lshade", *(["cma_ipop"] if "cma_ipop" in optimizers else [])]
    print(f"\n## BBOB, D = {dim}, instance 1, {budget:,} evaluations, median error over seeds")
    lines = [
        f"BBOB f{functions.start}-f{functions.stop - 1}, D = {dim}, instance 1, {budget:,} "
        f"evaluations, median error over seeds {seeds.start}-{seeds.stop - 1} (solved: "
        f"median <= {SOLVED:g}; cma_ipop is pycma with IPOP restarts)\n",
        "| function | " + " | ".join(names) + " |",
        "|---" * (len(names) + 1) + "|",
    ]
    print(*lines, sep="\n")
    solved = dict.fromkeys(names, 0)
    for function in functions:
        problem = BBOB(function, dim, 1)
        medians = {
            name: np.median(
                [
                    optimizers.get(name)(max_evaluations=budget)
                    .minimize(problem, problem.lower, problem.upper, seed=seed)
                    .score
                    for seed in seeds
                ]
            )
            for name in names
        }
        for name, value in medians.items():
            solved[name] += value <= SOLVED
        cells = " | ".join(f"{v:.2g}" for v in medians.values())
        lines.append(f"| f{function} | {cells} |")
        print(lines[-1], flush=True)
    count = len(functions)
    lines.append(
        f"| solved (median <= {SOLVED:g}) | "
        + " | ".join(f"{n}/{count}" for n in solved.values())
        + " |"
    )
    print(lines[-1])
    return "\n".join(lines)


def bench_lshade_defaults(seeds: range = range(5), dim: int = 10, budget: int = 100_000) -> str:
    """``optimizer=lshade`` and ``optimizer=jso`` with their defaults at 10,000 D evaluations:
    the budget-aware N_init gives the published ones (18 D; 25 ln(D) sqrt(D)), so the
    published algorithms' errors (median and worst over the seeds). Returns the table."""
    print(f"\n## lshade and jso defaults, D = {dim}, {budget:,} evaluations, error over seeds")
    lines = [
        f"D = {dim}, {budget:,} evaluations, error over seeds {seeds.start}-{seeds.stop - 1}\n",
        "| optimizer | function | median | worst |",
        "|---|---|---|---|",
    ]
    print(*lines, sep="\n")
    for name in ("lshade", "jso"):
        for function in ("sphere", "rosenbrock", "rastrigin", "ackley", "griewank"):
            problem = StandardFunction(function, dim)
            errors = [
                optimizers.get(name)(max_evaluations=budget)
                .minimize(problem, problem.lower, problem.upper, seed=seed)
                .score
                for seed in seeds
            ]
            median, worst = np.median(errors), max(errors)
            lines.append(f"| {name} | {function} | {median:.2g} | {worst:.2g} |")
            print(lines[-1], flush=True)
    return "\n".join(lines)


def in_scratch(bench: Callable[[Path], object]) -> None:
    """Run ``bench`` with a temporary working directory, removed afterwards."""
    with tempfile.TemporaryDirectory() as tmp:
        bench(Path(tmp))


def main() -> None:
    """Run the benchmarks (``--quick`` skips the CLI-driven ones, ``--physics`` runs only
    the physics sections)."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="objective and SaDE only")
    parser.add_argument(
        "--fine-grid",
        type=int,
        default=0,
        metavar="N",
        help="also run the 60-job grid at dt = 0.001 s N times (about a minute each)",
    )
    parser.add_argument(
        "--cpu-time", action="store_true", help="objective rates per CPU second, not wall"
    )
    parser.add_argument("--physics", action="store_true", help="torques and MuJoCo only")
    parser.add_argument(
        "--continuous-time",
        action="store_true",
        help="objective=walkable against objective=paper into docs/generated/continuous_time.md",
    )
    parser.add_argument(
        "--sweeps", action="store_true", help="per-job cost, dispatch, resume, first compile"
    )
    parser.add_argument("--overhead", action="store_true", help="every optimiser's own time")
    parser.add_argument(
        "--launchers",
        type=int,
        metavar="N",
        help="N paper-budget jobs on basic, submitit_local and Ray into docs/generated",
    )
    parser.add_argument(
        "--optimizer-grid", action="store_true", help="every optimiser, seeds 0-9, and analyze"
    )
    parser.add_argument(
        "--functions", action="store_true", help="L-SHADE against pygmo's de1220 (needs pygmo)"
    )
    parser.add_argument(
        "--published-budget",
        action="store_true",
        help="lshade and jso defaults at 100,000 evaluations into docs/generated",
    )
    parser.add_argument(
        "--bbob",
        action="store_true",
        help="BBOB f1-f24: jSO, L-SHADE, pycma IPOP into docs/generated",
    )
    parser.add_argument(
        "--simulation",
        action="store_true",
        help="MuJoCo playbacks and objective=mujoco's rollouts into docs/generated",
    )
    parser.add_argument(
        "--peers",
        action="store_true",
        help="gaitlab's best against peer libraries into docs/generated/peers.md (needs [peers])",
    )
    parser.add_argument(
        "--walking-grid",
        action="store_true",
        help="every optimiser with objective=paper and walkable, their gaits in MuJoCo",
    )
    parser.add_argument(
        "--mujoco-search",
        action="store_true",
        help="objective=mujoco: the batched playbacks and a whole 30 x 200 CMA-ES search",
    )
    parser.add_argument(
        "--clearance-predictors",
        type=Path,
        metavar="SWEEP",
        help="clearance measures against the distance walked, over a simulated sweep",
    )
    args = parser.parse_args()
    if args.continuous_time:
        write_continuous_time()
        return
    if args.peers:
        in_scratch(write_peers)
        return
    if args.mujoco_search:
        bench_mujoco_objective(search=True)
        return
    if args.clearance_predictors:
        clearance_predictors(args.clearance_predictors)
        return
    if args.walking_grid:
        in_scratch(bench_walking_grid)
        return
    if args.simulation:
        # the sections' headings one level down, under the Benchmarks page's own
        body = (bench_simulation() + "\n" + bench_mujoco_objective()).replace("\n## ", "\n### ")
        write_generated("simulation", f"{ONE_THREAD} python -m gaitlab.bench --simulation", body)
        return
    if args.overhead or args.optimizer_grid or args.functions or args.bbob or args.published_budget:
        if args.overhead:
            bench_overhead()
        if args.published_budget:
            body = bench_lshade_defaults()
            command = f"{ONE_THREAD} python -m gaitlab.bench --published-budget"
            write_generated("published_budget", command, body)
        if args.functions:
            bench_functions()
        if args.bbob:
            write_generated("bbob", f"{ONE_THREAD} python -m gaitlab.bench --bbob", bench_bbob())
        if args.optimizer_grid:
            in_scratch(bench_optimizer_grid)
        return
    if args.physics:
        bench_physics()
        return
    if args.sweeps:
        in_scratch(bench_sweeps)
        return
    if args.launchers:
        in_scratch(lambda work: bench_launchers(work, args.launchers))
        return
    bench_objective(args.cpu_time)
    bench_sade()
    if args.quick and not args.fine_grid:
        return
    with tempfile.TemporaryDirectory() as tmp:
        work = Path(tmp)
        if args.fine_grid:
            bench_fine_grid(work, args.fine_grid)
        if args.quick:
            return
        sweep = bench_grid(work)
        bench_step_lengths(work)
        bench_analyze(work, sweep)
        bench_sweep_startup(work)
    bench_physics()


if __name__ == "__main__":
    main()
