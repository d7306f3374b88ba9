"""`footfall sweep GAIT`: plan a gait over a speed x stride grid on Dask; write the
row table DIR/sweep.parquet and the atlas DIR/atlas.png."""

from __future__ import annotations

from pathlib import Path

from footfall.commands import DefaultsHelpFormatter, integer, writable_folder
from footfall.errors import ParameterError
from footfall.nlp.solve import IPOPT_DEFAULTS
from footfall.robot import ROBOTS
from footfall.sweeps import (
    MAX_AXIS_POINTS,
    MAX_GRID_POINTS,
    MAX_LOCAL_WORKERS,
    check_grid_size,
)


def grid_axis(text: str, option: str, unit: str) -> list[float]:
    """``A:B:K`` -> K values from A to B, evenly spaced; a single number -> [A].
    K is at most :data:`footfall.sweeps.MAX_AXIS_POINTS`."""
    import numpy as np

    parts = text.split(":")
    try:
        if not text.isascii():  # float() and int() also read other scripts' digits
            raise ValueError
        if len(parts) == 1:
            return [float(parts[0])]
        if len(parts) == 3:
            a, b, k = float(parts[0]), float(parts[1]), int(parts[2])
            if k > MAX_AXIS_POINTS:
                raise ParameterError(
                    f"{option} {text}: at most {MAX_AXIS_POINTS} values per axis, got K = {k}"
                )
            if k >= 1 and (k > 1 or a == b):
                return np.linspace(a, b, k).tolist()
    except ValueError:
        pass
    raise ParameterError(
        f"{option} takes A:B:K, K values from A to B [{unit}] (K a whole number >= 1, "
        f"e.g. 0.2:0.6:5), or one value; got {text!r}"
    )


def register(sub) -> None:
    p = sub.add_parser(
        "sweep",
        help="plan a gait over a grid of speeds x strides, on Dask",
        description=(
            "Plan GAIT at every point of a speed x stride grid with the fixed-mode NLP, check "
            "each plan and measure its cost of transport, on a Dask cluster (a local one by "
            "default: one worker process per core). Each finished point is a row appended to "
            "DIR/sweep.parquet; a sweep into a folder that has rows runs only the missing "
            "points. Draws the atlas DIR/atlas.png (heatmaps over speed x stride)."
        ),
        formatter_class=DefaultsHelpFormatter,
    )
    p.add_argument("gait", help="gait name (see `footfall gaits`)")
    p.add_argument(
        "--speed",
        metavar="A:B:K",
        help="mean forward speeds: K from A to B, or one value [m/s] (default: the gait's); "
        f"K at most {MAX_AXIS_POINTS}, at most {MAX_GRID_POINTS:,} points in all",
    )
    p.add_argument(
        "--stride",
        metavar="A:B:K",
        help="forward travel per cycle: K from A to B, or one value [m] (default: the gait's); "
        f"K at most {MAX_AXIS_POINTS}",
    )
    p.add_argument(
        "--robot",
        help=f"robot to plan for: a name ({', '.join(sorted(ROBOTS))}) or a robot file (.json); "
        "default: the robot the gait is made for, else planar_littledog",
    )
    p.add_argument(
        "--simulate",
        action="store_true",
        help="also run each converged plan in Drake's physics for 5 strides (survival, "
        "speed ratio, landing error)",
    )
    p.add_argument(
        "--out", type=Path, required=True, metavar="DIR", help="sweep folder (rows and atlas)"
    )
    p.add_argument(
        "--scheduler",
        metavar="tcp://HOST:PORT",
        help="a running Dask scheduler to use (its workers need footfall installed); "
        "default: start a local cluster",
    )
    p.add_argument(
        "--max-iter",
        type=integer,
        metavar="N",
        help="IPOPT iteration limit per point, to bound the time spent on points that do not "
        f"converge (default: {IPOPT_DEFAULTS['max_iter']})",
    )
    p.add_argument(
        "--compiled",
        action="store_true",
        help="evaluate the NLP's functions as compiled C: about twice as fast a solve; "
        "needs a C compiler on each worker, and a few seconds once per problem structure",
    )
    p.add_argument(
        "--workers",
        type=integer,
        metavar="N",
        help="worker processes of the local cluster, at most "
        f"{MAX_LOCAL_WORKERS} (default: one per core)",
    )
    p.set_defaults(func=run)


def run(args) -> int:
    import footfall
    from footfall.viz.atlas import plot_atlas

    gait = footfall.get_gait(args.gait)
    # an empty value is refused by grid_axis, not taken for the gait's
    speeds = [gait.speed] if args.speed is None else grid_axis(args.speed, "--speed", "m/s")
    strides = [gait.stride] if args.stride is None else grid_axis(args.stride, "--stride", "m")
    check_grid_size(len(speeds), len(strides))
    out = writable_folder(args.out)
    rows = footfall.sweep(
        gait,
        speeds,
        strides,
        robot=args.robot,
        simulate=args.simulate,
        out=out,
        scheduler=args.scheduler,
        workers=args.workers,
        max_iter=args.max_iter,
        compiled=args.compiled,
    )
    print(f"wrote {out / 'sweep.parquet'} (this grid: {len(rows)} rows)")
    print(f"wrote {plot_atlas(rows, out / 'atlas.png')}")
    errors = int(rows["error"].notna().sum())
    if errors:
        print(f"{errors} points ended in an error (the 'error' column); run again to retry them")
    return 1 if errors else 0
