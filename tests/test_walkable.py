"""Continuous-time constraints (gaitlab.continuous) and objective=walkable (gaitlab.walkable)."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from gaitlab.continuous import control_points, control_reach, hermite_value, interval_extrema
from gaitlab.generators import ModifiedCPG
from gaitlab.objective import PaperObjective
from gaitlab.walkable import WalkableObjective

#: The best gait of `gaitlab optimizer=cma seed=8` with objective=paper: feasible by the
#: paper's sampled definition at dt = 0.01 s, its sole 1.6 um below the floor between samples.
GRAZING_GAIT = [
    0.128413985159,
    -0.021940064104,
    0.086103458595,
    -0.325380563107,
    -0.00554184848,
    -0.026575573307,
    0.282077966972,
    -0.10734385174,
    -0.113536209961,
    -0.338791681432,
    0.742944437795,
]


def test_interval_extrema_are_the_cubics_extremes():
    rng = np.random.default_rng(0)
    p0, m0, p1, m1 = rng.normal(size=(4, 500))
    h = 0.37
    lo, hi = interval_extrema(p0, m0, p1, m1, h)
    s = np.linspace(0, 1, 20001)[:, None]
    dense = hermite_value(p0, m0, p1, m1, h, s)
    np.testing.assert_allclose(lo, dense.min(axis=0), atol=1e-8)
    np.testing.assert_allclose(hi, dense.max(axis=0), atol=1e-8)
    # Restricted to a part of each interval.
    lo_w, _ = interval_extrema(p0, m0, p1, m1, h, 0.25, 0.6)
    inside = (s[:, 0] >= 0.25) & (s[:, 0] <= 0.6)
    np.testing.assert_allclose(lo_w, dense[inside].min(axis=0), atol=1e-8)
    # Ends of the interval: the interpolant meets the values and rates given.
    np.testing.assert_allclose(hermite_value(p0, m0, p1, m1, h, 0.0), p0)
    np.testing.assert_allclose(hermite_value(p0, m0, p1, m1, h, 1.0), p1)


def test_control_points_bound_the_interpolant():
    # The interpolant stays within its ends and inner control points, and control_reach is
    # how far each inner control point lies from its sample, so that a sample's value -+
    # it bounds every interval that starts or ends there.
    rng = np.random.default_rng(3)
    p0, m0, p1, m1 = rng.normal(size=(4, 2000)) * [[1.0], [10.0], [1.0], [10.0]]
    h = 0.05
    after, _ = control_points(p0, m0, h)
    _, before = control_points(p1, m1, h)
    dense = hermite_value(p0, m0, p1, m1, h, np.linspace(0, 1, 2001)[:, None])
    ends = np.stack([p0, p1, after, before])
    assert (dense >= ends.min(axis=0) - 1e-12).all() and (dense <= ends.max(axis=0) + 1e-12).all()
    # the bound is the hull's: reached where an inner control point is outside the ends
    reaches = (np.minimum(after, before) < np.minimum(p0, p1)).mean()
    assert 0.2 < reaches < 0.8
    reach = np.abs(control_points(np.zeros_like(m0), m0, h)[0])
    np.testing.assert_array_equal(control_reach(m0, h), reach)
    np.testing.assert_array_equal(p1 - control_reach(m1, h), np.minimum(*control_points(p1, m1, h)))


def _dense_swing(robot, X, dt=1e-4):
    """The swing sole's height over the step [t2, t5] on a fine grid (the sampled
    definition), lift-off included: by symmetry there the sole is at -z(t5)."""
    fine = PaperObjective(robot, ModifiedCPG(), dt=dt, backend="numpy")
    _, kin = fine.step_kinematics(X)
    return fine, np.hstack([-kin.swing_z[:, -1:], kin.swing_z])


def test_continuous_terms_match_a_fine_grid(robot, paper_modified):
    rng = np.random.default_rng(1)
    X = np.vstack([paper_modified, GRAZING_GAIT, paper_modified + rng.normal(0, 0.02, (6, 11))])
    coarse_objective = WalkableObjective(robot, ModifiedCPG(), dt=0.01, backend="numpy")
    coarse = coarse_objective.evaluate(X)
    fine, z = _dense_swing(robot, X)
    np.testing.assert_allclose(coarse["max_swing_height"], z.max(axis=1), atol=1e-8)
    depth = np.maximum(-z.min(axis=1) - np.maximum(-z[:, -1], 0), 0)
    np.testing.assert_allclose(coarse["sole_penetration"], depth, atol=1e-8)
    # The clearance window: [lift-off + 0.03 s, landing - 0.03 s].
    t = fine.dt * np.arange(fine.n_step + 1)
    window = (t >= 0.03 - 1e-12) & (t <= 1.0 - 0.03 + 1e-12)
    deficit = np.maximum(coarse_objective.clearance - z[:, window].min(axis=1), 0)
    np.testing.assert_allclose(coarse["clearance_deficit"], deficit, atol=1e-8)


def test_a_grazing_gait_is_feasible_only_as_sampled(robot):
    X = np.array([GRAZING_GAIT])
    paper = PaperObjective(robot, ModifiedCPG(), dt=0.01, backend="numpy").evaluate(X)
    assert paper["feasible"][0]  # the paper's definition misses the dip between samples
    assert not PaperObjective(robot, ModifiedCPG(), dt=0.001).evaluate(X)["feasible"][0]
    for dt in (0.01, 0.001):
        continuous = PaperObjective(robot, ModifiedCPG(), dt=dt, continuous_time=True)
        terms = continuous.evaluate(X)
        assert not terms["feasible"][0]
        assert terms["sole_penetration"][0] == pytest.approx(1.587e-6, rel=1e-3)


@pytest.mark.parametrize("seed", [0, 1])
def test_continuous_time_does_not_depend_on_dt(robot, paper_modified, seed):
    rng = np.random.default_rng(seed)
    X = np.vstack([paper_modified, GRAZING_GAIT, paper_modified + rng.normal(0, 0.03, (20, 11))])
    # a clearance the paper's gait keeps, so that the batch mixes feasible and infeasible gaits
    coarse, fine = (
        WalkableObjective(robot, ModifiedCPG(), dt=dt, backend="numpy", clearance=0.001).evaluate(X)
        for dt in (0.01, 0.001)
    )
    np.testing.assert_array_equal(coarse["feasible"], fine["feasible"])
    assert coarse["feasible"].any() and not coarse["feasible"].all()
    for key in ("sole_penetration", "knee_overextension", "clearance_deficit"):
        np.testing.assert_allclose(coarse[key], fine[key], atol=1e-8)
    feasible = coarse["feasible"]
    gap = np.abs(coarse["score"] - fine["score"])[feasible]
    assert np.all(gap <= 0.01 * np.abs(coarse["score"][feasible]))


def test_paper_objective_is_unchanged_by_the_setting(robot, paper_modified):
    X = np.vstack([paper_modified, GRAZING_GAIT])
    default = PaperObjective(robot, ModifiedCPG(), dt=0.01).evaluate(X)
    assert "sole_penetration" not in default
    continuous = PaperObjective(robot, ModifiedCPG(), dt=0.01, continuous_time=True).evaluate(X)
    # At the paper's own grid the sums are the paper's; only the continuous terms are added.
    for key in ("f1", "f2", "S1", "S5", "S6", "S8", "S9"):
        np.testing.assert_array_equal(default[key], continuous[key])


def test_walkable_objective_validates_its_constants(robot):
    with pytest.raises(ValueError, match="clearance_time"):
        WalkableObjective(robot, ModifiedCPG(), clearance_time=0.5)
    with pytest.raises(ValueError, match="clearance"):
        WalkableObjective(robot, ModifiedCPG(), clearance=-0.001)
    with pytest.raises(ValueError, match="continuous_time"):
        WalkableObjective(robot, ModifiedCPG(), continuous_time=False)


def test_walkable_search_from_the_cli_records_its_terms(tmp_path, run_cli):
    out = tmp_path / "run"
    proc = run_cli(
        tmp_path,
        "objective=walkable",
        "optimizer.generations=3",
        "progress=false",
        f"hydra.run.dir={out}",
    )
    assert proc.returncode == 0, proc.stderr
    assert "clearance_deficit" in proc.stdout
    row = pd.read_parquet(out / "summary.parquet").iloc[0]
    assert row["objective"] == "walkable"
    assert np.isfinite(row["clearance_deficit"]) and np.isfinite(row["sole_penetration"])


@pytest.mark.parametrize(
    "override, named",
    [
        ("objective.clearance_time=0.6", "clearance_time"),
        ("objective.clearance=-0.01", "clearance"),
    ],
)
def test_walkable_bad_constants_are_one_line_errors(tmp_path, run_cli, override, named):
    proc = run_cli(tmp_path, "objective=walkable", override, f"hydra.run.dir={tmp_path / 'x'}")
    assert proc.returncode == 2
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("gaitlab: error:") and named in lines[0]
    assert not (tmp_path / "x").exists()


def test_continuous_terms_do_not_depend_on_the_population(robot):
    # The interval layout is made once per population size (numpy blocks of 40 candidates
    # at dt = 0.01 s): a candidate's terms are the same in any population and block (to the
    # rounding of the matrix products of its kinematics), and again in the first.
    X = np.random.default_rng(4).uniform(-0.5, 0.5, (100, 11))
    objective = WalkableObjective(robot, ModifiedCPG(), dt=0.01, backend="numpy")
    whole = objective.evaluate(X)
    parts = [objective.evaluate(X[a:b]) for a, b in ((0, 7), (7, 30), (30, 31), (31, 100))]
    again = objective.evaluate(X)
    for key, value in whole.items():
        joined = np.concatenate([p[key] for p in parts])
        np.testing.assert_allclose(joined, value, rtol=1e-13, atol=1e-15, err_msg=key)
        np.testing.assert_array_equal(again[key], value, err_msg=key)


def _every_interval_solved(objective, X):
    """The continuous-time terms with the quadratic solved on every interval (no bound
    skips any): the sole from lift-off to the landing, the knee over the cycle, the
    clearance window with its partial ends."""
    dt = objective.dt
    leg, kin = objective.step_kinematics(X)
    z, vz = kin.swing_z, kin.swing_vz
    z0, v0 = np.hstack([-z[:, -1:], z[:, :-1]]), np.hstack([-vz[:, -1:], vz[:, :-1]])
    low, high = interval_extrema(z0, v0, z, vz, dt)
    knee, rate = leg[0, 1], leg[1, 1]
    knee_low, _ = interval_extrema(knee, rate, np.roll(knee, -1, 1), np.roll(rate, -1, 1), dt)
    k0, k1, first, last = objective._clearance_window()
    lo, hi = np.zeros(z.shape[1]), np.ones(z.shape[1])
    lo[k0], hi[k1] = first, last
    part = slice(k0, k1 + 1)
    window, _ = interval_extrema(
        z0[:, part], v0[:, part], z[:, part], vz[:, part], dt, lo[part], hi[part]
    )
    return {
        "max_swing_height": high.max(axis=1),
        "sole_penetration": np.maximum(-low.min(axis=1) - np.maximum(-z[:, -1], 0), 0),
        "knee_overextension": np.maximum(-knee_low.min(axis=1), 0),
        "clearance_deficit": np.maximum(objective.clearance - window.min(axis=1), 0),
    }


@pytest.mark.parametrize(
    "dt, clearance_time",
    [(0.01, 0.03), (0.01, 0.0137), (0.01, 0.0), (0.01, 0.4999), (0.005, 0.0213), (0.001, 0.03)],
)
def test_bounds_skip_no_interval_that_matters(robot, paper_modified, dt, clearance_time):
    # The bound-based culling against the quadratic solved everywhere, on gaits near the
    # paper's, a grazing one and random ones (knees overextended, soles deep below the
    # floor), with clearance windows whose ends fall inside intervals, on samples, cover
    # the whole swing or lie inside one interval.
    rng = np.random.default_rng(7)
    X = np.vstack(
        [
            paper_modified,
            GRAZING_GAIT,
            paper_modified + rng.normal(0, 0.03, (20, 11)),
            rng.uniform(-0.5, 0.5, (20, 11)),
            rng.uniform(-1.0, 1.0, (200 if dt == 0.01 else 20, 11)),
        ]
    )
    for backend in ("numpy", "numba") if dt == 0.001 else ("numpy",):
        objective = WalkableObjective(
            robot, ModifiedCPG(), dt=dt, clearance_time=clearance_time, backend=backend
        )
        got, want = objective.evaluate(X), _every_interval_solved(objective, X)
        for key, value in want.items():
            if backend == "numpy" and dt > 0.001:  # the same arithmetic where it matters
                np.testing.assert_array_equal(got[key], value, err_msg=key)
            else:  # to rounding: a bound within an ulp of its threshold (numpy), and the
                # compiled path's contracted multiply-adds
                rtol = 1e-14 if backend == "numpy" else 1e-12
                np.testing.assert_allclose(got[key], value, rtol=rtol, atol=1e-15, err_msg=key)
        assert (want["sole_penetration"] > 0).any() and (want["knee_overextension"] > 0).any()


def test_interval_extrema_of_a_linear_rate():
    # a = 6 (p0 - p1) + 3 h (m0 + m1) = 0: the rate is linear, with its one root -c / b.
    h = 0.5
    p0, m0, p1, m1 = np.array([[0.0, 1.0], [1.0, -2.0], [0.0, 1.0], [-1.0, 2.0]])
    lo, hi = interval_extrema(p0, m0, p1, m1, h)
    dense = hermite_value(p0, m0, p1, m1, h, np.linspace(0, 1, 20001)[:, None])
    np.testing.assert_allclose(lo, dense.min(axis=0), atol=1e-8)
    np.testing.assert_allclose(hi, dense.max(axis=0), atol=1e-8)
