"""gaitlab as a Hydra application: any sweeper and launcher, user configs, flags, layout.

Each command runs through the CLI in its own working directory, at small budgets.
"""

from __future__ import annotations

import contextlib
import fnmatch
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pandas as pd
import pytest
import tomllib
from conftest import one_error_line

import gaitlab
from gaitlab.layout import SweepPaths

QUICK = ("optimizer.generations=6", "optimizer.pop_size=10", "progress=false")

USER_ROBOT = """\
# A robot of one's own, outside the checkout: the paper's robot with 10 % longer shanks.
defaults:
  - kondo_khr3hv
  - _self_
name: my_robot
leg:
  - {name: sole_to_ankle_roll, segment: foot, length: 0.026, mass: 0.0833}
  - {name: ankle_roll_to_pitch, segment: foot, length: 0.04, mass: 0.0833}
  - {name: shank, segment: shank, length: 0.0704, mass: 0.0833}
  - {name: thigh, segment: thigh, length: 0.0645, mass: 0.0833}
  - {name: hip_pitch_to_roll, segment: pelvis, length: 0.0385, mass: 0.0833}
  - {name: hip_roll_to_pelvis, segment: pelvis, length: 0.028, mass: 0.0833}
"""


def results(sweep: Path) -> pd.DataFrame:
    return pd.read_parquet(sweep / "results").sort_values(["optimizer", "seed"])


def test_version_is_gaitlabs(tmp_path, run_cli) -> None:
    proc = run_cli(tmp_path, "--version")
    assert proc.returncode == 0
    assert proc.stdout.startswith(f"gaitlab {gaitlab.__version__}")


def test_hydra_flags_behave_as_in_hydra(tmp_path, run_cli) -> None:
    cfg = run_cli(tmp_path, "--cfg", "job", "optimizer=de", "seed=3")
    assert (
        cfg.returncode == 0 and "seed: 3" in cfg.stdout and "_target_: gaitlab.optim" in cfg.stdout
    )
    info = run_cli(tmp_path, "--info", "defaults")
    assert info.returncode == 0 and "hydra/sweeper/gaitlab" in info.stdout
    shell = run_cli(tmp_path, "-sc", "install=bash")
    assert shell.returncode == 0 and "hydra_bash_completion" in shell.stdout
    assert not (tmp_path / "outputs").exists()


def test_list_with_other_arguments(tmp_path, run_cli) -> None:
    proc = run_cli(tmp_path, "task=list", "dt=0.02", "optimizer=de")
    assert proc.returncode == 0, proc.stderr
    assert "optimizers (entry-point group gaitlab.optimizers)" in proc.stdout
    assert not (tmp_path / "outputs").exists()


def test_group_choice_sweep_and_bad_choice(tmp_path, run_cli) -> None:
    """`optimizer=choice(sade,de)` is Hydra's own syntax; an unknown choice is one line."""
    proc = run_cli(tmp_path, "-m", "optimizer=choice(sade,de)", *QUICK, "hydra.sweep.dir=s")
    assert proc.returncode == 0, proc.stderr
    assert sorted(results(tmp_path / "s").optimizer) == ["de", "sade"]
    assert "job 2 of 2 done" in proc.stdout + proc.stderr
    assert "sweep done: 2 complete, 0 skipped, 0 failed of 2 jobs" in proc.stdout + proc.stderr
    line = one_error_line(run_cli(tmp_path, "-m", "optimizer=sade,nope", *QUICK))
    assert "unknown optimizer 'nope'; available: " in line and "de, jde, jso, lshade" in line


def test_value_wrong_for_every_job_stops_the_sweep_before_any_job(tmp_path, run_cli) -> None:
    seeds = ",".join(str(k) for k in range(99)) + ",-1"
    proc = run_cli(tmp_path, "-m", f"seed={seeds}", *QUICK)
    assert "seed = -1; allowed: an integer in [0," in one_error_line(proc)
    assert not (tmp_path / "outputs").exists()


def test_value_wrong_for_some_jobs_fails_only_those(tmp_path, run_cli) -> None:
    """SaDE needs 6 candidates, DE 4: pop_size=4 fails the SaDE job alone."""
    sweep = tmp_path / "s"
    proc = run_cli(
        tmp_path,
        "-m",
        "optimizer=sade,de",
        "optimizer.pop_size=4",
        "optimizer.generations=3",
        "progress=false",
        f"hydra.sweep.dir={sweep}",
    )
    assert proc.returncode == 2 and "Traceback" not in proc.stderr
    lines = [line for line in proc.stderr.splitlines() if line.startswith("gaitlab: ")]
    assert lines[0].startswith("gaitlab: job failed: sade/modified/seed0: optimizer.pop_size = 4;")
    (error,) = [line for line in lines if line.startswith("gaitlab: error:")]  # the sweep's
    assert "1 of 2 jobs failed" in error and error == lines[-1]
    assert results(sweep).optimizer.tolist() == ["de"]
    assert pd.read_parquet(sweep / "results.parquet").optimizer.tolist() == ["de"]
    (failed,) = (sweep / "failed").glob("*.json")
    assert failed.name.startswith("sade-modified-seed0-")
    assert "pop_size" in json.loads(failed.read_text())["error"]


@pytest.mark.parametrize("launch", [(), ("hydra.job.chdir=true",)], ids=["sweeper", "launcher"])
def test_failed_benchmark_job_is_named_by_its_problem(tmp_path, run_cli, launch) -> None:
    """A benchmark job's error line names its function, as its progress lines do, not the
    gait's generator choice it never uses; run by gaitlab's sweeper or by the launcher (SaDE
    needs 6 candidates, DE 4: pop_size=4 fails the SaDE jobs)."""
    proc = run_cli(
        tmp_path,
        "-m",
        "optimizer=sade,de",
        "objective=sphere,bbob",
        "optimizer.pop_size=4",
        "optimizer.generations=3",
        "progress=false",
        *launch,
        "hydra.sweep.dir=s",
    )
    failed = [line for line in proc.stderr.splitlines() if line.startswith("gaitlab: job failed:")]
    assert proc.returncode == 2
    assert sorted(failed) == [
        "gaitlab: job failed: sade/bbob_f1_i1/seed0: optimizer.pop_size = 4; allowed: an integer "
        ">= 6",
        "gaitlab: job failed: sade/sphere/seed0: optimizer.pop_size = 4; allowed: an integer >= 6",
    ]
    assert [line for line in proc.stderr.splitlines() if "gaitlab: error:" in line] == [
        proc.stderr.strip().splitlines()[-1]
    ]


def test_reruns_never_overwrite_another_jobs_files(tmp_path, run_cli) -> None:
    """F=0.5 then F=0.6, seeds 0-1 then 1-2, into one sweep directory: every job keeps its
    own directory and files, and the second run skips seed 1 of F=0.5 only."""
    sweep = tmp_path / "s"
    common = ("optimizer=de", "optimizer.generations=3", "progress=false")
    for extra in (("seed=0-1", "optimizer.F=0.5"), ("seed=1-2", "optimizer.F=0.5")):
        proc = run_cli(tmp_path, "-m", *extra, *common, f"hydra.sweep.dir={sweep}")
        assert proc.returncode == 0, proc.stderr
    assert "1 skipped" in proc.stdout
    proc = run_cli(tmp_path, "-m", "seed=0", "optimizer.F=0.6", *common, f"hydra.sweep.dir={sweep}")
    assert proc.returncode == 0, proc.stderr
    table = results(sweep)
    assert len(table) == 4 and table.config_hash.is_unique
    jobs = [p for p in sweep.iterdir() if p.name.startswith("de-modified-seed")]
    expected = {
        f"de-modified-seed{s}-{h}" for s, h in zip(table.seed, table.config_hash, strict=True)
    }
    assert {p.name for p in jobs} == expected
    for job in jobs:
        assert (job / "best_trajectory.parquet").is_file()
        summary = pd.read_parquet(job / "summary.parquet")
        assert job.name.endswith(summary.config_hash.item())
    # Analysis refuses to pool F=0.5 with F=0.6 by default, naming the key ...
    line = one_error_line(run_cli(tmp_path, "task=analyze", f"analyze.sweeps=[{sweep}]"))
    assert "optimizer.F" in line and "de / modified" in line
    # ... and groups them when asked to.
    split = run_cli(
        tmp_path,
        "task=analyze",
        f"analyze.sweeps=[{sweep}]",
        "analyze.by=[optimizer,optimizer.F]",
        "analyze.figures=false",
    )
    assert split.returncode == 0, split.stderr
    (analysis,) = (tmp_path / "outputs" / "analyze").iterdir()
    table = pd.read_parquet(analysis / "ablation.parquet")
    assert table["optimizer.F"].tolist() == [0.5, 0.6] and table.n_runs.tolist() == [3, 1]


def test_optuna_sweeper_tunes_de(tmp_path, run_cli) -> None:
    """Hydra's Optuna sweeper minimises the score that task=optimize returns."""
    pytest.importorskip("hydra_plugins.hydra_optuna_sweeper")
    sweep = tmp_path / "optuna"
    proc = run_cli(
        tmp_path,
        "-m",
        "hydra/sweeper=optuna",
        "hydra.sweeper.n_trials=4",
        "hydra.sweeper.sampler.seed=0",
        "optimizer.F=interval(0.3,1.0)",
        "optimizer.CR=interval(0.0,1.0)",
        "optimizer=de",
        *QUICK,
        f"hydra.sweep.dir={sweep}",
        timeout=300,
    )
    assert proc.returncode == 0, proc.stderr
    table = pd.read_parquet(sweep / "results")
    assert len(table) == 4 and table["optimizer.F"].between(0.3, 1.0).all()
    best = (sweep / "optimization_results.yaml").read_text()
    assert f"best_value: {table.score.min()}" in best


def test_launchers_give_bit_identical_results(tmp_path, run_cli) -> None:
    """basic, joblib and submitit_local (submitit's real code path, local processes)."""
    pytest.importorskip("hydra_plugins.hydra_submitit_launcher")
    launchers = {
        "basic": (),
        "joblib": ("hydra/launcher=joblib", "hydra.launcher.n_jobs=2"),
        "submitit": ("hydra/launcher=submitit_local", "hydra.launcher.timeout_min=5"),
    }
    found = {}
    for name, launcher in launchers.items():
        sweep = tmp_path / name
        proc = run_cli(
            tmp_path, "-m", "seed=3,4", *QUICK, *launcher, f"hydra.sweep.dir={sweep}", timeout=300
        )
        assert proc.returncode == 0, proc.stderr
        table = results(sweep).drop(columns="wall_s")
        # gaitlab runs the basic and joblib launchers' jobs itself; submitit's are Hydra's
        # own: the same results, job directories and job configs
        files = {
            str(path.relative_to(sweep)): path.read_text()
            for pattern in ("*/.hydra/config.yaml", "*/.hydra/overrides.yaml")
            for path in sweep.glob(pattern)
        }
        found[name] = (table.to_dict("list"), files)
    assert found["joblib"] == found["basic"] == found["submitit"]  # bit-identical
    assert len(found["basic"][1]) == 4


def test_slurm_launcher_without_slurm_is_one_line(tmp_path, run_cli) -> None:
    pytest.importorskip("hydra_plugins.hydra_submitit_launcher")
    proc = run_cli(tmp_path, "-m", "seed=0", *QUICK, "hydra/launcher=submitit_slurm")
    assert proc.returncode != 0
    assert "Traceback" not in proc.stdout + proc.stderr
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("gaitlab: error:"), proc.stderr


def test_user_robot_from_a_config_dir_outside_the_checkout(tmp_path, run_cli) -> None:
    conf = tmp_path / "myconf"
    (conf / "robot").mkdir(parents=True)
    (conf / "robot" / "my_robot.yaml").write_text(USER_ROBOT)
    (conf / "experiment").mkdir()
    (conf / "experiment" / "quick_de.yaml").write_text(
        "# @package _global_\ndefaults:\n  - override /optimizer: de\n  - _self_\n"
        "optimizer:\n  generations: 4\n  pop_size: 10\nprogress: false\n"
    )
    proc = run_cli(tmp_path, "--config-dir", str(conf), "robot=my_robot", "task=evaluate")
    assert proc.returncode == 0, proc.stderr
    (run,) = (tmp_path / "outputs" / "evaluate").iterdir()
    assert pd.read_parquet(run / "evaluation.parquet").robot.item() == "my_robot"
    searched = run_cli(
        tmp_path, f"hydra.searchpath=[file://{conf}]", "robot=my_robot", "+experiment=quick_de"
    )
    assert searched.returncode == 0, searched.stderr
    (run,) = (tmp_path / "outputs" / "optimize").iterdir()
    summary = pd.read_parquet(run / "summary.parquet")
    assert summary.optimizer.item() == "de" and summary.generations.item() == 4
    assert summary.robot.item() == "my_robot"
    # A user's robot is checked like the built-in ones.
    (conf / "robot" / "bad_robot.yaml").write_text(
        USER_ROBOT.replace("name: my_robot", "name: bad_robot").replace("0.0704", "-0.07")
    )
    line = one_error_line(
        run_cli(tmp_path, "--config-dir", str(conf), "robot=bad_robot", "task=evaluate")
    )
    assert "length" in line


def _wait_for(path_glob: Path, pattern: str, timeout: float = 60) -> None:
    deadline = time.monotonic() + timeout
    while not list(path_glob.glob(pattern)) and time.monotonic() < deadline:
        time.sleep(0.1)


@pytest.mark.parametrize(("signum", "code"), [(signal.SIGINT, 130), (signal.SIGTERM, 143)])
def test_interrupted_sweep_is_one_line_and_resumes(tmp_path, signum, code, run_cli) -> None:
    """SIGINT or SIGTERM ends a sweep in one line, resumable; the sweep still joins the
    complete jobs of its directory into results.parquet (here one of an earlier sweep,
    whose table is removed first)."""
    sweep = tmp_path / "s"
    done = run_cli(tmp_path, "-m", "seed=7", *QUICK, f"hydra.sweep.dir={sweep}")
    assert done.returncode == 0, done.stderr
    (sweep / "results.parquet").unlink()
    command = [
        sys.executable,
        "-m",
        "gaitlab.cli",
        "-m",
        "seed=0-2",
        "progress=false",
        "optimizer.pop_size=10",
        f"hydra.sweep.dir={sweep}",
    ]
    env = {k: v for k, v in os.environ.items() if k != "HYDRA_FULL_ERROR"}
    proc = subprocess.Popen(
        [*command, "optimizer.generations=1000000"],  # no job can finish before the signal
        cwd=tmp_path,
        env=env,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    earlier = set(sweep.glob("*/.hydra"))
    deadline = time.monotonic() + 60
    while set(sweep.glob("*/.hydra")) == earlier and time.monotonic() < deadline:
        time.sleep(0.1)  # until a job of this sweep has started
    time.sleep(1.5)
    proc.send_signal(signum)
    out, err = proc.communicate(timeout=60)
    assert proc.returncode == code, err
    assert "Traceback" not in out + err
    assert err.strip().splitlines() == [
        "gaitlab: interrupted; 0 of 3 jobs complete, rerun the same command to resume"
    ]
    (failed,) = (sweep / "failed").glob("*.json")
    assert json.loads(failed.read_text())["error"] == "interrupted"
    assert len(list((sweep).glob("results/*.parquet"))) == 1
    assert pd.read_parquet(sweep / "results.parquet").seed.tolist() == [7]


def test_sweep_paths_of_a_job() -> None:
    paths = SweepPaths.of(Path("s"), "de-modified-seed3-abc")
    assert paths.results == Path("s/results/de-modified-seed3-abc.parquet")
    assert paths.failed == Path("s/failed/de-modified-seed3-abc.json")


def test_sweep_stops_launching_after_a_write_failure(tmp_path, run_cli) -> None:
    sweep = tmp_path / "s"
    sweep.mkdir()
    (sweep / "results").write_text("not a directory")  # every job's results write fails
    proc = run_cli(tmp_path, "-m", "seed=0-3", *QUICK, f"hydra.sweep.dir={sweep}")
    assert proc.returncode == 1 and "Traceback" not in proc.stdout + proc.stderr
    last = proc.stderr.strip().splitlines()[-1]
    assert last.startswith("gaitlab: error: stopped after a job could not write its files")
    assert proc.stderr.count("gaitlab: error:") == 1  # the job's own line is "job failed"
    assert last.endswith("3 of 4 jobs not run")
    assert "job 1 of 4 done (failed)" in proc.stdout
    assert "job 2 of 4" not in proc.stdout
    assert len(list(sweep.glob("failed/*.json"))) == 1


ENTRY_POINT_ROBOT = '''
from gaitlab.robot import PlanarBiped


class ShortShanks(PlanarBiped):
    """The paper's robot with a configurable shank: a ready-made robot from a plug-in."""

    def __init__(self, name: str = "ep_robot", shank: float = 0.06) -> None:
        mass = 1.0 / 12
        links = [("sole_to_ankle_roll", "foot", 0.026), ("ankle_roll_to_pitch", "foot", 0.04),
                 ("shank", "shank", shank), ("thigh", "thigh", 0.0645),
                 ("hip_pitch_to_roll", "pelvis", 0.0385), ("hip_roll_to_pelvis", "pelvis", 0.028)]
        leg = [{"name": n, "segment": s, "length": x, "mass": mass} for n, s, x in links]
        super().__init__(name=name, leg=leg, trunk_length=0.096, trunk_mass=0.4)
'''


def test_entry_point_robot_works_with_robot_choice(tmp_path, run_cli) -> None:
    # An installed distribution as importlib.metadata sees it: the package and its
    # dist-info with the entry point (what pip would write, without running pip).
    target = tmp_path / "site"
    (target / "gaitlab_ep_robot").mkdir(parents=True)
    (target / "gaitlab_ep_robot" / "__init__.py").write_text(ENTRY_POINT_ROBOT)
    info = target / "gaitlab_ep_robot-0.1.0.dist-info"
    info.mkdir()
    (info / "METADATA").write_text(
        "Metadata-Version: 2.1\nName: gaitlab-ep-robot\nVersion: 0.1.0\n"
    )
    (info / "entry_points.txt").write_text(
        "[gaitlab.robots]\nep_robot = gaitlab_ep_robot:ShortShanks\n"
    )
    env = {**os.environ, "PYTHONPATH": str(target)}
    env.pop("HYDRA_FULL_ERROR", None)
    command = [sys.executable, "-m", "gaitlab.cli", "task=evaluate", "robot=ep_robot"]
    run = subprocess.run(
        [*command, "robot.shank=0.062"], cwd=tmp_path, env=env, capture_output=True, text=True
    )
    assert run.returncode == 0, run.stderr
    (out,) = (tmp_path / "outputs" / "evaluate").iterdir()
    assert pd.read_parquet(out / "evaluation.parquet").robot.item() == "ep_robot"
    bad = subprocess.run(
        [*command, "robot.shank=-1"], cwd=tmp_path, env=env, capture_output=True, text=True
    )
    assert "length" in one_error_line(bad)


def test_sweeper_plugin_and_logging_config_are_shipped() -> None:
    """The wheel carries hydra_plugins/gaitlab_sweeper and conf/hydra/job_logging."""
    root = Path(__file__).resolve().parents[1]
    setuptools = tomllib.loads((root / "pyproject.toml").read_text())["tool"]["setuptools"]
    assert "hydra_plugins.gaitlab_sweeper" in setuptools["packages"]
    data = setuptools["package-data"]["gaitlab.conf"]
    assert any(fnmatch.fnmatch("hydra/job_logging/gaitlab.yaml", g) for g in data)
    assert not (root / "hydra_plugins" / "__init__.py").exists()  # a namespace package


def test_a_key_of_a_swept_group_is_set_with_double_plus(tmp_path, run_cli) -> None:
    plain = run_cli(tmp_path, "-m", "objective=sphere,rastrigin", "objective.dim=3")
    assert "++objective.dim=<value>" in one_error_line(plain)
    forced = run_cli(
        tmp_path, "-m", "objective=sphere,rastrigin", "++objective.dim=3", *QUICK,
        "hydra.sweep.dir=s",
    )  # fmt: skip
    assert forced.returncode == 0, forced.stderr
    results = pd.read_parquet(tmp_path / "s" / "results")
    assert sorted(results["objective"]) == ["rastrigin", "sphere"]


def test_list_piped_into_head_ends_quietly(tmp_path, monkeypatch) -> None:
    """``gaitlab task=list | head``: a reader that closed the pipe ends the listing, exit 0."""
    from gaitlab import cli

    class ClosedPipe:
        def __init__(self) -> None:
            self.file = open(tmp_path / "stdout", "w")  # noqa: SIM115 - a real descriptor

        def write(self, text: str) -> int:
            raise BrokenPipeError(32, "Broken pipe")

        def flush(self) -> None:
            pass

        def fileno(self) -> int:
            return self.file.fileno()

    monkeypatch.chdir(tmp_path)
    monkeypatch.setattr(sys, "stdout", ClosedPipe())
    with pytest.raises(SystemExit) as info:
        cli.main(["task=list"])
    assert info.value.code == 0


def test_help_lists_the_groups_not_the_whole_config(tmp_path, run_cli) -> None:
    done = run_cli(tmp_path, "--help")
    assert done.returncode == 0, done.stderr
    lines = done.stdout.splitlines()
    assert len(lines) <= 30, len(lines)
    assert any(line.startswith("optimizer: ") and "sade" in line for line in lines)
    assert "gaitlab task=config" in done.stdout and "== Config ==" not in done.stdout


def test_an_unknown_key_of_a_component_lists_its_keys(tmp_path, run_cli) -> None:
    line = one_error_line(run_cli(tmp_path, "optimizer.FF=1"))
    assert "cannot set optimizer.FF" in line
    assert "(pop_size, generations, learning_period, sigma" in line  # SaDE's keys


def _saved_configs(run_dir: Path) -> dict[str, str]:
    return {p.name: p.read_text() for p in sorted((run_dir / ".hydra").iterdir())}


def test_one_composition_saves_the_configs_of_hydras_two(tmp_path, run_cli, monkeypatch) -> None:
    """``composed_once`` composes a run's config once, not twice, and hands the run the
    config Hydra would compose the second time: the saved config, hydra config and
    overrides are the same text either way."""
    from hydra._internal.config_loader_impl import ConfigLoaderImpl

    from gaitlab import cli

    compositions = []
    load = ConfigLoaderImpl.load_configuration

    def counted(self, *args, **kwargs):
        compositions.append(self)
        return load(self, *args, **kwargs)

    monkeypatch.setattr(ConfigLoaderImpl, "load_configuration", counted)
    args = ("task=evaluate", "generator=original", "dt=0.02", "hydra.run.dir=run")
    assert run_cli(tmp_path, *args).returncode == 0
    assert len(compositions) == 1
    once = _saved_configs(tmp_path / "run")
    (tmp_path / "run").rename(tmp_path / "once")
    monkeypatch.setattr(cli, "composed_once", lambda multirun: contextlib.nullcontext())
    assert run_cli(tmp_path, *args).returncode == 0
    assert len(compositions) == 3  # Hydra's own: the mode's, then the run's
    assert _saved_configs(tmp_path / "run") == once
    assert "- hydra.mode=RUN" in once["hydra.yaml"] and "mode: RUN" in once["hydra.yaml"]


def test_a_config_that_sets_multirun_mode_still_sweeps(tmp_path, run_cli) -> None:
    """The mode is read from the composed config: an experiment with ``hydra.mode:
    MULTIRUN`` sweeps without ``-m``, with a swept value or without one."""
    experiments = tmp_path / "conf" / "experiment"
    experiments.mkdir(parents=True)
    (experiments / "sweep.yaml").write_text(
        "# @package _global_\nhydra:\n  mode: MULTIRUN\n"
        "optimizer:\n  generations: 2\n  pop_size: 6\n"
    )
    base = ("--config-dir", str(tmp_path / "conf"), "+experiment=sweep", "progress=false")
    swept = run_cli(tmp_path, *base, "seed=0,1", "hydra.sweep.dir=swept")
    assert swept.returncode == 0, swept.stderr
    assert len(list((tmp_path / "swept").glob("results/*.parquet"))) == 2
    single = run_cli(tmp_path, *base, "hydra.sweep.dir=single")
    assert single.returncode == 0, single.stderr
    assert len(list((tmp_path / "single").glob("results/*.parquet"))) == 1


def test_a_components_structured_config_is_made_when_hydra_first_loads_it() -> None:
    """The ConfigStore entry of a registered component holds its structured config, made on
    the first load (and then the same one), not at registration."""
    from hydra.core.config_store import ConfigStore
    from omegaconf import OmegaConf

    from gaitlab.config import _ComponentNode, register_configs, structured_config
    from gaitlab.optim import JDE

    register_configs()
    store = ConfigStore.instance()
    entry = store.repo["optimizer"]["jde.yaml"]
    assert isinstance(entry, _ComponentNode) and entry.component is JDE
    expected = OmegaConf.to_container(OmegaConf.structured(structured_config(JDE)))
    assert OmegaConf.to_container(store.load("optimizer/jde.yaml").node) == expected
    assert store.load("optimizer/jde.yaml").node is not entry.node  # a copy of the one made

    fresh = _ComponentNode("jde", "optimizer", JDE)
    assert fresh.made == {}
    assert fresh.node is fresh.node and list(fresh.made) == ["node"]
