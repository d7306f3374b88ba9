"""What the simulation says about a plan: numbers computed from the log."""

from __future__ import annotations

from dataclasses import asdict, dataclass, fields
from typing import Any

import numpy as np

from footfall.errors import FootfallError
from footfall.sim.model import RobotModel

CONTACT_FORCE_THRESHOLD = 1.0  # [N] a foot carrying more than this normal force is in contact
#: A contact that follows at least this long without load is a landing; after
#: a shorter break it is the same landing bouncing [s].
LANDING_AIR_TIME = 0.01


#: A run followed its plan when the robot stayed up, finished the reference
#: and travelled at least this share of the planned distance.
FOLLOWED_DISTANCE_FRACTION = 0.8


@dataclass
class SimMetrics:
    """What the simulation says about a plan (:func:`compute_metrics`).

    The fields, in this order, are the ``metrics`` object of ``sim.json``
    (:meth:`to_dict`, :meth:`from_dict`). Times are simulated time.

    Attributes:
        fell: the run met a fall criterion (:class:`footfall.sim.FallCriteria`).
        fall_reason: which, in words ("" if it did not fall).
        fall_time: when [s] (None if it did not fall).
        sim_time: simulated time from the reference's start to the run's end [s].
        planned_time: the whole reference's duration (all strides) [s].
        strides: number of cycles K in the reference.
        distance: simulated travel of the base along world x [m].
        planned_distance: planned travel of the base along world x over the
            whole reference [m].
        mean_speed: distance / sim_time [m/s].
        planned_speed: the reference's speed [m/s].
        speed_ratio: mean_speed / planned_speed [-] (NaN if the plan stands still).
        stride_speeds: world-x travel of the base in each completed stride /
            period [m/s].
        tracking: per coordinate {rms, max} of q_sim(t) - q_ref(t) [m or rad],
            plus base_position_rms [m] (x and height together, and y for a
            spatial robot), base_pitch_rms [rad] (and base_roll_rms,
            base_yaw_rms [rad] for a spatial robot, from the quaternions),
            joint_rms, joint_max [rad] (all joints together).
        finished: the run reached the end of the reference (all K strides).
        slip: per foot {distance [m], max_speed [m/s], contact_time [s]}:
            horizontal (x and y) foot motion while the foot carries more than
            :data:`CONTACT_FORCE_THRESHOLD`.
        touchdowns: where and when each planned landing happened, see
            :func:`touchdowns`.
        torque: per actuator {peak [N m], limit [N m], peak_fraction [-],
            saturated_fraction [-] (share of steps at the limit)}.
        contact_model_asked: the contact model asked for ("point" | "hydroelastic").
        contact_model_ran: what carried the feet ("hydroelastic" | "point" |
            "mixed" | "none").
        hydroelastic_fraction: share of foot-contact steps whose force came
            from a hydroelastic surface [-].
        body_contact_steps: steps at which a part other than a foot touched the ground.
        real_time_factor: simulated time / wall time of the stepping loop [-].
        wall_time: wall time of the stepping loop [s].
        controller: the controller that ran ("lqr" | "pd" | "mpc").
        plan_dynamics_residual: the plan's own inverse dynamics with its forces
            (``RunInfo.plan_residual``: base residual rms, max [N or N m],
            torque_required, torque_limit per actuator [N m]).
        controller_stats: what the controller did (``RunInfo.controller_stats``:
            the LQR's :func:`footfall.sim.run.controller_report`, the
            re-planner's :class:`footfall.sim.mpc.MpcStats`; empty for the PD).
    """

    fell: bool
    fall_reason: str
    fall_time: float | None
    sim_time: float
    planned_time: float
    strides: int
    distance: float
    planned_distance: float
    mean_speed: float
    planned_speed: float
    speed_ratio: float
    stride_speeds: list[float]
    tracking: dict[str, Any]
    finished: bool
    slip: dict[str, dict[str, float]]
    touchdowns: dict[str, Any]
    torque: dict[str, dict[str, float]]
    contact_model_asked: str
    contact_model_ran: str
    hydroelastic_fraction: float
    body_contact_steps: int
    real_time_factor: float
    wall_time: float
    controller: str
    plan_dynamics_residual: dict[str, Any]
    controller_stats: dict[str, Any]

    @property
    def followed(self) -> bool:
        """Did the simulated robot follow its plan: it stayed up, finished the
        reference and travelled at least :data:`FOLLOWED_DISTANCE_FRACTION` of
        the planned distance?"""
        return bool(
            not self.fell
            and self.finished
            and self.distance >= FOLLOWED_DISTANCE_FRACTION * self.planned_distance
        )

    def to_dict(self) -> dict[str, Any]:
        """The ``metrics`` object of ``sim.json``: one key per field, in field order."""
        return asdict(self)

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> SimMetrics:
        """Read :meth:`to_dict`'s form back, also as loaded from ``sim.json``
        (where NaN and inf were written as null: speed_ratio and
        real_time_factor read back as NaN; nested values stay as read)."""
        names = [f.name for f in fields(cls)]
        missing = [n for n in names if n not in data]
        unknown = [k for k in data if k not in names]
        problems = [f"missing {', '.join(missing)}"] if missing else []
        problems += [f"unknown {', '.join(map(str, unknown))}"] if unknown else []
        if problems:
            raise FootfallError(f"not simulation metrics: {'; '.join(problems)}")
        values = dict(data)
        for name in ("speed_ratio", "real_time_factor"):
            if values[name] is None:
                values[name] = float("nan")
        return cls(**values)


def compute_metrics(ref, log, info, model: RobotModel) -> SimMetrics:
    """All metrics of a run (see :class:`SimMetrics` for each, with its units)."""
    names = ref.plan.position_names
    t = log.t
    s = ref.sample(t)
    err = log.q - s["q"]
    tracking = {
        n: {"rms": _rms(err[:, i]), "max": float(np.max(np.abs(err[:, i]))) if len(t) else 0.0}
        for i, n in enumerate(names)
    }
    base = ref.base
    ix, pos = base.x, list(base.position)
    joints = [i for i in range(len(names)) if i not in base.coordinates]
    # body roll, pitch, yaw against the plan's (a planar base: its angle as pitch)
    angle_err = base.roll_pitch_yaw(log.q) - base.roll_pitch_yaw(s["q"])
    tracking["base_position_rms"] = _rms(np.sqrt(np.sum(err[:, pos] ** 2, axis=1)))
    tracking["base_pitch_rms"] = _rms(angle_err[:, 1])
    if not base.planar:
        tracking["base_roll_rms"] = _rms(angle_err[:, 0])
        tracking["base_yaw_rms"] = _rms(angle_err[:, 2])
    tracking["joint_rms"] = _rms(err[:, joints])
    tracking["joint_max"] = float(np.max(np.abs(err[:, joints]))) if len(t) else 0.0

    sim_time = float(t[-1] - ref.t[0]) if len(t) else 0.0
    distance = float(log.q[-1, ix] - log.q[0, ix]) if len(t) else 0.0
    mean_speed = distance / sim_time if sim_time > 0 else 0.0
    planned_speed = ref.speed
    period = ref.period
    stride_speeds = []
    slack = info.time_step  # a run that finished ends within a plant step of the reference
    if period > 0:
        for k in range(ref.strides):
            t0, t1 = k * period, (k + 1) * period
            if len(t) and t[-1] >= t1 - slack:
                x0 = np.interp(t0, t, log.q[:, ix])
                x1 = np.interp(t1, t, log.q[:, ix])
                stride_speeds.append(float((x1 - x0) / period))

    # Foot slip: horizontal foot velocity while loaded.
    dt = np.diff(t, prepend=t[0] - info.time_step) if len(t) else np.zeros(0)
    slip = {}
    foot_speed = np.zeros((len(t), len(model.feet)))
    foot_x = np.zeros((len(t), len(model.feet)))  # contact points (sphere bottoms)
    for k in range(len(t)):
        d = model.update(log.q[k], log.v[k])
        foot_speed[k] = [np.hypot(vf[0], vf[1]) for vf in d["vfoot"]]
        foot_x[k] = [p[0] for p in d["p"]]
    for j, (name, *_) in enumerate(model.feet):
        loaded = log.foot_force[:, j, 2] > CONTACT_FORCE_THRESHOLD
        slip[name] = {
            "distance": float(np.sum(foot_speed[loaded, j] * dt[loaded])),
            "max_speed": float(np.max(foot_speed[loaded, j])) if loaded.any() else 0.0,
            "contact_time": float(np.sum(dt[loaded])),
        }

    torque = {}
    act_names = _actuator_names(model)
    for j, name in enumerate(act_names):
        peak = float(np.max(np.abs(log.u[:, j]))) if len(t) else 0.0
        lim = float(model.effort[j])
        torque[name] = {
            "peak": peak,
            "limit": lim,
            "peak_fraction": peak / lim if lim > 0 else float("nan"),
            "saturated_fraction": float(np.mean(np.abs(log.u[:, j]) >= 0.999 * lim))
            if len(t)
            else 0.0,
        }

    loaded_any = log.foot_force[:, :, 2] > CONTACT_FORCE_THRESHOLD
    n_loaded = int(loaded_any.sum())
    n_hydro = int((loaded_any & log.foot_hydro).sum())
    hydro_fraction = n_hydro / n_loaded if n_loaded else 0.0
    if n_loaded == 0:
        ran = "none"
    elif hydro_fraction >= 0.99:
        ran = "hydroelastic"
    elif hydro_fraction <= 0.01:
        ran = "point"
    else:
        ran = "mixed"

    return SimMetrics(
        fell=bool(info.fell),
        fall_reason=info.fall_reason,
        fall_time=info.fall_time,
        sim_time=sim_time,
        planned_time=ref.duration,
        strides=ref.strides,
        distance=distance,
        planned_distance=ref.distance,
        mean_speed=mean_speed,
        planned_speed=planned_speed,
        speed_ratio=mean_speed / planned_speed if abs(planned_speed) > 1e-9 else float("nan"),
        stride_speeds=stride_speeds,
        tracking=tracking,
        finished=bool(info.finished),
        slip=slip,
        touchdowns=touchdowns(ref, t, log.foot_force[:, :, 2], foot_x, model),
        torque=torque,
        contact_model_asked=info.contact,
        contact_model_ran=ran,
        hydroelastic_fraction=hydro_fraction,
        body_contact_steps=int(np.sum(log.body_contact)),
        real_time_factor=info.sim_time / info.wall_time if info.wall_time > 0 else float("inf"),
        wall_time=info.wall_time,
        controller=info.controller,
        plan_dynamics_residual=info.plan_residual,
        controller_stats=info.controller_stats,
    )


def touchdowns(ref, t, normal_force, foot_x, model: RobotModel) -> dict:
    """Each landing the plan schedules, against the simulation's.

    A planned landing is a knot k at which a foot is in stance after a swing
    (k >= 1). Planned: the time t_k and the x of the lowest point of the
    foot's sphere in the planned pose q_k (where the sphere touches the
    ground if the robot is where the plan says). Simulated: of the contacts
    that follow at least :data:`LANDING_AIR_TIME` without load, between the
    swing's planned lift-off and the next one (or the end of the run), the
    one nearest in time to t_k, and the contact point's x then. Times are
    simulated time against the plan's time.

    Args:
        ref: the reference; t [K] log times [s]; normal_force [K, feet] [N];
        foot_x [K, feet] x of each foot's lowest sphere point [m].

    Returns:
        {"planned": n, "landed": m, "events": [{foot, planned_time, time,
        delay [s] (> 0: late), planned_x, x, error [m] (> 0: beyond the
        planned spot, forward)}], "worst_error", "worst_delay": the events with
        the largest |error| and |delay| (None if nothing landed)}. A landing
        that the run did not reach (it fell or stopped first) has time, x,
        delay and error None.
    """
    names = [name for name, *_ in model.feet]
    loaded = np.asarray(normal_force) > CONTACT_FORCE_THRESHOLD
    events = []
    for j, name in enumerate(names):
        stance = ref.stance[j]
        lands = [k for k in range(1, len(stance)) if stance[k] and not stance[k - 1]]
        lifts = [k for k in range(1, len(stance)) if stance[k - 1] and not stance[k]]
        onsets = _landings(t, loaded[:, j])
        for k in lands:
            q_k = ref.q[k]
            planned_x = float(model.update(q_k, np.zeros(model.nv))["p"][j][0])
            start = max([ref.t[i - 1] for i in lifts if i <= k], default=ref.t[0])
            stop = min([ref.t[i - 1] for i in lifts if i > k], default=np.inf)
            near = [i for i in onsets if start <= t[i] < stop]
            hit = min(near, key=lambda i: abs(t[i] - ref.t[k]), default=None)
            e = {"foot": name, "planned_time": float(ref.t[k]), "planned_x": planned_x}
            if hit is None:
                e.update(time=None, x=None, delay=None, error=None)
            else:
                x = float(foot_x[hit, j])
                e.update(
                    time=float(t[hit]),
                    x=x,
                    delay=float(t[hit] - ref.t[k]),
                    error=x - planned_x,
                )
            events.append(e)
    events.sort(key=lambda e: e["planned_time"])
    landed = [e for e in events if e["time"] is not None]
    return {
        "planned": len(events),
        "landed": len(landed),
        "events": events,
        "worst_error": max(landed, key=lambda e: abs(e["error"]), default=None),
        "worst_delay": max(landed, key=lambda e: abs(e["delay"]), default=None),
    }


def _landings(t, loaded) -> list[int]:
    """Log indices at which a foot takes load after at least
    :data:`LANDING_AIR_TIME` [s] without. A foot loaded at the first sample
    is standing, not landing; one in the air at the start lands once it has
    been in the air that long."""
    out, free_since = [], None
    for i in range(len(t)):
        if loaded[i]:
            if free_since is not None and t[i] - free_since >= LANDING_AIR_TIME - 1e-12:
                out.append(i)
            free_since = None
        elif free_since is None:
            free_since = t[i]
    return out


def _rms(x) -> float:
    x = np.asarray(x)
    return float(np.sqrt(np.mean(x**2))) if x.size else 0.0


def _actuator_names(model: RobotModel) -> list[str]:
    p = model.plant
    return [p.get_joint_actuator(i).joint().name() for i in p.GetJointActuatorIndices()]
