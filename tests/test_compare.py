"""`footfall compare`: both planners on a task set, a report whose numbers
are the ones of the plan files the same run wrote, and failures as rows."""

from __future__ import annotations

import json
import math
import subprocess
import sys

import numpy as np
import pytest

from footfall.comparison import (
    GROUPS,
    TASKS,
    Comparison,
    Settings,
    Task,
    compare,
    crossing_gait,
    reach_error,
    resolve_tasks,
)
from footfall.errors import SolveFailedError, UnknownNameError
from footfall.pipeline import nlp_ready
from footfall.plan import Plan
from footfall.sim.metrics import SimMetrics

pytest.importorskip("pyscipopt")


# ------------------------------------------------------------- task set
def test_task_set_covers_speeds_a_run_and_every_terrain():
    from footfall.terrain import TERRAINS

    kinds = [t.kind for t in TASKS.values()]
    assert kinds.count("walk") >= 3 and "run" in kinds
    assert {t.terrain for t in TASKS.values() if t.kind == "terrain"} == set(TERRAINS)
    assert len({t.speed for t in TASKS.values() if t.kind == "walk"}) >= 3
    assert [t.name for t in resolve_tasks(["quick"])] == list(GROUPS["quick"])
    assert [t.name for t in resolve_tasks(["gap", "terrains"])][0] == "gap"
    assert len(resolve_tasks(["gap", "gap"])) == 1
    with pytest.raises(UnknownNameError, match="walk-0.4"):
        resolve_tasks(["lava"])


@pytest.mark.parametrize("distance", [0.2, 0.5, 0.78])
def test_crossing_schedule_walks_from_rest_to_rest(distance):
    g = crossing_gait(distance, 0.3)
    S = g.schedule
    cycles = math.ceil(distance / 0.25 - 1e-9)
    assert S.shape == (2, 14 * cycles) and not g.periodic
    assert S[:, 0].all() and S[:, -2:].all(), "both feet down at the start and at the end"
    assert S.any(axis=0).all(), "one foot always carries the robot"
    for row in S:  # each foot swings once per cycle
        lifts = np.sum(row[:-1] & ~row[1:])
        assert lifts == cycles
    assert g.stride == pytest.approx(distance) and g.period == pytest.approx(distance / 0.3)


def test_nlp_crosses_a_terrain_task_with_a_checked_plan():
    """The NLP's own crossing of a terrain task (rest to rest, its default solver)."""
    from footfall.comparison import TASKS, _solve_nlp

    plan = _solve_nlp(TASKS["step_down"])
    assert plan.succeeded and not plan.periodic
    assert plan.check().ok


def test_reach_error_is_zero_for_an_exact_plan_and_sees_a_moved_foot(walk_plan):
    err = reach_error(walk_plan)
    assert err.shape == (walk_plan.knots, 2) and err.max() < 1e-5
    moved = Plan.from_dict(walk_plan.to_dict())
    moved.feet[0].position[3, 0] += 0.012
    err = reach_error(moved)
    assert err[3, 0] == pytest.approx(0.012, abs=1e-5) and err[4:, 0].max() < 1e-5


# ------------------------------------------------------------- failures
def test_a_failing_task_is_a_row_not_a_crash(tmp_path, monkeypatch):
    import footfall.comparison as cmp

    def no_convergence(task):
        raise SolveFailedError("snopt did not converge: SNOPT info 13 (kInfeasibleConstraints)")

    monkeypatch.setattr(cmp, "_solve_nlp", no_convergence)
    chasm = tmp_path / "chasm.json"
    chasm.write_text(
        json.dumps(
            {
                "name": "chasm",
                "regions": [[-1.0, 0.15, 0.0], [0.75, 2.0, 0.0]],
                "goal": 0.9,
            }
        )
    )
    task = Task("chasm", "terrain", str(chasm), 0.3, "a 0.6 m chasm")
    c = compare([task], settings=Settings(simulate=False), out=tmp_path / "out")
    rows = {r.method: r for r in c.rows}
    assert rows["nlp"].failed_stage == "nlp" and "did not converge" in rows["nlp"].reason
    for m in ("miqp", "miqp+nlp"):
        assert rows[m].failed_stage == "miqp" and "infeasible MIQP" in rows[m].reason
        assert not rows[m].success
    text = (tmp_path / "out" / "report.md").read_text()
    assert "| chasm | nlp | **no** |" in text and "nlp: snopt did not converge" in text
    assert "miqp: infeasible MIQP" in text
    assert not list((tmp_path / "out").rglob("plan.json"))
    # results.json reads back as the same rows (unmeasured numbers as nan)
    back = Comparison.load(tmp_path / "out" / "results.json")
    assert [r.method for r in back.rows] == [r.method for r in c.rows]
    for a, b in zip(back.rows, c.rows):
        assert (a.failed_stage, a.reason, a.success) == (b.failed_stage, b.reason, b.success)
        assert math.isnan(a.cost) and a.solve_time == pytest.approx(b.solve_time)
    assert back.settings == c.settings and back.tasks == c.tasks


# ------------------------------------------------------------- end to end
@pytest.fixture(scope="module")
def quick_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("compare")
    r = subprocess.run(
        [sys.executable, "-m", "footfall.cli", "compare", "--quick", "--out", str(out)],
        capture_output=True,
        text=True,
        timeout=900,
    )
    return r, out


def _table(md: str) -> dict[tuple[str, str], list[str]]:
    rows = {}
    lines = md.split("## Results", 1)[1].splitlines()
    for line in lines:
        if line.startswith("| ") and not line.startswith("| task") and "---" not in line:
            cells = [c.strip() for c in line.strip().strip("|").split("|")]
            rows[(cells[0], cells[1])] = cells
    return rows


COLUMNS = [
    "task", "method", "success", "solve", "cost", "torque", "reach", "momentum", "check",
    "survived", "distance", "tracking", "landings", "failed",
]  # fmt: skip


@pytest.mark.slow
def test_compare_quick_writes_a_report_of_this_run(quick_run):
    r, out = quick_run
    assert r.returncode == 0, r.stderr
    assert "Traceback" not in r.stderr
    md = (out / "report.md").read_text()
    png = (out / "report.png").read_bytes()
    assert png[:8] == b"\x89PNG\r\n\x1a\n" and len(png) > 10_000
    assert "nothing is read from stored results" in md
    for task in GROUPS["quick"]:
        assert f"- **{task}**: " in md
    table = _table(md)
    assert set(table) == {(t, m) for t in GROUPS["quick"] for m in ("nlp", "miqp", "miqp+nlp")}
    results = json.loads((out / "results.json").read_text())
    assert results["settings"]["node_limit"] == 1
    for row in results["rows"]:
        cells = dict(zip(COLUMNS, table[(row["task"], row["method"])]))
        if not row["success"]:
            assert cells["success"] == "**no**" and cells["failed"].startswith(row["failed_stage"])
            continue
        # the report's numbers are those of the plan file this run wrote
        plan = Plan.load(row["files"]["plan"])
        assert plan.method == ("miqp" if row["method"] == "miqp" else "nlp")
        assert float(cells["cost"]) == pytest.approx(plan.solver["cost"], rel=1e-3)
        report = plan.check()
        assert cells["check"] == ("pass" if report.ok else "**FAIL**")
        assert float(cells["momentum"]) == pytest.approx(
            report["angular_momentum_balance"].value, rel=0.06, abs=1e-12
        )
        assert float(cells["reach"]) == pytest.approx(1e3 * reach_error(plan).max(), abs=0.06)
        if row["method"] == "miqp":
            assert float(cells["torque"]) == pytest.approx(
                plan.extra["torque_relaxation_error_max"], abs=0.006
            )
            assert float(cells["solve"]) == pytest.approx(plan.solver["solve_time"], abs=0.006)
            assert float(cells["reach"]) == pytest.approx(
                1e3 * plan.extra["reach_error_max"], abs=0.06
            ), "Drake's reach violation is the MIQP's own reach error"
        else:
            assert float(cells["torque"]) == 0.0
        if row["method"] == "nlp":
            assert float(cells["solve"]) == pytest.approx(plan.solver["solve_time"], abs=0.006)
        if row["method"] == "miqp+nlp":
            miqp = Plan.load(out / row["task"] / "miqp" / "plan.json")
            assert float(cells["solve"]) >= (
                miqp.solver["solve_time"] + plan.solver["solve_time"] - 0.01
            )
            ready, _ = nlp_ready(miqp)  # the same MIQP solve, refined
            for a, b in zip(plan.feet, ready.feet):
                assert np.array_equal(a.in_stance, b.in_stance)
        sim = json.loads((out / row["task"] / row["method"] / "sim.json").read_text())
        m = SimMetrics.from_dict(sim["metrics"])
        assert cells["survived"] == ("yes" if not m.fell else "**no**")
        assert cells["distance"].startswith(f"{m.distance:.3f} (")
        td = m.touchdowns
        assert cells["landings"].startswith(f"{td['landed']}/{td['planned']} (")
        if td["worst_error"] is not None:
            worst = max(abs(e["error"]) for e in td["events"] if e["error"] is not None)
            assert cells["landings"].endswith(f"({1000 * worst:.0f})")
        assert sim["plan"]["terrain"] == plan.terrain.to_dict()


def test_settings_gap_and_foothold_mode_reach_the_solvers(tmp_path):
    """Settings.gap stops the MIQP at that relative gap; Settings.foothold_mode
    is the mode the pipeline's NLP refines in (the default is "guess")."""
    settings = Settings(
        knots=6, min_swing_knots=1, node_limit=20, gap=0.5, foothold_mode="target", simulate=False
    )
    c = compare(["flat"], methods=["miqp", "miqp+nlp"], settings=settings, out=tmp_path)
    assert all(r.success for r in c.rows), [r.reason for r in c.rows]
    miqp_plan = Plan.load(tmp_path / "flat" / "miqp" / "plan.json")
    assert miqp_plan.solver["gap_limit"] == 0.5 and miqp_plan.solver["status"] == "gaplimit"
    assert miqp_plan.solver["gap"] <= 0.5
    refined = Plan.load(tmp_path / "flat" / "miqp+nlp" / "plan.json")
    assert refined.extra["refined_from"]["foothold_mode"] == "target"
