"""The mixed-integer crossing problem: contact sequence and footholds at once.

After the paper's section IV.B (Valenzuela's planar LittleDog MIQP). Side
view, x forward, z up, angles counter-clockwise. Fixed time step h, knots
n = 0..N-1, intervals n = 0..N-2 (forces are constant over an interval).

Variables
    c[n] = (cx, cz) COM [m], v[n] COM velocity [m/s], theta[n] pitch [rad],
    H[n] angular momentum about the COM [kg m^2/s] (counter-clockwise),
    r_i[n] foot i position [m]; region binaries z_ij[n] (one region per foot
    and knot), force generators lambda_ie[n] >= 0 [mg].

Constraint families (the ``family`` tags of the rows; see :func:`build`)
    region.*      one region per foot and knot; the foot inside it, written as
                  the convex hull of the regions (perspective) or with big-M.
                  Contact regions are the terrain's segments (shrunk by a
                  margin), free regions are boxes above the ground.
    force.*       friction cone f = lambda_0 (mu, 1) + lambda_1 (-mu, 1),
                  lambda >= 0, f_z <= F * contact: zero force off the ground.
                  (Forces are variables in body weights mg, torques in mg m.)
    dynamics.*    m (v[n+1] - v[n]) = h (sum_i f_i[n] + m g),
                  c[n+1] = c[n] + h v[n+1],
                  H[n+1] = H[n] + h tau[n],  theta[n+1] = theta[n] + h H[n+1] / I
                  (semi-implicit Euler, the convention of the gait NLP).
    torque        tau[n] = sum_ie w_ie[n], w_ie ~ lambda_ie[n] a_ie[n] with the
                  arm a_ie = (r_i - c) x e_e = s_x - e_ex s_z (eq. 18 written in
                  the two cone generators), relaxed by McCormick envelopes over
                  M pieces of a_ie (eq. 19; mccormick.*).
    reach         r_i - hip_i(c, theta) in the convex hull of the leg's arc of
                  world angles |alpha| <= max_leg_angle; the hip is
                  c + R(theta) d_i, linearised at theta = 0. With
                  max_leg_angle + max_pitch <= the joint limit the hip angle
                  stays within its limit.
    slip          |r_i[n+1] - r_i[n]|_x <= V h (2 - contact[n] - contact[n+1]):
                  no slip while in contact, swing speed <= V otherwise; |dz| <= V h.
    walk          at least one foot in contact at every knot (unless flight).
    com_height    optional: cz - r_z >= min_com_height for every stance foot.
    spread        optional: |r_x,i - r_x,j| <= max_foot_spread.
    timing        optional minimum swing and stance durations in knots.
    handover      optional: a foot lifts off only after some intervals of
                  double support (rigid contact must unload it first).
    swing.count   each swing knot moves a foot at most 2 V h, so a foot that
                  must travel D needs ceil(D / (2 V h)) of them; with
                  `strengthen`, the count of :func:`min_swing_knots`, which
                  also knows that a foot cannot land in a gap (valid cuts).
    order.*       (forward crossings) feet and COM never move back, a foot
                  never returns to a contact region behind the one it stood
                  on, and it needs ceil(dist / (V h)) intervals between two
                  regions (valid cuts).
    boundary      start standing at rest, end at rest with both feet down.

Tightness (what decides the solve time): every variable has bounds from the
speed limits and the reach (binaries of regions out of reach at a knot are
fixed to 0), the region and McCormick disaggregations are convex hulls, the
effort is a perspective term, and the valid cuts above. The solver backend
gives the node LPs dense tangent cuts of every square and perspective term
(:mod:`footfall.miqp.solvers`): that, more than any cut here, is what made
N = 14-16 solvable. What remains loose is inherent to time-indexed contact:
the LP relaxation is a blend of schedules, a fraction of swing at every knot
with the stance feet creeping along. Each knot's part of it is exact (the
perspective is the convex hull of one knot's disjunction), but a single
schedule has to lower the COM in single support to share the load, and pays
for that in effort, acceleration and leg posture, while the blend keeps the
COM level for free. Measured at N = 20 on the gap: root bound 5.63-5.69
against an optimum of about 6.03; effort 5.81 in the best plan against 5.67
in the relaxation, the posture and smoothness terms 0.23 against 0.01.

Measured and not kept (N = 14-20, gap terrain; numbers in the benchmark's
docstring): the convex hull of each interval's disjunction over the number of
feet down (effort and acceleration split by support count: +0.4% root bound,
a twice larger LP), explicit contact binaries branched first, integer
cumulative swing counts branched first, contacts that switch only every
second knot and minimum swing/stance of 2 knots (a higher optimum and no
tighter bound), SCIP settings (nonlinear separation at every node,
separation rounds, node selection, presolve off), and a separator adding
exact tangents at every node (tighter, but slower nodes than static cuts).
SCIP 10's diving heuristics crash on this model and are switched off.

Cost (all terms dimensionless, weights in :class:`CostWeights`)
    effort        sum |lambda / mg|^2, as a perspective term |lambda|^2 / contact
                  (exact for integer contact, much tighter when fractional),
    smoothness    COM acceleration in g, swing-foot speed in V,
    posture       leg length (u_z + L)/L (pulls feet onto the leg's arc, which
                  keeps the reach error small), pitch, angular momentum,
    switches      optional linear cost per lift-off, optional cap; optional
                  linear cost per foot-knot off the ground (support).
"""

from __future__ import annotations

import itertools
import math
import time
from dataclasses import asdict, dataclass, field, replace
from typing import Any

import numpy as np

from footfall.errors import FootfallError, ParameterError
from footfall.miqp.centroidal import CentroidalModel
from footfall.miqp.mccormick import add_bilinear
from footfall.miqp.program import Lin, Program, lsum
from footfall.miqp.reach import ReachPolygon, arc_hull
from footfall.terrain import FreeRegion, Region, Terrain, get_terrain


class InfeasibleCrossingError(FootfallError):
    """No crossing exists for the request (e.g. a gap wider than any stride)."""


@dataclass(frozen=True)
class CostWeights:
    """Weights of the dimensionless cost terms (see the module docstring).

    The effort dominates on purpose: its LP relaxation is tight to a few
    percent, while the small posture and smoothness terms are nearly free in
    the relaxation (a creeping stance foot keeps the legs vertical), so every
    unit of their weight is almost all optimality gap. Measured on the gap
    terrain at N = 20 after 60 s, with the previous solver form (one cone for
    the squares): these defaults 9.7% gap, reach error 17 mm; leg 0.05,
    acceleration 0.02, pitch and angular momentum 0.01: 6.1%, 36 mm; effort
    only: 4.7%, 39 mm. (Effort only, now: 1.7% after 90 s; its root gap is
    1.7%, against about 6% with the defaults.)
    """

    effort: float = 1.0  # sum over feet and intervals of |lambda / mg|^2
    acceleration: float = 0.05  # sum of |dv / (g h)|^2
    swing: float = 0.001  # sum of |dr / (V h)|^2
    leg: float = 0.1  # sum of ((u_z + L) / L)^2, leg extension
    pitch: float = 0.02  # sum of (theta / max_pitch)^2
    angular_momentum: float = 0.02  # sum of (H / (I * max_pitch_rate))^2
    switches: float = 0.0  # per lift-off (linear)
    support: float = 0.0  # per foot and knot off the ground (linear)


@dataclass(frozen=True)
class CrossingTask:
    """Everything that defines a crossing problem.

    Attributes:
        terrain: the ground.
        start: COM x at the start [m]; the robot stands there at rest.
        goal: COM x at the end [m]; the robot ends at rest with both feet down.
        knots: number of knots N.
        duration: total time [s]; default (goal - start) / speed.
        speed: nominal mean speed used for the default duration [m/s].
        partitions: McCormick pieces M per bilinear term (1 = plain envelope).
        friction: Coulomb coefficient mu.
        clearance: swing feet at least this high above the ground [m].
        foot_margin: stance feet at least this far inside a segment's ends [m].
        max_force: normal force bound per foot, in body weights [mg].
        max_pitch: |pitch| bound [rad].
        max_pitch_rate: |pitch rate| bound, as |H| <= I * rate [rad/s].
        max_leg_angle: world-frame leg angle bound of the reach relaxation [rad].
        swing_speed: foot speed bound V in swing [m/s].
        max_speed: COM speed bound, forward [m/s].
        max_vertical_speed: COM vertical speed bound [m/s].
        max_foot_spread: |front foot x - back foot x| at most this at every
            knot [m], or None. The reach hull allows up to about 0.35 m; a
            rigid-contact refine needs shorter steps (about 0.15 m), and a
            bound on the spread is what keeps the steps short.
        min_com_height: the COM at least this high above every stance foot
            [m], or None. The reach hull alone lets it down to about 0.045 m
            on 0.1 m legs, lower than the exact model's NLP allows (0.06-0.07
            m): set it to the refining NLP's bound.
        flight: allow knots with both feet off the ground.
        region_formulation: "hull" (perspective, default) or "bigm".
        forward_only: feet and COM never move backward (valid for a crossing
            with goal > start; adds strong ordering cuts).
        max_switches: cap on lift-offs per foot, or None.
        min_swing_knots: a foot that lifts off stays off this many knots.
        min_stance_knots: a foot that lands stays down this many knots
            (both: 1 = no constraint; 2-3 gives swings the exact multibody
            model can follow when h is small).
        handover_knots: a foot lifts off only after both feet have stood
            together for this many intervals (0 = no constraint). Rigid
            contact needs 1 or more: a foot must unload before it leaves
            the ground, over an interval with both feet down, or the
            refining NLP with ``force_gating="both"`` has nothing to push
            with (see :mod:`footfall.gaits`, the amble).
        perspective_effort: write the effort cost as a perspective term.
        strengthen: the gap-aware swing count (:func:`min_swing_knots`) and
            the compact M = 1 McCormick envelope (same set at integer points,
            half the rows); False builds the previous formulation, kept for
            the benchmark's baseline.
        tangents: tangent lines of the reach polygon.
        weights: cost weights.
        robot: robot registry name.
    """

    terrain: Terrain
    start: float = 0.0
    goal: float = 0.5
    knots: int = 10
    duration: float | None = None
    speed: float = 0.3
    partitions: int = 1
    friction: float = 1.0
    clearance: float = 0.01
    foot_margin: float = 0.01
    max_force: float = 2.0
    max_pitch: float = 0.3
    max_pitch_rate: float = 3.0
    max_leg_angle: float = 0.9
    swing_speed: float = 1.0
    max_speed: float = 1.0
    max_vertical_speed: float = 0.5
    max_foot_spread: float | None = None
    min_com_height: float | None = None
    flight: bool = False
    region_formulation: str = "hull"
    forward_only: bool = True
    max_switches: int | None = None
    min_swing_knots: int = 1
    min_stance_knots: int = 1
    handover_knots: int = 0
    perspective_effort: bool = True
    strengthen: bool = True
    tangents: int = 7
    weights: CostWeights = field(default_factory=CostWeights)
    robot: str = "planar_littledog"

    @property
    def total_time(self) -> float:
        if self.duration is not None:
            return float(self.duration)
        return max(abs(self.goal - self.start) / self.speed, 0.5)

    @property
    def time_step(self) -> float:
        return self.total_time / (self.knots - 1)

    def to_dict(self) -> dict[str, Any]:
        d = asdict(self)
        d["terrain"] = self.terrain.name
        d["duration"] = self.total_time
        d["time_step"] = self.time_step
        return d


def make_task(terrain: str | Terrain = "gap", **settings) -> CrossingTask:
    """A validated :class:`CrossingTask`; start and goal default to the
    terrain's suggested crossing. Bad settings raise ParameterError."""
    terrain = get_terrain(terrain)
    weights = settings.pop("weights", None)
    if isinstance(weights, dict):
        unknown = set(weights) - set(CostWeights.__dataclass_fields__)
        if unknown:
            raise ParameterError(
                f"unknown cost weight(s) {sorted(unknown)}; known: "
                f"{', '.join(CostWeights.__dataclass_fields__)}"
            )
        weights = CostWeights(**weights)
    if settings.get("start") is None:
        settings["start"] = terrain.start if terrain.start is not None else 0.0
    if settings.get("goal") is None:
        settings["goal"] = terrain.goal if terrain.goal is not None else settings["start"] + 0.4
    unknown = set(settings) - set(CrossingTask.__dataclass_fields__)
    if unknown:
        raise ParameterError(
            f"unknown crossing setting(s) {sorted(unknown)}; known: "
            f"{', '.join(sorted(f for f in CrossingTask.__dataclass_fields__ if f != 'terrain'))}"
        )
    task = CrossingTask(terrain=terrain, **settings)
    if weights is not None:
        task = replace(task, weights=weights)
    validate(task)
    return task


def validate(task: CrossingTask) -> None:
    def positive(name, value, strict=True):
        ok = math.isfinite(value) and (value > 0 if strict else value >= 0)
        if not ok:
            raise ParameterError(f"{name} must be {'positive' if strict else '>= 0'}, got {value}")

    if not isinstance(task.knots, int) or task.knots < 4:
        raise ParameterError(f"knots must be an integer >= 4, got {task.knots!r}")
    if not isinstance(task.partitions, int) or task.partitions < 1:
        raise ParameterError(f"partitions M must be an integer >= 1, got {task.partitions!r}")
    for name in (
        "speed",
        "friction",
        "max_force",
        "max_pitch_rate",
        "swing_speed",
        "max_speed",
        "max_vertical_speed",
        "max_leg_angle",
    ):
        positive(name, float(getattr(task, name)))
    for name in ("clearance", "foot_margin", "max_pitch"):
        positive(name, float(getattr(task, name)), strict=False)
    if task.duration is not None:
        positive("duration", float(task.duration))
    for name, value in asdict(task.weights).items():
        positive(f"cost weight {name}", float(value), strict=False)
    for name in ("start", "goal"):
        if not math.isfinite(float(getattr(task, name))):
            raise ParameterError(f"{name} must be a finite position [m]")
    if task.region_formulation not in ("hull", "bigm"):
        raise ParameterError(
            f"region_formulation must be 'hull' or 'bigm', got {task.region_formulation!r}"
        )
    if task.forward_only and task.goal < task.start:
        raise ParameterError(
            f"goal ({task.goal} m) is behind start ({task.start} m); forward_only crossings "
            "need goal >= start (set forward_only=False to walk backwards)"
        )
    for name in ("min_swing_knots", "min_stance_knots"):
        value = getattr(task, name)
        if not isinstance(value, int) or not 1 <= value <= task.knots - 2:
            raise ParameterError(f"{name} must be an integer in [1, knots - 2], got {value!r}")
    if not isinstance(task.handover_knots, int) or not 0 <= task.handover_knots <= task.knots - 3:
        raise ParameterError(
            f"handover_knots must be an integer in [0, knots - 3], got {task.handover_knots!r}"
        )
    if task.min_com_height is not None and not (
        math.isfinite(task.min_com_height) and 0.0 < task.min_com_height < 0.1
    ):
        raise ParameterError(
            f"min_com_height must be in (0, 0.1) m for 0.1 m legs, or None; got "
            f"{task.min_com_height!r}"
        )
    if task.max_foot_spread is not None and not (
        math.isfinite(task.max_foot_spread) and task.max_foot_spread > 0
    ):
        raise ParameterError(
            f"max_foot_spread must be positive [m] or None, got {task.max_foot_spread!r}"
        )
    if task.max_switches is not None and task.max_switches < 1:
        raise ParameterError(f"max_switches must be >= 1 or None, got {task.max_switches}")
    model = CentroidalModel.from_robot(task.robot)
    for foot in model.feet:
        lo, hi = model.joint_limits[foot]
        if task.max_leg_angle + task.max_pitch > min(-lo, hi) + 1e-9:
            raise ParameterError(
                f"max_leg_angle ({task.max_leg_angle}) + max_pitch ({task.max_pitch}) exceeds "
                f"the {foot} hip limit ({min(-lo, hi)} rad); lower one of them"
            )
    if abs(task.goal - task.start) > task.max_speed * task.total_time + 1e-9:
        raise InfeasibleCrossingError(
            f"the goal is {abs(task.goal - task.start):.3f} m away but at max_speed "
            f"{task.max_speed} m/s the robot covers only {task.max_speed * task.total_time:.3f} m "
            f"in {task.total_time:.2f} s; give a longer duration"
        )


# ---------------------------------------------------------------------------
@dataclass
class Crossing:
    """A built crossing problem: the program plus what is needed to read it."""

    task: CrossingTask
    model: CentroidalModel
    terrain: Terrain  # clipped to the task
    contact: list[Region]  # usable stance intervals (shrunk by the margin)
    contact_source: list[int]  # their segments' indices in task.terrain.regions
    free: list[FreeRegion]
    reach: ReachPolygon
    h: float
    prog: Program
    v: dict[str, Any]  # variable handles (object arrays of Lin)
    bounds: dict[str, Any]  # precomputed bounds, for tests and reporting
    build_time: float = 0.0

    @property
    def feet(self) -> tuple[str, ...]:
        return self.model.feet

    def terrain_dict(self) -> dict[str, Any]:
        """The task's terrain in plan-file form (not clipped)."""
        return self.task.terrain.to_dict()

    def size(self) -> dict[str, int]:
        s = self.prog.size()
        s["unfixed_binaries"] = int(
            sum(
                1 for k, b in enumerate(self.prog.binary) if b and self.prog.ub[k] > self.prog.lb[k]
            )
        )
        return s


def _hip_terms(model: CentroidalModel, foot: str) -> tuple[np.ndarray, np.ndarray]:
    """d and J d: hip - com ~ d + theta * J d for small pitch theta."""
    d = model.hip_from_com(foot)
    return d, np.array([-d[1], d[0]])


def arm_bounds(reach: ReachPolygon, d, Jd, max_pitch: float, direction) -> tuple[float, float]:
    """Bounds of direction . (r - c) over the reach set and |theta| <= max_pitch."""
    direction = np.asarray(direction, dtype=float)
    lo, hi = reach.support(direction)
    base = float(direction @ d)
    swing = abs(float(direction @ Jd)) * max_pitch
    return lo + base - swing, hi + base + swing


def build(task: CrossingTask) -> Crossing:
    """Build the mixed-integer program for a crossing (no solving).

    Raises InfeasibleCrossingError when a simple geometric check shows that
    the request cannot be met (a gap wider than the feet can straddle)."""
    t0 = time.perf_counter()
    validate(task)
    model = CentroidalModel.from_robot(task.robot)
    N, h = task.knots, task.time_step
    feet = model.feet
    nf = len(feet)
    m, g, inertia = model.mass, model.gravity, model.inertia
    mu = task.friction
    F = task.max_force * m * g  # per-foot normal force bound [N]
    mg = m * g
    # forces are variables in units of the body weight mg and torques in mg m,
    # which keeps the LP's coefficients within a few decades of 1
    Fh = task.max_force
    L = {f: model.leg_length[f] for f in feet}
    reach = arc_hull(L[feet[0]], task.max_leg_angle, task.tangents)
    if len({round(v, 9) for v in L.values()}) != 1:
        raise ParameterError("the crossing planner assumes legs of equal length")
    hip = {f: _hip_terms(model, f) for f in feet}
    V, Vz = task.swing_speed, task.swing_speed
    x0, x1 = task.start, task.goal
    span_lo = min(x0, x1) - 0.5
    span_hi = max(x0, x1) + 0.5
    terrain = task.terrain.clipped(span_lo, span_hi)
    margin = task.foot_margin
    contact: list[Region] = []
    contact_source: list[int] = []  # index of each contact region in task.terrain.regions
    for r in terrain.regions:
        if r.x_max - r.x_min > 2 * margin + 1e-9:
            contact.append(Region(r.x_min + margin, r.x_max - margin, r.height))
            contact_source.append(
                next(
                    k
                    for k, o in enumerate(task.terrain.regions)
                    if o.x_min <= r.x_min + 1e-12
                    and r.x_max <= o.x_max + 1e-12
                    and o.height == r.height
                )
            )
    if not contact:
        raise InfeasibleCrossingError(
            f"terrain {terrain.name!r} has no segment wider than 2 x foot_margin "
            f"({2 * margin:.3f} m) between x = {span_lo:.2f} and {span_hi:.2f} m"
        )
    z_top = max(r.height for r in contact) + 2 * L[feet[0]]
    free = terrain.free_regions(task.clearance, z_top)
    nc, nq = len(contact), len(free)

    # ----------------------------------------------------- start and goal
    def stance_region(x: float, what: str) -> int:
        for j, r in enumerate(contact):
            if r.x_min - 1e-9 <= x <= r.x_max + 1e-9:
                return j
        raise InfeasibleCrossingError(
            f"{what} at x = {x:.3f} m is not on usable ground of terrain {terrain.name!r} "
            f"(segments {[(round(r.x_min, 3), round(r.x_max, 3)) for r in contact]} after a "
            f"{margin} m margin); move the start/goal"
        )

    start_feet = {}
    for f in feet:
        d = hip[f][0]
        fx = x0 + d[0]
        j = stance_region(fx, f"the {f} foot of the start pose")
        start_feet[f] = (fx, contact[j].height, j)
    if task.max_foot_spread is not None:
        xs = [start_feet[f][0] for f in feet]
        spread = max(xs) - min(xs)
        if task.max_foot_spread < spread - 1e-9:
            raise InfeasibleCrossingError(
                f"max_foot_spread {task.max_foot_spread} m is below the start pose's own "
                f"foot spread ({spread:.3f} m: the feet stand under the hips); give at least "
                f"{spread:.3f} m (e.g. --max-foot-spread {math.ceil(spread * 100) / 100:.2f})"
            )
    heights = [start_feet[f][1] for f in feet]
    if max(heights) - min(heights) > 1e-9:
        raise InfeasibleCrossingError(
            f"the start pose at x = {x0} m puts the feet at different heights {heights}; "
            "start on level ground"
        )
    z_stand = heights[0] + model.standing_com_height(feet[0])

    # bounds of the foot relative to the COM, s = r - c
    s_x = {f: arm_bounds(reach, *hip[f], task.max_pitch, (1, 0)) for f in feet}
    s_z = {f: arm_bounds(reach, *hip[f], task.max_pitch, (0, 1)) for f in feet}
    # goal feasibility: some stance position for each foot at the goal
    for f in feet:
        lo, hi = x1 + s_x[f][0], x1 + s_x[f][1]
        if not any(r.x_max >= lo and r.x_min <= hi for r in contact):
            raise InfeasibleCrossingError(
                f"at the goal x = {x1} m the {f} foot cannot reach any ground "
                f"(it reaches x in [{lo:.3f}, {hi:.3f}] m); move the goal"
            )
    _check_gaps(task, contact, s_x, feet, h, x0, x1)

    # ----------------------------------------------------------- program
    prog = Program()
    cx_lo = np.full(N, span_lo)
    cx_hi = np.full(N, span_hi)
    vmax = task.max_speed
    if task.forward_only:
        for n in range(N):
            cx_lo[n] = max(x0, x1 - vmax * (N - 1 - n) * h)
            cx_hi[n] = min(x1, x0 + vmax * n * h)
    zmin = min(r.height for r in contact)
    zmax = max(r.height for r in contact)
    # every foot is at or above the lowest ground, and (walking) one stands on
    # ground no higher than the highest: the COM is within reach of both
    cz_lo = zmin - max(s_z[f][1] for f in feet)
    cz_hi = zmax - min(s_z[f][0] for f in feet) + (0.5 if task.flight else 0.0)
    cx = prog.var("cx", (N,), cx_lo, cx_hi)
    cz = prog.var("cz", (N,), cz_lo, cz_hi)
    vx = prog.var("vx", (N,), 0.0 if task.forward_only else -vmax, vmax)
    vz = prog.var("vz", (N,), -task.max_vertical_speed, task.max_vertical_speed)
    th = prog.var("theta", (N,), -task.max_pitch, task.max_pitch)
    Hmax = inertia * task.max_pitch_rate
    H = prog.var("H", (N,), -Hmax, Hmax)

    # foot x bounds per knot
    rx_lo = np.zeros((nf, N))
    rx_hi = np.zeros((nf, N))
    for i, f in enumerate(feet):
        for n in range(N):
            lo = cx_lo[n] + s_x[f][0]
            hi = cx_hi[n] + s_x[f][1]
            if task.forward_only:
                lo = max(lo, start_feet[f][0], x1 + s_x[f][0] - V * (N - 1 - n) * h)
                hi = min(hi, start_feet[f][0] + V * n * h, x1 + s_x[f][1])
            rx_lo[i, n], rx_hi[i, n] = lo, hi
    rz_lo = zmin
    rz_hi = z_top
    rx = prog.var("rx", (nf, N), rx_lo, rx_hi)
    rz = prog.var("rz", (nf, N), rz_lo, rz_hi)

    # ----------------------------------------------------------- regions
    # the contact sequence decides everything else: branch on it first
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

    if task.region_formulation == "hull":
        pc = prog.var("rho_c", (nf, nc, N), min(rx_lo.min(), 0.0), max(rx_hi.max(), 0.0))
        pfx = prog.var("rho_fx", (nf, nq, N), min(rx_lo.min(), 0.0), max(rx_hi.max(), 0.0))
        pfz = prog.var("rho_fz", (nf, nq, N), min(rz_lo, 0.0), max(rz_hi, 0.0))
        for i in range(nf):
            for n in range(N):
                prog.eq(rx[i, n], lsum(pc[i, :, n]) + lsum(pfx[i, :, n]), "region.position")
                prog.eq(
                    rz[i, n],
                    lsum(r.height * zc[i, j, n] for j, r in enumerate(contact))
                    + lsum(pfz[i, :, n]),
                    "region.position",
                )
                for j, r in enumerate(contact):
                    lo = max(r.x_min, rx_lo[i, n])
                    hi = min(r.x_max, rx_hi[i, n])
                    if lo > hi:
                        lo = hi = 0.5 * (lo + hi)  # binary fixed to 0 anyway
                    prog.le(lo * zc[i, j, n], pc[i, j, n], "region.contact")
                    prog.le(pc[i, j, n], hi * zc[i, j, n], "region.contact")
                for k, q in enumerate(free):
                    lo = max(q.x_min, rx_lo[i, n])
                    hi = min(q.x_max, rx_hi[i, n])
                    if lo > hi:
                        lo = hi = 0.5 * (lo + hi)
                    prog.le(lo * zf[i, k, n], pfx[i, k, n], "region.free")
                    prog.le(pfx[i, k, n], hi * zf[i, k, n], "region.free")
                    prog.le(q.z_min * zf[i, k, n], pfz[i, k, n], "region.free")
                    prog.le(pfz[i, k, n], q.z_max * zf[i, k, n], "region.free")
    else:  # big-M with the tightest M the bounds allow
        for i in range(nf):
            for n in range(N):
                Mx_lo, Mx_hi = rx_lo[i, n], rx_hi[i, n]
                for j, r in enumerate(contact):
                    z = zc[i, j, n]
                    prog.le(r.x_min - (r.x_min - Mx_lo) * (1 - z), rx[i, n], "region.contact")
                    prog.le(rx[i, n], r.x_max + (Mx_hi - r.x_max) * (1 - z), "region.contact")
                    prog.le(r.height - (r.height - rz_lo) * (1 - z), rz[i, n], "region.contact")
                    prog.le(rz[i, n], r.height + (rz_hi - r.height) * (1 - z), "region.contact")
                for k, q in enumerate(free):
                    z = zf[i, k, n]
                    prog.le(q.x_min - max(q.x_min - Mx_lo, 0) * (1 - z), rx[i, n], "region.free")
                    prog.le(rx[i, n], q.x_max + max(Mx_hi - q.x_max, 0) * (1 - z), "region.free")
                    prog.le(q.z_min - (q.z_min - rz_lo) * (1 - z), rz[i, n], "region.free")

    # ---------------------------------------------------------- boundary
    for i, f in enumerate(feet):
        fx, fz, j = start_feet[f]
        prog.tighten(zc[i, j, 0], lb=1.0)
        prog.tighten(rx[i, 0], lb=fx, ub=fx)
        prog.tighten(rz[i, 0], lb=fz, ub=fz)
        # the task ends at rest, standing: every foot down on the last two
        # knots (the NLP's backward Euler needs the same contacts there)
        prog.add(contact_on[i, N - 1], 1.0, 1.0, "boundary")
        prog.add(contact_on[i, N - 2], 1.0, 1.0, "boundary")
    for var, val in (
        (cx[0], x0),
        (cz[0], z_stand),
        (vx[0], 0.0),
        (vz[0], 0.0),
        (th[0], 0.0),
        (H[0], 0.0),
        (cx[N - 1], x1),
        (vx[N - 1], 0.0),
        (vz[N - 1], 0.0),
        (H[N - 1], 0.0),
    ):
        prog.tighten(var, lb=val, ub=val)

    # ------------------------------------------------------------ forces
    lam = prog.var("lambda", (nf, 2, N - 1), 0.0, Fh)  # [mg]
    gens = np.array([[mu, 1.0], [-mu, 1.0]])  # cone generators e_0, e_1 (x, z)
    for i in range(nf):
        for n in range(N - 1):
            prog.le(lam[i, 0, n] + lam[i, 1, n], Fh * contact_on[i, n], "force.contact")
    fx_ = np.empty((nf, N - 1), dtype=object)
    fz_ = np.empty((nf, N - 1), dtype=object)
    for i in range(nf):
        for n in range(N - 1):
            fx_[i, n] = gens[0, 0] * lam[i, 0, n] + gens[1, 0] * lam[i, 1, n]
            fz_[i, n] = lam[i, 0, n] + lam[i, 1, n]

    # ---------------------------------------------------------- dynamics
    for n in range(N - 1):
        prog.eq(vx[n + 1] - vx[n], (g * h) * lsum(fx_[:, n]), "dynamics.momentum")
        prog.eq(vz[n + 1] - vz[n], (g * h) * (lsum(fz_[:, n]) - 1.0), "dynamics.momentum")
        prog.eq(cx[n + 1], cx[n] + h * vx[n + 1], "dynamics.position")
        prog.eq(cz[n + 1], cz[n] + h * vz[n + 1], "dynamics.position")

    # ------------------------------------------------------------ torque
    arm_dir = [np.array([1.0, -gens[e, 0]]) for e in range(2)]  # a = s_x - e_x s_z
    arm_b = {
        (f, e): arm_bounds(reach, *hip[f], task.max_pitch, arm_dir[e])
        for f in feet
        for e in range(2)
    }
    w = np.empty((nf, 2, N - 1), dtype=object)
    arms = np.empty((nf, 2, N - 1), dtype=object)
    mcc: dict[tuple[int, int, int], dict] = {}
    tau = prog.var("tau", (N - 1,), -2 * Fh * 0.3, 2 * Fh * 0.3)  # [mg m]
    for i, f in enumerate(feet):
        for e in range(2):
            for n in range(N - 1):
                arm = arm_dir[e][0] * (rx[i, n] - cx[n]) + arm_dir[e][1] * (rz[i, n] - cz[n])
                arms[i, e, n] = arm
                w[i, e, n], mcc[(i, e, n)] = add_bilinear(
                    prog,
                    f"mc[{f},{e},{n}]",
                    arm,
                    lam[i, e, n],
                    arm_b[(f, e)],
                    (0.0, Fh),
                    pieces=task.partitions,
                    active=contact_on[i, n],
                    family="mccormick",
                    compact=task.strengthen,
                )
    for n in range(N - 1):
        prog.eq(tau[n], lsum(w[:, :, n].ravel()), "torque")
        prog.eq(H[n + 1], H[n] + (h * mg) * tau[n], "dynamics.angular")
        prog.eq(th[n + 1], th[n] + (h / inertia) * H[n + 1], "dynamics.angular")

    # ------------------------------------------------------------- reach
    u = np.empty((nf, 2, N), dtype=object)  # foot - hip, linearised in pitch
    for i, f in enumerate(feet):
        d, Jd = hip[f]
        for n in range(N):
            ux = rx[i, n] - cx[n] - d[0] - Jd[0] * th[n]
            uz = rz[i, n] - cz[n] - d[1] - Jd[1] * th[n]
            u[i, 0, n], u[i, 1, n] = ux, uz
            for a, b in zip(reach.A, reach.b):
                prog.add(a[0] * ux + a[1] * uz, -np.inf, b, "reach")

    # -------------------------------------------------------- slip/swing
    for i in range(nf):
        for n in range(N - 1):
            dx = rx[i, n + 1] - rx[i, n]
            dz = rz[i, n + 1] - rz[i, n]
            both = 2.0 - contact_on[i, n] - contact_on[i, n + 1]
            prog.le(dx, V * h * both, "slip")
            prog.le(-dx, V * h * both, "slip")
            prog.add(dx, 0.0 if task.forward_only else -V * h, V * h, "swing")
            prog.add(dz, -Vz * h, Vz * h, "swing")
    if not task.flight:
        for n in range(N):
            prog.add(lsum(contact_on[:, n]), 1.0, np.inf, "walk")
    if task.max_foot_spread is not None:
        d = task.max_foot_spread
        for n in range(N):
            for i, j in itertools.combinations(range(nf), 2):
                prog.add(rx[i, n] - rx[j, n], -d, d, "spread")
    if task.min_com_height is not None:
        # cz - rz >= zc when the foot is down; off, the bounds of cz - rz hold
        zc_min = task.min_com_height
        slack = zc_min - (cz_lo - rz_hi)
        for i in range(nf):
            for n in range(N):
                prog.add(
                    cz[n] - rz[i, n] + slack * (1.0 - contact_on[i, n]),
                    zc_min,
                    np.inf,
                    "com_height",
                )
    # minimum swing and stance durations (min up/down time constraints)
    for i in range(nf):
        c = contact_on[i]
        for n in range(1, N):
            for k in range(1, task.min_swing_knots):
                if n + k <= N - 1:  # lifted at n -> still off at n + k
                    prog.add(c[n - 1] - c[n] + c[n + k], -np.inf, 1.0, "timing")
            for k in range(1, task.min_stance_knots):
                if n + k <= N - 1:  # landed at n -> still down at n + k
                    prog.add(c[n] - c[n - 1] - c[n + k], -np.inf, 0.0, "timing")
    # hand-overs: lifted at n -> every other foot down at n - 1 - k, k <= K
    # (then the K intervals before the lift-off have both feet down at both
    # ends); none in the first K knots, which have no such intervals before
    K = task.handover_knots
    for i in range(nf if K else 0):
        for n in range(1, N):
            lift = contact_on[i, n - 1] - contact_on[i, n]
            if n - 1 - K < 0:
                prog.add(lift, -np.inf, 0.0, "handover")
                continue
            for j in (j for j in range(nf) if j != i):
                for k in range(K + 1):
                    prog.add(lift - contact_on[j, n - 1 - k], -np.inf, 0.0, "handover")
    # each knot in swing lets the foot move at most 2 V h (the intervals on
    # either side), so a foot that must travel D needs ceil(D / (2 V h)) swing
    # knots: a valid cut the LP relaxation only knows as D / (2 V h)
    min_swings = {}
    for i, f in enumerate(feet):
        travel = (x1 + s_x[f][0]) - start_feet[f][0] if task.forward_only else 0.0
        k = int(math.ceil(travel / (2 * V * h) - 1e-6)) if travel > 0 else 0
        if task.forward_only and task.strengthen:
            # the same count, knowing that a foot cannot land in a gap
            k = max(
                k,
                min_swing_knots(
                    start_feet[f][0],
                    (x1 + s_x[f][0], x1 + s_x[f][1]),
                    contact,
                    V * h,
                    task.min_swing_knots,
                    N - 2,
                ),
            )
        min_swings[f] = k
        if k > 0:
            prog.add(lsum(1.0 - contact_on[i, n] for n in range(N)), k, np.inf, "swing.count")

    # ---------------------------------------------------- ordering cuts
    if task.forward_only and nc > 1:
        reached = prog.var("reached", (nf, nc, N), 0.0, 1.0)
        for i in range(nf):
            for j in range(1, nc):
                for n in range(N):
                    prog.le(lsum(zc[i, j:, n]), reached[i, j, n], "order.regions")
                    if n > 0:
                        prog.le(reached[i, j, n - 1], reached[i, j, n], "order.regions")
                    prog.le(lsum(zc[i, :j, n]), 1.0 - reached[i, j, n], "order.regions")

    # travel time between contact regions: from region j at knot n the foot
    # needs ceil(dist / (V h)) intervals to reach region j' (valid cuts the LP
    # relaxation, which can blend a foot across a gap, does not know)
    for i in range(nf):
        for j, a in enumerate(contact):
            for jj, b in enumerate(contact):
                if jj == j:
                    continue
                dist = max(b.x_min - a.x_max, a.x_min - b.x_max, 0.0)
                k = int(math.ceil(dist / (V * h) - 1e-9))
                for n in range(N):
                    for dn in range(1, min(k, N - n)):
                        if (
                            prog.ub[_index(zc[i, j, n])] > 0
                            and prog.ub[_index(zc[i, jj, n + dn])] > 0
                        ):
                            prog.add(zc[i, j, n] + zc[i, jj, n + dn], -np.inf, 1.0, "order.travel")

    # ---------------------------------------------------------- switches
    liftoff = None
    if task.max_switches is not None or task.weights.switches > 0:
        liftoff = prog.var("liftoff", (nf, N - 1), 0.0, 1.0)
        for i in range(nf):
            for n in range(N - 1):
                prog.le(contact_on[i, n] - contact_on[i, n + 1], liftoff[i, n], "switches")
            if task.max_switches is not None:
                prog.add(lsum(liftoff[i, :]), -np.inf, task.max_switches, "switches")
        prog.add_linear_cost(task.weights.switches * lsum(liftoff.ravel()))

    # -------------------------------------------------------------- cost
    W = task.weights
    if W.support:
        prog.add_linear_cost(
            W.support * lsum((1.0 - contact_on[i, n]) for i in range(nf) for n in range(N))
        )
    for i in range(nf):
        for n in range(N - 1):
            parts = [lam[i, 0, n], lam[i, 1, n]]
            if task.perspective_effort:
                prog.add_perspective(parts, contact_on[i, n], W.effort, "cost.effort")
            else:
                for p in parts:
                    prog.add_square(p, W.effort, "cost.effort")
    # (the ranges below follow from the swing-speed and reach rows; they only
    # place the solver's tangent cuts)
    step_x = (0.0 if task.forward_only else -1.0, 1.0)
    uz_lo, uz_hi = reach.support((0.0, 1.0))
    for n in range(N - 1):
        prog.add_square((vx[n + 1] - vx[n]) / (g * h), W.acceleration, "cost.acceleration")
        prog.add_square((vz[n + 1] - vz[n]) / (g * h), W.acceleration, "cost.acceleration")
        for i in range(nf):
            prog.add_square(
                (rx[i, n + 1] - rx[i, n]) / (V * h), W.swing, "cost.swing", values=step_x
            )
            prog.add_square(
                (rz[i, n + 1] - rz[i, n]) / (V * h), W.swing, "cost.swing", values=(-1.0, 1.0)
            )
    for n in range(N):
        for i, f in enumerate(feet):
            # u_z within the reach polygon, give or take the pitch linearisation
            slack = abs(hip[f][1][1]) * task.max_pitch
            prog.add_square(
                (u[i, 1, n] + L[f]) / L[f],
                W.leg,
                "cost.leg",
                values=((uz_lo - slack + L[f]) / L[f], (uz_hi + slack + L[f]) / L[f]),
            )
        if task.max_pitch > 0:
            prog.add_square(th[n] / task.max_pitch, W.pitch, "cost.pitch")
        prog.add_square(H[n] / Hmax, W.angular_momentum, "cost.angular_momentum")

    handles = dict(
        cx=cx,
        cz=cz,
        vx=vx,
        vz=vz,
        theta=th,
        H=H,
        rx=rx,
        rz=rz,
        zc=zc,
        zf=zf,
        contact=contact_on,
        lam=lam,
        fx=fx_,
        fz=fz_,
        w=w,
        arms=arms,
        tau=tau,
        u=u,
        mccormick=mcc,
        liftoff=liftoff,
    )
    bounds = dict(
        F=F,
        force_unit=mg,
        torque_unit=mg,
        s_x=s_x,
        s_z=s_z,
        arm=arm_b,
        rx_lo=rx_lo,
        rx_hi=rx_hi,
        cx_lo=cx_lo,
        cx_hi=cx_hi,
        z_stand=z_stand,
        start_feet=start_feet,
        generators=gens,
        min_swings=min_swings,
    )
    return Crossing(
        task=task,
        model=model,
        terrain=terrain,
        contact=contact,
        contact_source=contact_source,
        free=free,
        reach=reach,
        h=h,
        prog=prog,
        v=handles,
        bounds=bounds,
        build_time=time.perf_counter() - t0,
    )


def min_swing_knots(
    start: float,
    goal: tuple[float, float],
    contact: list[Region],
    step: float,
    min_swing: int = 1,
    max_knots: int = 1000,
) -> int:
    """Fewest knots in swing that take a foot from `start` to land in `goal`
    (x interval [m]), moving forward, landing only on `contact` segments, and
    moving at most `step` = V h per interval (a swing of m knots spans m + 1
    intervals). A valid lower bound for the crossing: it ignores timing, the
    body and the other foot. Returns max_knots + 1 if the goal is out of reach.

    Dynamic program over the number k of swing knots used: the farthest stance
    position reachable with k knots (not beyond the goal) dominates every
    nearer one, because from it the foot reaches everything further a nearer
    position could."""
    lo, hi = goal
    if lo - 1e-9 <= start <= hi + 1e-9:
        return 0
    best = [-math.inf] * (max_knots + 1)
    best[0] = start
    for k in range(1, max_knots + 1):
        for m in range(max(min_swing, 1), k + 1):
            p = best[k - m]
            if not math.isfinite(p):
                continue
            top = min(p + (m + 1) * step, hi)
            for r in contact:
                a, b = max(r.x_min, p), min(r.x_max, top)
                if a <= b + 1e-12:
                    best[k] = max(best[k], b)
        if best[k] >= lo - 1e-9:
            return k
    return max_knots + 1


def _index(v: Lin) -> int:
    (k,) = v.terms
    return k


def max_foot_separation(s_x: dict, feet) -> float:
    """Largest x distance between the front and back feet both in reach [m]."""
    front, back = feet[0], feet[-1]
    return s_x[front][1] - s_x[back][0]


def _check_gaps(task, contact, s_x, feet, h, x0, x1) -> None:
    """A walking robot must straddle every gap it crosses: refuse gaps wider
    than the feet can be apart (plus what the body moves in one knot)."""
    if task.flight:
        return
    sep = max_foot_separation(s_x, feet) + task.max_speed * h
    lo = min(x0, x1) + min(s_x[f][0] for f in feet)
    hi = max(x0, x1) + max(s_x[f][1] for f in feet)
    for a, b in zip(contact, contact[1:]):
        width = b.x_min - a.x_max
        if a.x_max >= lo - 1e-9 and b.x_min <= hi + 1e-9 and width > sep:
            raise InfeasibleCrossingError(
                f"the gap from x = {a.x_max:.3f} to {b.x_min:.3f} m (usable edges, "
                f"{width:.3f} m wide) is wider than any stride: a walking robot must "
                f"straddle it, and its feet can be at most {sep:.3f} m apart; choose a "
                "narrower gap, or allow flight phases (flight=True) to try a jump"
            )
