"""objective=mujoco: the simulated walk as the score, batched playbacks, and its replay."""

from __future__ import annotations

import json
import sys

import numpy as np
import pandas as pd
import pytest

from gaitlab.generators import ModifiedCPG
from gaitlab.tasks.common import load_robot
from gaitlab.terms import SIMULATED

pytest.importorskip("mujoco")
from gaitlab.sim.objective import MujocoObjective  # noqa: E402
from gaitlab.sim.playback import SimSettings, simulate, steady_reference  # noqa: E402

ROBOT = load_robot()
PAPER = np.array(ModifiedCPG.paper_params)
#: A short search: one cycle, a small population.
SHORT = (
    "objective=mujoco",
    "objective.cycles=1",
    "optimizer.pop_size=6",
    "optimizer.generations=2",
)


def assert_refused(proc, message: str, out) -> None:
    """Exit 2, one line of stderr that says ``message``, and ``out`` not written."""
    assert proc.returncode == 2, proc.stderr
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and message in lines[0], proc.stderr
    assert not out.exists()


@pytest.fixture(scope="module")
def candidates() -> np.ndarray:
    rng = np.random.default_rng(3)
    return np.vstack([PAPER + 0.03 * rng.standard_normal((3, 11)), PAPER, rng.uniform(-1, 1, 11)])


def test_playbacks_do_not_depend_on_batch_order_or_threads(candidates):
    two = MujocoObjective(ROBOT, ModifiedCPG(), cycles=1, threads=2).evaluate(candidates)
    one = MujocoObjective(ROBOT, ModifiedCPG(), cycles=1, threads=1)
    alone = one.evaluate(candidates[3:4])
    reversed_ = one.evaluate(candidates[::-1])
    np.testing.assert_array_equal(two["distance"][::-1], reversed_["distance"])
    assert two["distance"][3] == alone["distance"][0]
    assert two["walked"][3] and not two["walked"][4]  # the paper's gait walks, a random one not


def test_score_is_the_weighted_simulated_terms_and_feasible_is_walked(candidates):
    objective = MujocoObjective(ROBOT, ModifiedCPG(), cycles=1)
    terms = objective.evaluate(candidates)
    expected = sum(objective.weights[k] * terms[k] for k in SIMULATED)
    np.testing.assert_allclose(terms["score"], expected, rtol=1e-12)
    np.testing.assert_array_equal(terms["feasible"], terms["walked"])
    assert (terms["violation"][terms["walked"]] == 0).all()
    assert (terms["violation"][~terms["walked"]] > 0).all()
    assert terms["fall_share"][4] > 0.5 and terms["fell"][4]  # the random gait falls early


def test_the_objective_plays_what_task_simulate_plays():
    objective = MujocoObjective(ROBOT, ModifiedCPG(), cycles=1, timestep=0.0005)
    terms = objective.evaluate(PAPER[None])
    reference = steady_reference(ROBOT, ModifiedCPG(), PAPER, None, 1, 0.0005)
    result = simulate(ROBOT, reference, SimSettings(timestep=0.0005, ensemble=1))
    assert terms["distance"][0] == result.summary["distance"]


def test_an_ensemble_scores_its_worst_member():
    worst = MujocoObjective(ROBOT, ModifiedCPG(), cycles=1, ensemble=3)
    (playback,) = worst.playbacks(PAPER[None])
    members = [worst._score(row) for row in playback["members"]]
    assert len(set(members)) == 3  # the perturbed members differ
    assert worst.evaluate(PAPER[None])["score"][0] == max(members)
    median = MujocoObjective(ROBOT, ModifiedCPG(), cycles=1, ensemble=3, quantile=0.5)
    assert median.evaluate(PAPER[None])["score"][0] == np.median(members)


def test_a_search_records_its_walk_and_task_simulate_replays_it(tmp_path, run_cli):
    proc = run_cli(tmp_path, *SHORT, "optimizer=de", "hydra.run.dir=search")
    assert proc.returncode == 0, proc.stderr
    summary = pd.read_parquet(tmp_path / "search" / "summary.parquet")
    row = summary.iloc[0]
    assert row["objective"] == "mujoco"
    for key in ("distance", "distance_ratio", "fell", "walked", *SIMULATED):
        assert key in summary.columns
    assert bool(row["feasible"]) == bool(row["walked"])
    recorded = json.loads(row["simulation_settings"])
    assert recorded["cycles"] == 1 and recorded["timestep"] == 0.0005
    proc = run_cli(
        tmp_path,
        "task=simulate",
        "simulate.source=search/summary.parquet",
        "simulate.figures=false",
        "simulate.animation=false",
        "hydra.run.dir=replay",
    )
    assert proc.returncode == 0, proc.stderr
    replay = pd.read_parquet(tmp_path / "replay" / "simulation_summary.parquet").iloc[0]
    assert abs(replay["distance"] - row["distance"]) <= 1e-9
    assert bool(replay["walked"]) == bool(row["walked"])


@pytest.mark.parametrize(
    ("override", "message"),
    [
        ("objective.threads=0", "threads must be an integer >= 1"),
        ("objective.ensemble=0", "ensemble must be a whole number in [1, 100]"),
        ("objective.timestep=0.004", "allow_coarse_timestep"),
        ("objective.weights=[1,1,1,1,1,-1]", "weights"),
        ("objective.weights=[1,1,1,1,1,.nan]", "weights"),
        ("objective.quantile=0", "quantile"),
    ],
)
def test_bad_settings_are_one_line_and_write_nothing(tmp_path, run_cli, override, message):
    proc = run_cli(tmp_path, *SHORT, override, "hydra.run.dir=out")
    assert_refused(proc, message, tmp_path / "out")


def test_a_recorded_setting_that_is_not_simulate_s_is_refused(tmp_path, run_cli):
    proc = run_cli(tmp_path, *SHORT, "hydra.run.dir=search")
    assert proc.returncode == 0, proc.stderr
    summary = pd.read_parquet(tmp_path / "search" / "summary.parquet")
    summary["simulation_settings"] = json.dumps({"sweeps": ["elsewhere"]})
    summary.to_parquet(tmp_path / "edited.parquet")
    proc = run_cli(tmp_path, "task=simulate", "simulate.source=edited.parquet", "hydra.run.dir=r")
    assert_refused(
        proc, "simulation_settings is not a JSON object of simulate keys", tmp_path / "r"
    )


def test_a_simulate_key_on_the_command_line_wins_over_the_recorded_one(tmp_path, run_cli):
    proc = run_cli(tmp_path, *SHORT, "hydra.run.dir=search")
    assert proc.returncode == 0, proc.stderr
    proc = run_cli(
        tmp_path,
        "task=simulate",
        "simulate.source=search/summary.parquet",
        "simulate.cycles=2",
        "simulate.figures=false",
        "simulate.animation=false",
        "hydra.run.dir=replay",
    )
    assert proc.returncode == 0, proc.stderr
    replay = pd.read_parquet(tmp_path / "replay" / "simulation_summary.parquet").iloc[0]
    assert replay["cycles"] == 2 and "timestep 0.5 ms" in proc.stdout


def test_two_stage_search_refines_the_model_search_in_simulation(tmp_path, run_cli):
    proc = run_cli(
        tmp_path,
        *SHORT,
        "search=two_stage",
        "optimizer=de",
        "search.refine_generations=1",
        "hydra.run.dir=two",
    )
    assert proc.returncode == 0, proc.stderr
    row = pd.read_parquet(tmp_path / "two" / "summary.parquet").iloc[0]
    assert row["search"] == "two_stage" and row["model_objective"] == "walkable"
    assert row["model_evaluations"] == 6 * 3 and row["evaluations"] == 6 * 2
    assert row["objective"] == "mujoco" and 0 < row["model_wall_s"] < row["wall_s"]


@pytest.mark.parametrize(
    ("override", "message"),
    [
        ("search.refine_generations=0", "search.refine_generations must be a whole number"),
        ("search.refine_from=worst", "search.refine_from 'worst' unknown; allowed: population"),
        ("search.refine_step=0", "search.refine_step must be a number in (0, 1]"),
        ("optimizer=nevergrad", "cannot be warm-started"),
    ],
)
def test_bad_two_stage_settings_are_one_line(tmp_path, run_cli, override, message):
    proc = run_cli(tmp_path, *SHORT, "search=two_stage", override, "hydra.run.dir=out")
    assert_refused(proc, message, tmp_path / "out")


def test_a_recorded_setting_out_of_range_is_refused_in_one_line(tmp_path, run_cli):
    proc = run_cli(tmp_path, *SHORT, "hydra.run.dir=search")
    assert proc.returncode == 0, proc.stderr
    summary = pd.read_parquet(tmp_path / "search" / "summary.parquet")
    for recorded, message in (
        ({"cycles": 10**9}, "simulate.cycles must be a whole number >= 1 (at most 200)"),
        ({"timestep": "fast"}, "not a valid simulate.timestep"),
        ({"kp": -1.0}, "simulate.kp must be a number > 0"),
        ({"kp": "${oc.env:HOME}"}, "kp = '${oc.env:HOME}', an interpolation; allowed: values"),
        ({"kp": "${simulate.kv}"}, "an interpolation; allowed: values"),
    ):
        summary["simulation_settings"] = json.dumps(recorded)
        summary.to_parquet(tmp_path / "edited.parquet")
        proc = run_cli(
            tmp_path, "task=simulate", "simulate.source=edited.parquet", "hydra.run.dir=r"
        )
        assert_refused(proc, message, tmp_path / "r")


def test_a_population_whose_playbacks_would_not_fit_is_refused(tmp_path, run_cli):
    proc = run_cli(
        tmp_path, "objective=mujoco", "optimizer=de", "optimizer.pop_size=100000", "hydra.run.dir=o"
    )
    assert_refused(
        proc, "optimizer.pop_size=100000 with objective.cycles and timestep", tmp_path / "o"
    )


def test_without_mujoco_the_objective_is_refused_before_the_search(tmp_path, run_cli, monkeypatch):
    monkeypatch.setitem(sys.modules, "mujoco", None)
    proc = run_cli(tmp_path, *SHORT, "hydra.run.dir=out")
    assert_refused(
        proc,
        'MuJoCo is not installed; install it with: pip install "gaitlab[sim]"',
        tmp_path / "out",
    )
