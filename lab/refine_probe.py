"""Probe: MIQP -> NLP refine on every terrain, with the NLP's solvers side by side.

For each terrain, one MIQP crossing (node-limited, so the same plan on any
machine) is refined three ways: CasADi IPOPT and Drake SNOPT on the current
formulation, and SNOPT on the formulation shipped before (footfall.nlp.legacy),
each from the default guess, with the pipeline's refine settings.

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
        line.append(legacy(reference))
        print(" | ".join(line), flush=True)


def legacy(reference) -> str:
    """The refine of before: footfall.nlp.legacy's problem with the same task."""
    import numpy as np

    from footfall.gaits import Gait
    from footfall.nlp.legacy.options import NlpOptions as LegacyOptions
    from footfall.nlp.legacy.problem import GaitProblem as LegacyProblem

    robot = reference.robot_model()
    feet = [reference.foot(n) for n in robot.foot_names]
    schedule = np.array([f.in_stance for f in feet], dtype=bool)
    stride = float(reference.com[-1, 0] - reference.com[0, 0])
    gait = Gait(
        name="refined",
        schedule=schedule,
        feet=tuple(robot.foot_names),
        speed=stride / reference.duration,
        stride=stride,
        friction=reference.friction,
        clearance=reference.clearance,
        periodic=reference.periodic,
    )
    footholds = np.where(schedule, np.array([f.position[:, 0] for f in feet]), np.nan)
    problem = LegacyProblem(
        gait,
        robot=robot,
        options=LegacyOptions(min_com_height=0.06),
        terrain=reference.terrain.to_dict(),
        footholds=footholds,
        start_x=float(reference.com[0, 0]),
    )
    t0 = time.perf_counter()
    r = problem.solve("snopt")
    ok = r.success and r.to_plan().check().ok
    seconds = time.perf_counter() - t0
    verdict = "ok" if ok else "FAIL"
    return f"before (snopt): {verdict} {seconds:.2f} s {r.report['iterations']} it"


if __name__ == "__main__":
    main()
