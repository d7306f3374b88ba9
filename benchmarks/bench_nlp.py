"""Solve-time benchmark of the fixed-mode NLP.

Prints, per gait and solver, the median solve time over several runs, and the
ratio against a baseline measured in the same run: the same formulation with
the kinematics computed the straightforward way (Drake's AutoDiff
MultibodyPlant inside a Python closure per knot, ``kinematics="drake"``).
The baseline's time steps are unscaled. The other rows scale them for SNOPT
(``NlpOptions.scale_time_steps``, the default) and evaluate the planar model
in Python closures with hand-written Jacobians (``"planar"``), or as symbolic
expressions that Drake evaluates in C++ (``"symbolic"``, the default).
With SNOPT it also prints the median major and minor iterations, the
time SNOPT spent in our functions ("in f"; the rest of the solve time is
SNOPT's own work), from SNOPT's own timer, and that own work per major
iteration ("own/major").

    python benchmarks/bench_nlp.py [--runs 5] [--gaits walk run] [--ipopt]
"""

from __future__ import annotations

import argparse
import statistics
import time

from footfall.gaits import get_gait
from footfall.nlp import GaitProblem, NlpOptions

#: name -> NlpOptions overrides. The baseline is the straightforward formulation:
#: Drake's AutoDiff plant in per-knot Python closures, time steps unscaled.
CONFIGURATIONS = {
    "baseline": {"kinematics": "drake", "scale_time_steps": False},
    "planar": {"kinematics": "planar"},
    "symbolic": {"kinematics": "symbolic"},  # the default
}


def measure(gait: str, overrides: dict, solver: str, runs: int) -> dict:
    t0 = time.perf_counter()
    options = NlpOptions.for_gait(get_gait(gait), **overrides)  # keeps the gait's presets
    problem = GaitProblem(gait, options=options)
    build = time.perf_counter() - t0
    # SNOPT times its calls of our functions (the rest is its own work)
    options = {"Timing level": 3} if solver == "snopt" else None
    times, iters, minors, in_functions, ok = [], [], [], [], []
    for _ in range(runs):
        r = problem.solve(solver=solver, solver_options=options)
        times.append(r.report["solve_time"])
        iters.append(r.report["iterations"])
        minors.append(r.report.get("minor_iterations"))
        in_functions.append(r.report.get("function_time"))
        ok.append(r.success)

    def median(values):
        known = [v for v in values if v is not None]
        return statistics.median(known) if known else None

    return {
        "median": statistics.median(times),
        "min": min(times),
        "build": build,
        "iterations": median(iters),
        "minors": median(minors),
        "functions": median(in_functions),
        "success": f"{sum(ok)}/{len(ok)}",
    }


def _num(x, spec: str = ".3f") -> str:
    return "-" if x is None else format(x, spec)


def main() -> None:
    ap = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    ap.add_argument("--runs", type=int, default=5, help="solves per configuration")
    ap.add_argument("--gaits", nargs="+", default=["walk", "run", "bound", "pronk"])
    ap.add_argument("--ipopt", action="store_true", help="also time IPOPT (slow: tens of seconds)")
    args = ap.parse_args()
    solvers = ["snopt"] + (["ipopt"] if args.ipopt else [])
    print(
        f"{'gait':<6} {'solver':<6} {'rows':<10} {'median [s]':>10} {'min [s]':>8} "
        f"{'build [s]':>9} {'iters':>6} {'minors':>6} {'in f [s]':>8} {'own/major [ms]':>14} "
        f"{'ok':>5} {'speed-up':>9}"
    )
    for gait in args.gaits:
        for solver in solvers:
            runs = args.runs if solver == "snopt" else 1
            results = {k: measure(gait, o, solver, runs) for k, o in CONFIGURATIONS.items()}
            base = results["baseline"]
            for name, m in results.items():
                ratio = base["median"] / m["median"]
                own = None
                if m["functions"] is not None and m["iterations"]:
                    own = 1e3 * (m["median"] - m["functions"]) / m["iterations"]
                print(
                    f"{gait:<6} {solver:<6} {name:<10} {m['median']:>10.3f} {m['min']:>8.3f} "
                    f"{m['build']:>9.3f} {m['iterations']!s:>6} {m['minors']!s:>6} "
                    f"{_num(m['functions']):>8} {_num(own, '.1f'):>14} "
                    f"{m['success']:>5} {ratio:>8.2f}x",
                    flush=True,
                )


if __name__ == "__main__":
    main()
