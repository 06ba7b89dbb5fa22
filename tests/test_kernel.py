"""The compiled objective kernel against the numpy reference.

Agreement is 1e-10 relative in every term (1e-14 absolute for terms that are zero in one
path). ZMP_y is eq. (1)'s ratio, whose denominator (the vertical ground force) nearly vanishes
for some wild random gaits: there |ZMP_y| reaches 1e4 m and its rounding error grows with it
for both paths alike, so the ZMP-derived terms (S1, zmp_min, zmp_max, score) of a candidate
get 1e-10 x max(1, |ZMP_y| / 10 m).
"""

from __future__ import annotations

import logging
import os
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np
import pytest
from conftest import COMPILES

import gaitlab
from gaitlab import objective as objective_module
from gaitlab.dynamics import InverseDynamics, chain_coefficients, chain_torques
from gaitlab.generators import ModifiedCPG, OriginalGAOFSF
from gaitlab.objective import MEASURES, NONFINITE_SCORE, TERMS, PaperObjective, step_directions
from gaitlab.terms import CONTINUOUS
from gaitlab.torque import TORQUE_TERMS, TorqueLimitedObjective
from gaitlab.walkable import WalkableObjective

pytestmark = COMPILES

GENERATORS = {"modified": ModifiedCPG, "original": OriginalGAOFSF}
KEYS = ("score", *TERMS, *MEASURES[:4])
ZMP_KEYS = ("score", "S1", "zmp_min", "zmp_max")


def pair(
    robot, kind: str, dt: float, objective: type = PaperObjective, **kwargs
) -> tuple[PaperObjective, PaperObjective]:
    """The kernel's objective and the numpy reference, alike otherwise."""
    kernel = objective(robot, GENERATORS[kind](), dt=dt, backend="numba", **kwargs)
    reference = objective(robot, GENERATORS[kind](), dt=dt, backend="numpy", **kwargs)
    assert kernel._uses_kernel() and not reference._uses_kernel()
    return kernel, reference


def assert_agree(got: dict, want: dict, keys: tuple[str, ...] = KEYS) -> None:
    """Every term to 1e-10 relative (see the module docstring), feasibility exactly."""
    zmp = np.maximum(np.abs(want["zmp_min"]), np.abs(want["zmp_max"]))
    conditioning = np.maximum(1.0, np.nan_to_num(zmp, nan=1.0) / 10.0)
    for key in keys:
        rtol = 1e-10 * (conditioning if key in ZMP_KEYS else 1.0)
        error = np.abs(got[key] - want[key])
        allowed = rtol * np.abs(want[key]) + 1e-14
        same_nan = np.isnan(got[key]) & np.isnan(want[key])
        bad = ~((error <= allowed) | same_nan | (got[key] == want[key]))
        assert not bad.any(), f"{key}: {got[key][bad][:3]} against {want[key][bad][:3]}"
    np.testing.assert_array_equal(got["feasible"], want["feasible"])
    np.testing.assert_array_equal(got["finite"], want["finite"])


@pytest.mark.parametrize("kind", ["modified", "original"])
@pytest.mark.parametrize("dt, count", [(0.01, 3000), (0.001, 150)])
def test_kernel_matches_numpy(robot, kind, dt, count):
    kernel, reference = pair(robot, kind, dt)
    rng = np.random.default_rng(12)
    X = rng.uniform(-1, 1, (count, 11))
    X[0] = GENERATORS[kind].paper_params
    X[1 : count // 3] *= 0.3  # milder gaits, some of them feasible or nearly so
    R = rng.uniform(0.0, 1.2, (count, 4))
    R[: count // 4, 2:] = R[: count // 4, :2]  # the same R in every role
    table4 = np.array([0.8391, 0.9419, 0.7923, 0.9714])
    for R_arg in (None, R, table4):
        assert_agree(kernel.evaluate(X, R_arg), reference.evaluate(X, R_arg))
    # Per-candidate S6 and S7 targets (as the step-length search uses them).
    step = rng.uniform(0.0, 0.05, count)
    lower = rng.uniform(0.005, 0.02, count)
    assert_agree(
        kernel.evaluate(X, R, desired_step_length=step, swing_height_lower=lower),
        reference.evaluate(X, R, desired_step_length=step, swing_height_lower=lower),
    )


@pytest.mark.parametrize("kind", ["modified", "original"])
@pytest.mark.parametrize("dt", [0.01, 0.001])
def test_paper_vectors_agree_and_are_feasible(robot, kind, dt):
    kernel, reference = pair(robot, kind, dt)
    X = np.array(GENERATORS[kind].paper_params)
    got, want = kernel.evaluate(X), reference.evaluate(X)
    assert_agree(got, want)
    assert got["feasible"][0]
    np.testing.assert_allclose(got["score"], want["score"], rtol=1e-13)


def test_non_finite_and_huge_inputs_give_numpys_outputs(robot, paper_modified):
    kernel, reference = pair(robot, "modified", 0.001)
    X = np.tile(paper_modified, (8, 1))
    X[1, 0] = np.nan
    X[2, 3] = np.inf
    X[3, 9] = -np.inf  # ch
    X[4, :9] = 1e300
    X[5, 6] = 1e6  # finite angles beyond the polynomial's range
    R = np.ones((8, 4))
    R[6, 2] = np.nan
    step = np.full(8, 0.05)
    step[7] = np.nan
    got = kernel.evaluate(X, R, desired_step_length=step)
    want = reference.evaluate(X, R, desired_step_length=step)
    # Non-finite evaluations are flagged, with a finite penalty score (gaitlab.objective).
    assert (want["score"][1:5] == NONFINITE_SCORE).all() and not want["finite"][1:5].any()
    assert want["finite"][5] and np.isfinite(want["score"][5])
    assert_agree(got, want)
    for key in KEYS:  # the flagged candidates come from numpy itself
        np.testing.assert_array_equal(got[key][1:5], want[key][1:5], err_msg=key)


def test_threads_give_the_serial_results(robot):
    serial, _ = pair(robot, "modified", 0.001)
    threaded = PaperObjective(robot, ModifiedCPG(), dt=0.001, threads=2)
    X = np.random.default_rng(3).uniform(-1, 1, (30, 11))  # 30 x 2,000 samples: two ranges
    R = np.random.default_rng(4).uniform(0.5, 1, (30, 4))
    one, two = serial.evaluate(X, R), threaded.evaluate(X, R)
    for key in (*KEYS, "feasible"):
        np.testing.assert_array_equal(one[key], two[key], err_msg=key)


def test_threads_take_ranges_of_at_least_the_least_work(monkeypatch):
    from gaitlab import kernel

    ranges = []
    monkeypatch.setattr(
        kernel, "evaluate_rows", lambda start, stop, *_: ranges.append((start, stop))
    )
    X = np.zeros((30, 11))
    kernel.evaluate(2, None, X, None, np.zeros((3, 8, 2000)))  # the 1 ms grid: 60,000
    assert sorted(ranges) == ([(0, 15), (15, 30)] if os.cpu_count() > 1 else [(0, 30)])
    ranges.clear()
    kernel.evaluate(2, None, X, None, np.zeros((3, 8, 200)))  # the 10 ms grid: 6,000
    assert ranges == [(0, 30)]
    ranges.clear()
    kernel.evaluate(8, None, X[:3], None, np.zeros((3, 8, 20_000)))  # no more than a core
    assert len(ranges) == min(3, os.cpu_count())


def _threaded_scores(objective, X, queue) -> None:
    queue.put(objective.evaluate(X)["score"])


def test_threads_work_in_a_process_forked_after_they_ran(robot):
    """A forked process has none of its parent's pool threads: it makes a pool of its own
    (the parent's would take the ranges and never run them)."""
    import multiprocessing

    threaded = PaperObjective(robot, ModifiedCPG(), dt=0.001, threads=2)
    X = np.random.default_rng(5).uniform(-0.3, 0.3, (30, 11))
    here = threaded.evaluate(X)["score"]
    context = multiprocessing.get_context("fork")
    queue = context.Queue()
    child = context.Process(target=_threaded_scores, args=(threaded, X, queue))
    child.start()
    child.join(60)
    if child.is_alive():  # hung on a pool without threads
        child.kill()
        child.join()
    assert child.exitcode == 0
    np.testing.assert_array_equal(queue.get(timeout=5), here)


#: The torque objective's kernel terms, serial and threaded, as one digest (a script, so
#: that another process computes them from numba's cache).
CACHED_TERMS_SCRIPT = """
import hashlib
import numpy as np
from gaitlab.components import load_robot
from gaitlab.generators import ModifiedCPG
from gaitlab.torque import TorqueLimitedObjective
X = np.random.default_rng(7).uniform(-0.3, 0.3, (40, 11))
digest = hashlib.sha256()
for threads in (1, 2):
    terms = TorqueLimitedObjective(
        load_robot("kondo_khr3hv"), ModifiedCPG(), backend="numba", threads=threads,
        torque_limit=0.5, energy_weight=3.0,
    ).evaluate(X)
    for key in sorted(terms):
        digest.update(np.ascontiguousarray(terms[key]).tobytes())
print(digest.hexdigest())
"""


def test_a_kernel_from_numbas_cache_computes_what_a_fresh_compile_did() -> None:
    """A kernel that another process loads from numba's cache gives the same bits as the
    one compiled here: a reduction in any order that LLVM inlined into the freshly compiled
    code, and a cached caller linked as a function of its own, had put energy_per_step one
    rounding apart."""
    here: dict[str, object] = {}
    exec(
        CACHED_TERMS_SCRIPT.replace("print(digest.hexdigest())", "result = digest.hexdigest()"),
        here,
    )
    other = subprocess.run(
        [sys.executable, "-c", CACHED_TERMS_SCRIPT], capture_output=True, text=True, check=True
    )
    assert other.stdout.strip() == here["result"]


@pytest.mark.parametrize("kind", ["modified", "original"])
@pytest.mark.parametrize("dt, count", [(0.01, 600), (0.001, 60)])
def test_torque_terms_match_numpy(robot, kind, dt, count):
    # A limit the milder gaits straddle, and an energy weight, so that every term counts.
    kernel, reference = pair(
        robot, kind, dt, TorqueLimitedObjective, torque_limit=0.5, energy_weight=3.0
    )
    rng = np.random.default_rng(7)
    X = rng.uniform(-1, 1, (count, 11))
    X[0] = GENERATORS[kind].paper_params
    X[1 : count // 2] *= 0.3
    R = rng.uniform(0.0, 1.2, (count, 4))
    R[: count // 4, 2:] = R[: count // 4, :2]
    got, want = kernel.evaluate(X, R), reference.evaluate(X, R)
    assert_agree(got, want, (*KEYS, *TORQUE_TERMS))
    assert (want["S_tau"] == 0).any() and (want["S_tau"] > 0).any()
    threaded = TorqueLimitedObjective(
        robot, GENERATORS[kind](), dt=dt, backend="numba", threads=2, torque_limit=0.5,
        energy_weight=3.0,
    )  # fmt: skip
    two = threaded.evaluate(X, R)
    for key in (*KEYS, *TORQUE_TERMS, "feasible"):
        np.testing.assert_array_equal(two[key], got[key], err_msg=key)


def test_torque_terms_of_non_finite_inputs_are_numpys(robot, paper_modified):
    kernel, reference = pair(robot, "modified", 0.001, TorqueLimitedObjective)
    X = np.tile(paper_modified, (5, 1))
    X[1, 0] = np.nan
    X[2, 3] = np.inf
    X[3, :9] = 1e300
    X[4, 6] = 1e6  # finite angles beyond the polynomial's range
    got, want = kernel.evaluate(X), reference.evaluate(X)
    assert_agree(got, want, TORQUE_TERMS)
    for key in (*KEYS, *TORQUE_TERMS):  # the flagged candidates come from numpy itself
        np.testing.assert_array_equal(got[key][1:4], want[key][1:4], err_msg=key)
    # no NaN in the torque terms either: a non-finite gait's are NONFINITE_SCORE
    assert not want["finite"][1:3].any()
    for key in TORQUE_TERMS:
        assert np.isfinite(want[key]).all(), key
        assert (want[key][1:3] == NONFINITE_SCORE).all(), key


def test_torque_objective_takes_the_kernel_by_the_backend_rule(robot):
    def uses_kernel(dt: float, **kwargs) -> bool:
        return TorqueLimitedObjective(robot, ModifiedCPG(), dt=dt, **kwargs)._uses_kernel()

    assert uses_kernel(0.01, backend="numba") and uses_kernel(0.001)
    assert not uses_kernel(0.01) and not uses_kernel(0.001, backend="numpy")


def test_chain_coefficients_rebuild_the_torques_or_refuse(robot):
    C6 = InverseDynamics(robot)._C6
    W, b, _, _ = robot.zmp_sums
    assert chain_coefficients(C6, W, b, robot.gravity) is not None
    other = C6.copy()
    other[5, 0] = 1e-3  # a swing-ankle torque the chain cannot express
    assert chain_coefficients(other, W, b, robot.gravity) is None
    # the steps are eq. (1)'s direction moments: other mass sums do not rebuild them
    assert chain_coefficients(C6, 1.01 * W, b, robot.gravity) is None


def with_inertia(robot, inertia: float):
    """The robot with every shank and thigh link given a pitch inertia (kg m^2)."""
    leg = [dict(vars(link)) for link in robot.links]
    for link in leg:
        link["inertia"] = inertia if link["segment"] in ("shank", "thigh") else 0.0
    return type(robot)(
        robot.name, leg, robot.trunk_length, robot.trunk_mass, robot.trunk_com, robot.gravity
    )


@pytest.mark.parametrize("inertia", [0.0, 2e-4])
def test_chain_torques_are_the_role_torques(robot, inertia):
    """The chain from eq. (1)'s direction moments against the 28-feature inverse dynamics."""
    model = with_inertia(robot, inertia)
    objective = PaperObjective(model, ModifiedCPG(), dt=0.01)
    X = np.random.default_rng(5).uniform(-1, 1, (40, 11))
    X[0] = ModifiedCPG.paper_params
    leg, kinematics = objective.step_kinematics(X)
    directions = step_directions(leg, objective.n_step)
    dynamics = InverseDynamics(model)
    want, _ = dynamics.role_torques(*directions)
    got = chain_torques(
        dynamics.chain, kinematics.unit_accelerations[0], directions[2],
        kinematics.direction_moments,
    )  # fmt: skip
    scale = np.abs(want).max(axis=(0, 2), keepdims=True)
    np.testing.assert_allclose(got, want, rtol=0, atol=1e-12)
    assert (np.abs(got - want) <= 1e-12 * scale).all()
    # each direction's psi'' term is its segment's inertia (one link a segment here)
    np.testing.assert_allclose(np.abs(dynamics.chain[8:]), inertia, rtol=1e-12)


def test_torque_terms_of_a_robot_with_link_inertia_match_numpy(robot):
    kernel, reference = pair(
        with_inertia(robot, 2e-4), "modified", 0.001, TorqueLimitedObjective, torque_limit=0.5
    )
    X = np.random.default_rng(8).uniform(-0.3, 0.3, (20, 11))
    X[0] = ModifiedCPG.paper_params
    got, want = kernel.evaluate(X), reference.evaluate(X)
    assert_agree(got, want, (*KEYS, *TORQUE_TERMS))
    rigid = TorqueLimitedObjective(robot, ModifiedCPG(), dt=0.001, torque_limit=0.5).evaluate(X)
    assert (np.abs(got["peak_tau_knee"] - rigid["peak_tau_knee"]) > 1e-6).any()


@pytest.mark.parametrize(
    "kwargs, message",
    [
        ({"backend": "cuda"}, "backend must be one of auto, numba, numpy, got 'cuda'"),
        ({"threads": 0}, "threads must be an integer >= 1, got 0"),
        ({"threads": 1.5}, "threads must be an integer >= 1, got 1.5"),
    ],
)
def test_bad_backend_or_threads(robot, kwargs, message):
    with pytest.raises(ValueError, match=message):
        PaperObjective(robot, ModifiedCPG(), **kwargs)


def test_falls_back_to_numpy_without_numba(robot, paper_modified, monkeypatch, caplog):
    monkeypatch.setitem(sys.modules, "numba", None)  # import numba raises ImportError
    monkeypatch.delitem(sys.modules, "gaitlab.kernel", raising=False)
    monkeypatch.delattr(gaitlab, "kernel", raising=False)
    objective_module.compiled_kernel.cache_clear()
    try:
        with caplog.at_level(logging.INFO, logger="gaitlab.objective"):
            first = PaperObjective(robot, ModifiedCPG(), backend="numba")
            second = PaperObjective(robot, ModifiedCPG(), backend="numba")
            terms = first.evaluate(paper_modified)
            second.evaluate(paper_modified)
        assert not first._uses_kernel()
        lines = [r.getMessage() for r in caplog.records if "numba is not available" in r.message]
        assert len(lines) == 1, caplog.text
        reference = PaperObjective(robot, ModifiedCPG(), backend="numpy").evaluate(paper_modified)
        for key in (*KEYS, "feasible"):
            np.testing.assert_array_equal(terms[key], reference[key], err_msg=key)
    finally:
        monkeypatch.undo()
        objective_module.compiled_kernel.cache_clear()


def test_auto_backend_compiles_fine_grids_only(robot):
    assert not PaperObjective(robot, ModifiedCPG(), dt=0.01)._uses_kernel()
    assert PaperObjective(robot, ModifiedCPG(), dt=0.002)._uses_kernel()
    assert PaperObjective(robot, ModifiedCPG(), dt=0.01, backend="numba")._uses_kernel()


def test_cli_switches_backend_and_rejects_a_bad_one(tmp_path, run_cli):
    numpy_run = run_cli(tmp_path, "task=evaluate", "objective.backend=numpy", "dt=0.001")
    kernel_run = run_cli(tmp_path, "task=evaluate", "dt=0.001")
    assert numpy_run.returncode == 0 and kernel_run.returncode == 0, numpy_run.stderr

    def terms(run):  # the printed table of terms, 6 significant digits
        return [line for line in run.stdout.splitlines() if line.startswith("  ")]

    assert len(terms(numpy_run)) > 15 and terms(numpy_run) == terms(kernel_run)
    bad = run_cli(tmp_path, "task=evaluate", "objective.backend=cuda")
    assert bad.returncode == 2
    assert bad.stderr.strip().splitlines() == [
        "gaitlab: error: objective.backend: backend must be one of auto, numba, numpy, got 'cuda'"
    ]


def test_compiled_code_is_cached_outside_the_package():
    """A cache inside site-packages/gaitlab would outlive an uninstall and shadow a later
    editable install (a namespace package left behind)."""
    from gaitlab import kernel
    from gaitlab.optim import compiled

    package = Path(gaitlab.__file__).resolve().parent
    for dispatcher in (kernel.sincos, compiled.smallest_keys):
        cache_path = Path(dispatcher._cache._cache_path).resolve()
        assert package not in (cache_path, *cache_path.parents), cache_path


def test_cache_dir_is_the_users_unless_numba_cache_dir_is_set(tmp_path, monkeypatch):
    import numba

    from gaitlab.numba_cache import use_cache_dir

    monkeypatch.setattr(numba.config, "CACHE_DIR", "")
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "xdg"))
    assert use_cache_dir() == tmp_path / "xdg" / "gaitlab" / "numba"
    assert (tmp_path / "xdg" / "gaitlab" / "numba").is_dir()
    monkeypatch.setattr(numba.config, "CACHE_DIR", str(tmp_path / "mine"))
    assert use_cache_dir() == tmp_path / "mine"


def test_cache_dir_in_the_temporary_directory_is_the_users_alone(tmp_path, monkeypatch):
    """Where the user's cache directory cannot be made, the cache goes under the temporary
    directory, into a directory nobody else may write (numba unpickles what it finds there):
    ``gaitlab-numba-cache-<uid>``, or where that is not the user's alone, a new one."""
    import stat

    import numba

    from gaitlab.numba_cache import use_cache_dir

    monkeypatch.setattr(numba.config, "CACHE_DIR", "")
    (tmp_path / "a-file").touch()
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "a-file"))  # cannot hold a directory
    monkeypatch.setattr(tempfile, "tempdir", str(tmp_path))
    shared = tmp_path / f"gaitlab-numba-cache-{os.getuid()}"
    assert use_cache_dir() == shared
    assert stat.S_IMODE(shared.stat().st_mode) == 0o700
    monkeypatch.setattr(numba.config, "CACHE_DIR", "")
    shared.chmod(0o777)  # as a directory another user made first would be
    own = use_cache_dir()
    assert own != shared and own.parent == tmp_path and own.is_dir()
    assert stat.S_IMODE(own.stat().st_mode) == 0o700
    monkeypatch.setattr(numba.config, "CACHE_DIR", "")
    shared.rmdir()
    shared.symlink_to(own)
    assert use_cache_dir() not in (shared, own)


@pytest.mark.parametrize("kind", ["modified", "original"])
@pytest.mark.parametrize("dt, count", [(0.01, 600), (0.001, 60)])
def test_continuous_time_terms_match_numpy(robot, kind, dt, count):
    kernel, reference = pair(robot, kind, dt, WalkableObjective)
    rng = np.random.default_rng(21)
    X = GENERATORS[kind].paper_params + rng.normal(0, 0.03, (count, 11))
    X[count // 2 :] = rng.uniform(-0.5, 0.5, (count - count // 2, 11))
    X[0] = GENERATORS[kind].paper_params
    R = rng.uniform(0.5, 1.1, (count, 4))
    for R_arg in (None, R):
        got, want = kernel.evaluate(X, R_arg), reference.evaluate(X, R_arg)
        assert_agree(got, want, (*KEYS, *CONTINUOUS))
    want = reference.evaluate(X)
    assert (want["clearance_deficit"] > 0).any()
    # the paper's modified gait keeps 1.04 mm at the window's ends: 0.46 mm short of 1.5 mm
    assert kind == "original" or want["clearance_deficit"][0] == pytest.approx(4.606e-4, rel=1e-3)
    assert (want["sole_penetration"] > 0).any()
    threaded = WalkableObjective(robot, GENERATORS[kind](), dt=dt, backend="numba", threads=2)
    two = threaded.evaluate(X, R)
    for key in (*KEYS, *CONTINUOUS, "feasible"):
        np.testing.assert_array_equal(two[key], got[key], err_msg=key)
    # Continuous time without the clearance (the setting alone) has no clearance term.
    bare = PaperObjective(robot, GENERATORS[kind](), dt=dt, backend="numba", continuous_time=True)
    assert "clearance_deficit" not in bare.evaluate(X[:3])


def test_continuous_terms_of_non_finite_inputs_are_numpys(robot, paper_modified):
    kernel, reference = pair(robot, "modified", 0.001, WalkableObjective)
    X = np.tile(paper_modified, (4, 1))
    X[1, 0] = np.nan
    X[2, 3] = np.inf
    X[3, 6] = 1e6
    got, want = kernel.evaluate(X), reference.evaluate(X)
    for key in (*KEYS, *CONTINUOUS):
        np.testing.assert_array_equal(got[key][1:3], want[key][1:3], err_msg=key)
        assert np.isfinite(want[key]).all(), key
