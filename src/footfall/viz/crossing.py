"""The crossing figure of a MIQP plan: terrain, footholds, COM path, errors.

Top: the side view of the terrain (contact segments as solid ground, gaps
open), the footholds the planner chose (filled markers, one colour per foot,
numbered in order), the swing paths, the COM path and the hips. Feet the
legs cannot reach exactly are ringed in red. Bottom: the two
relaxation errors per knot, the torque relaxation |tau_relaxed - tau_true|
[N m] and the reach error [m].
"""

from __future__ import annotations

import io
import os
from pathlib import Path

import numpy as np

from footfall.plan import Plan, write_atomic
from footfall.viz.figures import FOOT_COLORS, GROUND_COLOR, GROUND_EDGE

REACH_TOL = 1e-3  # [m] reach error above which a foot is marked out of reach


def _figure(width: float, height: float, rows: int):
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(width, height), layout="constrained")
    FigureCanvasAgg(fig)
    axes = fig.subplots(rows, 1, gridspec_kw={"height_ratios": [2.2] + [1] * (rows - 1)})
    return fig, axes


def plot_crossing(plan: Plan, path: str | os.PathLike) -> Path:
    """Write the terrain + footholds + errors figure of a MIQP plan (PNG)."""
    terrain = plan.terrain
    fig, (ax, ax_err) = _figure(10.0, 6.0, 2)
    com = plan.com
    xs = np.concatenate([com[:, 0]] + [f.position[:, 0] for f in plan.feet])
    x_lo, x_hi = float(xs.min()) - 0.12, float(xs.max()) + 0.12
    heights = [r.height for r in terrain.regions]
    depth = min(heights) - 0.06
    for r in terrain.regions:
        a, b = max(r.x_min, x_lo), min(r.x_max, x_hi)
        if a < b:
            ax.fill_between(
                [a, b],
                [depth, depth],
                [r.height, r.height],
                color=GROUND_COLOR,
                edgecolor=GROUND_EDGE,
                linewidth=0.8,
                zorder=1,
            )
    reach_err = np.asarray(plan.extra.get("reach_error", np.zeros((plan.knots, len(plan.feet)))))
    for i, foot in enumerate(plan.feet):
        color = FOOT_COLORS.get(foot.name, f"C{i + 2}")
        p = foot.position
        ax.plot(p[:, 0], p[:, 2], "-", color=color, linewidth=0.9, alpha=0.6, zorder=3)
        ax.plot(
            p[~foot.in_stance, 0],
            p[~foot.in_stance, 2],
            "o",
            color=color,
            markersize=3,
            markerfacecolor="white",
            zorder=4,
        )
        # footholds: runs of stance knots
        holds, start = [], None
        for n, s in enumerate(list(foot.in_stance) + [False]):
            if s and start is None:
                start = n
            elif not s and start is not None:
                holds.append((start, n - 1))
                start = None
        for k, (a, _) in enumerate(holds):
            ax.plot(
                p[a, 0],
                p[a, 2],
                "s",
                color=color,
                markersize=7,
                zorder=5,
                label=f"{foot.name} footholds" if k == 0 else None,
            )
            ax.annotate(
                str(k + 1),
                (p[a, 0], p[a, 2]),
                textcoords="offset points",
                xytext=(0, -12 if i == 0 else -22),
                ha="center",
                fontsize=7,
                color=color,
            )
        bad = reach_err[:, i] > REACH_TOL
        if bad.any():
            ax.plot(
                p[bad, 0],
                p[bad, 2],
                "o",
                markersize=10,
                markerfacecolor="none",
                markeredgecolor="#c0392b",
                markeredgewidth=1.0,
                zorder=6,
                label="out of reach" if i == 0 or not (reach_err[:, 0] > REACH_TOL).any() else None,
            )
    ax.plot(com[:, 0], com[:, 2], "-", color="#333333", linewidth=1.4, label="COM", zorder=4)
    ax.plot(com[:, 0], com[:, 2], ".", color="#333333", markersize=4, zorder=4)
    ax.set_xlim(x_lo, x_hi)
    ax.set_ylim(depth, max(float(com[:, 2].max()), max(heights)) + 0.05)
    ax.set_aspect("equal", adjustable="box")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("z [m]")
    s = plan.solver
    ax.set_title(
        f"miqp crossing of '{terrain.name}': {plan.knots} knots, {plan.duration:.2f} s, "
        f"M = {plan.gait.get('partitions', '?')}; {s.get('solver', '?')} {s.get('status', '?')}, "
        f"gap {100 * float(s.get('gap', float('nan'))):.2f}%, "
        f"{float(s.get('solve_time', 0)):.1f} s",
        fontsize=9,
    )
    ax.legend(loc="upper left", fontsize=7, ncols=4)
    ax.grid(True, color="#dddddd", linewidth=0.6)

    t = plan.t
    tau_err = np.asarray(plan.extra.get("torque_relaxation_error", np.zeros(plan.knots - 1)))
    ax_err.step(
        t[:-1], tau_err, where="post", color="#8e44ad", label="|tau_relaxed - tau_true| [N m]"
    )
    ax_err.set_ylabel("torque error [N m]", color="#8e44ad")
    ax_err.set_xlabel("t [s]")
    ax_err.grid(True, color="#dddddd", linewidth=0.6)
    ax2 = ax_err.twinx()
    for i, foot in enumerate(plan.feet):
        ax2.plot(
            t,
            1000 * reach_err[:, i],
            "o-",
            markersize=3,
            linewidth=0.8,
            color=FOOT_COLORS.get(foot.name, f"C{i + 2}"),
            label=f"{foot.name} reach error",
        )
    ax2.set_ylabel("reach error [mm]")
    lines = ax_err.get_legend_handles_labels()
    lines2 = ax2.get_legend_handles_labels()
    ax_err.legend(lines[0] + lines2[0], lines[1] + lines2[1], fontsize=7, loc="upper right")
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=130, facecolor="white")
    path = Path(path)
    write_atomic(path, buf.getvalue())
    return path
