"""Probe: how often a simulated gait stays up under small random pushes (issue 17).

One 10-stride run is one sample: the knee robot's runs under the re-planner
flip between up and down on changes of a few mm (notebook). This simulates a
plan TRIALS times, each with a forward or backward push of a random impulse
in [-A, A] N s at a random time in the first stride (seeded), two runs at a
time, and counts the runs that stay up.

    python lab/survival.py PLAN.json [--trials 10] [--amplitude 0.05] [--seed 0]
        [--contact point] [--strides 10] [--controller mpc] [--foot-modulus PA]
"""

from __future__ import annotations

import argparse
import sys
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "src"))  # footfall from this checkout

import footfall.sim as fs
from footfall.plan import Plan


def trial(
    plan_path: str,
    contact: str,
    strides: int,
    controller: str,
    modulus: float | None,
    t: float,
    impulse: float,
):
    """One pushed run: whether it fell, when, its speed ratio and landings
    (`modulus`: the feet's hydroelastic modulus [Pa], None for footfall's)."""
    if modulus is not None:
        import footfall.sim.plant as plant

        plant.FOOT_HYDROELASTIC_MODULUS = modulus
    r = fs.simulate(
        Plan.load(plan_path),
        strides=strides,
        contact=contact,
        controller=controller,
        push=(t, impulse),
    )
    m = r.metrics
    worst = m.touchdowns["worst_error"]
    return {
        "t": round(t, 4),
        "impulse": round(impulse, 4),
        "fell": m.fell,
        "fall_time": m.fall_time,
        "speed": round(m.speed_ratio, 3),
        "landed": m.touchdowns["landed"],
        "planned": m.touchdowns["planned"],
        "worst_mm": None if worst is None else round(1e3 * worst["error"], 1),
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("plan")
    ap.add_argument("--trials", type=int, default=10)
    ap.add_argument("--amplitude", type=float, default=0.05, help="largest |impulse| [N s]")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--contact", default="point")
    ap.add_argument("--strides", type=int, default=10)
    ap.add_argument("--controller", default="mpc")
    ap.add_argument(
        "--foot-modulus", type=float, default=None, help="the feet's hydroelastic modulus [Pa]"
    )
    args = ap.parse_args()
    period = float(Plan.load(args.plan).duration)
    rng = np.random.default_rng(args.seed)
    draws = [
        (rng.uniform(0.02, period), rng.uniform(-args.amplitude, args.amplitude))
        for _ in range(args.trials)
    ]
    with ProcessPoolExecutor(2) as pool:
        futures = [
            pool.submit(
                trial, args.plan, args.contact, args.strides, args.controller, args.foot_modulus, *d
            )
            for d in draws
        ]
        rows = [f.result() for f in futures]
    for r in rows:
        print(r)
    up = [r for r in rows if not r["fell"]]
    worst = [abs(r["worst_mm"]) for r in up if r["worst_mm"] is not None]
    print(
        f"{args.plan} {args.contact} {args.controller} modulus {args.foot_modulus}: "
        f"up in {len(up)} of {len(rows)}; "
        f"median worst landing of those up {np.median(worst) if worst else float('nan'):.1f} mm"
    )


if __name__ == "__main__":
    main()
