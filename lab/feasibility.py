"""Can rigid contact deliver a plan's motion at all? The lift-off deficit.

A study, not a product path (formerly ``footfall.sim.feasibility``); its
test is ``lab/tests/test_feasibility.py``.

The NLP's eq. (8) (``force_gating="start"``) lets the ground push on a foot
over the interval in which it lifts off. With rigid contact a rising foot
carries no force. This module asks, for every interval of a plan, the
question any controller would face: with the feet that really stay on the
ground over the interval (stance at both of its knots) as the only contacts,
hip torques within the URDF effort limit and contact forces in the friction
cone (fz >= 0), how close can the robot come to the plan's motion? It finds,
every ``dt`` along the reference ("euler" reading), the actuation u and forces
f that minimise the generalised force left over,

    r = M(q) vdot + C(q, v) - tau_g(q) - B u - sum_i J_i(q)^T f_i,

and integrates the base part of r (world x and z [N], pitch [N m]) over each
interval: the impulse that would have to come from outside. A plan that rigid
contact can deliver has a deficit at the level of its own dynamics residual
(a few hundredths of a N s per interval); the shipped walk and run do not.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from footfall.plan import Plan


@dataclass
class IntervalDeficit:
    """The rigid-contact deficit of one interval.

    Attributes:
        interval: n (knots n to n+1).
        lifting: names of the feet that lift off over it.
        contacts: names of the feet that stay down over it.
        impulse: deficit impulse (x [N s], z [N s], pitch [N m s]).
        planned_lift_impulse: the plan's impulse on the lifting feet over the
            interval (x, z) [N s] (what eq. (8) let the ground give them).
    """

    interval: int
    lifting: list
    contacts: list
    impulse: np.ndarray
    planned_lift_impulse: np.ndarray

    @property
    def size(self) -> float:
        """|(x, z) deficit impulse| [N s]."""
        return float(np.hypot(self.impulse[0], self.impulse[1]))


def rigid_contact_deficit(plan: Plan, dt: float = 2e-3) -> list[IntervalDeficit]:
    """Per interval of one cycle, the impulse rigid contact cannot deliver
    (see the module docstring); dt [s] is the sampling step."""
    from pydrake.solvers import MathematicalProgram, OsqpSolver, SolverOptions

    from footfall.robot import get_robot
    from footfall.sim.model import RobotModel
    from footfall.sim.reference import make_reference

    robot = get_robot(plan.robot)
    model = RobotModel(robot)
    ref = make_reference(plan, 1)
    names = [f.name for f in plan.feet]
    st = ref.stance
    mu = plan.friction
    nu = model.nu
    rows = [0, 2]
    solver = OsqpSolver()
    options = SolverOptions()
    for key, val in (("polishing", 0), ("verbose", 0), ("eps_abs", 1e-7), ("eps_rel", 1e-7)):
        options.SetOption(solver.solver_id(), key, val)
    out = []
    for n in range(plan.knots - 1):
        pinned = [i for i in range(len(names)) if st[i, n] and st[i, n + 1]]
        lifting = [i for i in range(len(names)) if st[i, n] and not st[i, n + 1]]
        t0, t1 = float(ref.t[n]), float(ref.t[n + 1])
        m = max(2, int(np.ceil((t1 - t0) / dt)))
        ts = t0 + (np.arange(m) + 0.5) * (t1 - t0) / m
        imp = np.zeros(3)
        for t in ts:
            q, v, a = ref.state(float(t))
            d = model.update(q, v)
            k = len(pinned)
            prog = MathematicalProgram()
            u = prog.NewContinuousVariables(nu, "u")
            f = prog.NewContinuousVariables(2 * k, "f")
            lhs = d["M"] @ a + d["C"] - d["g"]
            A = np.hstack([model.B] + [d["J"][i][rows].T for i in pinned])  # [nv, nu + 2k]
            x = np.concatenate([u, f])
            # min |A x - lhs|^2 (+ a tiny pull to zero for uniqueness)
            prog.AddQuadraticCost(
                2.0 * A.T @ A + 1e-9 * np.eye(nu + 2 * k), -2.0 * A.T @ lhs, x, is_convex=True
            )
            prog.AddBoundingBoxConstraint(-model.effort, model.effort, u)
            for j in range(k):
                fx, fz = f[2 * j], f[2 * j + 1]
                prog.AddLinearConstraint(fx - mu * fz <= 0)
                prog.AddLinearConstraint(-fx - mu * fz <= 0)
                prog.AddLinearConstraint(fz >= 0)
            res = solver.Solve(prog, None, options)
            xs = res.GetSolution(x) if res.is_success() else np.zeros(nu + 2 * k)
            r = lhs - A @ xs
            imp += r[model.unactuated] * (t1 - t0) / m
        f_lift = np.zeros(2)
        for i in lifting:
            f_lift += ref.force[i, n, rows] * (t1 - t0)
        out.append(
            IntervalDeficit(
                interval=n,
                lifting=[names[i] for i in lifting],
                contacts=[names[i] for i in pinned],
                impulse=imp,
                planned_lift_impulse=f_lift,
            )
        )
    return out


def deficit_summary(plan: Plan, dt: float = 2e-3) -> dict:
    """Totals over one cycle [N s]: ``liftoff`` (sum of the lift-off
    intervals' |(x, z)| deficit), ``other`` (the other intervals'),
    ``worst`` (the largest interval's, and ``worst_interval`` its index),
    ``momentum`` (m times the plan's peak |COM velocity|, for scale), and
    the per-interval ``intervals``."""
    rows = rigid_contact_deficit(plan, dt)
    lift = sum(r.size for r in rows if r.lifting)
    other = sum(r.size for r in rows if not r.lifting)
    worst = max(rows, key=lambda r: r.size)
    peak_v = float(np.max(np.linalg.norm(plan.com_velocity[:, [0, 2]], axis=1)))
    return {
        "liftoff": float(lift),
        "other": float(other),
        "worst": float(worst.size),
        "worst_interval": int(worst.interval),
        "momentum": float(plan.mass * peak_v),
        "intervals": rows,
    }
