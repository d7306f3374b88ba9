"""Every registered terrain through the pipeline (MIQP -> NLP -> check -> Drake), one robot.

Prints one line per terrain: the MIQP's proven gap and cost (and the warm
start's), the NLP's outcome, the physics check, the simulation's outcome.

    python lab/cross_all.py [--robot sagittal_littledog] [--time-limit 20] [--no-sim]
"""

from __future__ import annotations

import argparse

import footfall
from footfall.terrain import TERRAINS


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--robot", default="planar_littledog")
    ap.add_argument("--time-limit", type=float, default=None, help="MIQP budget [s]")
    ap.add_argument("--no-sim", action="store_true")
    args = ap.parse_args()
    for name in TERRAINS:
        r = footfall.cross(
            name,
            refine=True,
            simulate=not args.no_sim,
            time_limit=args.time_limit,
            miqp_settings={"robot": args.robot},
        )
        stages = {s.name: s for s in r.stages}
        m = stages["miqp"]
        line = f"{name:16s} miqp {m.status:7s} {m.seconds:5.1f} s  {m.message[:70]:70s}"
        for key in ("nlp", "check", "sim"):
            s = stages.get(key)
            if s is not None:
                line += f" | {key} {s.status} {s.message[:60]}"
        print(line, flush=True)


if __name__ == "__main__":
    main()
