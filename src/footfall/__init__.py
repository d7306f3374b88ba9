"""footfall: plan gaits for legged robots by numerical optimization, and prove them in physics.

Data flow: robot + terrain + gait schedule -> problem (NLP or MIQP) -> solve
-> plan -> check / simulate / visualise / compare.

The public API, one call per step (each imports what it needs when called,
so ``import footfall`` stays cheap)::

    >>> import footfall
    >>> plan = footfall.plan("walk")                     # doctest: +SKIP
    >>> footfall.check(plan).ok                           # doctest: +SKIP
    True
    >>> footfall.simulate(plan, strides=1).fell           # doctest: +SKIP
    >>> footfall.cross("gap", node_limit=1).table()       # doctest: +SKIP
    >>> footfall.compare(["quick"], out="runs/compare")   # doctest: +SKIP
    >>> footfall.sweep("walk", [0.3, 0.4], [0.15, 0.2])   # doctest: +SKIP

and the data types :class:`Plan`, :class:`Gait`, :class:`Terrain`,
:class:`Robot` and :class:`FootfallError` (every error footfall raises on
purpose).
"""

from __future__ import annotations

import sys
import types

from footfall.errors import FootfallError

__version__ = "0.1.0"

__all__ = [
    "FootfallError",
    "GAITS",
    "Gait",
    "Plan",
    "ROBOTS",
    "Robot",
    "Terrain",
    "check",
    "compare",
    "cross",
    "get_gait",
    "get_robot",
    "plan",
    "simulate",
    "sweep",
]

# name -> module of the data types and registries, imported on first use
_LAZY = {
    "Plan": "footfall.plan",
    "Gait": "footfall.gaits",
    "GAITS": "footfall.gaits",
    "get_gait": "footfall.gaits",
    "Terrain": "footfall.terrain",
    "Robot": "footfall.robot",
    "ROBOTS": "footfall.robot",
    "get_robot": "footfall.robot",
}


def __getattr__(name: str):
    if name in _LAZY:
        import importlib

        value = getattr(importlib.import_module(_LAZY[name]), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module 'footfall' has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(__all__))


def plan(gait="walk", **options):
    """Plan one gait cycle with the fixed-mode NLP and return the :class:`Plan`.

    `gait` is a registered name (``footfall gaits``) or a :class:`Gait`;
    `options` are those of :func:`footfall.nlp.plan_gait` (speed [m/s],
    stride [m], knots, friction mu, clearance [m], schedule, cost, solver,
    options, ...). Raises SolveFailedError when the solver does not converge.
    """
    from footfall.errors import ParameterError
    from footfall.nlp import plan_gait

    if options.get("knots") is not None and options.get("schedule") is not None:
        raise ParameterError(
            "knots and schedule both set the knots (a schedule has one entry per knot); "
            "give one of them"
        )
    return plan_gait(gait, **options)


def check(plan, **tolerances):
    """The independent physics checks of a plan (a :class:`Plan` or a plan
    file), recomputed with Drake: a :class:`footfall.checks.CheckReport`
    (``.ok``, ``.failed()``, ``.table()``)."""
    return _plan(plan).check(**tolerances)


def cross(terrain="gap", **options):
    """Cross a terrain (a registered name, a terrain file or a :class:`Terrain`):
    the MIQP chooses contacts and footholds; with ``refine=True`` the NLP makes
    the motion exact and the plan is checked, with ``simulate=True`` it is
    simulated (``footfall cross``, with its defaults). `options` are
    those of :func:`footfall.pipeline.cross_pipeline` (refine, simulate,
    miqp_settings, node_limit, time_limit [s], out, ...). Returns a
    :class:`footfall.pipeline.PipelineResult`, one record per stage."""
    from footfall.pipeline import cross_pipeline

    return cross_pipeline(terrain, **options)


def simulate(plan, **options):
    """Run a plan (a :class:`Plan` or a plan file) in Drake's physics under a
    tracking controller: a :class:`footfall.sim.SimResult` (``.fell``,
    ``.metrics``). `options` are those of :func:`footfall.sim.simulate`
    (strides, contact, push, friction scale, ...)."""
    from footfall.sim import simulate as run

    return run(_plan(plan), **options)


def compare(tasks=None, **options):
    """Solve tasks with the NLP, the MIQP and the pipeline, check and simulate
    each plan (``footfall compare``): a :class:`footfall.comparison.Comparison`
    of rows. `options` are those of :func:`footfall.comparison.compare`
    (methods, settings, out)."""
    from footfall.comparison import compare as run

    return run(tasks, **options)


def sweep(gait, speeds, strides, **options):
    """Plan a gait at every point of a speed [m/s] x stride [m] grid on a Dask
    cluster (``footfall sweep``): a pandas DataFrame, one row per point.
    `options` are those of :func:`footfall.sweeps.sweep` (robot, simulate,
    out, scheduler, workers, max_iter, progress)."""
    from footfall.sweeps import sweep as run

    return run(gait, speeds, strides, **options)


def _plan(plan):
    """A Plan, or the plan file at this path."""
    if isinstance(plan, (str, bytes)) or hasattr(plan, "__fspath__"):
        from footfall.plan import Plan

        return Plan.load(plan)
    return plan


class _Package(types.ModuleType):
    """Keeps the API functions when a submodule of the same name loads:
    ``import footfall.plan`` would otherwise set ``footfall.plan`` to the
    module (``from footfall.plan import Plan`` is unaffected)."""

    def __setattr__(self, name, value):
        if isinstance(value, types.ModuleType) and name in _FUNCTIONS:
            return
        super().__setattr__(name, value)


_FUNCTIONS = ("plan", "check", "cross", "simulate", "compare", "sweep")
sys.modules[__name__].__class__ = _Package
