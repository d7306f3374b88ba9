"""McCormick envelopes for a bilinear term w = u v, plain or piecewise.

For u in [uL, uU] and v in [vL, vU] the envelope is the four inequalities

    w >= uL v + vL u - uL vL        w <= uU v + vL u - uU vL
    w >= uU v + vU u - uU vU        w <= uL v + vU u - uL vU

whose worst error is (uU - uL)(vU - vL) / 4 at the centre. Splitting the
range of u into M pieces, with one binary per piece, cuts the worst error by M
(the paper's eq. 19). We write the union of the M piece envelopes as its
convex hull: u, v and w are split into one copy per piece, each copy scaled by
its binary (``beta_m uL_m <= u_m <= beta_m uU_m`` and the envelope inequalities
multiplied through by beta_m). This is the tightest linear description of the
union, so the LP relaxation is as strong as it can be.

The term can also be switched off by an `active` indicator (a contact binary):
the pieces' binaries then sum to `active`, and an extra slack copy of u takes
the value of u when inactive, where v and w must be zero. For M = 1 the plain
envelope is written on (u, v, w) directly, with no copies and no binary: at
integer points it is the same set.
"""

from __future__ import annotations

import numpy as np

from footfall.miqp.program import Lin, Program, lsum


def piece_edges(lo: float, hi: float, pieces: int) -> np.ndarray:
    """Edges of `pieces` equal intervals of [lo, hi]."""
    return np.linspace(lo, hi, pieces + 1)


def envelope(u: float, v: float, u_bounds, v_bounds) -> tuple[float, float]:
    """(lower, upper) of the plain envelope of w at a point (u, v)."""
    uL, uU = u_bounds
    vL, vU = v_bounds
    lo = max(uL * v + vL * u - uL * vL, uU * v + vU * u - uU * vU)
    hi = min(uU * v + vL * u - uU * vL, uL * v + vU * u - uL * vU)
    return lo, hi


def add_bilinear(
    prog: Program,
    name: str,
    u: Lin,
    v: Lin,
    u_bounds: tuple[float, float],
    v_bounds: tuple[float, float],
    pieces: int = 1,
    active: Lin | float = 1.0,
    family: str = "mccormick",
) -> tuple[Lin, dict[str, np.ndarray]]:
    """Add w ~ u v relaxed by M = `pieces` McCormick pieces over u.

    v must be zero whenever `active` is 0 (the caller enforces it, e.g. a force
    bounded by its contact binary). Returns w and the added variables (for
    inspection): ``{"beta", "u", "v", "w", "edges"}``.

    With M = 1 the envelope is written on (u, v, w) directly: four rows and
    one variable (v = 0 forces w = 0 when inactive, as u stays within its
    bounds). Only with a fractional `active` would split copies be tighter;
    they doubled the node time for no better bound (lab/notebook.md).
    """
    uL, uU = map(float, u_bounds)
    vL, vU = map(float, v_bounds)
    if not (uL <= uU and vL <= vU):
        raise ValueError(f"{name}: empty bounds u {u_bounds}, v {v_bounds}")
    M = int(pieces)
    edges = piece_edges(uL, uU, M)
    active = Lin.of(active)
    if M == 1:
        # the plain envelope on (u, v, w) itself: no copies, four rows
        wlo = min(uL * vL, uL * vU, uU * vL, uU * vU, 0.0)
        whi = max(uL * vL, uL * vU, uU * vL, uU * vU, 0.0)
        w = prog.var(f"{name}.w", (1,), wlo, whi)
        prog.le(uL * v + vL * u - uL * vL, w[0], f"{family}.envelope")
        prog.le(uU * v + vU * u - uU * vU, w[0], f"{family}.envelope")
        prog.le(w[0], uU * v + vL * u - uU * vL, f"{family}.envelope")
        prog.le(w[0], uL * v + vU * u - uL * vU, f"{family}.envelope")
        parts = {
            "beta": np.array([active], dtype=object),
            "u": np.array([Lin.of(u)], dtype=object),
            "v": np.array([Lin.of(v)], dtype=object),
            "w": w,
            "edges": edges,
        }
        return w[0], parts
    beta = prog.var(f"{name}.beta", (M,), 0.0, 1.0, binary=True)
    prog.eq(lsum(beta), active, f"{family}.pieces")
    um = prog.var(f"{name}.u", (M,), min(uL, 0.0), max(uU, 0.0))
    vm = prog.var(f"{name}.v", (M,), min(vL, 0.0), max(vU, 0.0))
    wlo = min(uL * vL, uL * vU, uU * vL, uU * vU, 0.0)
    whi = max(uL * vL, uL * vU, uU * vL, uU * vU, 0.0)
    wm = prog.var(f"{name}.w", (M,), wlo, whi)
    inactive = prog.var(f"{name}.u_off", (), min(uL, 0.0), max(uU, 0.0))
    # u when the term is off: inactive in (1 - active) [uL, uU]
    prog.le(uL * (1.0 - active), inactive, f"{family}.split")
    prog.le(inactive, uU * (1.0 - active), f"{family}.split")
    prog.eq(lsum(um) + inactive, u, f"{family}.split")
    prog.eq(lsum(vm), v, f"{family}.split")
    for m in range(M):
        a, b, bm = edges[m], edges[m + 1], beta[m]
        prog.le(a * bm, um[m], f"{family}.split")
        prog.le(um[m], b * bm, f"{family}.split")
        prog.le(vL * bm, vm[m], f"{family}.split")
        prog.le(vm[m], vU * bm, f"{family}.split")
        # envelope of piece m, homogenized by its binary
        prog.le(a * vm[m] + vL * um[m] - a * vL * bm, wm[m], f"{family}.envelope")
        prog.le(b * vm[m] + vU * um[m] - b * vU * bm, wm[m], f"{family}.envelope")
        prog.le(wm[m], b * vm[m] + vL * um[m] - b * vL * bm, f"{family}.envelope")
        prog.le(wm[m], a * vm[m] + vU * um[m] - a * vU * bm, f"{family}.envelope")
    return lsum(wm), {"beta": beta, "u": um, "v": vm, "w": wm, "edges": edges}
