"""Probe: the periodic amble walked across stepping_stones, and its neighbours.

An experiment, not a feature; lab/notebook.md has what it measured (session 8).
The amble is planned on flat ground and started so that every foothold falls
on a stone (start_x 0.0965 m). It is then simulated on the stepping_stones
terrain, and on flat ground for comparison. The variants are:

* the knot grid: knots per stride, and the largest time step as a multiple
  of T/(N-1) (``NlpOptions.step_bounds``; the preset allows 2, about 50 ms on
  21 knots);
* the start x;
* the LQR's contact thresholds (``LqrGains.touch_height`` and
  ``release_height``). The defaults are 2 and 5 mm. With 0 and 0.1 mm,
  a foot counts as pinned only while its sphere is in the ground, so a foot
  that bounces at touchdown is not treated as a constraint that carries load.

Each line gives when the robot fell (or "up") and the placement error of
each landing [mm], on flat ground and on the stones.

    python lab/stones_probe.py              # the grid (about 5 min)
    python lab/stones_probe.py --only-best  # the one variant that crosses
"""

from __future__ import annotations

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "src"))  # footfall from this checkout

import argparse
import itertools
from dataclasses import replace

from footfall.gaits import get_gait
from footfall.nlp.options import NlpOptions
from footfall.nlp.problem import GaitProblem
from footfall.sim import simulate
from footfall.sim.lqr import LqrGains
from footfall.terrain import get_terrain

BEST = ((31, 1.5, 0.0965), (0.0, 1e-4))
PLANS = [(31, 1.5, 0.0965), (31, 1.5, 0.092), (31, 1.5, 0.1), (29, 1.5, 0.0965)]
PLANS += [(31, 1.6, 0.0965), (21, 2.0, 0.0965), (25, 1.7, 0.0965)]
THRESHOLDS = [(2e-3, 5e-3), (0.0, 1e-4), (0.0, 5e-5), (0.0, 2e-4), (-5e-5, 5e-5)]


def amble_problem(knots: int, max_step: float | None, start_x: float) -> GaitProblem:
    """The amble's NLP on `knots` knots, its time steps at most `max_step`
    times T/(N-1) (None: the preset's bound), the COM starting at `start_x`."""
    gait = get_gait("amble").with_(knots=knots)
    options = NlpOptions.for_gait(gait)
    if max_step is not None:
        options = replace(options, step_bounds=(options.step_bounds[0], max_step))
    return GaitProblem(gait, options=options, start_x=start_x)


def amble(knots: int, max_step: float, start_x: float):
    result = amble_problem(knots, max_step, start_x).solve()
    return result.to_plan() if result.success else None


def walk(plan, terrain: str, thresholds, strides: int):
    gains = LqrGains(touch_height=thresholds[0], release_height=thresholds[1])
    plan = replace(plan, terrain=get_terrain(terrain))
    return simulate(plan, strides=strides, gains=gains)


def line(result) -> str:
    fell = "up" if not result.info.fell else f"fell {result.info.fall_time:.2f} s"
    errors = [
        "-" if e["error"] is None else f"{1000 * e['error']:+.0f}"
        for e in result.metrics.touchdowns["events"]
    ]
    return f"{fell:12s} [{' '.join(errors)}]"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--strides", type=int, default=4)
    ap.add_argument("--only-best", action="store_true")
    args = ap.parse_args()
    cases = [BEST] if args.only_best else list(itertools.product(PLANS, THRESHOLDS))
    plans: dict = {}
    print("knots max-step start-x | touch release [m] | flat | stepping_stones")
    for key, thresholds in cases:
        if key not in plans:
            plans[key] = amble(*key)
        plan = plans[key]
        head = f"{key[0]:2d} {key[1]:.2f} {key[2]:.4f} | {thresholds[0]:g} {thresholds[1]:g} |"
        if plan is None:
            print(head, "the amble does not solve")
            continue
        flat = walk(plan, "flat", thresholds, args.strides)
        stones = walk(plan, "stepping_stones", thresholds, args.strides)
        print(head, line(flat), "|", line(stones), flush=True)
        if args.only_best:
            print(stones.summary())


if __name__ == "__main__":
    main()
