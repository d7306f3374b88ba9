"""The public API on the package: footfall.plan, check, cross, simulate,
compare, and the data types; `import footfall` stays cheap."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest

import footfall
from footfall.errors import ParameterError


def test_import_footfall_loads_neither_numpy_nor_drake():
    code = "import footfall, sys; print('numpy' in sys.modules, 'pydrake' in sys.modules)"
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert r.stdout.split() == ["False", "False"], r.stderr


def test_the_api_is_what_the_package_says():
    for name in ("plan", "check", "cross", "simulate", "compare"):
        func = getattr(footfall, name)
        assert callable(func) and func.__doc__, name
    from footfall.gaits import Gait
    from footfall.plan import Plan
    from footfall.robot import Robot
    from footfall.terrain import Terrain

    assert (footfall.Plan, footfall.Gait, footfall.Terrain, footfall.Robot) == (
        Plan, Gait, Terrain, Robot,
    )  # fmt: skip
    assert issubclass(ParameterError, footfall.FootfallError)
    assert set(footfall.__all__) <= set(dir(footfall))
    # loading a submodule of the same name (here for the first time, in a
    # fresh interpreter) does not replace the function
    code = (
        "import footfall, footfall.plan, footfall.comparison; "
        "print(callable(footfall.plan), callable(footfall.compare))"
    )
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert r.stdout.split() == ["True", "True"], r.stderr
    with pytest.raises(AttributeError, match="no attribute 'nothing'"):
        footfall.nothing  # noqa: B018


def test_plan_and_check(walk_plan, tmp_path):
    plan = walk_plan  # footfall.plan("walk"), the session fixture
    assert isinstance(plan, footfall.Plan) and plan.succeeded and plan.knots == 21
    report = footfall.check(plan)
    assert report.ok and report.max_violation < 1e-5
    path = plan.save(tmp_path / "walk.json")
    assert footfall.check(path).ok, "a plan file checks the same"
    with pytest.raises(ParameterError, match="give one of them"):
        footfall.plan("walk", knots=25, schedule="front=#..##;back=##..#")


def test_cross_gives_a_stage_record_per_stage():
    result = footfall.cross(
        "flat",
        refine=False,
        simulate=False,
        miqp_settings={"knots": 6, "min_swing_knots": 1},
        node_limit=50,
    )
    assert [s.name for s in result.stages] == ["miqp", "nlp", "check", "sim"]
    assert result.ok and result.stage("miqp").ok
    plan = result.miqp_plan
    assert plan.method == "miqp" and plan.knots == 6
    assert plan.com[-1, 0] == pytest.approx(0.4, abs=1e-6), "to the terrain's goal"
    assert result.stage("miqp").numbers.nodes <= 50


def test_simulate_a_plan_file(walk_plan, tmp_path):
    path = walk_plan.save(tmp_path / "walk.json")
    sim = footfall.simulate(path, strides=1)
    m = sim.metrics
    assert m.planned_distance == pytest.approx(walk_plan.stride, rel=1e-6)
    assert m.sim_time > 0 and np.isfinite(m.distance)


def test_compare_a_task_with_one_method():
    from footfall.comparison import Settings

    settings = Settings(knots=6, min_swing_knots=1, node_limit=20, simulate=False)
    c = footfall.compare(["flat"], methods=["miqp"], settings=settings)
    (row,) = c.rows
    assert (row.task, row.method, row.success, row.knots) == ("flat", "miqp", True, 6)
    assert row.check_ok is False and row.failed_stage == "check", "the relaxation is not physics"
    assert row.torque_error > 0 and np.isfinite(row.cost)
