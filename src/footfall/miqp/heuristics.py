"""A warm start for the crossing MIQP: a greedy walking schedule.

The COM is moved along a smooth-step from start to goal. Each foot keeps its
foothold for as long as the foothold stays within the leg's reach, then swings
for as few knots as its speed bound allows to the farthest reachable point on
a contact segment, never while the other foot swings. The schedule fixes the
region binaries of a *partial* solution; the solver completes the continuous
part (SCIP's completesol heuristic) or discards it if it does not fit. A bad
guess costs little; a good one gives the search an incumbent at once, which
otherwise can take hundreds of nodes.
"""

from __future__ import annotations

import numpy as np

from footfall.miqp.formulation import Crossing


def smoothstep(s: np.ndarray) -> np.ndarray:
    return 3 * s**2 - 2 * s**3


def greedy_schedule(cr: Crossing, safety: float = 0.005):
    """Per foot and knot: the contact-region index, or -1 in swing; and the
    foot x. None if the greedy walk does not reach the goal."""
    task, N, h = cr.task, cr.task.knots, cr.h
    feet = cr.feet
    V = task.swing_speed
    cx = task.start + (task.goal - task.start) * smoothstep(np.linspace(0, 1, N))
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


def warm_start(cr: Crossing) -> np.ndarray | None:
    """A partial solution (NaN = unknown) fixing the region binaries of the
    greedy schedule, or None if the greedy walk fails."""
    sched = greedy_schedule(cr)
    if sched is None:
        return None
    region, _ = sched
    prog = cr.prog
    x = np.full(prog.num_vars, np.nan)
    zc, zf = cr.v["zc"], cr.v["zf"]
    N = cr.task.knots
    for i, f in enumerate(cr.feet):
        for n in range(N):
            j = region[f][n]
            for jj in range(len(cr.contact)):
                (k,) = zc[i, jj, n].terms
                x[k] = 1.0 if jj == j else 0.0
            # in swing: the free box that contains the foot; leave it to the
            # solver when there are several
            if len(cr.free) == 1:
                (k,) = zf[i, 0, n].terms
                x[k] = 1.0 if j < 0 else 0.0
            elif j >= 0:
                for kk in range(len(cr.free)):
                    (k,) = zf[i, kk, n].terms
                    x[k] = 0.0
    return x
