"""Controllers that make the simulated robot follow a plan.

The base is unactuated, so what the hips can do depends on the contacts.
Three controllers, all driven by the same :class:`~footfall.sim.reference.Reference`:

* ``"pd"`` -- feed-forward + joint PD. The feed-forward torque is the plan's
  inverse dynamics *with the planned contact forces*: the actuated rows of
  ``M(q) vdot + C(q, v) = tau_g(q) + B u + sum_i J_i^T f_i`` evaluated on the
  reference. The PD runs inside the plant (actuator gains, implicit in the
  discrete solver), so it is stiff and cheap. The base is not fed back at all.
* ``"lqr"`` (the default) -- time-varying LQR around the plan in the
  coordinates the contacts leave free, impact invariant, with the gains of
  the contact mode that really holds; see :mod:`footfall.sim.lqr`. The
  only one of the three that walks plans made with ``force_gating="both"``
  (the 0.1 and 0.2 m/s walks with double support at both hand-overs).
* ``"qp"`` -- a whole-body QP every control period (2 ms).
  Unknowns: accelerations ``vdot`` and the forces ``f`` of the feet that are
  both planned in stance and really touching (a foot late in its planned
  swing that touches down counts as an early touchdown). Constraints: the
  unactuated (base) rows of the dynamics exactly; every force in the
  friction cone of the plan's mu (times a margin) with a minimum normal
  force; ``u = B^+ (M vdot + C - tau_g - J^T f)`` within the URDF effort
  limit; joint limits and swing-foot clearance over a short look-ahead
  (dropped if they make the QP infeasible). Cost::

      |W (vdot - vdot*)|^2 + w_c |J_c vdot + Jdot_c v + K_c v_c|^2 + w_f |f - f_plan|^2
      (+ soft tasks: a foot planned in stance but in the air is driven down;
       a swing foot coming down fast near the ground is slowed)

  with ``vdot* = vdot_ref + Kp (q_ref - q) + Kd (v_ref - v)`` for base *and*
  joints. ``W`` depends on the contacts: with two feet down the base is
  fully actuated and weighted high; over one point foot the hips drive the
  pitch and the swing leg but not where the hip is over the foot, so x and z
  are weighted low and the *phase clock* (:class:`WholeBodyQP`) follows the
  robot's progress instead of fighting it. Contact points are the lowest
  points of the foot spheres (not the plan's foot points, which a tilted leg
  lifts off the ground). A swing foot's clearance row is dropped when the
  plan puts it down within the look-ahead. Solved with OSQP.

  Options (see :class:`Gains`): a centroidal task on the feet's total force
  (``com_weight``), and a *diagnostic* ``liftoff_assist`` that applies, from
  outside, the force a plan asks of a foot over the interval in which it lifts
  off: the NLP allows that push although the foot is rising, real contact
  does not, and the assist measures how much of a gait's failure that is.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from footfall.errors import ParameterError
from footfall.robot import Robot
from footfall.sim.plant import ground_height
from footfall.sim.reference import Reference

CONTROLLERS = ("qp", "pd", "lqr")


@dataclass
class Gains:
    """Tracking gains and QP weights.

    Attributes:
        base_kp, base_kd: base feedback on (x, z, pitch) [1/s^2], [1/s].
        joint_kp, joint_kd: hip feedback [1/s^2], [1/s] for the QP; for the
            ``pd`` controller these are multiplied by the hip's reflected
            inertia to become N m/rad and N m s/rad (see ``pd_gains``).
        base_weight: QP weight of each base acceleration error (x, z, pitch)
            with two or more feet in stance (then the base is fully actuated).
        single_support_weight: the same on one foot. Over a point foot the
            hips drive the pitch and the swing leg, but not where the hip is
            over the foot (that angle is underactuated), so x and z are
            weighted low there and the phase clock follows x instead.
        swing_joint_weight, stance_joint_weight: QP weight of a hip's
            acceleration error when its foot is in swing / in stance.
        contact_weight: QP weight of a stance foot's acceleration.
        contact_damping: K_c, damps a stance foot's sliding velocity [1/s].
        force_weight: QP weight of deviation from the planned force [1/N^2].
        friction_margin: the QP uses mu * margin (margin <= 1) [-].
        contact_height: a foot closer to the ground than this counts as
            touching [m].
        min_normal_force: a stance foot is pressed down with at least this
            normal force [N], so that it stays on the ground.
        early_contact: a foot that touches down after this fraction of its
            planned swing is taken as in stance (earlier, it is lifted) [-].
        max_error: (x [m], z [m], pitch [rad], joint [rad]) saturation of the
            position errors fed back, so a large error cannot ask for huge
            accelerations.
        seek_weight, seek_kp, seek_kd: a foot planned in stance but not yet
            touching is driven down with zdd* = -kp z - kd zd (weight [-],
            [1/s^2], [1/s]).
        landing_height, landing_speed, landing_gain, landing_weight: below
            landing_height [m] a descending swing foot is slowed towards
            landing_speed [m/s] with zdd* = gain (-speed - zd) [1/s], weight [-].
        feedforward: scale of the reference acceleration fed forward [-].
        limit_horizon: joint limits and swing clearance are kept over this
            look-ahead with constant acceleration [s].
        limit_margin: distance kept from the URDF joint limits [rad].
        swing_clearance: a foot in planned swing stays at least this high,
            or half its planned height if that is lower [m].
        phase_time_constant: T_phase [s] of the phase clock (0 = plain time).
        rate_min, rate_max: bounds of the phase clock's rate dtau/dt [-].
        phase_anchor: "stance" (progress of the base relative to the stance
            feet) or "world" (the base's world x).
        pd_kp, pd_kd: hip PD gains for the ``pd`` controller [N m/rad],
            [N m s/rad].
        com_weight: weight of the centroidal task [1/N^2] (0 = off): the
            feet's total force is asked to be the plan's total force plus COM
            feedback m (com_kp (c_ref - c) + com_kd (cdot_ref - cdot)),
            com_kp [1/s^2], com_kd [1/s], the position error clipped at
            com_max_error [m]. (Measured: it changes nothing on today's plans.)
        liftoff_assist: *diagnostic, not a controller*: over a foot's planned
            lift-off interval (stance at its start, swing at its end) the plan
            lets the ground push on a foot that is already rising, which real
            contact cannot do. With this on, that foot is released from the
            contact set and its planned force is applied to it from outside
            (an oracle; the total is reported as ``qp.assist_impulse`` [N s]).
            Works with the ``qp`` and ``lqr`` controllers.
        release_force: (QP) over its planned lift-off interval a foot whose
            planned normal force is below this [N] leaves the QP's contact
            set (it may only rise: its vertical acceleration is kept >= the
            one that holds it at the ground). Measured: the swing legs then
            follow the plan (joint RMS 0.48 -> 0.19 rad on the 0.1 m/s
            rigid-contact walk), but the QP still falls within a stride.

    LQR (``controller="lqr"``, see :mod:`footfall.sim.lqr`); the weights are
    per second of the running cost, in SI units of the state:

        lqr_q: position error weights (x, z, pitch, front hip, back hip)
            [1/m^2, 1/rad^2].
        lqr_qd: velocity error weights, same order [s^2/m^2, s^2/rad^2].
        lqr_r: torque weights [1/(N m)^2].
        lqr_touchdown: (x, z) weight of a landing foot's position error just
            before its planned touchdown (not per second) [1/m^2].
        lqr_passes: at most this many backward passes over a period to make
            the periodic Riccati solution converge.
        lqr_consistent_reference: make the reference velocity and
            acceleration consistent with the pinned feet (rigid-impact image).
        lqr_min_force: a planned stance foot carrying less than this [N] over
            an interval is not taken as pinned in the plan's mode sequence.
        lqr_actual_mode: use the gains of the contact mode that holds (from
            the feet's heights) instead of the planned one.
        lqr_delay: model the one-plant-step delay of the actuation.
        lqr_impact_invariant: feed back only the velocity error a contact
            impact does not change (``P (v - v_ref)``). The one that matters:
            without it the 0.1 and 0.2 m/s walks fall at the first touchdown.
        lqr_touch_height, lqr_release_height: a foot counts as on the ground
            below touch height and as off it above release height [m].
    """

    base_kp: tuple[float, float, float] = (100.0, 100.0, 100.0)
    base_kd: tuple[float, float, float] = (20.0, 20.0, 20.0)
    joint_kp: float = 400.0
    joint_kd: float = 40.0
    base_weight: tuple[float, float, float] = (10.0, 10.0, 10.0)
    single_support_weight: tuple[float, float, float] = (0.1, 0.1, 100.0)
    swing_joint_weight: float = 10.0
    stance_joint_weight: float = 0.01
    contact_weight: float = 1e5
    contact_damping: float = 20.0
    force_weight: float = 1e-4
    friction_margin: float = 0.9
    contact_height: float = 2e-3
    min_normal_force: float = 3.0
    early_contact: float = 0.6
    max_error: tuple[float, float, float, float] = (0.05, 0.03, 0.3, 0.5)
    seek_weight: float = 10.0
    seek_kp: float = 400.0
    seek_kd: float = 40.0
    landing_height: float = 0.01
    landing_speed: float = 0.2
    landing_gain: float = 100.0
    landing_weight: float = 10.0
    feedforward: float = 1.0
    limit_horizon: float = 0.05
    limit_margin: float = 0.05
    swing_clearance: float = 0.005
    phase_time_constant: float = 0.1
    rate_min: float = 0.25
    rate_max: float = 2.0
    phase_anchor: str = "stance"
    pd_kp: float = 20.0
    pd_kd: float = 0.5
    com_weight: float = 0.0
    com_kp: float = 100.0
    com_kd: float = 20.0
    com_max_error: float = 0.03
    liftoff_assist: bool = False
    release_force: float = 1.0
    lqr_q: tuple[float, ...] = (400.0, 4.0e4, 400.0, 100.0, 100.0)
    lqr_qd: tuple[float, ...] = (25.0, 100.0, 1.0, 0.25, 0.25)
    lqr_r: tuple[float, ...] = (1.0, 1.0)
    lqr_touchdown: tuple[float, float] = (1.0e4, 1.0e4)
    lqr_passes: int = 20
    lqr_consistent_reference: bool = True
    lqr_min_force: float = 2.0
    lqr_actual_mode: bool = True
    lqr_delay: bool = True
    lqr_impact_invariant: bool = True
    lqr_touch_height: float = 2e-3
    lqr_release_height: float = 5e-3


class RobotModel:
    """The controller's model of the robot: nominal masses, no ground.

    ``update(q, v)`` evaluates everything the controllers need at one state:
    M [nv, nv], bias C v [nv], gravity tau_g [nv], and per foot the world
    position p [3], velocity [3], Jacobian J [3, nv] and bias Jdot v [3].
    """

    def __init__(self, robot: Robot):
        from pydrake.multibody.tree import JacobianWrtVariable, JointIndex

        self.robot = robot
        self.plant = robot.make_plant()
        self.context = self.plant.CreateDefaultContext()
        self._wrt = JacobianWrtVariable.kV
        self.nq = self.plant.num_positions()
        self.nv = self.plant.num_velocities()
        self.B = self.plant.MakeActuationMatrix()  # [nv, nu]
        self.nu = self.B.shape[1]
        self.B_pinv = np.linalg.pinv(self.B)
        self.actuated = np.flatnonzero(np.abs(self.B).sum(axis=1) > 0)
        acts = [self.plant.get_joint_actuator(i) for i in self.plant.GetJointActuatorIndices()]
        # Per actuator (plant order): the position / velocity index of its joint.
        self.actuator_q = np.array([a.joint().position_start() for a in acts])
        self.actuator_v = np.array([a.joint().velocity_start() for a in acts])
        self.actuator_names = [a.joint().name() for a in acts]
        self.unactuated = np.flatnonzero(np.abs(self.B).sum(axis=1) == 0)
        # A foot is a sphere of radius r whose bottom, with the leg straight
        # down, is the robot's foot point; its centre is r above that point.
        # With the leg tilted, the ground touches the sphere's lowest point,
        # not the foot point (which is then up to r (1 - cos(tilt)) higher).
        self.foot_radius = float(robot.foot_radius)
        self.feet = [(f.name, self.plant.GetFrameByName(f.frame), f.centre) for f in robot.feet]
        self.effort = self.plant.GetEffortUpperLimits()
        self.q_lower = self.plant.GetPositionLowerLimits()
        self.q_upper = self.plant.GetPositionUpperLimits()
        self.v_to_q = {}
        for j in range(self.plant.num_joints()):
            joint = self.plant.get_joint(JointIndex(j))
            for k in range(joint.num_velocities()):
                self.v_to_q[joint.velocity_start() + k] = joint.position_start() + k
        self.world = self.plant.world_frame()

    def update(self, q: np.ndarray, v: np.ndarray) -> dict:
        p, c = self.plant, self.context
        p.SetPositions(c, q)
        p.SetVelocities(c, v)
        out = {
            "M": p.CalcMassMatrix(c),
            "C": p.CalcBiasTerm(c),
            "g": p.CalcGravityGeneralizedForces(c),
            "p": [],
            "J": [],
            "Jdv": [],
        }
        down = np.array([0.0, 0.0, -self.foot_radius])
        for _, frame, centre in self.feet:
            # the material point of the sphere that is lowest right now
            R_WF = frame.CalcRotationMatrixInWorld(c)
            point = centre + R_WF.inverse() @ down
            out["p"].append(p.CalcPointsPositions(c, frame, point, self.world).ravel())
            out["J"].append(
                p.CalcJacobianTranslationalVelocity(
                    c, self._wrt, frame, point, self.world, self.world
                )
            )
            out["Jdv"].append(
                p.CalcBiasTranslationalAcceleration(
                    c, self._wrt, frame, point, self.world, self.world
                ).ravel()
            )
        out["vfoot"] = [J @ v for J in out["J"]]
        return out

    def com_state(self) -> tuple[np.ndarray, np.ndarray]:
        """COM position [3] [m] and velocity [3] [m/s] at the state of the last
        :meth:`update`."""
        p, c = self.plant, self.context
        return p.CalcCenterOfMassPositionInWorld(c), p.CalcCenterOfMassTranslationalVelocityInWorld(
            c
        )

    def contact_consistent_velocity(self, q: np.ndarray, v: np.ndarray, stance) -> np.ndarray:
        """The velocity closest to v (in the kinetic-energy metric) at which
        the feet in ``stance`` do not move [m/s, rad/s]. A plan's knot
        velocity need not keep its stance feet still (it is a finite
        difference); starting the simulation from it would begin with an
        impact."""
        d = self.update(q, v)
        J = np.vstack(
            [d["J"][i][[0, 2]] for i in range(len(self.feet)) if stance[i]]
            or [np.zeros((0, self.nv))]
        )
        if J.shape[0] == 0:
            return v
        M = d["M"]
        # min (w - v)^T M (w - v) s.t. J w = 0  ->  w = v - M^-1 J^T (J M^-1 J^T)^-1 J v
        Minv_Jt = np.linalg.solve(M, J.T)
        lam = np.linalg.lstsq(J @ Minv_Jt, J @ v, rcond=None)[0]
        return v - Minv_Jt @ lam

    def inverse_dynamics(
        self, q: np.ndarray, v: np.ndarray, vdot: np.ndarray, forces: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray]:
        """Actuation u [N m] that realises vdot with the given world foot
        forces [n_feet, 3] [N], and the residual of the unactuated rows
        (what the base would need from outside: [N] or [N m])."""
        d = self.update(q, v)
        tau = d["M"] @ vdot + d["C"] - d["g"]
        for J, f in zip(d["J"], forces):
            tau -= J.T @ f
        return self.B_pinv @ tau, tau[self.unactuated]


def feedforward_table(
    model: RobotModel, ref: Reference, dt: float
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Inverse-dynamics torques along the reference every dt [s].

    Returns times [K], u [K, nu] [N m] and the base residual [K, n_unactuated].
    """
    times = np.arange(ref.t[0], ref.t[-1] + 0.5 * dt, dt)
    us, res = [], []
    for t in times:
        q, v, a = ref.state(float(t))
        u, r = model.inverse_dynamics(q, v, a, ref.forces(float(t)))
        us.append(u)
        res.append(r)
    return times, np.array(us), np.array(res)


@dataclass
class QPStats:
    """Bookkeeping of the QP controller over a run."""

    solves: int = 0
    failures: int = 0
    relaxed: int = 0  # solves that needed the joint-limit / clearance rows dropped
    solve_time: float = 0.0  # [s], wall clock, all solves
    assist_impulse: np.ndarray = field(default_factory=lambda: np.zeros(2))  # [N s] (x, z)
    contact_modes: dict = field(default_factory=dict)


class WholeBodyQP:
    """The whole-body QP and its phase clock (see the module docstring).

    Phase: the controller tracks the reference at its own clock ``tau`` [s],
    not at simulated time. The forward position is the one coordinate the
    hips cannot drive in single stance (the robot pivots over a point foot),
    so instead of fighting it the clock follows it: ``dtau/dt = rate``,

        rate = clip(1 + (x - x_ref(tau)) / (v_mean * T_phase), rate_min, rate_max),

    i.e. the reference runs ahead when the robot is ahead, and waits when it
    lags. Reference velocities and accelerations are scaled by rate and
    rate^2. With ``T_phase = inf`` (``phase_time_constant=0``) tau is time.
    """

    def __init__(
        self, model: RobotModel, ref: Reference, gains: Gains, friction: float, terrain_segments
    ):
        from pydrake.solvers import OsqpSolver, SolverOptions

        nv = model.nv
        self.model, self.ref, self.gains = model, ref, gains
        self.segments = terrain_segments
        self.n_feet = len(model.feet)
        self.mu = friction * gains.friction_margin
        self.kp = np.concatenate([np.asarray(gains.base_kp), np.full(nv - 3, gains.joint_kp)])
        self.kd = np.concatenate([np.asarray(gains.base_kd), np.full(nv - 3, gains.joint_kd)])
        # The hip velocity index of each foot's leg.
        self.foot_hip_v = [
            model.plant.GetJointByName(f.hip_joint).velocity_start() for f in model.robot.feet
        ]
        self.emax = np.concatenate(
            [np.asarray(gains.max_error[:3]), np.full(nv - 3, gains.max_error[3])]
        )
        if len(model.unactuated) != 3:
            raise ParameterError(
                "the QP controller expects a planar base (3 unactuated velocities)"
            )
        self.f_max = 6.0 * model.robot.mass * 9.81
        self.solver = OsqpSolver()
        self.options = SolverOptions()
        for k, val in (("eps_abs", 1e-6), ("eps_rel", 1e-6), ("max_iter", 4000)):
            self.options.SetOption(self.solver.solver_id(), k, val)
        self.rows = [0, 2]  # world x and z: the plane of motion
        self.ix = ref.plan.position_names.index("base_x")
        self.programs: dict[tuple, dict] = {}
        self.stats = QPStats()
        self.last = {
            "u": np.zeros(model.nu),
            "f": np.zeros((self.n_feet, 3)),
            "mode": (False,) * self.n_feet,
            "rate": 1.0,
            "assist": np.zeros(nv),
        }
        self.control_period = 2e-3
        v_mean = abs(ref.speed)
        if gains.phase_time_constant > 0 and v_mean > 1e-3:
            self.phase_gain = 1.0 / (v_mean * gains.phase_time_constant)  # [1/m]
        else:
            self.phase_gain = 0.0

    # ------------------------------------------------------------- phase
    def rate(
        self, tau: float, q: np.ndarray, d: dict | None = None, mode: tuple | None = None
    ) -> float:
        """dtau/dt [-] at phase tau [s] and positions q.

        The progress error is measured on the base's x. With ``phase_anchor``
        "stance" and feet in contact (``d`` from :meth:`RobotModel.update`,
        ``mode`` from :meth:`contact_mode`) it is the base's x *relative to
        the stance feet*, against the same in the plan, so that a foot put
        down off its planned spot does not throw the clock off."""
        if self.phase_gain == 0.0:
            return 1.0
        qr = self.ref.positions(tau)
        err = q[self.ix] - qr[self.ix]
        if self.gains.phase_anchor == "stance" and d is not None and mode is not None and any(mode):
            planned_x = self.ref.foot_x(tau)
            errs = [
                (q[self.ix] - d["p"][i][0]) - (qr[self.ix] - planned_x[i])
                for i in range(self.n_feet)
                if mode[i]
            ]
            err = float(np.mean(errs))
        r = 1.0 + self.phase_gain * err
        return float(np.clip(r, self.gains.rate_min, self.gains.rate_max))

    # --------------------------------------------------------------- QP
    def _program(self, mode: tuple) -> dict:
        """One program per contact mode, coefficients refreshed each solve."""
        from pydrake.solvers import MathematicalProgram

        if mode in self.programs:
            return self.programs[mode]
        nv, nu = self.model.nv, self.model.nu
        k = sum(mode)
        n = nv + 2 * k
        prog = MathematicalProgram()
        x = prog.NewContinuousVariables(n, "x")
        eq = prog.AddLinearEqualityConstraint(np.zeros((3, n)), np.zeros(3), x)
        n_in = 3 * k + nu + len(self.model.actuated) + self.n_feet
        ineq = prog.AddLinearConstraint(np.zeros((n_in, n)), -np.ones(n_in), np.ones(n_in), x)
        cost = prog.AddQuadraticCost(np.eye(n), np.zeros(n), 0.0, x, is_convex=True)
        self.programs[mode] = {"prog": prog, "x": x, "eq": eq, "ineq": ineq, "cost": cost, "n": n}
        return self.programs[mode]

    def contact_mode(self, tau: float, d: dict) -> tuple:
        """Which feet the QP treats as in stance: touching the ground, and
        planned in stance (or late enough in the planned swing to count as
        an early touchdown)."""
        planned, frac = self.ref.phase(tau)
        touching = []
        for i in range(self.n_feet):
            p = d["p"][i]
            touching.append(p[2] - ground_height(self.segments, p[0]) < self.gains.contact_height)
        mode = [
            bool(touching[i] and (planned[i] or frac[i] >= self.gains.early_contact))
            for i in range(self.n_feet)
        ]
        n_int = self.ref.interval(tau)
        mode = [m and not self._released(i, n_int) for i, m in enumerate(mode)]
        return tuple(mode)

    def _released(self, i: int, n: int) -> bool:
        """Foot i is in its planned lift-off interval n and leaves the
        contact set: the plan puts (almost) no force on it there, or the
        lift-off assist oracle takes over its planned force."""
        if not self._lifting(i, n):
            return False
        return self.gains.liftoff_assist or self.ref.force[i, n, 2] < self.gains.release_force

    def _lifting(self, i: int, n: int) -> bool:
        """Foot i is planned in stance over interval n and in swing at its end."""
        return bool(self.ref.stance[i, n] and not self.ref.stance[i, n + 1])

    def solve(self, tau: float, q: np.ndarray, v: np.ndarray) -> np.ndarray:
        """Actuation [N m] at phase tau [s] and state (q, v)."""
        model, g = self.model, self.gains
        nv = model.nv
        rows = self.rows
        d = model.update(q, v)
        mode = self.contact_mode(tau, d)
        rate = self.rate(tau, q, d, mode)
        self.last["rate"] = rate
        qr, vr, ar = self.ref.state(tau)
        vr, ar = vr * rate, ar * rate**2 * g.feedforward
        a_des = ar + self.kp * np.clip(qr - q, -self.emax, self.emax) + self.kd * (vr - v)
        f_plan = self.ref.forces(tau)
        active = [i for i in range(self.n_feet) if mode[i]]
        P = self._program(mode)
        n = P["n"]
        # x = [vdot, f_1x, f_1z, ...]; dynamics M vdot + C - tau_g = B u + sum Jc^T f.
        Jc = [d["J"][i][rows] for i in active]  # [2, nv] each
        A_tau = np.zeros((nv, n))  # M vdot - sum Jc^T f
        A_tau[:, :nv] = d["M"]
        for j, J in enumerate(Jc):
            A_tau[:, nv + 2 * j : nv + 2 * j + 2] = -J.T
        b_tau = d["C"] - d["g"]
        # Diagnostic "lift-off assist": over a foot's planned lift-off
        # interval (stance at its start, swing at its end) the plan lets the
        # ground push a foot that is already rising; with the assist on, that
        # planned force is applied to the airborne foot from outside.
        w = np.zeros(nv)
        if g.liftoff_assist:
            n_int = self.ref.interval(tau)
            for i in range(self.n_feet):
                if self._lifting(i, n_int):
                    w += d["J"][i][rows].T @ f_plan[i][rows]
                    self.stats.assist_impulse += f_plan[i][rows] * self.control_period
        b_tau = b_tau - w
        self.last["assist"] = w
        Ux = model.B_pinv @ A_tau  # u = Ux x + u0
        u0 = model.B_pinv @ b_tau
        ua = model.unactuated
        P["eq"].evaluator().UpdateCoefficients(A_tau[ua], -b_tau[ua])
        k = len(active)
        nj = len(model.actuated)
        n_in = 3 * k + model.nu + nj + self.n_feet
        A_in = np.zeros((n_in, n))
        lb = np.full(n_in, -np.inf)
        ub = np.full(n_in, np.inf)
        for j in range(k):
            fx, fz = nv + 2 * j, nv + 2 * j + 1
            A_in[3 * j, [fx, fz]] = [1.0, -self.mu]  # fx - mu fz <= 0
            A_in[3 * j + 1, [fx, fz]] = [-1.0, -self.mu]  # -fx - mu fz <= 0
            A_in[3 * j + 2, fz] = 1.0  # f_min <= fz <= f_max
            ub[3 * j], ub[3 * j + 1] = 0.0, 0.0
            lb[3 * j + 2], ub[3 * j + 2] = g.min_normal_force, self.f_max
        r = 3 * k
        A_in[r : r + model.nu] = Ux  # effort limits
        lb[r : r + model.nu] = -model.effort - u0
        ub[r : r + model.nu] = model.effort - u0
        r += model.nu
        # Joint limits: stop within the horizon h with constant acceleration.
        h = g.limit_horizon
        soft = []  # rows that may be dropped if the QP is infeasible
        for jj, iv in enumerate(model.actuated):
            iq = model.v_to_q[iv]
            A_in[r + jj, iv] = 1.0
            lo = 2.0 / h**2 * (model.q_lower[iq] + g.limit_margin - q[iq] - v[iv] * h)
            hi = 2.0 / h**2 * (model.q_upper[iq] - g.limit_margin - q[iq] - v[iv] * h)
            if lo <= hi:
                lb[r + jj], ub[r + jj] = lo, hi
                soft.append(r + jj)
        r += nj
        # Swing-foot clearance: a foot in planned swing stays above
        # min(clearance, half its planned height) over the horizon.
        planned, frac = self.ref.phase(tau)
        # the planned height now and at the end of the horizon: a foot that
        # the plan puts down within the horizon need not stay up
        planned_h = np.minimum(self.ref.foot_height(tau), self.ref.foot_height(tau + h * rate))
        n_now = self.ref.interval(tau)
        for i in range(self.n_feet):
            if mode[i] or (planned[i] and not self._released(i, n_now)):
                continue
            # a released lift-off foot may only rise (the ground cannot pull)
            zmin = 0.0 if planned[i] else min(g.swing_clearance, 0.5 * planned_h[i])
            z = d["p"][i][2] - ground_height(self.segments, d["p"][i][0])
            if not np.isfinite(z):
                continue
            A_in[r + i, :nv] = d["J"][i][2]
            lb[r + i] = 2.0 / h**2 * (zmin - z - d["vfoot"][i][2] * h) - d["Jdv"][i][2]
            soft.append(r + i)
        P["ineq"].evaluator().UpdateCoefficients(A_in, lb, ub)
        wa = np.full(nv, g.stance_joint_weight)
        wa[:3] = g.base_weight if k >= 2 else g.single_support_weight if k == 1 else 1e-2
        for i in range(self.n_feet):
            wa[self.foot_hip_v[i]] = g.stance_joint_weight if mode[i] else g.swing_joint_weight
        Q = np.zeros((n, n))
        b = np.zeros(n)
        Q[:nv, :nv] += np.diag(wa)
        b[:nv] += -wa * a_des
        for j, i in enumerate(active):
            J = Jc[j]
            target = -d["Jdv"][i][rows] - g.contact_damping * d["vfoot"][i][rows]
            Q[:nv, :nv] += g.contact_weight * J.T @ J
            b[:nv] += -g.contact_weight * J.T @ target
            sl = slice(nv + 2 * j, nv + 2 * j + 2)
            Q[sl, sl] += g.force_weight * np.eye(2)
            b[sl] += -g.force_weight * f_plan[i][rows]
        # Feet off the ground: one planned in stance is driven down to it;
        # one coming down fast near it is slowed to the landing speed (a
        # plan's swing foot may hit the ground at ~1 m/s, an impact that
        # pitches the body). Both are soft tasks on the vertical acceleration.
        n_int = self.ref.interval(tau)
        for i in range(self.n_feet):
            if mode[i] or self._released(i, n_int):
                continue
            z = d["p"][i][2] - ground_height(self.segments, d["p"][i][0])
            if not np.isfinite(z):
                continue
            zd = d["vfoot"][i][2]
            Jz = d["J"][i][2]
            if planned[i]:
                zdd = -g.seek_kp * z - g.seek_kd * zd
                zdd = (
                    max(zdd, g.landing_gain * (-g.landing_speed - zd))
                    if z < g.landing_height
                    else zdd
                )
                w = g.seek_weight
            elif z < g.landing_height and zd < -g.landing_speed:
                zdd, w = g.landing_gain * (-g.landing_speed - zd), g.landing_weight
            else:
                continue
            Q[:nv, :nv] += w * np.outer(Jz, Jz)
            b[:nv] += -w * Jz * (zdd - d["Jdv"][i][2])
        # Centroidal task: the feet's total force is the plan's total force
        # plus COM feedback, m (Kp (c_ref - c) + Kd (cdot_ref - cdot)).
        if g.com_weight > 0 and k > 0:
            c_ref, cv_ref = self.ref.com_state(tau)
            com, comv = model.com_state()
            dc = np.clip(c_ref[rows] - com[rows], -g.com_max_error, g.com_max_error)
            dcv = cv_ref[rows] * rate - comv[rows]
            F_des = self.ref.total_force(tau)[rows] + model.robot.mass * (
                g.com_kp * dc + g.com_kd * dcv
            )
            S = np.zeros((2, n))
            for j in range(k):
                S[:, nv + 2 * j : nv + 2 * j + 2] = np.eye(2)
            Q += g.com_weight * S.T @ S
            b += -g.com_weight * S.T @ F_des
        Q += 1e-8 * np.eye(n)
        P["cost"].evaluator().UpdateCoefficients(2.0 * Q, 2.0 * b, 0.0, is_convex=True)
        t0 = time.perf_counter()
        result = self.solver.Solve(P["prog"], None, self.options)
        st = self.stats
        st.solve_time += time.perf_counter() - t0
        st.solves += 1
        st.contact_modes[mode] = st.contact_modes.get(mode, 0) + 1
        self.last["relaxed"] = False
        self.last["status"] = str(result.get_solution_result())
        if not result.is_success() and soft:
            self.last["relaxed"] = True
            # Drop the joint-limit and clearance rows and try again.
            lb[soft], ub[soft] = -np.inf, np.inf
            P["ineq"].evaluator().UpdateCoefficients(A_in, lb, ub)
            st.relaxed += 1
            result = self.solver.Solve(P["prog"], None, self.options)
        if not result.is_success():
            st.failures += 1
            u = self.last["u"]
        else:
            xs = result.GetSolution(P["x"])
            u = np.clip(Ux @ xs + u0, -model.effort, model.effort)
            f = np.zeros((self.n_feet, 3))
            for j, i in enumerate(active):
                f[i, rows] = xs[nv + 2 * j : nv + 2 * j + 2]
            self.last["f"] = f
        self.last["u"] = u
        self.last["mode"] = mode
        return u


def make_qp_controller(
    model: RobotModel,
    ref: Reference,
    gains: Gains,
    friction: float,
    terrain_segments,
    control_period: float,
):
    """A Drake LeafSystem around :class:`WholeBodyQP`.

    Input ``state`` (the plant's state port); output ``actuation`` [N m],
    held constant between updates. Discrete state: the phase tau [s] and the
    actuation; both are updated every ``control_period`` [s] (the QP runs at
    that rate, and its torque reaches the plant one update later, as on a
    real robot). The system's ``qp`` attribute is the :class:`WholeBodyQP`.
    """
    qp = WholeBodyQP(model, ref, gains, friction, terrain_segments)
    qp.control_period = control_period
    return controller_system(qp, model, ref.t[0], control_period)


def controller_system(core, model: RobotModel, t0: float, control_period: float):
    """A Drake LeafSystem that runs ``core.solve(tau, q, v) -> u`` every
    ``control_period`` [s] and holds its torque in between.

    Input ``state`` (the plant's state port); outputs ``actuation`` [N m] and
    ``assist`` (``core.last["assist"]``, the diagnostic lift-off assist
    generalized force). Discrete state: the phase tau [s], the actuation and the
    assist. tau advances by ``control_period * core.last.get("rate", 1)``: the
    QP's phase clock, or plain time. The system's ``qp`` attribute is ``core``.
    """
    from pydrake.systems.framework import BasicVector, LeafSystem

    nq, nv, nu = model.nq, model.nv, model.nu

    class ControllerSystem(LeafSystem):
        def __init__(self):
            super().__init__()
            self.qp = core
            self.state_port = self.DeclareVectorInputPort("state", nq + nv)
            self.state_index = self.DeclareDiscreteState(np.concatenate([[t0], np.zeros(nu + nv)]))
            self.DeclarePeriodicDiscreteUpdateEvent(control_period, 0.0, self._update)
            self.actuation_port = self.DeclareVectorOutputPort(
                "actuation", nu, self._output, {self.xd_ticket()}
            )
            self.assist_port = self.DeclareVectorOutputPort(
                "assist", nv, self._assist, {self.xd_ticket()}
            )

        def _update(self, context, discrete_state):
            x = self.state_port.Eval(context)
            tau = context.get_discrete_state(self.state_index).get_value()[0]
            u = core.solve(tau, x[:nq], x[nq:])
            tau_next = tau + control_period * core.last.get("rate", 1.0)
            discrete_state.get_mutable_vector(self.state_index).SetFromVector(
                np.concatenate([[tau_next], u, core.last["assist"]])
            )

        def _output(self, context, output: BasicVector):
            output.SetFromVector(
                context.get_discrete_state(self.state_index).get_value()[1 : 1 + nu]
            )

        def _assist(self, context, output: BasicVector):
            output.SetFromVector(context.get_discrete_state(self.state_index).get_value()[1 + nu :])

        def phase(self, context) -> float:
            return float(context.get_discrete_state(self.state_index).get_value()[0])

    return ControllerSystem()
