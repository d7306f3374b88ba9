"""Probe: re-plans that may change their first time steps (issue 17).

The re-planner (``controller="mpc"``) keeps the plan's time steps, and the
knee run's re-plans after its front landing are infeasible within the 5 N m
torques (notebook, 2026-12-21, sixth session). Here each re-plan's first
``--free`` intervals may take between (1 - s) and (1 + s) of the plan's time
step (``--scale s``), and the simulation follows the re-plan's own clock: the
next re-plan is due when the re-plan followed reaches its next start knot,
and cycles are counted by knot, not by time.

    python lab/replan_free_timing.py PLAN.json [--strides 10] [--contact point]
        [--free 3] [--scale 0.3] [--on-failure] [--consistent]

PLAN.json: an NLP plan with trapezoidal integration, e.g.
``footfall plan run --robot sagittal_littledog --integration trapezoidal``.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "src"))  # footfall from this checkout

import footfall.sim as fs
import footfall.sim.mpc as mpc
import footfall.sim.run as run
from footfall.nlp import problem as nlp_problem
from footfall.plan import Plan

CURRENT = {}  # the knot the re-plan being solved starts from


def free_timing(free: int, scale: float, on_failure: bool, offsets=None) -> None:
    """Let the first `free` time steps of every re-plan's solve move by
    `scale` (with `on_failure`, only in a second solve after the fixed-timing
    one fails). With `offsets` (the plan's COM-velocity rows per knot), the
    sixth session's consistent re-plan: its COM velocity row at the plan's
    own offset, a free end, and a landing at knot 1 not asked to be at rest."""
    solve = nlp_problem.GaitProblem.solve

    def loosen(p, guess):
        V = p.vars
        h = np.asarray(guess)[V.h[:free]]
        p.lbx[V.h[:free]] = (1.0 - scale) * h
        p.ubx[V.h[:free]] = (1.0 + scale) * h

    def replan_solve(self, *a, guess=None, **kw):
        if offsets is not None:
            V, N = self.vars, self.N
            idx = self.segment_rows("com_velocity")[0]
            self.lbg[idx] = self.ubg[idx] = offsets[CURRENT["k"]]
            for name in ("q", "v"):
                var = getattr(V, name)
                self.lbx[var[N - 1]], self.ubx[var[N - 1]] = (
                    self.lbx[var[N - 2]],
                    self.ubx[var[N - 2]],
                )
            for seg in ("corners", "legs_apart", "above_ground"):
                rows = self.segment_rows(seg)
                if rows.size:
                    self.lbg[rows[N - 1]], self.ubg[rows[N - 1]] = (
                        self.lbg[rows[N - 2]],
                        self.ubg[rows[N - 2]],
                    )
            self.free_rows("foot_velocity", [1])
        if free > 0 and not on_failure:
            loosen(self, guess)
        res = solve(self, *a, guess=guess, **kw)
        if free > 0 and on_failure and not res.success:
            loosen(self, guess)
            res = solve(self, *a, guess=guess, **kw)
        return res

    nlp_problem.GaitProblem.solve = replan_solve


def plan_offsets(rp) -> np.ndarray:
    """[N, d] the plan's own COM-velocity rows at its knots."""
    from footfall.nlp.refine import problem_from_plan

    nominal = problem_from_plan(rp.plan, options=rp.options)
    x = nominal.variable_vector(rp.values)
    g = np.asarray(nominal.structure.g_fun(x, nominal.p)).ravel()
    return g[nominal.segment_rows("com_velocity")]


class ClockStepper(mpc.Stepper):
    """The stepper, with the next re-plan due on the followed re-plan's clock."""

    def advance(self, simulator, plant, instance, t_end: float, stopped) -> None:
        rp = self.replanner
        M, T = rp.N - 1, rp.plan.duration
        h_plan = np.diff(np.asarray(rp.plan.t, dtype=float))
        context = simulator.get_mutable_context()
        pctx = plant.GetMyMutableContextFromRoot(context)
        k, lap, t_knot = 0, 0, 0.0
        steps, pos = None, 0  # the followed re-plan's time steps, and knots run of them
        self.log = []
        while context.get_time() < t_end - 1e-9 and not stopped():
            j = rp.next_knot(k)
            if j is None:
                simulator.AdvanceTo(t_end)
                return
            if steps is not None and pos + j <= len(steps):
                dt = float(steps[pos : pos + j].sum())
                pos += j
            else:
                dt = float(sum(h_plan[(k + n) % M] for n in range(j)))
                steps = None
            t_knot += dt
            simulator.AdvanceTo(min(t_knot, t_end))
            if stopped() or context.get_time() >= t_end - 1e-9:
                return
            q = plant.GetPositions(pctx, instance)
            v = plant.GetVelocities(pctx, instance)
            feet = self.model.update(q, v)["p"]
            touching = [p[2] - self.terrain.height(p[0]) < mpc.TOUCH_HEIGHT for p in feet]
            lap += (k + j) // M
            k = (k + j) % M
            new = rp.replan(k, q, v, touching, lap * rp.gait.stride)
            if new is not None:
                self.following.set(new, t_knot)
                steps, pos = np.diff(np.asarray(new.t, dtype=float)), 0
                self.log.append((t_knot, k, steps[:3] / h_plan[[(k + n) % M for n in range(3)]]))
            else:
                self.log.append((t_knot, k, None))
                if steps is None or self.following.end() < t_knot + float(h_plan[k]) + 1e-9:
                    # back to the plan itself, at this knot's phase
                    t0 = t_knot - lap * T - float(rp.plan.t[k])
                    self.following.set(rp.plan, t0, self.strides)
                    steps = None


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("plan")
    ap.add_argument("--strides", type=int, default=10)
    ap.add_argument("--contact", default="point")
    ap.add_argument("--free", type=int, default=3)
    ap.add_argument("--scale", type=float, default=0.3)
    ap.add_argument("--on-failure", action="store_true", help="free timing after a failure only")
    ap.add_argument("--consistent", action="store_true", help="the sixth session's re-plan")
    args = ap.parse_args()
    made = []
    replan = mpc.Replanner.replan

    def noted(self, k, *a, **kw):
        CURRENT["k"] = k
        return replan(self, k, *a, **kw)

    mpc.Replanner.replan = noted

    def stepper(rp, *a, **kw):
        offsets = None
        if args.consistent:
            from dataclasses import replace

            from footfall.nlp.costs import SHAPED_WEIGHTS

            offsets = plan_offsets(rp)
            rp.options = replace(rp.options, weights={k: 0.0 for k in SHAPED_WEIGHTS})
        free_timing(args.free, args.scale, args.on_failure, offsets)
        s = ClockStepper(rp, *a, **kw)
        made.append(s)
        return s

    run.Stepper = stepper
    plan = Plan.load(args.plan)
    res = fs.simulate(plan, strides=args.strides, contact=args.contact, controller="mpc")
    print(res.summary())
    if made:
        scales = [s for _, _, s in made[0].log if s is not None]
        if scales:
            a = np.array(scales)
            print(f"re-plans' first time steps / the plan's: {a.min():.2f}-{a.max():.2f}")
        print("re-plans that failed:", sum(1 for _, _, s in made[0].log if s is None))


if __name__ == "__main__":
    main()
