"""The fixed-mode NLP: the built program, the solved gaits and their physics.

Physics is checked by footfall.checks, which recomputes everything with Drake
from the saved plan file alone (not with the optimizer's functions).
"""

import numpy as np
import pytest

import footfall
from footfall.errors import ParameterError, ScheduleError, UnknownNameError
from footfall.nlp import FAMILIES, GaitProblem, NlpOptions
from footfall.plan import Plan


def saved_and_loaded(plan, tmp_path):
    path = plan.save(tmp_path / "plan.json")
    return Plan.load(path)


# ------------------------------------------------------------------ built program
def test_problem_is_built_from_named_families():
    p = GaitProblem("walk")
    assert set(FAMILIES) == set(p.families)
    # on flat ground the terrain profile is the linear swing bound, no extra rows
    assert all(
        p.families[name].size > 0
        for name in FAMILIES
        if name not in ("terrain_clearance", "touchdown")
    )
    assert p.families["terrain_clearance"].size == 0
    # kinematics: COM (2), H (1), two feet (2 each) and two body corners per knot
    assert p.families["kinematics"].size == p.N * (2 + 1 + 4 + 2)


def test_initial_guess_meets_the_linear_constraints():
    for gait in footfall.GAITS:
        p = GaitProblem(gait)
        viol = p.violations(p.initial_guess())
        for family in (
            "time_steps",
            "joint_limits",
            "contact_forces",
            "stance",
            "task",
            "periodicity",
        ):
            assert viol[family] < 1e-9, (gait, family, viol[family])


def test_time_step_bounds_follow_the_corrected_eq2():
    p = GaitProblem("walk")
    nominal = p.T / (p.N - 1)
    np.testing.assert_allclose(p.lbx[p.vars.h], 0.5 * nominal)
    np.testing.assert_allclose(p.ubx[p.vars.h], 2.0 * nominal)


# ------------------------------------------------------------------ solved gaits
def test_walk_converges_and_passes_physics(walk_plan, tmp_path):
    assert walk_plan.succeeded, walk_plan.solver["status"]
    plan = saved_and_loaded(walk_plan, tmp_path)
    report = plan.check()
    assert report.ok, report.table()
    stance = np.array([f.in_stance for f in plan.feet])
    assert stance.any(axis=0).all(), "a walk has a foot on the ground at every knot"
    assert not report.flight_knots


def test_run_has_a_real_flight_phase(run_plan, tmp_path):
    assert run_plan.succeeded, run_plan.solver["status"]
    plan = saved_and_loaded(run_plan, tmp_path)
    report = plan.check()
    assert report.ok, report.table()
    assert len(report.flight_knots) >= 3, "both feet clear of the ground on several knots"
    flight = report.flight_knots
    feet_z = np.array([f.position[flight, 2] for f in plan.feet])
    assert feet_z.min() >= plan.clearance - 1e-6


@pytest.mark.parametrize("fixture", ["walk_plan", "run_plan"])
def test_gait_meets_its_task(fixture, request):
    plan = request.getfixturevalue(fixture)
    g = footfall.get_gait(plan.gait["name"])
    assert plan.com[0, 0] == pytest.approx(0.0, abs=1e-6)
    assert plan.stride == pytest.approx(g.stride, abs=1e-6)
    tol = 1e-7  # [s] IPOPT's constraint tolerance (constr_viol_tol)
    # the speed asked is the speed planned: the period is fixed unless freed
    assert plan.duration == pytest.approx(g.period, abs=tol)
    assert plan.stride / plan.duration == pytest.approx(g.speed, rel=0.02)
    assert plan.com[:, 2].min() >= 0.07 - 1e-6
    assert (plan.com_velocity[:, 0] >= -1e-6).all()
    assert plan.com_velocity[0, 2] == pytest.approx(0.0, abs=1e-6)


def test_walk_does_not_rock(walk_plan):
    """The shaped cost's point: the body stays nearly level (the paper's cost
    let pitch swing by 0.9 rad within one step)."""
    pitch = walk_plan.position("base_qz")
    assert np.ptp(pitch) < 0.3  # [rad]
    # A straight-legged robot must pitch to lift a foot by epsilon in one knot,
    # so some snap at lift-off is physics (0.21 rad at the walk's exact 0.4 m/s,
    # 0.19 when its period could shrink by 10%); 0.9 rad was the defect.
    assert np.abs(np.diff(pitch)).max() < 0.25  # [rad] per knot


@pytest.fixture(scope="module")
def knee_plans():
    """The four shipped gaits on the knee robot, from the default guess (21 knots)."""
    return {
        g: footfall.plan(g, robot="sagittal_littledog", keep_failed=True)
        for g in ("walk", "run", "bound", "pronk")
    }


@pytest.mark.parametrize("gait", ["walk", "run", "bound", "pronk"])
def test_knee_robot_gaits_hold_in_rigid_contact(knee_plans, gait, tmp_path):
    """On the knee robot every shipped gait converges, passes the physics
    checks, pushes on no foot while it lifts off, moves at the asked speed
    and needs almost no help from outside at the unactuated base."""
    plan = knee_plans[gait]
    assert plan.succeeded, plan.solver["status"]
    g = footfall.get_gait(gait)
    report = saved_and_loaded(plan, tmp_path).check()
    assert report.ok, report.table()
    assert report["liftoff_impulse"].value < 1e-6  # [N s]
    assert report["joint_torques"].ok
    assert report["base_wrench"].value < 0.1, report["base_wrench"]  # [m g]
    assert plan.stride / plan.duration == pytest.approx(g.speed, rel=0.02)
    if gait == "run":
        assert len(report.flight_knots) >= 3


def test_knee_walk_stays_level():
    """With knees the walk needs no pitch at all to lift a foot."""
    plan = footfall.plan("walk", robot="sagittal_littledog")
    pitch = plan.position("base_qz")
    assert np.ptp(pitch) < 0.05  # [rad]


def test_periodic_momentum_closes(walk_plan):
    np.testing.assert_allclose(walk_plan.com_velocity[-1], walk_plan.com_velocity[0], atol=1e-6)
    np.testing.assert_allclose(
        walk_plan.angular_momentum[-1], walk_plan.angular_momentum[0], atol=1e-6
    )


def test_paper_cost_is_available():
    from footfall.nlp.costs import PAPER_WEIGHTS, weights_for

    w = weights_for(NlpOptions(cost="paper"))
    assert {k: v for k, v in w.items() if v} == PAPER_WEIGHTS
    plan = footfall.plan("walk", cost="paper")
    assert plan.succeeded and plan.check().ok


def test_failed_solve_is_not_a_plan():
    # A one-iteration limit cannot converge: the API raises, unless asked to keep it.
    opts = {"max_iter": 1}
    with pytest.raises(footfall.errors.SolveFailedError, match="did not converge"):
        footfall.plan("walk", solver_options=opts)
    kept = footfall.plan("walk", solver_options=opts, keep_failed=True)
    assert not kept.succeeded


# ------------------------------------------------------------------ bad input
def test_unknown_gait_lists_known_ones():
    with pytest.raises(UnknownNameError, match="known gaits: " + ", ".join(sorted(footfall.GAITS))):
        footfall.plan("hop")


def test_bad_parameters():
    with pytest.raises(ParameterError, match="speed must be a positive"):
        footfall.plan("walk", speed=-0.1)
    with pytest.raises(ParameterError, match="knots must be at least 5"):
        footfall.plan("walk", knots=2)
    with pytest.raises(ParameterError, match="unknown cost"):
        NlpOptions(cost="fast")


def test_a_cost_and_options_together_are_refused_not_ignored():
    from footfall.nlp import plan_gait

    with pytest.raises(ParameterError, match="give NlpOptions\\(cost='paper'"):
        plan_gait("walk", cost="paper", options=NlpOptions())
    # either alone is taken: the cost reaches the solved plan
    plan = plan_gait("walk", cost="paper", keep_failed=True)
    assert plan.gait["options"]["cost"] == "paper"
    plan = plan_gait("walk", options=NlpOptions(cost="paper"), keep_failed=True)
    assert plan.gait["options"]["cost"] == "paper"


def test_schedule_errors():
    with pytest.raises(ScheduleError, match="differ in length"):
        footfall.plan("walk", schedule="front=#..#;back=#.#")
    with pytest.raises(ScheduleError, match="must end as it starts"):
        footfall.plan("walk", schedule="front=#....;back=..##.")
    with pytest.raises(ScheduleError, match="unknown"):
        footfall.plan("walk", schedule="front=#...#;middle=#...#")
    with pytest.raises(ScheduleError, match="'#' \\(stance\\)"):
        footfall.plan("walk", schedule="front=#.?.#;back=#...#")


@pytest.mark.parametrize("fixture", ["walk_plan", "run_plan"])
def test_joints_can_deliver_the_plan(fixture, request):
    """The joint torques the plan needs, recomputed by the checker with
    Drake's inverse dynamics and the planned forces, are within the URDF
    effort limits (the paper's formulation planned up to 11 N m of hip torque
    against a 5 N m motor), and the legs do real work."""
    plan = request.getfixturevalue(fixture)
    check = plan.check()["joint_torques"]
    assert check.ok, check.detail
    assert "% of 5 N m" in check.detail
    assert int(check.detail.split("(")[1].split("%")[0]) >= 30


def test_the_torque_check_catches_forces_the_joints_cannot_deliver(walk_plan):
    import copy

    plan = copy.deepcopy(walk_plan)
    for foot in plan.feet:
        foot.force = 3.0 * foot.force
    check = plan.check()["joint_torques"]
    assert not check.ok and "beyond its 5 N m" in check.detail


# ------------------------------------------------------------------ force gating
def test_default_gating_lets_a_lifting_foot_push_and_the_checker_says_so(walk_plan):
    """Eq. (8) gates a foot's force by its stance flag at the interval's start:
    over the interval in which a foot lifts off it may still push although it
    rises. The checker measures that impulse (informational)."""
    check = walk_plan.check()["liftoff_impulse"]
    assert check.informational and not check.ok
    assert check.value > 1e-3  # N s
    assert "rises" in check.detail


@pytest.mark.parametrize("gait", ["rigid-walk", "rigid-run"])
def test_rigid_gaits_push_only_on_feet_that_stay_down(gait, tmp_path):
    """force_gating="both" (the rigid gaits' preset): no force over an interval
    whose end is in swing. The rigid walk and run solve at the walk's and the
    run's speed and stride, pass the physics checks, and the checker finds no
    lift-off impulse; the run still has a flight."""
    p = GaitProblem(gait)
    assert p.options.force_gating == "both" and p.options.min_com_height == 0.05
    S = p.stance
    assert np.array_equal(p.loaded, S[:, :-1] & S[:, 1:])
    plan = p.solve().to_plan()
    assert plan.succeeded, plan.solver["status"]
    assert plan.gait["options"]["force_gating"] == "both"
    plan = saved_and_loaded(plan, tmp_path)
    report = plan.check()
    assert report.ok, report.table()
    assert report["liftoff_impulse"].ok and report["liftoff_impulse"].value < 1e-6
    base = footfall.get_gait(gait.removeprefix("rigid-"))
    assert plan.stride == pytest.approx(base.stride, rel=1e-6)
    if gait == "rigid-run":
        assert len(report.flight_knots) >= 2
    else:
        assert (plan.feet[0].in_stance | plan.feet[1].in_stance).all()  # a foot always down


def test_explicit_options_override_the_gait_preset():
    p = GaitProblem("rigid-walk", options=NlpOptions())
    assert p.options.force_gating == "start"
    assert (
        NlpOptions.for_gait(footfall.get_gait("rigid-walk"), min_com_height=0.06).min_com_height
        == 0.06
    )


def test_min_com_height_has_one_valid_range_below_the_legs():
    """min_com_height is in (0, the robot's longest leg): NlpOptions refuses
    what no robot can mean, for_gait (the CLI's, plan_gait's and the
    pipeline's path) what the robot's legs cannot reach."""
    for bad in (0.0, -0.07, float("nan")):
        with pytest.raises(ParameterError, match="positive number of metres"):
            NlpOptions(min_com_height=bad)
    walk, robot = footfall.get_gait("walk"), footfall.get_robot("planar_littledog")
    assert NlpOptions.for_gait(walk, robot, min_com_height=0.09).min_com_height == 0.09
    with pytest.raises(ParameterError, match=r"in \(0, 0.1\) m for 0.1 m legs"):
        NlpOptions.for_gait(walk, robot, min_com_height=0.15)


def test_max_force_bounds_each_foot_normal_force(walk_plan):
    """NlpOptions.max_force [m g]: the walk pushes up to 2.08 m g with the
    default 4; at 1.5 no foot pushes harder than 1.5 m g."""
    mg = walk_plan.mass * 9.81
    assert max(f.force[:, 2].max() for f in walk_plan.feet) > 2.0 * mg
    plan = GaitProblem("walk", options=NlpOptions(max_force=1.5)).solve().to_plan()
    assert plan.succeeded, plan.solver["status"]
    assert max(f.force[:, 2].max() for f in plan.feet) <= 1.5 * mg * (1 + 1e-6)


def test_torque_weight_lowers_the_squared_torques(walk_plan):
    """The cost weight ``torque`` (0 by default) charges the joint torques as
    fractions of their 5 N m limits, squared: at 10 their sum drops by 5%."""
    from footfall.energy import effort

    plan = GaitProblem("walk", options=NlpOptions(weights={"torque": 10.0})).solve().to_plan()
    assert plan.succeeded, plan.solver["status"]

    def squared(p) -> float:
        return float(np.sum((effort(p).torque / 5.0) ** 2))

    assert squared(plan) < 0.95 * squared(walk_plan)


def test_unknown_force_gating_is_a_clear_error():
    with pytest.raises(ParameterError, match="force_gating"):
        NlpOptions(force_gating="end")


def test_touchdown_speed_limits_the_landing_foot(tmp_path):
    """NlpOptions.touchdown_speed: at each touchdown knot the foot's
    backward-Euler velocity (from the saved plan) is within the limit."""
    limit = 0.5  # [m/s]
    free = GaitProblem("walk")
    assert free.families["touchdown"].size == 0
    p = GaitProblem("walk", options=NlpOptions(touchdown_speed=limit))
    assert p.families["touchdown"].size == 2 * 2 * 2  # two landings, x and z, both signs
    plan = saved_and_loaded(p.solve().to_plan(), tmp_path)
    assert plan.succeeded, plan.solver["status"]
    h = np.diff(plan.t)
    for foot in plan.feet:
        s = foot.in_stance
        for n in np.flatnonzero(s[1:] & ~s[:-1]) + 1:
            v = (foot.position[n] - foot.position[n - 1]) / h[n - 1]
            assert np.abs(v[[0, 2]]).max() <= limit + 1e-6, (foot.name, n, v)
    with pytest.raises(ParameterError, match="touchdown_speed"):
        NlpOptions(touchdown_speed=0.0)


def test_what_periodicity_ties_is_bounded_at_knot_0_only_and_still_holds(walk_plan):
    """Knot N-1 of a periodic gait repeats knot 0 (but for the base's x): its
    joints, velocities, COM height and feet heights, and the rows that depend
    on those only (body corners, legs apart), are bounded at knot 0 only
    (twice made the active constraints rank deficient: the 41-knot walk
    stalled); the solved plan must still hold them at the last knot."""
    p = GaitProblem("walk")
    last, V = p.N - 1, p.vars
    tied = [V.q[last, k] for k in range(p.nq) if k != p.base_x_index]
    tied += [V.v[last], V.comdot[last], V.com[last, 1], V.r[:, last, 1]]
    for idx in tied:
        assert np.isneginf(p.lbx[idx]).all() and np.isposinf(p.ubx[idx]).all()
    assert np.isfinite(p.lbx[V.com[last, 0]])  # the base's x is not tied: the stride
    for segment in ("corners", "legs_apart"):
        assert np.isneginf(p.lbg[p._segments[segment][last]]).all()
        assert np.isfinite(p.lbg[p._segments[segment][0]]).all()
    lim = p.robot.limits()
    joints = [k for k in range(p.nq) if np.isfinite(lim["q_lower"][k])]
    q = walk_plan.q[last, joints]
    assert (q >= lim["q_lower"][joints] - 1e-6).all()
    assert (q <= lim["q_upper"][joints] + 1e-6).all()
    for i, foot in enumerate(walk_plan.feet):
        if p.stance[i, last]:
            assert abs(foot.position[last, 2] - p.ground) < 1e-6
            if p.stance[i, last - 1]:  # and it does not slip into the wrap
                assert np.allclose(foot.position[last - 1], foot.position[last], atol=1e-6)


def test_friction_rows_bound_only_where_a_foot_may_push():
    """Where a foot may not push its force is 0 and |f_x| <= mu f_z is a
    constant row: it is left unbounded (held at its bound, it stalled IPOPT)."""
    p = GaitProblem("walk")
    rows = p._segments["friction"]  # [intervals, 2 per foot]
    bounded = np.isfinite(p.ubg[rows])
    np.testing.assert_array_equal(bounded, np.repeat(p.loaded.T, 2, axis=1))


@pytest.mark.parametrize("knots", [41, 81])
def test_the_walk_converges_on_denser_grids(knots):
    from footfall.checks import check_plan
    from footfall.nlp import plan_gait

    plan = plan_gait(footfall.get_gait("walk").with_(knots=knots))
    assert plan.succeeded, plan.solver["status"]
    assert check_plan(plan).ok


def test_stance_height_is_fixed_once_per_knot():
    """A stance foot's height is a bound at each of its knots; the no-slip
    rows between consecutive stance knots tie x only (a z row as well would
    repeat the bounds)."""
    p = GaitProblem("walk")
    rows = p._segments["no_slip"]
    bounded = np.isfinite(p.lbg[rows]) & np.isfinite(p.ubg[rows])  # [intervals, feet]
    assert int(bounded.sum()) == int(np.sum(p.stance[:, 1:] & p.stance[:, :-1]))
    np.testing.assert_array_equal(bounded.T, p.stance[:, 1:] & p.stance[:, :-1])


def test_compiled_functions_give_the_same_solve_and_are_built_once(tmp_path, monkeypatch):
    """compiled=True: the same cost, rows and derivatives as C, so the same
    iterates (same iterations, same point and multipliers, for warm starts);
    the library is built once per structure and found in the cache folder by
    a later process (here: a fresh structure)."""
    from footfall.nlp import compiled, problem

    monkeypatch.setenv("FOOTFALL_CACHE_DIR", str(tmp_path))
    if compiled.compiler() is None:
        pytest.skip("no C compiler on this machine")
    problem._STRUCTURES.clear()  # a structure another test compiled keeps its library
    p = GaitProblem("pronk")
    plain, fast = p.solve(), p.solve(compiled=True)
    assert fast.success and fast.report.compiled and not plain.report.compiled
    assert fast.report.iterations == plain.report.iterations
    np.testing.assert_allclose(fast.x, plain.x, atol=1e-6)
    np.testing.assert_allclose(fast.lam_g, plain.lam_g, atol=1e-6)
    np.testing.assert_allclose(fast.lam_x, plain.lam_x, atol=1e-6)
    assert fast.report.cost == pytest.approx(plain.report.cost, abs=1e-9)
    # another solver of the same structure (other settings, a warm start) reuses the library
    warm = p.solve(compiled=True, guess=fast.x, duals=(fast.lam_g, fast.lam_x))
    assert warm.success and warm.report.warm_start and warm.report.iterations <= 5
    libraries = list(tmp_path.glob("nlp-*.so"))
    assert len(libraries) == 1
    built = libraries[0].stat().st_mtime_ns
    problem._STRUCTURES.clear()  # as a new process would: build the structure again
    again = GaitProblem("pronk").solve(compiled=True)
    assert again.success and list(tmp_path.glob("nlp-*.so")) == libraries
    assert libraries[0].stat().st_mtime_ns == built  # loaded, not built again


def test_compiled_functions_without_a_compiler_is_a_clear_error(monkeypatch):
    from footfall.errors import SolverUnavailableError
    from footfall.nlp import compiled, problem

    problem._STRUCTURES.clear()
    monkeypatch.setattr(compiled, "compiler", lambda: None)
    with pytest.raises(SolverUnavailableError, match="C compiler"):
        GaitProblem("pronk").solve(compiled=True)
    with pytest.raises(ParameterError, match="IPOPT"):
        GaitProblem("pronk").solve(solver="snopt", compiled=True)


def test_snopt_solves_the_same_formulation(tmp_path):
    """--solver snopt: the same rows, translated for Drake's SNOPT (time steps
    scaled for it); the walk converges and passes the physics checks."""
    from footfall.nlp.snopt import snopt_program

    p = GaitProblem("walk")
    prog, x = snopt_program(p)
    scaling = prog.GetVariableScaling()
    assert sorted(scaling) == sorted(int(h) for h in p.vars.h)
    result = p.solve("snopt")
    assert result.success, result.report.status
    plan = saved_and_loaded(result.to_plan(), tmp_path)
    assert plan.solver["solver"] == "snopt"
    assert plan.check().ok


def test_ipopt_warm_start_from_a_solution_converges_at_once():
    """Re-solving from a solution with its multipliers takes a few iterations."""
    p = GaitProblem("walk")
    first = p.solve()
    again = p.solve(guess=first.x, duals=(first.lam_g, first.lam_x))
    assert again.success and again.report.warm_start
    assert again.report.iterations <= 5 < first.report.iterations
    assert again.report.cost == pytest.approx(first.report.cost, rel=1e-6)
