"""The atlas of a sweep: heatmaps over speed x stride of what each point gave.

Panels: the outcome (converged and passing the physics checks, converged but
failing them, not converged, error), the cost of transport [-], the solve time
[s] and, where the sweep simulated, survival in Drake. Reads the rows of
:func:`footfall.sweep` (a DataFrame with :data:`footfall.sweeps.COLUMNS`) and
nothing else.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from footfall.errors import ParameterError
from footfall.viz.figures import _figure, _save

#: outcome classes of a point: (label, colour)
OUTCOMES = (
    ("error", "#7f1d1d"),
    ("not converged", "#d9d9d9"),
    ("checks fail", "#f4a261"),
    ("converged, checks pass", "#2a9d8f"),
)
SURVIVAL = (
    ("not simulated", "#d9d9d9"),
    ("fell", "#e76f51"),
    ("up, not following", "#e9c46a"),
    ("followed the plan", "#2a9d8f"),
)
MISSING = "#eeeeee"  # cells without a value (e.g. no cost of transport: not converged)
ANNOTATE_MAX = 12  # write values into the cells up to this many per axis


def _grid(rows, column: str, speeds, strides) -> np.ndarray:
    """[strides, speeds] of ``column`` (nan where missing)."""
    out = np.full((len(strides), len(speeds)), np.nan)
    si = {v: i for i, v in enumerate(speeds)}
    di = {v: i for i, v in enumerate(strides)}
    for s, d, value in zip(rows["speed"], rows["stride"], rows[column]):
        out[di[d], si[s]] = np.nan if value is None or value is np.nan else float(value)
    return out


def _outcome(rows) -> np.ndarray:
    err = rows["error"].notna().to_numpy()
    conv = rows["converged"].fillna(False).to_numpy(dtype=bool)
    ok = rows["checks_passed"].fillna(False).to_numpy(dtype=bool)
    return np.where(err, 0, np.where(~conv, 1, np.where(ok, 3, 2))).astype(float)


def _survival(rows) -> np.ndarray:
    """0 not simulated, 1 fell, 2 stayed up without following the plan, 3 followed it."""
    up = rows["survived"]
    follow = rows["followed"].fillna(False).to_numpy(dtype=bool)
    return np.where(
        up.isna(), 0, np.where(~up.fillna(False).to_numpy(dtype=bool), 1, np.where(follow, 3, 2))
    )


def _axes(ax, speeds, strides) -> None:
    ax.set_xticks(range(len(speeds)), [f"{v:.3g}" for v in speeds], rotation=90)
    ax.set_yticks(range(len(strides)), [f"{v:.3g}" for v in strides])
    ax.set_xlabel("speed [m/s]")
    ax.set_ylabel("stride [m]")
    ax.set_aspect("auto")


def _categorical(fig, ax, values: np.ndarray, classes, title: str) -> None:
    from matplotlib.colors import ListedColormap
    from matplotlib.patches import Patch

    cmap = ListedColormap([c for _, c in classes])
    ax.imshow(values, origin="lower", cmap=cmap, vmin=-0.5, vmax=len(classes) - 0.5)
    present = sorted({int(v) for v in values[np.isfinite(values)].ravel()})
    ax.legend(
        handles=[Patch(color=classes[i][1], label=classes[i][0]) for i in present],
        loc="upper left",
        bbox_to_anchor=(0.0, -0.22),
        fontsize=7,
        frameon=False,
        ncol=2,
    )
    ax.set_title(title, fontsize=10)


def _continuous(fig, ax, values: np.ndarray, title: str, unit: str, fmt: str, log=False) -> None:
    import matplotlib
    from matplotlib.colors import LogNorm

    cmap = matplotlib.colormaps["viridis"].with_extremes(bad=MISSING)
    finite = values[np.isfinite(values)]
    norm = None
    if log and finite.size and finite.min() > 0:
        norm = LogNorm(vmin=finite.min(), vmax=max(finite.max(), finite.min() * 1.01))
    image = ax.imshow(np.ma.masked_invalid(values), origin="lower", cmap=cmap, norm=norm)
    fig.colorbar(image, ax=ax, label=unit, shrink=0.9)
    ax.set_title(title, fontsize=10)
    if max(values.shape) <= ANNOTATE_MAX and finite.size:
        mid = np.nanmedian(finite)
        for (i, j), v in np.ndenumerate(values):
            if np.isfinite(v):
                ax.text(
                    j,
                    i,
                    format(v, fmt),
                    ha="center",
                    va="center",
                    fontsize=6,
                    color="white" if v < mid else "black",
                )


def plot_atlas(rows, path: str | Path) -> Path:
    """Draw the atlas of one sweep (one robot, one gait) into ``path`` (PNG)."""
    if len(rows) == 0:
        raise ParameterError("the sweep has no rows to draw")
    pairs = sorted(set(zip(rows["robot"], rows["gait"])))
    if len(pairs) > 1:
        raise ParameterError(
            f"an atlas draws one robot and one gait; these rows hold {pairs}: select one"
        )
    robot, gait = pairs[0]
    speeds = sorted(set(rows["speed"]))
    strides = sorted(set(rows["stride"]))
    simulated = bool(rows["simulated"].fillna(False).any())
    panels = 4 if simulated else 3
    fig = _figure(4.4 * panels, 4.6)
    axes = fig.subplots(1, panels)
    rows = rows.reset_index(drop=True)
    outcome = rows.assign(_outcome=_outcome(rows))
    _categorical(fig, axes[0], _grid(outcome, "_outcome", speeds, strides), OUTCOMES, "outcome")
    _continuous(
        fig,
        axes[1],
        _grid(rows, "cost_of_transport", speeds, strides),
        "cost of transport (motors' positive work / m g d)",
        "[-]",
        ".2f",
    )
    _continuous(
        fig,
        axes[2],
        _grid(rows, "solve_time", speeds, strides),
        "solve time",
        "[s]",
        ".2g",
        log=True,
    )
    if simulated:
        survival = rows.assign(_survival=_survival(rows))
        _categorical(
            fig,
            axes[3],
            _grid(survival, "_survival", speeds, strides),
            SURVIVAL,
            "in Drake (5 strides)",
        )
    for ax in axes:
        _axes(ax, speeds, strides)
    n, conv = len(rows), int(rows["converged"].fillna(False).sum())
    ok = int(rows["checks_passed"].fillna(False).sum())
    title = f"{gait} on {robot}: {n} points, {conv} converged, {ok} pass the physics checks"
    if simulated:
        title += f", {int(rows['followed'].fillna(False).sum())} followed in simulation"
    fig.suptitle(title, fontsize=11)
    return _save(fig, Path(path))
