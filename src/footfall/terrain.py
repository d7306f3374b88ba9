"""Terrains as data: horizontal contact segments, with gaps where there are none.

A terrain is a list of horizontal segments ``(x_min, x_max, height)`` [m] in
the side view (x forward, z up). The ground is solid below each segment, and
there is no ground (a gap) where no segment is. This is exactly what a plan
file stores under ``terrain``::

    {"name": "gap", "regions": [{"x_min": -1.0, "x_max": 0.15, "height": 0.0}, ...]}

It is the one terrain type of planners, simulation and figures (a plan
holds one in ``Plan.terrain``; only the independent checker reads the plan
file's form itself). Planners use it three ways: a stance foot stands at
``height(x)`` (``nan`` over a gap), the mixed-integer planner picks one of
:attr:`Terrain.regions` per stance foot, and a swing foot stays in the union
of :meth:`Terrain.free_regions` (convex boxes above the ground). The
simulator builds one box per segment; the figures draw them.

    >>> from footfall.terrain import get_terrain
    >>> t = get_terrain("gap")
    >>> t.height(0.0), t.height(0.2)
    (0.0, nan)
"""

from __future__ import annotations

import json
import math
import os
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from footfall.errors import FootfallError, UnknownNameError


class TerrainError(FootfallError):
    """A terrain definition or terrain file that cannot be used."""


@dataclass(frozen=True)
class Region:
    """A horizontal contact segment: x in [x_min, x_max] [m] at z = height [m]."""

    x_min: float
    x_max: float
    height: float

    @property
    def width(self) -> float:
        return self.x_max - self.x_min

    def to_dict(self) -> dict[str, float]:
        return {
            "x_min": float(self.x_min),
            "x_max": float(self.x_max),
            "height": float(self.height),
        }


@dataclass(frozen=True)
class FreeRegion:
    """A convex box of free space a swing foot may occupy: x in [x_min, x_max],
    z in [z_min, z_max] [m]."""

    x_min: float
    x_max: float
    z_min: float
    z_max: float


@dataclass(frozen=True)
class Terrain:
    """Ground made of horizontal segments, sorted by x and not overlapping.

    Attributes:
        name: registry name or file stem.
        regions: the contact segments, sorted by ``x_min``.
        description: one line for humans.
        start, goal: a suggested crossing, COM x at start and end [m] (optional).
    """

    name: str
    regions: tuple[Region, ...]
    description: str = ""
    start: float | None = None
    goal: float | None = None

    def __post_init__(self):
        regions = []
        for k, r in enumerate(self.regions):
            if not isinstance(r, Region):
                r = _region_from(r, f"terrain {self.name!r} region {k}")
            regions.append(r)
        regions.sort(key=lambda r: r.x_min)
        if not regions:
            raise TerrainError(f"terrain {self.name!r} has no contact regions; give at least one")
        for k, r in enumerate(regions):
            if not all(math.isfinite(v) for v in (r.x_min, r.x_max, r.height)):
                raise TerrainError(
                    f"terrain {self.name!r} region {k}: bounds must be finite numbers"
                )
            if r.x_max <= r.x_min:
                raise TerrainError(
                    f"terrain {self.name!r} region {k}: x_max ({r.x_max}) must be greater "
                    f"than x_min ({r.x_min})"
                )
        for a, b in zip(regions, regions[1:]):
            if b.x_min < a.x_max - 1e-12:
                raise TerrainError(
                    f"terrain {self.name!r}: regions [{a.x_min}, {a.x_max}] and "
                    f"[{b.x_min}, {b.x_max}] overlap; contact segments must be disjoint "
                    "(they may touch, e.g. at a step)"
                )
        object.__setattr__(self, "regions", tuple(regions))

    # ------------------------------------------------------------ geometry
    @property
    def x_range(self) -> tuple[float, float]:
        """Leftmost and rightmost ground [m]."""
        return self.regions[0].x_min, self.regions[-1].x_max

    def region_index(self, x: float) -> int | None:
        """Index of the segment under x, or None over a gap. Where two segments
        touch (a step), the higher one wins."""
        best = None
        for k, r in enumerate(self.regions):
            if r.x_min <= x <= r.x_max and (best is None or r.height > self.regions[best].height):
                best = k
        return best

    def height(self, x):
        """Ground height at x [m]; ``nan`` over a gap. Accepts a float or an
        array (then an array of the same shape)."""
        if np.ndim(x) == 0:
            k = self.region_index(float(x))
            return float("nan") if k is None else float(self.regions[k].height)
        xs = np.asarray(x, dtype=float)
        out = np.full(xs.shape, np.nan)
        for r in self.regions:  # where two segments touch (a step) the higher wins
            inside = (xs >= r.x_min) & (xs <= r.x_max)
            out[inside] = np.fmax(out[inside], r.height)
        return out

    def gaps(self) -> list[tuple[float, float]]:
        """The gaps between consecutive segments, as (x_start, x_end) [m]."""
        return [
            (a.x_max, b.x_min)
            for a, b in zip(self.regions, self.regions[1:])
            if b.x_min > a.x_max + 1e-12
        ]

    def clipped(self, x_lo: float, x_hi: float) -> Terrain:
        """The part of the terrain between x_lo and x_hi [m] (segments cut to it)."""
        kept = [
            Region(max(r.x_min, x_lo), min(r.x_max, x_hi), r.height)
            for r in self.regions
            if r.x_max > x_lo and r.x_min < x_hi
        ]
        if not kept:
            raise TerrainError(
                f"terrain {self.name!r} has no ground between x = {x_lo:.3f} and {x_hi:.3f} m"
            )
        return Terrain(self.name, tuple(kept), self.description, self.start, self.goal)

    def ground_profile(self) -> list[tuple[float, float, float]]:
        """Piecewise-constant 'effective ground' over [x_min, x_max] of the terrain:
        segments as they are, and each gap filled at the lower of its two
        neighbours (a swing foot may pass over a gap but not dip into it)."""
        prof: list[tuple[float, float, float]] = []
        for k, r in enumerate(self.regions):
            if k > 0:
                prev = self.regions[k - 1]
                if r.x_min > prev.x_max + 1e-12:
                    prof.append((prev.x_max, r.x_min, min(prev.height, r.height)))
            prof.append((r.x_min, r.x_max, r.height))
        return prof

    def free_regions(self, clearance: float, z_top: float | None = None) -> list[FreeRegion]:
        """Convex boxes whose union is the free space: the points at least
        `clearance` [m] from the effective ground (see :meth:`ground_profile`)
        in both x and z, i.e. ``z >= max(g(x') for |x' - x| <= clearance) +
        clearance``, up to z_top [m] (default: 0.5 m above the highest segment).

        One box per level: for each piece of the profile, the widest x-interval
        around it where the ground is no higher, kept `clearance` away from
        the faces of higher ground, from that level + clearance up. Neighbouring
        boxes overlap, so a foot can pass from one to the next.
        """
        prof = self.ground_profile()
        top = max(r.height for r in self.regions) + 0.5 if z_top is None else z_top
        boxes: list[FreeRegion] = []
        for k, (_, _, g) in enumerate(prof):
            lo = k
            while lo > 0 and prof[lo - 1][2] <= g + 1e-12:
                lo -= 1
            hi = k
            while hi < len(prof) - 1 and prof[hi + 1][2] <= g + 1e-12:
                hi += 1
            x_min = prof[lo][0] + (clearance if lo > 0 else 0.0)
            x_max = prof[hi][1] - (clearance if hi < len(prof) - 1 else 0.0)
            box = FreeRegion(x_min, x_max, g + clearance, top)
            if x_max > x_min and box not in boxes:
                boxes.append(box)
        return boxes

    # ------------------------------------------------------------------ io
    def to_dict(self) -> dict[str, Any]:
        """The plan-file form ``{"name", "regions": [{"x_min", "x_max", "height"}]}``."""
        d: dict[str, Any] = {"name": self.name, "regions": [r.to_dict() for r in self.regions]}
        if self.description:
            d["description"] = self.description
        for key in ("start", "goal"):
            if getattr(self, key) is not None:
                d[key] = float(getattr(self, key))
        return d

    @classmethod
    def from_dict(cls, data: Any, source: str = "terrain") -> Terrain:
        """Read the plan-file form (extra keys are ignored); bad input raises
        :class:`TerrainError`."""
        if isinstance(data, list):
            data = {"regions": data}
        if not isinstance(data, dict):
            raise TerrainError(
                f"{source}: a terrain is a JSON object with 'regions', got {type(data).__name__}"
            )
        regions = data.get("regions")
        if not isinstance(regions, list) or not regions:
            raise TerrainError(
                f"{source}: needs a non-empty list 'regions' of "
                '{"x_min": .., "x_max": .., "height": ..} segments [m]'
            )
        name = str(data.get("name", "custom"))
        parsed = tuple(_region_from(r, f"{source}: regions[{k}]") for k, r in enumerate(regions))
        suggested = {}
        for key in ("start", "goal"):
            if data.get(key) is not None:
                try:
                    suggested[key] = float(data[key])
                except (TypeError, ValueError):
                    raise TerrainError(f"{source}: {key!r} must be a number [m]") from None
        return cls(name, parsed, str(data.get("description", "")), **suggested)


def _region_from(r: Any, where: str) -> Region:
    if isinstance(r, dict):
        try:
            vals = (r["x_min"], r["x_max"], r["height"])
        except KeyError as e:
            raise TerrainError(
                f"{where}: missing key {e.args[0]!r} (need x_min, x_max, height [m])"
            ) from None
    elif isinstance(r, (list, tuple)) and len(r) == 3:
        vals = tuple(r)
    else:
        raise TerrainError(
            f"{where}: expected {{'x_min', 'x_max', 'height'}} or [x_min, x_max, height]"
        )
    try:
        x_min, x_max, height = (float(v) for v in vals)
    except (TypeError, ValueError):
        raise TerrainError(f"{where}: x_min, x_max and height must be numbers [m]") from None
    if isinstance(vals[0], bool) or isinstance(vals[1], bool) or isinstance(vals[2], bool):
        raise TerrainError(f"{where}: x_min, x_max and height must be numbers [m]")
    return Region(x_min, x_max, height)


def _terrain(name: str, description: str, goal: float, *segments) -> Terrain:
    return Terrain(name, tuple(Region(*s) for s in segments), description, 0.0, goal)


# Built-in terrains. The robot stands at x = 0 with its feet at x = +-0.101 m;
# its legs reach about 0.08 m forward and back of the hips, so the feet can be
# at most ~0.36 m apart.
TERRAINS: dict[str, Terrain] = {
    t.name: t
    for t in (
        _terrain("flat", "flat ground at z = 0", 0.4, (-100.0, 100.0, 0.0)),
        _terrain(
            "gap",
            "one 0.15 m gap from x = 0.17 to 0.32 m",
            0.5,
            (-1.0, 0.17, 0.0),
            (0.32, 2.0, 0.0),
        ),
        _terrain(
            "gaps",
            "two 0.10 m gaps with a 0.12 m landing between them",
            0.62,
            (-1.0, 0.16, 0.0),
            (0.26, 0.38, 0.0),
            (0.48, 2.0, 0.0),
        ),
        _terrain(
            "stepping_stones",
            "three 0.08 m stones separated by 0.07 m gaps",
            0.78,
            (-1.0, 0.14, 0.0),
            (0.21, 0.29, 0.0),
            (0.36, 0.44, 0.0),
            (0.51, 0.59, 0.0),
            (0.66, 2.0, 0.0),
        ),
        _terrain(
            "step_up",
            "a 0.03 m step up at x = 0.2 m",
            0.5,
            (-1.0, 0.2, 0.0),
            (0.2, 2.0, 0.03),
        ),
        _terrain(
            "step_down",
            "a 0.03 m step down at x = 0.2 m",
            0.5,
            (-1.0, 0.2, 0.0),
            (0.2, 2.0, -0.03),
        ),
    )
}


def get_terrain(name: str | Terrain | os.PathLike) -> Terrain:
    """A registered terrain by name, or a terrain file by path (``*.json``).
    An unknown name raises :class:`footfall.errors.UnknownNameError` listing
    the known ones."""
    if isinstance(name, Terrain):
        return name
    text = os.fspath(name)
    if text in TERRAINS:
        return TERRAINS[text]
    if text.endswith(".json") or os.sep in text or Path(text).is_file():
        return load_terrain(text)
    raise UnknownNameError("terrain", text, list(TERRAINS)) from None


def load_terrain(path: str | os.PathLike) -> Terrain:
    """Read a terrain from a JSON file holding ``{"name", "regions": [...]}``
    (the plan-file form) or a plain list of regions; the name defaults to the
    file stem."""
    path = Path(path)
    try:
        text = path.read_text()
    except FileNotFoundError:
        raise TerrainError(
            f"{path}: no such terrain file; known terrains: {', '.join(sorted(TERRAINS))}"
        ) from None
    except (OSError, UnicodeDecodeError) as e:
        raise TerrainError(f"{path}: cannot read terrain file ({e})") from None
    try:
        data = json.loads(text)
    except json.JSONDecodeError as e:
        raise TerrainError(f"{path}: not valid JSON ({e})") from None
    if isinstance(data, dict) and "terrain" in data and "regions" not in data:
        data = data["terrain"]  # a plan file: use the terrain it was made for
    if isinstance(data, dict) and "name" not in data:
        data = {**data, "name": path.stem}
    if isinstance(data, list):
        data = {"name": path.stem, "regions": data}
    return Terrain.from_dict(data, source=str(path))
