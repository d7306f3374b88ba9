"""Run a plan in Drake's physics: build the world and wire a controller
(:func:`build_diagram`), start from the plan's first knot
(:func:`initial_state`), step the simulator, and log what happened until the
robot falls or the reference ends (:class:`Recorder`)."""

from __future__ import annotations

import time
from dataclasses import asdict, dataclass, field, fields
from typing import Any

import numpy as np

from footfall.errors import ParameterError
from footfall.plan import Plan
from footfall.sim.base import base_of
from footfall.sim.controller import Gains, checked_number
from footfall.sim.lqr import LqrGains, make_lqr_controller
from footfall.sim.model import RobotModel, feedforward_table
from footfall.sim.mpc import Following, MpcGains, Replanner, Stepper, add_mpc_source
from footfall.sim.pd import PdGains, add_pd_controller
from footfall.sim.plant import World, build_world, quiet_drake, scale_masses
from footfall.sim.reference import Reference, make_reference

#: The controllers by name, each with its gains class (the default first).
CONTROLLERS: dict[str, type[Gains]] = {
    "lqr": LqrGains,
    "pd": PdGains,
    "mpc": MpcGains,
}
#: The controllers that take planar robots only (their models need v = q̇, which
#: a spatial robot's quaternion base does not have).
PLANAR_CONTROLLERS = ("lqr", "mpc")


@dataclass
class FallCriteria:
    """When the robot counts as fallen (the run stops there).

    Attributes:
        min_height: body origin below this height above the lowest ground [m]
            (at 0.03 m the 0.05 m thick body box is within 5 mm of the ground).
        max_pitch: |body pitch| above this [rad].
        max_roll: |body roll| above this [rad] (a spatial robot's; a planar
            one does not roll).
        body_contact: any robot part other than a foot touching the ground.
    """

    min_height: float = 0.03
    max_pitch: float = 0.8
    body_contact: bool = True
    max_roll: float = 0.8


@dataclass(frozen=True)
class SensorNoise:
    """Gaussian noise on the state a controller measures, as standard
    deviations, drawn anew at each measurement (footfall's choice, of the
    order of a motion-capture body pose, joint encoders and differentiated
    rates).

    Attributes:
        base_position: base x and z [m].
        base_angle: base pitch [rad].
        joint_angle: each joint [rad].
        base_velocity: base x and z rates [m/s].
        base_rate: pitch rate [rad/s].
        joint_rate: each joint's rate [rad/s].
        seed: of the random draws (the same run twice gives the same noise).
    """

    base_position: float = 0.001
    base_angle: float = 0.01
    joint_angle: float = 0.002
    base_velocity: float = 0.02
    base_rate: float = 0.1
    joint_rate: float = 0.1
    seed: int = 0

    def __post_init__(self):
        for f in fields(self):
            if f.name != "seed":
                checked_number(f"SensorNoise.{f.name}", getattr(self, f.name))
        if isinstance(self.seed, bool) or not isinstance(self.seed, int) or self.seed < 0:
            raise ParameterError(f"SensorNoise.seed must be an integer >= 0, got {self.seed!r}")

    def sigmas(self, robot) -> tuple[np.ndarray, np.ndarray]:
        """(per position, per velocity) standard deviations for `robot`."""
        names = robot.position_names
        base = {"base_x": 0, "base_y": 0, "base_qz": 1}
        q = [
            (self.base_position, self.base_angle)[base[n]] if n in base else self.joint_angle
            for n in names
        ]
        v = [
            (self.base_velocity, self.base_rate)[base[n]] if n in base else self.joint_rate
            for n in names
        ]
        return np.array(q), np.array(v)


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
    actuation_delay: float  # [s] the controller's commands reach the actuators this late
    sensor_noise: dict | None  # SensorNoise's fields, or None
    fell: bool
    fall_reason: str
    fall_time: float | None
    finished: bool  # the run reached the end of the reference
    time_limit: float  # [s] the run stops here even if unfinished
    wall_time: float
    sim_time: float
    setup_time: float
    start_lift: float = 0.0  # [m] the start pose was raised this much to clear the ground
    controller_stats: dict = field(default_factory=dict)  # controller_report's, or the mpc's
    plan_residual: dict = field(default_factory=dict)


def run(
    plan: Plan,
    *,
    strides: int | None = None,
    contact: str = "point",
    push: Push | tuple[float, float] | None = None,
    friction: float | None = None,
    friction_scale: float | None = None,
    mass_error: float = 0.0,
    controller: str | None = None,
    time_step: float = 1e-3,
    discrete_approximation: str = "lagged",
    gains: Gains | None = None,
    fall: FallCriteria | None = None,
    settle: float = 0.0,
    stop_on_fall: bool = True,
    control_period: float = 2e-3,
    actuation_delay: float = 0.0,
    sensor_noise: SensorNoise | None = None,
) -> tuple[Reference, Log, RunInfo]:
    """Simulate; see :func:`footfall.sim.simulate` for the arguments.

    Checks the options, builds the diagram (:func:`build_diagram`), puts the
    robot at the plan's start (:func:`initial_state`), and steps the
    simulator under a :class:`Recorder`, which logs every step and stops the
    run at a fall or at the end of the reference."""
    from pydrake.systems.analysis import Simulator

    t_setup = time.perf_counter()
    if controller is None:
        controller = plan.robot_model().controller
    gains = controller_gains(controller, gains)
    if strides is None:
        strides = 5 if plan.periodic else 1
    mu, scale = simulated_friction(plan, friction, friction_scale)
    if not np.isfinite(mass_error) or not -0.9 < mass_error < 10:
        raise ParameterError(
            f"mass error must be a fraction in (-0.9, 10), e.g. 0.1 for +10%, got {mass_error}"
        )
    push = _checked_push(push)
    if not np.isfinite(control_period) or not time_step <= control_period <= 0.02:
        raise ParameterError(
            f"control period must be within [time step, 0.02] s, got {control_period}"
        )
    if not np.isfinite(settle) or settle < 0:
        raise ParameterError(f"settle time must be >= 0 s, got {settle}")
    if not np.isfinite(actuation_delay) or not 0 <= actuation_delay <= 0.05:
        raise ParameterError(f"actuation delay must be within [0, 0.05] s, got {actuation_delay}")
    if sensor_noise is not None and not isinstance(sensor_noise, SensorNoise):
        raise ParameterError(f"sensor_noise must be a SensorNoise, got {sensor_noise!r}")
    if (actuation_delay > 0 or sensor_noise is not None) and controller != "mpc":
        # the pd controller's only loop is the joint servos', which run in the actuators
        raise ParameterError(
            "an actuation delay and sensor noise act on the mpc controller's re-plans only; "
            f"controller {controller!r} takes neither (pd's servos run in the actuators)"
        )
    fall = fall or FallCriteria()
    robot = plan.robot_model()
    if (
        list(plan.position_names) != robot.position_names
        or list(plan.velocity_names) != robot.velocity_names
    ):
        raise ParameterError(
            f"plan positions {plan.position_names} do not match robot {robot.name}'s "
            f"{robot.position_names}; re-plan with this footfall"
        )
    model = RobotModel(robot)
    if controller in PLANAR_CONTROLLERS and not model.base.planar:
        raise ParameterError(
            f"the {controller} controller takes planar robots, and robot {robot.name!r} is "
            "spatial (a free body with a quaternion); simulate it with controller 'pd' "
            "(--controller pd)"
        )
    ref = make_reference(plan, strides)
    built = build_diagram(
        plan,
        ref,
        model,
        contact=contact,
        friction=mu,
        time_step=time_step,
        discrete_approximation=discrete_approximation,
        controller=controller,
        gains=gains,
        control_period=control_period,
        push=push,
        end_time=ref.duration + settle,
        actuation_delay=actuation_delay,
        sensor_noise=sensor_noise,
    )
    with quiet_drake():
        simulator = Simulator(built.diagram)
    context = simulator.get_mutable_context()
    plant, inst = built.world.plant, built.world.robot_instance
    pctx = plant.GetMyMutableContextFromRoot(context)
    if mass_error != 0.0:
        scale_masses(plant, pctx, 1.0 + mass_error)
    q0, v0, start_lift = initial_state(plan, ref, model)
    plant.SetPositions(pctx, inst, q0)
    plant.SetVelocities(pctx, inst, v0)

    recorder = Recorder(built, robot, fall, stop_on_fall, settle, float(ref.t[-1]))
    simulator.set_monitor(recorder.monitor)
    setup_time = time.perf_counter() - t_setup
    t_limit = ref.t[-1] + settle
    t0 = time.perf_counter()
    if built.stepper is not None:
        built.stepper.advance(
            simulator, plant, inst, t_limit, lambda: recorder.fell and stop_on_fall
        )
    else:
        simulator.AdvanceTo(t_limit)
    wall = time.perf_counter() - t0
    info = RunInfo(
        contact=contact,
        drake_contact_model=built.world.drake_contact_model,
        discrete_approximation=discrete_approximation,
        time_step=time_step,
        controller=controller,
        control_period=control_period if controller == "lqr" else time_step,
        strides=ref.strides,
        friction_plan=float(plan.friction),
        friction_scale=scale,
        friction=built.world.friction,
        mass_error=float(mass_error),
        push=None if push is None else asdict(push),
        actuation_delay=float(actuation_delay),
        sensor_noise=None if sensor_noise is None else asdict(sensor_noise),
        fell=recorder.fell,
        fall_reason=recorder.fall_reason,
        fall_time=recorder.fall_time,
        finished=recorder.finished_at is not None,
        time_limit=float(t_limit),
        wall_time=wall,
        sim_time=float(context.get_time()),
        setup_time=setup_time,
        start_lift=float(start_lift),
        controller_stats=(
            built.stepper.replanner.stats.to_dict()
            if built.stepper is not None
            else controller_report(built.controller)
        ),
        plan_residual=built.residual,
    )
    return ref, recorder.log(), info


def simulated_friction(
    plan: Plan, friction: float | None, friction_scale: float | None
) -> tuple[float, float]:
    """The simulated Coulomb mu [-] and its ratio to the plan's: ``friction``
    is mu itself, ``friction_scale`` a multiple of the plan's mu; neither
    given is the plan's mu, both given is refused."""
    if friction is not None and friction_scale is not None:
        raise ParameterError(
            f"friction={friction} and friction_scale={friction_scale} contradict each other: "
            "give the simulated mu (--friction) or a multiple of the plan's (--friction-scale)"
        )
    for name, value in (("friction", friction), ("friction_scale", friction_scale)):
        if value is not None and (
            isinstance(value, bool)
            or not isinstance(value, (int, float))
            or not value > 0
            or not np.isfinite(value)
        ):
            raise ParameterError(f"{name} must be a positive number, got {value!r}")
    if friction is not None:
        return float(friction), float(friction) / float(plan.friction)
    scale = 1.0 if friction_scale is None else float(friction_scale)
    return plan.friction * scale, scale


def _checked_push(push: Push | tuple[float, float] | None) -> Push | None:
    """The push as a :class:`Push` (a (time [s], impulse [N s]) tuple is
    one), checked."""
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
    return push


@dataclass
class Built:
    """A built diagram and its parts (see :func:`build_diagram`)."""

    diagram: Any
    world: World
    controller: Any  # the LQR's LeafSystem (None for the PD, in the plant, and the mpc)
    residual: dict  # the plan's inverse-dynamics residual (RunInfo.plan_residual)
    stepper: Any = None  # runs the simulator between re-plans (the mpc controller)


def build_diagram(
    plan: Plan,
    ref: Reference,
    model: RobotModel,
    *,
    contact: str,
    friction: float,
    time_step: float,
    discrete_approximation: str,
    controller: str,
    gains: Gains,
    control_period: float,
    push: Push | None,
    end_time: float,
    actuation_delay: float = 0.0,
    sensor_noise: SensorNoise | None = None,
) -> Built:
    """The world of :func:`~footfall.sim.plant.build_world` on the plan's
    terrain (Coulomb ``friction`` [-]), the controller wired to the robot,
    and the push as an applied generalized force (zero after it, until
    ``end_time`` [s] and beyond)."""
    from pydrake.systems.framework import DiagramBuilder

    builder = DiagramBuilder()
    world = build_world(
        model.robot,
        plan.terrain,
        contact=contact,
        friction=friction,
        time_step=time_step,
        discrete_approximation=discrete_approximation,
        pd_gains=(gains.kp, gains.kd) if controller in ("pd", "mpc") else None,
        builder=builder,
    )
    plant, inst = world.plant, world.robot_instance
    times, u_ff, res = feedforward_table(model, ref, min(time_step * 5, 0.005))
    residual = {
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
    system = stepper = None
    if controller == "pd":
        add_pd_controller(builder, plant, inst, model, ref, times, u_ff, time_step)
    elif controller == "mpc":
        following = Following(model)
        following.set(plan, 0.0, strides=ref.strides)
        add_mpc_source(builder, plant, inst, following)
        stepper = Stepper(
            Replanner(plan, gains),
            following,
            model,
            plan.terrain,
            ref.strides,
            delay=actuation_delay,
            noise=sensor_noise,
        )
    else:
        system = make_lqr_controller(model, ref, gains, control_period, time_step, plan.terrain)
        system = builder.AddSystem(system)
        builder.Connect(plant.get_state_output_port(inst), system.state_port)
        builder.Connect(system.actuation_port, plant.get_actuation_input_port(inst))
    if push is not None:
        _add_push(builder, plant, model.base.vx, push, end_time)
    with quiet_drake():
        diagram = builder.Build()
    world.diagram = diagram
    return Built(diagram, world, system, residual, stepper)


def _add_push(builder, plant, vx: int, push: Push, end_time: float) -> None:
    """The push as a piecewise-constant generalized force on the base's
    world x velocity (``v[vx]``: ``base_vx``, or a free body's ``body_vx``)."""
    from pydrake.systems.primitives import TrajectorySource
    from pydrake.trajectories import PiecewisePolynomial

    nv = plant.num_velocities()
    push_force = np.zeros(nv)
    push_force[vx] = push.force
    t0, t1 = push.time, push.time + push.duration
    last = max(t1, end_time) + 1.0
    if t0 > 0:
        brk, vals = [0.0, t0, t1, last], [np.zeros(nv), push_force, np.zeros(nv), np.zeros(nv)]
    else:
        brk, vals = [0.0, t1, last], [push_force, np.zeros(nv), np.zeros(nv)]
    source = builder.AddSystem(
        TrajectorySource(PiecewisePolynomial.ZeroOrderHold(brk, np.array(vals).T))
    )
    builder.Connect(source.get_output_port(), plant.get_applied_generalized_force_input_port())


def initial_state(
    plan: Plan, ref: Reference, model: RobotModel
) -> tuple[np.ndarray, np.ndarray, float]:
    """Where the run starts: the plan's knot 0 with the plan's own knot
    velocity (not the interpolant's slope, which smooths over the plan's
    corners) made consistent with the feet planned in stance there, and the
    body raised until no foot sphere starts inside the ground (a tilted
    leg's sphere reaches below the plan's foot point). Returns (q [m, rad],
    v [m/s, rad/s], the lift [m])."""
    q0 = plan.q[0].copy()
    v0 = model.contact_consistent_velocity(q0, plan.v[0], ref.stance[:, 0])
    d0 = model.update(q0, v0)
    ground = [plan.terrain.height(p[0]) for p in d0["p"]]
    depth = max([g - p[2] for g, p in zip(ground, d0["p"]) if np.isfinite(g)] + [0.0])
    q0[model.base.up] += depth
    return q0, v0, depth


class Recorder:
    """The simulator's monitor: records each step into a :class:`Log`,
    watches the :class:`FallCriteria`, and ends the run at a fall (if
    ``stop_on_fall``) or ``settle`` [s] after the simulated time reaches
    ``ref_end`` [s]."""

    def __init__(
        self,
        built: Built,
        robot,
        fall: FallCriteria,
        stop_on_fall: bool,
        settle: float,
        ref_end: float,
    ):
        world = built.world
        self.diagram, self.plant, self.inst = built.diagram, world.plant, world.robot_instance
        self.fall, self.stop_on_fall = fall, stop_on_fall
        self.settle, self.ref_end = settle, ref_end
        self.foot_of = {
            gid: k for k, gid in enumerate(world.foot_geometries[f.name] for f in robot.feet)
        }
        self.body_geoms = set(world.body_geometries)
        self.ground_geoms = set(world.ground_geometries)
        inspector = world.scene_graph.model_inspector()
        self.names = {
            gid: inspector.GetName(gid).split("::")[-1]
            for gid in list(self.body_geoms) + list(self.foot_of) + list(self.ground_geoms)
        }
        self.n_feet = len(robot.feet)
        self.lowest = min(r.height for r in built.world.terrain.regions)
        self.base = base_of(self.plant, robot.base_joint)
        self.cr_port = self.plant.get_contact_results_output_port()
        self.act_port = self.plant.get_net_actuation_output_port(self.inst)
        self.rec: dict[str, list] = {
            k: [] for k in ("t", "q", "v", "u", "ff", "fh", "npt", "nhy", "bc")
        }
        self.fell, self.fall_reason, self.fall_time = False, "", None
        self.finished_at: float | None = None

    def _contacts(self, cr) -> tuple[np.ndarray, np.ndarray, str]:
        """World force on each foot [n_feet, 3] [N], whether it came from a
        hydroelastic surface, and what else touches: "" if nothing, else which
        part of the robot touched the ground or another part of it."""
        forces = np.zeros((self.n_feet, 3))
        hydro = np.zeros(self.n_feet, dtype=bool)
        pairs = []
        for i in range(cr.num_point_pair_contacts()):
            info = cr.point_pair_contact_info(i)
            pair = info.point_pair()
            pairs.append((pair.id_A, pair.id_B))
            for gid, sign in ((pair.id_B, 1.0), (pair.id_A, -1.0)):
                if gid in self.foot_of:
                    forces[self.foot_of[gid]] += sign * info.contact_force()
        for i in range(cr.num_hydroelastic_contacts()):
            info = cr.hydroelastic_contact_info(i)
            surf = info.contact_surface()
            pairs.append((surf.id_M(), surf.id_N()))
            F = info.F_Ac_W().translational()
            for gid, sign in ((surf.id_M(), 1.0), (surf.id_N(), -1.0)):
                if gid in self.foot_of:
                    forces[self.foot_of[gid]] += sign * F
                    hydro[self.foot_of[gid]] = True
        return forces, hydro, self._collision(pairs)

    def _collision(self, pairs) -> str:
        """Which non-foot part touches what, from the contact pairs ("" if none)."""
        for a, b in pairs:
            for part, other in ((a, b), (b, a)):
                if part not in self.body_geoms:
                    continue
                if other in self.ground_geoms:
                    return f"the {self.names.get(part, 'body')} touched the ground"
                return (
                    f"the {self.names.get(part, 'body')} hit the {self.names.get(other, 'robot')}"
                )
        return ""

    def record(self, root) -> None:
        """Log the state at the root context's time and check for a fall."""
        pc = self.plant.GetMyContextFromRoot(root)
        cr = self.cr_port.Eval(pc)
        forces, hydro, collision = self._contacts(cr)
        q = self.plant.GetPositions(pc, self.inst)
        now = root.get_time()
        rec = self.rec
        rec["t"].append(now)
        if now >= self.ref_end - 1e-9 and self.finished_at is None:
            self.finished_at = float(now)
        rec["q"].append(q)
        rec["v"].append(self.plant.GetVelocities(pc, self.inst))
        rec["u"].append(self.act_port.Eval(pc))
        rec["ff"].append(forces)
        rec["fh"].append(hydro)
        rec["npt"].append(cr.num_point_pair_contacts())
        rec["nhy"].append(cr.num_hydroelastic_contacts())
        rec["bc"].append(bool(collision))
        if not self.fell:
            reason = self._fall_reason(q, collision)
            if reason:
                self.fell, self.fall_reason, self.fall_time = True, reason, float(now)

    def _fall_reason(self, q: np.ndarray, collision: str) -> str:
        fall = self.fall
        if fall.body_contact and collision:
            return collision
        height = q[self.base.up] - self.lowest
        if height < fall.min_height:
            return f"body height {height:.3f} m below {fall.min_height} m"
        roll, pitch, _ = self.base.roll_pitch_yaw(q)
        if abs(pitch) > fall.max_pitch:
            return f"body pitch {pitch:+.2f} rad beyond +-{fall.max_pitch} rad"
        if abs(roll) > fall.max_roll:
            return f"body roll {roll:+.2f} rad beyond +-{fall.max_roll} rad"
        return ""

    def monitor(self, root):
        """The simulator's monitor: record, then stop or go on."""
        from pydrake.systems.framework import EventStatus

        self.record(root)
        if self.fell and self.stop_on_fall:
            return EventStatus.ReachedTermination(self.diagram, self.fall_reason)
        done = self.finished_at is not None
        if done and root.get_time() >= self.finished_at + self.settle - 1e-9:
            return EventStatus.ReachedTermination(self.diagram, "reference finished")
        return EventStatus.Succeeded()

    def log(self) -> Log:
        """What was recorded, as arrays."""
        rec, n_feet = self.rec, self.n_feet
        return Log(
            t=np.array(rec["t"]),
            q=np.array(rec["q"]),
            v=np.array(rec["v"]),
            u=np.array(rec["u"]),
            foot_force=np.array(rec["ff"]).reshape(-1, n_feet, 3),
            foot_hydro=np.array(rec["fh"]).reshape(-1, n_feet),
            n_point=np.array(rec["npt"], dtype=int),
            n_hydro=np.array(rec["nhy"], dtype=int),
            body_contact=np.array(rec["bc"], dtype=bool),
        )


def controller_report(system) -> dict:
    """What the LQR did over the run (``RunInfo.controller_stats``): solves,
    mean solve time [s], steps per contact mode (``#`` a foot taken as in
    stance), steps whose mode differed from the plan's, and its gain tables."""
    if system is None:
        return {}
    core = system.core
    st = core.stats
    out = {
        "solves": st.solves,
        "mean_solve_time": st.solve_time / max(st.solves, 1),
        "contact_modes": {
            "".join("#" if m else "." for m in k): v for k, v in st.contact_modes.items()
        },
        "mode_mismatch_steps": int(core.mismatch),
        "table_build_time": float(core.tables.build_time),
        "riccati_passes": int(core.tables.passes),
    }
    return out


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
