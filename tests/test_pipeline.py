"""MIQP -> NLP: the mixed-integer planner chooses modes and footholds over a
gap, the NLP makes the motion exact on the multibody model, and the physics
checks (recomputed with Drake from the saved plan, against the gap terrain)
pass."""

import numpy as np
import pytest

from footfall.nlp.refine import refine
from footfall.plan import Plan
from footfall.terrain import get_terrain

pytest.importorskip("pyscipopt")


@pytest.fixture(scope="module")
def miqp_gap():
    from footfall.miqp import cross

    # 20 knots (h = 0.09 s): at 12-16 knots the MIQP swings a foot for one knot
    # of 0.1-0.15 s, which the exact model cannot do (measured: SNOPT info 13).
    # The root node's plan: the same on any machine.
    return cross("gap", knots=20, min_swing_knots=1, node_limit=1, gap=0.05)


@pytest.mark.slow
@pytest.mark.parametrize("mode", ["guess", "target"])
def test_refined_crossing_passes_physics_on_the_gap(miqp_gap, mode, tmp_path):
    plan = refine(miqp_gap, foothold_mode=mode)
    assert plan.succeeded, plan.solver["status"]
    plan = Plan.load(plan.save(tmp_path / "refined.json"))
    report = plan.check()
    assert report.ok, report.table()
    terrain = get_terrain("gap")
    ((gap_lo, gap_hi),) = terrain.gaps()
    for foot in plan.feet:
        x = foot.position[foot.in_stance, 0]
        assert np.isfinite(terrain.height(x)).all()
        assert not ((x > gap_lo) & (x < gap_hi)).any(), "no stance foot in the gap"
    # the same schedule as the MIQP chose
    for a, b in zip(plan.feet, miqp_gap.feet):
        assert np.array_equal(a.in_stance, b.in_stance)
    assert plan.com[-1, 0] - plan.com[0, 0] > gap_hi - gap_lo
