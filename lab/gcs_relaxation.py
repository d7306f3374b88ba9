"""Is the crossing MIQP's bound tighter as a graph of convex sets?

Issue 21's lead (Marcucci et al.): the MIQP's relaxation is a blend of
schedules, each knot's disjunction exact but the knots independent. Here the
same program is rewritten as a shortest path through a layered graph: a
vertex is one knot's mode (a region for every foot), an edge joins modes of
consecutive knots, and every edge holds its own copy of the interval's
continuous variables (knots n and n+1 and the interval's forces), scaled by
the edge's flow y_e: lb y_e <= z_e <= ub y_e and every row within the two
knots homogenized, A z_e + (binaries' part) y_e in [lo, hi] y_e. Flow and the
copies are conserved at each vertex. Rows over more than two knots (timing,
swing count, hand-over, ordering) stay on the aggregate x = sum of the copies.
The cost is one perspective per edge, sum_k w_k |a_k z_e + c_k y_e|^2 / y_e
(the squares and the effort of the interval, each knot's terms counted on its
outgoing interval). Every point of this relaxation gives a point of the
MIQP's relaxation at no higher cost, so its bound is at least as tight.

Prints its bound against the MIQP's relaxation, the warm start's incumbent
and a rounding (the path of largest flow, completed by ScheduleQP). Usage:

    python lab/gcs_relaxation.py gap [--robot sagittal_littledog] [--knots 20]
"""

from __future__ import annotations

import argparse
import itertools
import re
import time
from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
from pydrake.solvers import ClarabelSolver, MathematicalProgram

from footfall import miqp
from footfall.miqp.heuristics import warm_start
from footfall.miqp.schedule_qp import ScheduleQP


def _knot_ranges(cr) -> np.ndarray:
    """Per program variable, the knots it belongs to: (n, n) for a knot's
    variable, (n, n + 1) for an interval's, (-1, -1) for an epigraph."""
    prog, N = cr.prog, cr.geometry.knots
    span = np.full((prog.num_vars, 2), -1, dtype=int)
    for name, idx in prog.blocks.items():
        if name.startswith("_t_"):
            continue
        m = re.match(r"mc\[[^,]+,\d+,(\d+)\]", name)
        if m:
            n = int(m.group(1))
            span[np.ravel(idx)] = (n, n + 1)
            continue
        last = idx.shape[-1]
        n = np.broadcast_to(np.arange(last), idx.shape)
        if last == N:
            span[np.ravel(idx), 0] = span[np.ravel(idx), 1] = np.ravel(n)
        elif last == N - 1:
            span[np.ravel(idx), 0] = np.ravel(n)
            span[np.ravel(idx), 1] = np.ravel(n) + 1
        else:
            raise ValueError(f"block {name} {idx.shape}: no knot axis")
    return span


@dataclass
class Edge:
    n: int  # interval
    a: int  # mode index at knot n
    b: int  # mode index at knot n + 1
    cols: np.ndarray  # program variables copied (continuous, knots n..n+1)
    binv: dict  # program binary index -> 0/1 value on this edge


def _step(a: int, b: int, K: int) -> bool:
    """Swing ages a -> b over one interval (0 = stance)."""
    if a == 0:
        return b in (0, 1)
    if b == 0:
        return a >= K
    return b == min(a + 1, K)


def build(cr, path=None, ages=True):
    prog, N = cr.prog, cr.geometry.knots
    zc = np.vectorize(lambda e: next(iter(e.terms)), otypes=[int])(cr.v["zc"])
    zf = np.vectorize(lambda e: next(iter(e.terms)), otypes=[int])(cr.v["zf"])
    nf, nc, _ = zc.shape
    nq = zf.shape[1]
    lb, ub = np.asarray(prog.lb), np.asarray(prog.ub)
    is_bin = np.asarray(prog.binary)
    span = _knot_ranges(cr)
    K = cr.task.min_swing_knots if ages else 1
    # modes per knot: one open region per foot; value = region index, -1-k for free box k
    modes = []
    for n in range(N):
        per_foot = []
        for i in range(nf):
            opts = [j for j in range(nc) if ub[zc[i, j, n]] > 0.5]
            opts += [-1 - k for k in range(nq) if ub[zf[i, k, n]] > 0.5]
            forced = [j for j in range(nc) if lb[zc[i, j, n]] > 0.5]
            forced += [-1 - k for k in range(nq) if lb[zf[i, k, n]] > 0.5]
            opts = forced or opts
            # a swing carries its age in knots (capped at K): the timing rows, exactly
            per_foot.append(
                [(j, 0) for j in opts if j >= 0]
                + [(j, a) for j in opts if j < 0 for a in range(1, K + 1) if a <= n]
            )
        modes.append(list(itertools.product(*per_foot)))

    def bin_values(n, mode):
        out = {}
        for i in range(nf):
            for j in range(nc):
                out[zc[i, j, n]] = float(mode[i][0] == j)
            for k in range(nq):
                out[zf[i, k, n]] = float(mode[i][0] == -1 - k)
        return out

    # rows by span
    row_span = []
    for r in prog.rows:
        s = span[r.idx]
        row_span.append((s[:, 0].min(), s[:, 1].max()))
    local = [k for k, (a, b) in enumerate(row_span) if b - a <= 1]
    wide = [k for k, (a, b) in enumerate(row_span) if b - a > 1]
    by_interval = {n: [] for n in range(N - 1)}
    for k in local:
        a, b = row_span[k]
        for n in {min(a, N - 2), max(b - 1, 0)}:
            if n <= a and b <= n + 1:
                by_interval[n].append(k)
    # the cost, per interval: (expr, weight) with each knot's terms on its outgoing interval
    cost_terms = {n: [] for n in range(N - 1)}
    for e, w, fam in prog.squares:
        s = span[list(e.terms)]
        a, b = s[:, 0].min(), s[:, 1].max()
        assert b - a <= 1, "a square over more than two knots"
        cost_terms[min(a, N - 2)].append((e, w, fam))
    for p in prog.perspectives:
        for e in p.exprs:
            s = span[list(e.terms)]
            cost_terms[min(s[:, 0].min(), N - 2)].append((e, p.weight, p.family))
    assert not prog.linear_cost.terms

    # edges, pruned by the rows that hold only binaries
    edges: list[Edge] = []
    for n in range(N - 1):
        cols = np.flatnonzero((span[:, 0] >= n) & (span[:, 1] <= n + 1) & (span[:, 0] >= 0))
        cols = cols[~is_bin[cols]]
        for a, ma in enumerate(modes[n]):
            for b, mb in enumerate(modes[n + 1]):
                if not all(_step(ma[i][1], mb[i][1], K) for i in range(nf)):
                    continue
                binv = bin_values(n, ma) | bin_values(n + 1, mb)
                ok = True
                for k in by_interval[n]:
                    r = prog.rows[k]
                    if all(is_bin[r.idx]):
                        val = sum(c * binv[j] for j, c in zip(r.idx, r.coef))
                        if not (r.lo - 1e-9 <= val <= r.hi + 1e-9):
                            ok = False
                            break
                if ok and path is not None:
                    ok = tuple(path[:, n]) == tuple(m[0] for m in ma)
                    ok = ok and tuple(path[:, n + 1]) == tuple(m[0] for m in mb)
                if ok:
                    edges.append(Edge(n, a, b, cols, binv))
    return modes, edges, by_interval, wide, cost_terms, span


def solve(cr, verbose=True, path=None, ages=True):
    t0 = time.perf_counter()
    prog, N = cr.prog, cr.geometry.knots
    modes, edges, by_interval, wide, cost_terms, span = build(cr, path, ages)
    lb, ub = np.asarray(prog.lb), np.asarray(prog.ub)
    is_bin = np.asarray(prog.binary)
    nx = prog.num_vars
    # variable layout: x (aggregate), then per edge: y, t, copies
    off = []
    pos = nx
    for e in edges:
        off.append(pos)
        pos += 2 + len(e.cols)
    nv = pos
    rows_i, rows_j, rows_v, lo, hi = [], [], [], [], []

    def add_row(entries, l, h):
        r = len(lo)
        for j, v in entries:
            rows_i.append(r)
            rows_j.append(j)
            rows_v.append(v)
        lo.append(l)
        hi.append(h)

    colpos = []
    for e, o in zip(edges, off):
        cp = {int(c): o + 2 + k for k, c in enumerate(e.cols)}
        colpos.append(cp)
        y = o
        # bounds
        for c, j in cp.items():
            if np.isfinite(lb[c]):
                add_row([(j, 1.0), (y, -lb[c])], 0.0, np.inf)
            if np.isfinite(ub[c]):
                add_row([(j, 1.0), (y, -ub[c])], -np.inf, 0.0)
        for k in by_interval[e.n]:
            r = prog.rows[k]
            ent, const = [], 0.0
            for j, c in zip(r.idx, r.coef):
                if is_bin[j]:
                    const += c * e.binv[j]
                else:
                    ent.append((cp[int(j)], c))
            # a z + const y in [lo y, hi y]
            if np.isfinite(r.lo):
                add_row(ent + [(y, const - r.lo)], 0.0, np.inf)
            if np.isfinite(r.hi):
                add_row(ent + [(y, const - r.hi)], -np.inf, 0.0)
    # flow and copy conservation, and the aggregate
    out_of = {(n, a): [] for n in range(N) for a in range(len(modes[n]))}
    into = {(n, a): [] for n in range(N) for a in range(len(modes[n]))}
    for k, e in enumerate(edges):
        out_of[(e.n, e.a)].append(k)
        into[(e.n + 1, e.b)].append(k)
    add_row([(off[k], 1.0) for k in range(len(edges)) if edges[k].n == 0], 1.0, 1.0)
    knot_cols = {
        n: np.flatnonzero((span[:, 0] == n) & (span[:, 1] == n) & ~is_bin) for n in range(N)
    }
    for n in range(1, N - 1):
        for a in range(len(modes[n])):
            ins, outs = into[(n, a)], out_of[(n, a)]
            add_row([(off[k], 1.0) for k in ins] + [(off[k], -1.0) for k in outs], 0.0, 0.0)
            for c in knot_cols[n]:
                add_row(
                    [(colpos[k][int(c)], 1.0) for k in ins]
                    + [(colpos[k][int(c)], -1.0) for k in outs],
                    0.0,
                    0.0,
                )
    # the aggregate: a knot's variable is the sum of its copies on the
    # interval after it (the last knot's, on the interval before)
    by_n = {n: [k for k, e in enumerate(edges) if e.n == n] for n in range(N - 1)}
    for c in range(nx):
        if span[c, 0] < 0:
            continue
        ks = by_n[min(span[c, 0], N - 2)]
        if is_bin[c]:
            add_row([(c, -1.0)] + [(off[k], edges[k].binv[c]) for k in ks], 0.0, 0.0)
        else:
            add_row([(c, -1.0)] + [(colpos[k][c], 1.0) for k in ks], 0.0, 0.0)
    for k in wide:
        r = prog.rows[k]
        add_row(list(zip(r.idx.tolist(), r.coef.tolist())), r.lo, r.hi)
    A = sp.csr_matrix((rows_v, (rows_i, rows_j)), shape=(len(lo), nv))
    mp = MathematicalProgram()
    z = mp.NewContinuousVariables(nv, "z")
    bl = np.full(nv, -np.inf)
    bu = np.full(nv, np.inf)
    bl[:nx], bu[:nx] = lb, ub
    for o in off:
        bl[o], bu[o] = 0.0, 1.0
        bl[o + 1] = 0.0
    mp.AddBoundingBoxConstraint(bl, bu, z)
    mp.AddLinearConstraint(A.tocsc(), np.array(lo), np.array(hi), z)
    # one rotated cone per edge: t y >= sum_k w_k |a_k z + c_k y|^2
    cost = np.zeros(nv)
    for k, e in enumerate(edges):
        cp, o = colpos[k], off[k]
        local = [o, o + 1] + list(cp.values())
        where = {j: m for m, j in enumerate(local)}
        terms = cost_terms[e.n]
        Ac = np.zeros((2 + len(terms), len(local)))
        Ac[0, where[o + 1]] = 1.0  # t
        Ac[1, where[o]] = 1.0  # y
        for r, (ex, w, _) in enumerate(terms):
            s = np.sqrt(w)
            Ac[2 + r, where[o]] += s * ex.const
            for j, c in ex.terms.items():
                if is_bin[j]:
                    Ac[2 + r, where[o]] += s * c * e.binv[j]
                else:
                    Ac[2 + r, where[cp[j]]] += s * c
        mp.AddRotatedLorentzConeConstraint(Ac, np.zeros(len(Ac)), z[local])
        cost[o + 1] = 1.0
    mp.AddLinearCost(cost, 0.0, z)
    t_build = time.perf_counter() - t0
    t0 = time.perf_counter()
    res = ClarabelSolver().Solve(mp)
    t_solve = time.perf_counter() - t0
    if verbose:
        print(
            f"graph: {sum(len(m) for m in modes)} vertices, {len(edges)} edges, "
            f"{nv} variables, {len(lo)} rows; build {t_build:.1f} s, solve {t_solve:.1f} s, "
            f"{res.get_solution_result()}"
        )
    zs = res.GetSolution(z)
    by_family: dict[str, float] = {}
    for k, e in enumerate(edges):
        y = zs[off[k]]
        if y < 1e-9:
            continue
        for ex, w, fam in cost_terms[e.n]:
            val = ex.const * y
            for j, c in ex.terms.items():
                val += c * (e.binv[j] * y if is_bin[j] else zs[colpos[k][j]])
            by_family[fam] = by_family.get(fam, 0.0) + w * val**2 / y
    if verbose:
        print(
            "  graph relaxation by family:", {k: round(v, 4) for k, v in sorted(by_family.items())}
        )
    return res.get_optimal_cost(), zs, modes, edges, off


def rounding(cr, modes, edges, off, zs):
    """The path that follows the largest flow out of each vertex."""
    N = cr.geometry.knots
    nf = len(cr.feet)
    out = {}
    for k, e in enumerate(edges):
        out.setdefault((e.n, e.a), []).append(k)
    start = max(range(len(modes[0])), key=lambda a: sum(zs[off[k]] for k in out.get((0, a), [])))
    path, a = [start], start
    for n in range(N - 1):
        k = max(out[(n, a)], key=lambda k: zs[off[k]])
        a = edges[k].b
        path.append(a)
    sched = np.array([[modes[n][path[n]][i][0] for n in range(N)] for i in range(nf)])
    return np.where(sched < 0, -1, sched)


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("terrain")
    ap.add_argument("--robot", default="planar_littledog")
    ap.add_argument("--knots", type=int, default=20)
    ap.add_argument("--check", action="store_true", help="the graph of the warm start's path only")
    args = ap.parse_args()
    cr = miqp.build_crossing(args.terrain, knots=args.knots, robot=args.robot)
    if args.check:
        start = warm_start(cr)
        if start is None:
            raise SystemExit("the warm start found no crossing: no path to check")
        nq = cr.v["zf"].shape[1]
        assert nq == 1
        bound, *_ = solve(cr, path=np.where(start.schedule < 0, -1, start.schedule))
        print(f"warm start {start.cost:.6f}, its path in the graph {bound:.6f}")
        return
    from relaxation_probe import relaxation

    _, base = relaxation(cr)
    bound, zs, modes, edges, off = solve(cr)
    start = warm_start(cr)
    if start is None:
        raise SystemExit(f"graph relaxation {bound:.4f}; the warm start found no crossing")
    sched = rounding(cr, modes, edges, off, zs)
    done = ScheduleQP(cr).solve(sched)
    rc = done.cost if done is not None else float("nan")
    print(
        f"{args.terrain} {args.robot} N={args.knots}: MIQP relaxation {base:.4f}, "
        f"graph relaxation {bound:.4f} (+{bound / base - 1:.1%}), "
        f"warm start {start.cost:.4f} (gap to graph bound {start.cost / bound - 1:.1%}), "
        f"rounded {rc:.4f}"
    )
    N = cr.geometry.knots
    flow = np.zeros((N, max(len(m) for m in modes)))
    for k, e in enumerate(edges):
        flow[e.n, e.a] += zs[off[k]]
        if e.n == N - 2:
            flow[N - 1, e.b] += zs[off[k]]
    xs = ScheduleQP(cr).solve(start.schedule).x
    terms = cr.prog.cost_terms(xs)
    print("  warm start by family:", {k: round(v, 4) for k, v in sorted(terms.items())})
    print("  modes with flow > 0.05 per knot:", " ".join(str(int((f > 0.05).sum())) for f in flow))
    print("  largest flow per knot:          ", " ".join(f"{f.max():.2f}" for f in flow))
    for i, f in enumerate(cr.feet):
        print(f"  rounded {f:6s}", "".join("." if s < 0 else str(s) for s in sched[i]))
        print(f"  start   {f:6s}", "".join("." if s < 0 else str(s) for s in start.schedule[i]))


if __name__ == "__main__":
    main()
