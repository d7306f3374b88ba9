"""Issue 16's ratio, measured again in one run: the formulation footfall
shipped before its CasADi NLP (Drake symbolic rows, SNOPT) against today's
IPOPT with compiled functions, on the straight-leg walk and run.

The old formulation left the package in 0827fa6; this probe runs it from a
git worktree of the commit before, in its own processes, alternating with
today's code so that both see the same machine:

    git worktree add --detach /work/wt-legacy 0827fa6^
    python lab/legacy_ratio.py /work/wt-legacy [--rounds 5] [--runs 5]

Each round starts one process per formulation (legacy first, then today's),
each solving every gait --runs times; it prints each process's median solve
time per gait, then the median over rounds and the ratio.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
from pathlib import Path

GAITS = ("walk", "run")

LEGACY = """
import json, statistics, sys
from footfall.gaits import get_gait
from footfall.nlp.legacy.options import NlpOptions
from footfall.nlp.legacy.problem import GaitProblem
out = {}
for name in sys.argv[2:]:
    g = get_gait(name)
    # the presets it shipped with (as its own benchmark built them)
    rigid_walk = g.nlp_options.get("body_clearance", 0.0) > 0
    p = GaitProblem(g, options=NlpOptions(**{**g.nlp_options, "scale_time_steps": not rigid_walk}))
    rs = [p.solve(solver="snopt") for _ in range(int(sys.argv[1]))]
    out[name] = dict(solve=statistics.median(r.report["solve_time"] for r in rs),
                     ok=sum(bool(r.success) for r in rs), cost=rs[0].report["cost"])
print(json.dumps(out))
"""

TODAY = """
import json, statistics, sys
from footfall.nlp import GaitProblem
out = {}
for name in sys.argv[2:]:
    p = GaitProblem(name)
    p.solve(compiled=True)  # the library loaded (or built) before timing
    rs = [p.solve(compiled=True) for _ in range(int(sys.argv[1]))]
    out[name] = dict(solve=statistics.median(r.report.solve_time for r in rs),
                     ok=sum(r.success for r in rs), cost=rs[0].report.cost)
print(json.dumps(out))
"""


def run(code: str, src: Path, runs: int) -> dict:
    env = dict(os.environ, PYTHONPATH=str(src))
    done = subprocess.run(
        [sys.executable, "-c", code, str(runs), *GAITS],
        env=env,
        capture_output=True,
        text=True,
        check=True,
    )
    return json.loads(done.stdout.strip().splitlines()[-1])


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("legacy", type=Path, help="a worktree of the commit before 0827fa6")
    ap.add_argument("--rounds", type=int, default=5)
    ap.add_argument("--runs", type=int, default=5, help="solves per process (median)")
    args = ap.parse_args()
    here = Path(__file__).resolve().parents[1] / "src"
    times = {(who, g): [] for who in ("legacy", "today") for g in GAITS}
    for k in range(args.rounds):
        for who, code, src in (("legacy", LEGACY, args.legacy / "src"), ("today", TODAY, here)):
            out = run(code, src, args.runs)
            for g in GAITS:
                times[who, g].append(out[g]["solve"])
            print(
                f"round {k}: {who:<6} "
                + "  ".join(
                    f"{g} {out[g]['solve']:.3f} s ({out[g]['ok']}/{args.runs}, "
                    f"cost {out[g]['cost']:.1f})"
                    for g in GAITS
                ),
                flush=True,
            )
    for g in GAITS:
        old, new = (statistics.median(times[w, g]) for w in ("legacy", "today"))
        ratios = [a / b for a, b in zip(times["legacy", g], times["today", g])]
        print(
            f"{g}: legacy SNOPT {old:.3f} s, today compiled IPOPT {new:.3f} s, "
            f"ratio of medians {old / new:.1f}x (per round {min(ratios):.1f}-{max(ratios):.1f}x)"
        )


if __name__ == "__main__":
    main()
