"""Probe: does a re-plan from the plan's own state give the plan back?
(notebook, 2026-12-21, sixth session)

For each knot the re-planner (``controller="mpc"``) starts from, it re-plans
from the plan's own q and v there, with the plan's contacts, and prints the
IPOPT iterations, the re-plan's cost against that of its guess (the plan),
how far the result moved from the plan (max |dq| [m or rad]) and which rows
the guess already violates (segment: worst value, knots or intervals).

    python lab/replan_fixpoint.py [--gait run] [--tracking-only]

--tracking-only sets every weight of the gait's cost to 0, so that the cost
is the re-planner's tracking term alone and the plan costs 0.
"""

from __future__ import annotations

import argparse
import sys
from dataclasses import replace
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "src"))  # footfall from this checkout

import footfall.sim.mpc as mpc
from footfall.gaits import get_gait
from footfall.nlp import GaitProblem
from footfall.nlp import problem as nlp_problem
from footfall.nlp.costs import SHAPED_WEIGHTS
from footfall.nlp.options import NlpOptions
from footfall.robot import get_robot


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--gait", default="run")
    ap.add_argument("--robot", default="sagittal_littledog")
    ap.add_argument("--tracking-only", action="store_true")
    args = ap.parse_args()

    gait = get_gait(args.gait)
    options = replace(NlpOptions.for_gait(gait, get_robot(args.robot)), integration="trapezoidal")
    plan = GaitProblem(gait, robot=args.robot, options=options).solve(compiled=True).to_plan()
    rp = mpc.Replanner(plan, mpc.MpcGains())
    if args.tracking_only:
        rp.options = replace(rp.options, weights={k: 0.0 for k in SHAPED_WEIGHTS})

    seen = {}
    solve = nlp_problem.GaitProblem.solve

    def recorded(self, *a, guess=None, **kw):
        out = solve(self, *a, guess=guess, **kw)
        seen.update(problem=self, guess=guess, result=out)
        return out

    nlp_problem.GaitProblem.solve = recorded
    S, V = rp.gait.schedule, rp.values
    for k in rp.knots:
        rp.replan(k, V["q"][k].copy(), V["v"][k].copy(), list(S[:, k]), 0.0)
        p, x0, out = seen["problem"], seen["guess"], seen["result"]
        g = np.asarray(p.structure.g_fun(x0, p.p)).ravel()
        over = np.maximum(p.lbg - g, 0) + np.maximum(g - p.ubg, 0)
        bad = {}
        for segment, idx in p._segments.items():
            o = over[idx]
            if o.size and o.max() > 1e-7:
                where = np.nonzero(o.reshape(len(o), -1).max(axis=1) > 1e-7)[0]
                bad[segment] = (round(float(o.max()), 4), where.tolist()[:6])
        dq = np.abs(p.values(out.x)["q"] - p.values(x0)["q"]).max()
        print(
            f"knot {k:2d}: {out.report.iterations:3d} iterations, "
            f"{'converged' if out.success else 'FAILED   '}, cost {out.report.cost:9.3f} "
            f"(the plan {p.cost(x0):9.3f}), max |dq| {dq:.4f}, the plan violates {bad}",
            flush=True,
        )


if __name__ == "__main__":
    main()
