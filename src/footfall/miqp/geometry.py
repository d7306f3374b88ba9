"""The geometry of a crossing, worked out before any variable exists.

From the task alone: the usable ground (each terrain segment shrunk by the
foot margin), the free boxes a swing foot may occupy, the reach polygon of
a leg, the standing start pose, and where a foot can be relative to the COM.
The same pass refuses requests that simple geometry proves impossible (a
start over a gap, a gap wider than the feet can straddle), with
:class:`~footfall.miqp.task.InfeasibleCrossingError`, before a program is built.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np

from footfall.errors import ParameterError
from footfall.miqp.centroidal import CentroidalModel, Leg, rot
from footfall.miqp.reach import ReachPolygon, arc_hull, workspace_box
from footfall.miqp.task import CrossingTask, InfeasibleCrossingError
from footfall.terrain import FreeRegion, Region, Terrain

SPAN_MARGIN = 0.5  # [m] ground kept beyond the start and the goal
# each segment adds a binary per foot and knot: past this many in the span
# the program cannot be meant (a few hundred thousand binaries)
MAX_SEGMENTS = 100


@dataclass(frozen=True)
class Geometry:
    """What every constraint family may read.

    Attributes:
        model: the planar centroidal model.
        knots: N; h: the time step [s].
        feet: foot names, front first.
        reach: per foot, the polygon of contact point - hip (:func:`leg_reach`).
        hips: per foot, (d, J d): hip - COM ~ d + theta J d for a small
            pitch theta, in the body frame [m].
        span: (x_lo, x_hi), the part of the ground the crossing may use [m].
        terrain: the task's terrain clipped to the span.
        contact: usable stance segments (shrunk by the foot margin).
        contact_source: their segments' indices in ``task.terrain.regions``.
        free: boxes of free space above the ground for a swing foot.
        z_top: top of the free boxes [m].
        start_feet: per foot, (x [m], height [m], contact index) at the start.
        z_stand: COM height of the standing start pose [m].
        s_x, s_z: per foot, bounds of (foot - COM) in x and z over the reach
            polygon and |pitch| <= max_pitch [m].
    """

    model: CentroidalModel
    knots: int
    h: float
    feet: tuple[str, ...]
    reach: dict[str, ReachPolygon]
    hips: dict[str, tuple[np.ndarray, np.ndarray]]
    span: tuple[float, float]
    terrain: Terrain
    contact: list[Region]
    contact_source: list[int]
    free: list[FreeRegion]
    z_top: float
    start_feet: dict[str, tuple[float, float, int]]
    z_stand: float
    s_x: dict[str, tuple[float, float]]
    s_z: dict[str, tuple[float, float]]

    def arm_bounds(self, foot: str, max_pitch: float, direction) -> tuple[float, float]:
        """Bounds of direction . (r - c) for this foot [m]."""
        return arm_bounds(self.reach[foot], *self.hips[foot], max_pitch, direction)


def leg_reach(leg: Leg, task: CrossingTask, hip_error=(0.0, 0.0)) -> ReachPolygon:
    """Where `leg` puts its contact point about its hip: a straight leg (one
    joint), the hull of its arc of world angles |alpha| <= max_leg_angle
    (``tangents`` lines); a leg with a knee, the box inside its workspace at
    every pitch |theta| <= max_pitch (:mod:`footfall.miqp.reach`), shrunk by
    `hip_error` (x, z) [m] on each side, the most the formulation's hip
    (linear in pitch) may lie from the true one, so that the true foot is
    reached too."""
    if leg.dof == 1:
        nominal = leg.contact(leg.nominal)
        return arc_hull(float(np.linalg.norm(nominal)), task.max_leg_angle, task.tangents)
    return _workspace_box(leg, float(task.max_pitch), tuple(float(e) for e in hip_error))


def hip_error(d: np.ndarray, max_pitch: float) -> np.ndarray:
    """The most |R(theta) d - (d + theta J d)| gets in x and in z for
    |theta| <= max_pitch: how far the hip linear in pitch lies from the true
    one [m]."""
    d = np.asarray(d, dtype=float)
    errors = [
        rot(t) @ d - d - t * np.array([-d[1], d[0]]) for t in np.linspace(-max_pitch, max_pitch, 61)
    ]
    return np.max(np.abs(errors), axis=0)


@functools.lru_cache(maxsize=32)
def _workspace_box(leg: Leg, max_pitch: float, margin: tuple[float, float]) -> ReachPolygon:
    # a second of rasterising per leg: the same legs are built again for each crossing
    box = workspace_box(leg.workspace(), leg.contact(leg.nominal), max_pitch, margin)
    for array in (box.A, box.b, box.vertices, box.nominal):
        array.setflags(write=False)  # shared by every crossing of this leg
    return box


def hip_terms(model: CentroidalModel, foot: str) -> tuple[np.ndarray, np.ndarray]:
    """d and J d: hip - com ~ d + theta * J d for small pitch theta [m]."""
    d = model.hip_from_com(foot)
    return d, np.array([-d[1], d[0]])


def arm_bounds(reach: ReachPolygon, d, Jd, max_pitch: float, direction) -> tuple[float, float]:
    """Bounds of direction . (r - c) over the reach set and |theta| <= max_pitch [m]."""
    direction = np.asarray(direction, dtype=float)
    lo, hi = reach.support(direction)
    base = float(direction @ d)
    swing = abs(float(direction @ Jd)) * max_pitch
    return lo + base - swing, hi + base + swing


def crossing_geometry(task: CrossingTask) -> Geometry:
    """The geometry of a validated task; raises InfeasibleCrossingError when
    the start, the goal or a gap rules every crossing out."""
    model = CentroidalModel.from_robot(task.robot)
    feet = model.feet
    hips = {f: hip_terms(model, f) for f in feet}
    reach = {f: leg_reach(model.legs[f], task, hip_error(hips[f][0], task.max_pitch)) for f in feet}
    x0, x1 = task.start, task.goal
    span = (min(x0, x1) - SPAN_MARGIN, max(x0, x1) + SPAN_MARGIN)
    terrain = task.terrain.clipped(*span)
    if len(terrain.regions) > MAX_SEGMENTS:
        raise ParameterError(
            f"the crossing from x = {x0} to {x1} m spans {len(terrain.regions)} terrain "
            f"segments; the MIQP takes at most {MAX_SEGMENTS} (one binary per segment, foot "
            "and knot): merge segments or cross a shorter stretch"
        )
    contact, source = usable_ground(task, terrain)
    if not contact:
        raise InfeasibleCrossingError(
            f"terrain {terrain.name!r} has no segment wider than 2 x foot_margin "
            f"({2 * task.foot_margin:.3f} m) between x = {span[0]:.2f} and {span[1]:.2f} m"
        )
    z_top = max(r.height for r in contact) + 2 * max(reach[f].length for f in feet)
    free = terrain.free_regions(task.clearance, z_top)
    start_feet = _start_pose(task, terrain, contact, hips, reach, feet)
    z_stand = start_feet[feet[0]][1] + model.standing_height
    s_x = {f: arm_bounds(reach[f], *hips[f], task.max_pitch, (1, 0)) for f in feet}
    s_z = {f: arm_bounds(reach[f], *hips[f], task.max_pitch, (0, 1)) for f in feet}
    for f in feet:
        lo, hi = x1 + s_x[f][0], x1 + s_x[f][1]
        if not any(r.x_max >= lo and r.x_min <= hi for r in contact):
            raise InfeasibleCrossingError(
                f"at the goal x = {x1} m the {f} foot cannot reach any ground "
                f"(it reaches x in [{lo:.3f}, {hi:.3f}] m); move the goal"
            )
    _check_gaps(task, contact, s_x, feet, task.time_step, x0, x1)
    return Geometry(
        model=model,
        knots=task.knots,
        h=task.time_step,
        feet=feet,
        reach=reach,
        hips=hips,
        span=span,
        terrain=terrain,
        contact=contact,
        contact_source=source,
        free=free,
        z_top=z_top,
        start_feet=start_feet,
        z_stand=z_stand,
        s_x=s_x,
        s_z=s_z,
    )


def usable_ground(task: CrossingTask, terrain: Terrain) -> tuple[list[Region], list[int]]:
    """The clipped terrain's segments shrunk by the foot margin (those still
    wider than nothing), and each one's index in ``task.terrain.regions``."""
    margin = task.foot_margin
    contact: list[Region] = []
    source: list[int] = []
    for r in terrain.regions:
        if r.x_max - r.x_min > 2 * margin + 1e-9:
            contact.append(Region(r.x_min + margin, r.x_max - margin, r.height))
            source.append(
                next(
                    k
                    for k, o in enumerate(task.terrain.regions)
                    if o.x_min <= r.x_min + 1e-12
                    and r.x_max <= o.x_max + 1e-12
                    and o.height == r.height
                )
            )
    return contact, source


def _start_pose(task, terrain, contact, hips, reach, feet) -> dict[str, tuple[float, float, int]]:
    """Each foot where the standing pose puts it at the start, on level usable ground."""

    def stance_region(x: float, what: str) -> int:
        for j, r in enumerate(contact):
            if r.x_min - 1e-9 <= x <= r.x_max + 1e-9:
                return j
        raise InfeasibleCrossingError(
            f"{what} at x = {x:.3f} m is not on usable ground of terrain {terrain.name!r} "
            f"(segments {[(round(r.x_min, 3), round(r.x_max, 3)) for r in contact]} after a "
            f"{task.foot_margin} m margin); move the start/goal"
        )

    start_feet = {}
    for f in feet:
        fx = task.start + hips[f][0][0] + reach[f].nominal[0]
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
            f"the start pose at x = {task.start} m puts the feet at different heights "
            f"{heights}; start on level ground"
        )
    return start_feet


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
    moving at most `step` = V h [m] per interval (a swing of m knots spans
    m + 1 intervals). A valid lower bound for the crossing: it ignores timing,
    the body and the other foot. Returns max_knots + 1 if the goal is out of
    reach.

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
