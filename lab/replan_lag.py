"""Probe: where a re-planned gait's lag comes from (notebook, 2026-12-21, fifth session).

Runs ``footfall.sim.simulate(plan, controller="mpc")`` with every re-plan
logged, and prints per re-plan: how far the measured base x is off the plan
in time [mm] and its forward-velocity error [m/s]; what the re-plan intends
(its x at the next knot and at its last knot, against the plan's) [mm]; and
how far the robot then was from where the previous re-plan put it at its
next knot (execution) [mm; meaningful where the two re-plans are one knot
apart, not across the knots where contacts change and nothing re-plans].

    python lab/replan_lag.py PLAN.json [--strides 2] [--contact point]

PLAN.json: an NLP plan with trapezoidal integration, e.g.
``footfall plan walk --robot sagittal_littledog --integration trapezoidal``.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "src"))  # footfall from this checkout

import footfall.sim as fs
import footfall.sim.mpc as mpc
from footfall.plan import Plan


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("plan")
    ap.add_argument("--strides", type=int, default=2)
    ap.add_argument("--contact", default="point")
    args = ap.parse_args()

    log = []
    replan = mpc.Replanner.replan

    def logged(self, k, q, v, touching, lap_x):
        track = self._window(k, lap_x)
        new = replan(self, k, q, v, touching, lap_x)
        ix = self.ix
        row = {
            "k": k,
            "err": q[ix] - track["q"][0, ix],
            "verr": v[ix] - track["v"][0, ix],
            "next_ref": track["q"][1, ix],
            "end_ref": track["q"][-1, ix],
            "x": q[ix],
        }
        if new is not None:
            row["next"], row["end"] = new.q[1][ix], new.q[-1][ix]
        log.append(row)
        return new

    mpc.Replanner.replan = logged
    result = fs.simulate(
        Plan.load(args.plan), controller="mpc", strides=args.strides, contact=args.contact
    )
    m = result.metrics
    print(f"fell at {m.fall_time:.3f} s: {m.fall_reason}" if m.fell else "stayed up", end=", ")
    print(f"speed ratio {m.speed_ratio:.3f}")
    print(" knot  x off [mm]  vx off [m/s]  intends: next, end [mm]  execution [mm]")
    previous = None
    for r in log:
        intent = (
            f"{1e3 * (r['next'] - r['next_ref']):+7.1f} {1e3 * (r['end'] - r['end_ref']):+7.1f}"
            if "next" in r
            else "   failed      "
        )
        executed = (
            f"{1e3 * (r['x'] - previous['next']):+7.1f}"
            if previous is not None and "next" in previous
            else ""
        )
        print(f"{r['k']:5d} {1e3 * r['err']:+10.1f} {r['verr']:+12.3f}   {intent}      {executed}")
        previous = r


if __name__ == "__main__":
    main()
