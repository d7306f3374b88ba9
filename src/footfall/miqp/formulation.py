"""The mixed-integer crossing problem: contact sequence and footholds at once.

After the paper's section IV.B (Valenzuela's planar LittleDog MIQP). Side
view, x forward, z up, angles counter-clockwise. Fixed time step h [s], knots
n = 0..N-1, intervals n = 0..N-2 (forces are constant over an interval).

Variables
    c[n] = (cx, cz) COM [m], v[n] COM velocity [m/s], theta[n] pitch [rad],
    H[n] angular momentum about the COM [kg m^2/s] (counter-clockwise),
    r_i[n] foot i position [m]; region binaries z_ij[n] (one region per foot
    and knot), force generators lambda_ie[n] >= 0 [mg], torque tau[n] [mg m].

The formulation is the list :data:`FORMULATION` of small functions, one per
constraint or cost family, each documented with its math; :func:`build` runs
them in order on one :class:`~footfall.miqp.program.Program`. Every row
carries its family's tag (``region.one``, ``dynamics.momentum``, ...), and
:attr:`Crossing.parts` says which rows and cost terms each family added, so a
built program can be inspected family by family without solving it.

What decides the solve time is tightness: every variable has bounds from the
speed limits and the reach, the region and McCormick disaggregations are
convex hulls, the effort is a perspective term, and valid cuts (swing count,
ordering, travel time) tell the LP what it cannot see; the measurements
behind these choices are in lab/notebook.md.
"""

from __future__ import annotations

import itertools
import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from footfall.miqp.centroidal import CentroidalModel
from footfall.miqp.geometry import Geometry, crossing_geometry, min_swing_knots
from footfall.miqp.mccormick import add_bilinear
from footfall.miqp.program import Lin, Program, Row, lsum
from footfall.miqp.reach import ReachPolygon
from footfall.miqp.task import CrossingTask, validate
from footfall.terrain import FreeRegion, Region, Terrain


@dataclass
class Crossing:
    """A built crossing problem: the program plus what is needed to read it.

    Attributes:
        task: the request.
        geometry: ground, reach and start pose (:mod:`footfall.miqp.geometry`).
        prog: the program.
        v: variable handles by name (object arrays of affine expressions).
        bounds: precomputed bounds and constants, for tests and reporting.
        parts: per family of :data:`FORMULATION`, the rows, squares and
            perspective terms it added (index ranges into the program's lists).
        build_time: wall time of :func:`build` [s].
    """

    task: CrossingTask
    geometry: Geometry
    prog: Program
    v: dict[str, Any] = field(default_factory=dict)
    bounds: dict[str, Any] = field(default_factory=dict)
    parts: dict[str, dict[str, range]] = field(default_factory=dict)
    build_time: float = 0.0

    @property
    def model(self) -> CentroidalModel:
        return self.geometry.model

    @property
    def terrain(self) -> Terrain:
        """The task's terrain clipped to the crossing's span."""
        return self.geometry.terrain

    @property
    def contact(self) -> list[Region]:
        return self.geometry.contact

    @property
    def contact_source(self) -> list[int]:
        return self.geometry.contact_source

    @property
    def free(self) -> list[FreeRegion]:
        return self.geometry.free

    @property
    def reach(self) -> dict[str, ReachPolygon]:
        return self.geometry.reach

    @property
    def h(self) -> float:
        return self.geometry.h

    @property
    def feet(self) -> tuple[str, ...]:
        return self.geometry.feet

    def terrain_dict(self) -> dict[str, Any]:
        """The task's terrain in plan-file form (not clipped)."""
        return self.task.terrain.to_dict()

    def rows(self, family: str) -> list[Row]:
        """The linear rows one family of :data:`FORMULATION` added."""
        return [self.prog.rows[k] for k in self.parts[family]["rows"]]

    def size(self) -> dict[str, int]:
        s = self.prog.size()
        s["unfixed_binaries"] = int(
            sum(
                1 for k, b in enumerate(self.prog.binary) if b and self.prog.ub[k] > self.prog.lb[k]
            )
        )
        return s


# ------------------------------------------------------------- variables
def add_state(cr: Crossing) -> None:
    """The continuous state and its bounds (no rows).

    c[n] in the span, and with forward_only within what the speed limit
    allows: max(x0, x1 - v_max (N-1-n) h) <= cx[n] <= min(x1, x0 + v_max n h)
    [m]; cz within reach of the lowest and highest ground [m]; 0 <= vx <=
    v_max (or |vx| <= v_max), |vz| <= v_max,z [m/s]; |theta| <= max_pitch
    [rad]; |H| <= I max_pitch_rate [kg m^2/s]; r_i[n] within reach of the
    COM's range, and with forward_only also of the start and goal footholds
    at the swing speed V [m].
    """
    task, geo, prog = cr.task, cr.geometry, cr.prog
    N, h, feet = geo.knots, geo.h, geo.feet
    x0, x1 = task.start, task.goal
    s_x, s_z = geo.s_x, geo.s_z
    cx_lo = np.full(N, geo.span[0])
    cx_hi = np.full(N, geo.span[1])
    vmax = task.max_speed
    if task.forward_only:
        for n in range(N):
            cx_lo[n] = max(x0, x1 - vmax * (N - 1 - n) * h)
            cx_hi[n] = min(x1, x0 + vmax * n * h)
    zmin = min(r.height for r in geo.contact)
    zmax = max(r.height for r in geo.contact)
    # every foot is at or above the lowest ground, and (walking) one stands on
    # ground no higher than the highest: the COM is within reach of both
    cz_lo = zmin - max(s_z[f][1] for f in feet)
    cz_hi = zmax - min(s_z[f][0] for f in feet) + (0.5 if task.flight else 0.0)
    cr.v["cx"] = prog.var("cx", (N,), cx_lo, cx_hi)
    cr.v["cz"] = prog.var("cz", (N,), cz_lo, cz_hi)
    cr.v["vx"] = prog.var("vx", (N,), 0.0 if task.forward_only else -vmax, vmax)
    cr.v["vz"] = prog.var("vz", (N,), -task.max_vertical_speed, task.max_vertical_speed)
    cr.v["theta"] = prog.var("theta", (N,), -task.max_pitch, task.max_pitch)
    Hmax = geo.model.inertia * task.max_pitch_rate
    cr.v["H"] = prog.var("H", (N,), -Hmax, Hmax)
    V = task.swing_speed
    rx_lo = np.zeros((len(feet), N))
    rx_hi = np.zeros((len(feet), N))
    for i, f in enumerate(feet):
        for n in range(N):
            lo = cx_lo[n] + s_x[f][0]
            hi = cx_hi[n] + s_x[f][1]
            if task.forward_only:
                x_start = geo.start_feet[f][0]
                lo = max(lo, x_start, x1 + s_x[f][0] - V * (N - 1 - n) * h)
                hi = min(hi, x_start + V * n * h, x1 + s_x[f][1])
            rx_lo[i, n], rx_hi[i, n] = lo, hi
    cr.v["rx"] = prog.var("rx", (len(feet), N), rx_lo, rx_hi)
    cr.v["rz"] = prog.var("rz", (len(feet), N), zmin, geo.z_top)
    cr.bounds.update(
        cx_lo=cx_lo, cx_hi=cx_hi, cz_lo=cz_lo, rx_lo=rx_lo, rx_hi=rx_hi, rz=(zmin, geo.z_top)
    )


# ------------------------------------------------------------ constraints
def add_regions(cr: Crossing) -> None:
    """One region per foot and knot, and the foot inside it.

    sum_j zc_ij[n] + sum_k zf_ik[n] = 1 (``region.one``); contact[i, n] =
    sum_j zc_ij[n]. The foot is in the convex hull of the regions, written
    with one copy rho of its position per region: r_x = sum_j rho_c,j + sum_k
    rho_f,k, r_z = sum_j height_j zc_j + sum_k rho_fz,k, each copy inside its
    region scaled by its binary (x_min z <= rho <= x_max z; ``region.contact``,
    ``region.free``). Contact regions are the usable segments, free regions
    boxes above the ground [m]. Binaries of regions a foot cannot reach at a
    knot are fixed to 0; the search branches on these binaries first.
    """
    geo, prog = cr.geometry, cr.prog
    N, nf = geo.knots, len(geo.feet)
    contact, free = geo.contact, geo.free
    nc, nq = len(contact), len(free)
    rx, rz = cr.v["rx"], cr.v["rz"]
    rx_lo, rx_hi = cr.bounds["rx_lo"], cr.bounds["rx_hi"]
    rz_lo, rz_hi = cr.bounds["rz"]
    zc = prog.var("zc", (nf, nc, N), 0.0, 1.0, binary=True, priority=10)
    zf = prog.var("zf", (nf, nq, N), 0.0, 1.0, binary=True, priority=10)
    for i in range(nf):
        for n in range(N):
            for j, r in enumerate(contact):
                if r.x_max < rx_lo[i, n] - 1e-9 or r.x_min > rx_hi[i, n] + 1e-9:
                    prog.tighten(zc[i, j, n], ub=0.0)
            for k, q in enumerate(free):
                if q.x_max < rx_lo[i, n] - 1e-9 or q.x_min > rx_hi[i, n] + 1e-9:
                    prog.tighten(zf[i, k, n], ub=0.0)
    contact_on = np.empty((nf, N), dtype=object)
    for i in range(nf):
        for n in range(N):
            contact_on[i, n] = lsum(zc[i, :, n])
            prog.eq(lsum(zc[i, :, n]) + lsum(zf[i, :, n]), 1.0, "region.one")
    pc = prog.var("rho_c", (nf, nc, N), min(rx_lo.min(), 0.0), max(rx_hi.max(), 0.0))
    pfx = prog.var("rho_fx", (nf, nq, N), min(rx_lo.min(), 0.0), max(rx_hi.max(), 0.0))
    pfz = prog.var("rho_fz", (nf, nq, N), min(rz_lo, 0.0), max(rz_hi, 0.0))
    for i in range(nf):
        for n in range(N):
            prog.eq(rx[i, n], lsum(pc[i, :, n]) + lsum(pfx[i, :, n]), "region.position")
            prog.eq(
                rz[i, n],
                lsum(r.height * zc[i, j, n] for j, r in enumerate(contact)) + lsum(pfz[i, :, n]),
                "region.position",
            )
            for j, r in enumerate(contact):
                lo, hi = _clip(r.x_min, r.x_max, rx_lo[i, n], rx_hi[i, n])
                prog.le(lo * zc[i, j, n], pc[i, j, n], "region.contact")
                prog.le(pc[i, j, n], hi * zc[i, j, n], "region.contact")
            for k, q in enumerate(free):
                lo, hi = _clip(q.x_min, q.x_max, rx_lo[i, n], rx_hi[i, n])
                prog.le(lo * zf[i, k, n], pfx[i, k, n], "region.free")
                prog.le(pfx[i, k, n], hi * zf[i, k, n], "region.free")
                prog.le(q.z_min * zf[i, k, n], pfz[i, k, n], "region.free")
                prog.le(pfz[i, k, n], q.z_max * zf[i, k, n], "region.free")
    cr.v.update(zc=zc, zf=zf, contact=contact_on)


def _clip(a: float, b: float, lo: float, hi: float) -> tuple[float, float]:
    """[a, b] within [lo, hi]; a point if they do not meet (its binary is 0 anyway)."""
    a, b = max(a, lo), min(b, hi)
    if a > b:
        a = b = 0.5 * (a + b)
    return a, b


def add_boundary(cr: Crossing) -> None:
    """Start standing at rest, end at rest with both feet down (``boundary``).

    At knot 0 each foot stands under its hip on its start segment, c = (x0,
    z_stand), v = 0, theta = 0, H = 0; at knot N-1 cx = x1, v = 0, H = 0; every
    foot is down on the last two knots (the NLP's backward Euler needs the
    same contacts there).
    """
    task, geo, prog, v = cr.task, cr.geometry, cr.prog, cr.v
    N = geo.knots
    for i, f in enumerate(geo.feet):
        fx, fz, j = geo.start_feet[f]
        prog.tighten(v["zc"][i, j, 0], lb=1.0)
        prog.tighten(v["rx"][i, 0], lb=fx, ub=fx)
        prog.tighten(v["rz"][i, 0], lb=fz, ub=fz)
        prog.add(v["contact"][i, N - 1], 1.0, 1.0, "boundary")
        prog.add(v["contact"][i, N - 2], 1.0, 1.0, "boundary")
    for var, val in (
        (v["cx"][0], task.start),
        (v["cz"][0], geo.z_stand),
        (v["vx"][0], 0.0),
        (v["vz"][0], 0.0),
        (v["theta"][0], 0.0),
        (v["H"][0], 0.0),
        (v["cx"][N - 1], task.goal),
        (v["vx"][N - 1], 0.0),
        (v["vz"][N - 1], 0.0),
        (v["H"][N - 1], 0.0),
    ):
        prog.tighten(var, lb=val, ub=val)


def add_friction_cone(cr: Crossing) -> None:
    """Contact forces in the friction cone, zero off the ground (``force.contact``).

    f_i[n] = lambda_i0 (mu, 1) + lambda_i1 (-mu, 1) with lambda >= 0 [mg] (the
    cone's two generators), and lambda_i0 + lambda_i1 <= F contact[i, n]: a
    normal force of at most F = max_force body weights, none in swing. Forces
    are variables in body weights and torques in mg m, which keeps the LP's
    coefficients within a few decades of 1.
    """
    task, geo, prog = cr.task, cr.geometry, cr.prog
    N, nf = geo.knots, len(geo.feet)
    Fh, mu = task.max_force, task.friction
    contact_on = cr.v["contact"]
    lam = prog.var("lambda", (nf, 2, N - 1), 0.0, Fh)  # [mg]
    gens = np.array([[mu, 1.0], [-mu, 1.0]])  # cone generators e_0, e_1 (x, z)
    for i in range(nf):
        for n in range(N - 1):
            prog.le(lam[i, 0, n] + lam[i, 1, n], Fh * contact_on[i, n], "force.contact")
    fx = np.empty((nf, N - 1), dtype=object)
    fz = np.empty((nf, N - 1), dtype=object)
    for i in range(nf):
        for n in range(N - 1):
            fx[i, n] = gens[0, 0] * lam[i, 0, n] + gens[1, 0] * lam[i, 1, n]
            fz[i, n] = lam[i, 0, n] + lam[i, 1, n]
    mg = geo.model.mass * geo.model.gravity
    cr.v.update(lam=lam, fx=fx, fz=fz)
    cr.bounds.update(F=task.max_force * mg, force_unit=mg, torque_unit=mg, generators=gens)


def add_linear_dynamics(cr: Crossing) -> None:
    """Semi-implicit Euler of the COM (``dynamics.momentum``, ``dynamics.position``).

    v[n+1] - v[n] = g h (sum_i f_i[n] / mg - (0, 1)) [m/s] and c[n+1] = c[n] +
    h v[n+1] [m]: the convention of the gait NLP.
    """
    geo, prog, v = cr.geometry, cr.prog, cr.v
    g, h = geo.model.gravity, geo.h
    for n in range(geo.knots - 1):
        prog.eq(v["vx"][n + 1] - v["vx"][n], (g * h) * lsum(v["fx"][:, n]), "dynamics.momentum")
        prog.eq(
            v["vz"][n + 1] - v["vz"][n], (g * h) * (lsum(v["fz"][:, n]) - 1.0), "dynamics.momentum"
        )
        prog.eq(v["cx"][n + 1], v["cx"][n] + h * v["vx"][n + 1], "dynamics.position")
        prog.eq(v["cz"][n + 1], v["cz"][n] + h * v["vz"][n + 1], "dynamics.position")


def add_torque(cr: Crossing) -> None:
    """The bilinear torque terms, relaxed by McCormick envelopes (``mccormick.*``).

    The torque of a foot's force is (r_i - c) x f_i = sum_e lambda_ie a_ie with
    the arm a_ie = s_x - e_ex s_z, s = r_i - c [m] (the paper's eq. 18 written
    in the two cone generators). Each product w_ie ~ lambda_ie a_ie [mg m] is
    relaxed by M = ``partitions`` McCormick pieces over a_ie (eq. 19, the
    convex hull of the pieces; :mod:`footfall.miqp.mccormick`), switched off
    with the foot's contact. Also the torque variable tau[n], |tau| <= 0.6 F.
    """
    task, geo, prog, v = cr.task, cr.geometry, cr.prog, cr.v
    N, nf, feet = geo.knots, len(geo.feet), geo.feet
    Fh = task.max_force
    gens = cr.bounds["generators"]
    arm_dir = [np.array([1.0, -gens[e, 0]]) for e in range(2)]  # a = s_x - e_x s_z
    arm_b = {(f, e): geo.arm_bounds(f, task.max_pitch, arm_dir[e]) for f in feet for e in range(2)}
    w = np.empty((nf, 2, N - 1), dtype=object)
    arms = np.empty((nf, 2, N - 1), dtype=object)
    mcc: dict[tuple[int, int, int], dict] = {}
    tau = prog.var("tau", (N - 1,), -2 * Fh * 0.3, 2 * Fh * 0.3)  # [mg m]
    rx, rz, cx, cz = v["rx"], v["rz"], v["cx"], v["cz"]
    for i, f in enumerate(feet):
        for e in range(2):
            for n in range(N - 1):
                arm = arm_dir[e][0] * (rx[i, n] - cx[n]) + arm_dir[e][1] * (rz[i, n] - cz[n])
                arms[i, e, n] = arm
                w[i, e, n], mcc[(i, e, n)] = add_bilinear(
                    prog,
                    f"mc[{f},{e},{n}]",
                    arm,
                    v["lam"][i, e, n],
                    arm_b[(f, e)],
                    (0.0, Fh),
                    pieces=task.partitions,
                    active=v["contact"][i, n],
                    family="mccormick",
                )
    v.update(w=w, arms=arms, tau=tau, mccormick=mcc)
    cr.bounds["arm"] = arm_b


def add_angular_dynamics(cr: Crossing) -> None:
    """The net torque and the pitch dynamics (``torque``, ``dynamics.angular``).

    tau[n] = sum_ie w_ie[n] [mg m]; H[n+1] = H[n] + h mg tau[n] [kg m^2/s];
    theta[n+1] = theta[n] + h H[n+1] / I [rad] (semi-implicit Euler).
    """
    geo, prog, v = cr.geometry, cr.prog, cr.v
    h, inertia = geo.h, geo.model.inertia
    mg = geo.model.mass * geo.model.gravity
    H, th, tau, w = v["H"], v["theta"], v["tau"], v["w"]
    for n in range(geo.knots - 1):
        prog.eq(tau[n], lsum(w[:, :, n].ravel()), "torque")
        prog.eq(H[n + 1], H[n] + (h * mg) * tau[n], "dynamics.angular")
        prog.eq(th[n + 1], th[n] + (h / inertia) * H[n + 1], "dynamics.angular")


def add_reach(cr: Crossing) -> None:
    """Each foot within its leg's reach (``reach``).

    u_i[n] = r_i - hip_i(c, theta) in the leg's reach polygon A u <= b [m]
    (:func:`footfall.miqp.geometry.leg_reach`), with the hip c + R(theta) d_i
    linearised at theta = 0: u = r - c - d - theta J d.
    """
    geo, prog, v = cr.geometry, cr.prog, cr.v
    N, nf = geo.knots, len(geo.feet)
    u = np.empty((nf, 2, N), dtype=object)  # foot - hip, linearised in pitch
    for i, f in enumerate(geo.feet):
        d, Jd = geo.hips[f]
        for n in range(N):
            ux = v["rx"][i, n] - v["cx"][n] - d[0] - Jd[0] * v["theta"][n]
            uz = v["rz"][i, n] - v["cz"][n] - d[1] - Jd[1] * v["theta"][n]
            u[i, 0, n], u[i, 1, n] = ux, uz
            for a, b in zip(geo.reach[f].A, geo.reach[f].b):
                prog.add(a[0] * ux + a[1] * uz, -np.inf, b, "reach")
    v["u"] = u


def add_foot_motion(cr: Crossing) -> None:
    """No slip in stance, bounded speed in swing (``slip``, ``swing``).

    |r_x[n+1] - r_x[n]| <= V h (2 - contact[n] - contact[n+1]) [m]: a foot
    down at both knots does not move, one that swings moves at most V h per
    interval; 0 <= dr_x <= V h with forward_only (else |dr_x| <= V h), and
    |dr_z| <= V h.
    """
    task, geo, prog, v = cr.task, cr.geometry, cr.prog, cr.v
    V, h = task.swing_speed, geo.h
    rx, rz, contact_on = v["rx"], v["rz"], v["contact"]
    for i in range(len(geo.feet)):
        for n in range(geo.knots - 1):
            dx = rx[i, n + 1] - rx[i, n]
            dz = rz[i, n + 1] - rz[i, n]
            both = 2.0 - contact_on[i, n] - contact_on[i, n + 1]
            prog.le(dx, V * h * both, "slip")
            prog.le(-dx, V * h * both, "slip")
            prog.add(dx, 0.0 if task.forward_only else -V * h, V * h, "swing")
            prog.add(dz, -V * h, V * h, "swing")


def add_walking(cr: Crossing) -> None:
    """At least one foot down at every knot, unless flight is allowed (``walk``):
    sum_i contact[i, n] >= 1."""
    if cr.task.flight:
        return
    for n in range(cr.geometry.knots):
        cr.prog.add(lsum(cr.v["contact"][:, n]), 1.0, np.inf, "walk")


def add_foot_spread(cr: Crossing) -> None:
    """Optional: |r_x,i[n] - r_x,j[n]| <= max_foot_spread [m] for every pair
    of feet and knot (``spread``); short steps."""
    d = cr.task.max_foot_spread
    if d is None:
        return
    rx = cr.v["rx"]
    for n in range(cr.geometry.knots):
        for i, j in itertools.combinations(range(len(cr.geometry.feet)), 2):
            cr.prog.add(rx[i, n] - rx[j, n], -d, d, "spread")


def add_com_above_feet(cr: Crossing) -> None:
    """Optional: cz[n] - r_z,i[n] >= min_com_above_feet [m] for every foot
    down at knot n (``com_above_feet``); for a foot in swing the row relaxes
    to the bounds of cz - r_z (big-M with the tightest M the bounds allow)."""
    zc_min = cr.task.min_com_above_feet
    if zc_min is None:
        return
    v = cr.v
    slack = zc_min - (cr.bounds["cz_lo"] - cr.bounds["rz"][1])
    for i in range(len(cr.geometry.feet)):
        for n in range(cr.geometry.knots):
            cr.prog.add(
                v["cz"][n] - v["rz"][i, n] + slack * (1.0 - v["contact"][i, n]),
                zc_min,
                np.inf,
                "com_above_feet",
            )


def add_timing(cr: Crossing) -> None:
    """Minimum swing and stance durations in knots (``timing``): lifted at n
    (c[n-1] - c[n] = 1) means still off at n + k for k < min_swing_knots,
    c[n-1] - c[n] + c[n+k] <= 1; landed at n means still down at n + k for
    k < min_stance_knots, c[n] - c[n-1] - c[n+k] <= 0."""
    task, prog = cr.task, cr.prog
    N = cr.geometry.knots
    for i in range(len(cr.geometry.feet)):
        c = cr.v["contact"][i]
        for n in range(1, N):
            for k in range(1, task.min_swing_knots):
                if n + k <= N - 1:
                    prog.add(c[n - 1] - c[n] + c[n + k], -np.inf, 1.0, "timing")
            for k in range(1, task.min_stance_knots):
                if n + k <= N - 1:
                    prog.add(c[n] - c[n - 1] - c[n + k], -np.inf, 0.0, "timing")


def add_handover(cr: Crossing) -> None:
    """Hand-overs of K = handover_knots intervals (``handover``): a foot
    lifted at n (c_i[n-1] - c_i[n] = 1) has every other foot down at n-1-k
    for k = 0..K, so the K intervals before the lift-off have both feet down
    at both ends; no lift-off in the first K knots, which have no such
    intervals before them."""
    K = cr.task.handover_knots
    if not K:
        return
    prog, contact_on = cr.prog, cr.v["contact"]
    nf, N = len(cr.geometry.feet), cr.geometry.knots
    for i in range(nf):
        for n in range(1, N):
            lift = contact_on[i, n - 1] - contact_on[i, n]
            if n - 1 - K < 0:
                prog.add(lift, -np.inf, 0.0, "handover")
                continue
            for j in (j for j in range(nf) if j != i):
                for k in range(K + 1):
                    prog.add(lift - contact_on[j, n - 1 - k], -np.inf, 0.0, "handover")


def add_swing_count(cr: Crossing) -> None:
    """A valid cut on the number of swing knots per foot (``swing.count``).

    Each knot in swing lets a foot move at most 2 V h (the intervals on either
    side), so a foot that must travel D needs ceil(D / (2 V h)) swing knots;
    with forward_only, at least :func:`~footfall.miqp.geometry.min_swing_knots`,
    which also knows that a foot cannot land in a gap: sum_n (1 - contact[i,
    n]) >= k_i. The LP relaxation alone knows only D / (2 V h).
    """
    task, geo, prog = cr.task, cr.geometry, cr.prog
    N, h, V = geo.knots, geo.h, task.swing_speed
    min_swings = {}
    for i, f in enumerate(geo.feet):
        x_start = geo.start_feet[f][0]
        travel = (task.goal + geo.s_x[f][0]) - x_start if task.forward_only else 0.0
        k = int(math.ceil(travel / (2 * V * h) - 1e-6)) if travel > 0 else 0
        if task.forward_only:
            goal = (task.goal + geo.s_x[f][0], task.goal + geo.s_x[f][1])
            fewest = min_swing_knots(x_start, goal, geo.contact, V * h, task.min_swing_knots, N - 2)
            k = max(k, fewest)
        min_swings[f] = k
        if k > 0:
            swing = lsum(1.0 - cr.v["contact"][i, n] for n in range(N))
            prog.add(swing, k, np.inf, "swing.count")
    cr.bounds["min_swings"] = min_swings


def add_ordering(cr: Crossing) -> None:
    """Valid cuts of a forward crossing (``order.regions``, ``order.travel``).

    With forward_only and several contact segments: reached_ij[n] in [0, 1]
    is nondecreasing in n, at least sum_{j' >= j} zc_ij'[n], and at most
    1 - sum_{j' < j} zc_ij'[n], so a foot never returns to a segment behind
    one it stood on. Always: a foot on segment j at knot n needs ceil(dist /
    (V h)) intervals to reach segment j', zc_ij[n] + zc_ij'[n + dn] <= 1 for
    shorter dn (the LP relaxation can blend a foot across a gap).
    """
    task, geo, prog = cr.task, cr.geometry, cr.prog
    N, nf, contact = geo.knots, len(geo.feet), geo.contact
    nc = len(contact)
    zc = cr.v["zc"]
    if task.forward_only and nc > 1:
        reached = prog.var("reached", (nf, nc, N), 0.0, 1.0)
        for i in range(nf):
            for j in range(1, nc):
                for n in range(N):
                    prog.le(lsum(zc[i, j:, n]), reached[i, j, n], "order.regions")
                    if n > 0:
                        prog.le(reached[i, j, n - 1], reached[i, j, n], "order.regions")
                    prog.le(lsum(zc[i, :j, n]), 1.0 - reached[i, j, n], "order.regions")
    step = task.swing_speed * geo.h
    for i in range(nf):
        for j, a in enumerate(contact):
            for jj, b in enumerate(contact):
                if jj == j:
                    continue
                dist = max(b.x_min - a.x_max, a.x_min - b.x_max, 0.0)
                k = int(math.ceil(dist / step - 1e-9))
                for n in range(N):
                    for dn in range(1, min(k, N - n)):
                        a_n, b_n = zc[i, j, n], zc[i, jj, n + dn]
                        if prog.ub[_index(a_n)] > 0 and prog.ub[_index(b_n)] > 0:
                            prog.add(a_n + b_n, -np.inf, 1.0, "order.travel")


def _index(v: Lin) -> int:
    (k,) = v.terms
    return k


def add_switches(cr: Crossing) -> None:
    """Optional lift-off count (``switches``): liftoff_i[n] >= contact[i, n] -
    contact[i, n+1] in [0, 1], sum_n liftoff_i[n] <= max_switches, and a
    linear cost of weights.switches per lift-off; only when either is set."""
    task, prog = cr.task, cr.prog
    cr.v["liftoff"] = None
    if task.max_switches is None and task.weights.switches <= 0:
        return
    nf, N = len(cr.geometry.feet), cr.geometry.knots
    contact_on = cr.v["contact"]
    liftoff = prog.var("liftoff", (nf, N - 1), 0.0, 1.0)
    for i in range(nf):
        for n in range(N - 1):
            prog.le(contact_on[i, n] - contact_on[i, n + 1], liftoff[i, n], "switches")
        if task.max_switches is not None:
            prog.add(lsum(liftoff[i, :]), -np.inf, task.max_switches, "switches")
    prog.add_linear_cost(task.weights.switches * lsum(liftoff.ravel()))
    cr.v["liftoff"] = liftoff


# ------------------------------------------------------------------ costs
# All terms are dimensionless; the weights are :class:`~footfall.miqp.task.CostWeights`.
def add_support_cost(cr: Crossing) -> None:
    """Optional linear cost: weights.support per foot and knot off the ground,
    sum_in (1 - contact[i, n])."""
    W = cr.task.weights
    if W.support:
        nf, N = len(cr.geometry.feet), cr.geometry.knots
        swing = lsum((1.0 - cr.v["contact"][i, n]) for i in range(nf) for n in range(N))
        cr.prog.add_linear_cost(W.support * swing)


def add_effort(cr: Crossing) -> None:
    """Effort: weights.effort sum_in |lambda_i[n]|^2 / contact[i, n] [-]
    (``cost.effort``), the perspective of the squared force in body weights:
    exact for integer contact, and the convex hull of one knot's {swing, no
    force} or {stance, |lambda|^2} when the contact is fractional."""
    lam, contact_on = cr.v["lam"], cr.v["contact"]
    for i in range(len(cr.geometry.feet)):
        for n in range(cr.geometry.knots - 1):
            parts = [lam[i, 0, n], lam[i, 1, n]]
            cr.prog.add_perspective(parts, contact_on[i, n], cr.task.weights.effort, "cost.effort")


def add_smoothness(cr: Crossing) -> None:
    """Smoothness: weights.acceleration sum_n |dv[n] / (g h)|^2 (COM
    acceleration in g; ``cost.acceleration``) and weights.swing sum_in
    |dr_i[n] / (V h)|^2 (foot speed in V; ``cost.swing``) [-]."""
    task, geo, prog, v = cr.task, cr.geometry, cr.prog, cr.v
    W, g, h, V = task.weights, geo.model.gravity, geo.h, task.swing_speed
    # the ranges follow from the swing-speed rows; they only place the solver's tangent cuts
    step_x = (0.0 if task.forward_only else -1.0, 1.0)
    for n in range(geo.knots - 1):
        for c in ("vx", "vz"):
            dv = (v[c][n + 1] - v[c][n]) / (g * h)
            prog.add_square(dv, W.acceleration, "cost.acceleration")
        for i in range(len(geo.feet)):
            dx = (v["rx"][i, n + 1] - v["rx"][i, n]) / (V * h)
            prog.add_square(dx, W.swing, "cost.swing", values=step_x)
            dz = (v["rz"][i, n + 1] - v["rz"][i, n]) / (V * h)
            prog.add_square(dz, W.swing, "cost.swing", values=(-1.0, 1.0))


def add_posture(cr: Crossing) -> None:
    """Posture [-]: weights.leg sum_in ((u_z - u0_z) / L)^2, the leg's
    extension against its standing one u0 (L: its reach), which pulls a
    straight leg's foot onto its arc and keeps the reach error small
    (``cost.leg``); weights.pitch sum_n (theta / max_pitch)^2 (``cost.pitch``);
    weights.angular_momentum sum_n (H / (I max_pitch_rate))^2
    (``cost.angular_momentum``)."""
    task, geo, prog, v = cr.task, cr.geometry, cr.prog, cr.v
    W = task.weights
    Hmax = geo.model.inertia * task.max_pitch_rate
    for n in range(geo.knots):
        for i, f in enumerate(geo.feet):
            reach = geo.reach[f]
            L, u0 = reach.length, reach.nominal[1]
            uz_lo, uz_hi = reach.support((0.0, 1.0))
            # u_z within the reach polygon, give or take the pitch linearisation
            slack = abs(geo.hips[f][1][1]) * task.max_pitch
            prog.add_square(
                (v["u"][i, 1, n] - u0) / L,
                W.leg,
                "cost.leg",
                values=((uz_lo - slack - u0) / L, (uz_hi + slack - u0) / L),
            )
        if task.max_pitch > 0:
            prog.add_square(v["theta"][n] / task.max_pitch, W.pitch, "cost.pitch")
        prog.add_square(v["H"][n] / Hmax, W.angular_momentum, "cost.angular_momentum")


#: The formulation, in the order the families are added. A family's name is
#: its function's without ``add_``.
FORMULATION: tuple[Callable[[Crossing], None], ...] = (
    add_state,
    add_regions,
    add_boundary,
    add_friction_cone,
    add_linear_dynamics,
    add_torque,
    add_angular_dynamics,
    add_reach,
    add_foot_motion,
    add_walking,
    add_foot_spread,
    add_com_above_feet,
    add_timing,
    add_handover,
    add_swing_count,
    add_ordering,
    add_switches,
    add_support_cost,
    add_effort,
    add_smoothness,
    add_posture,
)
FAMILIES = tuple(f.__name__.removeprefix("add_") for f in FORMULATION)


def build(task: CrossingTask) -> Crossing:
    """Build the mixed-integer program for a crossing (no solving).

    Raises InfeasibleCrossingError when a simple geometric check shows that
    the request cannot be met (a gap wider than the feet can straddle)."""
    t0 = time.perf_counter()
    validate(task)
    cr = Crossing(task=task, geometry=crossing_geometry(task), prog=Program())
    cr.bounds.update(
        s_x=cr.geometry.s_x,
        s_z=cr.geometry.s_z,
        z_stand=cr.geometry.z_stand,
        start_feet=cr.geometry.start_feet,
    )
    prog = cr.prog
    for family, add in zip(FAMILIES, FORMULATION):
        before = (len(prog.rows), len(prog.squares), len(prog.perspectives))
        add(cr)
        after = (len(prog.rows), len(prog.squares), len(prog.perspectives))
        kinds = ("rows", "squares", "perspectives")
        cr.parts[family] = {key: range(a, b) for key, a, b in zip(kinds, before, after)}
    cr.build_time = time.perf_counter() - t0
    return cr
