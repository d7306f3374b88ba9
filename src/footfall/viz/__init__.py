"""Pictures of plans and simulations: static figures (matplotlib) and 3D
animations (Drake Meshcat). All of footfall's plotting lives here.

The plan figures and the plan animation work from a :class:`footfall.plan.Plan`
alone, so they draw NLP plans, MIQP plans and simulated trajectories stored as
plans alike; :func:`plot_tracking` and :func:`save_sim_animation` draw a
:class:`footfall.sim.SimResult`. The crossing figure of a MIQP plan
(:mod:`footfall.viz.crossing`), the comparison report's figure
(:mod:`footfall.viz.comparison`) and a sweep's atlas (:mod:`footfall.viz.atlas`)
are imported from their modules.

    >>> from footfall import viz
    >>> viz.save_figures(plan, "out/")                  # doctest: +SKIP
    >>> viz.plot_snapshot(plan, "out/snapshot.png")     # doctest: +SKIP
    >>> viz.save_animation(plan, "out/animation.html")  # doctest: +SKIP
"""

from footfall.viz.animation import save_animation, save_sim_animation
from footfall.viz.figures import (
    FIGURE_NAMES,
    FOOT_COLORS,
    plot_body,
    plot_feet,
    plot_forces,
    plot_joints,
    plot_modes,
    plot_snapshot,
    save_figures,
)
from footfall.viz.tracking import plot_tracking

__all__ = [
    "FIGURE_NAMES",
    "FOOT_COLORS",
    "plot_body",
    "plot_feet",
    "plot_forces",
    "plot_joints",
    "plot_modes",
    "plot_snapshot",
    "plot_tracking",
    "save_animation",
    "save_figures",
    "save_sim_animation",
]
