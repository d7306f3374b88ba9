"""What a `footfall compare` run shows, in sentences: a study of its numbers.

Reads the ``results.json`` that ``footfall compare`` wrote and says, per task,
which method got furthest (followed in simulation, then passing the physics
check, then any plan; ties go to the faster), and what the whole run shows
about success, solve time, the MIQP's dynamics error and the simulations.
Not part of the package: the product reports the measurements, this reads
them.

    python lab/compare_findings.py runs/compare/results.json   # prints Markdown
    python lab/compare_findings.py runs/compare/results.json --out runs/compare/findings.md
"""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

import numpy as np

from footfall.comparison import METHODS, Comparison, Row, _fmt
from footfall.plan import write_atomic

LEVELS = {
    3: "a plan the simulated robot followed",
    2: "a plan that passes the physics check",
    1: "a plan that fails the physics check",
    0: "no plan",
}


def level(r: Row) -> int:
    """How far a row got: 3 followed in simulation, 2 passes the physics
    check, 1 a plan that fails it, 0 no plan."""
    if not r.success:
        return 0
    if not r.check_ok:
        return 1
    return 3 if r.ok else 2


def winner(c: Comparison, task: str) -> Row | None:
    """The best row of a task: the highest :func:`level`, then the shortest
    solve time."""
    rows = [r for r in c.rows if r.task == task]
    if not rows:
        return None
    return max(rows, key=lambda r: (level(r), -_num(r.solve_time)))


def verdict(c: Comparison, task: str) -> str:
    """One sentence: which method wins the task, and why, from the numbers."""
    best = winner(c, task)
    if best is None:
        return f"**{task}**: not run."
    rows = {r.method: r for r in c.rows if r.task == task}
    lv = level(best)
    if lv == 0:
        return f"**{task}**: no method found a plan."
    text = f"**{task}**: **{best.method}** wins with {LEVELS[lv]} ({best.solve_time:.1f} s)"
    why = []
    equal = [r for m, r in rows.items() if m != best.method and level(r) == lv]
    worse = [r for m, r in rows.items() if m != best.method and level(r) < lv]
    for r in equal:
        why.append(
            f"{r.method} got as far but took {r.solve_time:.1f} s "
            f"({r.solve_time / max(best.solve_time, 1e-9):.1f}x)"
        )
    for r in worse:
        if level(r) == 0:
            why.append(f"{r.method} found no plan ({r.failed_stage}: {_short(r.reason)})")
        elif level(r) == 1:
            why.append(
                f"{r.method}'s plan fails the physics check ({', '.join(r.check_failed[:3])}"
                f"{', ...' if len(r.check_failed) > 3 else ''}; torque relaxation error "
                f"{_fmt(r.torque_error)} N m, reach violation {_fmt(r.reach_error, '.1f', 1e3)} mm)"
            )
        else:
            why.append(f"{r.method}'s plan was not followed in simulation ({_short(r.reason)})")
    kind = next((t.kind for t in c.tasks if t.name == task), "terrain")
    if best.method == "miqp+nlp" and "nlp" in rows and level(rows["nlp"]) == 0:
        why.append(
            "the fixed schedule does not fit this ground, while the MIQP chose a contact "
            "sequence and footholds that do and the NLP made them exact"
            if kind == "terrain"
            else "the given gait schedule did not converge at this speed, while the one the "
            "MIQP chose (for its rest-to-rest crossing) could be made exact"
        )
    if best.method == "nlp" and equal:
        why.append(
            "an evenly spaced schedule fits this ground, so no search over contacts is needed"
            if kind == "terrain"
            else "the gait's schedule is given, so no search over contacts is needed"
        )
    if lv < 3 and best.survived is not None:
        why.append(
            "its simulation "
            + (f"fell at {best.fall}" if best.survived is False else _short(best.reason))
        )
    return text + ("; " + "; ".join(why) if why else "") + "."


def findings(c: Comparison) -> list[str]:
    """What the numbers of this run show, in sentences built from them."""
    rows, out = c.rows, []
    by = {m: [r for r in rows if r.method == m] for m in METHODS}

    def lst(xs):
        return ", ".join(xs) if xs else "none"

    # where each method wins
    wins = {m: [] for m in METHODS}
    for t in c.tasks:
        w = winner(c, t.name)
        if w is not None and level(w) > 0:
            wins[w.method].append(t.name)
    out.append(
        "**Where each method wins** (the furthest stage reached: followed in simulation, "
        "then passing the physics check, then any plan; ties go to the faster): "
        + "; ".join(f"{m} on {lst(wins[m])}" for m in METHODS if by[m])
        + "."
    )
    # success and validity
    for m in METHODS:
        if not by[m]:
            continue
        solved = [r.task for r in by[m] if r.success]
        valid = [r.task for r in by[m] if r.success and r.check_ok]
        failed = [f"{r.task} at stage {r.failed_stage}" for r in by[m] if not r.success]
        out.append(
            f"**{m}** returned a plan on {len(solved)} of {len(by[m])} tasks"
            + (f" (it failed on {lst(failed)})" if failed else "")
            + f"; {len(valid)} of them pass the physics check ({lst(valid)})."
        )
    # speed
    pairs = []
    for t in c.tasks:
        try:
            a, b = c.row(t.name, "nlp"), c.row(t.name, "miqp")
        except KeyError:
            continue
        if a.success and b.success and a.solve_time > 0:
            pairs.append((t.name, b.solve_time / a.solve_time, a.solve_time, b.solve_time))
    if pairs:
        med = float(np.median([p[1] for p in pairs]))
        top = max(pairs, key=lambda p: p[1])
        limit = c.settings.time_limit
        at_limit = [
            r.task
            for r in by["miqp"]
            if limit is not None and r.success and r.solve_time >= 0.98 * limit
        ]
        out.append(
            f"**Solve time:** where both found a plan, the MIQP took a median {med:.1f}x the "
            f"NLP's time (up to {top[1]:.1f}x on {top[0]}: {top[3]:.1f} s against {top[2]:.1f} s)."
            + (
                f" The MIQP stopped at its {limit:g} s time limit, short of the "
                f"{100 * c.settings.gap:g}% gap, on {lst(at_limit)}: its branch and bound over "
                f"the contact binaries grows steeply with the knots ({c.settings.knots} here), "
                "while the NLP is a local solve from a guess."
                if at_limit
                else ""
            )
        )
    # dynamics error of the MIQP against the exact model
    mq = [r for r in by["miqp"] if r.success]
    if mq:
        tau = _max(r.torque_error for r in mq)
        reach = _max(r.reach_error for r in mq)
        bad = [r.task for r in mq if not r.check_ok]
        exact = [r for r in rows if r.method != "miqp" and r.success]
        exact_reach = _max(r.reach_error for r in exact)
        exact_mom = _max(r.momentum_residual for r in exact)
        mq_mom = _max(r.momentum_residual for r in mq)
        out.append(
            f"**Dynamics error:** the MIQP's plans reach a torque relaxation error of "
            f"{tau:.2f} N m and put feet up to {1e3 * reach:.1f} mm off the legs' arcs; "
            f"measured with Drake's angular momentum their balance residual is up to "
            f"{mq_mom:.2g} N m s, and {len(bad)} of {len(mq)} fail the physics check. That is "
            "the price of the convex model: a McCormick envelope of the bilinear torque "
            "and a convex hull of each leg's reach arc."
            + (
                f" The NLP's and the pipeline's plans are exact to the solver's tolerance "
                f"(reach violation at most {1e3 * exact_reach:.1g} mm, momentum residual at "
                f"most {exact_mom:.1g} N m s)."
                if exact
                else ""
            )
        )
    # simulation
    simmed_all = [r for r in rows if r.survived is not None]
    if simmed_all:
        parts = []
        for m in METHODS:
            simmed = [r for r in by[m] if r.survived is not None]
            if simmed:
                up = [r.task for r in simmed if r.survived]
                follow = [r.task for r in simmed if r.ok]
                parts.append(
                    f"{m}: {len(up)} of {len(simmed)} stayed up ({lst(up)}), "
                    f"{len(follow)} followed the plan ({lst(follow)})"
                )
        falls = [_fall_time(r) for r in rows if r.survived is False]
        falls = [f for f in falls if math.isfinite(f)]
        text = "**Simulation:** " + "; ".join(parts) + "."
        if falls:
            text += f" The falls came at {min(falls):.2f}-{max(falls):.2f} s."
        checked_not_followed = [
            f"{r.task}/{r.method}" for r in rows if r.success and r.check_ok and not r.ok
        ]
        if checked_not_followed:
            text += (
                f" {len(checked_not_followed)} plan(s) pass the physics check but were not "
                f"followed ({lst(checked_not_followed)}): the check holds a plan to its own "
                "discretisation, the simulation to rigid contact under a tracking controller "
                "(see the README's status section)."
            )
        out.append(text)
    # per task
    out += [verdict(c, t.name) for t in c.tasks]
    return out


def _num(x) -> float:
    return float(x) if x is not None and math.isfinite(float(x)) else math.inf


def _max(values) -> float:
    """The largest finite value, nan if there is none."""
    vals = [float(v) for v in values if v is not None and math.isfinite(float(v))]
    return max(vals) if vals else math.nan


def _short(reason: str, n: int = 110) -> str:
    reason = reason.split(". Try ")[0]
    return reason if len(reason) <= n else reason[: n - 3].rstrip() + "..."


def _fall_time(r: Row) -> float:
    try:
        return float(r.fall.split("t = ")[1].split(" s")[0])
    except (IndexError, ValueError):
        return math.nan


def findings_markdown(c: Comparison) -> str:
    """The findings as a Markdown section."""
    lines = ["## What the numbers show", ""] + [f"- {f}" for f in findings(c)]
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("results", type=Path, help="results.json written by `footfall compare`")
    p.add_argument("--out", type=Path, help="write the Markdown here instead of printing it")
    args = p.parse_args(argv)
    text = findings_markdown(Comparison.load(args.results))
    if args.out is None:
        print(text, end="")
    else:
        write_atomic(args.out, text)
        print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
