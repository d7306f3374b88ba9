"""Sweeps on Dask: the same rows on a local cluster and on separately started
scheduler and workers, nothing lost when a worker dies, resume, bad input,
the cost of transport and the atlas."""

import math
import os
import re
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

import footfall
from footfall import sweeps
from footfall.cli import main
from footfall.commands.sweep import grid_axis
from footfall.energy import Effort, effort
from footfall.errors import ParameterError

# a 3 x 3 walk grid on which every point converges
SPEEDS = [0.4, 0.45, 0.5]
STRIDES = [0.15, 0.2, 0.25]
SAME = ["robot", "gait", "speed", "stride", "converged", "status", "iterations", "checks_passed"]
CLOSE = ["cost", "cost_of_transport", "peak_torque"]


def run_cli(capsys, *argv):
    code = main([str(a) for a in argv])
    out = capsys.readouterr()
    return code, out.out, out.err


@pytest.fixture(scope="module")
def local_rows(tmp_path_factory):
    """The 3 x 3 sweep on a 2-worker LocalCluster."""
    out = tmp_path_factory.mktemp("local")
    rows = footfall.sweep("walk", SPEEDS, STRIDES, out=out, workers=2, progress=False)
    return out, rows


def assert_same_rows(a: pd.DataFrame, b: pd.DataFrame) -> None:
    assert len(a) == len(b)
    pd.testing.assert_frame_equal(a[SAME], b[SAME])
    for column in CLOSE:
        np.testing.assert_allclose(a[column], b[column], rtol=1e-6, err_msg=column)


def assert_structure_built_once_per_worker(rows: pd.DataFrame) -> None:
    builds = rows[~rows["structure_cached"]]
    assert builds["worker"].is_unique  # never twice in one process
    assert rows["structure_cached"].sum() >= len(rows) - builds["worker"].nunique()


# ------------------------------------------------------------ the clusters
@pytest.mark.slow
def test_local_cluster_sweep_gives_a_row_per_point(local_rows):
    out, rows = local_rows
    assert len(rows) == 9 and set(zip(rows.speed, rows.stride)) == {
        (s, d) for s in SPEEDS for d in STRIDES
    }
    assert rows["converged"].all() and rows["checks_passed"].notna().all()
    # a row is what footfall.plan and plan.check give for that point in this process
    one = rows.iloc[4]
    plan = footfall.plan("walk", speed=one.speed, stride=one.stride)
    assert one.cost == pytest.approx(plan.solver["cost"], rel=1e-6)
    assert one.checks_passed == plan.check().ok
    assert one.cost_of_transport == pytest.approx(effort(plan).cost_of_transport, rel=1e-6)
    assert rows["error"].isna().all()
    assert rows["worker"].nunique() == 2  # both workers ran points
    assert_structure_built_once_per_worker(rows)
    assert (rows["cost_of_transport"] > 0).all()
    assert (rows["peak_torque"] <= 5.0 + 1e-5).all()  # the URDF's effort limit
    assert not rows["simulated"].any() and rows["survived"].isna().all()
    # the table on disk is the same rows, and plain pandas reads it
    assert_same_rows(sweeps.read_table(out), rows)
    assert len(pd.read_parquet(out / "sweep.parquet")) == 9


def _start(*argv, stderr=subprocess.PIPE):
    return subprocess.Popen(
        [sys.executable, "-m", "distributed.cli." + argv[0], *argv[1:]],
        stdout=subprocess.DEVNULL,
        stderr=stderr,
        text=True,
    )


def _scheduler_address(proc, timeout=60.0) -> str:
    found, lines = [], []

    def read():
        for line in proc.stderr:
            lines.append(line)
            m = re.search(r"Scheduler at:\s+(tcp://127\.0\.0\.1:\d+)", line)
            if m and not found:
                found.append(m.group(1))

    threading.Thread(target=read, daemon=True).start()  # also keeps the pipe drained
    t0 = time.monotonic()
    while not found and time.monotonic() - t0 < timeout and proc.poll() is None:
        time.sleep(0.05)
    assert found, "".join(lines)
    return found[0]


@pytest.mark.slow
def test_separate_scheduler_and_workers_give_the_same_rows(local_rows, tmp_path):
    """`dask scheduler` and two `dask worker` processes on loopback, as a cluster is used."""
    _, expected = local_rows
    procs = [
        _start(
            "dask_scheduler",
            *("--host", "127.0.0.1", "--port", "0", "--dashboard-address", "127.0.0.1:0"),
        )
    ]
    try:
        address = _scheduler_address(procs[0])
        for _ in range(2):
            procs.append(
                _start(
                    "dask_worker",
                    address,
                    "--host",
                    "127.0.0.1",
                    "--nthreads",
                    "1",
                    "--dashboard-address",
                    "127.0.0.1:0",
                    stderr=subprocess.DEVNULL,
                )
            )
        from dask.distributed import Client

        with Client(address, timeout=30) as client:
            client.wait_for_workers(2, timeout=60)
        rows = footfall.sweep(
            "walk", SPEEDS, STRIDES, out=tmp_path, scheduler=address, progress=False
        )
    finally:
        for p in reversed(procs):
            p.kill()
            p.wait(timeout=30)
    assert_same_rows(rows, expected)
    assert rows["error"].isna().all()
    assert_structure_built_once_per_worker(rows)


def _kill_a_worker_when_rows_appear(client, out: Path, rows_first: int, killed: list):
    """In a thread: once `rows_first` rows are on disk, SIGKILL one worker."""
    pids = client.run(os.getpid)

    def watch():
        table = out / "sweep.parquet"
        while len(list(table.glob("*.parquet"))) < rows_first:
            time.sleep(0.02)
        pid = next(iter(pids.values()))
        killed.append((pid, len(list(table.glob("*.parquet")))))
        os.kill(pid, signal.SIGKILL)

    thread = threading.Thread(target=watch, daemon=True)
    thread.start()
    return thread


def _sweep_killing_a_worker(out: Path, rows_first: int):
    """The 3 x 3 sweep on a 2-worker LocalCluster, one worker SIGKILLed once
    `rows_first` rows are on disk; the rows, and (pid, rows on disk then)."""
    from dask.distributed import Client

    killed = []
    with sweeps.local_cluster(2) as cluster, Client(cluster) as client:
        watcher = _kill_a_worker_when_rows_appear(client, out, rows_first, killed)
        rows = footfall.sweep(
            "walk", SPEEDS, STRIDES, out=out, scheduler=cluster.scheduler_address, progress=False
        )
        watcher.join(timeout=5)
    return rows, killed[0]


@pytest.mark.slow
def test_a_worker_killed_mid_sweep_loses_no_point(tmp_path):
    rows, (pid, rows_then) = _sweep_killing_a_worker(tmp_path, 1)
    assert rows_then < 9  # the kill came in the middle of the sweep
    assert rows["error"].isna().all(), rows["error"].dropna().tolist()
    assert len(rows) == 9 and rows["converged"].all()
    assert len(sweeps.read_table(tmp_path)) == 9


def test_only_a_task_that_killed_its_workers_is_not_run_again():
    """A point whose result was lost with a worker (the client cannot gather
    it: seen in CI as a RuntimeError from distributed) is submitted again;
    one that killed the workers it ran on (KilledWorker) is a row with its
    error, which the next sweep into the folder retries."""
    from distributed.scheduler import KilledWorker

    assert sweeps._crashed(KilledWorker("footfall-point-x", "tcp://127.0.0.1:1", 0))
    assert not sweeps._crashed(RuntimeError("gather failed: the worker holding it died"))
    assert not sweeps._crashed(OSError("connection reset"))


@pytest.mark.slow
def test_a_crashed_task_is_a_row_with_its_error_and_resume_reruns_it(tmp_path):
    """With no retries allowed, the task on a killed worker fails (KilledWorker):
    it is a row saying so, not a lost point; the next sweep into the folder runs
    only it (and nothing that finished)."""
    import dask
    import distributed  # noqa: F401 - loads its config, which set() below must not drop on exit

    with dask.config.set({"distributed.scheduler.allowed-failures": 0}):
        rows, _ = _sweep_killing_a_worker(tmp_path, 2)
    assert len(rows) == 9
    crashed = rows[rows["error"].notna()]
    assert len(crashed) >= 1
    assert crashed["error"].str.startswith("the cluster lost the task: KilledWorker").all()
    assert (crashed["status"] == "error").all() and not crashed["converged"].any()
    good = rows[rows["error"].isna()].set_index(["speed", "stride"])
    # a crash's temporary file is ignored and cleaned up
    (tmp_path / "sweep.parquet" / ".row.parquet.123.tmp").write_bytes(b"half")
    lines = []
    again = footfall.sweep("walk", SPEEDS, STRIDES, out=tmp_path, workers=1, progress=lines.append)
    assert f"9 points, {9 - len(crashed)} of them already in" in lines[0]
    assert again["error"].isna().all() and again["converged"].all()
    kept = again.set_index(["speed", "stride"]).loc[good.index]
    assert (kept["worker"] == good["worker"]).all()  # finished points were not run again
    assert not list((tmp_path / "sweep.parquet").glob(".*"))


# ------------------------------------------------------------------ the CLI
@pytest.mark.slow
def test_cli_sweep_writes_table_and_atlas_and_resumes(tmp_path, capsys):
    out = tmp_path / "atlas"
    argv = ["sweep", "walk", "--speed", "0.4:0.5:2", "--stride", "0.2", "--out", out]
    code, stdout, stderr = run_cli(capsys, *argv, "--workers", "1")
    assert code == 0, stderr
    assert "2/2" in stderr and "problem structure built 1 time on 1 worker process" in stderr
    assert (out / "atlas.png").stat().st_size > 10_000
    assert len(pd.read_parquet(out / "sweep.parquet")) == 2
    code, stdout, stderr = run_cli(capsys, *argv)
    assert code == 0 and "2 points, 2 of them already in" in stderr
    assert "running" not in stderr  # nothing left to run: no cluster started


@pytest.mark.parametrize(
    "args, message",
    [
        (["--speed", "0.2:0.6"], "--speed takes A:B:K"),
        (["--speed=-0.2:0.6:3"], "speeds must be positive numbers [m/s]"),
        (["--speed", "0.2:0.6:0"], "--speed takes A:B:K"),
        (["--speed", "0.2:0.6:2.5"], "--speed takes A:B:K"),
        (["--stride", "a:b:c"], "--stride takes A:B:K"),
        (["--stride", "0"], "strides must be positive numbers [m]"),
        (["--robot", "robbie"], "unknown robot 'robbie'"),
        (["--workers", "0"], "workers must be a whole number >= 1"),
        (["--max-iter", "0"], "max_iter must be a whole number >= 1"),
        (["--workers", "2", "--scheduler", "tcp://127.0.0.1:9"], "a given scheduler has its own"),
        (["--scheduler", "tcp://127.0.0.1:9"], "cannot reach the Dask scheduler"),
        (["--scheduler", "nonsense"], "cannot reach the Dask scheduler"),
    ],
)
def test_bad_input_is_one_line_and_writes_nothing(tmp_path, capsys, monkeypatch, args, message):
    monkeypatch.setattr(sweeps, "CONNECT_TIMEOUT", 1.0)
    out = tmp_path / "new" / "sweep"
    code, stdout, stderr = run_cli(capsys, "sweep", "walk", *args, "--out", out)
    assert code == 2
    assert stderr.startswith("footfall sweep: error: ") and message in stderr, stderr
    assert "Traceback" not in stderr and stderr.count("error:") == 1
    assert not (tmp_path / "new").exists()


def test_help_names_units_and_only_meaningful_defaults(capsys):
    from footfall.cli import build_parser

    with pytest.raises(SystemExit):
        build_parser().parse_args(["sweep", "--help"])
    text = capsys.readouterr().out
    assert "[m/s]" in text and "[m]" in text and "tcp://HOST:PORT" in text
    assert "(default: None)" not in text and "(default: False)" not in text


def test_unknown_gait_and_unwritable_out(tmp_path, capsys):
    code, _, stderr = run_cli(capsys, "sweep", "hop", "--out", tmp_path / "x")
    assert code == 2 and "unknown gait 'hop'" in stderr and not (tmp_path / "x").exists()
    blocker = tmp_path / "file"
    blocker.write_text("not a folder")
    code, _, stderr = run_cli(capsys, "sweep", "walk", "--out", blocker)
    assert code == 2 and "exists and is not a folder" in stderr
    code, _, stderr = run_cli(capsys, "sweep", "walk", "--out", blocker / "below")
    assert code == 2 and "cannot write there" in stderr


def test_grid_axis():
    assert grid_axis("0.2:0.6:5", "--speed", "m/s") == pytest.approx([0.2, 0.3, 0.4, 0.5, 0.6])
    assert grid_axis("0.3", "--speed", "m/s") == [0.3]
    assert grid_axis("0.3:0.3:1", "--speed", "m/s") == [0.3]
    for bad in ("", "0.2:0.6", "0.2:0.6:1", "0.2:x:3", "1:2:3:4"):
        with pytest.raises(ParameterError, match="takes A:B:K"):
            grid_axis(bad, "--speed", "m/s")


def test_a_grid_that_cannot_be_meant_is_refused_up_front(tmp_path, capsys):
    """At most MAX_AXIS_POINTS per axis and MAX_GRID_POINTS in all: a one-line
    error before any work (K = 10^8 is not even allocated), nothing written."""
    assert len(grid_axis(f"0.1:1:{sweeps.MAX_AXIS_POINTS}", "--speed", "m/s")) == 101
    with pytest.raises(ParameterError, match="at most 101 values per axis, got K = 100000000"):
        grid_axis("0.1:1:100000000", "--speed", "m/s")
    for argv, words in (
        (["--speed", "0.1:1:100000000"], "at most 101 values per axis"),
        (["--speed", "0.1:1:101", "--stride", "0.1:0.3:101"], "at most 10,000 points"),
    ):
        out = tmp_path / "o"
        code, _, stderr = run_cli(capsys, "sweep", "walk", *argv, "--out", out)
        assert code == 2 and words in stderr, stderr
        assert len(stderr.strip().splitlines()) == 1 and "Traceback" not in stderr
        assert not out.exists()
    with pytest.raises(ParameterError, match="at most 10,000 points"):
        footfall.sweep("walk", np.linspace(0.1, 1, 101), np.linspace(0.1, 0.3, 100), progress=False)
    with pytest.raises(ParameterError, match="at most 101 speeds"):
        footfall.sweep("walk", np.linspace(0.1, 1, 102), [0.2], progress=False)


def test_library_rejects_a_gait_the_robot_cannot_walk():
    gait = footfall.get_gait("walk").with_(feet=("left", "right"))
    with pytest.raises(footfall.FootfallError, match="schedules feet"):
        footfall.sweep(gait, [0.4], [0.2], progress=False)


# -------------------------------------------------------- one point, no Dask
def test_a_failing_point_is_a_row_with_its_error():
    row = sweeps.run_point("planar_littledog", "walk", 0.4, -0.1)
    assert set(row) == set(sweeps.COLUMN_NAMES)
    assert row["error"].startswith("ParameterError: ") and row["status"] == "error"
    assert row["converged"] is False and row["worker"].endswith(f":{os.getpid()}")


def test_a_compiled_point_says_so_and_matches_the_plain_one():
    from footfall.nlp import compiled

    if compiled.compiler() is None:
        pytest.skip("no C compiler on this machine")
    plain = sweeps.run_point("planar_littledog", "pronk", 0.5, 0.2)
    fast = sweeps.run_point("planar_littledog", "pronk", 0.5, 0.2, compiled=True)
    assert fast["error"] is None and fast["converged"] and fast["compiled"]
    assert plain["compiled"] is False
    assert fast["iterations"] == plain["iterations"]
    assert fast["cost"] == pytest.approx(plain["cost"], rel=1e-9)


def test_a_table_written_before_the_compiled_column_still_reads(tmp_path):
    """Rows from an older footfall, without the `compiled` column, read with it null."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    row = sweeps.run_point("planar_littledog", "walk", 0.4, -0.1)
    old = {k: v for k, v in row.items() if k != "compiled"}
    folder = tmp_path / "sweep.parquet"
    folder.mkdir()
    pq.write_table(pa.Table.from_pylist([old]), folder / "old.parquet")
    rows = sweeps.read_table(tmp_path)
    assert len(rows) == 1 and rows["compiled"].isna().all()


@pytest.mark.slow
def test_simulated_point_has_the_simulation_columns():
    row = sweeps.run_point("planar_littledog", "rigid-walk", 0.4, 0.2, simulate=True)
    assert row["error"] is None and row["converged"] and row["simulated"]
    assert isinstance(row["survived"], bool) and isinstance(row["followed"], bool)
    assert row["survived"] or not row["followed"]
    assert math.isfinite(row["speed_ratio"]) and row["landing_error"] >= 0
    if row["survived"]:
        assert row["sim_cost_of_transport"] > 0


# ------------------------------------------------------------------ effort
def test_positive_work_counts_only_what_the_motors_put_in():
    e = Effort(
        actuators=["a", "b"],
        h=np.array([0.1, 0.2]),
        torque=np.array([[2.0, -1.0], [-3.0, 1.0]]),
        speed=np.array([[1.0, 1.0], [1.0, 2.0]]),
        weight=10.0,
        distance=0.5,
    )
    # powers: [2, -1], [-3, 2] W -> positive work 0.1 * 2 + 0.2 * 2 = 0.6 J
    assert e.positive_work == pytest.approx(0.6)
    assert e.cost_of_transport == pytest.approx(0.6 / (10.0 * 0.5))
    assert e.peak_torque == 3.0
    standing = Effort(["a"], e.h, e.torque[:, :1], e.speed[:, :1], weight=10.0, distance=0.0)
    assert math.isnan(standing.cost_of_transport)


def test_plan_torques_are_the_ones_the_nlp_limits(walk_plan):
    """The plan's inverse-dynamics torques respect the URDF limit the NLP
    enforced on the same reading (interval ends, planned forces)."""
    e = effort(walk_plan)
    assert e.torque.shape == (walk_plan.knots - 1, 2) and e.actuators == ["front_hip", "back_hip"]
    limit = (
        5.0
        * footfall.nlp.NlpOptions.for_gait(
            footfall.get_gait("walk"), footfall.get_robot("planar_littledog")
        ).effort_fraction
    )
    assert e.peak_torque <= limit + 1e-5
    assert e.peak_torque > 0.5 * limit  # the walk uses its hips
    assert 0 < e.cost_of_transport < 5


# ------------------------------------------------------------------- atlas
def _fake_rows(simulate: bool) -> pd.DataFrame:
    rows = []
    for i, s in enumerate([0.3, 0.4, 0.5]):
        for j, d in enumerate([0.1, 0.2]):
            row = sweeps._blank_row("planar_littledog", "walk", s, d, simulate, None)
            if (i, j) == (0, 0):
                row.update(status="error", error="RuntimeError: boom")
            elif (i, j) == (0, 1):
                row.update(status="IPOPT Infeasible_Problem_Detected", solve_time=3.0)
            else:
                row.update(
                    converged=True,
                    status="IPOPT Solve_Succeeded",
                    solve_time=0.1 * (i + j + 1),
                    checks_passed=(i, j) != (1, 0),
                    cost_of_transport=0.2 + 0.1 * i,
                    survived=(j == 1) if simulate else None,
                    followed=(j == 1 and i == 1) if simulate else None,
                )
            rows.append(row)
    return sweeps.to_frame(rows)


@pytest.mark.parametrize("simulate", [False, True])
def test_atlas_draws_every_outcome(tmp_path, simulate):
    from footfall.viz.atlas import plot_atlas

    path = plot_atlas(_fake_rows(simulate), tmp_path / "atlas.png")
    assert path.stat().st_size > 10_000


def test_atlas_refuses_mixed_sweeps(tmp_path):
    from footfall.viz.atlas import plot_atlas

    rows = _fake_rows(False)
    rows.loc[0, "robot"] = "sagittal_littledog"
    with pytest.raises(ParameterError, match="one robot and one gait"):
        plot_atlas(rows, tmp_path / "atlas.png")
