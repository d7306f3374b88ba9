"""Speed of the fixed-mode NLP: build and solve times per gait and solver.

For every gait it prints, median over --runs solves from the default guess:
the build time of the problem (cold: its structure built in this process;
cached: built before), the solve time, iterations, cost and convergence, for

* ``ipopt``  CasADi's IPOPT with exact Hessians (the default solver),
* ``ipopt-c`` the same, with the NLP's functions as compiled C (``compiled=True``;
  only where a C compiler is found), and the time to build or load them,
* ``snopt``  Drake's SNOPT on the same formulation, measured in the same run:
  the baseline of the ratio.

(The formulation footfall shipped before its CasADi NLP, Drake symbolic rows
solved by SNOPT, was measured against this one on 2026-12-20 and then
removed; the numbers are in the README and lab/notebook.md.)

Then the walk on denser grids (21, 41, 81 knots) with IPOPT (for a robot
the walk suits), and with
--startup the wall time of ``footfall plan walk`` in a fresh process and
what its imports cost.

    python benchmarks/bench_nlp.py [--runs 5] [--robot NAME] [--gaits walk run]
        [--cost shaped|paper] [--no-snopt] [--knots 21 41 81] [--startup]

The reference of the 3D robot's walking trot (the Underactuated course's
notebook, cost 432.66 with SNOPT in 5.85 s here) is ``--robot littledog
--gaits walking-trot --cost paper``: on the 3D robot ``paper`` is its cost.
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import tempfile
import time

from footfall.gaits import GAITS, get_gait
from footfall.nlp import GaitProblem
from footfall.nlp import problem as nlp_problem
from footfall.nlp.compiled import compiler, functions
from footfall.nlp.model import cache_dir
from footfall.nlp.options import COSTS, NlpOptions
from footfall.robot import get_robot


def measure_new(
    gait, solver: str, runs: int, robot: str, compiled: bool = False, cost: str = "shaped"
) -> dict:
    """Build (cold and cached) and solve with the CasADi formulation; with
    `compiled`, also the time to build (or load) the compiled functions."""
    nlp_problem._STRUCTURES.clear()
    gait = get_gait(gait)
    options = NlpOptions.for_gait(gait, get_robot(robot), cost=cost)
    t0 = time.perf_counter()
    problem = GaitProblem(gait, robot=robot, options=options)
    cold = time.perf_counter() - t0
    t0 = time.perf_counter()
    problem = GaitProblem(gait, robot=robot, options=options)
    cached = time.perf_counter() - t0
    library = ""
    if compiled:
        known = set(cache_dir().glob("nlp-*.so"))
        t0 = time.perf_counter()
        functions(problem.structure)
        library = f"{time.perf_counter() - t0:.2f} s"
        library += " (loaded)" if set(cache_dir().glob("nlp-*.so")) == known else " (built)"
    results = [problem.solve(solver=solver, compiled=compiled) for _ in range(runs)]
    return {
        "cold": cold,
        "cached": cached,
        "library": library,
        "solve": statistics.median(r.report.solve_time for r in results),
        "iterations": statistics.median(r.report.iterations or 0 for r in results),
        "cost": results[0].report.cost,
        "ok": f"{sum(r.success for r in results)}/{runs}",
    }


def startup(out: str) -> None:
    """Wall time of the main command in a fresh process, and its imports."""
    with tempfile.TemporaryDirectory() as tmp:
        cmd = [sys.executable, "-m", "footfall.cli", "plan", "walk", "--out", tmp]
        env = dict(os.environ, MPLBACKEND="Agg")
        for label, extra in (
            ("plan walk (plan only)", ["--no-figures", "--no-animation"]),
            ("plan walk", []),
        ):
            t0 = time.perf_counter()
            subprocess.run(cmd + extra, check=True, capture_output=True, env=env)
            print(f"{out}{label:<26} {time.perf_counter() - t0:6.2f} s wall, fresh process")
        for module in (
            "footfall",
            "footfall.nlp",
            "casadi",
            "adam.casadi",
            "pydrake.all",
            "matplotlib.pyplot",
        ):
            code = (
                f"import time; t = time.perf_counter(); import {module}; "
                "print(time.perf_counter() - t)"
            )
            seconds = float(
                subprocess.run(
                    [sys.executable, "-c", code], capture_output=True, text=True, check=True
                ).stdout
            )
            print(f"{out}import {module:<19} {seconds:6.2f} s")


def main() -> None:
    ap = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    ap.add_argument("--runs", type=int, default=5, help="solves per measurement (median)")
    ap.add_argument("--robot", default="planar_littledog")
    ap.add_argument("--gaits", nargs="+", help="default: every gait that suits the robot")
    ap.add_argument("--cost", choices=COSTS, default="shaped", help="the NLP's cost")
    ap.add_argument("--no-snopt", action="store_true", help="skip SNOPT (and the ratio)")
    ap.add_argument("--knots", nargs="+", type=int, default=[21, 41, 81], help="walk grids")
    ap.add_argument("--startup", action="store_true", help="time `footfall plan walk` end to end")
    args = ap.parse_args()
    gaits = args.gaits or [name for name, g in GAITS.items() if g.suits(args.robot)]
    variants = [("ipopt", "ipopt", False)]
    if compiler() is not None:
        variants.append(("ipopt-c", "ipopt", True))
    if not args.no_snopt:
        variants.append(("snopt", "snopt", False))

    print(f"robot {args.robot}, cost {args.cost}; ipopt-c: IPOPT with the functions as compiled C")
    w = max(len(g) for g in gaits) + 1
    print(
        f"{'gait':<{w}}{'solver':<8}{'build cold':>11}{'cached':>8}{'solve':>8}{'iter':>6}"
        f"{'cost':>9}{'ok':>6}{'snopt/this':>12}  compiled library"
    )
    for gait in gaits:
        rows = {
            label: measure_new(gait, solver, args.runs, args.robot, compiled, args.cost)
            for label, solver, compiled in variants
        }
        for name, r in rows.items():
            ratio = ""
            if name != "snopt" and "snopt" in rows:
                ratio = f"{rows['snopt']['solve'] / r['solve']:.1f}x"
            print(
                f"{gait:<{w}}{name:<8}{r['cold']:11.3f}{r['cached']:8.3f}{r['solve']:8.3f}"
                f"{r['iterations']:6.0f}{r['cost']:9.1f}{r['ok']:>6}{ratio:>12}  {r['library']}",
                flush=True,
            )

    walk_suits = get_gait("walk").suits(args.robot)
    if walk_suits:
        print("\nthe walk on denser grids")
    first = {}
    for knots in args.knots if walk_suits else []:
        for label, solver, compiled in variants:
            if solver != "ipopt":
                continue
            walk = get_gait("walk").with_(knots=knots)
            r = measure_new(walk, solver, args.runs, args.robot, compiled)
            first.setdefault(label, r["solve"])
            print(
                f"  {knots:3d} knots, {label:<8} build {r['cold']:.3f} s, "
                f"solve {r['solve']:.3f} s, "
                f"{r['iterations']:.0f} iterations, {r['ok']} converged, "
                f"{r['solve'] / first[label]:.1f}x the first  {r['library']}",
                flush=True,
            )
    if args.startup:
        print()
        startup("")


if __name__ == "__main__":
    main()
