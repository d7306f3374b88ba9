"""Real-time factor of the Drake simulation.

Prints, per plan, controller and contact model, the real-time factor
(simulated time / wall time of the stepping loop, best of several runs),
the wall time per simulated second, and what the run did. Plans: a synthetic
standing plan and sway (both feet down, so every run covers the same
simulated time), a 0.1 m/s walk planned for rigid contact (force_gating
"both"; the LQR walks it), and the planner's walk and run (these fall early,
so their numbers cover only the time until the fall). The LQR's gain tables
are built once per plan (printed separately) and cached.

    python benchmarks/bench_sim.py [--runs 3] [--seconds 2] [--no-gaits]
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

import footfall.sim as fs
from footfall.sim.reference import standing_plan

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))


def sway_plan():
    from test_sim import double_support_plan  # the fixture builder of the tests

    return double_support_plan(lambda s: 0.02 * np.sin(2 * np.pi * s), 1.0, periodic=True)


def measure(plan, runs: int, **options) -> dict:
    if options.get("controller") == "lqr":  # build (and cache) the gain tables first
        t0 = time.perf_counter()
        r = fs.simulate(plan, **dict(options, strides=1))
        build = r.metrics.controller_stats.get("table_build_time", float("nan"))
        print(f"  (LQR tables: {build:.2f} s to build, {time.perf_counter() - t0:.2f} s incl. run)")
    best = None
    for _ in range(runs):
        r = fs.simulate(plan, **options)
        if best is None or r.metrics.real_time_factor > best.metrics.real_time_factor:
            best = r
    m = best.metrics
    return {
        "rtf": m.real_time_factor,
        "sim": m.sim_time,
        "wall_per_s": m.wall_time / max(m.sim_time, 1e-9),
        "outcome": "fell" if m.fell else "up",
        "ran": m.contact_model_ran,
        "solve_ms": 1000 * m.controller_stats.get("mean_solve_time", float("nan"))
        if m.controller_stats
        else float("nan"),
    }


def main() -> None:
    ap = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    ap.add_argument("--runs", type=int, default=3, help="runs per configuration (best is kept)")
    ap.add_argument(
        "--seconds", type=float, default=2.0, help="simulated time of the synthetic plans [s]"
    )
    ap.add_argument("--no-gaits", action="store_true", help="skip the planner's gaits")
    args = ap.parse_args()
    strides = max(1, int(round(args.seconds)))
    plans = [("stand", standing_plan(duration=1.0)), ("sway", sway_plan())]
    if not args.no_gaits:
        from test_sim import rigid_contact_walk

        import footfall

        t0 = time.perf_counter()
        plans.append(("ds-walk", rigid_contact_walk(0.1, 0.05)))
        print(f"(planned ds-walk in {time.perf_counter() - t0:.1f} s)", flush=True)

        for g in ("walk", "run", "amble", "shuffle"):
            t0 = time.perf_counter()
            plans.append((g, footfall.plan(g)))
            print(f"(planned {g} in {time.perf_counter() - t0:.1f} s)", flush=True)
    print(
        f"{'plan':<8} {'controller':<10} {'contact':<13} {'RTF':>6} {'wall/sim':>9} {'sim [s]':>8} "
        f"{'solve [ms]':>10} {'outcome':>8} {'ran':>13}"
    )
    for name, plan in plans:
        for controller in ("lqr", "pd"):
            for contact in ("point", "hydroelastic"):
                m = measure(
                    plan,
                    args.runs,
                    strides=strides if name in ("stand", "sway") else 5,
                    controller=controller,
                    contact=contact,
                )
                print(
                    f"{name:<8} {controller:<10} {contact:<13} {m['rtf']:>6.2f} "
                    f"{m['wall_per_s']:>9.2f} "
                    f"{m['sim']:>8.2f} {m['solve_ms']:>10.3f} {m['outcome']:>8} {m['ran']:>13}",
                    flush=True,
                )
    import tempfile

    from footfall.viz import save_sim_animation

    t0 = time.perf_counter()
    r = fs.simulate(plans[0][1], strides=strides)
    t1 = time.perf_counter()
    with tempfile.TemporaryDirectory() as tmp:
        save_sim_animation(r, Path(tmp) / "sim.html")
    print(
        f"animation of {r.metrics.sim_time:.1f} s: {time.perf_counter() - t1:.2f} s to write "
        f"(simulation {t1 - t0:.2f} s)"
    )


if __name__ == "__main__":
    main()
