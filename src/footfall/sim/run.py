"""Run a plan in Drake's physics: build the world, wire a controller, step the
simulator, log what happened, and stop when the robot falls."""

from __future__ import annotations

import time
from dataclasses import asdict, dataclass, field
from typing import Any

import numpy as np

from footfall.errors import ParameterError
from footfall.plan import Plan
from footfall.robot import get_robot
from footfall.sim.controller import Gains
from footfall.sim.lqr import LqrGains, make_lqr_controller
from footfall.sim.model import RobotModel, feedforward_table
from footfall.sim.pd import PdGains, add_pd_controller
from footfall.sim.plant import (
    build_world,
    ground_height,
    ground_segments,
    quiet_drake,
    scale_masses,
)
from footfall.sim.qp import QpGains, make_qp_controller
from footfall.sim.reference import Reference, make_reference

#: The controllers by name, each with its gains class (the default first).
CONTROLLERS: dict[str, type[Gains]] = {"lqr": LqrGains, "qp": QpGains, "pd": PdGains}
#: The QP's phase clock may run slow; a run stops at this many times the
#: reference duration (plus the settle time) even if unfinished [s/s].
TIME_LIMIT_FACTOR = 2.0


@dataclass
class FallCriteria:
    """When the robot counts as fallen (the run stops there).

    Attributes:
        min_height: body origin below this height above the lowest ground [m]
            (at 0.03 m the 0.05 m thick body box is within 5 mm of the ground).
        max_pitch: |body pitch| above this [rad].
        body_contact: any robot part other than a foot touching the ground.
    """

    min_height: float = 0.03
    max_pitch: float = 0.8
    body_contact: bool = True


@dataclass
class Push:
    """A horizontal impulse on the body.

    Attributes:
        time: when it starts [s].
        impulse: forward (+) or backward (-) impulse [N s].
        duration: the impulse is spread as a constant force over this [s].
    """

    time: float
    impulse: float
    duration: float = 0.01

    @property
    def force(self) -> float:
        """The constant force applied during the push [N]."""
        return self.impulse / self.duration


@dataclass
class Log:
    """Everything recorded at each simulator step (arrays [K, ...])."""

    t: np.ndarray
    phase: np.ndarray  # the reference time the controller tracked at t [s]
    q: np.ndarray
    v: np.ndarray
    u: np.ndarray  # net actuation [N m]
    foot_force: np.ndarray  # [K, n_feet, 3] world force on each foot [N]
    foot_hydro: np.ndarray  # [K, n_feet] bool: the foot force came from a hydroelastic surface
    n_point: np.ndarray  # [K] point contacts
    n_hydro: np.ndarray  # [K] hydroelastic contacts
    body_contact: np.ndarray  # [K] bool: a non-foot part touches the ground


@dataclass
class RunInfo:
    """How the run was set up and what the machinery did."""

    contact: str
    drake_contact_model: str
    discrete_approximation: str
    time_step: float
    controller: str
    control_period: float
    strides: int
    friction_plan: float
    friction_scale: float
    friction: float
    mass_error: float
    push: dict | None
    fell: bool
    fall_reason: str
    fall_time: float | None
    finished: bool  # the controller's phase reached the end of the reference
    time_limit: float  # [s] the run stops here even if unfinished
    wall_time: float
    sim_time: float
    setup_time: float
    start_lift: float = 0.0  # [m] the start pose was raised this much to clear the ground
    qp: dict = field(default_factory=dict)
    plan_residual: dict = field(default_factory=dict)


def run(
    plan: Plan,
    *,
    strides: int | None = None,
    contact: str = "point",
    push: Push | tuple[float, float] | None = None,
    friction: float | None = None,
    mass_error: float = 0.0,
    controller: str = "lqr",
    time_step: float = 1e-3,
    discrete_approximation: str = "lagged",
    gains: Gains | None = None,
    fall: FallCriteria | None = None,
    settle: float = 0.0,
    stop_on_fall: bool = True,
    control_period: float = 2e-3,
) -> tuple[Reference, Log, RunInfo]:
    """Simulate; see :func:`footfall.sim.simulate` for the arguments."""
    from pydrake.systems.analysis import Simulator
    from pydrake.systems.framework import DiagramBuilder, EventStatus
    from pydrake.systems.primitives import TrajectorySource
    from pydrake.trajectories import PiecewisePolynomial

    t_setup = time.perf_counter()
    gains = controller_gains(controller, gains)
    if strides is None:
        strides = 5 if plan.periodic else 1
    scale = 1.0 if friction is None else float(friction)
    if not np.isfinite(scale) or scale <= 0:
        raise ParameterError(f"friction scale must be a positive number, got {friction}")
    if not np.isfinite(mass_error) or not -0.9 < mass_error < 10:
        raise ParameterError(
            f"mass error must be a fraction in (-0.9, 10), e.g. 0.1 for +10%, got {mass_error}"
        )
    if isinstance(push, tuple):
        push = Push(float(push[0]), float(push[1]))
    if push is not None and (
        not np.isfinite(push.time)
        or push.time < 0
        or push.duration <= 0
        or not np.isfinite(push.impulse)
    ):
        raise ParameterError(
            f"push needs time >= 0 [s], a finite impulse [N s], duration > 0; got {push}"
        )
    if not np.isfinite(control_period) or not time_step <= control_period <= 0.02:
        raise ParameterError(
            f"control period must be within [time step, 0.02] s, got {control_period}"
        )
    if not np.isfinite(settle) or settle < 0:
        raise ParameterError(f"settle time must be >= 0 s, got {settle}")
    fall = fall or FallCriteria()
    robot = get_robot(plan.robot)
    if (
        list(plan.position_names) != robot.position_names
        or list(plan.velocity_names) != robot.velocity_names
    ):
        raise ParameterError(
            f"plan positions {plan.position_names} do not match robot {robot.name}'s "
            f"{robot.position_names}; re-plan with this footfall"
        )
    ref = make_reference(plan, strides)
    segments = ground_segments(plan.terrain)
    mu = plan.friction * scale
    model = RobotModel(robot)

    builder = DiagramBuilder()
    world = build_world(
        robot,
        plan.terrain,
        contact=contact,
        friction=mu,
        time_step=time_step,
        discrete_approximation=discrete_approximation,
        pd_gains=(gains.kp, gains.kd) if controller == "pd" else None,
        builder=builder,
    )
    plant = world.plant
    inst = world.robot_instance
    residual_info: dict[str, Any] = {}
    times, u_ff, res = feedforward_table(model, ref, min(time_step * 5, 0.005))
    residual_info = {
        "rms": float(np.sqrt(np.mean(res**2))),
        "max": float(np.max(np.abs(res))),
        "what": "inverse dynamics of the reference with the planned forces: force/torque the "
        "unactuated base would need from outside [N, N, N m] (0 for a dynamically exact plan)",
        "torque_required": {
            name: float(np.max(np.abs(u_ff[:, j]))) for j, name in enumerate(model.actuator_names)
        },
        "torque_limit": {
            name: float(model.effort[j]) for j, name in enumerate(model.actuator_names)
        },
        "torque_what": "peak |u| of that inverse dynamics [N m]: what the plan asks of each hip",
    }
    qp_system = None
    if controller == "pd":
        add_pd_controller(builder, plant, inst, model, ref, times, u_ff, time_step)
    elif controller == "lqr":
        qp_system = builder.AddSystem(
            make_lqr_controller(model, ref, gains, control_period, time_step, segments)
        )
        builder.Connect(plant.get_state_output_port(inst), qp_system.state_port)
        builder.Connect(qp_system.actuation_port, plant.get_actuation_input_port(inst))
    else:
        qp_system = builder.AddSystem(
            make_qp_controller(model, ref, gains, plan.friction, segments, control_period)
        )
        builder.Connect(plant.get_state_output_port(inst), qp_system.state_port)
        builder.Connect(qp_system.actuation_port, plant.get_actuation_input_port(inst))

    nv = plant.num_velocities()
    push_force = np.zeros(nv)
    if push is not None:
        ix = robot.velocity_names.index("base_vx")
        push_force[ix] = push.force
        t0, t1 = push.time, push.time + push.duration
        brk = (
            [0.0, t0, t1, max(t1, ref.duration + settle) + 1.0]
            if t0 > 0
            else [0.0, t1, max(t1, ref.duration + settle) + 1.0]
        )
        vals = (
            [np.zeros(nv), push_force, np.zeros(nv), np.zeros(nv)]
            if t0 > 0
            else [push_force, np.zeros(nv), np.zeros(nv)]
        )
        psrc = builder.AddSystem(
            TrajectorySource(PiecewisePolynomial.ZeroOrderHold(brk, np.array(vals).T))
        )
        push_port = psrc.get_output_port()
    else:
        push_port = None
    if push_port is not None:
        builder.Connect(push_port, plant.get_applied_generalized_force_input_port())

    with quiet_drake():
        diagram = builder.Build()
        simulator = Simulator(diagram)
    world.diagram = diagram
    context = simulator.get_mutable_context()
    pctx = plant.GetMyMutableContextFromRoot(context)
    if mass_error != 0.0:
        scale_masses(plant, pctx, 1.0 + mass_error)
    # Start at the plan's knot 0 with the plan's own knot velocity (not the
    # interpolant's slope, which smooths over the plan's corners), made
    # consistent with the feet planned in stance there.
    q0 = plan.q[0].copy()
    v0 = model.contact_consistent_velocity(q0, plan.v[0], ref.stance[:, 0])
    # No foot may start inside the ground (a tilted leg's sphere reaches
    # below the plan's foot point): lift the robot until none does.
    d0 = model.update(q0, v0)
    depth = max(
        [
            ground_height(segments, p[0]) - p[2]
            for p in d0["p"]
            if np.isfinite(ground_height(segments, p[0]))
        ]
        + [0.0]
    )
    q0[robot.position_names.index("base_y")] += depth
    start_lift = depth
    plant.SetPositions(pctx, inst, q0)
    plant.SetVelocities(pctx, inst, v0)

    foot_of = {gid: k for k, gid in enumerate(world.foot_geometries[f.name] for f in robot.feet)}
    body_geoms = set(world.body_geometries)
    n_feet = len(robot.feet)
    lowest = min(h for _, _, h in segments)
    iy = robot.position_names.index("base_y")
    ith = robot.position_names.index("base_qz")
    rec: dict[str, list] = {
        k: [] for k in ("t", "ph", "q", "v", "u", "ff", "fh", "npt", "nhy", "bc")
    }
    status = {"fell": False, "reason": "", "time": None, "finished_at": None}
    ref_end = float(ref.t[-1])
    cr_port = plant.get_contact_results_output_port()
    act_port = plant.get_net_actuation_output_port(inst)

    def record(root) -> None:
        pc = plant.GetMyContextFromRoot(root)
        cr = cr_port.Eval(pc)
        forces = np.zeros((n_feet, 3))
        hydro = np.zeros(n_feet, dtype=bool)
        body_touch = False
        for i in range(cr.num_point_pair_contacts()):
            info = cr.point_pair_contact_info(i)
            pair = info.point_pair()
            for gid, sign in ((pair.id_B, 1.0), (pair.id_A, -1.0)):
                if gid in foot_of:
                    forces[foot_of[gid]] += sign * info.contact_force()
                elif gid in body_geoms:
                    body_touch = True
        for i in range(cr.num_hydroelastic_contacts()):
            info = cr.hydroelastic_contact_info(i)
            surf = info.contact_surface()
            F = info.F_Ac_W().translational()
            for gid, sign in ((surf.id_M(), 1.0), (surf.id_N(), -1.0)):
                if gid in foot_of:
                    forces[foot_of[gid]] += sign * F
                    hydro[foot_of[gid]] = True
                elif gid in body_geoms:
                    body_touch = True
        q = plant.GetPositions(pc, inst)
        rec["t"].append(root.get_time())
        phase = (
            qp_system.phase(qp_system.GetMyContextFromRoot(root))
            if qp_system is not None
            else root.get_time()
        )
        rec["ph"].append(phase)
        if phase >= ref_end - 1e-9 and status["finished_at"] is None:
            status["finished_at"] = float(root.get_time())
        rec["q"].append(q)
        rec["v"].append(plant.GetVelocities(pc, inst))
        rec["u"].append(act_port.Eval(pc))
        rec["ff"].append(forces)
        rec["fh"].append(hydro)
        rec["npt"].append(cr.num_point_pair_contacts())
        rec["nhy"].append(cr.num_hydroelastic_contacts())
        rec["bc"].append(body_touch)
        if not status["fell"]:
            reason = ""
            if fall.body_contact and body_touch:
                reason = "a part other than a foot touched the ground"
            elif q[iy] - lowest < fall.min_height:
                reason = f"body height {q[iy] - lowest:.3f} m below {fall.min_height} m"
            elif abs(q[ith]) > fall.max_pitch:
                reason = f"body pitch {q[ith]:+.2f} rad beyond +-{fall.max_pitch} rad"
            if reason:
                status.update(fell=True, reason=reason, time=float(root.get_time()))

    def monitor(root):
        record(root)
        if status["fell"] and stop_on_fall:
            return EventStatus.ReachedTermination(diagram, status["reason"])
        if (
            status["finished_at"] is not None
            and root.get_time() >= status["finished_at"] + settle - 1e-9
        ):
            return EventStatus.ReachedTermination(diagram, "reference finished")
        return EventStatus.Succeeded()

    simulator.set_monitor(monitor)
    setup_time = time.perf_counter() - t_setup
    t_limit = (
        TIME_LIMIT_FACTOR * ref.duration + settle if qp_system is not None else ref_end + settle
    )
    t0 = time.perf_counter()
    simulator.AdvanceTo(t_limit)
    wall = time.perf_counter() - t0
    sim_time = float(context.get_time())

    log = Log(
        t=np.array(rec["t"]),
        phase=np.array(rec["ph"]),
        q=np.array(rec["q"]),
        v=np.array(rec["v"]),
        u=np.array(rec["u"]),
        foot_force=np.array(rec["ff"]).reshape(-1, n_feet, 3),
        foot_hydro=np.array(rec["fh"]).reshape(-1, n_feet),
        n_point=np.array(rec["npt"], dtype=int),
        n_hydro=np.array(rec["nhy"], dtype=int),
        body_contact=np.array(rec["bc"], dtype=bool),
    )
    qp_info = {}
    if qp_system is not None:
        st = qp_system.qp.stats
        qp_info = {
            "solves": st.solves,
            "failures": st.failures,
            "relaxed": st.relaxed,
            "mean_solve_time": st.solve_time / max(st.solves, 1),
            "contact_modes": {
                "".join("#" if m else "." for m in k): v for k, v in st.contact_modes.items()
            },
        }
        core = qp_system.qp
        if hasattr(core, "tables"):  # the LQR
            qp_info["mode_mismatch_steps"] = int(core.mismatch)
            qp_info["table_build_time"] = float(core.tables.build_time)
            qp_info["riccati_passes"] = int(core.tables.passes)
    info = RunInfo(
        contact=contact,
        drake_contact_model=world.drake_contact_model,
        discrete_approximation=discrete_approximation,
        time_step=time_step,
        controller=controller,
        control_period=control_period if controller == "qp" else time_step,
        strides=ref.strides,
        friction_plan=float(plan.friction),
        friction_scale=scale,
        friction=mu,
        mass_error=float(mass_error),
        push=None if push is None else asdict(push),
        fell=status["fell"],
        fall_reason=status["reason"],
        fall_time=status["time"],
        finished=status["finished_at"] is not None,
        time_limit=float(t_limit),
        wall_time=wall,
        sim_time=sim_time,
        setup_time=setup_time,
        start_lift=float(start_lift),
        qp=qp_info,
        plan_residual=residual_info,
    )
    return ref, log, info


def controller_gains(controller: str, gains: Gains | None) -> Gains:
    """The gains ``controller`` runs with: ``gains`` if they are its own
    (:data:`CONTROLLERS`), its defaults if None; gains of another controller
    are refused."""
    if controller not in CONTROLLERS:
        raise ParameterError(
            f"unknown controller {controller!r}; choose one of: {', '.join(CONTROLLERS)}"
        )
    cls = CONTROLLERS[controller]
    if gains is None:
        return cls()
    if not isinstance(gains, cls):
        raise ParameterError(
            f"controller {controller!r} takes {cls.__name__}, got {type(gains).__name__}; "
            f"pass {cls.__name__}(...) or controller={gains.controller!r}"
            if isinstance(gains, Gains)
            else f"controller {controller!r} takes {cls.__name__}, got {gains!r}"
        )
    return gains
