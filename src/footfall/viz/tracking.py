"""The tracking figure of a simulation: planned against simulated motion and forces."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from footfall.viz.figures import _save


def plot_tracking(result, path: str | Path) -> Path:
    """One PNG: base x, height, pitch (and roll and yaw for a spatial robot),
    the joint angles, and each foot's normal and tangential (x) force,
    planned (dashed) against simulated (solid), with the planned stance
    shaded. ``result`` is a :class:`footfall.sim.SimResult`."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    ref = result.reference
    log = result.log
    base = ref.base
    names = ref.plan.position_names
    t = log.t
    tr = np.linspace(ref.t[0], ref.t[-1], max(200, 20 * len(ref.t)))
    s = ref.sample(tr)
    n_feet = len(ref.plan.feet)
    angles_ref, angles_sim = base.roll_pitch_yaw(s["q"]), base.roll_pitch_yaw(log.q)
    # (label, planned, simulated) per panel
    panels = [
        ("base x [m]", s["q"][:, base.x], log.q[:, base.x]),
        ("base height [m]", s["q"][:, base.up], log.q[:, base.up]),
        ("pitch [rad]", angles_ref[:, 1], angles_sim[:, 1]),
    ]
    if not base.planar:
        panels += [
            ("roll [rad]", angles_ref[:, 0], angles_sim[:, 0]),
            ("yaw [rad]", angles_ref[:, 2], angles_sim[:, 2]),
        ]
    panels += [
        (f"{n} [rad]", s["q"][:, i], log.q[:, i])
        for i, n in enumerate(names)
        if i not in base.coordinates
    ]
    rows = len(panels) + n_feet
    fig = Figure(figsize=(9, 1.7 * rows))
    FigureCanvasAgg(fig)
    axes = fig.subplots(rows, 1, sharex=True)
    stance_t = ref.t

    def shade(ax, k):
        st = ref.stance[k]
        for n in range(len(stance_t) - 1):
            if st[n]:
                ax.axvspan(stance_t[n], stance_t[n + 1], color="0.92", lw=0)

    for ax, (label, planned, simulated) in zip(axes, panels):
        ax.plot(tr, planned, "--", color="0.35", lw=1.2, label="plan")
        ax.plot(t, simulated, color="C0", lw=1.2, label="simulated")
        ax.set_ylabel(label, fontsize=8)
        ax.tick_params(labelsize=7)
    axes[0].legend(fontsize=7, loc="upper left")
    for k in range(n_feet):
        ax = axes[len(panels) + k]
        shade(ax, k)
        f = ref.force[k]
        tt = np.repeat(ref.t, 2)[1:-1]
        ax.plot(tt, np.repeat(f[:, 2], 2), "--", color="0.35", lw=1.0, label="plan normal")
        ax.plot(tt, np.repeat(f[:, 0], 2), ":", color="0.35", lw=1.0, label="plan tangential")
        ax.plot(t, log.foot_force[:, k, 2], color="C3", lw=0.9, label="sim normal")
        ax.plot(t, log.foot_force[:, k, 0], color="C2", lw=0.9, label="sim tangential")
        ax.set_ylabel(f"{ref.plan.feet[k].name} foot\nforce [N]", fontsize=8)
        ax.tick_params(labelsize=7)
        if k == 0:
            ax.legend(fontsize=6, ncol=4, loc="upper left")
    axes[-1].set_xlabel("time [s]  (grey: planned stance)", fontsize=8)
    m = result.metrics
    fig.suptitle(
        f"{ref.plan.gait.get('name', '?')}: {m.controller} controller, "
        f"{m.contact_model_ran} contact, "
        + ("FELL: " + m.fall_reason if m.fell else "stayed up")
        + f"; speed {m.mean_speed:.3f} m/s (plan {m.planned_speed:.3f})",
        fontsize=9,
    )
    fig.tight_layout()
    return _save(fig, Path(path), dpi=90)
