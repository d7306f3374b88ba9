"""lab/retime.py: a plan's steps and footholds on a slow uniform grid.

Run from the checkout: ``python -m pytest lab/tests`` (CI does not run lab tests)."""

from __future__ import annotations

import numpy as np
import pytest
from retime import RetimeError, retime

from footfall.errors import FootfallError, ParameterError
from footfall.gaits import parse_schedule, stance_runs
from footfall.nlp import NlpOptions
from footfall.plan import FootTrajectory, Plan
from footfall.robot import get_robot
from footfall.terrain import get_terrain

ROBOT = get_robot("planar_littledog")


def reference_plan(rows: str, holds: dict[str, list[float]], *, terrain="flat", periodic=False):
    """A synthetic plan with the given schedule; foot `name` stands at
    holds[name][k] during its k-th stance phase (in the air, halfway)."""
    S = parse_schedule(rows)
    N = S.shape[1]
    t = np.linspace(0.0, 0.1 * (N - 1), N)
    feet = []
    for i, f in enumerate(ROBOT.feet):
        x = np.full(N, np.nan)
        runs = stance_runs(S[i])
        assert len(runs) == len(holds[f.name])
        for run, hx in zip(runs, holds[f.name]):
            x[run] = hx
        idx = np.arange(N)
        x = np.interp(idx, idx[S[i]], x[S[i]]) if S[i].any() else np.zeros(N)
        pos = np.zeros((N, 3))
        pos[:, 0] = x
        feet.append(
            FootTrajectory(
                f.name, f.frame, np.array(f.point), S[i].copy(), pos, np.zeros((N - 1, 3))
            )
        )
    com = np.zeros((N, 3))
    com[:, 0] = np.linspace(0.0, 0.5, N)
    com[:, 2] = 0.07
    return Plan.for_robot(
        ROBOT,
        t=t,
        q=np.zeros((N, 5)),
        v=np.zeros((N, 5)),
        feet=feet,
        com=com,
        com_velocity=np.zeros((N, 3)),
        angular_momentum=np.zeros((N, 3)),
        mass=ROBOT.mass,
        friction=0.8,
        clearance=0.012,
        periodic=periodic,
        method="miqp",
        terrain=get_terrain(terrain).to_dict(),
        gait={"name": "cross"},
    )


# front lifts at 2, back at 5 (overlapping neither), front at 8, back at 12, front at 16
MIQP_ROWS = "front=##.#####..######.###;back=#####.######..######"
MIQP_HOLDS = {"front": [0.101, 0.16, 0.414, 0.553], "back": [-0.101, 0.074, 0.33]}


@pytest.fixture(scope="module")
def miqp_like():
    return reference_plan(MIQP_ROWS, MIQP_HOLDS, terrain="gap")


def test_one_foot_swings_at_a_time_in_blocks_of_the_asked_size(miqp_like):
    r = retime(miqp_like, knot_time=0.03, swing_knots=6, double_knots=3, end_knots=4)
    S = r.gait.schedule
    steps = 5
    assert r.knots == 4 + steps * 6 + (steps - 1) * 3 + 4
    assert S.all(axis=0).sum() == 8 + (steps - 1) * 3  # double support knots
    assert (S.sum(axis=0) >= 1).all()  # never both feet in the air
    assert S[:, :4].all() and S[:, -4:].all()
    for step in r.steps:
        i = ROBOT.foot_names.index(step.foot)
        assert not S[i, step.lift_off : step.touchdown].any()
        assert S[i, step.lift_off - 1] and S[i, step.touchdown]
        assert step.touchdown - step.lift_off == 6
    gaps = [b.lift_off - a.touchdown for a, b in zip(r.steps, r.steps[1:])]
    assert gaps == [3] * (steps - 1)


def test_steps_follow_the_reference_lift_off_order(miqp_like):
    r = retime(miqp_like)
    assert [s.foot for s in r.steps] == ["front", "back", "front", "back", "front"]
    assert [s.reference_lift_off for s in r.steps] == [2, 5, 8, 12, 16]
    assert r.serialized == 0


def test_footholds_of_each_stance_phase_are_the_reference_ones(miqp_like):
    r = retime(miqp_like)
    for i, name in enumerate(ROBOT.foot_names):
        runs = stance_runs(r.gait.schedule[i])
        got = [float(np.unique(r.footholds[i, run])[0]) for run in runs]
        assert got == pytest.approx(MIQP_HOLDS[name])
        assert np.isnan(r.footholds[i, ~r.gait.schedule[i]]).all()
        assert np.isfinite(r.footholds[i, r.gait.schedule[i]]).all()
    lengths = [s.length for s in r.steps]
    assert lengths == pytest.approx([0.059, 0.175, 0.254, 0.256, 0.139])


def test_timing_start_and_plan_settings_are_carried_over(miqp_like):
    r = retime(miqp_like, knot_time=0.025)
    g = r.gait
    assert g.period == pytest.approx(0.025 * (r.knots - 1))
    assert g.stride == pytest.approx(0.5)
    assert not g.periodic
    assert (g.friction, g.clearance) == (0.8, 0.012)
    assert retime(miqp_like, clearance=0.02).gait.clearance == 0.02
    assert r.start_x == 0.0
    assert r.terrain.name == "gap"
    assert g.nlp_options["force_gating"] == "both"


def test_overlapping_swings_are_serialized():
    # both feet in the air on knots 4-5 (a flight): back lifts at 3, front at 4
    rows = "front=####..########;back=###...########"
    ref = reference_plan(rows, {"front": [0.1, 0.25], "back": [-0.1, 0.05]})
    r = retime(ref, swing_knots=5, double_knots=2)
    assert r.serialized == 1
    assert [s.foot for s in r.steps] == ["back", "front"]
    assert r.steps[1].lift_off == r.steps[0].touchdown + 2
    assert (r.gait.schedule.sum(axis=0) >= 1).all()


def test_problem_uses_the_footholds_as_targets_on_their_segments(miqp_like):
    r = retime(miqp_like, swing_knots=5)
    p = r.problem(foothold_mode="target")
    assert p.options.force_gating == "both"
    assert p.N == r.knots and not p.gait.periodic
    front = p.footholds["x"][0]
    stance = r.gait.schedule[0]
    # the foothold at 0.16 sits on the first ground, clamped inside it by the foot radius
    assert np.nanmax(front[: r.steps[2].lift_off]) == pytest.approx(0.16)
    assert np.nanmax(p.footholds["x_max"][0, : r.steps[2].lift_off]) <= 0.17
    assert np.nanmin(p.footholds["x_min"][1, r.steps[3].touchdown :]) >= 0.32
    assert np.isfinite(front[stance]).all()


@pytest.mark.parametrize(
    "kwargs",
    [
        {"knot_time": 0.0},
        {"knot_time": -0.03},
        {"knot_time": float("nan")},
        {"swing_knots": 0},
        {"swing_knots": 2.5},
        {"double_knots": 1},
        {"end_knots": 1},
        {"clearance": -0.01},
    ],
)
def test_bad_grid_settings_are_refused(miqp_like, kwargs):
    with pytest.raises(ParameterError):
        retime(miqp_like, **kwargs)


def test_a_reference_without_steps_is_refused():
    ref = reference_plan("front=######;back=######", {"front": [0.1], "back": [-0.1]})
    with pytest.raises(RetimeError, match="no step"):
        retime(ref)


def test_a_reference_starting_in_the_air_is_refused():
    ref = reference_plan("front=..####;back=######", {"front": [0.2], "back": [-0.1]})
    with pytest.raises(RetimeError, match="in the air at the reference's first knot"):
        retime(ref)


def test_a_periodic_reference_is_refused():
    ref = reference_plan(
        "front=##..##;back=######", {"front": [0.1, 0.2], "back": [-0.1]}, periodic=True
    )
    with pytest.raises(RetimeError, match="periodic"):
        retime(ref)


def test_errors_are_footfall_errors(miqp_like):
    assert issubclass(RetimeError, FootfallError)
    with pytest.raises(FootfallError):
        retime(miqp_like).problem(foothold_mode="exact")


# ------------------------------------------------------------ cycle guess
# The amble on stepping stones: both feet on each stone, 0.15 m steps
# (front 0.12 -> 0.87, back 0.077 -> 0.827, COM 0.094 -> 0.844 m).
STONES_ROWS_STEPS = "F0.27 B0.227 F0.42 B0.377 F0.57 B0.527 F0.72 B0.677 F0.87 B0.827"


def stones_reference() -> Plan:
    holds = {"front": [0.12], "back": [0.077]}
    front, back = "##", "##"
    for s in STONES_ROWS_STEPS.split():
        foot = "front" if s[0] == "F" else "back"
        holds[foot].append(float(s[1:]))
        front += ("." if foot == "front" else "#") + "##"
        back += ("." if foot == "back" else "#") + "##"
    ref = reference_plan(f"front={front};back={back}", holds, terrain="stepping_stones")
    ref.com[:, 0] = np.linspace(0.094, 0.844, ref.knots)
    ref.friction, ref.clearance = 1.0, 0.01
    return ref


@pytest.fixture(scope="module")
def amble_cycle():
    from footfall.nlp.problem import GaitProblem

    result = GaitProblem("amble").solve()
    assert result.success
    return result.to_plan()


def test_cycle_guess_lies_on_the_retimed_grid_and_footholds(amble_cycle):
    from retime import cycle_guess

    r = retime(stones_reference(), swing_knots=8, knot_time=0.025)
    g = cycle_guess(r, amble_cycle)
    assert g.knots == r.knots and not g.periodic
    assert (np.diff(g.t) > 0).all()
    for i, name in enumerate(ROBOT.foot_names):
        S = r.gait.schedule[i]
        np.testing.assert_array_equal(g.foot(name).in_stance, S)
        np.testing.assert_allclose(g.foot(name).position[S, 0], r.footholds[i, S])
    # the body follows the steps: it ends near the middle of the last footholds
    assert g.com[-1, 0] == pytest.approx(0.5 * (0.87 + 0.827), abs=0.03)
    assert g.terrain.name == "stepping_stones"


def test_cycle_guess_starts_the_nlp_much_closer_to_feasible(amble_cycle):
    from retime import cycle_guess

    from footfall.nlp.guess import guess_from_plan

    r = retime(stones_reference(), swing_knots=8, knot_time=0.025)
    p = r.problem(options=NlpOptions(force_gating="both", min_com_height=0.05))
    tiled = p.max_violation(guess_from_plan(p, cycle_guess(r, amble_cycle)))
    default = p.max_violation(p.initial_guess())
    # measured: 0.46 or 2.2 (two amble solutions SNOPT found) against 7.4
    assert tiled < 0.5 * default


def test_cycle_guess_needs_a_periodic_walk(miqp_like, amble_cycle):
    from retime import cycle_guess

    r = retime(miqp_like)
    with pytest.raises(RetimeError, match="periodic"):
        cycle_guess(r, miqp_like)


@pytest.mark.slow
def test_retimed_stepping_stones_crossing_passes_the_physics_checks(amble_cycle):
    """The 10 steps above, retimed and started from the amble: SNOPT
    converges (measured 16 s) and the plan passes every physics check, with
    each stance foot on its stone. (It does not yet simulate: see the
    module docstring.)"""
    from retime import refine_retimed

    options = NlpOptions(
        force_gating="both", min_com_height=0.05, touchdown_speed=0.2, weights={"pitch": 1000}
    )
    plan = refine_retimed(
        stones_reference(),
        options=options,
        cycle=amble_cycle,
        swing_knots=8,
        double_knots=3,
        knot_time=0.025,
    )
    assert plan.extra["retimed_from"]["steps"][0]["foot"] == "front"
    report = plan.check()
    assert report.ok, [c.name for c in report.failed()]
    terrain = get_terrain("stepping_stones")
    assert plan.stride == pytest.approx(0.75, abs=1e-6)
    for f in plan.feet:
        runs = stance_runs(f.in_stance)
        # start ground, the three stones in turn, then the far ground twice
        segments = [terrain.region_index(float(f.position[run, 0].mean())) for run in runs]
        assert segments == [0, 1, 2, 3, 4, 4]
        for run in runs:
            x = f.position[run, 0]
            k = terrain.region_index(float(x.mean()))
            assert k is not None
            region = terrain.regions[k]
            assert (x >= region.x_min + ROBOT.foot_radius - 1e-6).all()
            assert (x <= region.x_max - ROBOT.foot_radius + 1e-6).all()
