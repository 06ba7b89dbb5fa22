"""Closed-form inverse dynamics of the sagittal biped: joint torques, power, energy, impulses.

The same link table and the same closed-form accelerations as the ZMP of eq. (1)
(``PlanarBiped.point_coefficients``, ``PlanarBiped.kinematics``): every mass point is
``height + A @ u(psi)`` relative to the support sole, with the four directions
``DIRECTIONS`` (support shank, support thigh, swing thigh, swing shank).

The support foot is fixed to the ground. The torque at a joint is found from the part of the
robot on the far side of the joint from the support foot (everything above a support-leg
joint, the leg below a swing-leg joint): about the joint point P, the moment that part needs is

    N = sum_i m_i (r_i - P) x (a_i - g) + sum_k I_k psi_k''     (y component, x forward)

over its mass points i and its segments k (``Link.inertia``, 0 in eq. 1). With the points'
positions linear in u = (sin psi, cos psi), N is a fixed linear form in 28 features per
sample: Q_kl = cos psi_k a_y,l + sin psi_k (-a_z,l) (the unit vectors' accelerations, as in
``PlanarBiped.kinematics``), a_y,k, sin psi_k and psi_k''. So all six torques of a population
are one (7 x 28) matrix product per sample block (the seventh row is the ground moment about
the support sole).

Sign convention (the generators' joint angles): a joint's torque tau is the torque the link
nearer the trunk exerts on the link nearer the foot, positive in the direction that
increases the joint angle, so tau * omega is the power the joint's actuator delivers. The
hinge axis is +y in a frame with x forward and z up, as in the MuJoCo model of gaitlab.sim.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from gaitlab.generators.base import JOINTS, GaitTrajectories
from gaitlab.robot import DIRECTIONS, SEGMENTS, PlanarBiped, unit_accelerations

#: The six joints by role, support leg first (the order of ``InverseDynamics.role_torques``).
ROLE_JOINTS = (
    "support_hip",
    "support_knee",
    "support_ankle",
    "swing_hip",
    "swing_knee",
    "swing_ankle",
)
#: Joint kinds, for peaks over both legs.
JOINT_KINDS = ("hip", "knee", "ankle")
_N_FEATURES = 16 + 3 * len(DIRECTIONS)
# Feature offsets of ``InverseDynamics``: Q_kl at 4 k + l, then a_y, sin psi and psi''.
_F_AY, _F_SIN, _F_ACC = 16, 20, 24

# Layout of the chain coefficients (``chain_coefficients``): the swing ankle's a_y
# coefficients, the pelvis and trunk's a_y coefficients (together a 2 x 4 block), then each
# direction's psi'' coefficient (its segment's inertia, with the step's sign).
CHAIN_ANKLE, CHAIN_TRUNK, CHAIN_INERTIA, CHAIN_SIZE = 0, 4, 8, 12
#: The chain's segments: (direction k, the role whose torque it gives, the role it adds to).
_CHAIN = ((3, 4, 5), (2, 3, 4), (1, 1, 0), (0, 2, 1))
#: The sign of ``PlanarBiped.kinematics``' direction moment M_k in the step along segment k:
#: the support leg's torques are those of the part above each joint, negated.
STEP_SIGNS = (-1.0, -1.0, 1.0, 1.0)
_STEP_UFUNCS = tuple(np.add if sign > 0 else np.subtract for sign in STEP_SIGNS)


@dataclass
class JointTorques:
    """Joint torques (N m) and actuator power (W) of a population over time.

    ``tau`` and ``power`` have shape (6, P, T), joints in ``JOINTS`` order (rhs, rks, ras,
    lhs, lks, las); ``ground_moment`` (P, T) is the ground's moment on the robot about the
    support sole's origin (under the ankle).
    """

    t: np.ndarray
    tau: np.ndarray
    power: np.ndarray
    ground_moment: np.ndarray

    def peak(self) -> dict[str, np.ndarray]:
        """Peak |tau| per joint kind over both legs and all samples, arrays of length P."""
        out = {}
        for k, kind in enumerate(JOINT_KINDS):
            out[kind] = np.abs(self.tau[[k, k + 3]]).max(axis=(0, 2))
        return out


class InverseDynamics:
    """Joint torques of the sagittal biped (see the module docstring), batched.

    Parameters
    ----------
    robot:
        The biped; its link table gives the mass points and segment inertias.
    """

    def __init__(self, robot: PlanarBiped) -> None:
        self.robot = robot
        A, height, mass, labels = robot.point_table()
        l_shank = robot.segment_length("shank")
        l_thigh = robot.segment_length("thigh")
        h = robot.ankle_height
        inertia = {
            seg: sum(link.inertia for link in robot.links if link.segment == seg)
            for seg in SEGMENTS
        }
        # Direction of each moving segment (feet, pelvis and trunk stay level / upright).
        direction = {
            ("support", "shank"): 0,
            ("support", "thigh"): 1,
            ("swing", "thigh"): 2,
            ("swing", "shank"): 3,
        }

        def part(keep: list[tuple[str, str]]) -> np.ndarray:
            return np.array([label in keep for label in labels])

        everything_but_foot = [lab for lab in labels if lab != ("support", "foot")]
        above_knee = [lab for lab in everything_but_foot if lab != ("support", "shank")]
        above_hip = [lab for lab in above_knee if lab != ("support", "thigh")]
        swing_leg = [("swing", "thigh"), ("swing", "shank"), ("swing", "foot")]
        # (points of the far side, joint point coefficients a_P, h_P, sign): support-leg
        # torques act on the part below (the foot side), so tau = -N of the part above.
        joints = [
            (above_hip, (l_shank, l_thigh, 0, 0), h, -1.0),
            (above_knee, (l_shank, 0, 0, 0), h, -1.0),
            (everything_but_foot, (0, 0, 0, 0), h, -1.0),
            (swing_leg, (l_shank, l_thigh, 0, 0), h, 1.0),
            (swing_leg[1:], (l_shank, l_thigh, -l_thigh, 0), h, 1.0),
            (swing_leg[2:], (l_shank, l_thigh, -l_thigh, -l_shank), h, 1.0),
            (labels, (0, 0, 0, 0), 0.0, 1.0),  # the ground's moment about the support sole
        ]
        g = robot.gravity
        rows = []
        for keep, a_p, h_p, sign in joints:
            sel = part(keep)
            m, a, hh = mass[sel], A[sel], height[sel]
            a_p = np.asarray(a_p, dtype=float)
            b = m @ a
            W = (a.T * m) @ a
            e = (m * hh) @ a
            c = np.zeros(len(DIRECTIONS))
            for (role, seg), k in direction.items():
                if (role, seg) in keep:
                    c[k] += inertia[seg]
            quad = W - np.outer(a_p, b)  # multiplies Q_kl
            lin_acc = e - h_p * b  # multiplies a_y,k
            lin_sin = g * (m.sum() * a_p - b)  # multiplies sin psi_k
            rows.append(sign * np.concatenate([quad.ravel(), lin_acc, lin_sin, c]))
        self._C = np.array(rows)  # (7, 28)
        self._C6 = np.ascontiguousarray(self._C[:6])
        W, b, _, _ = robot.zmp_sums
        #: The torques as ``chain_coefficients``' chain (None if this robot's are not one).
        self.chain = chain_coefficients(self._C6, W, b, g)
        self._C_impulse = self._C.copy()
        self._C_impulse[:, 16 + 4 : 16 + 8] = 0.0  # no gravity in an impulse

    def _features(
        self,
        angles: np.ndarray,
        rates: np.ndarray,
        accels: np.ndarray,
        trig: tuple[np.ndarray, np.ndarray] | None = None,
    ) -> np.ndarray:
        """The 28 features per sample of (4, N) direction arrays, shape (28, N).

        ``trig`` is (sin, cos) of ``angles`` if already computed (they are most of the cost).
        """
        sin, cos = (np.sin(angles), np.cos(angles)) if trig is None else trig
        acc_y, neg_acc_z = unit_accelerations(rates, accels, sin, cos)
        F = np.empty((_N_FEATURES, angles.shape[1]))
        for k in range(len(DIRECTIONS)):  # Q_kl, l = 0..3 (row by row: no broadcasting)
            Q_k = F[4 * k : 4 * k + 4]
            np.multiply(cos[k], acc_y, out=Q_k)
            Q_k += sin[k] * neg_acc_z
        F[16:20] = acc_y
        F[20:24] = sin
        F[24:28] = accels
        return F

    def role_torques(
        self,
        angles: np.ndarray,
        rates: np.ndarray,
        accels: np.ndarray,
        trig: tuple[np.ndarray, np.ndarray] | None = None,
        ground: bool = True,
    ) -> tuple[np.ndarray, np.ndarray | None]:
        """Torques of the six joints by role and the ground moment.

        ``angles``, ``rates``, ``accels``: (4, P, T) direction arrays as for
        ``PlanarBiped.kinematics``; ``trig`` their (sin, cos) if at hand; ``ground=False``
        leaves out the ground moment (returned as None). Returns ``(tau, ground)``: tau
        (6, P, T) in ``ROLE_JOINTS`` order, ground (P, T) the ground's moment on the robot
        about the support sole (N m); ZMP_y of eq. (1) is -ground / (vertical ground force).
        """
        shape = angles.shape[1:]
        flat = (len(DIRECTIONS), -1)
        if trig is not None:
            trig = (trig[0].reshape(flat), trig[1].reshape(flat))
        F = self._features(angles.reshape(flat), rates.reshape(flat), accels.reshape(flat), trig)
        rows = 7 if ground else 6
        out = ((self._C if ground else self._C6) @ F).reshape((rows, *shape))
        return out[:6], (out[6] if ground else None)

    def role_impulses(self, angles: np.ndarray, jumps: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Joint impulses (N m s) for a jump ``jumps`` of the direction rates at ``angles``.

        A rigid robot whose joint velocities jump needs, over an instant, angular impulses
        equal to the jump of each far side's angular momentum about its joint (the same
        linear form as the torques, with accelerations replaced by the velocity jumps and no
        gravity). Shapes as ``role_torques`` with ``jumps`` in place of the rates; returns
        the six joint impulses by role and the ground's moment impulse about the support
        sole.
        """
        shape = angles.shape[1:]
        flat = (len(DIRECTIONS), -1)
        a = angles.reshape(flat)
        F = self._features(a, np.zeros_like(a), jumps.reshape(flat))
        out = (self._C_impulse @ F).reshape((7, *shape))
        return out[:6], out[6]


def chain_coefficients(
    C6: np.ndarray, W: np.ndarray, b: np.ndarray, gravity: float, rtol: float = 1e-12
) -> np.ndarray | None:
    """The six role torques of ``InverseDynamics`` as a chain along the joints, or None.

    The torque at a joint is the moment N_S(P) of the part S beyond it about the joint point
    P (see the module docstring). Adding the segment B between P and the next joint P' gives

        N_{S+B}(P') = N_S(P) + (P - P') x F_S + N_B(P'),    F_S = sum_S m (a - g),

    and P - P' is the segment's own direction psi_k times its length. Summed, the step is
    the moment that direction k's lever arms carry, M_k of ``PlanarBiped.kinematics``
    (the terms of eq. (1)'s numerator; ``W``, ``b`` and ``gravity`` are the robot's
    ``zmp_sums`` and g), plus I_k psi_k'' of the segment's inertia, both with the sign
    ``STEP_SIGNS[k]``. The chain runs swing ankle (its foot only translates: an a_y term)
    -> swing knee -> swing hip; support hip = -(swing hip) plus the pelvis and trunk (which
    only translate: an a_y term) -> support knee -> support ankle. Packed: the two a_y terms
    and the four psi'' coefficients STEP_SIGNS[k] I_k (``CHAIN_SIZE`` numbers, against 6 x
    28 of ``C6``). ``chain_torques`` and the compiled kernel evaluate it.

    Returns None where ``C6`` rebuilt from the chain differs by more than ``rtol`` times
    its largest coefficient, i.e. a robot whose inverse dynamics are not this chain.
    """
    C = np.array(C6, dtype=float)
    for k in range(4):  # I_k psi_k'' = I_k Q_kk
        C[:, 5 * k] += C[:, _F_ACC + k]
        C[:, _F_ACC + k] = 0.0
    ay = slice(_F_AY, _F_AY + 4)
    packed = np.zeros(CHAIN_SIZE)
    packed[CHAIN_ANKLE : CHAIN_ANKLE + 4] = C[5, ay]
    packed[CHAIN_TRUNK : CHAIN_TRUNK + 4] = C[0, ay] + C[3, ay]
    model = np.zeros_like(C)  # C rebuilt from the packed coefficients, as the chain sums
    model[5, ay] = packed[CHAIN_ANKLE : CHAIN_ANKLE + 4]
    for k, role, previous in _CHAIN:
        sign = STEP_SIGNS[k]
        inertia = (C[role] - C[previous])[5 * k] - sign * W[k, k]
        packed[CHAIN_INERTIA + k] = inertia
        if role == 1:  # support hip, before the support knee: -(swing hip) + trunk
            model[0, ay] = packed[CHAIN_TRUNK : CHAIN_TRUNK + 4]
            model[0] -= model[3]
        model[role] = model[previous]
        model[role, 4 * k : 4 * k + 4] += sign * W[k]
        model[role, 5 * k] += inertia
        model[role, _F_SIN + k] -= sign * gravity * b[k]
    if np.abs(model - C).max() > rtol * np.abs(C).max():
        return None
    return packed


def chain_torques(
    chain: np.ndarray, acc_y: np.ndarray, accels: np.ndarray, moments: np.ndarray
) -> np.ndarray:
    """The six role torques (6, P, T) by ``chain_coefficients``' chain, from the (4, P, T)
    unit vectors' acc_y (``gaitlab.robot.unit_accelerations``), the directions' psi'' and
    their moments M_k (``Kinematics.direction_moments``): the numpy twin of the kernel's
    torque terms, a few array additions where ``InverseDynamics.role_torques`` builds a
    (28, P T) feature matrix."""
    shape = acc_y.shape[1:]
    flat = (len(DIRECTIONS), -1)
    acc_y, steps = acc_y.reshape(flat), moments.reshape(flat)
    inertia = chain[CHAIN_INERTIA:CHAIN_SIZE]
    if inertia.any():  # the step sign_k (M_k + I_k psi_k''), inertia[k] = sign_k I_k
        steps = steps + (np.multiply(STEP_SIGNS, inertia))[:, None] * accels.reshape(flat)
    ankle, trunk = chain[CHAIN_ANKLE:CHAIN_INERTIA].reshape(2, 4) @ acc_y  # the two a_y terms
    tau = np.empty((6, acc_y.shape[1]))
    step = _STEP_UFUNCS
    tau[5] = ankle
    step[3](ankle, steps[3], out=tau[4])
    step[2](tau[4], steps[2], out=tau[3])
    np.subtract(trunk, tau[3], out=tau[0])
    step[1](tau[0], steps[1], out=tau[1])
    step[0](tau[1], steps[0], out=tau[2])
    return tau.reshape((6, *shape))


def _by_joint(role: np.ndarray, support_right: np.ndarray) -> np.ndarray:
    """Role-ordered (support hip..ankle, swing hip..ankle) arrays to ``JOINTS`` order."""
    right = np.where(support_right, role[:3], role[3:])
    left = np.where(support_right, role[3:], role[:3])
    return np.concatenate([right, left])


def support_swing_directions(
    traj: GaitTrajectories, support_right: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The (4, P, T) direction arrays (angle, rate, acceleration) of a two-leg trajectory."""
    out = []
    for values in (traj.theta, traj.omega, traj.alpha):
        right_thigh, right_shank = values[0], values[0] + values[1]
        left_thigh, left_shank = values[3], values[3] + values[4]
        sup_thigh = np.where(support_right, right_thigh, left_thigh)
        sup_shank = np.where(support_right, right_shank, left_shank)
        sw_thigh = np.where(support_right, left_thigh, right_thigh)
        sw_shank = np.where(support_right, left_shank, right_shank)
        out.append(np.stack([sup_shank, sup_thigh, sw_thigh, sw_shank]))
    return tuple(out)


def joint_torques(
    robot: PlanarBiped, traj: GaitTrajectories, support_right: np.ndarray
) -> JointTorques:
    """Torques and power of every joint of a two-leg trajectory (``JOINTS`` order).

    ``support_right`` (T,) says which foot is on the ground at each sample (as for
    ``gaitlab.objective.simulate``).
    """
    dyn = InverseDynamics(robot)
    role, ground = dyn.role_torques(*support_swing_directions(traj, support_right))
    tau = _by_joint(role, support_right)
    return JointTorques(t=traj.t, tau=tau, power=tau * traj.omega, ground_moment=ground)


def energy_per_step(torques: JointTorques, dt: float, steps: int = 2) -> np.ndarray:
    """Mechanical energy per step (J): sum over joints and samples of |tau omega| dt, over
    ``steps`` steps (a gait cycle has two). Shape (P,)."""
    return np.abs(torques.power).sum(axis=(0, 2)) * dt / steps


def net_work_per_step(torques: JointTorques, dt: float, steps: int = 2) -> np.ndarray:
    """Net mechanical work per step (J): positive minus negative work; ~0 for a periodic gait."""
    return torques.power.sum(axis=(0, 2)) * dt / steps


@dataclass
class VelocityJump:
    """A velocity discontinuity of a gait and the impulses a rigid robot needs there.

    ``t`` the instant (s); ``jump`` the joint velocity jumps (6,) in ``JOINTS`` order
    (rad/s); ``impulse`` the joint impulses (6,) in ``JOINTS`` order and
    ``ground_impulse`` the ground's moment impulse about the support sole (N m s).
    """

    t: float
    jump: np.ndarray
    impulse: np.ndarray
    ground_impulse: float


def velocity_jumps(
    robot: PlanarBiped,
    generator,
    X: np.ndarray,
    t: np.ndarray,
    R: np.ndarray | None = None,
    tolerance: float = 1e-6,
    eps: float = 1e-9,
) -> list[VelocityJump]:
    """The instants among ``t`` where a gait's joint velocities jump, and their impulses.

    The closed-form trajectories are evaluated just before and after each sample (+-eps);
    a jump larger than ``tolerance`` rad/s in any joint is reported. The original GAOFSF
    (no B4, B5) jumps at t3 and t6, where its two hip pieces meet; the modified CPG never.
    The impulses are not in the smooth torques of ``joint_torques``.
    """
    X = np.atleast_2d(np.asarray(X, dtype=float))[:1]
    t = np.asarray(t, dtype=float)
    before = generator.trajectories(X, t - eps, R)
    after = generator.trajectories(X, t + eps, R)
    jump = after.omega[:, 0] - before.omega[:, 0]  # (6, T)
    where = np.flatnonzero(np.abs(jump).max(axis=0) > tolerance)
    if where.size == 0:
        return []
    support = generator.support_is_right(t[where])
    sub = GaitTrajectories(
        t=t[where],
        theta=before.theta[:, :, where],
        omega=after.omega[:, :, where] - before.omega[:, :, where],
        alpha=np.zeros_like(before.alpha[:, :, where]),
    )
    angles, jumps, _ = support_swing_directions(sub, support)
    role, ground = InverseDynamics(robot).role_impulses(angles, jumps)
    impulse = _by_joint(role, support)[:, 0]
    return [
        VelocityJump(float(t[w]), jump[:, w].copy(), impulse[:, i].copy(), float(ground[0, i]))
        for i, w in enumerate(where)
    ]


__all__ = [
    "CHAIN_ANKLE",
    "CHAIN_INERTIA",
    "CHAIN_SIZE",
    "CHAIN_TRUNK",
    "JOINTS",
    "JOINT_KINDS",
    "ROLE_JOINTS",
    "STEP_SIGNS",
    "InverseDynamics",
    "JointTorques",
    "VelocityJump",
    "chain_coefficients",
    "chain_torques",
    "energy_per_step",
    "joint_torques",
    "net_work_per_step",
    "support_swing_directions",
    "velocity_jumps",
]
