"""Where a leg can put its foot, as a convex polygon about its hip.

The mixed-integer planner needs each foot's reach as linear inequalities
A u <= b on u = contact point - hip (world x, z) [m]. What a leg can reach
depends on its joints:

* A leg with **one** joint (a straight leg of length L) puts the foot on an
  arc ``hip + L (sin alpha, -cos alpha)``, |alpha| <= A. No convex set
  matches an arc; :func:`arc_hull` describes its convex hull (the circular
  segment between the arc and its chord ``z <= -L cos A``) from outside, by
  the chord and K tangent lines ``(sin b, -cos b) . u <= L`` at angles b
  evenly spread over [-A, A]. Inside the polygon but off the arc means a
  shorter leg than the robot has: the planner reports that distance as the
  *reach error* of its solution.
* A leg with **two or more** joints (a knee) reaches an area, which is not
  convex either (an annulus sector, cut by the joint limits).
  :func:`workspace_box` takes a convex set *inside* it, the largest box
  around the standing foot that the leg reaches at every body pitch within
  the task's bound, so any foothold the planner picks has an exact pose.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from footfall.miqp.centroidal import rot

GRID_CELL = 0.002  # [m] resolution of the workspace raster behind workspace_box


@dataclass(frozen=True)
class ReachPolygon:
    """A u <= b for u = contact point - hip (world x, z) [m]; vertices in order.

    Attributes:
        nominal: u at the standing pose [m].
        length: the leg's reach, the unit of its posture cost [m].
        outer_error: the farthest the polygon lies outside what the leg
            reaches [m] (0: the polygon is inside the leg's workspace).
    """

    A: np.ndarray  # (K, 2)
    b: np.ndarray  # (K,)
    vertices: np.ndarray  # (V, 2)
    nominal: np.ndarray  # (2,)
    length: float
    outer_error: float

    def support(self, direction) -> tuple[float, float]:
        """(min, max) of direction . u over the polygon."""
        vals = self.vertices @ np.asarray(direction, dtype=float)
        return float(vals.min()), float(vals.max())

    def contains(self, u, tol: float = 1e-9) -> bool:
        return bool(np.all(self.A @ np.asarray(u, dtype=float) <= self.b + tol))


def arc_hull(leg_length: float, max_angle: float, tangents: int = 7) -> ReachPolygon:
    """Outer polygon of the convex hull of the arc |alpha| <= max_angle [rad]
    of radius leg_length [m] below the hip, with `tangents` >= 2 tangent lines."""
    if not 0.0 < max_angle < np.pi / 2:
        raise ValueError(f"max leg angle must be in (0, pi/2) rad, got {max_angle}")
    if tangents < 2:
        raise ValueError("need at least 2 tangent lines")
    L = float(leg_length)
    betas = np.linspace(-max_angle, max_angle, tangents)
    normals = np.column_stack([np.sin(betas), -np.cos(betas)])
    A = np.vstack([normals, [0.0, 1.0]])
    b = np.concatenate([np.full(tangents, L), [-L * np.cos(max_angle)]])
    verts = [L * np.array([np.sin(betas[0]), -np.cos(betas[0])])]
    for b0, b1 in zip(betas, betas[1:]):
        mid = 0.5 * (b0 + b1)
        r = L / np.cos(0.5 * (b1 - b0))
        verts.append(r * np.array([np.sin(mid), -np.cos(mid)]))
    verts.append(L * np.array([np.sin(betas[-1]), -np.cos(betas[-1])]))
    error = L * (1.0 / np.cos(max_angle / (tangents - 1)) - 1.0)
    return ReachPolygon(A, b, np.array(verts), np.array([0.0, -L]), L, float(error))


def workspace_box(points: np.ndarray, nominal, max_pitch: float, margin=(0.0, 0.0)) -> ReachPolygon:
    """The largest axis-aligned box of u that contains `nominal` and that the
    leg reaches at every body pitch in [-max_pitch, max_pitch] [rad], less
    `margin` (x, z) [m] on each side.

    Args:
        points: [K, 2] contact points - hip in the body frame (x, z) [m],
            sampled densely over the leg's joint angles.
        nominal: the standing pose's u [m].
    """
    points = np.asarray(points, dtype=float)
    nominal = np.asarray(nominal, dtype=float)
    pitches = np.linspace(-max_pitch, max_pitch, 5) if max_pitch > 0 else [0.0]
    rotated = [points @ rot(p).T for p in pitches]
    lo = np.min([r.min(axis=0) for r in rotated], axis=0)
    hi = np.max([r.max(axis=0) for r in rotated], axis=0)
    shape = np.ceil((hi - lo) / GRID_CELL).astype(int) + 1
    reached = np.ones(shape, dtype=bool)  # [x cells, z cells], reached at every pitch
    for r in rotated:
        cells = np.zeros(shape, dtype=bool)
        ix = np.floor((r - lo) / GRID_CELL).astype(int)
        cells[ix[:, 0], ix[:, 1]] = True
        reached &= cells
    # a sampled cell is partly outside where the workspace's edge crosses it:
    # keep the cells two cells or more inside the sampled ones
    reached = _eroded(reached, 2)
    home = np.floor((nominal - lo) / GRID_CELL).astype(int)
    if not (np.all(home >= 0) and np.all(home < shape) and reached[tuple(home)]):
        raise ValueError(
            "the standing foot is not inside the leg's workspace at every pitch within "
            f"+-{max_pitch} rad; lower the pitch bound"
        )
    i0, i1, j0, j1 = _largest_box_around(reached, tuple(home))
    margin = np.asarray(margin, dtype=float)
    x_lo, z_lo = lo + GRID_CELL * np.array([i0, j0]) + margin
    x_hi, z_hi = lo + GRID_CELL * np.array([i1 + 1, j1 + 1]) - margin
    if not (x_lo <= nominal[0] <= x_hi and z_lo <= nominal[1] <= z_hi):
        raise ValueError(
            f"the leg's workspace box less {margin} m no longer holds the standing foot; "
            "lower the pitch bound"
        )
    A = np.array([[1.0, 0.0], [-1.0, 0.0], [0.0, 1.0], [0.0, -1.0]])
    b = np.array([x_hi, -x_lo, z_hi, -z_lo])
    verts = np.array([[x_lo, z_lo], [x_hi, z_lo], [x_hi, z_hi], [x_lo, z_hi]])
    length = float(np.linalg.norm(points, axis=1).max())
    return ReachPolygon(A, b, verts, nominal, length, 0.0)


def _eroded(mask: np.ndarray, cells: int) -> np.ndarray:
    """The cells of `mask` whose neighbours within `cells` cells (a square) are all in it."""
    out = mask.copy()
    padded = np.pad(mask, cells, constant_values=False)
    n, m = mask.shape
    for di in range(-cells, cells + 1):
        for dj in range(-cells, cells + 1):
            out &= padded[cells + di : cells + di + n, cells + dj : cells + dj + m]
    return out


def _largest_box_around(ok: np.ndarray, home: tuple[int, int]) -> tuple[int, int, int, int]:
    """(i0, i1, j0, j1), inclusive cell bounds of the largest-area box of True
    cells in `ok` that contains the cell `home`."""
    ni, _ = ok.shape
    hi, hj = home
    best, best_area = (hi, hi, hj, hj), 0
    above = ok[hi].copy()  # True on every row i0..hi
    for i0 in range(hi, -1, -1):
        above &= ok[i0]
        if not above[hj]:
            break
        rows = above.copy()  # True on every row i0..i1
        for i1 in range(hi, ni):
            rows &= ok[i1]
            if not rows[hj]:
                break
            j0 = hj - _run(rows[hj::-1])
            j1 = hj + _run(rows[hj:])
            area = (i1 - i0 + 1) * (j1 - j0 + 1)
            if area > best_area:
                best, best_area = (i0, i1, j0, j1), area
    return best


def _run(cells: np.ndarray) -> int:
    """How many cells after the first are True before the first False."""
    false = np.flatnonzero(~cells)
    return int(false[0] - 1) if len(false) else len(cells) - 1
