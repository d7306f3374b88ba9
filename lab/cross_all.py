"""Every registered terrain through the pipeline (MIQP -> NLP -> check -> Drake), one robot.

Prints one line per terrain: the MIQP's proven gap and cost (and the warm
start's), the NLP's outcome, the physics check, the simulation's outcome.

    python lab/cross_all.py [--robot sagittal_littledog] [--time-limit 20] [--no-sim]
        [--integration trapezoidal] [--controller mpc] [--contact hydroelastic]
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
    ap.add_argument("--integration", default=None, help="the NLP's (default: the robot's)")
    ap.add_argument("--controller", default=None, help="the simulation's (default: the robot's)")
    ap.add_argument("--contact", default=None)
    args = ap.parse_args()
    for name in TERRAINS:
        r = footfall.cross(
            name,
            refine=True,
            simulate=not args.no_sim,
            time_limit=args.time_limit,
            miqp_settings={"robot": args.robot},
            nlp_settings={"integration": args.integration} if args.integration else None,
            sim_options={
                k: v
                for k, v in (("controller", args.controller), ("contact", args.contact))
                if v and not args.no_sim
            }
            or None,
        )
        stages = {s.name: s for s in r.stages}
        m = stages["miqp"]
        line = f"{name:16s} miqp {m.status:7s} {m.seconds:5.1f} s  {m.message[:70]:70s}"
        for key in ("nlp", "check", "sim"):
            s = stages.get(key)
            if s is not None:
                text = s.message if key == "sim" else s.message[:60]
                line += f" | {key} {s.status} {text}"
        print(line, flush=True)


if __name__ == "__main__":
    main()
