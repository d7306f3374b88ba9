"""Where the crossing MIQP's time goes: finding the optimum, or proving it.

Solves one crossing with SCIP to optimality from footfall's warm start, then
again from that optimum to a 1% gap and to optimality. If the second solve is
not much faster than the first, the incumbent was never what held the gap
open: the bound is. Prints times, nodes, root bounds and both schedules
(segment index per knot, "." in swing). Usage:

    python lab/miqp_proof.py gap [--robot sagittal_littledog] [--knots 20] [--time-limit 900]
"""

from __future__ import annotations

import argparse

import numpy as np

from footfall import miqp
from footfall.miqp.heuristics import warm_start
from footfall.miqp.solvers import solve


def schedule(cr, x) -> np.ndarray:
    zc = cr.prog.get("zc", x)
    return np.where(zc.max(1) > 0.5, zc.argmax(1), -1)


def show(rows) -> str:
    return " / ".join("".join("." if s < 0 else str(s) for s in row) for row in rows)


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("terrain")
    ap.add_argument("--robot", default="planar_littledog")
    ap.add_argument("--knots", type=int, default=20)
    ap.add_argument("--time-limit", type=float, default=900.0)
    args = ap.parse_args()
    cr = miqp.build_crossing(args.terrain, knots=args.knots, robot=args.robot)
    start = warm_start(cr)

    if start is None:
        raise SystemExit("the warm start found no crossing: nothing to start SCIP from")
    sol = solve(cr.prog, solver="scip", time_limit=args.time_limit, gap=1e-4, warm_start=start.x)
    r = sol.report
    print(
        f"{args.terrain} {args.robot} N={args.knots}: warm start {start.cost:.4f}; "
        f"from it: {r.status}, {r.primal_bound:.4f} (root bound {r.root_dual_bound:.4f}), "
        f"{r.solve_time:.1f} s, {r.nodes} nodes"
    )
    print("  schedules, warm start:", show(start.schedule), " best:", show(schedule(cr, sol.x)))
    for gap in (0.01, 1e-4):
        r2 = solve(
            cr.prog, solver="scip", time_limit=args.time_limit, gap=gap, warm_start=sol.x
        ).report
        print(
            f"  from the best, gap {gap:g}: {r2.status}, gap {r2.gap:.2%}, "
            f"{r2.solve_time:.1f} s, {r2.nodes} nodes"
        )


if __name__ == "__main__":
    main()
