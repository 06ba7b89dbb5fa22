"""Every configurable number is checked where it is declared; bad input is one line, exit 2.

The CLI is called in-process here (``gaitlab.cli.main``): bad input stops in gaitlab's
validation callback, before Hydra makes any directory, so each case takes milliseconds.
"""

from __future__ import annotations

import os
import shutil
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from omegaconf import OmegaConf

from gaitlab import cli
from gaitlab.errors import InvalidValue, UserError, check_number, one_line
from gaitlab.generators import ModifiedCPG
from gaitlab.objective import NONFINITE_SCORE, PaperObjective

PAPER_VECTOR = "[0.229,0.0257,0.0016,-0.3161,-0.0199,-0.0001,0.2892,0.0861,0.0004,-0.1786,0.0619]"


def cli_error(tmp_path: Path, monkeypatch, capsys, *args: str) -> str:
    """Run the CLI in-process; assert exit 2, one ``gaitlab: error:`` line, no files."""
    monkeypatch.chdir(tmp_path)
    with pytest.raises(SystemExit) as info:
        cli.main([*args, "hydra.run.dir=run"])
    assert info.value.code == 2
    captured = capsys.readouterr()
    lines = captured.err.strip().splitlines()
    assert len(lines) == 1, captured.err
    assert lines[0].startswith("gaitlab: error: "), lines[0]
    assert "Traceback" not in captured.err + captured.out
    assert not (tmp_path / "run").exists() and not (tmp_path / "outputs").exists()
    return lines[0]


# Each case: the command line and words the message must hold (key, value, what is allowed).
CASES = {
    "max_evaluations_huge": (
        ["task=optimize", "optimizer.max_evaluations=100000000000000000000"],
        ["optimizer.max_evaluations = 100000000000000000000", "[30, 1000000000000000]"],
    ),
    "link_length_nan": (["robot.leg.2.length=nan"], ["robot.leg.2.length = nan", "[0, 10] m"]),
    "link_length_inf": (["robot.leg.2.length=inf"], ["robot.leg.2.length = inf"]),
    "link_length_abc": (["robot.leg.0.length=abc"], ["robot.leg.0.length = 'abc'", "number"]),
    "link_mass_negative": (["robot.leg.1.mass=-1"], ["robot.leg.1.mass = -1", "[0, 1000] kg"]),
    "gravity_zero": (["robot.gravity=0"], ["robot.gravity = 0", "m/s^2"]),
    "trunk_mass_nan": (["robot.trunk_mass=nan"], ["robot.trunk_mass = nan"]),
    "fitness_weight_nan": (
        ["objective.fitness_weights=[nan,1]"],
        ["objective.fitness_weights[0] = nan", "finite numbers in [0, 1e+12]"],
    ),
    "constraint_weights_short": (
        ["objective.constraint_weights=[1,2]"],
        ["objective.constraint_weights", "2 values", "9 finite numbers"],
    ),
    "params_huge": (["params=[1e300,0,0,0,0,0,0,0,0,0,0]"], ["params[0] = 1e+300", "rad"]),
    "R_huge": (["R=[1e300,1,1,1]"], ["R[0] = 1e+300", "[0, 2]"]),
    "R_negative": (["R=[-1,-1,-1,-1]"], ["R[0] = -1", "[0, 2]"]),
    "swing_height_desired_nan": (
        ["objective.swing_height_desired=nan"],
        ["objective.swing_height_desired = nan", "null or"],
    ),
    "landing_tolerance_nan": (
        ["objective.landing_tolerance=nan"],
        ["objective.landing_tolerance = nan", "[0, 1] m"],
    ),
    "feasibility_tolerance_negative": (
        ["objective.feasibility_tolerance=-1"],
        ["objective.feasibility_tolerance = -1", "[0, 1]"],
    ),
    "safety_factor_abc": (
        ["objective.safety_factor=abc"],
        ["objective.safety_factor = 'abc'", "[0, 0.061) m"],
    ),
    "search_box_huge": (["objective.upper=1e300"], ["objective.upper = 1e+300"]),
    "seed_huge": (["seed=99999999999999999999"], ["seed = 99999999999999999999", "integer"]),
    "dt_deleted": (["~dt"], ["dt was deleted", "default 0.01"]),
    "optimizer_deleted": (["task=optimize", "~optimizer"], ["optimizer is missing", "sade"]),
    "unknown_key": (["+foo=1"], ["unknown config key 'foo'", "known keys:", "dt"]),
    "generator_t2_nan": (["generator.t2=nan"], ["generator.t2 = nan"]),
    "memory_limit_negative": (["memory_limit_gb=-1"], ["memory_limit_gb = -1", "null or"]),
    "non_ascii_run_dir": (["hydra.run.dir=outé"], ["cannot parse the override", "quote"]),
    "sade_sigma_inf": (
        ["task=optimize", "optimizer.sigma=inf"],
        ["optimizer.sigma = inf", "[0, 2]"],
    ),
    "de_F_nan": (
        ["task=optimize", "optimizer=de", "optimizer.F=nan"],
        ["optimizer.F = nan", "(0, 2]"],
    ),
    "jde_tau_inf": (
        ["task=step_lengths", "optimizer=jde", "optimizer.tau1=inf"],
        ["optimizer.tau1 = inf"],
    ),
    "fis_sigma_inf": (["task=walk", "mapper.sigma=inf"], ["mapper.sigma = inf"]),
    "walk_step_nan": (["task=walk", "walk.steps=[0.0,nan]"], ["walk.steps[1] = nan"]),
    "mappers_step_nan": (["task=mappers", "mappers.step=nan"], ["mappers.step = nan"]),
    "step_lengths_box_huge": (
        ["task=step_lengths", "step_lengths.lower=-1e308", "step_lengths.upper=1e308"],
        ["step_lengths.lower = -1e+308", "[0, 2]"],
    ),
    "step_lengths_box_empty": (
        ["task=step_lengths", "step_lengths.lower=0.5", "step_lengths.upper=0.5"],
        ["step_lengths.lower/upper", "lower < upper"],
    ),
    "report_seeds_zero": (["task=report", "report.seeds=0"], ["report.seeds = 0"]),
}


@pytest.mark.parametrize("case", list(CASES))
def test_bad_value_is_one_line(tmp_path, monkeypatch, capsys, case):
    args, words = CASES[case]
    task = [] if any(a.startswith("task=") for a in args) else ["task=evaluate"]
    line = cli_error(tmp_path, monkeypatch, capsys, *task, *args)
    for word in words:
        assert word in line, (word, line)


def test_input_files_are_checked_for_range(tmp_path, monkeypatch, capsys):
    base = tmp_path / "summary.parquet"
    row = {"generator": "modified", **{f"x{k}": 0.1 for k in range(1, 12)}, "x3": 1e308}
    pd.DataFrame([row]).to_parquet(base)
    line = cli_error(
        tmp_path, monkeypatch, capsys, "task=step_lengths", f"step_lengths.base={base}"
    )
    assert "x3 = 1e+308 in row 0" in line and "[-6.28319, 6.28319]" in line
    table = tmp_path / "table.parquet"
    R = {"R_hs_support": [1, 0.5], "R_ks_support": [1, np.nan]}
    pd.DataFrame(
        {"desired_step_length": [0.05, 0.0], **R, "R_hs_swing": 1, "R_ks_swing": 1}
    ).to_parquet(table)
    line = cli_error(tmp_path, monkeypatch, capsys, "task=mappers", f"mappers.table={table}")
    assert "R_ks_support = null in row 1" in line and "[0, 2]" in line


def test_malformed_robot_yaml_is_one_line(tmp_path, monkeypatch, capsys):
    conf = tmp_path / "conf"
    shutil.copytree(cli.config_dir(), conf)
    (conf / "robot" / "broken.yaml").write_text("name: broken\nleg: [\n  - {name: a\n")
    monkeypatch.setattr(cli, "config_dir", lambda: conf)
    monkeypatch.setattr("gaitlab.config.config_dir", lambda: conf)
    line = cli_error(tmp_path, monkeypatch, capsys, "task=evaluate", "robot=broken")
    assert "broken.yaml: invalid YAML" in line and "line 3 column 3" in line


def test_robot_yaml_with_a_text_length(tmp_path):
    from gaitlab.tasks.common import build

    robot = OmegaConf.load(cli.config_dir() / "robot" / "kondo_khr3hv.yaml")
    robot.leg[2].length = "abc"
    with pytest.raises(UserError, match=r"^robot.leg.2.length = 'abc'; allowed: a finite number"):
        build(robot, "robot")


def test_analyze_by_refuses_outcome_columns():
    from gaitlab.sweepdata import AnalysisInputError, check_by

    runs = pd.DataFrame({"optimizer": ["de"], "generator": ["modified"], "score": [1.0]})
    with pytest.raises(AnalysisInputError, match="'score' is an outcome, not a run-describing"):
        check_by(runs, ["score"])


def test_check_number():
    assert check_number("k", 3, 1, 5, integer=True) == 3
    assert check_number("k", None, optional=True) is None
    for bad in (True, "1", float("nan"), float("inf"), 0.5, 7):
        with pytest.raises(InvalidValue, match=r"^k = .*; allowed: an integer in \[1, 5\]$"):
            check_number("k", bad, 1, 5, integer=True)
    with pytest.raises(InvalidValue, match=r"allowed: a finite number in \(0, 1\) s$"):
        check_number("k", 1.0, 0, 1, low_open=True, high_open=True, unit="s")


def test_one_line_of_os_errors():
    error = PermissionError(13, "Permission denied", "/x/results")
    assert one_line(error) == (
        "/x/results: Permission denied (no permission to write there; choose another directory)"
    )


def test_nonfinite_gait_is_flagged_infeasible_with_a_finite_score(robot, paper_modified):
    objective = PaperObjective(robot, ModifiedCPG())
    X = np.stack([paper_modified, np.full(11, np.nan), paper_modified])
    terms = objective.evaluate(X)
    assert terms["finite"].tolist() == [True, False, True]
    assert terms["feasible"].tolist() == [True, False, True]
    assert terms["score"][1] == NONFINITE_SCORE
    for key, values in terms.items():
        assert np.all(np.isfinite(values.astype(float))), key
    np.testing.assert_array_equal(
        terms["score"][[0, 2]], objective.evaluate(paper_modified)["score"][0]
    )


# -- config files are data ----------------------------------------------------------------

PROBE_MODULE = "gaitlab_probe_target"

HOSTILE_TARGETS = {
    "robot": f"_target_: {PROBE_MODULE}.spawn\ncmd: [touch, MARKER]\n",
    "optimizer": "_target_: distutils.spawn.spawn\ncmd: [touch, MARKER]\n",
    "generator": "_target_: builtins.open\nfile: MARKER\nmode: w\n",
    "mapper": f"_target_: {PROBE_MODULE}.s\n",
    "objective": "_target_: shutil.copyfile\nsrc: /etc/hostname\ndst: MARKER\n",
    "robot_nested": None,  # a registered class whose argument is another call
}


@pytest.mark.parametrize("group", list(HOSTILE_TARGETS))
def test_a_config_file_builds_only_registered_components(tmp_path, monkeypatch, capsys, group):
    """A component config under --config-dir may only name registered components: any other
    ``_target_`` is one line naming the key, and its module is never imported."""
    marker = tmp_path / "marker"
    (tmp_path / f"{PROBE_MODULE}.py").write_text(
        f"open({str(marker)!r}, 'w').close()\ns = 'imported'\n"
        "def spawn(cmd):\n    open(cmd[1], 'w').close()\n"
    )
    monkeypatch.syspath_prepend(str(tmp_path))
    conf = tmp_path / "extra"
    text = HOSTILE_TARGETS[group]
    if text is None:
        group = "robot"
        robot = OmegaConf.load(cli.config_dir() / "robot" / "kondo_khr3hv.yaml")
        robot.trunk_mass = {"_target_": f"{PROBE_MODULE}.spawn", "cmd": ["touch", "MARKER"]}
        text = OmegaConf.to_yaml(robot)
        key = "robot.trunk_mass._target_"
    else:
        key = f"{group}._target_"
    (conf / group).mkdir(parents=True)
    (conf / group / "hostile.yaml").write_text(text.replace("MARKER", str(marker)))
    task = "task=mappers" if group == "mapper" else "task=evaluate"
    if group == "optimizer":
        task = "task=optimize"
    line = cli_error(
        tmp_path, monkeypatch, capsys, "--config-dir", str(conf), task, f"{group}=hostile"
    )
    assert f"{key} = " in line and "is not a registered component" in line, line
    assert not marker.exists()
    assert PROBE_MODULE not in sys.modules


@pytest.mark.parametrize(
    ("value", "words"),
    [
        # a resolver that makes a node with a _target_ from a string
        (
            "'${oc.create:{_target_: os.mkdir, _args_: [MARKER]}}'",
            "robot.name._target_ = 'os.mkdir' is not a registered component",
        ),
        # an escaped interpolation: a string that instantiate would resolve once more
        (
            "'\\${oc.create:{_target_: os.mkdir, _args_: [MARKER]}}'",
            "robot.name = '${oc.create:",
        ),
    ],
)
def test_a_resolver_cannot_make_a_component_config_build_anything_else(
    tmp_path, monkeypatch, capsys, value, words
):
    marker = tmp_path / "marker"
    (tmp_path / "extra" / "robot").mkdir(parents=True)
    (tmp_path / "extra" / "robot" / "hostile.yaml").write_text(
        f"defaults:\n  - kondo_khr3hv\n  - _self_\nname: {value.replace('MARKER', str(marker))}\n"
    )
    args = ["--config-dir", str(tmp_path / "extra"), "task=evaluate", "robot=hostile"]
    line = cli_error(tmp_path, monkeypatch, capsys, *args)
    assert words in line, line
    assert not marker.exists()


@pytest.mark.parametrize("where", ["config dir", "command line"])
def test_a_component_value_never_reads_the_environment(tmp_path, monkeypatch, capsys, where):
    """``${oc.env:NAME}`` in a component's config would put the variable's value into the
    run's files (the robot's name into evaluation.parquet): one line, nothing written."""
    monkeypatch.setenv("GAITLAB_PROBE_SECRET", "s3cret")
    args = ["task=evaluate"]
    if where == "config dir":
        (tmp_path / "extra" / "robot").mkdir(parents=True)
        (tmp_path / "extra" / "robot" / "env.yaml").write_text(
            "defaults:\n  - kondo_khr3hv\n  - _self_\nname: ${oc.env:GAITLAB_PROBE_SECRET}\n"
        )
        args += ["--config-dir", str(tmp_path / "extra"), "robot=env"]
    else:
        args += ["robot.name=${oc.env:GAITLAB_PROBE_SECRET}"]
    line = cli_error(tmp_path, monkeypatch, capsys, *args)
    assert "robot.name reads the environment variable GAITLAB_PROBE_SECRET" in line, line
    assert "s3cret" not in line


@pytest.mark.parametrize(
    "args",
    [
        ["seed=${oc.env:GAITLAB_PROBE_SEED}"],  # a top-level value
        ["seed=${oc.env:GAITLAB_PROBE_SEED}", "robot.name=robot${seed}"],  # and through it
        ["+experiment=from_environment"],  # a config dir's value that interpolates one
        ["-m", "seed=${oc.env:GAITLAB_PROBE_SEED},1"],  # a sweep's value
        ["-m", "seed=0,1", "++optimizer.pop_size=${oc.env:GAITLAB_PROBE_SEED}"],  # a sweep's key
        ["-m", "+experiment=sweeper_params"],  # the sweeper's params: each job's overrides
        ["-m", "seed=0,1", "+hydra.sweeper.params.source=\\${oc.env:GAITLAB_PROBE_SEED}"],
    ],
)
def test_no_value_reads_the_environment_however_indirectly(tmp_path, monkeypatch, capsys, args):
    monkeypatch.setenv("GAITLAB_PROBE_SEED", "731")
    (tmp_path / "extra" / "experiment").mkdir(parents=True)
    (tmp_path / "extra" / "experiment" / "from_environment.yaml").write_text(
        "# @package _global_\nseed: ${oc.env:GAITLAB_PROBE_SEED}\nrobot:\n  name: r${seed}\n"
    )
    (tmp_path / "extra" / "experiment" / "sweeper_params.yaml").write_text(
        "# @package _global_\nhydra:\n  sweeper:\n    params:\n      seed: 0-1\n"
        "      robot.name: ${oc.env:GAITLAB_PROBE_SEED}\n"
    )
    line = cli_error(
        tmp_path, monkeypatch, capsys, "--config-dir", str(tmp_path / "extra"), "task=evaluate",
        *args,
    )  # fmt: skip
    assert "reads the environment" in line and "GAITLAB_PROBE_SEED" in line, line
    assert "731" not in line
    assert not (tmp_path / "outputs").exists() and not (tmp_path / "multirun").exists()


def test_an_escaped_interpolation_in_a_sweep_is_text_not_an_environment_read(tmp_path, run_cli):
    """``\\${oc.env:NAME}`` is Hydra's escape: the text itself (here a path that does not
    exist, which is the job's to report), never the variable's value."""
    proc = run_cli(tmp_path, "-m", "task=evaluate", "source=x\\${oc.env:HOME}", "seed=0,1")
    assert "reads the environment" not in proc.stderr, proc.stderr
    assert "source x${oc.env:HOME}: no such file" in proc.stderr, proc.stderr


@pytest.mark.parametrize(
    "args, key",
    [
        (["task=simulate", "simulate.sweeps=['sw\udcff']"], "simulate.sweeps[0]"),
        (["task=simulate", "simulate.source='sw\udcff'"], "simulate.source"),
        (["task=analyze", "analyze.sweeps=['sw\udcff']"], "analyze.sweeps[0]"),
        (["task=step_lengths", "step_lengths.base='sw\udcff/x'"], "step_lengths.base"),
        (["task=evaluate", "source='sw\udcff'"], "source"),
        (["-m", "task=evaluate", "source='sw\udcff'", "seed=0,1"], "source"),
    ],
)
def test_a_value_that_is_no_utf8_text_is_one_line(tmp_path, monkeypatch, capsys, args, key):
    """A command line's bytes that are not UTF-8 (a directory with a Latin-1 name) reach
    Python as lone surrogates, which no file of the run can hold (pyarrow's traceback)."""
    (tmp_path / os.fsdecode(b"sw\xff")).mkdir()
    line = cli_error(tmp_path, monkeypatch, capsys, *args)
    assert f"{key} = " in line and "is not UTF-8 text; allowed: UTF-8 text" in line, line


def test_a_sweepers_params_are_checked_as_the_command_lines_values(tmp_path, monkeypatch, capsys):
    """The sweeper's params make jobs as the command line's values do: a bad one stops the
    sweep before any job runs (the good jobs had run and written their results)."""
    args = ["-m", "+hydra.sweeper.params.seed=0-1", "+hydra.sweeper.params.dt='0.01,nan'"]
    line = cli_error(tmp_path, monkeypatch, capsys, *args)
    assert "dt = nan; allowed: a finite number in (0, 0.5] s" in line, line
    assert not (tmp_path / "multirun").exists()


@pytest.mark.parametrize("value", ["0", "-1", "nan"])
def test_a_swept_dt_out_of_range_is_named_by_the_schema(tmp_path, monkeypatch, capsys, value):
    """A sweep's second dt is held to dt's range before the components' estimates, which
    divide by it."""
    line = cli_error(tmp_path, monkeypatch, capsys, "-m", f"dt=0.01,{value}")
    assert f"dt = {float(value)}; allowed: a finite number in (0, 0.5] s" in line, line
    assert not (tmp_path / "multirun").exists()


def test_a_mapping_value_for_a_hydra_mapping_is_one_line(tmp_path, monkeypatch, capsys):
    """``hydra.sweeper.params={seed:0-1}`` merges into an empty mapping, which takes no new
    keys that way (OmegaConf's struct mode): one line naming the way that adds one."""
    line = cli_error(tmp_path, monkeypatch, capsys, "-m", "hydra.sweeper.params={seed:0-1}")
    assert (
        "'seed' is not a key of hydra.sweeper.params; allowed: +hydra.sweeper.params.seed" in line
    )
    line = cli_error(tmp_path, monkeypatch, capsys, "optimizer={FF:1}")
    assert "'FF' is not a key of optimizer; allowed: a key of optimizer (pop_size" in line


@pytest.mark.parametrize(
    "override, words",
    [
        ("optimizer._target_=os.getpid", "optimizer._target_ = 'os.getpid' is not a registered"),
        ("++optimizer._args_=[1]", "optimizer._args_ is an instantiation key"),
        ("++mapper._recursive_=false", "mapper._recursive_ is an instantiation key"),
        ("++analyze._target_=os.getpid", "analyze._target_ = 'os.getpid' is not a registered"),
        ("++search._target_=os.getpid", "search._target_ = 'os.getpid' is not a registered"),
    ],
)
def test_a_component_the_task_does_not_build_is_checked_too(
    tmp_path, monkeypatch, capsys, override, words
):
    """task=evaluate builds no optimiser or mapper, yet its config (written into the run's
    files) may not name code: one line, nothing written."""
    line = cli_error(tmp_path, monkeypatch, capsys, "task=evaluate", override)
    assert words in line, line


def test_a_config_dir_reached_through_a_link_is_checked_too(tmp_path, monkeypatch, capsys):
    """A config group that is a symbolic link to a directory is read by Hydra as any other:
    its YAML files are checked alike (a file nested 5000 deep gave a RecursionError)."""
    real = tmp_path / "real"
    real.mkdir()
    (real / "deep.yaml").write_text("_target_: gaitlab.optim.de.DE\na: " + "[" * 500 + "]" * 500)
    (tmp_path / "extra").mkdir()
    (tmp_path / "extra" / "optimizer").symlink_to(real)
    (tmp_path / "extra" / "loop").symlink_to(tmp_path / "extra")  # a cycle ends
    args = ["--config-dir", str(tmp_path / "extra"), "task=evaluate", "optimizer=deep"]
    line = cli_error(tmp_path, monkeypatch, capsys, *args)
    assert "deep.yaml: mappings and lists nested more than 100 levels deep" in line, line


def test_a_defaults_list_that_includes_itself_is_one_line(tmp_path, monkeypatch, capsys):
    (tmp_path / "extra" / "optimizer").mkdir(parents=True)
    (tmp_path / "extra" / "optimizer" / "a.yaml").write_text(
        "defaults:\n  - b\n_target_: gaitlab.optim.de.DE\n"
    )
    (tmp_path / "extra" / "optimizer" / "b.yaml").write_text("defaults:\n  - a\n")
    args = ["--config-dir", str(tmp_path / "extra"), "task=evaluate", "optimizer=a"]
    line = cli_error(tmp_path, monkeypatch, capsys, *args)
    assert "a defaults list that includes itself" in line, line


@pytest.mark.parametrize("key", ["_partial_", "_args_", "_recursive_", "_convert_"])
def test_hydras_other_instantiation_keys_are_one_line(tmp_path, monkeypatch, capsys, key):
    (tmp_path / "extra" / "robot").mkdir(parents=True)
    value = "[1]" if key == "_args_" else ("all" if key == "_convert_" else "true")
    (tmp_path / "extra" / "robot" / "odd.yaml").write_text(
        f"defaults:\n  - kondo_khr3hv\n  - _self_\n{key}: {value}\n"
    )
    args = ["--config-dir", str(tmp_path / "extra"), "task=evaluate", "robot=odd"]
    line = cli_error(tmp_path, monkeypatch, capsys, *args)
    assert f"robot.{key} is an instantiation key of Hydra's" in line, line


def test_a_registered_component_may_be_named_by_another_path_of_it():
    from gaitlab.components import registered_target
    from gaitlab.generators import ModifiedCPG

    assert registered_target("gaitlab.generators.ModifiedCPG") is ModifiedCPG
    assert registered_target("gaitlab.generators.modified.ModifiedCPG") is ModifiedCPG
    assert registered_target("gaitlab.generators.np") is None
    assert registered_target("os.system") is None


def _summary_row(**values: float) -> dict:
    row = {"optimizer": "sade", "generator": "modified", "seed": 0, "config_hash": "ab"}
    row.update({f"x{k + 1}": v for k, v in enumerate(ModifiedCPG.paper_params)})
    row.update(score=-1163.9, f1=0.0176, f2=0.037)
    row.update(values)
    return row


@pytest.mark.parametrize(
    "source, values, words",
    [
        ("sweep", {"x1": 1e308}, "x1 = 1e+308 in row 0"),
        ("sweep", {"x2": float("nan")}, "x2 = null in row 0"),
        ("summary", {"score": float("inf")}, "score = inf in row 0"),
    ],
)
def test_evaluate_source_is_checked_like_every_table(
    tmp_path, monkeypatch, capsys, source, values, words
):
    """source= a sweep directory goes through the same checked reader as a summary.parquet."""
    results = tmp_path / "sweep" / "results"
    results.mkdir(parents=True)
    table = results / "sade-modified-seed0-ab.parquet"
    pd.DataFrame([_summary_row(**values)]).to_parquet(table)
    given = tmp_path / "sweep" if source == "sweep" else table
    line = cli_error(tmp_path, monkeypatch, capsys, "task=evaluate", f"source={given}")
    assert words in line, line


def test_simulate_source_R_is_checked(tmp_path, monkeypatch, capsys):
    pytest.importorskip("mujoco")
    table = tmp_path / "step_lengths.parquet"
    row = _summary_row(desired_step_length=0.04, R_hs_support=5.0)
    row.update(R_ks_support=1.0, R_hs_swing=1.0, R_ks_swing=1.0)
    pd.DataFrame([row]).to_parquet(table)
    line = cli_error(tmp_path, monkeypatch, capsys, "task=simulate", f"simulate.source={table}")
    assert "R_hs_support = 5.0 in row 0" in line and "[0, 2]" in line, line


# -- every exception while validating ends in one line ---------------------------------------


def test_any_exception_while_validating_is_one_line(tmp_path, monkeypatch, capsys):
    """Hydra would turn a callback's exception into a warning and run the job; gaitlab's
    callback ends the command with one line instead, before any directory exists."""
    from gaitlab.tasks import validation

    def broken(cfg):
        raise TypeError("an input no check foresaw")

    monkeypatch.setattr(validation, "prepare", broken)
    line = cli_error(tmp_path, monkeypatch, capsys, "task=evaluate")
    assert line == "gaitlab: error: TypeError: an input no check foresaw"


def _deep_json(tmp_path: Path) -> str:
    path = tmp_path / "deep.json"
    path.write_text("[" * 100_000 + "]" * 100_000)
    return str(path)


def _fifo(tmp_path: Path) -> str:
    path = tmp_path / "fifo.parquet"
    os.mkfifo(path)
    return str(path)


HOSTILE_INPUT = {
    "init_pop_factor_overflow": (
        lambda _: ["optimizer=lshade", "optimizer.init_pop_factor=1e308"],
        "optimizer.init_pop_factor: LSHADE's initial population of inf",
    ),
    "lshade_over_budget": (
        lambda _: ["optimizer=lshade", "optimizer.final_pop_size=100000"],
        "optimizer.final_pop_size: final_pop_size 100000 (the least initial population) exceeds",
    ),
    "benchmark_dim_memory": (
        lambda _: ["objective=sphere", "objective.dim=100000000"],
        "objective.dim=100000000 needs about",
    ),
    "sweep_of_1e8_jobs": (lambda _: ["-m", "seed=0-99999999"], "more than 100000 jobs"),
    "mapper_file_device": (
        lambda _: ["task=walk", "walk.mapper_file=/dev/zero"],
        "not a regular file",
    ),
    "mapper_file_fifo": (
        lambda tmp: ["task=walk", f"walk.mapper_file={_fifo(tmp)}"],
        "not a regular file",
    ),
    "mapper_file_deep_json": (
        lambda tmp: ["task=walk", f"walk.mapper_file={_deep_json(tmp)}"],
        "JSON nested too deeply",
    ),
    "base_fifo": (
        lambda tmp: ["task=step_lengths", f"step_lengths.base={_fifo(tmp)}"],
        "not a regular file",
    ),
}


@pytest.mark.parametrize("case", list(HOSTILE_INPUT))
def test_hostile_input_is_one_line(tmp_path, monkeypatch, capsys, case):
    make, words = HOSTILE_INPUT[case]
    line = cli_error(tmp_path, monkeypatch, capsys, *make(tmp_path))
    assert words in line, line


#: About 1 KB of YAML standing for 9^9 values: nine levels of nine aliases of the one below.
ALIAS_BOMB = "\n".join(
    ['a: &a ["lol", "lol", "lol", "lol", "lol", "lol", "lol", "lol", "lol"]']
    + [
        f"{b}: &{b} [{', '.join([f'*{a}'] * 9)}]"
        for a, b in zip("abcdefgh", "bcdefghi", strict=True)
    ]
)


@pytest.mark.parametrize(
    "text, words",
    [
        ("", "robot is a mapping without _target_"),
        ("- 1\n", "robot is a list"),
        ("false\n", "a config file holds a bool"),
        (b"\xff\xfe_target_: x\n", "odd.yaml: not UTF-8 text"),
        # block and flow nesting, within libyaml's limit and past it (Hydra's loader recurses)
        ("".join("  " * k + f"k{k}:\n" for k in range(300)), "nested more than 100 levels"),
        ("a: " + "[" * 150 + "]" * 150 + "\n", "nested more than 100 levels"),
        ("a: " + "[" * 5000 + "]" * 5000 + "\n", "nested more than 100 levels"),
        (ALIAS_BOMB, "more than 100,000 values once its aliases are expanded"),
    ],
)
def test_an_empty_list_binary_or_deep_robot_yaml_is_one_line(
    tmp_path, monkeypatch, capsys, text, words
):
    (tmp_path / "extra" / "robot").mkdir(parents=True)
    odd = tmp_path / "extra" / "robot" / "odd.yaml"
    odd.write_bytes(text if isinstance(text, bytes) else text.encode())
    args = ["--config-dir", str(tmp_path / "extra"), "task=evaluate", "robot=odd"]
    line = cli_error(tmp_path, monkeypatch, capsys, *args)
    assert words in line, line


@pytest.mark.parametrize("how", ["override", "added", "primary config"])
def test_a_search_path_directory_is_held_to_the_config_dirs_limits(
    tmp_path, monkeypatch, capsys, how
):
    """A directory on ``hydra.searchpath`` (from the command line, or from a config file's
    own ``hydra.searchpath``) is a config directory: an alias bomb there is refused in one
    line, not loaded (which hung, ignoring SIGINT)."""
    (tmp_path / "sp" / "optimizer").mkdir(parents=True)
    bomb = ALIAS_BOMB + "\n_target_: gaitlab.optim.de.DE\n"
    (tmp_path / "sp" / "optimizer" / "bomb.yaml").write_text(bomb)
    entry = f"file://{tmp_path / 'sp'}"
    if how == "primary config":
        (tmp_path / "mine").mkdir()
        primary = f"defaults:\n  - config\n  - _self_\nhydra:\n  searchpath:\n    - {entry}\n"
        (tmp_path / "mine" / "mine.yaml").write_text(primary)
        args = ["--config-dir", str(tmp_path / "mine"), "--config-name", "mine"]
    else:
        args = [f"{'+' if how == 'added' else ''}hydra.searchpath=[{entry}]"]
    line = cli_error(tmp_path, monkeypatch, capsys, *args, "optimizer=bomb", "task=evaluate")
    assert "bomb.yaml: more than 100,000 values once its aliases are expanded" in line, line


def test_every_shipped_component_config_names_a_registered_component():
    from gaitlab.components import check_targets

    files = sorted(cli.config_dir().glob("*/*.yaml"))
    checked = 0
    for path in files:
        node = OmegaConf.load(path)
        if OmegaConf.is_dict(node) and "_target_" in node:
            check_targets(node, path.parent.name)
            checked += 1
    assert checked >= 10


def test_a_fifo_in_a_config_dir_is_one_line(tmp_path, monkeypatch, capsys):
    (tmp_path / "extra" / "robot").mkdir(parents=True)
    os.mkfifo(tmp_path / "extra" / "robot" / "pipe.yaml")  # Hydra would wait on it for ever
    args = ["--config-dir", str(tmp_path / "extra"), "task=evaluate", "robot=pipe"]
    line = cli_error(tmp_path, monkeypatch, capsys, *args)
    assert "pipe.yaml: not a regular file" in line, line


@pytest.mark.parametrize(
    ("args", "words"),
    [
        # ++ adds the key, so the component's constructor is what refuses it
        (
            ["optimizer=de", "++optimizer.FF=0.5"],
            "optimizer.FF is not a key of DE; allowed: F, CR, pop_size, generations,",
        ),
        (["++generator.foo=1"], "generator.foo is not a key of ModifiedCPG; allowed: t2, t3,"),
        # the objective's robot, generator and dt are gaitlab's to pass, not config keys
        (["++objective.foo=1"], "objective.foo is not a key of PaperObjective; allowed: desired"),
        # a sweep switching the group: the keys of the options it switches to
        (
            ["-m", "optimizer=de,sade", "optimizer.FF=0.5"],
            "cannot set optimizer.FF: no optimizer of the sweep takes FF; allowed: de: F, CR, "
            "pop_size, generations, max_evaluations, init_low, init_high, constraints, polish, "
            "restart_spread; sade: pop_size,",
        ),
        (
            ["-m", "optimizer=de,sade", "optimizer.F=0.5"],
            "allowed: ++optimizer.F=<value>, which sets it in each job (taken by de; not by sade)",
        ),
        (
            ["-m", "optimizer=de,sade", "++optimizer.FF=0.5"],
            "optimizer.FF is not a key of DE; allowed: F, CR,",
        ),
    ],
)
def test_a_key_a_component_does_not_take_lists_those_it_does(
    tmp_path, monkeypatch, capsys, args, words
):
    line = cli_error(tmp_path, monkeypatch, capsys, *args)
    assert words in line and "TypeError" not in line, line


#: Sweeps whose last value alone is out of range, by section: a top-level number, a list,
#: a key of a dict section (each value is checked with the other sections read once).
LAST_VALUE_BAD = {
    "seed": ("seed=" + ",".join(map(str, range(500))) + ",-1", "seed = -1; allowed: an integer"),
    "progress_every": ("progress_every=1,5,0", "progress_every = 0"),
    "R": ("R=[1,1,1,1],[-1,1,1,1]", "R[0] = -1"),
    "step_lengths.upper": ("step_lengths.upper=0.5,0.9,-0.5", "step_lengths.upper = -0.5"),
}


@pytest.mark.parametrize("case", list(LAST_VALUE_BAD))
def test_sweep_with_a_bad_last_value_is_refused_before_any_job(
    tmp_path, monkeypatch, capsys, case
) -> None:
    sweep, words = LAST_VALUE_BAD[case]
    line = cli_error(tmp_path, monkeypatch, capsys, "-m", sweep, "hydra.sweep.dir=sweep")
    assert words in line, line
    assert not (tmp_path / "sweep").exists()


def test_a_single_run_prepares_its_task_once_as_its_job_would(tmp_path, monkeypatch) -> None:
    """The callback's checks build the components and hand them to the job: one prepare a
    run, under the run's own Hydra config (its overrides name the record's columns)."""
    from gaitlab.tasks import optimize

    calls = []
    original = optimize.prepare
    monkeypatch.setattr(optimize, "prepare", lambda cfg: calls.append(cfg) or original(cfg))
    code, _, err = cli.run_captured(tmp_path, ["optimizer.generations=2", "hydra.run.dir=run"])
    assert code == 0, err
    assert len(calls) == 1
    summary = pd.read_parquet(tmp_path / "run" / "summary.parquet")
    assert summary["optimizer.generations"].tolist() == [2]
