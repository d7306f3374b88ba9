"""report.png of ``footfall compare``: the planners side by side, per task.

Reads a :class:`footfall.comparison.Comparison` and nothing else.
"""

from __future__ import annotations

import io
import math
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from footfall.plan import write_atomic

if TYPE_CHECKING:
    from footfall.comparison import Comparison

# One colour per method of footfall.comparison.METHODS, in its order.
METHOD_COLORS = {"nlp": "#2673d9", "miqp": "#e6731a", "miqp+nlp": "#3a9e4f"}


def plot_comparison(c: Comparison, path: str | Path) -> Path:
    """report.png: solve time, reach violation, torque relaxation error and
    simulated distance (fraction of the plan), per task and method."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    tasks = [t.name for t in c.tasks]
    methods = [m for m in METHOD_COLORS if any(r.method == m for r in c.rows)]
    colors = METHOD_COLORS
    fig = Figure(figsize=(max(8.0, 1.1 * len(tasks) + 3), 9.0), layout="constrained")
    FigureCanvasAgg(fig)
    axes = fig.subplots(4, 1, sharex=True)
    x = np.arange(len(tasks))
    w = 0.8 / max(len(methods), 1)

    def val(t, m, attr, scale=1.0):
        try:
            r = c.row(t, m)
        except KeyError:
            return math.nan
        v = getattr(r, attr)
        return v * scale if v is not None and math.isfinite(v) else math.nan

    panels = [
        ("solve time [s]", "solve_time", 1.0, True),
        ("reach violation [mm]", "reach_error", 1e3, False),
        ("torque relaxation error [N m]", "torque_error", 1.0, False),
        ("simulated / planned distance", None, 1.0, False),
    ]
    for ax, (label, attr, scale, log) in zip(axes, panels):
        for k, m in enumerate(methods):
            if attr is None:
                ys = []
                for t in tasks:
                    d, p = val(t, m, "distance"), val(t, m, "planned_distance")
                    ys.append(d / p if math.isfinite(d) and p > 0 else math.nan)
            else:
                ys = [val(t, m, attr, scale) for t in tasks]
            ys = np.array(ys, dtype=float)
            xs = x + (k - (len(methods) - 1) / 2) * w
            ax.bar(xs, np.nan_to_num(ys, nan=0.0), w, label=m, color=colors[m])
            for xi, t in zip(xs, tasks):
                try:
                    r = c.row(t, m)
                except KeyError:
                    continue
                if not r.success:
                    ax.text(
                        xi,
                        0.02,
                        "x",
                        ha="center",
                        va="bottom",
                        color="red",
                        fontsize=10,
                        transform=ax.get_xaxis_transform(),
                    )
        if log:
            ax.set_yscale("log")
        ax.set_ylabel(label)
        ax.grid(axis="y", alpha=0.3)
    axes[-1].axhline(1.0, color="k", lw=0.8, ls="--")
    axes[0].legend(loc="lower left", bbox_to_anchor=(0.0, 1.0), ncols=len(methods), frameon=False)
    axes[0].set_title("red x: the method returned no plan", loc="right", fontsize=9)
    axes[-1].set_xticks(x, tasks, rotation=30, ha="right")
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=110)
    path = Path(path)
    write_atomic(path, buf.getvalue())
    return path
