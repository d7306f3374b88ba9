"""The whole-body QP controller (``controller="qp"``), with a phase clock.

Every control period (2 ms) a QP is solved over the accelerations ``vdot``
and the forces ``f`` of the feet that are both planned in stance and really
touching (a foot late in its planned swing that touches down counts as an
early touchdown). Constraints: the unactuated (base) rows of the dynamics
exactly; every force in the friction cone of the plan's mu (times
:data:`FRICTION_MARGIN`) with a minimum normal force; ``u = B^+ (M vdot + C -
tau_g - J^T f)`` within the URDF effort limit; joint limits and swing-foot
clearance over a short look-ahead (dropped if they make the QP infeasible).
A planar robot's forces are (x, z); a spatial robot's (x, y, z), in the
friction pyramid inscribed in the cone (mu / sqrt 2 per axis), and its base
error is the world rotation vector of R_ref R^T with the position error (its
rates take the planar gains: x's for x and y, z's for z, pitch's for every
angular rate, see :attr:`footfall.sim.base.Base.like`).
Cost::

    |W (vdot - vdot*)|^2 + w_c |J_c vdot + Jdot_c v + K_c v_c|^2 + w_f |f - f_plan|^2
    (+ soft tasks: a foot planned in stance but in the air is driven down;
     a swing foot coming down fast near the ground is slowed)

with ``vdot* = vdot_ref + Kp (q_ref - q) + Kd (v_ref - v)`` for base *and*
joints (:class:`QpGains`). ``W`` depends on the contacts: with two feet down
the base is fully actuated and weighted high; over one point foot the hips
drive the pitch and the swing leg but not where the hip is over the foot, so
x and z are weighted low and the phase clock (:class:`WholeBodyQP`) follows
the robot's progress instead of fighting it. Contact points are the lowest
points of the foot spheres (not the plan's foot points, which a tilted leg
lifts off the ground). A swing foot's clearance row is dropped when the plan
puts it down within the look-ahead. Over its planned lift-off interval a foot
the plan barely loads leaves the contact set and may only rise. Solved with
OSQP (planar) or Clarabel (spatial).
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from footfall.errors import ParameterError
from footfall.sim.controller import EARLY_CONTACT, ControllerStats, Gains, controller_system
from footfall.sim.model import RobotModel
from footfall.sim.reference import Reference
from footfall.terrain import Terrain

# The QP's fixed weights and limits (not tuning knobs: the controller is
# built around them).
# (A spatial base's rates take the planar ones' values: x and y x's, z z's, every
# angular rate pitch's; see Base.like.)
BASE_WEIGHT = (10.0, 10.0, 10.0)  # [-] base (x, z, pitch) acceleration error, two feet down
SINGLE_SUPPORT_WEIGHT = (0.1, 0.1, 100.0)  # [-] the same on one foot (x, z are underactuated)
FLIGHT_BASE_WEIGHT = 1e-2  # [-] the same with no foot down
SWING_JOINT_WEIGHT = 10.0  # [-] a hip's acceleration error while its foot swings
STANCE_JOINT_WEIGHT = 0.01  # [-] ... while its foot is in stance
CONTACT_WEIGHT = 1e5  # [-] a stance foot's acceleration
CONTACT_DAMPING = 20.0  # [1/s] K_c: damps a stance foot's sliding velocity
FORCE_WEIGHT = 1e-4  # [1/N^2] deviation from the planned force
FRICTION_MARGIN = 0.9  # [-] the QP keeps forces in the cone of mu * margin
CONTACT_HEIGHT = 2e-3  # [m] a foot closer to the ground than this counts as touching
MIN_NORMAL_FORCE = 3.0  # [N] a stance foot is pressed down at least this hard
MAX_FORCE_WEIGHTS = 6.0  # [-] a stance foot's normal force is at most this many m g
RELEASE_FORCE = 1.0  # [N] a lifting foot the plan loads less than this leaves the contact set
MAX_ERROR = (0.05, 0.03, 0.3, 0.5)  # (x [m], z [m], pitch [rad], joint [rad]) error saturation
SEEK_WEIGHT, SEEK_KP, SEEK_KD = (
    10.0,
    400.0,
    40.0,
)  # a planned-stance foot in the air: [-], [1/s^2], [1/s]
LANDING_HEIGHT = 0.01  # [m] below this a descending swing foot is slowed ...
LANDING_SPEED = 0.2  # [m/s] ... towards this speed ...
LANDING_GAIN = 100.0  # [1/s] ... with this gain ...
LANDING_WEIGHT = 10.0  # [-] ... and this weight
LIMIT_HORIZON = 0.05  # [s] joint limits and clearance are kept over this look-ahead
LIMIT_MARGIN = 0.05  # [rad] distance kept from the URDF joint limits
SWING_CLEARANCE = 0.005  # [m] a swing foot stays this high (or half its planned height)
RATE_MIN, RATE_MAX = 0.25, 2.0  # [-] bounds of the phase clock's rate dtau/dt


@dataclass(frozen=True)
class QpGains(Gains):
    """Gains of the whole-body QP (``controller="qp"``).

    Attributes:
        base_kp: feedback on the base (x, z, pitch) position error [1/s^2]
            (a spatial base: x's gain on x and y, z's on z, pitch's on each
            component of the rotation-vector error).
        base_kd: feedback on the base velocity error [1/s] (the same way).
        joint_kp: feedback on each hip's angle error [1/s^2].
        joint_kd: feedback on each hip's rate error [1/s].
        phase_time_constant: T_phase of the phase clock [s]; 0 tracks the
            plan at simulated time (see :class:`WholeBodyQP`).
    """

    controller = "qp"

    base_kp: tuple[float, float, float] = (100.0, 100.0, 100.0)
    base_kd: tuple[float, float, float] = (20.0, 20.0, 20.0)
    joint_kp: float = 400.0
    joint_kd: float = 40.0
    phase_time_constant: float = 0.1

    def __post_init__(self):
        self._numbers("base_kp", 3)
        self._numbers("base_kd", 3)
        for name in ("joint_kp", "joint_kd", "phase_time_constant"):
            self._number(name)


class WholeBodyQP:
    """The whole-body QP and its phase clock (see the module docstring).

    Phase: the controller tracks the reference at its own clock ``tau`` [s],
    not at simulated time. The forward position is the one coordinate the
    hips cannot drive in single stance (the robot pivots over a point foot),
    so instead of fighting it the clock follows it: ``dtau/dt = rate``,

        rate = clip(1 + e_x / (v_mean * T_phase), RATE_MIN, RATE_MAX),

    with e_x the base's progress error (see :meth:`rate`): the reference runs
    ahead when the robot is ahead, and waits when it lags. Reference
    velocities and accelerations are scaled by rate and rate^2. With
    ``T_phase = 0`` (``QpGains.phase_time_constant``) tau is time.

    Args:
        model: the controller's robot model.
        ref: the reference to track.
        gains: the :class:`QpGains`.
        friction: the plan's Coulomb mu [-] (the QP assumes it).
        terrain: the ground the feet are measured against.
    """

    def __init__(
        self, model: RobotModel, ref: Reference, gains: QpGains, friction: float, terrain: Terrain
    ):
        from pydrake.solvers import ClarabelSolver, OsqpSolver, SolverOptions

        base = model.base
        if sorted(model.unactuated) != sorted(base.rates):
            raise ParameterError(
                "the QP controller expects the base's velocities to be the unactuated ones "
                f"(base {list(base.rates)}, unactuated {list(model.unactuated)})"
            )
        self.model, self.ref, self.gains = model, ref, gains
        self.terrain = terrain
        self.n_feet = len(model.feet)
        self.mu = friction * FRICTION_MARGIN
        self.base_v = list(base.rates)
        self.like = list(base.like)  # the planar (x, z, pitch) entry each base rate takes
        self.kp = self._per_v(gains.base_kp, gains.joint_kp)
        self.kd = self._per_v(gains.base_kd, gains.joint_kd)
        # The velocity indices of each foot's leg joints.
        self.leg_v = model.leg_joints
        self.emax = self._per_v(MAX_ERROR[:3], MAX_ERROR[3])
        self.f_max = MAX_FORCE_WEIGHTS * model.robot.mass * 9.81
        self.options = SolverOptions()
        if base.planar:
            self.solver = OsqpSolver()
            for k, val in (("eps_abs", 1e-6), ("eps_rel", 1e-6), ("max_iter", 4000)):
                self.options.SetOption(self.solver.solver_id(), k, val)
        else:
            # a spatial robot's QP (18 accelerations, forces on up to 4 feet)
            # takes OSQP past its iteration limit in about a third of the 3D
            # walking trot's solves; the interior-point Clarabel solves them all
            self.solver = ClarabelSolver()
        self.rows = list(base.axes)  # world x and z (the plane of motion), or x, y, z
        self.nf = len(self.rows)  # force components per foot
        # per foot: tangential force rows; a spatial foot's pyramid inside the cone
        self.mu_t = self.mu / np.sqrt(self.nf - 1)
        self.ix = base.x
        self.programs: dict[tuple, dict] = {}
        self.stats = ControllerStats()
        self.last = {
            "u": np.zeros(model.nu),
            "f": np.zeros((self.n_feet, 3)),
            "mode": (False,) * self.n_feet,
            "rate": 1.0,
        }
        v_mean = abs(ref.speed)
        if gains.phase_time_constant > 0 and v_mean > 1e-3:
            self.phase_gain = 1.0 / (v_mean * gains.phase_time_constant)  # [1/m]
        else:
            self.phase_gain = 0.0

    def _per_v(self, base_values, joint_value: float) -> np.ndarray:
        """[nv]: the planar (x, z, pitch) ``base_values`` on the base's rates
        (by :attr:`~footfall.sim.base.Base.like`), ``joint_value`` on the joints."""
        out = np.full(self.model.nv, float(joint_value))
        out[self.base_v] = np.asarray(base_values, dtype=float)[self.like]
        return out

    # ------------------------------------------------------------- phase
    def rate(
        self, tau: float, q: np.ndarray, d: dict | None = None, mode: tuple | None = None
    ) -> float:
        """dtau/dt [-] at phase tau [s] and positions q.

        The progress error is the base's x against the reference's. With
        feet in contact (``d`` from :meth:`RobotModel.update`, ``mode`` from
        :meth:`contact_mode`) it is the base's x *relative to the stance
        feet*, against the same in the plan, so that a foot put down off its
        planned spot does not throw the clock off."""
        if self.phase_gain == 0.0:
            return 1.0
        qr = self.ref.positions(tau)
        err = q[self.ix] - qr[self.ix]
        if d is not None and mode is not None and any(mode):
            planned_x = self.ref.foot_x(tau)
            errs = [
                (q[self.ix] - d["p"][i][0]) - (qr[self.ix] - planned_x[i])
                for i in range(self.n_feet)
                if mode[i]
            ]
            err = float(np.mean(errs))
        r = 1.0 + self.phase_gain * err
        return float(np.clip(r, RATE_MIN, RATE_MAX))

    # --------------------------------------------------------------- QP
    def _program(self, mode: tuple) -> dict:
        """One program per contact mode, coefficients refreshed each solve."""
        from pydrake.solvers import MathematicalProgram

        if mode in self.programs:
            return self.programs[mode]
        nv, nu = self.model.nv, self.model.nu
        k = sum(mode)
        n = nv + self.nf * k
        nb = len(self.base_v)
        prog = MathematicalProgram()
        x = prog.NewContinuousVariables(n, "x")
        eq = prog.AddLinearEqualityConstraint(np.zeros((nb, n)), np.zeros(nb), x)
        n_in = self._cone_rows * k + nu + len(self.model.actuated) + self.n_feet
        ineq = prog.AddLinearConstraint(np.zeros((n_in, n)), -np.ones(n_in), np.ones(n_in), x)
        cost = prog.AddQuadraticCost(np.eye(n), np.zeros(n), 0.0, x, is_convex=True)
        self.programs[mode] = {"prog": prog, "x": x, "eq": eq, "ineq": ineq, "cost": cost, "n": n}
        return self.programs[mode]

    @property
    def _cone_rows(self) -> int:
        """Rows per stance foot: +-each tangential component, and the normal."""
        return 2 * (self.nf - 1) + 1

    def contact_mode(self, tau: float, d: dict) -> tuple:
        """Which feet the QP treats as in stance: touching the ground, and
        planned in stance (or late enough in the planned swing to count as
        an early touchdown), and not released in their lift-off interval."""
        planned, frac = self.ref.phase(tau)
        touching = []
        for i in range(self.n_feet):
            p = d["p"][i]
            touching.append(p[2] - self.terrain.height(p[0]) < CONTACT_HEIGHT)
        mode = [
            bool(touching[i] and (planned[i] or frac[i] >= EARLY_CONTACT))
            for i in range(self.n_feet)
        ]
        n_int = self.ref.interval(tau)
        mode = [m and not self._released(i, n_int) for i, m in enumerate(mode)]
        return tuple(mode)

    def _released(self, i: int, n: int) -> bool:
        """Foot i is in its planned lift-off interval n (stance at its start,
        swing at its end) and the plan puts (almost) no force on it there, so
        it leaves the contact set."""
        lifting = bool(self.ref.stance[i, n] and not self.ref.stance[i, n + 1])
        return lifting and self.ref.force[i, n, 2] < RELEASE_FORCE

    def solve(self, tau: float, q: np.ndarray, v: np.ndarray) -> np.ndarray:
        """Actuation [N m] at phase tau [s] and state (q, v)."""
        d = self.model.update(q, v)
        mode = self.contact_mode(tau, d)
        rate = self.rate(tau, q, d, mode)
        self.last["rate"] = rate
        active = [i for i in range(self.n_feet) if mode[i]]
        P = self._program(mode)
        Ux, u0, A_in, lb, ub, soft = self._constraints(P, tau, q, v, d, mode, active, rate)
        Q, b = self._cost(P["n"], tau, q, v, d, mode, active, rate)
        P["cost"].evaluator().UpdateCoefficients(2.0 * Q, 2.0 * b, 0.0, is_convex=True)
        return self._solve_program(P, mode, active, Ux, u0, A_in, lb, ub, soft)

    def _constraints(self, P, tau, q, v, d, mode, active, rate):
        """Set the program's rows: the base dynamics (equalities); friction
        cones and normal force bounds, effort limits, joint limits and swing
        clearance over the look-ahead (inequalities). Returns the map from
        the unknowns to the actuation (``u = Ux x + u0``), the inequality
        rows and bounds, and the rows that may be dropped."""
        model = self.model
        nv, n, rows, nf = model.nv, P["n"], self.rows, self.nf
        # x = [vdot, f_1 (x, z or x, y, z), ...]; dynamics M vdot + C - tau_g = B u + sum Jc^T f.
        A_tau = np.zeros((nv, n))  # M vdot - sum Jc^T f
        A_tau[:, :nv] = d["M"]
        for j, i in enumerate(active):
            A_tau[:, nv + nf * j : nv + nf * (j + 1)] = -d["J"][i][rows].T
        b_tau = d["C"] - d["g"]
        Ux = model.B_pinv @ A_tau
        u0 = model.B_pinv @ b_tau
        ua = model.unactuated
        P["eq"].evaluator().UpdateCoefficients(A_tau[ua], -b_tau[ua])
        k = len(active)
        nj = len(model.actuated)
        nc = self._cone_rows
        n_in = nc * k + model.nu + nj + self.n_feet
        A_in = np.zeros((n_in, n))
        lb = np.full(n_in, -np.inf)
        ub = np.full(n_in, np.inf)
        for j in range(k):
            fz = nv + nf * (j + 1) - 1
            for m in range(nf - 1):  # each tangential component ft
                ft, row = nv + nf * j + m, nc * j + 2 * m
                A_in[row, [ft, fz]] = [1.0, -self.mu_t]  # ft - mu_t fz <= 0
                A_in[row + 1, [ft, fz]] = [-1.0, -self.mu_t]  # -ft - mu_t fz <= 0
                ub[row], ub[row + 1] = 0.0, 0.0
            A_in[nc * j + nc - 1, fz] = 1.0  # f_min <= fz <= f_max
            lb[nc * j + nc - 1], ub[nc * j + nc - 1] = MIN_NORMAL_FORCE, self.f_max
        r = nc * k
        A_in[r : r + model.nu] = Ux  # effort limits
        lb[r : r + model.nu] = -model.effort - u0
        ub[r : r + model.nu] = model.effort - u0
        r += model.nu
        # Joint limits: stop within the horizon h with constant acceleration.
        h = LIMIT_HORIZON
        soft = []  # rows that may be dropped if the QP is infeasible
        for jj, iv in enumerate(model.actuated):
            iq = model.v_to_q[iv]
            A_in[r + jj, iv] = 1.0
            lo = 2.0 / h**2 * (model.q_lower[iq] + LIMIT_MARGIN - q[iq] - v[iv] * h)
            hi = 2.0 / h**2 * (model.q_upper[iq] - LIMIT_MARGIN - q[iq] - v[iv] * h)
            if lo <= hi:
                lb[r + jj], ub[r + jj] = lo, hi
                soft.append(r + jj)
        r += nj
        # Swing-foot clearance: a foot in planned swing stays above
        # min(clearance, half its planned height) over the horizon.
        planned, _ = self.ref.phase(tau)
        # the planned height now and at the end of the horizon: a foot that
        # the plan puts down within the horizon need not stay up
        planned_h = np.minimum(self.ref.foot_height(tau), self.ref.foot_height(tau + h * rate))
        n_now = self.ref.interval(tau)
        for i in range(self.n_feet):
            if mode[i] or (planned[i] and not self._released(i, n_now)):
                continue
            # a released lift-off foot may only rise (the ground cannot pull)
            zmin = 0.0 if planned[i] else min(SWING_CLEARANCE, 0.5 * planned_h[i])
            z = d["p"][i][2] - self.terrain.height(d["p"][i][0])
            if not np.isfinite(z):
                continue
            A_in[r + i, :nv] = d["J"][i][2]
            lb[r + i] = 2.0 / h**2 * (zmin - z - d["vfoot"][i][2] * h) - d["Jdv"][i][2]
            soft.append(r + i)
        P["ineq"].evaluator().UpdateCoefficients(A_in, lb, ub)
        return Ux, u0, A_in, lb, ub, soft

    def _cost(self, n, tau, q, v, d, mode, active, rate):
        """The QP's cost ``x^T Q x + 2 b^T x`` (up to a constant): the
        acceleration tracking, the stance feet's acceleration and planned
        forces, and the soft tasks of the feet off the ground."""
        nv, rows, nf = self.model.nv, self.rows, self.nf
        qr, vr, ar = self.ref.state(tau)
        vr, ar = vr * rate, ar * rate**2
        err = np.clip(self.model.position_error(qr, q), -self.emax, self.emax)
        a_des = ar + self.kp * err + self.kd * (vr - v)
        f_plan = self.ref.forces(tau)
        k = len(active)
        wa = np.full(nv, STANCE_JOINT_WEIGHT)
        w_base = BASE_WEIGHT if k >= 2 else SINGLE_SUPPORT_WEIGHT if k == 1 else FLIGHT_BASE_WEIGHT
        wa[self.base_v] = np.broadcast_to(np.asarray(w_base, dtype=float), (3,))[self.like]
        for i in range(self.n_feet):
            wa[self.leg_v[i]] = STANCE_JOINT_WEIGHT if mode[i] else SWING_JOINT_WEIGHT
        Q = np.zeros((n, n))
        b = np.zeros(n)
        Q[:nv, :nv] += np.diag(wa)
        b[:nv] += -wa * a_des
        for j, i in enumerate(active):
            J = d["J"][i][rows]
            target = -d["Jdv"][i][rows] - CONTACT_DAMPING * d["vfoot"][i][rows]
            Q[:nv, :nv] += CONTACT_WEIGHT * J.T @ J
            b[:nv] += -CONTACT_WEIGHT * J.T @ target
            sl = slice(nv + nf * j, nv + nf * (j + 1))
            Q[sl, sl] += FORCE_WEIGHT * np.eye(nf)
            b[sl] += -FORCE_WEIGHT * f_plan[i][rows]
        # Feet off the ground: one planned in stance is driven down to it;
        # one coming down fast near it is slowed to the landing speed (a
        # plan's swing foot may hit the ground at ~1 m/s, an impact that
        # pitches the body). Both are soft tasks on the vertical acceleration.
        planned, _ = self.ref.phase(tau)
        n_int = self.ref.interval(tau)
        for i in range(self.n_feet):
            if mode[i] or self._released(i, n_int):
                continue
            z = d["p"][i][2] - self.terrain.height(d["p"][i][0])
            if not np.isfinite(z):
                continue
            zd = d["vfoot"][i][2]
            Jz = d["J"][i][2]
            if planned[i]:
                zdd = -SEEK_KP * z - SEEK_KD * zd
                if z < LANDING_HEIGHT:
                    zdd = max(zdd, LANDING_GAIN * (-LANDING_SPEED - zd))
                w = SEEK_WEIGHT
            elif z < LANDING_HEIGHT and zd < -LANDING_SPEED:
                zdd, w = LANDING_GAIN * (-LANDING_SPEED - zd), LANDING_WEIGHT
            else:
                continue
            Q[:nv, :nv] += w * np.outer(Jz, Jz)
            b[:nv] += -w * Jz * (zdd - d["Jdv"][i][2])
        Q += 1e-8 * np.eye(n)
        return Q, b

    def _solve_program(self, P, mode, active, Ux, u0, A_in, lb, ub, soft) -> np.ndarray:
        """Solve (again without the soft rows if infeasible); the actuation
        [N m] clipped to the effort limits, or the last one if it fails."""
        model, nv, rows, nf = self.model, self.model.nv, self.rows, self.nf
        t0 = time.perf_counter()
        result = self.solver.Solve(P["prog"], None, self.options)
        st = self.stats
        st.count(mode, time.perf_counter() - t0)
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
                f[i, rows] = xs[nv + nf * j : nv + nf * (j + 1)]
            self.last["f"] = f
        self.last["u"] = u
        self.last["mode"] = mode
        return u


def make_qp_controller(
    model: RobotModel,
    ref: Reference,
    gains: QpGains,
    friction: float,
    terrain: Terrain,
    control_period: float,
):
    """A Drake LeafSystem around :class:`WholeBodyQP` (see
    :func:`~footfall.sim.controller.controller_system`); ``friction`` is the
    plan's mu [-], ``control_period`` the QP's update period [s]."""
    qp = WholeBodyQP(model, ref, gains, friction, terrain)
    return controller_system(qp, model, ref.t[0], control_period)
