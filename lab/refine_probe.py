"""Probe: MIQP -> NLP refine on every terrain, with the NLP's solvers side by side.

For each terrain, one MIQP crossing (node-limited, so the same plan on any
machine) is refined two ways, CasADi IPOPT and Drake SNOPT, each from the
default guess, with the pipeline's refine settings. (Until 2026-12-20 it also
ran SNOPT on the formulation shipped before the CasADi NLP; lab/notebook.md
has those numbers.)

    python lab/refine_probe.py [--node-limit 50] [--terrains gap stepping_stones]
"""

from __future__ import annotations

import argparse
import time


def main():
    import footfall
    from footfall.nlp import NlpOptions
    from footfall.nlp.refine import problem_from_plan
    from footfall.pipeline import REFINE_MIN_COM_HEIGHT, nlp_ready
    from footfall.terrain import TERRAINS

    ap = argparse.ArgumentParser()
    ap.add_argument("--node-limit", type=int, default=50)
    ap.add_argument("--terrains", nargs="+", default=list(TERRAINS))
    args = ap.parse_args()
    for name in args.terrains:
        result = footfall.cross(name, node_limit=args.node_limit)
        miqp = result.miqp_plan
        if miqp is None:
            print(name, "no MIQP plan:", result.stage("miqp").message)
            continue
        reference, _ = nlp_ready(miqp)
        opts = NlpOptions(min_com_height=REFINE_MIN_COM_HEIGHT)
        line = [name]
        for solver in ("ipopt", "snopt"):
            problem = problem_from_plan(reference, options=opts)
            t0 = time.perf_counter()
            r = problem.solve(solver=solver)
            ok = r.success and r.to_plan().check().ok
            seconds = time.perf_counter() - t0
            verdict = "ok" if ok else "FAIL"
            line.append(f"{solver}: {verdict} {seconds:.2f} s {r.report.iterations} it")
        print(" | ".join(line), flush=True)


if __name__ == "__main__":
    main()
