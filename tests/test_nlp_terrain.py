"""The terrain-aware NLP: stance feet on the terrain at its height, swing feet
and body clear of it, non-periodic tasks. Checked from the saved plan against
the terrain's geometry (footfall.checks reads the terrain from the plan)."""

import numpy as np
import pytest

from footfall.errors import ParameterError, ScheduleError
from footfall.gaits import Gait, parse_schedule
from footfall.nlp import GaitProblem
from footfall.plan import Plan
from footfall.terrain import get_terrain

# two walking cycles from rest to rest, 40 knots
FRONT = "#" + "." * 10 + "#" * 10 + "." * 9 + "#" * 10
BACK = "#" * 11 + "." * 9 + "#" * 11 + "." * 7 + "##"


def crossing(**kw):
    return Gait(
        "crossing",
        parse_schedule(f"front={FRONT};back={BACK}"),
        speed=0.3,
        stride=0.5,
        periodic=False,
        **kw,
    )


@pytest.fixture(scope="module")
def step_down_plan(tmp_path_factory):
    result = GaitProblem(crossing(), terrain="step_down").solve()
    assert result.success, result.report.status
    path = result.to_plan().save(tmp_path_factory.mktemp("terrain") / "plan.json")
    return Plan.load(path)


def test_step_down_crossing_passes_physics(step_down_plan):
    report = step_down_plan.check()
    assert report.ok, report.table()


def test_stance_feet_stand_on_the_terrain_at_its_height(step_down_plan):
    terrain = get_terrain(step_down_plan.terrain.name)
    heights = set()
    for foot in step_down_plan.feet:
        p = foot.position[foot.in_stance]
        ground = terrain.height(p[:, 0])
        assert np.isfinite(ground).all(), "no stance foot over a gap"
        np.testing.assert_allclose(p[:, 2], ground, atol=1e-6)
        heights |= set(np.round(ground, 3))
    assert heights == {0.0, -0.03}, "the crossing uses both levels of the step"


def test_swing_feet_and_body_clear_the_terrain(step_down_plan):
    terrain = get_terrain(step_down_plan.terrain.name)
    for foot in step_down_plan.feet:
        p = foot.position[~foot.in_stance]
        assert (p[:, 2] - terrain.height(p[:, 0]) >= step_down_plan.clearance - 1e-6).all()


def test_task_starts_and_ends_at_rest(step_down_plan):
    for n in (0, -1):
        np.testing.assert_allclose(step_down_plan.v[n], 0.0, atol=1e-7)
        np.testing.assert_allclose(step_down_plan.com_velocity[n], 0.0, atol=1e-7)
    assert step_down_plan.com[-1, 0] - step_down_plan.com[0, 0] == pytest.approx(0.5, abs=1e-6)


def test_periodic_gait_needs_flat_ground():
    with pytest.raises(ParameterError, match="needs flat ground"):
        GaitProblem("walk", terrain="step_up")


def test_task_must_end_in_a_standing_pose():
    bad_back = BACK[:-2] + ".#"
    gait = Gait(
        "bad",
        parse_schedule(f"front={FRONT};back={bad_back}"),
        speed=0.3,
        stride=0.5,
        periodic=False,
    )
    with pytest.raises(ScheduleError, match="last two knots"):
        GaitProblem(gait)


def test_footholds_pick_segments_and_stay_off_gaps():
    p = GaitProblem(crossing(), terrain="gap")
    terrain = get_terrain("gap")
    x = p.footholds["x"][np.isfinite(p.footholds["x"])]
    assert np.isfinite(terrain.height(x)).all()
    # a target inside the gap is moved to the nearest segment, inside it by the foot radius
    targets = np.where(p.stance, 0.2, np.nan)
    q = GaitProblem(crossing(), terrain="gap", footholds=targets)
    fx = q.footholds["x"][np.isfinite(q.footholds["x"])]
    assert np.isfinite(terrain.height(fx)).all()
    assert (
        np.allclose(fx, 0.17 - 0.01)
        or np.allclose(fx, 0.32 + 0.01)
        or set(np.round(fx, 3)) <= {0.16, 0.33}
    )


def test_a_solved_plan_seeds_its_own_refinement(step_down_plan):
    """guess_from_plan on the plan's own grid gives its solution back: the
    seeded point meets every constraint family, the default guess does not,
    and the refine from it converges to the same plan. (An interior-point
    solver gains little from a primal start alone: measured 111 iterations
    against 92 from the default guess; a solve's own multipliers are what
    make a warm start fast, see test_nlp.)"""
    from footfall.nlp.guess import guess_from_plan
    from footfall.nlp.refine import problem_from_plan, refine

    problem = problem_from_plan(step_down_plan)
    seeded = problem.violations(guess_from_plan(problem, step_down_plan))
    assert max(seeded.values()) < 1e-4, seeded
    default = problem.violations(problem.initial_guess())
    assert max(v for k, v in default.items() if k != "time_steps") > 1e-2
    plan = refine(step_down_plan, guess="reference")
    assert plan.succeeded and plan.check().ok
    # the same optimum, to IPOPT's tolerance (never a worse one)
    assert plan.solver["cost"] == pytest.approx(step_down_plan.solver["cost"], rel=1e-3)
    assert plan.solver["cost"] <= step_down_plan.solver["cost"] * (1 + 1e-6)


def test_refine_rejects_an_unknown_guess(step_down_plan):
    from footfall.nlp.refine import refine

    with pytest.raises(ParameterError, match="guess"):
        refine(step_down_plan, guess="miqp")


def test_over_rough_terrain_the_shanks_clear_the_ground_between_knots_too():
    """The knee robot over the step: its shank spheres are bounded above the
    terrain profile at every knot and half way through every interval (where
    backward Euler moves q linearly); on flat ground the mid-interval rows do
    not exist. The solved plan passes leg_clearance, which samples each
    interval's shank capsules against the terrain's boxes. (Refined from the
    MIQP's plans, four of six knee crossings cut a terrain edge with a shank
    between knots before these rows: lab/notebook.md.)"""
    problem = GaitProblem(crossing(), terrain="step_up", robot="sagittal_littledog")
    mid = problem._segments["above_ground_mid"]  # [intervals, shank spheres]
    assert mid.shape[0] == problem.N - 1 and mid.shape[1] > 0
    assert np.isfinite(problem.lbg[mid]).all()
    assert "above_ground_mid" not in GaitProblem("walk", robot="sagittal_littledog")._segments
    result = problem.solve()
    assert result.success, result.report.status
    g = np.asarray(problem.structure.g_fun(result.x, problem.p)).ravel()
    assert (g[mid] >= problem.lbg[mid] - 1e-7).all()
    report = result.to_plan().check()
    assert report.ok and report["leg_clearance"].value == 0.0, report.table()
