"""Probe: IPOPT's barrier and linear-solver settings over every shipped gait.

Issue 19's 3D walking trot spends most of IPOPT's time in the adaptive
barrier's update (its extra KKT solves), and MUMPS's ordering moved it by
25% in single samples (notebook, 2026-12-21, third session). A default has
to hold for every robot, so this measures each variant on every gait of
every robot, from the default guess: median solve time over --runs, the
iterations, the cost and how many converged. Variants are interleaved per
gait, so load drifts hit them alike.

    python lab/ipopt_settings.py [--runs 3] [--robots planar_littledog ...]
        [--gaits walk run ...] [--skip quadruped-bound]
"""

from __future__ import annotations

import argparse
import statistics
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "src"))  # footfall from this checkout

from footfall.gaits import GAITS
from footfall.nlp import GaitProblem
from footfall.robot import ROBOTS

VARIANTS = {
    "default": {},
    "metis": {"mumps_pivot_order": 5},
    "metis+qf4": {"mumps_pivot_order": 5, "quality_function_max_section_steps": 4},
    "qf4": {"quality_function_max_section_steps": 4},
    "probing": {"mu_oracle": "probing"},
    "monotone": {"mu_strategy": "monotone"},
}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--runs", type=int, default=3)
    ap.add_argument("--robots", nargs="+", default=list(ROBOTS))
    ap.add_argument("--gaits", nargs="+")
    ap.add_argument("--skip", nargs="*", default=["quadruped-bound"])
    ap.add_argument("--variants", nargs="+", default=list(VARIANTS))
    args = ap.parse_args()
    print(f"{'robot':<19}{'gait':<16}{'variant':<11}{'solve s':>9}{'iter':>6}{'cost':>10}{'ok':>5}")
    for robot in args.robots:
        names = args.gaits or [n for n, g in GAITS.items() if g.suits(robot)]
        for name in names:
            if name in args.skip or not GAITS[name].suits(robot):
                continue
            problem = GaitProblem(name, robot=robot)
            rows = {v: [] for v in args.variants}
            for _ in range(args.runs):
                for v in args.variants:
                    rows[v].append(problem.solve(solver_options=VARIANTS[v]))
            for v, results in rows.items():
                print(
                    f"{robot:<19}{name:<16}{v:<11}"
                    f"{statistics.median(r.report.solve_time for r in results):9.3f}"
                    f"{statistics.median(r.report.iterations or 0 for r in results):6.0f}"
                    f"{results[0].report.cost:10.2f}"
                    f"{sum(r.success for r in results):>3}/{len(results)}",
                    flush=True,
                )


if __name__ == "__main__":
    main()
