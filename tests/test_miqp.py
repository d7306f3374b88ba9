"""The mixed-integer crossing planner: formulation, McCormick, solutions, errors.

The solved-plan tests recompute every constraint family of the formulation
from the returned plan alone (plus the robot model), so they check the plan,
not the solver's own claim.
"""

import dataclasses
import math
import re
import subprocess
import sys
from types import SimpleNamespace

import numpy as np
import pytest

from footfall import miqp
from footfall.errors import (
    FootfallError,
    ParameterError,
    SolveFailedError,
    SolverUnavailableError,
    UnknownNameError,
)
from footfall.miqp.centroidal import CentroidalModel
from footfall.miqp.geometry import hip_error, leg_reach, min_swing_knots
from footfall.miqp.mccormick import add_bilinear, envelope
from footfall.miqp.program import Program
from footfall.miqp.reach import arc_hull
from footfall.miqp.solvers import get_solver, solve
from footfall.plan import Plan
from footfall.terrain import Region, Terrain, get_terrain

pytest.importorskip("pyscipopt")

TOL = 1e-5  # solver feasibility tolerance is 1e-6 (scaled); allow a little slack
# Every solve here stops at a node limit (or its gap), never at a wall-clock
# limit, so that it gives the same plan on any machine. NODES is far above
# what the small solves need to reach their gap (flat and gap at N = 8 take
# about 100 nodes).
NODES = 2000
SOLVE = {"node_limit": NODES, "min_swing_knots": 1}


# ------------------------------------------------------------------ helpers
def check_plan_constraints(plan: Plan) -> None:
    """Every constraint of the formulation, recomputed from the plan."""
    s = plan.gait["settings"]
    model = CentroidalModel.from_robot(plan.robot)
    terrain = plan.terrain
    N, h = plan.knots, float(plan.gait["time_step"])
    assert np.allclose(np.diff(plan.t), h)
    m, g, mu = plan.mass, -plan.gravity[2], plan.friction
    F = s["max_force"] * m * g
    com, vel = plan.com[:, [0, 2]], plan.com_velocity[:, [0, 2]]
    pitch = plan.position("base_qz")
    H = -plan.angular_momentum[:, 1]
    tau = np.asarray(plan.extra["torque_relaxed"])
    forces = np.stack([f.force[:, [0, 2]] for f in plan.feet])  # [nf, N-1, 2]
    feet = np.stack([f.position[:, [0, 2]] for f in plan.feet])  # [nf, N, 2]
    stance = np.stack([f.in_stance for f in plan.feet])
    # dynamics (semi-implicit Euler)
    total = forces.sum(axis=0)
    assert np.allclose(m * np.diff(vel, axis=0), h * (total + [0.0, -m * g]), atol=1e-5)
    assert np.allclose(np.diff(com, axis=0), h * vel[1:], atol=TOL)
    assert np.allclose(np.diff(H), h * tau, atol=TOL)
    assert np.allclose(np.diff(pitch), h * H[1:] / plan.extra["inertia"], atol=TOL)
    # bounds on state
    assert np.all(np.abs(pitch) <= s["max_pitch"] + TOL)
    assert np.all(np.abs(H) <= model.inertia * s["max_pitch_rate"] + TOL)
    if s["forward_only"]:
        assert np.all(vel[:, 0] >= -TOL)
    assert np.all(np.abs(vel[:, 0]) <= s["max_speed"] + TOL)
    assert np.all(np.abs(vel[:, 1]) <= s["max_vertical_speed"] + TOL)
    # boundary: at rest at start and goal, standing pose at the start
    assert com[0, 0] == pytest.approx(s["start"], abs=TOL)
    assert com[-1, 0] == pytest.approx(s["goal"], abs=TOL)
    assert np.allclose(vel[[0, -1]], 0.0, atol=TOL)
    assert abs(H[0]) < TOL and abs(H[-1]) < TOL and abs(pitch[0]) < TOL
    assert stance[:, 0].all() and stance[:, -1].all()
    for i, foot in enumerate(model.feet):
        assert feet[i, 0, 0] == pytest.approx(s["start"] + model.hip_from_com(foot)[0], abs=TOL)
    # friction cone, force bound, zero force in swing
    fx, fz = forces[..., 0], forces[..., 1]
    assert np.all(fz >= -TOL)
    assert np.all(np.abs(fx) <= mu * fz + TOL)
    assert np.all(fz <= F * stance[:, :-1] + TOL)
    # regions: every stance foot on a contact segment (inside the margin), at its
    # height; none over a gap; swing feet clear of the ground by the clearance
    margin, eps = s["foot_margin"], s["clearance"]
    prof = terrain.ground_profile()
    for i in range(len(plan.feet)):
        for n in range(N):
            x, z = feet[i, n]
            if stance[i, n]:
                k = terrain.region_index(x)
                assert k is not None, f"stance foot {i} at knot {n} over a gap (x = {x})"
                r = terrain.regions[k]
                assert r.x_min + margin - TOL <= x <= r.x_max - margin + TOL
                assert z == pytest.approx(r.height, abs=TOL)
            else:
                # clear of all ground within eps in x (step faces included)
                near = [gz for a, b, gz in prof if a <= x + eps - TOL and b >= x - eps + TOL]
                assert z >= max(near) + eps - TOL, (i, n, x, z)
    # no slip in stance, swing speed bound, forward only
    V = s["swing_speed"]
    step = np.diff(feet, axis=1)
    both = stance[:, 1:] & stance[:, :-1]
    assert np.all(np.abs(step[both]) <= TOL)
    assert np.all(np.abs(step) <= V * h + TOL)
    if s["forward_only"]:
        assert np.all(step[..., 0] >= -TOL)
    # walking: a foot on the ground at every knot
    if not s["flight"]:
        assert stance.any(axis=0).all()
    # the spread of the feet, when bounded
    if s.get("max_foot_spread") is not None:
        assert np.all(np.abs(feet[0, :, 0] - feet[1, :, 0]) <= s["max_foot_spread"] + TOL)
    # the COM height above every stance foot, when bounded
    if s["min_com_above_feet"] is not None:
        assert np.all((com[None, :, 1] - feet[..., 1])[stance] >= s["min_com_above_feet"] - TOL)
    # minimum swing and stance durations (runs cut by the ends are exempt)
    for row in stance:
        runs = _runs(row)
        for down, a, b in runs:
            if 0 < a and b < N - 1:
                need = s["min_stance_knots"] if down else s["min_swing_knots"]
                assert b - a + 1 >= need, runs
    # at most max_switches lift-offs per foot
    if s["max_switches"] is not None:
        assert np.all(np.sum(stance[:, :-1] & ~stance[:, 1:], axis=1) <= s["max_switches"])
    # hand-overs: a foot lifts off only after K intervals with both feet down
    K = s.get("handover_knots", 0)
    for i in range(len(plan.feet)):
        for n in range(1, N):
            if K and stance[i, n - 1] and not stance[i, n]:
                assert n - 1 - K >= 0, f"foot {i} lifts off at knot {n}, before a hand-over"
                others = np.delete(stance, i, axis=0)[:, n - 1 - K : n]
                assert others.all(), f"foot {i} lifts off at knot {n} without a hand-over"
    # reach: foot - hip (linearised in pitch) inside the leg's reach polygon
    for i, foot in enumerate(model.feet):
        d = model.hip_from_com(foot)
        poly = leg_reach(model.legs[foot], SimpleNamespace(**s), hip_error(d, s["max_pitch"]))
        Jd = np.array([-d[1], d[0]])
        for n in range(N):
            u = feet[i, n] - com[n] - d - Jd * pitch[n]
            assert poly.contains(u, tol=TOL), (foot, n, u)
    # McCormick: each bilinear term inside its plain envelope, so the relaxed
    # torque lies within the sum of the envelopes (any M is inside M = 1)
    gens = [np.array([mu, 1.0]), np.array([-mu, 1.0])]
    lo_tot = np.zeros(N - 1)
    hi_tot = np.zeros(N - 1)
    for i, foot in enumerate(model.feet):
        d = model.hip_from_com(foot)
        Jd = np.array([-d[1], d[0]])
        for e, gen in enumerate(gens):
            direction = np.array([1.0, -gen[0]])
            lo, hi = poly.support(direction)
            base, swing = float(direction @ d), abs(float(direction @ Jd)) * s["max_pitch"]
            a_bounds = (lo + base - swing, hi + base + swing)
            # lambda_e from f: f = l0 (mu, 1) + l1 (-mu, 1)
            lam = (fz[i] + fx[i] / mu) / 2 if e == 0 else (fz[i] - fx[i] / mu) / 2
            arm = (feet[i, :-1] - com[:-1]) @ direction
            for n in range(N - 1):
                assert a_bounds[0] - TOL <= arm[n] <= a_bounds[1] + TOL
                a, b = envelope(arm[n], lam[n], a_bounds, (0.0, F))
                lo_tot[n] += a
                hi_tot[n] += b
    assert np.all(tau >= lo_tot - 1e-4) and np.all(tau <= hi_tot + 1e-4)
    # the reported relaxation error is |tau_relaxed - tau_true| of the plan itself
    s_arm = feet[:, :-1] - com[None, :-1]
    tau_true = np.sum(s_arm[..., 0] * fz - s_arm[..., 1] * fx, axis=0)
    assert np.allclose(plan.extra["torque_relaxation_error"], np.abs(tau - tau_true), atol=1e-6)


def _runs(row) -> list[tuple[bool, int, int]]:
    """(in stance, first knot, last knot) of each run of equal entries."""
    row = np.asarray(row, dtype=bool)
    runs, start = [], 0
    for n in range(1, len(row) + 1):
        if n == len(row) or row[n] != row[start]:
            runs.append((bool(row[start]), start, n - 1))
            start = n
    return runs


def check_pose_matches(plan: Plan) -> None:
    """q by IK: Drake's COM of q is the planned COM, and the reach error is
    the distance between the planned foot and the foot of q."""
    from footfall.robot import get_robot

    robot = get_robot(plan.robot)
    plant = robot.make_plant()
    ctx = plant.CreateDefaultContext()
    err = np.asarray(plan.extra["reach_error"])
    for n in range(plan.knots):
        plant.SetPositions(ctx, plan.q[n])
        c = plant.CalcCenterOfMassPositionInWorld(ctx)
        assert np.allclose(c[[0, 2]], plan.com[n, [0, 2]], atol=1e-6)
        for i, foot in enumerate(plan.feet):
            p = plant.CalcPointsPositions(
                ctx, plant.GetFrameByName(foot.frame), foot.point.reshape(3, 1), plant.world_frame()
            ).ravel()
            assert np.linalg.norm(p[[0, 2]] - foot.position[n, [0, 2]]) == pytest.approx(
                err[n, i], abs=1e-6
            )
    lo, hi = -1.2, 1.2
    for name in ("front_hip_q", "back_hip_q"):
        assert np.all(plan.position(name) >= lo - 1e-9) and np.all(plan.position(name) <= hi + 1e-9)


# ----------------------------------------------------------------- fixtures
@pytest.fixture(scope="module")
def flat_plan():
    return miqp.cross("flat", knots=8, gap=0.01, **SOLVE)


@pytest.fixture(scope="module")
def gap_plan():
    return miqp.cross("gap", knots=8, gap=0.01, **SOLVE)


# -------------------------------------------------------------------- tests
def test_build_is_separate_from_solve_and_inspectable():
    cr = miqp.build_crossing("gap", knots=10)
    assert (cr.task.knots, cr.task.min_swing_knots) == (10, 2)
    size = cr.size()
    assert size["binaries"] > 0 and size["variables"] > size["binaries"]
    fams = cr.prog.families()
    for fam in (
        "region.one",
        "region.contact",
        "force.contact",
        "dynamics.momentum",
        "dynamics.angular",
        "torque",
        "mccormick.envelope",
        "reach",
        "slip",
        "walk",
    ):
        assert fams.get(fam, 0) > 0, fam
    # binaries of regions the foot cannot reach at that knot are fixed to zero:
    # at knot 1 no foot can already be beyond the gap
    zc = cr.prog.blocks["zc"]  # [foot, region, knot]
    far = [j for j, r in enumerate(cr.contact) if r.x_min > 0.3]
    assert far and all(cr.prog.ub[zc[i, j, 1]] == 0.0 for i in range(2) for j in far)
    # M pieces add M binaries per bilinear term (none for M = 1)
    cr3 = miqp.build_crossing("gap", knots=10, partitions=3)
    terms = 2 * 2 * (10 - 1)
    assert cr3.size()["binaries"] - size["binaries"] == 3 * terms


def test_the_formulation_is_its_families_and_each_can_be_inspected():
    """Every row and cost term belongs to exactly one family of the
    formulation, in order, and carries that family's tag."""
    cr = miqp.build_crossing("gap", knots=10, max_foot_spread=0.3, min_com_above_feet=0.06)
    assert tuple(cr.parts) == miqp.FAMILIES
    assert len(miqp.FAMILIES) == len(miqp.FORMULATION) >= 15
    tags = {
        "regions": {"region.one", "region.position", "region.contact", "region.free"},
        "boundary": {"boundary"},
        "friction_cone": {"force.contact"},
        "linear_dynamics": {"dynamics.momentum", "dynamics.position"},
        "torque": {"mccormick.envelope"},
        "angular_dynamics": {"torque", "dynamics.angular"},
        "reach": {"reach"},
        "foot_motion": {"slip", "swing"},
        "walking": {"walk"},
        "foot_spread": {"spread"},
        "com_above_feet": {"com_above_feet"},
        "swing_count": {"swing.count"},
        "ordering": {"order.regions", "order.travel"},
    }
    covered = []
    for family, kinds in cr.parts.items():
        covered += list(kinds["rows"])
        got = {r.family for r in cr.rows(family)}
        if family in tags:
            assert got and got <= tags[family], family
        if family in ("effort", "smoothness", "posture"):
            assert not kinds["rows"] and (kinds["squares"] or kinds["perspectives"]), family
    assert covered == list(range(len(cr.prog.rows))), "families tile the rows, in order"
    # the reach family: A u <= b for every foot and knot
    N = cr.task.knots
    assert len(cr.rows("reach")) == N * sum(len(r.b) for r in cr.reach.values())
    # optional families add nothing when not asked for
    plain = miqp.build_crossing("gap", knots=10)
    for family in ("foot_spread", "com_above_feet", "handover", "switches"):
        assert not plain.parts[family]["rows"], family
    assert not miqp.build_crossing("gap", knots=10, flight=True).parts["walking"]["rows"]


def test_flat_ground_solves_to_the_gap_and_meets_every_constraint(flat_plan):
    s = flat_plan.solver
    assert flat_plan.method == "miqp" and not flat_plan.periodic
    assert s["success"] and s["gap"] <= 0.01 + 1e-9
    assert s["max_violation"] <= 1e-6
    for key in ("status", "gap", "solve_time", "nodes", "primal_bound", "dual_bound"):
        assert key in s
    assert s["size"]["binaries"] > 0
    check_plan_constraints(flat_plan)
    check_pose_matches(flat_plan)
    # a walk: each foot lifts at least once to get to the goal
    assert all((~f.in_stance).any() for f in flat_plan.feet)


def test_gap_is_crossed_with_footholds_on_both_sides_and_none_in_it(gap_plan):
    assert gap_plan.solver["gap"] <= 0.01 + 1e-9
    check_plan_constraints(gap_plan)
    check_pose_matches(gap_plan)
    terrain = get_terrain("gap")
    (g0, g1) = terrain.gaps()[0]
    for f in gap_plan.feet:
        x = f.position[f.in_stance, 0]
        assert np.all((x <= g0) | (x >= g1))
        assert (x < g0).any() and (x > g1).any()  # stood on both sides
    assert gap_plan.extra["contact_region"][0][0] == 0


def test_relaxation_and_reach_errors_are_reported_per_knot(gap_plan):
    e = gap_plan.extra
    N = gap_plan.knots
    assert len(e["torque_relaxation_error"]) == N - 1
    assert np.shape(e["reach_error"]) == (N, 2)
    assert e["torque_relaxation_error_max"] == pytest.approx(max(e["torque_relaxation_error"]))
    assert all(o["error"] > 1e-3 for o in e["out_of_reach"])


def test_plan_round_trips_through_a_file(gap_plan, tmp_path):
    path = gap_plan.save(tmp_path / "plan.json")
    back = Plan.load(path)
    assert back.method == "miqp"
    assert back.terrain == get_terrain("gap")
    assert np.allclose(back.extra["reach_error"], gap_plan.extra["reach_error"])
    assert back.gait["schedule"] == gap_plan.gait["schedule"]
    check_plan_constraints(back)


def test_mccormick_pieces_tighten_the_envelope():
    """Max minus min of w at the centre of the box: (uU-uL)(vU-vL)/2 for the
    plain envelope (half above, half below u v), 1/M of it with M pieces."""
    u_b, v_b = (-0.1, 0.3), (0.0, 50.0)
    widths = {}
    for M in (1, 2, 4):
        prog = Program()
        u = prog.var("u", (), *u_b)
        v = prog.var("v", (), *v_b)
        w, parts = add_bilinear(prog, "w", u, v, u_b, v_b, pieces=M)
        wv = prog.var("wv", (), -1e3, 1e3)
        prog.eq(wv, w, "def")
        um, vm = 0.5 * sum(u_b) + 0.001, 0.5 * sum(v_b)
        prog.tighten(u, um, um)
        prog.tighten(v, vm, vm)
        vals = []
        for sign in (1.0, -1.0):
            p2 = Program(**{k: getattr(prog, k) for k in prog.__dataclass_fields__})
            p2.linear_cost = sign * wv
            sol = solve(p2, node_limit=NODES, gap=0.0, isolate=False)
            vals.append(sol.x[p2.blocks["wv"]].item())
        lo, hi = vals[0], vals[1]
        assert lo - 1e-6 <= um * vm <= hi + 1e-6
        widths[M] = hi - lo
    full = (u_b[1] - u_b[0]) * (v_b[1] - v_b[0])
    assert widths[1] == pytest.approx(full / 2, rel=1e-2)
    assert widths[2] < 0.55 * widths[1] and widths[4] < 0.3 * widths[1]


@pytest.mark.parametrize("pieces", [3, 2, 1])
@pytest.mark.parametrize("sign", [1.0, -1.0])
def test_mccormick_is_exact_when_the_term_is_off(pieces, sign):
    prog = Program()
    u = prog.var("u", (), -0.1, 0.3)
    v = prog.var("v", (), 0.0, 50.0)
    on = prog.var("on", (), 0.0, 0.0)  # contact off
    prog.le(v, 50.0 * on, "force")
    w, _ = add_bilinear(prog, "w", u, v, (-0.1, 0.3), (0.0, 50.0), pieces=pieces, active=on)
    wv = prog.var("wv", (), -1e3, 1e3)
    prog.eq(wv, w, "def")
    prog.linear_cost = sign * wv  # push w up, then down: it cannot move from 0
    sol = solve(prog, node_limit=NODES, gap=0.0, isolate=False)
    assert abs(sol.x[prog.blocks["wv"]].item()) < 1e-9


def test_partitions_solution_respects_its_piecewise_envelope():
    plan = miqp.cross("flat", knots=6, partitions=2, gap=0.01, **SOLVE)
    check_plan_constraints(plan)
    # each term within a piece of width (aU - aL) / 2: the error per term is at
    # most width * F / 4, so the torque error at most the sum over the 4 terms
    F = plan.gait["settings"]["max_force"] * plan.mass * 9.81
    poly = arc_hull(0.1, plan.gait["settings"]["max_leg_angle"])
    widest = max(poly.support((1, -s))[1] - poly.support((1, -s))[0] for s in (1.0, -1.0)) + 0.1
    bound = 4 * (widest / 2) * F / 4
    assert max(plan.extra["torque_relaxation_error"]) <= bound


def test_a_gap_wider_than_any_stride_is_refused_with_a_clear_message():
    wide = Terrain("chasm", (Region(-1.0, 0.15, 0.0), Region(0.75, 2.0, 0.0)), start=0.0, goal=1.0)
    with pytest.raises(miqp.InfeasibleCrossingError, match="wider than any stride"):
        miqp.build_crossing(wide, knots=12, duration=2.2)
    assert issubclass(miqp.InfeasibleCrossingError, FootfallError)


def test_other_impossible_requests_are_refused():
    with pytest.raises(miqp.InfeasibleCrossingError, match="not on usable ground"):
        miqp.build_crossing("gap", start=0.2, goal=0.6)  # back foot over the gap? front in it
    with pytest.raises(miqp.InfeasibleCrossingError, match="longer duration"):
        miqp.build_crossing("flat", goal=3.0, duration=1.0)
    with pytest.raises(ParameterError, match="knots"):
        miqp.build_crossing("flat", knots=2)
    with pytest.raises(ParameterError, match="partitions"):
        miqp.build_crossing("flat", partitions=0)
    with pytest.raises(ParameterError, match="unknown crossing setting"):
        miqp.build_crossing("flat", speeed=0.3)
    with pytest.raises(UnknownNameError, match="stepping_stones"):
        miqp.build_crossing("moon")


def test_an_infeasible_schedule_found_by_the_solver_is_reported():
    # a gap the feet can straddle, but not in 0.6 s: passes the geometric check,
    # and SCIP proves it infeasible
    with pytest.raises(miqp.InfeasibleCrossingError, match="no crossing"):
        miqp.cross("gap", knots=6, duration=0.6, gap=0.01, **SOLVE)


def test_an_infeasible_request_names_the_bounds_the_user_set():
    # the COM 0.095 m above the feet leaves the 0.1 m legs no room to step
    with pytest.raises(miqp.InfeasibleCrossingError, match="loosen min_com_above_feet=0.095"):
        miqp.cross("flat", knots=8, min_com_above_feet=0.095, gap=0.01, **SOLVE)


def test_a_foot_spread_the_start_pose_breaks_is_refused_before_solving():
    # the standing pose has the feet 0.202 m apart: a 0.2 m spread cannot hold
    with pytest.raises(miqp.InfeasibleCrossingError, match=r"below the start pose's own foot"):
        miqp.build_crossing("flat", knots=8, max_foot_spread=0.2)


def test_solver_registry_messages():
    with pytest.raises(UnknownNameError, match="scip"):
        get_solver("cplex")
    try:
        import gurobipy  # noqa: F401
    except ImportError:
        with pytest.raises(SolverUnavailableError, match="pip install gurobipy"):
            get_solver("gurobi")


def test_cli_reports_bad_input_without_a_traceback(tmp_path):
    def run(*args):
        return subprocess.run(
            [sys.executable, "-m", "footfall.cli", "cross", *args],
            capture_output=True,
            text=True,
            timeout=300,
        )

    r = run("--terrain", "lava", "--out", str(tmp_path))
    assert r.returncode == 2 and "unknown terrain 'lava'" in r.stderr
    assert "Traceback" not in r.stderr


def test_cli_writes_a_plan(tmp_path):
    r = subprocess.run(
        [
            sys.executable,
            "-m",
            "footfall.cli",
            "cross",
            "--terrain",
            "flat",
            "--knots",
            "6",
            "--min-swing",
            "1",
            "--node-limit",
            str(NODES),
            "--no-figures",
            "--out",
            str(tmp_path),
        ],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert r.returncode == 0, r.stderr
    plan = Plan.load(tmp_path / "miqp" / "plan.json")
    assert plan.method == "miqp" and plan.knots == 6
    assert plan.solver["node_limit"] == NODES and plan.solver["time_limit"] is None
    assert "gap" in r.stdout and math.isfinite(plan.solver["gap"])
    assert (tmp_path / "miqp" / "animation.html").exists()


@pytest.mark.parametrize("name", ["flat", "gap", "gaps", "stepping_stones", "step_up"])
def test_warm_start_schedule_walks_on_the_ground(name):
    from footfall.miqp.heuristics import greedy_schedule

    cr = miqp.build_crossing(name, knots=16, min_swing_knots=1)
    sched = greedy_schedule(cr)
    assert sched is not None
    region, pos = sched
    for f in cr.feet:
        for n in range(cr.task.knots):
            j = region[f][n]
            if j >= 0:
                r = cr.contact[j]
                assert r.x_min - 1e-9 <= pos[f][n] <= r.x_max + 1e-9
        steps = np.diff(pos[f])
        assert np.all(steps >= -1e-12)
        assert np.all(steps <= cr.task.swing_speed * cr.h + 1e-9)
    for n in range(cr.task.knots):
        assert any(region[f][n] >= 0 for f in cr.feet)


def test_minimum_swing_and_stance_durations():
    settings = {"knots": 10, "min_swing_knots": 2, "min_stance_knots": 2, "node_limit": NODES}
    plan = miqp.cross("flat", gap=0.01, **settings)
    check_plan_constraints(plan)  # includes: swings and stances of at least 2 knots
    for f in plan.feet:
        runs = _runs(f.in_stance)
        for _stance, a, b in runs:
            if 0 < a and b < plan.knots - 1:  # runs cut by the ends are exempt
                assert b - a + 1 >= 2, (f.name, runs)
        assert any(not st for st, _, _ in runs)


def test_hand_overs_let_a_foot_unload_before_it_lifts():
    plan = miqp.cross("gap", knots=16, handover_knots=1, gap=0.05, **SOLVE)
    check_plan_constraints(plan)  # includes: every lift-off follows double support
    stance = np.array([f.in_stance for f in plan.feet])
    lifts = [
        (i, n) for i in range(2) for n in range(1, plan.knots) if stance[i, n - 1] > stance[i, n]
    ]
    assert len(lifts) >= 2  # both feet step (the gap is crossed)
    with pytest.raises(ParameterError, match="handover_knots"):
        miqp.build_crossing("gap", knots=16, handover_knots=-1)


def test_com_bound_keeps_the_body_up_over_stance_feet(gap_plan):
    low = float(np.min(gap_plan.com[:, 2]))
    assert low < 0.065  # without the bound the reach hull lets the COM sink
    plan = miqp.cross("gap", knots=8, min_com_above_feet=0.07, gap=0.01, **SOLVE)
    check_plan_constraints(plan)  # includes: COM >= 0.07 m above each stance foot
    assert plan.com[:, 2].min() >= 0.07 - TOL
    assert plan.solver["cost"] >= gap_plan.solver["dual_bound"] - 1e-6  # a restriction costs
    with pytest.raises(ParameterError, match="min_com_above_feet"):
        miqp.build_crossing("gap", knots=8, min_com_above_feet=0.2)


def test_foot_spread_bound_shortens_the_steps(flat_plan):
    wide = np.abs(flat_plan.feet[0].position[:, 0] - flat_plan.feet[1].position[:, 0]).max()
    bound = round(wide - 0.03, 3)
    plan = miqp.cross("flat", knots=8, max_foot_spread=bound, gap=0.01, **SOLVE)
    check_plan_constraints(plan)  # includes: |front x - back x| <= the bound at every knot
    assert plan.solver["cost"] >= flat_plan.solver["dual_bound"] - 1e-6
    with pytest.raises(ParameterError, match="max_foot_spread"):
        miqp.build_crossing("flat", knots=8, max_foot_spread=-0.1)


def test_fewest_swing_knots_know_that_a_foot_cannot_land_in_a_gap():
    ground = [Region(-1.0, 2.0, 0.0)]
    # 0.1 m per interval: k one-knot swings move a foot 0.2 k
    assert min_swing_knots(0.0, (0.6, 0.7), ground, 0.1) == 3
    assert min_swing_knots(0.0, (-0.1, 0.1), ground, 0.1) == 0
    # no footholds in (0.25, 0.45): the foot lands at 0.25 at best, then 0.45 or,
    # with a two-knot swing, 0.5; one more knot than on flat ground
    gapped = [Region(-1.0, 0.25, 0.0), Region(0.45, 2.0, 0.0)]
    assert min_swing_knots(0.0, (0.6, 0.7), gapped, 0.1) == 4
    # out of reach in the knots available
    assert min_swing_knots(0.0, (0.6, 0.7), gapped, 0.1, max_knots=3) == 4
    # the two-knot minimum swing makes short steps no cheaper
    assert min_swing_knots(0.0, (0.6, 0.7), ground, 0.1, min_swing=2) == 4


def test_swing_count_cut_holds_on_a_solved_crossing(gap_plan):
    """The cut is a lower bound, never more than a solution uses."""
    cr = miqp.build_crossing("gap", knots=8, min_swing_knots=1)
    for f in gap_plan.feet:
        assert int((~f.in_stance).sum()) >= cr.bounds["min_swings"][f.name] >= 1


def test_flat_ground_at_six_knots_reaches_its_known_optimum():
    """The cuts are valid and the cost is what it says: flat ground, N = 6,
    default weights, solved to a 1e-4 gap, proves the optimum that every
    formulation variant measured so far agreed on (each solved to 1e-6)."""
    reference = 1.82680
    plan = miqp.cross("flat", knots=6, gap=1e-4, **SOLVE)
    assert plan.solver["gap"] <= 1e-4 + 1e-9
    assert plan.solver["cost"] == pytest.approx(reference, rel=2e-4)
    check_plan_constraints(plan)


def test_animation_marks_feet_out_of_their_legs_reach(gap_plan, tmp_path):
    from footfall.plan import FootTrajectory
    from footfall.viz.animation import (
        REACH_TOLERANCE,
        _reach_frames,
        reach_errors,
        replay,
        save_animation,
    )

    # the viewer's own forward kinematics agree with the planner's reach error
    err = reach_errors(gap_plan)
    assert np.allclose(err, gap_plan.extra["reach_error"], atol=1e-6)
    # move the front foot's plan 3 cm up at knot 3: now it is off its leg there
    feet = []
    for f in gap_plan.feet:
        pos = f.position.copy()
        if f.name == "front":
            pos[3, 2] += 0.03
        feet.append(
            FootTrajectory(f.name, f.frame, f.point, f.in_stance.copy(), pos, f.force.copy())
        )
    moved = dataclasses.replace(gap_plan, feet=feet)
    err2 = reach_errors(moved)
    assert err2[3, 0] > 0.02 and np.allclose(np.delete(err2, 3, axis=0), np.delete(err, 3, axis=0))
    # the red marks are on exactly in the frames nearest to a knot out of reach,
    # at the planned foot
    ts, *_ = replay(moved)
    targets, flagged = _reach_frames(moved, ts, err2)
    nearest = np.abs(ts[:, None] - (moved.t - moved.t[0])[None, :]).argmin(axis=1)
    for i, f in enumerate(moved.feet):
        assert np.array_equal(flagged[f.name], err2[nearest, i] > REACH_TOLERANCE)
    k = int(np.argmin(np.abs(ts - (moved.t[3] - moved.t[0]))))
    assert flagged["front"][k]
    assert np.allclose(targets["front"][k], moved.feet[0].position[3], atol=0.03)
    # and the page says so: which foot, when
    html = save_animation(moved, tmp_path / "animation.html").read_text()
    caption = html[html.index('id="footfall-caption"') :]
    assert "Out of the leg's reach" in caption
    front = caption.split("front foot at t = ")[1].split("(")[0]  # "0.24-0.95 s, 1.43 s"
    spans = [
        (float(a), float(b or a)) for a, b in re.findall(r"(\d+\.\d+)(?:-(\d+\.\d+))? s", front)
    ]
    t3 = moved.t[3] - moved.t[0]
    assert spans and any(a - 0.005 <= t3 <= b + 0.005 for a, b in spans)


@pytest.mark.parametrize(
    ("lo", "hi", "weight"),
    [(0.0, 1.0, 0.001), (-1.0, 1.0, 0.02), (-0.3, 0.68, 0.1), (0.0, 2.0, 1.0)],
)
def test_tangent_cuts_under_estimate_the_square_within_their_tolerance(lo, hi, weight):
    from footfall.miqp.solvers import tangent_count, tangent_points

    tol = 3e-4
    count = tangent_count(lo, hi, weight, 1000, tol)
    assert count >= 3
    a = tangent_points(lo, hi, count)
    e = np.linspace(lo, hi, 2001)
    cut = np.max(weight * (2 * a[None, :] * e[:, None] - a[None, :] ** 2), axis=1)
    err = weight * e**2 - cut
    assert np.all(err >= -1e-12)  # valid: every tangent is below the square
    near = np.abs(e) <= 0.25 * max(abs(lo), abs(hi))
    assert err[near].max() <= 1.5 * tol and err.max() <= 6 * tol
    # a tiny term gets the fewest cuts, a large one the most allowed
    assert tangent_count(lo, hi, 1e-9, 9, tol) == 3 and tangent_count(lo, hi, 1e3, 9, tol) == 9


@pytest.mark.parametrize(
    "wait, message",
    [(lambda timeout: -6, "exit code -6"), (None, "had not returned after 105 s")],
)
def test_a_crashed_or_hung_scip_process_is_a_clear_solve_failure(monkeypatch, wait, message):
    """SCIP runs in a child process: its death (here SIGABRT, -6) or a hang
    past the time limit's margin is a SolveFailedError saying so, not a hang
    or a traceback of the caller."""
    from footfall.miqp import solvers

    class FakeProcess:
        def __init__(self, cmd):
            self.killed = False

        def wait(self, timeout=None):
            if self.killed:
                return -9
            if wait is None:
                raise subprocess.TimeoutExpired("scip", timeout)
            return wait(timeout)

        def kill(self):
            self.killed = True

    monkeypatch.setattr(subprocess, "Popen", FakeProcess)
    with pytest.raises(SolveFailedError, match=message):
        solvers._run_isolated(None, {"time_limit": 30.0})


# ------------------------------------------------------- every task field
CUSTOM = {
    "start": 0.1,
    "goal": 0.45,
    "duration": 1.5,
    "friction": 0.6,
    "clearance": 0.02,
    "foot_margin": 0.02,
    "max_force": 3.0,
    "max_pitch": 0.2,
    "max_pitch_rate": 2.0,
    "max_leg_angle": 0.8,
    "swing_speed": 1.2,
    "max_speed": 0.8,
    "max_vertical_speed": 0.4,
    "tangents": 9,
    "max_switches": 2,
    "min_stance_knots": 2,
}


def test_every_physical_setting_reaches_the_plan():
    """A crossing with every limit moved off its default: the plan records
    them and obeys each (recomputed from the plan alone)."""
    plan = miqp.cross("flat", knots=6, gap=0.05, **SOLVE, **CUSTOM)
    s = plan.gait["settings"]
    for key, value in CUSTOM.items():
        assert s[key] == value, key
    assert plan.friction == 0.6 and plan.clearance == 0.02
    assert plan.duration == pytest.approx(1.5)
    check_plan_constraints(plan)


def test_a_backward_crossing_walks_backwards():
    plan = miqp.cross("flat", knots=6, start=0.0, goal=-0.3, forward_only=False, gap=0.05, **SOLVE)
    check_plan_constraints(plan)
    assert plan.com[-1, 0] == pytest.approx(-0.3, abs=TOL)
    assert all(f.position[-1, 0] < f.position[0, 0] for f in plan.feet)
    with pytest.raises(ParameterError, match="forward_only=False"):
        miqp.build_crossing("flat", start=0.0, goal=-0.3)


def test_step_costs_are_charged_per_lift_off_and_per_swing_knot():
    weights = {"switches": 0.1, "support": 0.05}
    plan = miqp.cross("flat", knots=6, weights=weights, gap=0.01, **SOLVE)
    stance = np.array([f.in_stance for f in plan.feet])
    lifts = int(np.sum(stance[:, :-1] & ~stance[:, 1:]))
    swings = int(np.sum(~stance))
    assert lifts >= 2 and swings >= lifts
    linear = plan.solver["cost_terms"]["linear"]
    assert linear == pytest.approx(0.1 * lifts + 0.05 * swings, abs=1e-5)
    with pytest.raises(ParameterError, match="unknown cost weight"):
        miqp.build_crossing("flat", weights={"effrot": 1.0})


def test_each_cost_weight_weighs_its_own_term(flat_plan):
    """CostWeights: the acceleration, swing, pitch and angular-momentum terms
    are what their comments say, recomputed from the plan alone; each weight
    (the leg's too) scales only its own family of cost terms, and 0 drops it."""
    w, plan = miqp.CostWeights(), flat_plan
    terms, s = plan.solver["cost_terms"], plan.gait["settings"]
    h, g = plan.duration / (plan.knots - 1), 9.81
    v = plan.com_velocity[:, [0, 2]]
    feet = np.array([f.position[:, [0, 2]] for f in plan.feet])
    inertia = miqp.build_crossing("flat", knots=plan.knots).geometry.model.inertia
    recomputed = {
        "acceleration": np.sum((np.diff(v, axis=0) / (g * h)) ** 2),
        "swing": np.sum((np.diff(feet, axis=1) / (s["swing_speed"] * h)) ** 2),
        "pitch": np.sum((plan.position("base_qz") / s["max_pitch"]) ** 2),
        "angular_momentum": np.sum(
            (plan.angular_momentum[:, 1] / (inertia * s["max_pitch_rate"])) ** 2
        ),
    }
    for name, value in recomputed.items():
        assert value > 0 and terms[f"cost.{name}"] == pytest.approx(getattr(w, name) * value)

    def weights(cr) -> dict[str, list[float]]:
        out: dict[str, list[float]] = {}
        for _, weight, family in cr.prog.squares:
            out.setdefault(family, []).append(weight)
        return out

    base = weights(miqp.build_crossing("flat", knots=6))
    for name in ("acceleration", "swing", "leg", "pitch", "angular_momentum"):
        family = f"cost.{name}"
        doubled = weights(
            miqp.build_crossing("flat", knots=6, weights={name: 2 * getattr(w, name)})
        )
        assert doubled[family] == pytest.approx([2 * x for x in base[family]]), name
        assert {k: v for k, v in doubled.items() if k != family} == {
            k: v for k, v in base.items() if k != family
        }, name
        off = weights(miqp.build_crossing("flat", knots=6, weights={name: 0.0}))
        assert family not in off and set(off) == set(base) - {family}, name


def test_speed_sets_the_duration_and_cannot_contradict_it():
    cr = miqp.build_crossing("flat", start=0.0, goal=0.4, speed=0.4, knots=9)
    assert cr.task.total_time == pytest.approx(1.0) and cr.h == pytest.approx(0.125)
    default = miqp.build_crossing("flat", start=0.0, goal=0.6, knots=9)
    assert default.task.total_time == pytest.approx(0.6 / 0.3)
    with pytest.raises(ParameterError, match="not both"):
        miqp.build_crossing("flat", duration=1.0, speed=0.4)


def test_more_reach_tangents_hug_the_arc_closer():
    few = miqp.build_crossing("flat", knots=6, tangents=3)
    many = miqp.build_crossing("flat", knots=6, tangents=15)
    for foot in many.feet:
        assert many.reach[foot].outer_error < few.reach[foot].outer_error / 10
    assert len(many.rows("reach")) - len(few.rows("reach")) == 12 * 2 * 6


def test_a_terrain_of_more_segments_than_can_be_meant_is_refused_before_building():
    stones = Terrain(
        "comb", tuple(Region(0.01 * k, 0.01 * k + 0.008, 0.0) for k in range(-60, 200))
    )
    with pytest.raises(ParameterError, match="at most 100"):
        miqp.build_crossing(stones, start=0.0, goal=0.4)


def test_an_unknown_robot_is_refused_with_the_known_ones():
    with pytest.raises(UnknownNameError, match="planar_littledog"):
        miqp.build_crossing("flat", robot="spot")


@pytest.mark.parametrize(
    ("setting", "value"),
    [
        ("knots", 3),
        ("knots", 100000),
        ("knots", 12.0),
        ("knots", True),
        ("partitions", 0),
        ("partitions", 10**6),
        ("duration", 0.0),
        ("duration", 1e6),
        ("duration", math.nan),
        ("speed", -0.3),
        ("speed", "fast"),
        ("start", math.inf),
        ("goal", "far"),
        ("friction", 0.0),
        ("friction", math.nan),
        ("clearance", -0.01),
        ("foot_margin", 1.0),
        ("max_force", 0.0),
        ("max_pitch", -0.1),
        ("max_pitch_rate", math.inf),
        ("max_leg_angle", 1.6),
        ("swing_speed", 0.0),
        ("max_speed", -1.0),
        ("max_vertical_speed", 1e9),
        ("max_foot_spread", -0.1),
        ("min_com_above_feet", 0.2),
        ("flight", "yes"),
        ("forward_only", 1),
        ("max_switches", 0),
        ("min_swing_knots", 0),
        ("min_stance_knots", 100),
        ("handover_knots", -1),
        ("tangents", 1),
        ("weights", {"effort": -1.0}),
        ("weights", [1.0]),
    ],
)
def test_settings_that_cannot_be_meant_are_refused_before_building(setting, value):
    with pytest.raises(ParameterError, match=setting.split("_")[0].rstrip("s")):
        miqp.build_crossing("flat", **{setting: value})


@pytest.mark.parametrize(
    ("limits", "words"),
    [
        ({"time_limit": 0.0}, "time limit"),
        ({"time_limit": math.nan}, "time limit"),
        ({"time_limit": 1e7}, "time limit"),
        ({"node_limit": 0}, "node limit"),
        ({"node_limit": 2.5}, "node limit"),
        ({"gap": 1.0}, "gap"),
        ({"gap": -0.01}, "gap"),
        ({"params": {"limits/nodes": 5}}, "node_limit as its own argument"),
        ({"params": {"limits/time": 5}}, "time_limit as its own argument"),
    ],
)
def test_solve_limits_that_cannot_be_meant_are_refused(limits, words):
    cr = miqp.build_crossing("flat", knots=6)
    with pytest.raises(ParameterError, match=words):
        miqp.solve_crossing(cr, **limits)


def test_a_node_limit_alone_stops_the_solve_and_repeats_exactly():
    from footfall.miqp.solvers import DEFAULT_TIME_LIMIT, resolve_limits

    assert resolve_limits(None, None, 0.05) == (DEFAULT_TIME_LIMIT, None)
    assert resolve_limits(None, 10, 0.05) == (None, 10)
    assert resolve_limits(30.0, 10, 0.05) == (30.0, 10)
    cr = miqp.build_crossing("flat", knots=5, min_swing_knots=1)
    a = miqp.solve_crossing(cr, node_limit=3, gap=0.0)
    b = miqp.solve_crossing(cr, node_limit=3, gap=0.0)
    assert a.solver["status"] == "nodelimit" and a.solver["nodes"] == 3
    assert a.solver["time_limit"] is None and a.solver["node_limit"] == 3
    assert a.solver["cost"] == b.solver["cost"] and a.gait["schedule"] == b.gait["schedule"]


def test_a_robot_with_knees_crosses_with_exact_reach():
    """A leg with a knee reaches an area: the MIQP keeps each foot in a box
    inside it at every allowed pitch, so every foothold has an exact pose
    (the reach error is the pitch linearisation's, below 2 mm), with each
    knee bent the way it bends standing."""
    plan = miqp.cross("flat", robot="sagittal_littledog", knots=8, node_limit=20)
    assert plan.robot == "sagittal_littledog" and plan.succeeded
    assert plan.extra["reach_error_max"] < 2e-3
    names = plan.position_names
    assert (plan.q[:, names.index("front_knee_q")] > 0).all()
    assert (plan.q[:, names.index("back_knee_q")] < 0).all()
    assert all(f.rolling and f.radius > 0 for f in plan.feet)
    stance = np.array([f.in_stance for f in plan.feet])
    assert not stance.all(), "the crossing never lifts a foot"


def test_the_greedy_start_crosses_every_terrain_on_the_knee_robot():
    """SCIP starts from the greedy walks over the COM profiles, each improved
    by local search (heuristics.warm_start). On the knee robot the greedy walk
    used to get stuck one knot before the goal on stepping_stones and gaps (a
    back foot 6 mm out of reach, too late to lift); a foot now lifts at the
    last knot a swing can start from if it cannot stay. With its 0.7 m/s swings the smooth-step COM
    outruns the feet on the gap; the constant-speed one crosses."""
    from footfall.miqp.heuristics import PROFILES, greedy_schedule
    from footfall.terrain import TERRAINS

    for name in TERRAINS:
        cr = miqp.build_crossing(name, robot="sagittal_littledog")
        walks = [greedy_schedule(cr, profile=p) for p in PROFILES]
        assert any(w is not None for w in walks), name
        region, _ = next(w for w in walks if w is not None)
        for f in cr.feet:
            assert region[f][-1] >= 0 and region[f][-2] >= 0, (name, f)
            assert (region[f] < 0).any(), (name, f)  # it walks


def test_a_knee_legs_box_lies_inside_its_workspace_at_every_pitch():
    """workspace_box on a leg of two 0.1 m links, knee bent one way (its
    limits as Robot.bend_limits gives them): the box holds the standing foot,
    and every point of it is reached exactly (by the leg's own IK) at pitch 0
    and at +-max_pitch."""
    from footfall.miqp.centroidal import Leg
    from footfall.miqp.reach import workspace_box

    leg = Leg(
        joints=("hip", "knee"),
        lower=(-1.5, 0.0),
        upper=(1.5, 2.5),
        nominal=(-0.6, 1.2),
        origins=((0.0, 0.0), (0.0, -0.1)),
        signs=(1.0, 1.0),
        tip=(0.0, -0.2),
        radius=0.0,
        rolling=False,
    )
    box = workspace_box(leg.workspace(), leg.contact(leg.nominal), 0.2)
    assert box.contains(leg.contact(leg.nominal)) and box.outer_error == 0.0
    (x0, z0), (x1, z1) = box.vertices[0], box.vertices[2]
    assert x1 - x0 > 0.05 and z1 - z0 > 0.03  # a box, not a point
    for x in np.linspace(x0, x1, 7):
        for z in np.linspace(z0, z1, 7):
            for pitch in (-0.2, 0.0, 0.2):
                a = leg.angles_for((x, z), pitch)
                assert np.linalg.norm(leg.contact(a, pitch) - (x, z)) < 1e-9, (x, z, pitch)
                assert a[1] >= 0  # the knee bent as when standing


# ------------------------------------------------------------ warm start
def _schedule_of(plan: Plan, cr) -> np.ndarray:
    """A plan's schedule: per foot and knot the contact region under the
    stance foot, -1 in swing."""
    rows = []
    for f in plan.feet:
        row = []
        for n in range(plan.knots):
            x = f.position[n, 0]
            inside = [j for j, r in enumerate(cr.contact) if r.x_min - 1e-6 <= x <= r.x_max + 1e-6]
            row.append(inside[0] if f.in_stance[n] else -1)
        rows.append(row)
    return np.array(rows)


def test_a_schedules_qp_is_the_programs_crossing_with_that_schedule():
    """ScheduleQP with the schedule of SCIP's plan gives SCIP's cost (the
    same program, every binary fixed), at a point that breaks no row."""
    from footfall.miqp.schedule_qp import ScheduleQP

    cr = miqp.build_crossing("gap", knots=8, min_swing_knots=1)
    plan = miqp.solve_crossing(cr, node_limit=NODES, gap=1e-4)
    done = ScheduleQP(cr).solve(_schedule_of(plan, cr))
    assert done is not None and done.exact
    assert done.cost == pytest.approx(plan.solver["primal_bound"], rel=1e-4)
    assert max(cr.prog.violations(done.x).values()) <= TOL


def test_a_schedule_that_breaks_a_timing_row_is_refused_without_a_solve():
    from footfall.miqp.schedule_qp import ScheduleQP

    cr = miqp.build_crossing("flat", knots=10, min_swing_knots=2, goal=0.1)
    qp = ScheduleQP(cr)
    schedule = np.zeros((2, 10), dtype=int)
    schedule[0, 4] = -1  # a one-knot swing
    assert qp.solve(schedule) is None
    assert qp.evaluations == 0
    schedule[0, 5] = -1  # two knots: allowed, and the back foot steps too
    schedule[1, 6:8] = -1
    first = qp.solve(schedule)
    assert first is not None and qp.evaluations == 1
    # asked again (another local search meets it): remembered, not solved again
    assert qp.solve(schedule.copy()) is first
    assert qp.evaluations == 1 and qp.priced == 2


@pytest.mark.parametrize(
    "name, settings, bound, best",
    # SCIP's dual bound and best plan of lab/notebook.md's node-limit table
    # (gap and gap with the COM bound proven optimal, flat to 0.6%)
    [
        ("flat", {}, 2.420554, 2.435108),
        ("gap", {}, 2.507290, 2.507312),
        ("gap", {"min_com_above_feet": 0.07}, 2.551778, 2.551798),
    ],
)
def test_the_local_search_lands_near_the_optimum_on_small_crossings(name, settings, bound, best):
    """At 8 knots the greedy walk costs 18-23% more than SCIP's best plan;
    the local search brings its schedule within 0.5% of it, at a feasible
    point that no plan can beat by more than SCIP's gap."""
    from footfall.miqp.heuristics import MAX_EVALUATIONS, PROFILES, warm_start

    cr = miqp.build_crossing(name, knots=8, min_swing_knots=1, **settings)
    start = warm_start(cr)
    assert start.exact and start.cost < start.greedy_cost
    assert bound - 1e-6 <= start.cost <= 1.005 * best
    # each profile's greedy walk, its local search and the final exact solve
    assert start.evaluations <= len(PROFILES) * (MAX_EVALUATIONS + 2) + 1
    schedule = start.schedule
    assert np.all(schedule[:, -2:] >= 0) and np.all((schedule >= 0).any(axis=0))


def test_the_solve_reports_its_warm_start_and_first_plan():
    plan = miqp.cross("gap", knots=8, **SOLVE)
    s = plan.solver
    w = s["warm_start"]
    assert w["exact"] and w["cost"] <= w["greedy_cost"]
    assert s["primal_bound"] <= w["cost"] + 1e-6  # the search starts from it
    assert 0 < s["first_solution_time"] <= w["seconds"]
    assert s["solve_time"] >= s["search_time"] + w["seconds"] - 1e-9


def test_a_robots_miqp_options_are_its_crossing_defaults():
    from footfall.robot import get_robot

    knee = get_robot("sagittal_littledog")
    assert knee.miqp_options  # the knee robot ships one
    for key, value in knee.miqp_options.items():
        assert getattr(miqp.make_task("gap", robot=knee.name), key) == value
    assert miqp.make_task("gap", robot=knee.name, swing_speed=0.9).swing_speed == 0.9
    assert miqp.make_task("gap").swing_speed == miqp.CrossingTask.swing_speed
