"""The pipeline MIQP -> NLP -> check -> simulation (`footfall cross --refine
--simulate`, footfall.pipeline): stage records, failure reporting at the
right stage, the files each stage leaves, and the simulated ground.

The MIQP runs with a node limit of 1 (its root node), so the plans are the
same on any machine, whatever its speed."""

from __future__ import annotations

import json
import math
import subprocess
import sys

import numpy as np
import pytest

from footfall.errors import ParameterError
from footfall.pipeline import (
    cross_pipeline,
    judge_simulation,
    nlp_ready,
    simulated_ground,
    verify_ground,
)
from footfall.plan import Plan
from footfall.sim.metrics import SimMetrics
from footfall.terrain import TERRAINS, Terrain, get_terrain

pytest.importorskip("pyscipopt")

ROOT = {"node_limit": 1}  # the MIQP's root node: the same plan on any machine
CHASM = {
    "name": "chasm",
    "regions": [
        {"x_min": -1.0, "x_max": 0.15, "height": 0.0},
        {"x_min": 0.75, "x_max": 2.0, "height": 0.0},
    ],
    "goal": 0.9,
}


def _cli(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "footfall.cli", "cross", *args],
        capture_output=True,
        text=True,
        timeout=600,
    )


def _leftover_temp_files(folder) -> list:
    return [p for p in folder.rglob("*") if p.name.endswith(".tmp")]


# ----------------------------------------------------------- the ground
@pytest.mark.parametrize("name", sorted(TERRAINS))
def test_simulated_ground_is_the_terrain(name):
    terrain = TERRAINS[name]
    ok, note = verify_ground(terrain)
    assert ok, note
    boxes = simulated_ground(terrain)
    # probe the ground the way a foot meets it: the top surface under x
    for x in np.linspace(terrain.x_range[0] + 0.01, min(terrain.x_range[1], 1.0) - 0.01, 301):
        tops = [top for lo, hi, top in boxes if lo <= x <= hi]
        want = terrain.height(x)
        if math.isnan(want):
            assert not tops, f"simulated ground at x = {x:.3f} m over a gap of {name}"
        else:
            assert max(tops) == pytest.approx(want, abs=1e-12), f"x = {x:.3f} m on {name}"


def test_ground_boxes_have_the_gaps_and_steps():
    gap = simulated_ground(TERRAINS["gap"])
    assert [(round(lo, 9), round(hi, 9)) for lo, hi, _ in gap] == [(-1.0, 0.17), (0.32, 2.0)]
    step = simulated_ground(TERRAINS["step_up"])
    assert [round(top, 9) for *_, top in step] == [0.0, 0.03]
    assert step[1][0] == pytest.approx(0.2, abs=1e-12)


def test_verify_ground_notices_a_mismatch(monkeypatch):
    import footfall.pipeline as pipeline

    terrain = TERRAINS["gap"]
    shifted = [(lo, hi + 0.05, top) for lo, hi, top in simulated_ground(terrain)]
    monkeypatch.setattr(pipeline, "simulated_ground", lambda _t: shifted)
    ok, note = pipeline.verify_ground(terrain)
    assert not ok and "0.05" in note


# ------------------------------------------------------ the judgement
def test_judge_simulation_names_the_fall_and_its_time(make_metrics):
    ok, why = judge_simulation(
        make_metrics(fell=True, fall_time=0.394, fall_reason="body height 0.049 m", distance=0.1)
    )
    assert not ok and "fell at t = 0.394 s" in why and "body height" in why
    ok, why = judge_simulation(make_metrics(distance=-0.03))
    assert not ok and "did not follow the plan" in why and "-0.030 of 0.500 m" in why
    ok, why = judge_simulation(make_metrics(finished=False, sim_time=1.2))
    assert not ok and "did not finish" in why
    ok, why = judge_simulation(make_metrics(distance=0.45))
    assert ok and "0.450 of 0.500 m" in why


def test_a_fall_says_how_far_off_the_worst_landing_was(make_metrics):
    worst = {"foot": "front", "error": 0.022, "delay": 0.029}
    td = {"planned": 8, "landed": 2, "worst_error": worst, "worst_delay": worst}
    fall = make_metrics(fell=True, fall_time=0.3, fall_reason="x", touchdowns=td)
    ok, why = judge_simulation(fall)
    assert not ok
    assert "landed 2 of 8 planned footfalls" in why
    assert "22 mm beyond its spot (front foot, +29 ms)" in why
    short = dict(worst, error=-0.005)
    td = dict(td, worst_error=short)
    _, why = judge_simulation(
        make_metrics(fell=True, fall_time=0.3, fall_reason="x", touchdowns=td)
    )
    assert "5 mm short of its spot" in why


def test_nlp_ready_makes_the_last_two_knots_alike():
    from footfall.plan import FootTrajectory

    N = 6
    foot = FootTrajectory(
        "back",
        "back_leg",
        np.array([0, 0, -0.1]),
        np.array([1, 1, 0, 1, 0, 1], dtype=bool),
        np.column_stack([np.linspace(0, 0.3, N), np.zeros(N), np.zeros(N)]),
        np.zeros((N - 1, 3)),
    )
    front = FootTrajectory(
        "front",
        "front_leg",
        np.array([0, 0, -0.1]),
        np.ones(N, dtype=bool),
        np.zeros((N, 3)),
        np.zeros((N - 1, 3)),
    )
    z = np.zeros((N, 5))
    p = Plan(
        "planar_littledog", "", [], [], np.arange(N) * 0.1, z, z, [front, foot],
        np.zeros((N, 3)), np.zeros((N, 3)), np.zeros((N, 3)), 2.74, np.zeros(3), 1.0, 0.01,
        False,
    )  # fmt: skip
    fixed, notes = nlp_ready(p)
    back = fixed.foot("back")
    assert list(back.in_stance[-2:]) == [True, True]
    np.testing.assert_array_equal(back.position[-2], back.position[-1])
    assert notes == ["back foot lands at knot 4 instead of 5"]
    assert list(p.foot("back").in_stance) == [1, 1, 0, 1, 0, 1], "the input is not modified"
    same, none = nlp_ready(fixed)
    assert same is fixed and none == []


# ------------------------------------------------------ stage failures
def test_infeasible_terrain_fails_at_the_miqp_stage_and_writes_no_plans(tmp_path):
    terrain = tmp_path / "chasm.json"
    terrain.write_text(json.dumps(CHASM))
    out = tmp_path / "out"
    (out / "nlp").mkdir(parents=True)
    (out / "nlp" / "plan.json").write_text("{}")  # a previous run's output
    r = _cli("--terrain", str(terrain), "--refine", "--simulate", "--out", str(out))
    assert r.returncode == 1, r.stderr
    assert "Traceback" not in r.stderr
    assert "FAILED at stage miqp" in r.stdout and "infeasible MIQP" in r.stdout
    assert "wider than any stride" in r.stdout
    for line in ("nlp    skipped", "check  skipped", "sim    skipped"):
        assert line in r.stdout
    assert not (out / "miqp" / "plan.json").exists()
    assert not (out / "nlp" / "plan.json").exists(), "a stale plan from another run is left"
    assert not (out / "sim" / "sim.json").exists()
    assert _leftover_temp_files(out) == []
    record = json.loads((out / "pipeline.json").read_text())
    assert record["ok"] is False and record["failed_stage"] == "miqp"
    assert [s["status"] for s in record["stages"]] == ["failed", "skipped", "skipped", "skipped"]


def test_bad_input_is_a_one_line_error_before_any_stage(tmp_path):
    r = _cli("--terrain", "lava", "--refine", "--out", str(tmp_path / "x"))
    assert r.returncode == 2 and "unknown terrain 'lava'" in r.stderr
    assert "Traceback" not in r.stderr and not (tmp_path / "x").exists()
    r = _cli("--terrain", "gap", "--refine", "--knots", "2", "--out", str(tmp_path / "y"))
    assert r.returncode == 2 and "knots" in r.stderr and "Traceback" not in r.stderr
    r = _cli("--refine", "--min-com-height", "-1", "--out", str(tmp_path / "z"))
    assert r.returncode == 2 and "COM height" in r.stderr
    r = _cli("--foothold-mode", "target", "--simulate", "--out", str(tmp_path / "w"))
    assert r.returncode == 2 and "--foothold-mode only applies with --refine" in r.stderr
    r = _cli("--contact", "hydroelastic", "--refine", "--out", str(tmp_path / "v"))
    assert r.returncode == 2 and "--contact only applies with --simulate" in r.stderr
    r = _cli("--integration", "trapezoidal", "--out", str(tmp_path / "u"))
    assert r.returncode == 2 and "--integration only applies with --refine" in r.stderr
    r = _cli("--controller", "mpc", "--refine", "--out", str(tmp_path / "t"))
    assert r.returncode == 2 and "--controller only applies with --simulate" in r.stderr
    r = _cli("--simulate", "--controller", "mpc", "--out", str(tmp_path / "s"))
    assert r.returncode == 2 and "--refine --integration trapezoidal" in r.stderr
    r = _cli("--refine", "--simulate", "--controller", "mpc", "--out", str(tmp_path / "r"))
    assert r.returncode == 2 and "--refine --integration trapezoidal" in r.stderr
    for name in "yzwvutsr":
        assert not (tmp_path / name).exists()
    assert len(r.stderr.strip().splitlines()) == 1, "one line"


def test_bad_nlp_settings_raise_before_anything_is_written(tmp_path):
    for kwargs, words in (
        ({"nlp_guess": "miqp"}, "NLP guess"),
        ({"nlp_settings": {"body_clearence": 0.01}}, "unknown NLP setting"),
        ({"nlp_settings": {"force_gating": "both"}}, "own argument"),
        ({"nlp_settings": {"touchdown_speed": -1.0}}, "touchdown_speed"),
    ):
        out = tmp_path / words.replace(" ", "_")
        with pytest.raises(ParameterError, match=words):
            cross_pipeline("gap", refine=True, out=out, **kwargs)
        assert not out.exists()


@pytest.mark.slow
def test_nlp_that_does_not_converge_fails_at_the_nlp_stage(tmp_path):
    result = cross_pipeline(
        "gap",
        refine=True,
        simulate=True,
        **ROOT,
        nlp_solver_options={"max_iter": 3},
        out=tmp_path,
    )
    assert result.failed_stage is not None and result.failed_stage.name == "nlp"
    nlp = result.stage("nlp")
    assert "did not converge from the MIQP's guess" in nlp.message
    assert "Maximum_Iterations_Exceeded" in nlp.message
    assert [a.foothold_mode for a in nlp.numbers.attempts] == ["guess", "target"]
    assert not nlp.numbers.success and nlp.numbers.foothold_mode == "target"
    assert result.stage("miqp").ok
    assert [result.stage(n).status for n in ("check", "sim")] == ["skipped", "skipped"]
    # the MIQP stage's output is written, the NLP's failed attempt under its own name
    miqp_plan = Plan.load(tmp_path / "miqp" / "plan.json")
    assert miqp_plan.method == "miqp" and miqp_plan.succeeded
    failed = Plan.load(tmp_path / "nlp" / "failed_plan.json")
    assert not failed.succeeded
    assert not (tmp_path / "nlp" / "plan.json").exists()
    assert json.loads((tmp_path / "pipeline.json").read_text())["failed_stage"] == "nlp"
    assert "FAILED at stage nlp" in result.table()


# ------------------------------------------------------ end to end
@pytest.fixture(scope="module")
def gap_run(tmp_path_factory):
    """`footfall cross --terrain gap --refine --simulate` into a tmp folder,
    the MIQP stopped at its root node."""
    out = tmp_path_factory.mktemp("gap")
    r = _cli(
        "--terrain", "gap", "--refine", "--simulate", "--node-limit", "1", "--no-animation",
        "--out", str(out),
    )  # fmt: skip
    return r, out


@pytest.mark.slow
def test_cross_refine_simulate_writes_every_stage(gap_run):
    r, out = gap_run
    assert "Traceback" not in r.stderr, r.stderr
    record = json.loads((out / "pipeline.json").read_text())
    stages = {s["name"]: s for s in record["stages"]}
    assert r.returncode == (0 if record["ok"] else 1)
    for name in ("miqp", "nlp", "check", "sim"):
        assert f"\n{name:<6} {stages[name]['status']:<8}" in r.stdout
    assert stages["miqp"]["status"] == "ok" and stages["nlp"]["status"] == "ok"
    assert stages["check"]["status"] == "ok", stages["check"]["message"]

    miqp_plan = Plan.load(out / "miqp" / "plan.json")
    nlp_plan = Plan.load(out / "nlp" / "plan.json")
    assert miqp_plan.method == "miqp" and nlp_plan.method == "nlp"
    assert nlp_plan.extra["refined_from"]["method"] == "miqp"
    ready, _ = nlp_ready(miqp_plan)
    for a, b in zip(nlp_plan.feet, ready.feet):
        assert np.array_equal(a.in_stance, b.in_stance), "the NLP keeps the MIQP's schedule"
    assert nlp_plan.terrain == miqp_plan.terrain == get_terrain("gap")
    assert json.loads((out / "nlp" / "check.json").read_text())["ok"] is True

    sim = json.loads((out / "sim" / "sim.json").read_text())
    assert sim["plan"]["terrain"] == nlp_plan.terrain.to_dict(), "simulated on the plan's terrain"
    assert sim["plan"]["method"] == "nlp"
    m = SimMetrics.from_dict(sim["metrics"])
    assert stages["sim"]["numbers"]["fell"] == m.fell
    if m.fell:  # said honestly, with the time and the cause
        assert stages["sim"]["status"] == "failed"
        assert f"fell at t = {m.fall_time:.3f} s" in stages["sim"]["message"]
        assert m.fall_reason in stages["sim"]["message"]
        assert "FAILED at stage sim" in r.stdout and r.returncode == 1
    assert "boxes match the 2 segments (1 gap(s)" in stages["sim"]["numbers"]["ground"]
    assert _leftover_temp_files(out) == []


def _assert_on_terrain(plan: Plan, terrain: Terrain) -> None:
    """Stance feet on a segment at its height, inside it by the foot radius;
    swing feet at least the clearance above the ground under them (over a
    gap: above the lower of its edges)."""
    profile = terrain.ground_profile()

    def effective(x: float) -> float:
        return max(g for lo, hi, g in profile if lo - 1e-9 <= x <= hi + 1e-9)

    for foot in plan.feet:
        for n in range(plan.knots):
            x, z = foot.position[n, 0], foot.position[n, 2]
            if foot.in_stance[n]:
                k = terrain.region_index(x)
                assert k is not None, f"{foot.name} foot stands over a gap at knot {n}"
                r = terrain.regions[k]
                assert z == pytest.approx(r.height, abs=1e-6)
                assert r.x_min + 0.01 - 1e-6 <= x <= r.x_max - 0.01 + 1e-6
            else:
                assert z >= effective(x) + plan.clearance - 1e-6, (foot.name, n, x, z)


@pytest.mark.slow
def test_refined_gap_plan_stands_on_the_terrain(gap_run):
    _, out = gap_run
    plan = Plan.load(out / "nlp" / "plan.json")
    terrain = get_terrain("gap")
    _assert_on_terrain(plan, terrain)
    ((lo, hi),) = terrain.gaps()
    crossed = [f for f in plan.feet if f.position[0, 0] < lo and f.position[-1, 0] > hi]
    assert len(crossed) == 2, "both feet end beyond the gap"


@pytest.mark.slow
def test_stepping_stones_pipeline_gives_a_checked_plan_on_the_stones(tmp_path):
    result = cross_pipeline("stepping_stones", refine=True, simulate=True, **ROOT, out=tmp_path)
    assert result.stage("nlp").ok, result.table()
    assert result.stage("check").ok, result.table()
    plan = Plan.load(tmp_path / "nlp" / "plan.json")
    assert plan.check().ok
    terrain = get_terrain("stepping_stones")
    _assert_on_terrain(plan, terrain)
    stones = {
        k for f in plan.feet for x in f.position[f.in_stance, 0]
        if 0 < (k := terrain.region_index(x)) < len(terrain.regions) - 1
    }  # fmt: skip
    # no step reaches across the stones' 0.54 m: the best crossing found uses one or more
    assert stones, "the crossing steps on the stones"
    sim = result.stage("sim")
    assert sim.status in ("ok", "failed") and sim.message
    n = sim.numbers
    followed = n.finished and n.distance >= 0.8 * n.planned_distance
    assert sim.ok == (not n.fell and followed)


@pytest.mark.slow
def test_cross_takes_the_integration_and_the_controller(tmp_path):
    """--integration reaches the NLP and --controller the simulation: the knee
    robot's flat crossing refined with trapezoidal integration and followed
    by re-planning from the measured state."""
    out = tmp_path / "knee"
    r = _cli(
        "--robot", "sagittal_littledog", "--terrain", "flat", "--refine", "--integration",
        "trapezoidal", "--simulate", "--controller", "mpc", "--node-limit", "1",
        "--no-animation", "--no-figures", "--out", str(out),
    )  # fmt: skip
    assert "Traceback" not in r.stderr, r.stderr
    plan = Plan.load(out / "nlp" / "plan.json")
    assert plan.integration == "trapezoidal" and plan.check().ok
    sim = json.loads((out / "sim" / "sim.json").read_text())
    assert sim["metrics"]["controller"] == "mpc"
    assert sim["metrics"]["controller_stats"]["solves"] > 0
    settings = json.loads((out / "pipeline.json").read_text())["settings"]
    assert settings["nlp"]["settings"]["integration"] == "trapezoidal"
    assert settings["sim"]["controller"] == "mpc"


def test_without_refine_the_pipeline_is_the_miqp_alone(tmp_path):
    """`footfall cross` without --refine or --simulate: the same pipeline and
    defaults, with only the MIQP stage asked for; it exits 0 on a plan."""
    from footfall.miqp import make_task

    task = make_task("gap")
    assert (task.knots, task.min_swing_knots) == (20, 2), "the measured defaults"
    out = tmp_path / "out"
    r = _cli("--terrain", "gap", "--knots", "8", "--min-swing", "1", "--node-limit", "1",
             "--no-figures", "--no-animation", "--out", str(out))  # fmt: skip
    assert r.returncode == 0, r.stderr
    record = json.loads((out / "pipeline.json").read_text())
    stages = {s["name"]: s for s in record["stages"]}
    assert record["ok"] is True and stages["miqp"]["status"] == "ok"
    for name in ("nlp", "check", "sim"):
        assert stages[name]["status"] == "skipped" and "not asked for" in stages[name]["message"]
    settings = record["settings"]["miqp"]
    assert (settings["knots"], settings["min_swing_knots"]) == (8, 1)
    assert settings["node_limit"] == 1 and settings["time_limit"] is None
    plan = Plan.load(out / "miqp" / "plan.json")
    assert plan.method == "miqp" and plan.knots == 8
    assert stages["miqp"]["numbers"]["schedule"] == plan.gait["schedule"]
    assert stages["miqp"]["numbers"]["nodes"] == 1
    assert not (out / "nlp").exists() and not (out / "sim").exists()


def test_the_two_com_bounds_are_told_apart():
    with pytest.raises(ParameterError, match="min_com_above_feet"):
        cross_pipeline("gap", miqp_settings={"min_com_height": 0.06}, **ROOT)
    with pytest.raises(ParameterError, match="unknown crossing setting"):
        cross_pipeline("gap", miqp_settings={"knotz": 10}, **ROOT)


def test_stage_arguments_without_their_stage_are_refused(tmp_path):
    for kwargs in (
        {"refine": False, "foothold_mode": "target"},
        {"refine": False, "nlp_solver_options": {"max_iter": 5}},
        {"simulate": False, "sim_options": {"contact": "hydroelastic"}},
    ):
        with pytest.raises(ParameterError, match="without the stage that uses them"):
            cross_pipeline("gap", **ROOT, out=tmp_path / "o", **kwargs)
    assert not (tmp_path / "o").exists()
