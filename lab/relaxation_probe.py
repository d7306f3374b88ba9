"""Where the crossing MIQP's continuous relaxation loses its bound.

Solves the relaxation (binaries in [0, 1], each effort perspective as a
rotated cone) with Clarabel and prints its cost by family and, per interval,
the feet's contact fractions, next to the incumbent of the warm start
(footfall.miqp.heuristics). Usage:

    python lab/relaxation_probe.py gap [--robot sagittal_littledog] [--knots 20]
"""

from __future__ import annotations

import argparse

import numpy as np
from pydrake.solvers import ClarabelSolver, MathematicalProgram

from footfall import miqp
from footfall.miqp.heuristics import warm_start
from footfall.miqp.schedule_qp import ScheduleQP


def relaxation(cr):
    prog = cr.prog
    qp = ScheduleQP(cr)
    mp = MathematicalProgram()
    x = mp.NewContinuousVariables(prog.num_vars, "x")
    mp.AddBoundingBoxConstraint(qp.lb, qp.ub, x)
    mp.AddLinearConstraint(qp.A, qp.lo, qp.hi, x)
    # squares only; the perspectives get their own cones
    n_sq = len(prog.squares)
    Q = np.zeros((prog.num_vars, prog.num_vars))
    q = np.zeros(prog.num_vars)
    c0 = prog.linear_cost.const
    for k, coef in prog.linear_cost.terms.items():
        q[k] += coef
    for e, w, _ in prog.squares[:n_sq]:
        a = np.zeros(prog.num_vars)
        for k, coef in e.terms.items():
            a[k] = coef
        Q += 2 * w * np.outer(a, a)
        q += 2 * w * e.const * a
        c0 += w * e.const**2
    mp.AddQuadraticCost(Q, q, c0, x, is_convex=True)
    for p in prog.perspectives:
        # t * on >= sum e^2: z = (t, on, e...) in the rotated cone
        rows = [{p.t: 1.0}, dict(p.on.terms)] + [dict(e.terms) for e in p.exprs]
        consts = [0.0, p.on.const] + [e.const for e in p.exprs]
        A = np.zeros((len(rows), prog.num_vars))
        for r, terms in enumerate(rows):
            for k, coef in terms.items():
                A[r, k] = coef
        mp.AddRotatedLorentzConeConstraint(A, np.array(consts), x)
        a = np.zeros(prog.num_vars)
        a[p.t] = p.weight
        mp.AddLinearCost(a, 0.0, x)
    res = ClarabelSolver().Solve(mp)
    assert res.is_success(), res.get_solution_result()
    return res.GetSolution(x), res.get_optimal_cost()


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("terrain")
    ap.add_argument("--robot", default="planar_littledog")
    ap.add_argument("--knots", type=int, default=20)
    args = ap.parse_args()
    cr = miqp.build_crossing(args.terrain, knots=args.knots, robot=args.robot)
    x, bound = relaxation(cr)
    start = warm_start(cr)
    xi = ScheduleQP(cr).solve(start.schedule).x
    print(f"relaxation {bound:.4f}  incumbent {start.cost:.4f}  gap {start.cost / bound - 1:.1%}")
    terms_r, terms_i = cr.prog.cost_terms(x), cr.prog.cost_terms(xi)
    for k in sorted(terms_i):
        print(f"  {k:24s} relaxed {terms_r.get(k, 0):7.4f}  incumbent {terms_i[k]:7.4f}")
    c = np.array([[cr.v["contact"][i, n].value(x) for n in range(args.knots)] for i in range(2)])
    print("contact fractions (relaxation), per knot:")
    for i, f in enumerate(cr.feet):
        print(f"  {f:6s}", " ".join(f"{v:4.2f}" for v in c[i]))
    print("  sum   ", " ".join(f"{v:4.2f}" for v in c.sum(0)))
    swings = int((start.schedule < 0).sum())
    print("swing knots: relaxed", round(float((1 - c).sum()), 2), "incumbent", swings)


if __name__ == "__main__":
    main()
