"""Benchmark of the MIQP -> NLP pipeline: which foothold mode refines better.

For each terrain, several MIQP plans are made (a node limit of 1, i.e. the
root node, and time limits); each is refined with the NLP in both foothold
modes ("guess": the MIQP footholds pick the segments and seed the guess;
"target": also a cost pulling the footholds to them) at the pipeline's COM
bound, then checked and simulated. One row per refinement: converged or not,
SNOPT iterations, solve time, how far the footholds moved from the MIQP's,
the physics check, and the simulated outcome.

    python benchmarks/bench_pipeline.py                         # gap, stepping_stones
    python benchmarks/bench_pipeline.py --terrains gap --limits nodes:1 time:30
    python benchmarks/bench_pipeline.py --guesses default reference --no-sim

Runs are sequential (the machine is shared).
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from footfall import miqp
from footfall.errors import FootfallError
from footfall.miqp.task import DEFAULT_KNOTS, DEFAULT_MIN_SWING_KNOTS
from footfall.nlp import NlpOptions
from footfall.nlp.problem import FOOTHOLD_MODES
from footfall.nlp.refine import refine
from footfall.pipeline import (
    NLP_GUESSES,
    REFINE_MIN_COM_HEIGHT,
    foothold_shift,
    judge_simulation,
    nlp_ready,
)


def miqp_plan(terrain: str, limit: str, knots: int, min_swing: int):
    kind, value = limit.split(":")
    limits = {"node_limit": int(value)} if kind == "nodes" else {"time_limit": float(value)}
    return miqp.cross(terrain, knots=knots, min_swing_knots=min_swing, gap=0.05, **limits)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--terrains", nargs="+", default=["gap", "stepping_stones"])
    ap.add_argument(
        "--limits",
        nargs="+",
        default=["nodes:1", "time:30", "time:60"],
        help="MIQP stopping rules: nodes:K or time:SECONDS",
    )
    ap.add_argument("--knots", type=int, default=DEFAULT_KNOTS)
    ap.add_argument("--min-swing", type=int, default=DEFAULT_MIN_SWING_KNOTS)
    ap.add_argument("--min-com-height", type=float, default=REFINE_MIN_COM_HEIGHT)
    ap.add_argument(
        "--guesses",
        nargs="+",
        default=["default"],
        choices=list(NLP_GUESSES),
        help="NLP starting points to compare: its own guess, or the MIQP plan's trajectory",
    )
    ap.add_argument("--no-sim", action="store_true")
    args = ap.parse_args()
    print(
        f"{'terrain':>16} {'miqp':>8} {'gap%':>5} {'mode':>6} {'guess':>9} {'ok':>3} {'iters':>5} "
        f"{'time s':>6} {'shift mm':>8} {'check':>5}  sim"
    )
    tally = {
        (m, g): {"ok": 0, "n": 0, "time": [], "iters": []}
        for m in FOOTHOLD_MODES
        for g in args.guesses
    }
    for terrain in args.terrains:
        for limit in args.limits:
            try:
                ref = miqp_plan(terrain, limit, args.knots, args.min_swing)
            except FootfallError as e:
                print(f"{terrain:>16} {limit:>8} MIQP failed: {e}")
                continue
            ready, _ = nlp_ready(ref)
            for mode, guess in tally:
                t0 = time.perf_counter()
                plan = refine(
                    ready,
                    foothold_mode=mode,
                    options=NlpOptions(min_com_height=args.min_com_height),
                    keep_failed=True,
                    guess=guess,
                )
                wall = time.perf_counter() - t0
                s = plan.solver
                ok = plan.succeeded
                check = plan.check().ok if ok else None
                sim = "-"
                if ok and not args.no_sim:
                    from footfall.sim import simulate

                    sim = judge_simulation(simulate(plan).metrics)[1][:70]
                t = tally[mode, guess]
                t["n"] += 1
                t["ok"] += int(ok)
                t["time"].append(wall)
                t["iters"].append(s.get("iterations") or 0)
                print(
                    f"{terrain:>16} {limit:>8} {100 * ref.solver['gap']:5.1f} {mode:>6} {guess:>9} "
                    f"{'yes' if ok else 'no':>3} {s.get('iterations', 0):5d} {wall:6.1f} "
                    f"{1e3 * foothold_shift(ref, plan):8.0f} {str(check):>5}  {sim}",
                    flush=True,
                )
    print()
    for (mode, guess), t in tally.items():
        if t["n"]:
            print(
                f"{mode:>6} {guess:>9}: converged {t['ok']}/{t['n']}, "
                f"median {np.median(t['time']):.1f} s, "
                f"median {np.median(t['iters']):.0f} iterations"
            )


if __name__ == "__main__":
    main()
