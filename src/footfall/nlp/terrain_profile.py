"""A smooth ground profile for swing-foot and body clearance over rough terrain.

The terrain's effective ground (:meth:`footfall.terrain.Terrain.ground_profile`:
segments as they are, each gap filled at the lower of its two neighbours) is
piecewise constant. The NLP needs a differentiable version, so each step of
height dz at x_k becomes dz * sigmoid((x - x_k) / width). Steps are moved
outward by `inflate` (the foot radius): a rising edge earlier, a falling edge
later, so that the smooth profile is never below the true ground within
`inflate` of an edge, up to the sigmoid's tail: by default inflate is ten
widths, so the profile is below the true ground by at most exp(-10) = 5e-5 of
a step (1.4e-6 m for a 3 cm step) anywhere.
"""

from __future__ import annotations

import numpy as np

from footfall.terrain import Terrain


class SmoothProfile:
    """Ground height z = P(x) [m] and dP/dx, smooth, from a terrain."""

    def __init__(self, terrain: Terrain, inflate: float | None = None, width: float = 0.003):
        inflate = 10.0 * width if inflate is None else inflate
        pieces = terrain.ground_profile()
        self.base = pieces[0][2]
        edges, steps = [], []
        for (_, x1, g0), (_, _, g1) in zip(pieces, pieces[1:]):
            if abs(g1 - g0) < 1e-12:
                continue
            edges.append(x1 - inflate if g1 > g0 else x1 + inflate)
            steps.append(g1 - g0)
        self.edges = np.array(edges)
        self.steps = np.array(steps)
        self.width = width

    @property
    def flat(self) -> bool:
        return self.steps.size == 0

    def __call__(self, x):
        """P(x) and P'(x) for an array (or float) x [m]."""
        x = np.asarray(x, dtype=float)
        if self.flat:
            return np.full(x.shape, self.base), np.zeros(x.shape)
        u = (x[..., None] - self.edges) / self.width
        s = 0.5 * (1.0 + np.tanh(0.5 * u))  # logistic, overflow-free
        z = self.base + (s * self.steps).sum(axis=-1)
        dz = (s * (1.0 - s) * self.steps).sum(axis=-1) / self.width
        return z, dz

    def key(self) -> tuple:
        """(base, edges, steps, width): everything that defines the profile."""
        return (
            float(self.base),
            tuple(self.edges.tolist()),
            tuple(self.steps.tolist()),
            self.width,
        )
