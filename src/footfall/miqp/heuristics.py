"""A warm start for the crossing MIQP: a greedy walk, improved by local search.

The greedy walk moves the COM from start to goal (along each of
:data:`PROFILES`: smooth-step, constant speed, smootherstep). Each foot keeps
its foothold for as long as the foothold stays within the leg's reach, then
swings for as few knots as its speed bound allows to the farthest reachable
point on a contact segment, never while the other foot swings. From each
greedy walk a local search then moves lift-offs, touchdowns and footholds one
at a time, and adds or removes steps, keeping a change when the schedule's
best crossing (:class:`~footfall.miqp.schedule_qp.ScheduleQP`, a QP of a few
milliseconds) costs less; the cheapest schedule of all the searches wins,
since the best greedy walk does not always lead to the best local optimum. It
fixes the binaries of a *partial* solution; the solver completes the
continuous part (SCIP's completesol heuristic). At 20 knots the tree search
improves little on its first incumbent within a minute, so the incumbent's
quality is most of the gap a user sees.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from footfall.miqp.formulation import Crossing
from footfall.miqp.schedule_qp import Completion, Schedule, ScheduleQP

#: schedules each local search may price with a QP (about 15 ms each at 20
#: knots); a count, not a time, so that a crossing gives the same plan on any
#: machine
MAX_EVALUATIONS = 250

#: the COM profiles the greedy walk tries, from start to goal over s in [0, 1]
PROFILES = {
    "smoothstep": lambda s: 3 * s**2 - 2 * s**3,
    "linear": lambda s: s,
    "smootherstep": lambda s: s**3 * (10 - 15 * s + 6 * s**2),
}


def greedy_schedule(cr: Crossing, safety: float = 0.005, profile: str = "smoothstep"):
    """Per foot and knot: the contact-region index, or -1 in swing; and the
    foot x. None if the greedy walk does not reach the goal. `profile`: a
    key of :data:`PROFILES`, how the COM moves; `safety` [m]: how far inside
    the leg's reach each foothold stays."""
    task, N, h = cr.task, cr.task.knots, cr.h
    feet = cr.feet
    V = task.swing_speed
    cx = task.start + (task.goal - task.start) * PROFILES[profile](np.linspace(0, 1, N))
    d = {f: cr.model.hip_from_com(f) for f in feet}
    span = {f: cr.reach[f].support((1.0, 0.0)) for f in feet}
    lo = {f: cx + d[f][0] + span[f][0] + safety for f in feet}
    hi = {f: cx + d[f][0] + span[f][1] - safety for f in feet}
    region = {f: np.full(N, -1, dtype=int) for f in feet}
    pos = {f: np.zeros(N) for f in feet}
    swing_until = {f: -1 for f in feet}  # last knot of the current swing
    landed_at = {f: 0 for f in feet}  # first knot of the current stance
    min_swing, min_stance = task.min_swing_knots, task.min_stance_knots
    for f in feet:
        x0, _, j = cr.bounds["start_feet"][f]
        region[f][0] = j
        pos[f][0] = x0
    current = {f: (pos[f][0], region[f][0]) for f in feet}

    def last_reach(f, p, n0):
        n = n0
        while n + 1 < N and lo[f][n + 1] - 1e-12 <= p <= hi[f][n + 1] + 1e-12:
            n += 1
        return n

    def landing(f, p, n_land, k):
        """Farthest foothold reachable at knot n_land after k knots in the air."""
        top = min(hi[f][n_land], p + (k + 1) * V * h - 1e-6)
        bottom = max(lo[f][n_land], p)
        best = None
        for j, r in enumerate(cr.contact):
            a, b = max(r.x_min, bottom), min(r.x_max, top)
            if a <= b and (best is None or b > best[0]):
                best = (b, j)
        return best

    for n in range(1, N):
        # the foot whose foothold runs out first decides first
        for f in sorted(feet, key=lambda f: last_reach(f, current[f][0], n - 1)):
            if swing_until[f] >= n:
                continue  # in the air, decided when it lifted off
            p, j = current[f]
            other_busy = any(swing_until[g] >= n for g in feet if g != f)
            # lift when the foothold is about to leave the leg's reach, or at the
            # last knot a swing can start from if it leaves it before the end
            leaves = last_reach(f, p, n - 1)
            lift = (
                n < N - 2  # the task ends with every foot down on the last two knots
                and not other_busy
                and n - landed_at[f] >= min_stance
                and (leaves <= n + 1 or (leaves < N - 1 and n >= N - 2 - min_swing))
            )
            landed = False
            if lift:
                for k in range(min_swing, N - 1 - n):  # k knots in the air, land at n + k
                    land = landing(f, p, n + k, k)
                    if land is not None and land[0] > p + 1e-9:
                        for m in range(n, n + k):
                            region[f][m] = -1
                            pos[f][m] = p + (land[0] - p) * (m - n + 1) / (k + 1)
                        swing_until[f] = n + k - 1
                        current[f] = (land[0], land[1])
                        landed_at[f] = n + k
                        region[f][n + k], pos[f][n + k] = land[1], land[0]
                        landed = True
                        break
            if not landed:
                if not (lo[f][n] - 1e-9 <= p <= hi[f][n] + 1e-9):
                    return None  # stuck: the foothold left the leg's reach
                region[f][n], pos[f][n] = j, p
    for f in feet:
        if region[f][N - 1] < 0 or region[f][N - 2] < 0:
            return None
    if any(all(region[f][n] < 0 for f in feet) for n in range(N)):
        return None
    return region, pos


# ------------------------------------------------------------ local search
def _runs(row: np.ndarray) -> list[tuple[int, int, int]]:
    """(value, first knot, last knot) of each run of equal values."""
    edges = np.flatnonzero(np.diff(row)) + 1
    starts = np.r_[0, edges]
    ends = np.r_[edges - 1, len(row) - 1]
    return [(int(row[a]), int(a), int(b)) for a, b in zip(starts, ends)]


def neighbours(schedule: Schedule, regions: int, min_swing: int):
    """Schedules one change away, each as (foot, new row): a swing's ends
    moved by a knot, a whole swing moved by a knot, a swing dropped (the
    stances on either side merged on one of their footholds), a foothold
    moved to the next segment (with its touchdown a knot earlier, later or
    the same), a foothold dropped (a stance between two swings becomes
    swing), a step added (a stance long enough is split by a swing of
    `min_swing` knots)."""
    for i, row in enumerate(schedule):
        runs = _runs(row)
        for r, (value, a, b) in enumerate(runs):
            if value >= 0:
                continue
            before, after = runs[r - 1] if r else None, runs[r + 1] if r + 1 < len(runs) else None
            if before is not None:  # the lift-off a knot earlier or later
                for knot, new in ((a - 1, -1), (a, before[0])):
                    if 0 < knot:
                        yield i, _with(row, knot, knot, new)
            if after is not None:  # the touchdown a knot earlier or later
                for knot, new in ((b, after[0]), (b + 1, -1)):
                    if knot < len(row):
                        yield i, _with(row, knot, knot, new)
            if before is not None and after is not None:
                # no swing: the foot stays on the foothold before, or already
                # stands on the one after
                yield i, _with(row, a, after[2], before[0])
                yield i, _with(row, before[1], b, after[0])
                if a - 1 > 0:  # the whole swing a knot earlier
                    yield i, _with(_with(row, a - 1, a - 1, -1), b, b, after[0])
                if b + 1 < len(row):  # a knot later
                    yield i, _with(_with(row, a, a, before[0]), b + 1, b + 1, -1)
        for r, (value, a, b) in enumerate(runs):
            if value < 0 or a == 0:
                continue
            for j in (value - 1, value + 1):  # another foothold, touchdown moved or not
                if 0 <= j < regions:
                    for first in (a - 1, a, a + 1):
                        if 0 < first <= b:
                            new = _with(row, first, b, j)
                            if first > a:
                                new[a:first] = -1
                            yield i, new
            if r + 1 < len(runs) and b + 1 < len(row):  # remove this step
                yield i, _with(row, a, b, -1)
        for value, a, b in runs:
            if value >= 0 and b - a + 1 >= min_swing + 2 and a > 0:  # add a step
                m = (a + b - min_swing + 1) // 2
                for j in (value, value + 1):
                    if j < regions:
                        new = _with(row, m, m + min_swing - 1, -1)
                        new[m + min_swing : b + 1] = j
                        yield i, new


def _with(row: np.ndarray, a: int, b: int, value: int) -> np.ndarray:
    new = row.copy()
    new[a : b + 1] = value
    return new


def improve(
    qp: ScheduleQP, schedule: Schedule, best: Completion, max_evaluations: int = MAX_EVALUATIONS
) -> tuple[Schedule, Completion]:
    """First-improvement local search from `schedule` (whose crossing is
    `best`) over :func:`neighbours`, until no neighbour costs less or
    `max_evaluations` schedules needing a QP are priced (solved or, seen
    by an earlier search, remembered: :attr:`ScheduleQP.priced`)."""
    cr = qp.crossing
    seen = {schedule.tobytes()}
    start = qp.priced
    improved = True
    while improved and qp.priced - start < max_evaluations:
        improved = False
        for i, row in neighbours(schedule, len(cr.contact), cr.task.min_swing_knots):
            candidate = schedule.copy()
            candidate[i] = row
            key = candidate.tobytes()
            if key in seen:
                continue
            seen.add(key)
            done = qp.solve(candidate)
            if done is not None and done.cost < best.cost - 1e-9:
                schedule, best, improved = candidate, done, True
                break
            if qp.priced - start >= max_evaluations:
                break
    return schedule, best


def free_boxes(cr: Crossing, schedule: Schedule, x: np.ndarray) -> np.ndarray:
    """Per foot and knot a free box for the swing foot at x (-1 in stance):
    the lowest box that holds it, or, if it lies in none (a relaxed point
    between boxes), the highest box above its x."""
    rx = cr.prog.get("rx", x)
    rz = cr.prog.get("rz", x)
    boxes = np.full(schedule.shape, -1, dtype=int)
    for i, n in zip(*np.nonzero(schedule < 0)):
        over = [k for k, q in enumerate(cr.free) if q.x_min - 1e-6 <= rx[i, n] <= q.x_max + 1e-6]
        holds = [k for k in over if cr.free[k].z_min - 1e-6 <= rz[i, n]]
        key = lambda k: cr.free[k].z_min  # noqa: E731
        boxes[i, n] = min(holds, key=key) if holds else max(over, key=key, default=0)
    return boxes


@dataclass
class WarmStart:
    """The solver's starting point and how it was found.

    Attributes:
        x: a partial solution (NaN = unknown): the best schedule's binaries.
        schedule: that schedule (see :data:`~footfall.miqp.schedule_qp.Schedule`).
        cost: its crossing's cost [-], exact when `exact`.
        greedy_cost: the cheapest greedy walk's cost, before the local search [-].
        exact: x fixes every binary and `cost` is a feasible crossing's.
        evaluations: QP solves spent.
        seconds: time spent [s].
        first_seconds: when the first feasible crossing was known [s], or
            None if the warm start found none (only a relaxed one).
    """

    x: np.ndarray
    schedule: Schedule
    cost: float
    greedy_cost: float
    exact: bool
    evaluations: int
    seconds: float
    first_seconds: float | None

    def summary(self) -> dict[str, float | int | bool]:
        """What the plan's solver entries say of it."""
        return {
            "cost": float(self.cost),
            "greedy_cost": float(self.greedy_cost),
            "exact": bool(self.exact),
            "evaluations": int(self.evaluations),
            "seconds": float(self.seconds),
        }


def warm_start(cr: Crossing, max_evaluations: int = MAX_EVALUATIONS) -> WarmStart | None:
    """The greedy walk of each of :data:`PROFILES`, each improved by
    :func:`improve` (pricing up to `max_evaluations` schedules), the cheapest
    as a partial solution; None if no greedy walk has a crossing."""
    t0 = time.perf_counter()
    qp = ScheduleQP(cr)
    found, greedy_cost, first = None, np.inf, None
    for profile in PROFILES:
        greedy = greedy_schedule(cr, profile=profile)
        if greedy is None:
            continue
        region, _ = greedy
        schedule = np.array([region[f] for f in cr.feet], dtype=int)
        done = qp.solve(schedule)
        if done is None:
            continue
        greedy_cost = min(greedy_cost, done.cost)
        if first is None and _exact(qp, schedule, done)[0].exact:
            first = time.perf_counter() - t0
        improved = improve(qp, schedule, done, max_evaluations=max_evaluations)
        if found is None or improved[1].cost < found[1].cost:
            found = improved
    if found is None:
        return None
    schedule, best = found
    best, boxes = _exact(qp, schedule, best)
    if first is None and best.exact:
        first = time.perf_counter() - t0
    x = np.full(cr.prog.num_vars, np.nan)  # a partial solution: NaN = left to the solver
    idx, values = qp.binaries(schedule, boxes)
    x[idx] = values
    return WarmStart(
        x=x,
        schedule=schedule,
        cost=best.cost,
        greedy_cost=float(greedy_cost),
        exact=best.exact,
        evaluations=qp.evaluations,
        seconds=time.perf_counter() - t0,
        first_seconds=first,
    )


def _exact(
    qp: ScheduleQP, schedule: Schedule, done: Completion
) -> tuple[Completion, np.ndarray | None]:
    """`done` with its free boxes fixed (:func:`free_boxes`) and solved again,
    so that it is a feasible crossing, and those boxes; `done` and None if
    that fails or nothing was left open."""
    if done.exact or qp.open_binaries:
        return done, None
    boxes = free_boxes(qp.crossing, schedule, done.x)
    exact = qp.solve(schedule, boxes)
    return (exact, boxes) if exact is not None else (done, None)
