"""Sweeps: one gait planned at every point of a speed x stride grid, on Dask.

grid -> one Dask task per point (plain numbers in, a plain dict out: the
worker plans with :func:`footfall.nlp.plan_gait`, checks the plan, measures its effort
and, if asked, simulates it) -> one row per point, written to the Parquet
table ``DIR/sweep.parquet`` as its task finishes -> a pandas DataFrame, and
the atlas figure (:func:`footfall.viz.atlas.plot_atlas`).

Drake and CasADi objects cannot be pickled, so a task carries only names and
numbers and each worker process builds its problems itself. Every point of a
sweep has the same problem structure (robot, knot count), which
:class:`footfall.nlp.GaitProblem` caches per process: each worker builds it
once, on its first point, and re-solves it with new numbers after that (the
rows' ``structure_cached`` and ``worker`` say so).

The table is a Parquet dataset: a folder ``DIR/sweep.parquet`` holding one
file per finished point, each written whole under a temporary name and then
renamed, so a crash at any moment leaves every finished point and nothing
half-written. ``pandas.read_parquet("DIR/sweep.parquet")`` (or
:func:`read_table`) merges them. A sweep into a folder that already holds rows
runs only the points missing there (or that ended in an error, lack the
simulation asked for now, or were made with another iteration limit): an
interrupted sweep resumes where it stopped.

    >>> import footfall
    >>> rows = footfall.sweep("walk", [0.3, 0.4], [0.15, 0.2], out="runs/atlas")  # doctest: +SKIP
    >>> rows[["speed", "stride", "converged", "cost_of_transport"]]              # doctest: +SKIP
"""

from __future__ import annotations

import os
import socket
import sys
import time
import uuid
from collections.abc import Callable, Iterable
from pathlib import Path

import numpy as np

from footfall import __version__
from footfall.errors import FootfallError, ParameterError, ScheduleError
from footfall.gaits import Gait, get_gait
from footfall.nlp import plan_gait
from footfall.robot import Robot, get_robot

TABLE = "sweep.parquet"  # the table's folder inside DIR
CONNECT_TIMEOUT = 10.0  # [s] to reach a given scheduler
WORKER_TIMEOUT = 60.0  # [s] for a given scheduler to have at least one worker

#: The row schema: name, Arrow type, meaning [unit]. Solver and plan columns
#: are null where no plan was made (an error), plan measures are null where
#: the solver did not converge, simulation columns where there was no run.
COLUMNS: tuple[tuple[str, str, str], ...] = (
    ("robot", "string", "robot name"),
    ("gait", "string", "gait name"),
    ("speed", "float64", "mean forward speed asked [m/s]"),
    ("stride", "float64", "forward travel per cycle asked [m]"),
    ("converged", "bool", "the solver converged to a feasible local optimum"),
    ("status", "string", "the solver's status words, or 'error'"),
    ("iterations", "int64", "solver iterations"),
    ("max_iter", "int64", "the iteration limit asked (null: footfall's default)"),
    ("compiled", "bool", "the NLP's functions ran as compiled C (footfall.nlp.compiled)"),
    ("cost", "float64", "the NLP's objective at the solution [-]"),
    ("solve_time", "float64", "solver wall time [s]"),
    ("build_time", "float64", "problem build time [s] (milliseconds with a cached structure)"),
    ("structure_cached", "bool", "the problem structure came from the worker's cache"),
    ("checks_passed", "bool", "the plan passes the independent physics checks (plan.check().ok)"),
    ("checks_failed", "string", "names of the failed checks, comma-separated ('' if none)"),
    ("cost_of_transport", "float64", "motors' positive work / (m g d) [-] (footfall.energy)"),
    ("peak_torque", "float64", "largest planned joint torque |u| [N m]"),
    ("simulated", "bool", "a simulation was asked for this row"),
    ("survived", "bool", "the simulated robot did not fall (footfall.sim.simulate, 5 strides)"),
    ("followed", "bool", "it also finished and travelled >= 80% of the plan's distance"),
    ("speed_ratio", "float64", "simulated mean speed / planned speed [-]"),
    ("landing_error", "float64", "worst |simulated - planned| landing spot [m]"),
    ("sim_cost_of_transport", "float64", "the CoT of the simulated torques, if it survived [-]"),
    ("error", "string", "why the point has no (full) result: the exception, or the lost task"),
    ("worker", "string", "host:pid of the worker process that ran the point"),
    ("task_time", "float64", "wall time of the whole task on the worker [s]"),
)
COLUMN_NAMES = tuple(name for name, _, _ in COLUMNS)


def require_sweep_packages() -> None:
    """Raise a FootfallError naming the pip extra if Dask, pandas or pyarrow is missing."""
    import importlib.util

    missing = [
        m for m in ("distributed", "pandas", "pyarrow") if importlib.util.find_spec(m) is None
    ]
    if missing:
        raise FootfallError(
            f"sweeps need {', '.join(missing)}, which are not installed; "
            "pip install 'footfall[sweep]'"
        )


def _schema():
    import pyarrow as pa

    return pa.schema([(name, pa.type_for_alias(kind)) for name, kind, _ in COLUMNS])


# ------------------------------------------------------------------- points
def _key(robot: str, gait: str, speed: float, stride: float) -> tuple:
    return (robot, gait, round(float(speed), 9), round(float(stride), 9))


def _blank_row(
    robot: str,
    gait: str,
    speed: float,
    stride: float,
    simulate: bool,
    max_iter: int | None,
    compiled: bool = False,
) -> dict:
    row = dict.fromkeys(COLUMN_NAMES)
    row.update(robot=robot, gait=gait, speed=float(speed), stride=float(stride))
    row.update(simulated=bool(simulate), max_iter=max_iter, compiled=bool(compiled))
    row.update(converged=False)
    return row


def _message(e: BaseException) -> str:
    text = str(e).strip().splitlines()
    return f"{type(e).__name__}: {text[0] if text else ''}"[:500]


def run_point(
    robot: Robot | str,
    gait: Gait | str,
    speed: float,
    stride: float,
    simulate: bool = False,
    max_iter: int | None = None,
    compiled: bool = False,
) -> dict:
    """One point of a sweep, as a row (a dict of :data:`COLUMNS`); never raises:
    an exception becomes the row's ``error``. This is the Dask task: it takes a
    robot and a gait (plain data, or registry names) and numbers, returns plain
    values, and builds everything else (problem, solver, plant) in the worker."""
    t0 = time.perf_counter()
    name = getattr(robot, "name", robot)
    row = _blank_row(name, getattr(gait, "name", gait), speed, stride, simulate, max_iter, compiled)
    row["worker"] = f"{socket.gethostname()}:{os.getpid()}"
    try:
        _measure(row, robot, gait)
    except Exception as e:  # a point that fails is a row that says why
        row["error"] = _message(e)
        row["status"] = row["status"] or "error"  # what ran before the exception stays
    row["task_time"] = time.perf_counter() - t0
    return row


def _measure(row: dict, robot: Robot | str, gait: Gait | str) -> None:
    from footfall.energy import effort, simulated_effort

    plan = plan_gait(
        gait,
        robot=robot,
        speed=row["speed"],
        stride=row["stride"],
        solver_options=None if row["max_iter"] is None else {"max_iter": row["max_iter"]},
        compiled=row["compiled"],
        keep_failed=True,
    )
    s = plan.solver
    row.update(
        converged=bool(s["success"]),
        status=str(s["status"]),
        iterations=None if s.get("iterations") is None else int(s["iterations"]),
        cost=float(s["cost"]),
        solve_time=float(s["solve_time"]),
        build_time=float(s["build_time"]),
        structure_cached=bool(s["cached"]),
    )
    if not row["converged"]:
        return
    report = plan.check()
    row["checks_passed"] = bool(report.ok)
    row["checks_failed"] = ",".join(c.name for c in report.failed())
    e = effort(plan)
    row["cost_of_transport"] = e.cost_of_transport
    row["peak_torque"] = e.peak_torque
    if row["simulated"]:
        from footfall.sim import simulate as run_simulation

        sim = run_simulation(plan)
        m = sim.metrics
        row["survived"] = not m.fell
        row["followed"] = m.followed
        row["speed_ratio"] = float(m.speed_ratio)
        worst = m.touchdowns["worst_error"]
        row["landing_error"] = None if worst is None else abs(float(worst["error"]))
        if row["survived"]:
            row["sim_cost_of_transport"] = simulated_effort(sim).cost_of_transport


def _has_verdict(row: dict) -> bool:
    """A simulated row says whether the plan was followed (rows written before
    that column existed do not; their point is run again)."""
    return row["survived"] is None or row["followed"] is not None


def _worker_ready() -> str:
    """Run on each worker before a sweep: footfall imports there (this module
    and what it imports load when the worker unpickles this function)."""
    return __version__


# -------------------------------------------------------------------- table
def _table_path(out: str | os.PathLike) -> Path:
    return Path(out) / TABLE


def _file_name(row: dict) -> str:
    return f"{row['robot']}_{row['gait']}_v{row['speed']:.9g}_s{row['stride']:.9g}.parquet"


def _read_rows(out: str | os.PathLike) -> list[dict]:
    """The rows stored in ``out``'s table (none if it has none)."""
    import pyarrow.parquet as pq

    table = _table_path(out)
    if not table.exists():
        return []
    if not table.is_dir():
        raise ParameterError(
            f"{table} exists and is not a sweep table (a folder of Parquet files); "
            "choose another --out"
        )
    rows, schema = [], _schema()
    for path in sorted(table.glob("*.parquet")):
        try:
            part = pq.read_table(path, schema=schema).to_pylist()
        except Exception as e:  # noqa: BLE001 - a foreign or damaged file
            raise ParameterError(
                f"{path}: not a sweep row ({_message(e)}); delete it to run that point again"
            ) from None
        rows.extend(part)
    return rows


def _write_row(out: Path, row: dict) -> Path:
    """Write one row as its own Parquet file, atomically (temporary name, rename)."""
    import io

    import pyarrow as pa
    import pyarrow.parquet as pq

    from footfall.plan import write_atomic

    buf = io.BytesIO()
    pq.write_table(pa.Table.from_pylist([row], schema=_schema()), buf)
    path = _table_path(out) / _file_name(row)
    write_atomic(path, buf.getvalue())
    return path


def to_frame(rows: Iterable[dict]):
    """Rows as a pandas DataFrame with :data:`COLUMNS` (nullable booleans and
    integers: a missing value is <NA>), sorted by robot, gait, speed, stride."""
    import pandas as pd
    import pyarrow as pa

    table = pa.Table.from_pylist(list(rows), schema=_schema())
    types = {pa.bool_(): pd.BooleanDtype(), pa.int64(): pd.Int64Dtype()}
    frame = table.to_pandas(types_mapper=types.get)
    return frame.sort_values(["robot", "gait", "speed", "stride"], ignore_index=True)


def read_table(out: str | os.PathLike):
    """All rows stored in the sweep folder ``out`` (``out/sweep.parquet``), as
    :func:`to_frame` gives them."""
    require_sweep_packages()
    return to_frame(_read_rows(out))


# -------------------------------------------------------------------- sweep
#: The largest grid a sweep takes, per axis and in all: a bigger one cannot be
#: meant (10,000 walk points are about half an hour of solves on 2 workers).
MAX_AXIS_POINTS = 101
MAX_GRID_POINTS = 10_000
#: The most worker processes a local cluster starts (one per core is the default).
MAX_LOCAL_WORKERS = 256


def check_grid_size(speeds: int, strides: int) -> None:
    """Refuse a grid of `speeds` x `strides` points past :data:`MAX_AXIS_POINTS`
    per axis or :data:`MAX_GRID_POINTS` in all (ParameterError)."""
    for name, n in (("speeds", speeds), ("strides", strides)):
        if n > MAX_AXIS_POINTS:
            raise ParameterError(
                f"a sweep takes at most {MAX_AXIS_POINTS} {name}, got {n}; use a coarser grid"
            )
    if speeds * strides > MAX_GRID_POINTS:
        raise ParameterError(
            f"a sweep takes at most {MAX_GRID_POINTS:,} points, got {speeds} speeds x "
            f"{strides} strides = {speeds * strides:,}; use a coarser grid"
        )


def _grid_values(values, name: str, unit: str) -> list[float]:
    try:
        arr = np.atleast_1d(np.asarray(values, dtype=float)).ravel()
    except (TypeError, ValueError):
        raise ParameterError(f"{name}s must be numbers [{unit}], got {values!r}") from None
    if arr.size == 0:
        raise ParameterError(f"give at least one {name} [{unit}]")
    if not np.all(np.isfinite(arr)) or np.any(arr <= 0):
        raise ParameterError(f"{name}s must be positive numbers [{unit}], got {arr.tolist()}")
    return sorted({round(float(x), 9) for x in arr})


def _check_pair(gait: Gait, robot: Robot) -> None:
    if tuple(gait.feet) != tuple(robot.foot_names):
        raise ScheduleError(
            f"gait {gait.name!r} schedules feet {list(gait.feet)} but robot {robot.name!r} "
            f"has feet {robot.foot_names}"
        )


def local_workers() -> int:
    """Worker processes of the default local cluster: one per core this process may use."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # not on Linux
        return os.cpu_count() or 1


def local_cluster(workers: int | None = None):
    """The default cluster of a sweep: a Dask LocalCluster of ``workers`` processes
    (default: one per core) of one thread each, on loopback only."""
    from dask.distributed import LocalCluster

    return LocalCluster(
        n_workers=workers or local_workers(),
        threads_per_worker=1,
        processes=True,
        host="127.0.0.1",
        dashboard_address="127.0.0.1:0",
    )


def _connect(scheduler: str | None, workers: int | None):
    """A Dask client, and the local cluster it started (None for a given scheduler)."""
    from dask.distributed import Client

    if scheduler is None:
        cluster = local_cluster(workers)
        return Client(cluster), cluster
    try:
        client = Client(scheduler, timeout=CONNECT_TIMEOUT)
    except (OSError, ValueError, TypeError) as e:
        raise FootfallError(
            f"cannot reach the Dask scheduler at {scheduler!r} ({_message(e)}); start one with "
            "`dask scheduler` and give its tcp://HOST:PORT, or leave out the scheduler for a "
            "local cluster"
        ) from None
    try:
        client.wait_for_workers(1, timeout=WORKER_TIMEOUT)
        client.run(_worker_ready)
    except TimeoutError:
        client.close()
        raise FootfallError(
            f"the Dask scheduler at {scheduler} has had no worker for {WORKER_TIMEOUT:.0f} s; "
            f"start some with `dask worker {scheduler}`"
        ) from None
    except Exception as e:  # noqa: BLE001 - whatever a worker says when it cannot unpickle
        client.close()
        raise FootfallError(
            f"the workers of {scheduler} cannot run footfall ({_message(e)}); install this "
            "footfall in the workers' environment"
        ) from None
    return client, None


def _cluster_name(scheduler: str | None, client) -> str:
    n = len(client.scheduler_info().get("workers", {}))
    where = f"the cluster at {scheduler}" if scheduler else "a local cluster"
    return f"{where} of {_count(n, 'worker')}"


class _Progress:
    """One line on stderr per finished point, with a bar, and a closing summary."""

    WIDTH = 20

    def __init__(self, total: int, done: int, say: Callable[[str], None] | None):
        self.total, self.done, self.say = total, done, say
        self.t0 = time.perf_counter()
        self.new: list[dict] = []

    def point(self, row: dict) -> None:
        self.done += 1
        self.new.append(row)
        if self.say is None:
            return
        filled = round(self.WIDTH * self.done / max(self.total, 1))
        bar = "#" * filled + "-" * (self.WIDTH - filled)
        if row["error"]:
            what = f"ERROR {row['error']}"
        elif not row["converged"]:
            what = f"did not converge ({row['status']})"
        else:
            what = (
                f"converged, checks {'pass' if row['checks_passed'] else 'FAIL'}, "
                f"CoT {row['cost_of_transport']:.3f}, {row['solve_time']:.2f} s"
            )
            if row["simulated"]:
                what += (
                    ", followed in simulation"
                    if row["followed"]
                    else ", up in simulation, not following"
                    if row["survived"]
                    else ", FELL"
                )
        elapsed = time.perf_counter() - self.t0
        left = elapsed / len(self.new) * (self.total - self.done)
        self.say(
            f"[{bar}] {self.done}/{self.total}  speed {row['speed']:.3f} m/s, stride "
            f"{row['stride']:.3f} m: {what}  ({elapsed:.0f} s, ~{left:.0f} s left)"
        )

    def summary(self) -> str:
        """How the points went, and how often each worker built the problem structure."""
        rows = self.new
        built = {r["worker"] for r in rows if r["structure_cached"] is False}
        builds = sum(r["structure_cached"] is False for r in rows)
        reused = sum(r["structure_cached"] is True for r in rows)
        return (
            f"{_count(len(rows), 'point')} in {time.perf_counter() - self.t0:.1f} s: "
            f"{sum(bool(r['converged']) for r in rows)} converged, "
            f"{sum(bool(r['checks_passed']) for r in rows)} pass the checks, "
            f"{_count(sum(r['error'] is not None for r in rows), 'error')}; problem structure "
            f"built {_count(builds, 'time')} on {_count(len(built), 'worker process', 'es')}, "
            f"re-used for {_count(reused, 'solve')}"
        )


def _count(n: int, noun: str, plural: str = "s") -> str:
    return f"{n} {noun}{plural * (n != 1)}"


def sweep(
    gait: Gait | str,
    speeds,
    strides,
    *,
    robot: Robot | str | None = None,
    simulate: bool = False,
    out: str | os.PathLike | None = None,
    scheduler: str | None = None,
    workers: int | None = None,
    max_iter: int | None = None,
    compiled: bool = False,
    progress: Callable[[str], None] | bool = True,
):
    """Plan ``gait`` at every (speed, stride) of the grid, on a Dask cluster.

    Args:
        gait: a registered gait name or a Gait (shipped to the workers as
            data); its settings other than speed and stride stay.
        speeds: mean forward speeds [m/s]; strides: travel per cycle [m]
            (positive; each the grid's axis, duplicates dropped; at most
            :data:`MAX_AXIS_POINTS` each and :data:`MAX_GRID_POINTS` in all).
        robot: a robot, a registered robot name or a robot file
            (`footfall.robot.load_robot`); default: the gait's
            (:attr:`footfall.gaits.Gait.robot`).
        simulate: also run each converged plan in Drake (5 strides).
        out: the sweep folder: rows go to ``out/sweep.parquet`` as they
            finish, and points already there are not run again (None: keep
            the rows in memory only).
        scheduler: the address of a running Dask scheduler (``tcp://HOST:PORT``),
            whose workers must have footfall installed; None starts a local
            cluster of ``workers`` processes (at most :data:`MAX_LOCAL_WORKERS`),
            one thread each (default: one per core).
        max_iter: IPOPT's iteration limit per point (default: footfall's,
            3000): bounds the time spent on points that do not converge.
            Rows made with another limit are run again.
        compiled: evaluate the NLP's functions as compiled C, about twice
            as fast a solve; each worker needs a C compiler, and the first
            build of a problem structure takes seconds (then it is cached on
            disk).
        progress: True prints a line per point to stderr; a callable gets the
            lines instead; False is silent.

    Returns:
        A pandas DataFrame, one row per grid point (:data:`COLUMNS`), sorted by speed
        and stride: the points run now and those found in ``out``.

    Raises:
        FootfallError: bad input, an unreachable scheduler, an unwritable
            ``out``; raised before anything is written.
    """
    require_sweep_packages()
    g = get_gait(gait)
    r = get_robot(g.robot if robot is None else robot)
    _check_pair(g, r)
    speeds, strides = _grid_values(speeds, "speed", "m/s"), _grid_values(strides, "stride", "m")
    check_grid_size(len(speeds), len(strides))
    grid = [(s, d) for s in speeds for d in strides]
    if workers is not None and scheduler is not None:
        raise ParameterError(
            "workers sets the size of the local cluster; a given scheduler has its own workers"
        )
    for name, value in (("workers", workers), ("max_iter", max_iter)):
        if value is not None and (
            isinstance(value, bool) or not isinstance(value, int) or value < 1
        ):
            raise ParameterError(f"{name} must be a whole number >= 1, got {value!r}")
    if workers is not None and workers > MAX_LOCAL_WORKERS:
        raise ParameterError(
            f"a local cluster takes at most {MAX_LOCAL_WORKERS} workers (this machine has "
            f"{local_workers()} cores), got {workers}"
        )
    settings = {"simulate": bool(simulate), "max_iter": max_iter, "compiled": bool(compiled)}
    say = (lambda line: print(line, file=sys.stderr, flush=True)) if progress is True else progress
    say = say or None
    rows = {}
    for row in _read_rows(out) if out is not None else []:
        rows[_key(row["robot"], row["gait"], row["speed"], row["stride"])] = row
    keys = {_key(r.name, g.name, s, d): (s, d) for s, d in grid}

    def finished(key) -> bool:
        row = rows.get(key)
        return (
            row is not None
            and row["error"] is None
            and (not simulate or row["simulated"] and _has_verdict(row))
            and row["max_iter"] == max_iter
        )

    todo = [key for key in keys if not finished(key)]
    mine = [rows[key] for key in keys if finished(key)]
    found = f", {len(keys) - len(todo)} of them already in {out}" if out is not None else ""
    header = f"sweep {g.name} on {r.name}: {_count(len(keys), 'point')}{found}"
    if todo:
        mine += _run(todo, keys, g, r, settings, out, scheduler, workers, say, header)
    elif say:
        say(f"{header}; nothing to run")
    return to_frame(mine)


#: times a point lost with its worker (not one that killed workers) is submitted again
RESUBMITS = 2


def _crashed(e: BaseException) -> bool:
    """The task itself killed the workers it ran on (Dask's KilledWorker, after
    the scheduler's own retries): it is a row with its error, not run again."""
    return type(e).__name__ == "KilledWorker"


def _run(todo, keys, g, r, settings, out, scheduler, workers, say, header: str) -> list[dict]:
    from dask.distributed import as_completed

    client, cluster = _connect(scheduler, workers)
    futures = {}
    progress = _Progress(len(keys), len(keys) - len(todo), say)
    try:
        if out is not None:
            try:
                _table_path(out).mkdir(parents=True, exist_ok=True)
            except OSError as e:
                raise ParameterError(f"out {out}: cannot write there ({e.strerror or e})") from None
            for stale in _table_path(out).glob(".*.tmp"):  # a crash's temporary files
                stale.unlink(missing_ok=True)
        if say:
            say(
                f"{header}; running {_count(len(todo), 'point')} on "
                f"{_cluster_name(scheduler, client)}"
            )
        token = uuid.uuid4().hex[:8]

        def submit(speed: float, stride: float, attempt: int = 0):
            future = client.submit(
                run_point,
                r,
                g,
                speed,
                stride,
                **settings,
                key=f"footfall-point-{r.name}-{g.name}-{speed:.9g}-{stride:.9g}-{token}-{attempt}",
            )
            futures[future] = (speed, stride, attempt)
            return future

        for key in todo:
            submit(*keys[key])
        pending = as_completed(list(futures))
        for future in pending:
            speed, stride, attempt = futures[future]
            try:
                row = future.result()
            except Exception as e:  # noqa: BLE001 - workers died under it (KilledWorker), ...
                if not _crashed(e) and attempt < RESUBMITS:
                    # a result lost with its worker before it was gathered: run it again
                    pending.add(submit(speed, stride, attempt + 1))
                    continue
                row = _blank_row(r.name, g.name, speed, stride, **settings)
                row.update(status="error", error=f"the cluster lost the task: {_message(e)}")
            if out is not None:
                _write_row(Path(out), row)
            progress.point(row)
    finally:
        for future in futures:
            future.cancel()
        client.close()
        if cluster is not None:
            cluster.close()
    if say:
        say(progress.summary())
    return progress.new
