"""Closed-form inverse dynamics against MuJoCo's mj_inverse, and the torque reference values."""

from __future__ import annotations

import numpy as np
import pytest

from gaitlab.dynamics import (
    InverseDynamics,
    energy_per_step,
    joint_torques,
    net_work_per_step,
    support_swing_directions,
    velocity_jumps,
)
from gaitlab.generators import ModifiedCPG, OriginalGAOFSF
from gaitlab.objective import PaperObjective
from gaitlab.tasks.common import load_robot

mujoco = pytest.importorskip("mujoco")
from gaitlab.sim.mjcf import BipedModel  # noqa: E402

ROBOT = load_robot()


def _support_rooted_state(values: np.ndarray, support_right: np.ndarray) -> np.ndarray:
    """Joint values (6, T) in JOINTS order -> the support-rooted model's qpos/qvel/qacc."""
    right, left = values[:3], values[3:]
    sup = np.where(support_right, right, left)
    swing = np.where(support_right, left, right)
    root = np.zeros((3, values.shape[1]))
    return np.concatenate([root, -sup[::-1], swing])  # sup ankle, knee, hip; swing hip..ankle


def _mujoco_inverse(robot, traj, support_right, index=0):
    model = mujoco.MjModel.from_xml_string(BipedModel(robot, inertia="point").support_rooted())
    data = mujoco.MjData(model)
    q, qd, qdd = (
        _support_rooted_state(v[:, index], support_right)
        for v in (traj.theta, traj.omega, traj.alpha)
    )
    forces = np.empty((model.nv, q.shape[1]))
    for k in range(q.shape[1]):
        data.qpos[:], data.qvel[:], data.qacc[:] = q[:, k], qd[:, k], qdd[:, k]
        mujoco.mj_inverse(model, data)
        forces[:, k] = data.qfrc_inverse
    return forces


def _cases():
    rng = np.random.default_rng(3)
    yield ModifiedCPG(), np.array(ModifiedCPG.paper_params)[None]
    yield OriginalGAOFSF(), np.array(OriginalGAOFSF.paper_params)[None]
    yield ModifiedCPG(), rng.uniform(-0.3, 0.3, (2, 11))
    yield OriginalGAOFSF(), rng.uniform(-0.3, 0.3, (1, 11))


@pytest.mark.parametrize("generator, X", list(_cases()))
def test_torques_and_zmp_match_mj_inverse(generator, X):
    objective = PaperObjective(ROBOT, generator, dt=0.02)
    sim = objective.simulate(X)
    traj, support = sim.trajectories, sim.support_right
    role, ground = InverseDynamics(ROBOT).role_torques(*support_swing_directions(traj, support))
    for p in range(X.shape[0]):
        forces = _mujoco_inverse(ROBOT, traj, support, p)
        # Support-leg joints have negated angles in the support-rooted model.
        mine = np.concatenate([-role[2::-1, p], role[3:, p]])
        assert np.abs(forces[3:] - mine).max() < 1e-9
        zmp = -forces[2] / forces[1]  # ground moment about the sole / vertical force
        assert np.abs(zmp - sim.kinematics.zmp_y[p]).max() < 1e-9
        assert np.abs(forces[2] - ground[p]).max() < 1e-9


def test_paper_modified_gait_reference_values():
    objective = PaperObjective(ROBOT, ModifiedCPG(), dt=0.001)
    sim = objective.simulate(np.array(ModifiedCPG.paper_params)[None])
    torques = joint_torques(ROBOT, sim.trajectories, sim.support_right)
    peak = torques.peak()
    for kind, ref in (("hip", 0.083), ("knee", 0.376), ("ankle", 0.399)):
        assert peak[kind][0] == pytest.approx(ref, rel=0.02)
    assert energy_per_step(torques, 0.001)[0] == pytest.approx(0.257, rel=0.02)
    assert abs(net_work_per_step(torques, 0.001)[0]) < 0.01 * 0.257


def test_link_inertia_adds_segment_term():
    """A segment inertia I adds I * psi'' of every moving segment beyond the joint."""
    leg = [dict(vars(link)) for link in ROBOT.links]
    for link in leg:
        link["inertia"] = 1e-4 if link["segment"] == "shank" else 0.0
    robot = type(ROBOT)(ROBOT.name, leg, ROBOT.trunk_length, ROBOT.trunk_mass)
    objective = PaperObjective(ROBOT, ModifiedCPG(), dt=0.05)
    sim = objective.simulate(np.array(ModifiedCPG.paper_params)[None])
    directions = support_swing_directions(sim.trajectories, sim.support_right)
    base, _ = InverseDynamics(ROBOT).role_torques(*directions)
    more, _ = InverseDynamics(robot).role_torques(*directions)
    accels = directions[2]
    # Swing knee: only the swing shank beyond it; support hip: swing thigh and shank.
    np.testing.assert_allclose(more[4] - base[4], 1e-4 * accels[3], atol=1e-15)
    np.testing.assert_allclose(more[0] - base[0], -1e-4 * accels[3], atol=1e-15)


def test_original_gait_velocity_jumps_need_a_ground_impulse():
    generator = OriginalGAOFSF()
    t = PaperObjective(ROBOT, generator, dt=0.01).cycle_times()
    jumps = velocity_jumps(ROBOT, generator, np.array(generator.paper_params), t)
    by_time = {round(j.t, 6): j for j in jumps}
    for instant in (0.0, 1.0):  # the hip pieces meet without B4, B5
        assert abs(by_time[instant].ground_impulse) == pytest.approx(0.041, rel=0.02)
    assert velocity_jumps(ROBOT, ModifiedCPG(), np.array(ModifiedCPG.paper_params), t) == []
    # The impulses are M(q) times the velocity jump of the support-rooted model.
    model = mujoco.MjModel.from_xml_string(BipedModel(ROBOT, inertia="point").support_rooted())
    data = mujoco.MjData(model)
    jump = by_time[1.0]
    traj = generator.trajectories(np.array(generator.paper_params)[None], np.array([1.0 - 1e-9]))
    support = generator.support_is_right(np.array([1.0]))
    data.qpos[:] = _support_rooted_state(traj.theta[:, 0], support)[:, 0]
    mujoco.mj_forward(model, data)
    M = np.zeros((model.nv, model.nv))
    mujoco.mj_fullM(model, data, M)
    dq = _support_rooted_state(jump.jump[:, None], support)[:, 0]
    generalized = M @ dq
    assert generalized[2] == pytest.approx(jump.ground_impulse, abs=1e-9)
    right_support = bool(support[0])
    sup = jump.impulse[:3] if right_support else jump.impulse[3:]
    swing = jump.impulse[3:] if right_support else jump.impulse[:3]
    np.testing.assert_allclose(generalized[3:6], -sup[::-1], atol=1e-9)
    np.testing.assert_allclose(generalized[6:], swing, atol=1e-9)


def test_evaluate_writes_torques_and_impulses(run_cli, tmp_path):
    import pandas as pd

    proc = run_cli(tmp_path, "task=evaluate", "generator=original", "hydra.run.dir=out")
    assert proc.returncode == 0, proc.stderr
    assert "velocity jump at t = 1.000 s: ground moment impulse" in proc.stdout
    row = pd.read_parquet(tmp_path / "out" / "evaluation.parquet").iloc[0]
    assert row["velocity_jumps"] == 6 and row["max_ground_impulse"] == pytest.approx(0.041, 0.02)
    assert 0 < row["peak_tau_hip"] < row["peak_tau_knee"]
    trajectory = pd.read_parquet(tmp_path / "out" / "trajectory.parquet")
    np.testing.assert_allclose(
        trajectory["power_rks"], trajectory["tau_rks"] * trajectory["omega_rks"]
    )
