"""Throughput of `footfall.sweep` on Dask: 1 worker against 2, and Dask's
overhead per task against a walk solve.

Two LocalClusters (1 and 2 worker processes, one thread each) are started and
warmed (every worker builds the walk's problem structure once, as in any
sweep after its first point); then, --repeats times and alternating, the same
grid of walk points is swept on each, through :func:`footfall.sweep` with a
table written, as a user runs it. Prints per run and as medians:

* throughput [points/s] and the 2-worker / 1-worker ratio (target >= 1.7 on
  2 cores);
* Dask's overhead per task on 1 worker: (sweep wall time - the time the tasks
  took inside the worker) / points [s], against the median walk solve time
  (target <= 5 %); and the round trip of an empty Dask task, its floor;
* the load average before and after each run, and how many cores' worth of
  CPU two busy processes get against one just before each pair of runs
  (other work on the machine takes cores from the workers).

    python benchmarks/bench_sweep.py [--speeds 4] [--strides 4] [--repeats 3]
"""

from __future__ import annotations

import argparse
import os
import statistics
import tempfile
import time

import numpy as np


def _noop(x):
    return x


def _spin(seconds: float) -> int:
    """Count loop turns for `seconds` of wall time (pure CPU work)."""
    n, stop = 0, time.perf_counter() + seconds
    while time.perf_counter() < stop:
        n += 1
    return n


def free_cores(seconds: float = 2.0) -> float:
    """How many cores' worth of CPU two busy processes get right now, against
    one: about 2 on an idle 2-core machine, about 1 when others take a core."""
    from concurrent.futures import ProcessPoolExecutor

    with ProcessPoolExecutor(2) as pool:
        pool.submit(_spin, 0.1).result()  # start the processes
        one = pool.submit(_spin, seconds).result()
        two = sum(f.result() for f in [pool.submit(_spin, seconds) for _ in range(2)])
    return two / one


def empty_task_round_trip(client, n: int = 200) -> float:
    """Wall time per empty task, submitted one after the other [s]."""
    t0 = time.perf_counter()
    for i in range(n):
        client.submit(_noop, i, pure=False).result()
    return (time.perf_counter() - t0) / n


def sweep_once(address: str, speeds, strides) -> dict:
    import footfall

    load0 = os.getloadavg()[0]
    with tempfile.TemporaryDirectory() as out:
        t0 = time.perf_counter()
        rows = footfall.sweep("walk", speeds, strides, out=out, scheduler=address, progress=False)
        wall = time.perf_counter() - t0
    n = len(rows)
    assert rows["error"].isna().all(), rows["error"].dropna().tolist()
    return {
        "points": n,
        "wall": wall,
        "throughput": n / wall,
        "task_time": float(rows["task_time"].sum()),
        "solve_time": float(rows["solve_time"].median()),
        "converged": int(rows["converged"].sum()),
        "cached": int(rows["structure_cached"].sum()),
        "load": (load0, os.getloadavg()[0]),
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--speeds", type=int, default=4, help="grid size along speed")
    parser.add_argument("--strides", type=int, default=4, help="grid size along stride")
    parser.add_argument("--repeats", type=int, default=3)
    args = parser.parse_args()

    from dask.distributed import Client

    from footfall.sweeps import local_cluster, run_point

    speeds = np.linspace(0.4, 0.5, args.speeds).tolist()
    strides = np.linspace(0.15, 0.25, args.strides).tolist()
    print(f"grid: walk on planar_littledog, {len(speeds)} speeds x {len(strides)} strides")
    print(f"cores: {os.cpu_count()}, load average at start: {os.getloadavg()}")
    clusters = {}
    try:
        for n in (1, 2):
            cluster = local_cluster(n)
            client = Client(cluster)
            client.run(run_point, "planar_littledog", "walk", 0.45, 0.2)  # warm every worker
            clusters[n] = (cluster, client)
        floor = empty_task_round_trip(clusters[1][1])
        runs = {1: [], 2: []}
        for k in range(args.repeats):
            print(f"run {k + 1}: two busy processes get {free_cores():.2f}x the CPU of one")
            for n in (1, 2):
                r = sweep_once(clusters[n][0].scheduler_address, speeds, strides)
                runs[n].append(r)
                print(
                    f"run {k + 1}, {n} worker{'s' * (n > 1)}: {r['points']} points in "
                    f"{r['wall']:.2f} s = {r['throughput']:.2f} points/s; tasks took "
                    f"{r['task_time']:.2f} s inside the workers; median solve "
                    f"{r['solve_time']:.3f} s; {r['converged']} converged; structure cached "
                    f"for {r['cached']}; load {r['load'][0]:.2f} -> {r['load'][1]:.2f}"
                )
    finally:
        for cluster, client in clusters.values():
            client.close()
            cluster.close()

    def med(n, key):
        return statistics.median(r[key] for r in runs[n])

    ratio = med(2, "throughput") / med(1, "throughput")
    one = runs[1]
    overhead = statistics.median((r["wall"] - r["task_time"]) / r["points"] for r in one)
    solve = statistics.median(r["solve_time"] for r in one)
    task = statistics.median(r["task_time"] / r["points"] for r in one)
    print()
    print(
        f"median throughput: 1 worker {med(1, 'throughput'):.2f} points/s, "
        f"2 workers {med(2, 'throughput'):.2f} points/s"
    )
    print(
        f"speed-up 2 / 1 workers: {ratio:.2f}x (target >= 1.7x): "
        f"{'met' if ratio >= 1.7 else 'MISSED'}"
    )
    print(
        f"Dask overhead per task (1 worker, sweep wall - task time): {overhead * 1e3:.1f} ms "
        f"= {overhead / solve:.1%} of the median walk solve ({solve * 1e3:.0f} ms; the whole "
        f"task: {task * 1e3:.0f} ms) (target <= 5%): "
        f"{'met' if overhead <= 0.05 * solve else 'MISSED'}"
    )
    print(f"empty Dask task round trip: {floor * 1e3:.2f} ms")
    print(f"load average at the end: {os.getloadavg()}")


if __name__ == "__main__":
    main()
