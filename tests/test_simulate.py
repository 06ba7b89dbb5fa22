"""MuJoCo playback (task=simulate), its robustness grid and sweeps, and the torque objective."""

from __future__ import annotations

import shutil
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from conftest import one_error_line

from gaitlab.generators import ModifiedCPG
from gaitlab.objective import PaperObjective
from gaitlab.tasks.common import load_robot
from gaitlab.torque import TorqueLimitedObjective

mujoco = pytest.importorskip("mujoco")
from gaitlab.sim.mjcf import BipedModel  # noqa: E402
from gaitlab.sim.playback import SimSettings, simulate, steady_reference  # noqa: E402

ROBOT = load_robot()
PAPER = np.array(ModifiedCPG.paper_params)
#: Servos without armature, damping or friction loss (simulate.servo_dynamics=ideal).
IDEAL = {
    kind: {"armature": 0, "damping": 0, "frictionloss": 0} for kind in ("hip", "knee", "ankle")
}


@pytest.mark.parametrize("inertia", ["point", "rods", "boxes"])
def test_mjcf_carries_the_link_table(inertia):
    model = mujoco.MjModel.from_xml_string(BipedModel(ROBOT, inertia).trunk_rooted())
    assert model.body_mass.sum() == pytest.approx(ROBOT.total_mass, rel=1e-9)
    assert [model.joint(i).name for i in range(model.njnt)] == [
        "base_x", "base_z", "base_pitch", "rhs", "rks", "ras", "lhs", "lks", "las",
    ]  # fmt: skip
    # a position servo and a feed-forward torque input per joint
    assert model.nu == 12 and model.opt.timestep == 0.00025
    sole = model.geom("right_sole")
    assert 2 * sole.size[0] == pytest.approx(0.122)
    rods = BipedModel(ROBOT, "rods").trunk_rooted()
    assert (inertia == "rods") == (BipedModel(ROBOT, inertia).trunk_rooted() == rods)


def test_missing_mujoco_is_one_line(monkeypatch):
    from gaitlab.sim import require_mujoco

    monkeypatch.setitem(sys.modules, "mujoco", None)
    with pytest.raises(
        ImportError, match=r"^MuJoCo is not installed; install it with: pip install"
    ):
        require_mujoco()


def test_weak_servos_fall_and_say_why():
    reference = steady_reference(ROBOT, ModifiedCPG(), PAPER, None, 1, 0.00025)
    weak = SimSettings(ensemble=1).with_(kp=0.5, kv=0.0, feedforward="none", dynamics=IDEAL)
    result = simulate(ROBOT, reference, weak)
    assert result.fell and result.summary["cycles_completed"] == 0
    assert result.fall_reason
    assert result.t[-1] == pytest.approx(result.fall_time)


def test_simulate_one_cycle_walks(run_cli, tmp_path):
    proc = run_cli(tmp_path, "task=simulate", "simulate.cycles=1", "hydra.run.dir=out")
    assert proc.returncode == 0, proc.stderr
    out = tmp_path / "out"
    assert proc.stdout.strip().splitlines()[-1] == f"results in {out}"
    summary = pd.read_parquet(out / "simulation_summary.parquet").iloc[0]
    assert not summary["fell"] and summary["cycles_completed"] == 1
    assert summary["nominal_distance"] == pytest.approx(0.1, abs=1e-4)
    assert 0.9 < summary["distance_ratio"] < 1.1
    assert summary["cop_rms"] < 0.03 and summary["max_abs_pitch"] < 0.1
    frame = pd.read_parquet(out / "simulation.parquet")
    assert len(frame) == 2001 and {"cop_x", "tau_rks", "contact_left"} <= set(frame.columns)
    assert frame["tau_rks"].abs().max() <= 1.37 + 1e-9  # the YAML's servo limit
    steps = pd.read_parquet(out / "simulation_steps.parquet")
    assert np.allclose(steps["simulated_step"], 0.05, atol=0.005)
    for name in ("simulation_cop.png", "simulation_base.png", "simulation.gif"):
        assert (out / name).stat().st_size > 0
    from PIL import Image

    assert Image.open(out / "simulation.gif").size[0] >= 800
    assert "no fall" in proc.stdout


def test_robustness_grid_of_two(run_cli, tmp_path):
    proc = run_cli(
        tmp_path,
        "task=simulate",
        "simulate.robustness=true",
        "simulate.cycles=1",
        "simulate.grid_kp=[40]",
        "simulate.grid_timeconst=[0.004]",
        "simulate.grid_friction=[1.0]",
        "simulate.grid_inertia=[rods,boxes]",
        "hydra.run.dir=out",
    )
    assert proc.returncode == 0, proc.stderr
    table = pd.read_parquet(tmp_path / "out" / "robustness.parquet")
    assert list(table["inertia"]) == ["rods", "boxes"] and not table["fell"].any()
    assert "falls: 0 of 2" in proc.stdout
    assert not (tmp_path / "out" / "simulation.parquet").exists()


@pytest.mark.parametrize(
    "args, message",
    [
        (["simulate.source=missing.parquet"], "simulate.source missing.parquet: no such file"),
        # task=evaluate's keys would otherwise be ignored and the paper's gait played
        (["source=run"], "source is set but task=simulate does not read it; allowed: simulate"),
        (["step_length=0.03"], "step_length is set but task=simulate does not read it"),
        (["pick=best"], "pick is set but task=simulate does not read it; allowed: simulate.pick"),
        (["simulate.pick=best"], "simulate.pick=best chooses a job of the sweep that simulate"),
        (["simulate.pick=top"], "simulate.pick = 'top'; allowed: null or best"),
        (["simulate.source=."], "simulate.source .: a directory, but neither a run directory"),
        (["simulate.timestep=-0.001"], "simulate.timestep must be a number > 0"),
        (["simulate.timestep=1e-300"], "timestep out of range, got 1e-300; allowed: >= 1e-06 s"),
        (["simulate.kp=-5"], "simulate.kp must be a number > 0"),
        (["simulate.kv=-1"], "simulate.kv must be a number >= 0"),
        (["simulate.cycles=0"], "simulate.cycles must be a whole number >= 1"),
        (["simulate.inertia=clay"], "simulate.inertia 'clay' unknown"),
        (["robot.servo_torque_limit=null"], "has no servo_torque_limit"),
        (["robot.servo_dynamics.knee.damping=-1"], "robot.servo_dynamics.knee.damping = -1"),
        (["robot.servo_dynamics.hip.frictionloss=-0.1"], "servo_dynamics.hip.frictionloss"),
        (["simulate.ensemble=0"], "simulate.ensemble must be a whole number in [1, 100]"),
        (["simulate.walked_fraction=1.5"], "simulate.walked_fraction must be in (0, 1]"),
        (["simulate.walked_fraction=0"], "simulate.walked_fraction must be a number > 0"),
        (["simulate.feedforward=psychic"], "simulate.feedforward 'psychic' unknown"),
        (["simulate.servo_dynamics=magic"], "simulate.servo_dynamics 'magic' unknown"),
    ],
)
def test_bad_input_is_one_line_error(run_cli, tmp_path, args, message):
    proc = run_cli(tmp_path, "task=simulate", *args)
    assert proc.returncode == 2
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("gaitlab: error: ") and message in lines[0]
    assert "Traceback" not in proc.stderr and not (tmp_path / "outputs").exists()


def test_source_of_wrong_shape(run_cli, tmp_path):
    pd.DataFrame({"x1": [0.1, 0.2], "generator": ["modified"] * 2}).to_parquet(
        tmp_path / "s.parquet"
    )
    proc = run_cli(tmp_path, "task=simulate", "simulate.source=s.parquet")
    assert proc.returncode == 2 and "neither x1..x11 nor a walk" in proc.stderr
    assert not (tmp_path / "outputs").exists()


def test_source_may_be_a_sweep_and_pick_its_best_gait(run_cli, tmp_path):
    from gaitlab.records import PARAM_COLUMNS

    sweep = tmp_path / "sweep"
    (sweep / "results").mkdir(parents=True)
    jobs = {  # key: seed, score, feasible, gait
        "sade-modified-seed0-a": (0, -2000.0, False, PAPER * 0.5),
        "sade-modified-seed1-b": (1, -1100.0, True, PAPER),
        "sade-modified-seed2-c": (2, -900.0, True, PAPER * 0.9),
    }
    for key, (seed, score, feasible, X) in jobs.items():
        row = {"optimizer": "sade", "generator": "modified", "seed": seed, "score": score}
        row |= {"feasible": feasible, **dict(zip(PARAM_COLUMNS, X, strict=True))}
        pd.DataFrame([row]).to_parquet(sweep / "results" / f"{key}.parquet")
    quick = ["task=simulate", "simulate.cycles=1", "simulate.ensemble=1", "simulate.figures=false"]
    best = run_cli(tmp_path, *quick, "simulate.source=sweep", "simulate.pick=best",
                   "hydra.run.dir=best")  # fmt: skip
    assert best.returncode == 0, best.stderr
    source = "sweep, its best feasible job of generator modified: sade-modified-seed1-b"
    assert source in best.stdout.splitlines()[0]
    played = pd.read_parquet(tmp_path / "best" / "simulation_summary.parquet").iloc[0]
    assert played["source"].startswith(source)
    # pick=null: the job of the configured seed, generator and optimizer
    seed2 = run_cli(tmp_path, *quick, "simulate.source=sweep", "seed=2", "hydra.run.dir=s2")
    assert seed2.returncode == 0, seed2.stderr
    assert "sweep, job seed=2, generator=modified, optimizer=sade" in seed2.stdout
    # a run directory stands for its summary.parquet
    (tmp_path / "run").mkdir()
    shutil.copyfile(sweep / "results" / "sade-modified-seed1-b.parquet",
                    tmp_path / "run" / "summary.parquet")  # fmt: skip
    run = run_cli(tmp_path, *quick, "simulate.source=run", "hydra.run.dir=r")
    assert run.returncode == 0, run.stderr
    pd.testing.assert_frame_equal(
        pd.read_parquet(tmp_path / "r" / "simulation.parquet"),
        pd.read_parquet(tmp_path / "best" / "simulation.parquet"),
    )


def test_sweep_simulation_files_feed_the_analysis(run_cli, tmp_path):
    from gaitlab.analysis import simulation_statistics
    from gaitlab.records import PARAM_COLUMNS
    from gaitlab.sim.results import attach_simulations

    sweep = tmp_path / "sweep"
    (sweep / "results").mkdir(parents=True)
    key = "sade-modified-seed0-abc"
    row = {"generator": "modified", **dict(zip(PARAM_COLUMNS, PAPER, strict=True))}
    pd.DataFrame([row]).to_parquet(sweep / "results" / f"{key}.parquet")
    proc = run_cli(
        tmp_path, "task=simulate", "simulate.sweeps=[sweep]", "simulate.cycles=1",
        "hydra.run.dir=out",
    )  # fmt: skip
    assert proc.returncode == 0, proc.stderr
    assert (sweep / "simulation" / f"{key}.parquet").is_file()
    # the run directory holds every job's row, and the last line says where both are
    table = pd.read_parquet(tmp_path / "out" / "simulation_sweeps.parquet")
    assert list(table["key"]) == [key] and list(table["sweep"]) == ["sweep"]
    last = proc.stdout.strip().splitlines()[-1]
    assert last.startswith(f"results in {tmp_path / 'out' / 'simulation_sweeps.parquet'}")
    assert "sweep/simulation (one file per job)" in last
    runs = pd.DataFrame({"key": [key, "other"], "optimizer": ["sade", "sade"]})  # 1 simulated
    runs = attach_simulations(runs, [sweep])
    stats = simulation_statistics(runs, ["optimizer"]).iloc[0]
    assert stats["n_simulated"] == 1 and stats["fall_rate"] == 0.0
    assert stats["distance_median"] == pytest.approx(runs["sim_distance"].iloc[0])


def test_analyze_reports_the_fall_rate_of_a_simulated_sweep(run_cli, tmp_path):
    sweep = run_cli(
        tmp_path, "-m", "seed=0-1", "optimizer.generations=2", "optimizer.pop_size=6",
        "progress=false", "hydra.sweep.dir=sweep",
    )  # fmt: skip
    assert sweep.returncode == 0, sweep.stderr
    sim = run_cli(tmp_path, "task=simulate", "simulate.sweeps=[sweep]", "simulate.cycles=1")
    assert sim.returncode == 0, sim.stderr
    proc = run_cli(
        tmp_path, "task=analyze", "analyze.sweeps=[sweep]", "analyze.figures=false",
        "hydra.run.dir=analysis",
    )  # fmt: skip
    assert proc.returncode == 0, proc.stderr
    table = pd.read_parquet(tmp_path / "analysis" / "ablation.parquet").iloc[0]
    assert table["n_simulated"] == 2 and 0 <= table["n_fell"] <= 2
    assert table["n_judged"] == 2 and 0 <= table["n_walked"] <= 2
    assert table["walked_ci_low"] <= table["walked_rate"] <= table["walked_ci_high"]
    report = (tmp_path / "analysis" / "ablation.md").read_text()
    assert "falls (simulated)" in report and "walked 95 % CI" in report


#: The command simulating the one-job sweep of ``_published_gait_sweep``, quickly.
SIMULATE_SWEEP = (
    "task=simulate", "simulate.sweeps=[sweep]", "simulate.cycles=1", "simulate.ensemble=1"
)  # fmt: skip


def _published_gait_sweep(tmp_path) -> tuple[Path, str]:
    """A sweep directory ``tmp_path/sweep`` of one job whose best gait is the published
    one, and the job's key."""
    from gaitlab.records import PARAM_COLUMNS

    sweep = tmp_path / "sweep"
    (sweep / "results").mkdir(parents=True)
    key = "sade-modified-seed0-abc"
    row = {"generator": "modified", **dict(zip(PARAM_COLUMNS, PAPER, strict=True))}
    pd.DataFrame([row]).to_parquet(sweep / "results" / f"{key}.parquet")
    return sweep, key


def test_sweep_simulations_are_redone_only_for_other_settings(run_cli, tmp_path):
    sweep, key = _published_gait_sweep(tmp_path)
    args = SIMULATE_SWEEP
    first = run_cli(tmp_path, *args, "hydra.run.dir=a")
    assert first.returncode == 0, first.stderr
    again = run_cli(tmp_path, *args, "hydra.run.dir=b")
    assert "(1 already done)" in again.stdout
    other = run_cli(tmp_path, *args, "simulate.feedforward=none", "hydra.run.dir=c")
    assert "(0 already done)" in other.stdout
    saved = pd.read_parquet(sweep / "simulation" / f"{key}.parquet").iloc[0]
    assert saved["feedforward"] == "none" and saved["ensemble"] == 1


def test_a_sweep_of_benchmark_runs_is_no_gait_to_play(run_cli, tmp_path):
    """A benchmark's results (generator none) hold no gait: one line, nothing written (a
    traceback of the generator's lookup before)."""
    sweep = tmp_path / "b"
    done = run_cli(
        tmp_path, "-m", "seed=0", "objective=sphere", "objective.dim=11",
        "optimizer.generations=2", "optimizer.pop_size=6", "progress=false",
        f"hydra.sweep.dir={sweep}",
    )  # fmt: skip
    assert done.returncode == 0, done.stderr
    line = one_error_line(
        run_cli(tmp_path, "task=simulate", f"simulate.sweeps=[{sweep}]", "hydra.run.dir=r")
    )
    assert "generator 'none' is no gait generator" in line, line
    assert not (tmp_path / "r").exists() and not (sweep / "simulation").exists()


@pytest.mark.parametrize(
    ("damage", "words"),
    [
        ("garbage", "not a readable Parquet file"),
        ("no rows", "no rows"),
        ("rows", "3 rows; allowed: the one row of a job's simulation"),
        ("inf", "distance = inf"),
    ],
)
def test_a_handed_simulation_file_is_read_back_checked(run_cli, tmp_path, damage, words):
    sweep, key = _published_gait_sweep(tmp_path)
    args = SIMULATE_SWEEP
    assert run_cli(tmp_path, *args, "hydra.run.dir=a").returncode == 0
    path = sweep / "simulation" / f"{key}.parquet"
    saved = pd.read_parquet(path)
    if damage == "garbage":
        path.write_bytes(b"mine\n")
    elif damage == "no rows":
        saved.iloc[:0].to_parquet(path)
    elif damage == "rows":
        pd.concat([saved] * 3).to_parquet(path)
    else:
        saved.assign(distance=np.inf).to_parquet(path)
    line = one_error_line(run_cli(tmp_path, *args, "hydra.run.dir=b"))
    assert words in line, line
    assert not (tmp_path / "b").exists()


def test_torque_objective_binds_only_above_the_limit():
    generator = ModifiedCPG()
    paper = PaperObjective(ROBOT, generator, dt=0.01).evaluate(PAPER[None])
    loose = TorqueLimitedObjective(ROBOT, generator, dt=0.01, torque_limit=1.0)
    tight = TorqueLimitedObjective(ROBOT, generator, dt=0.01, torque_limit=0.3)
    a, b = loose.evaluate(PAPER[None]), tight.evaluate(PAPER[None])
    assert a["score"][0] == paper["score"][0] and a["feasible"][0]
    # peak knee 0.376 and ankle 0.399 N m exceed 0.3 N m
    expected = (a["peak_tau_knee"][0] - 0.3) + (a["peak_tau_ankle"][0] - 0.3)
    assert b["S_tau"][0] == pytest.approx(expected)
    assert b["score"][0] == pytest.approx(paper["score"][0] + 10000.0 * expected)
    assert not b["feasible"][0]
    for key in ("f1", "S1", "zmp_max"):
        assert b[key][0] == paper[key][0]
    # the same peaks and energy as the whole-cycle dynamics
    assert a["peak_tau_ankle"][0] == pytest.approx(0.3988, abs=2e-3)
    assert a["energy_per_step"][0] == pytest.approx(0.257, rel=0.03)


def test_clean_start_walk_does_not_fall_in_mujoco(run_cli, tmp_path):
    proc = run_cli(
        tmp_path, "task=simulate", "simulate.walk=true", "simulate.figures=false",
        "hydra.run.dir=out",
    )  # fmt: skip
    assert proc.returncode == 0, proc.stderr
    summary = pd.read_parquet(tmp_path / "out" / "simulation_summary.parquet").iloc[0]
    assert not summary["fell"]
    steps = pd.read_parquet(tmp_path / "out" / "simulation_steps.parquet")
    assert list(steps["commanded_step"]) == [0.0, 0.05, 0.041, 0.033, 0.025, 0.017, 0.0]
    inner = steps.iloc[1:-1]
    assert (inner["simulated_step"] - inner["commanded_step"]).abs().max() < 0.005


def test_servo_dynamics_and_limit_reach_the_model():
    model = mujoco.MjModel.from_xml_string(BipedModel(ROBOT).trunk_rooted())
    joints = slice(3, 9)
    for key, values in (
        ("armature", model.dof_armature),
        ("damping", model.dof_damping),
        ("frictionloss", model.dof_frictionloss),
    ):
        expected = [ROBOT.servo_dynamics[kind][key] for kind in ("hip", "knee", "ankle")] * 2
        np.testing.assert_allclose(values[joints], expected)
    np.testing.assert_allclose(model.jnt_actfrcrange[3:], [[-1.37, 1.37]] * 6)
    # One default everywhere: the Python settings take the robot's limit, as the CLI does.
    assert SimSettings().servo.for_robot(ROBOT).torque_limit == ROBOT.servo_torque_limit
    open_loop = SimSettings().with_(feedforward="none", dynamics=IDEAL).servo
    plain = mujoco.MjModel.from_xml_string(BipedModel(ROBOT).trunk_rooted(servo=open_loop))
    assert plain.nu == 6 and not plain.dof_armature.any() and not plain.dof_damping.any()


def test_inverse_dynamics_feedforward_tracks_the_gait():
    reference = steady_reference(ROBOT, ModifiedCPG(), PAPER, None, 1, 0.00025)
    base = SimSettings(ensemble=1).with_(dynamics=IDEAL)
    ratios = {}
    for mode in ("none", "gravity", "inverse_dynamics"):
        result = simulate(ROBOT, reference, base.with_(feedforward=mode))
        assert not result.fell and np.abs(result.tau).max() <= 1.37 + 1e-9
        error = result.q - reference.theta[:, np.rint(result.t / 0.00025).astype(int)]
        ratios[mode] = (result.summary["distance_ratio"], np.sqrt(np.mean(error**2)))
    # the feed-forward of the whole motion tracks best and walks the nominal distance
    assert ratios["inverse_dynamics"][1] < ratios["gravity"][1] < ratios["none"][1]
    assert ratios["inverse_dynamics"][0] > 0.98 > ratios["none"][0]


def _row(**changes):
    row = {
        "fell": False,
        "distance_ratio": 0.95,
        "stance_slip": -0.001,
        "unplanned_contact_time": 0.05,
    }
    return {**row, **changes}


@pytest.mark.parametrize(
    "changes, walked",
    [
        ({}, True),
        ({"fell": True}, False),
        ({"distance_ratio": 0.85}, False),  # less than the configured fraction (0.9)
        ({"stance_slip": -0.004}, False),
        ({"stance_slip": 0.004}, False),
        ({"stance_slip": float("nan")}, True),  # no complete support phase to judge
        ({"unplanned_contact_time": 0.2}, False),
    ],
)
def test_each_part_of_the_walking_verdict(changes, walked):
    from gaitlab.sim.playback import walked as verdict

    assert verdict(_row(**changes), SimSettings()) is walked


def test_walked_fraction_decides_the_verdict_of_a_playback():
    reference = steady_reference(ROBOT, ModifiedCPG(), PAPER, None, 1, 0.00025)
    settings = SimSettings(ensemble=1)
    ratio = simulate(ROBOT, reference, settings).summary["distance_ratio"]
    assert 0.9 < ratio < 0.99
    assert simulate(ROBOT, reference, settings).summary["walked"]
    short = simulate(ROBOT, reference, SimSettings(ensemble=1, walked_fraction=0.99)).summary
    assert not short["walked"] and not short["fell"]


def test_ensemble_reports_the_median_and_spread():
    from gaitlab.sim.playback import ensemble_summary

    reference = steady_reference(ROBOT, ModifiedCPG(), PAPER, None, 1, 0.00025)
    settings = SimSettings(ensemble=3, ensemble_spread=0.2)
    members = settings.members()
    assert [m.contact.timeconst for m in members] == pytest.approx([0.004, 0.0032, 0.0048])
    assert [m.servo.kp for m in members] == pytest.approx([40, 48, 32])
    summary = simulate(ROBOT, reference, settings).summary
    singles = [simulate(ROBOT, reference, m).summary for m in members]
    distances = [s["distance"] for s in singles]
    assert summary["ensemble"] == 3
    assert summary["distance"] == pytest.approx(np.median(distances))
    assert summary["distance_spread"] == pytest.approx(max(distances) - min(distances))
    fell = ensemble_summary([singles[0], {**singles[1], "fell": True}, singles[2]], settings)
    assert fell["fell"] and not fell["walked"]
