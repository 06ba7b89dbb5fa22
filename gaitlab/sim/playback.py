"""Play a gait on the MuJoCo biped: position servos track the joint trajectories open loop.

A ``GaitReference`` is the gait to play, sampled at the simulation's timestep: joint angles
and velocities (``JOINTS`` order), which foot the model has on the ground, the model's
ZMP_y (eq. 1, from the support foot's centre) and the landing instants with their commanded
and model step lengths. ``steady_reference`` makes one for the steady gait (cycles of the
generator's cycle), ``walk_reference`` for a walk of ``gaitlab.walking.simulate_walk``.

``simulate`` starts the MuJoCo model (gaitlab.sim.mjcf, trunk root) in the reference's first
state with the support sole on the floor, then drives every joint's position servo (kp,
kv, torque limit) with the reference angle at each step. MuJoCo steps it in C
(gaitlab.sim.rollouts, ``mujoco.rollout``); ``simulate_many`` batches many gaits and
ensemble members over threads, and the search objective (gaitlab.sim.objective) uses the
same path, so a gait's playback is the same number in both. A sample is recorded every
``save_every`` seconds and the walk judged:

**Fell** -- at some recorded sample, the trunk pitch leaves +-``pitch_limit`` (default
0.5 rad, about 29 degrees), or the hip sinks below ``height_fraction`` (default 0.5) of its
initial height, or any robot geom other than the two box feet touches the floor. The
playback stops at the first such sample; ``cycles_completed`` counts the whole gait
cycles before it.

**Centre of pressure** -- the normal-force-weighted mean of the two feet's net contacts
(each MuJoCo's contact sensor: the force-weighted centroid of the foot's contact points);
compared with the model's ZMP placed on the simulated support foot (its sole's position +
ZMP_y) at samples with ground contact.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from gaitlab.dynamics import joint_torques
from gaitlab.generators.base import JOINTS, GaitTrajectories, Generator
from gaitlab.objective import simulate as model_simulate
from gaitlab.robot import PlanarBiped
from gaitlab.sim import require_mujoco
from gaitlab.sim.mjcf import BipedModel, ContactSettings, ServoSettings
from gaitlab.sim.rollouts import FALL_REASONS, FallLimits, Recording, record

#: Nominal hip height (m) of the trunk body in the MJCF (base_z is measured from it).
HIP_HEIGHT = 0.3
#: Seconds between the recorded samples of an ensemble's perturbed playbacks: they give only
#: the verdict's measures (distance is exact at any rate), so they record a quarter as often.
PERTURBED_SAVE_EVERY = 0.004


@dataclass
class GaitReference:
    """A gait sampled at the simulation timestep (see the module docstring).

    ``t`` (N,), ``theta`` and ``omega`` (6, N); ``support_right`` (N,); ``zmp_y`` (N,);
    ``landings`` (n,) the landing instants; ``commanded`` and ``model_steps`` (n,) the
    commanded and model step lengths ending at them (m); ``period`` the gait cycle (s).
    """

    t: np.ndarray
    theta: np.ndarray
    omega: np.ndarray
    support_right: np.ndarray
    zmp_y: np.ndarray
    landings: np.ndarray
    commanded: np.ndarray
    model_steps: np.ndarray
    period: float
    trunk_v: tuple[float, float] = (0.0, 0.0)
    hip: tuple[float, float] = (0.0, 0.0)
    #: Joint accelerations (6, N), for the inverse-dynamics feed-forward.
    alpha: np.ndarray | None = None

    @property
    def nominal_distance(self) -> float:
        """The forward distance of the model's steps (m)."""
        return float(self.model_steps.sum())


def _initial_base(robot: PlanarBiped, generator: Generator, X: np.ndarray, R) -> tuple:
    """Hip position (y, z) over the support sole and trunk velocity at t = 0."""
    t0 = np.array([0.0])
    sim = model_simulate(robot, generator, X[None], t0, generator.support_is_right(t0), R)
    traj = sim.trajectories
    right = bool(sim.support_right[0])
    hip, knee = (0, 1) if right else (3, 4)
    thigh, shank = traj.theta[hip, 0, 0], traj.theta[hip, 0, 0] + traj.theta[knee, 0, 0]
    thigh_d = traj.omega[hip, 0, 0]
    shank_d = thigh_d + traj.omega[knee, 0, 0]
    ls, lt = robot.segment_length("shank"), robot.segment_length("thigh")
    hip_y = ls * math.sin(shank) + lt * math.sin(thigh)
    hip_z = robot.ankle_height + ls * math.cos(shank) + lt * math.cos(thigh)
    vz = -(ls * shank_d * math.sin(shank) + lt * thigh_d * math.sin(thigh))
    return (hip_y, hip_z), (float(sim.kinematics.trunk_vy[0, 0]), vz)


def steady_reference(
    robot: PlanarBiped,
    generator: Generator,
    X: np.ndarray,
    R: np.ndarray | None,
    cycles: int,
    timestep: float,
) -> GaitReference:
    """``cycles`` cycles of the steady gait of X (with R factors R, Table 4's order)."""
    X = np.asarray(X, dtype=float)
    n = int(round(cycles * generator.period / timestep))
    t = timestep * np.arange(n + 1)
    support = generator.support_is_right(t)
    R2 = None if R is None else np.asarray(R, dtype=float)[None]
    sim = model_simulate(robot, generator, X[None], t, support, R2)
    landing_t = np.array([generator.t2, generator.t5])
    landings = np.sort(np.concatenate([landing_t + k * generator.period for k in range(cycles)]))
    land_idx = np.rint(landings / timestep).astype(int)
    steps = sim.kinematics.swing_y[0, land_idx]
    hip, trunk_v = _initial_base(robot, generator, X, R2)
    return GaitReference(
        t=t,
        theta=sim.trajectories.theta[:, 0],
        omega=sim.trajectories.omega[:, 0],
        support_right=support,
        zmp_y=sim.kinematics.zmp_y[0],
        landings=landings,
        commanded=steps.copy(),
        model_steps=steps,
        period=generator.period,
        trunk_v=trunk_v,
        hip=hip,
        alpha=sim.trajectories.alpha[:, 0],
    )


def walk_reference(walk, period: float) -> GaitReference:
    """A reference from a ``gaitlab.walking.WalkResult`` simulated at the timestep.

    Step 0 (the initial phase) ends with the first landing; its commanded length is the
    first entry of the walk's steps."""
    return GaitReference(
        t=walk.t,
        theta=walk.theta,
        omega=walk.omega,
        support_right=walk.support_right,
        zmp_y=walk.zmp_y,
        landings=np.array([s.end for s in walk.steps]),
        commanded=np.array([s.commanded for s in walk.steps]),
        model_steps=np.array([s.achieved for s in walk.steps]),
        period=period,
        trunk_v=(float(walk.trunk_vy[0]), 0.0),
        hip=(float(walk.hip_world_y[0] - walk.support_world_y[0]), float("nan")),
        alpha=walk.alpha,
    )


#: The shortest MuJoCo timestep (s) a playback takes: a thousand steps per millisecond (a
#: shorter one makes arrays of billions of samples a cycle).
MIN_TIMESTEP = 1e-6


@dataclass(frozen=True)
class SimSettings:
    """Everything a MuJoCo playback needs besides the gait (see the module docstring).

    The walking verdict: a playback ``walked`` when it did not fall, covered at least
    ``walked_fraction`` of the nominal distance, its stance feet slipped at most
    ``max_stance_slip`` (m, the median per step) and its feet touched the floor outside their
    planned support for at most ``max_unplanned_contact`` (s per step). ``ensemble`` playbacks
    judge it: the nominal one and ``ensemble - 1`` with the contact time constant and the
    servo stiffness scaled by 1 -+ up to ``ensemble_spread``.
    """

    timestep: float = 0.00025
    inertia: str = "rods"
    servo: ServoSettings = field(default_factory=ServoSettings)
    contact: ContactSettings = field(default_factory=ContactSettings)
    foot_length: float = 0.122
    save_every: float = 0.001
    pitch_limit: float = 0.5
    height_fraction: float = 0.5
    walked_fraction: float = 0.9
    max_stance_slip: float = 0.003
    max_unplanned_contact: float = 0.15
    ensemble: int = 3
    ensemble_spread: float = 0.05

    def __post_init__(self) -> None:
        limit = self.servo.torque_limit
        checks = {  # each setting: whether it is allowed, and what is
            "timestep": (self.timestep >= MIN_TIMESTEP, f">= {MIN_TIMESTEP:g} s"),
            "servo.kp": (self.servo.kp > 0, "> 0"),
            "servo.kv": (self.servo.kv >= 0, ">= 0"),
            "servo.torque_limit": (limit is None or limit > 0, "null or > 0"),
            "contact.timeconst": (self.contact.timeconst > 0, "> 0"),
            "contact.dampratio": (self.contact.dampratio > 0, "> 0"),
            "contact.friction": (self.contact.friction > 0, "> 0"),
            "save_every": (self.save_every >= self.timestep, ">= timestep"),
            "pitch_limit": (self.pitch_limit > 0, "> 0"),
            "height_fraction": (0 < self.height_fraction < 1, "in (0, 1)"),
            "walked_fraction": (0 < self.walked_fraction <= 1, "in (0, 1]"),
            "max_stance_slip": (self.max_stance_slip >= 0, ">= 0"),
            "max_unplanned_contact": (self.max_unplanned_contact >= 0, ">= 0"),
            "ensemble": (isinstance(self.ensemble, int) and self.ensemble >= 1, "an integer >= 1"),
            "ensemble_spread": (0 <= self.ensemble_spread < 1, "in [0, 1)"),
        }
        for key, (ok, allowed) in checks.items():
            if not ok:
                raise ValueError(
                    f"simulation setting {key} out of range, got {self._get(key)}; allowed: "
                    f"{allowed}"
                )

    def _get(self, key: str) -> float:
        obj = self
        for part in key.split("."):
            obj = getattr(obj, part)
        return obj

    def with_(self, **changes) -> SimSettings:
        """A copy with some settings changed; ``kp``, ``timeconst``, ``friction`` reach into
        the servo and contact settings."""
        servo = {
            k: changes.pop(k)
            for k in ("kp", "kv", "torque_limit", "dynamics", "feedforward")
            if k in changes
        }
        contact = {
            k: changes.pop(k) for k in ("timeconst", "dampratio", "friction") if k in changes
        }
        return replace(
            self,
            servo=replace(self.servo, **servo),
            contact=replace(self.contact, **contact),
            **changes,
        )

    def members(self) -> list[SimSettings]:
        """The ensemble's settings: the nominal first, then the perturbed ones."""
        nominal = replace(self, ensemble=1)
        n = self.ensemble - 1
        scales = np.linspace(-1.0, 1.0, n) if n > 1 else np.ones(n)
        return [nominal] + [
            nominal.with_(
                timeconst=self.contact.timeconst * (1 + s * self.ensemble_spread),
                kp=self.servo.kp * (1 - s * self.ensemble_spread),
                save_every=max(self.save_every, PERTURBED_SAVE_EVERY),
            )
            for s in scales
        ]


@dataclass
class SimResult:
    """A playback: recorded samples and the verdict.

    Per-sample arrays (length S): ``t``, ``base`` (3, S: x, z, pitch), ``q``, ``qdot`` and
    ``tau`` (6, S, ``JOINTS`` order; tau the actuator torques), ``cop_x`` (nan without
    contact), ``normal_force`` (total, N), ``contact`` (2, S: right, left foot on the floor),
    ``sole_x`` (2, S), ``support_right`` (the model's support foot), ``model_zmp_x`` (the
    model's ZMP on the simulated support foot).
    ``summary`` holds the verdict (``summary_row``); ``steps`` the simulated step lengths.
    """

    t: np.ndarray
    base: np.ndarray
    q: np.ndarray
    qdot: np.ndarray
    tau: np.ndarray
    cop_x: np.ndarray
    normal_force: np.ndarray
    contact: np.ndarray
    sole_x: np.ndarray
    support_right: np.ndarray
    model_zmp_x: np.ndarray
    fell: bool
    fall_time: float | None
    fall_reason: str
    steps: np.ndarray
    summary: dict[str, float | int | bool | str] = field(default_factory=dict)


def feedforward_torques(
    robot: PlanarBiped, reference: GaitReference, servo: ServoSettings
) -> np.ndarray | None:
    """The feed-forward torque of each joint at each reference sample, (6, N), or None.

    ``gravity``: the inverse dynamics (gaitlab.dynamics, support foot fixed) of the
    reference posture at rest. ``inverse_dynamics``: those of the reference's motion, plus
    what the servo's own dynamics take (armature x acceleration, damping x velocity, friction
    loss in the direction of motion) and its velocity damping kv x velocity, so that the
    position servo acts on the tracking error alone. ``servo`` is resolved (``for_robot``).
    """
    if servo.feedforward == "none":
        return None
    if reference.alpha is None:
        raise ValueError("the reference has no joint accelerations for the feed-forward")
    theta, omega, alpha = (
        a[:, None, :] for a in (reference.theta, reference.omega, reference.alpha)
    )
    if servo.feedforward == "gravity":
        omega, alpha = np.zeros_like(omega), np.zeros_like(alpha)
    traj = GaitTrajectories(reference.t, theta, omega, alpha)
    tau = joint_torques(robot, traj, reference.support_right).tau[:, 0]
    if servo.feedforward == "inverse_dynamics":
        w, a = reference.omega, reference.alpha
        for key, rate in (("armature", a), ("damping", w)):
            tau += np.array(servo.joint_values(key))[:, None] * rate
        tau += np.array(servo.joint_values("frictionloss"))[:, None] * np.sign(w)
        tau += servo.kv * w
    return np.ascontiguousarray(tau.T)


def model_xml(robot: PlanarBiped, settings: SimSettings) -> str:
    """The MJCF of the trunk-rooted biped for ``settings``."""
    return BipedModel(robot, settings.inertia, settings.foot_length).trunk_rooted(
        settings.timestep, settings.servo, settings.contact, HIP_HEIGHT
    )


def simulate(robot: PlanarBiped, reference: GaitReference, settings: SimSettings) -> SimResult:
    """Play ``reference`` on the MuJoCo biped (see the module docstring); with an ensemble
    of more than one, each member in turn, the verdict over all (``ensemble_summary``)."""
    return simulate_many(robot, [reference], settings)[0]


def simulate_many(
    robot: PlanarBiped,
    references: Sequence[GaitReference],
    settings: SimSettings,
    threads: int = 1,
    models: dict[str, Any] | None = None,
) -> list[SimResult]:
    """``simulate`` for each reference (``play_ensembles``): the nominal member's playback
    with the ensemble's verdict as its summary."""
    out = []
    for group in play_ensembles(robot, references, settings, threads, models):
        group[0].summary = ensemble_verdict(group, settings)
        out.append(group[0])
    return out


def play_ensembles(
    robot: PlanarBiped,
    references: Sequence[GaitReference],
    settings: SimSettings,
    threads: int = 1,
    models: dict[str, Any] | None = None,
) -> list[list[SimResult]]:
    """Every ensemble member's playback of each reference (the nominal first), all batched
    through ``gaitlab.sim.rollouts.record`` over ``threads`` threads. ``models`` caches the
    MjModels by their MJCF across calls."""
    members = settings.members()
    jobs = [(reference, member) for reference in references for member in members]
    results = play_many(robot, jobs, threads, models)
    n = len(members)
    return [results[i * n : (i + 1) * n] for i in range(len(references))]


def ensemble_verdict(group: Sequence[SimResult], settings: SimSettings) -> dict[str, Any]:
    """The summary of an ensemble's playbacks (the nominal first): the nominal one's alone,
    or ``ensemble_summary`` over all."""
    if len(group) == 1:
        return group[0].summary
    return ensemble_summary([r.summary for r in group], settings)


def play_many(
    robot: PlanarBiped,
    jobs: Sequence[tuple[GaitReference, SimSettings]],
    threads: int = 1,
    models: dict[str, Any] | None = None,
) -> list[SimResult]:
    """One playback of each (reference, settings), batched (``play``). The references must
    share their number of samples and timestep."""
    mujoco = require_mujoco()
    models = {} if models is None else models
    resolved, inputs, batch = [], [], []
    for reference, settings in jobs:
        settings = replace(settings, servo=settings.servo.for_robot(robot))
        dt = settings.timestep
        if abs(reference.t[1] - reference.t[0] - dt) > 1e-12:
            raise ValueError("the reference must be sampled at the simulation timestep")
        xml = model_xml(robot, settings)
        if xml not in models:
            models[xml] = mujoco.MjModel.from_xml_string(xml)
        batch.append(models[xml])
        resolved.append(settings)
        inputs.append(_initial_state(robot, reference, settings))
    recordings = record(
        batch,
        np.stack([i[0] for i in inputs]),
        np.stack([i[1] for i in inputs]),
        np.stack([i[2] for i in inputs]),
        [_sample_steps(s) for s in resolved],
        [i[3] for i in inputs],
        threads,
    )
    return [
        _result(job[0], settings, rec, inp[3])
        for job, settings, rec, inp in zip(jobs, resolved, recordings, inputs, strict=True)
    ]


def _sample_steps(settings: SimSettings) -> int:
    """Simulation steps between recorded samples."""
    return max(1, int(round(settings.save_every / settings.timestep)))


def _initial_state(
    robot: PlanarBiped, reference: GaitReference, settings: SimSettings
) -> tuple[np.ndarray, np.ndarray, np.ndarray, FallLimits]:
    """Initial qpos and qvel (the support sole on the floor under the origin, the hip
    above it), the controls of every step (reference angles, then the feed-forward torques
    unless none) and the fall limits."""
    hip_y, hip_z = reference.hip
    if not math.isfinite(hip_z):
        hip_z = _hip_height(robot, reference)
    qpos = np.concatenate([(hip_y, hip_z - HIP_HEIGHT, 0.0), reference.theta[:, 0]])
    trunk_vy, trunk_vz = reference.trunk_v
    qvel = np.concatenate([(trunk_vy, trunk_vz, 0.0), reference.omega[:, 0]])
    ctrl = reference.theta.T
    feedforward = feedforward_torques(robot, reference, settings.servo)
    if feedforward is not None:
        ctrl = np.hstack([ctrl, feedforward])
    limits = FallLimits(settings.pitch_limit, settings.height_fraction * hip_z, HIP_HEIGHT)
    return qpos, qvel, np.ascontiguousarray(ctrl), limits


def _fall_text(rec: Recording, settings: SimSettings, limits: FallLimits) -> str:
    """The fall reason of a recording's last sample, in words ("" for no fall)."""
    reason = FALL_REASONS[rec.fall_reason]
    if reason == "pitch":
        return f"trunk pitch {rec.base[2, -1]:+.2f} rad beyond +-{settings.pitch_limit} rad"
    if reason == "height":
        start = limits.min_height / settings.height_fraction
        height = rec.base[1, -1] + HIP_HEIGHT
        return f"hip height {height:.3f} m below {settings.height_fraction} of {start:.3f} m"
    if reason == "link":
        return "a link other than a foot touched the floor"
    return ""


def _result(
    reference: GaitReference, settings: SimSettings, rec: Recording, limits: FallLimits
) -> SimResult:
    """A playback's SimResult and verdict from its recording."""
    dt = settings.timestep
    n = reference.t.size - 1
    fell = rec.fall_reason != 0
    fall_time = float(rec.t[-1]) if fell else None
    idx = np.clip(np.rint(rec.t / dt).astype(int), 0, n)
    right = reference.support_right[idx]
    support_sole = np.where(right, rec.sole_x[0], rec.sole_x[1])
    result = SimResult(
        support_right=right,
        t=rec.t,
        base=rec.base,
        q=rec.q,
        qdot=rec.qdot,
        tau=rec.tau,
        cop_x=rec.cop_x,
        normal_force=rec.normal_force,
        contact=rec.contact,
        sole_x=rec.sole_x,
        model_zmp_x=support_sole + reference.zmp_y[idx],
        fell=fell,
        fall_time=fall_time,
        fall_reason=_fall_text(rec, settings, limits),
        steps=_simulated_steps(reference, rec.t, rec.sole_x, fall_time),
    )
    result.summary = summary_row(reference, result, _sample_steps(settings) * dt, settings)
    return result


def _hip_height(robot: PlanarBiped, reference: GaitReference) -> float:
    right = bool(reference.support_right[0])
    hip, knee = (0, 1) if right else (3, 4)
    thigh = reference.theta[hip, 0]
    shank = thigh + reference.theta[knee, 0]
    ls, lt = robot.segment_length("shank"), robot.segment_length("thigh")
    return robot.ankle_height + ls * math.cos(shank) + lt * math.cos(thigh)


def _simulated_steps(
    reference: GaitReference, t: np.ndarray, sole_x: np.ndarray, fall_time: float | None
) -> np.ndarray:
    """Simulated length of each step ending at a landing: the landing foot's sole position
    a quarter step after the landing (or at the end, for the last) minus the support foot's
    a quarter step before it (both planted then); nan for steps not reached before a fall."""
    quarter = 0.125 * reference.period
    out = np.full(reference.landings.size, np.nan)
    end = t[-1] if fall_time is None else fall_time
    for j, landing in enumerate(reference.landings):
        before, after = landing - quarter, min(landing + quarter, t[-1])
        if after > end or landing > end or before < t[0]:
            continue
        k0 = int(np.argmin(np.abs(t - before)))
        k1 = int(np.argmin(np.abs(t - after)))
        i = min(int(np.searchsorted(reference.t, landing - 1e-9)), reference.t.size - 1)
        landing_right = not bool(reference.support_right[i])  # still the swing foot at i
        lands, stands = (0, 1) if landing_right else (1, 0)
        out[j] = sole_x[lands, k1] - sole_x[stands, k0]
    return out


def _contact_measures(
    reference: GaitReference, result: SimResult, sample_period: float
) -> dict[str, float]:
    """What the walking verdict is built from (gaitlab.records): per step, the time the feet
    touch the floor outside their planned support (``unplanned_contact_time``, s: early
    touchdowns and trailing feet), the median time by which a landing foot touches down
    before its planned landing (``early_touchdown``, s) and the median displacement of the
    stance sole over its planned support, from 0.05 s after its landing to the next landing
    (``stance_slip``, m; negative: pushed back)."""
    t, contact, sole_x = result.t, result.contact, result.sole_x
    swing = np.where(result.support_right, 1, 0)  # the planned swing foot: 0 right, 1 left
    unplanned = contact[swing, np.arange(t.size)]
    steps = max(1.0, (t[-1] - t[0]) / (0.5 * reference.period))
    early, slip = [], []
    reached = reference.landings[reference.landings <= t[-1]]
    for k, landing in enumerate(reached):
        i = min(int(np.searchsorted(t, landing - 1e-9)), t.size - 1)
        foot = swing[max(i - 1, 0)]  # the landing foot: swinging just before (0 right, 1 left)
        free = np.flatnonzero(~contact[foot, : i + 1])
        if contact[foot, i] and free.size:
            early.append(landing - t[free[-1] + 1])
        if k + 1 < reached.size:
            a = int(np.searchsorted(t, landing + 0.05))
            b = min(int(np.searchsorted(t, reached[k + 1] - 1e-9)), t.size - 1)
            if a < b:
                slip.append(sole_x[foot, b] - sole_x[foot, a])
    return {
        "unplanned_contact_time": float(unplanned.sum()) * sample_period / steps,
        "early_touchdown": float(np.median(early)) if early else 0.0,
        "stance_slip": float(np.median(slip)) if slip else float("nan"),
    }


def walked(row: dict[str, Any], settings: SimSettings) -> bool:
    """The walking verdict of a summary row (``SimSettings``' docstring)."""
    slip = row["stance_slip"]
    return bool(
        not row["fell"]
        and row["distance_ratio"] >= settings.walked_fraction
        and (math.isnan(slip) or abs(slip) <= settings.max_stance_slip)
        and row["unplanned_contact_time"] <= settings.max_unplanned_contact
    )


def summary_row(
    reference: GaitReference, result: SimResult, sample_period: float, settings: SimSettings
) -> dict[str, float | int | bool | str]:
    """The one row of simulation_summary.parquet (see gaitlab.records). Energy per step is
    sum |tau qdot| over the recorded samples times their period, over the steps walked."""
    energy = float(np.nansum(np.abs(result.tau * result.qdot))) * sample_period
    duration = float(reference.t[-1])
    end = duration if result.fall_time is None else result.fall_time
    cycles = int(np.floor(end / reference.period + 1e-9))
    distance = float(result.base[0, -1] - result.base[0, 0])
    has = np.isfinite(result.cop_x)
    err = result.cop_x[has] - result.model_zmp_x[has]
    steps_done = max(1.0, end / (0.5 * reference.period))
    tau = np.abs(result.tau)
    row = {
        "fell": bool(result.fell),
        "fall_time": float("nan") if result.fall_time is None else result.fall_time,
        "fall_reason": result.fall_reason,
        "duration": duration,
        "cycles": int(round(duration / reference.period)),
        "cycles_completed": min(cycles, int(round(duration / reference.period))),
        "distance": distance,
        "nominal_distance": reference.nominal_distance,
        "distance_ratio": distance / reference.nominal_distance
        if reference.nominal_distance
        else float("nan"),
        "max_abs_pitch": float(np.abs(result.base[2]).max()),
        "cop_rms": float(np.sqrt(np.mean(err * err))) if err.size else float("nan"),
        "energy_per_step": energy / steps_done,
        "peak_tau_hip": float(np.nanmax(tau[[0, 3]])),
        "peak_tau_knee": float(np.nanmax(tau[[1, 4]])),
        "peak_tau_ankle": float(np.nanmax(tau[[2, 5]])),
        **_contact_measures(reference, result, sample_period),
    }
    row["walked"] = walked(row, settings)
    row["ensemble"] = 1
    row["distance_spread"] = 0.0
    row["walked_fraction"] = settings.walked_fraction
    return row


#: Summary columns of an ensemble taken as the median over its members (the others are the
#: nominal member's, but ``fell``: any member's fall).
ENSEMBLE_MEDIANS = (
    "distance",
    "distance_ratio",
    "unplanned_contact_time",
    "early_touchdown",
    "stance_slip",
    "energy_per_step",
)


def ensemble_summary(rows: list[dict[str, Any]], settings: SimSettings) -> dict[str, Any]:
    """One summary row for the ensemble's playbacks (the nominal first): the medians of
    ``ENSEMBLE_MEDIANS``, the spread (max - min) of the distance, a fall if any member fell,
    and the verdict on those."""
    row = dict(rows[0])
    for key in ENSEMBLE_MEDIANS:
        values = np.array([r[key] for r in rows], dtype=float)
        finite = values[~np.isnan(values)]  # NaN: a member that measured nothing (it fell)
        row[key] = float(np.median(finite)) if finite.size else float("nan")
    fell = [r for r in rows if r["fell"]]
    if fell and not row["fell"]:
        row.update({k: fell[0][k] for k in ("fell", "fall_time", "fall_reason")})
    distances = [r["distance"] for r in rows]
    row["distance_spread"] = float(max(distances) - min(distances))
    row["ensemble"] = len(rows)
    row["walked"] = walked(row, settings)
    return row


__all__ = [
    "GaitReference",
    "SimResult",
    "SimSettings",
    "simulate",
    "steady_reference",
    "summary_row",
    "walk_reference",
    "JOINTS",
]
