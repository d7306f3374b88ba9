"""The independent physics checker (footfall.checks).

Every fixture plan here is built to be *exactly* consistent with the plan-file
contract (backward Euler, forces over intervals, Drake's COM and angular
momentum), without any footfall optimizer code. Foot positions come from a
hand-written side-view forward kinematics, so the checker's Drake FK is
compared with an independent derivation. Then one thing at a time is broken and
the test asserts that exactly the checks that must notice it fail, at the right
knot: a checker that cannot fail is a defect.
"""

from __future__ import annotations

import ast
import copy
import json
import math
from functools import lru_cache
from pathlib import Path

import numpy as np
import pytest

import footfall
from footfall.checks import DEFAULT_TOLERANCES, check_plan
from footfall.errors import ParameterError, PlanFileError
from footfall.plan import FLAT_TERRAIN, FootTrajectory, Plan
from footfall.terrain import Region, Terrain

ROBOT = footfall.get_robot("planar_littledog")
G = np.array([0.0, 0.0, -9.81])
HIP_X = 0.101  # [m] hips at body x = +-0.101
LEG = 0.1  # [m] hip axis to foot contact point
ALL_CHECKS = {
    "names",
    "time",
    "mass",
    "gravity",
    "foot_points",
    "foot_kinematics",
    "stance_on_ground",
    "no_slip",
    "swing_clearance",
    "friction_cone",
    "com",
    "angular_momentum",
    "position_integration",
    "com_integration",
    "linear_momentum",
    "angular_momentum_balance",
    "com_velocity_kinematic",
    "liftoff_impulse",
    "periodicity",
    "joint_limits",
    "joint_torques",
    "base_wrench",
    "body_clearance",
    "leg_clearance",
    "legs_apart",
}


# ---------------------------------------------------------------- fixtures
@lru_cache(maxsize=1)
def _plant():
    plant = ROBOT.make_plant()
    return plant, plant.CreateDefaultContext()


def _rot(a: float, x: float, z: float) -> tuple[float, float]:
    """Counter-clockwise rotation by a [rad] in the side view (x right, z up)."""
    return x * math.cos(a) - z * math.sin(a), x * math.sin(a) + z * math.cos(a)


def foot_position(q: np.ndarray, front: bool, leg: float = LEG) -> np.ndarray:
    """Side-view forward kinematics written from the URDF conventions, not Drake."""
    x, z, pitch, hip_f, hip_b = q
    hx, hz = _rot(pitch, HIP_X if front else -HIP_X, 0.0)
    lx, lz = _rot(pitch + (hip_f if front else hip_b), 0.0, -leg)
    return np.array([x + hx + lx, 0.0, z + hz + lz])


def build_plan(
    q,
    h,
    stance,
    *,
    periodic=False,
    v0=None,
    cv0=None,
    terrain=None,
    friction=1.0,
    clearance=0.01,
    leg=LEG,
) -> Plan:
    """An exactly consistent plan from a position trajectory q [N, 5] and step h [s].

    v and com_velocity by backward Euler (knot 0 from `v0`/`cv0`, from knot N-1 if
    periodic, else a copy of knot 1); COM and angular momentum from Drake; the
    stance forces solve the linear and angular momentum balance exactly
    (least norm over the feet in stance). `stance` maps foot name -> [N] bool.
    """
    plant, ctx = _plant()
    q = np.asarray(q, dtype=float)
    n = len(q)
    v = np.zeros_like(q)
    v[1:] = np.diff(q, axis=0) / h
    v[0] = v[-1] if periodic else (v[1] if v0 is None else v0)
    com = np.zeros((n, 3))
    for k in range(n):
        plant.SetPositions(ctx, q[k])
        com[k] = plant.CalcCenterOfMassPositionInWorld(ctx)
    cv = np.zeros((n, 3))
    cv[1:] = np.diff(com, axis=0) / h
    cv[0] = cv[-1] if periodic else (cv[1] if cv0 is None else cv0)
    H = np.zeros((n, 3))
    for k in range(n):
        plant.SetPositions(ctx, q[k])
        plant.SetVelocities(ctx, v[k])
        H[k] = plant.CalcSpatialMomentumInWorldAboutPoint(ctx, com[k]).rotational()
    m = ROBOT.mass
    pos = {
        name: np.array([foot_position(qk, name == "front", leg) for qk in q])
        for name in ("front", "back")
    }
    force = {name: np.zeros((n - 1, 3)) for name in pos}
    for k in range(n - 1):
        feet = [f for f in ("front", "back") if stance[f][k]]
        if not feet:
            continue
        # unknowns (Fx, Fz) per foot; rows: x force, z force, y torque
        A = np.zeros((3, 2 * len(feet)))
        for i, f in enumerate(feet):
            r = pos[f][k] - com[k]
            A[:, 2 * i] = [1.0, 0.0, r[2]]  # (r x F)_y = r_z F_x - r_x F_z
            A[:, 2 * i + 1] = [0.0, 1.0, -r[0]]
        dp = m * (cv[k + 1] - cv[k]) / h - m * G
        b = np.array([dp[0], dp[2], (H[k + 1, 1] - H[k, 1]) / h])
        sol = np.linalg.lstsq(A, b, rcond=None)[0]
        assert np.allclose(A @ sol, b, atol=1e-9), "fixture motion cannot be balanced"
        for i, f in enumerate(feet):
            force[f][k] = [sol[2 * i], 0.0, sol[2 * i + 1]]
    feet = [
        FootTrajectory(
            name=f,
            frame=f"{f}_leg",
            point=np.array([0.0, 0.0, -leg]),
            in_stance=np.asarray(stance[f], dtype=bool),
            position=pos[f],
            force=force[f],
        )
        for f in ("front", "back")
    ]
    return Plan(
        robot=ROBOT.name,
        urdf=ROBOT.urdf,
        position_names=ROBOT.position_names,
        velocity_names=ROBOT.velocity_names,
        t=h * np.arange(n),
        q=q,
        v=v,
        feet=feet,
        com=com,
        com_velocity=cv,
        angular_momentum=H,
        mass=m,
        gravity=G.copy(),
        friction=friction,
        clearance=clearance,
        periodic=periodic,
        terrain=copy.deepcopy(terrain or FLAT_TERRAIN),
    )


def both_stance(n):
    return {"front": np.ones(n, bool), "back": np.ones(n, bool)}


def standing(n=11, h=0.05, **kw) -> Plan:
    """Standing still at the nominal pose, both feet down, m g / 2 on each."""
    return build_plan(np.tile(ROBOT.nominal_q(), (n, 1)), h, both_stance(n), **kw)


def rocking_q(n=21, amplitude=0.2, drift=0.0):
    """Both feet fixed at x = +-0.101, both hips at theta: the body swings on
    its parallel legs (x = -0.1 sin theta, z = 0.1 cos theta, no pitch)."""
    th = amplitude * np.sin(2 * np.pi * np.arange(n) / (n - 1)) + drift * np.arange(n) / (n - 1)
    th[-1] = th[0] + drift
    return np.stack([-LEG * np.sin(th), LEG * np.cos(th), 0 * th, th, th], axis=1)


def rocking(n=21, h=0.05) -> Plan:
    """A periodic plan with motion: one rocking cycle, feet in stance throughout."""
    return build_plan(rocking_q(n), h, both_stance(n), periodic=True)


def flight(n=11, h=0.03, omega=1.0, hips=(0.1, -0.1), leg=LEG) -> Plan:
    """Ballistic flight of the rigid robot spinning at omega [rad/s]: COM on a
    backward-Euler parabola, constant angular momentum, no contact forces."""
    plant, ctx = _plant()
    q_ref = np.array([0.0, 0.0, 0.0, *hips])
    plant.SetPositions(ctx, q_ref)
    c_b = plant.CalcCenterOfMassPositionInWorld(ctx)[[0, 2]]  # COM in the body frame (x, z)
    com = np.zeros((n, 2))
    cv = np.zeros((n, 2))
    com[0], cv[0] = (0.0, 0.4), (0.5, 1.2)
    for k in range(n - 1):
        cv[k + 1] = cv[k] + h * G[[0, 2]]
        com[k + 1] = com[k] + h * cv[k + 1]
    pitch = 0.05 + omega * h * np.arange(n)
    q = np.zeros((n, 5))
    for k in range(n):
        q[k, :2] = com[k] - np.array(_rot(pitch[k], *c_b))
        q[k, 2:] = pitch[k], *hips
    rx, rz = _rot(pitch[0], *c_b)
    v0 = np.array([cv[0, 0] + omega * rz, cv[0, 1] - omega * rx, omega, 0.0, 0.0])
    swing = {"front": np.zeros(n, bool), "back": np.zeros(n, bool)}
    plan = build_plan(q, h, swing, v0=v0, cv0=np.array([cv[0, 0], 0.0, cv[0, 1]]), leg=leg)
    assert np.allclose(plan.angular_momentum, plan.angular_momentum[0], atol=1e-12)
    return plan


def failed(report) -> set[str]:
    return {c.name for c in report.failed()}


# ------------------------------------------------------- consistent plans pass
@pytest.mark.parametrize("make", [standing, rocking, flight])
def test_consistent_plans_pass_every_check(make):
    plan = make()
    report = check_plan(plan)
    assert report.ok, report.table()
    assert {c.name for c in report.checks} == ALL_CHECKS
    assert report.max_violation < 1e-9
    assert report.worst_ratio < 1e-3
    assert not report.warnings()


def test_fixture_physics_is_what_it_claims():
    stand = standing()
    for foot in stand.feet:  # m g / 2 on each foot, no horizontal force
        assert np.allclose(foot.force[:, 2], ROBOT.mass * 9.81 / 2)
        assert np.allclose(foot.force[:, 0], 0.0, atol=1e-12)
        assert np.allclose(foot.position[:, 2], 0.0, atol=1e-15)
    rock = rocking()
    assert np.ptp(rock.q[:, 3]) > 0.3 and np.ptp(rock.angular_momentum[:, 1]) > 1e-3
    for foot in rock.feet:
        assert np.ptp(foot.position, axis=0).max() < 1e-15


def test_skips_and_flight_knots():
    assert check_plan(standing())["periodicity"].skipped
    assert check_plan(standing())["swing_clearance"].skipped
    assert check_plan(standing()).flight_knots == []
    fl = check_plan(flight())
    assert fl["stance_on_ground"].skipped and fl["no_slip"].skipped
    assert fl.flight_knots == list(range(11))
    assert not check_plan(rocking())["periodicity"].skipped


# ------------------------------------------------------------ perturbations
def _assert_fails(plan, expected: set[str], primary: str, knot: int | None, **tol):
    report = check_plan(plan, **tol)
    assert failed(report) == expected, report.table()
    assert not report.ok
    check = report[primary]
    assert check.value > check.tol
    if knot is not None:
        assert check.knot == knot, check
        assert f" {knot}" in check.detail, check.detail
    return report


K = 4  # the knot we break


def test_stored_stance_foot_lifted_1mm():
    plan = standing()
    plan.feet[0].position[K, 2] += 1e-3
    r = _assert_fails(
        plan, {"foot_kinematics", "stance_on_ground", "no_slip"}, "stance_on_ground", K
    )
    assert r["stance_on_ground"].value == pytest.approx(1e-3)
    assert r["foot_kinematics"].knot == K and r["no_slip"].knot == K


def test_body_raised_1mm_lifts_both_stance_feet():
    q = np.tile(ROBOT.nominal_q(), (11, 1))
    q[K, 1] += 1e-3  # consistent motion: velocities, COM, forces all follow
    plan = build_plan(q, 0.05, both_stance(11))
    r = _assert_fails(plan, {"stance_on_ground", "no_slip"}, "stance_on_ground", K)
    assert "z = 0.001" in r["stance_on_ground"].detail


def test_stance_over_a_gap():
    gap = {
        "name": "gap",
        "regions": [
            {"x_min": -1, "x_max": 0.05, "height": 0.0},
            {"x_min": 0.15, "x_max": 1, "height": 0.0},
        ],
    }
    r = _assert_fails(standing(terrain=gap), {"stance_on_ground"}, "stance_on_ground", 0)
    assert "gap" in r["stance_on_ground"].detail
    assert r["stance_on_ground"].value == pytest.approx(0.049)


def test_slipping_foot():
    q = np.tile(ROBOT.nominal_q(), (11, 1))
    q[K:, 0] += 2e-3  # the whole robot slides 2 mm forward at knot K, feet included
    _assert_fails(build_plan(q, 0.05, both_stance(11)), {"no_slip"}, "no_slip", K)


def test_force_outside_friction_cone():
    plan = standing()
    # an internal horizontal push between the feet: momentum balance unchanged
    plan.feet[0].force[K, 0] += 20.0
    plan.feet[1].force[K, 0] -= 20.0
    r = _assert_fails(plan, {"friction_cone"}, "friction_cone", K)
    assert r["friction_cone"].value == pytest.approx(20.0 - ROBOT.mass * 9.81 / 2)


def test_negative_normal_force():
    plan = standing()
    plan.feet[0].force[K] = [0.0, 0.0, -1.0]  # pulling on the ground
    r = check_plan(plan)
    assert "friction_cone" in failed(r) and r["friction_cone"].knot == K
    assert r["friction_cone"].value == pytest.approx(1.0)


def test_force_on_a_swing_foot():
    plan = flight()
    # equal and opposite forces along the line between the feet: no net force, no torque
    u = plan.feet[0].position[K] - plan.feet[1].position[K]
    u /= np.linalg.norm(u)
    plan.feet[0].force[K] += 1.0 * u
    plan.feet[1].force[K] -= 1.0 * u
    r = _assert_fails(plan, {"friction_cone"}, "friction_cone", K)
    assert "not in stance" in r["friction_cone"].detail


def test_wrong_com():
    plan = standing()
    plan.com[K, 2] += 1e-3
    r = _assert_fails(plan, {"com", "com_integration"}, "com", K)
    assert r["com_integration"].knot in (K - 1, K)


def test_wrong_angular_momentum():
    plan = rocking()
    plan.angular_momentum[7, 1] += 1e-3
    _assert_fails(plan, {"angular_momentum", "angular_momentum_balance"}, "angular_momentum", 7)


def test_wrong_torque_breaks_angular_momentum_balance_only():
    plan = rocking()
    # shift vertical force from the back to the front foot: net force unchanged,
    # torque about the COM changes by 2 * 0.101 m * 1 N
    plan.feet[0].force[7, 2] += 1.0
    plan.feet[1].force[7, 2] -= 1.0
    r = _assert_fails(plan, {"angular_momentum_balance"}, "angular_momentum_balance", 7)
    assert r["angular_momentum_balance"].value == pytest.approx(0.05 * 2 * HIP_X, rel=1e-6)


def test_unbalanced_net_force():
    plan = rocking()
    plan.feet[0].force[7, 2] += 0.5
    plan.feet[1].force[7, 2] += 0.5  # equal on both feet: no torque change about x = 0
    r = check_plan(plan)
    assert "linear_momentum" in failed(r) and r["linear_momentum"].knot == 7
    assert r["linear_momentum"].value == pytest.approx(0.05 * 1.0, rel=1e-6)


def test_velocity_not_integrated():
    plan = rocking()
    plan.v[7, 0] += 0.01  # base_vx: a uniform translation does not change H about the COM
    _assert_fails(plan, {"position_integration"}, "position_integration", 6)


def test_com_velocity_not_integrated():
    plan = rocking()
    plan.com_velocity[7:, 0] += 0.01  # every later knot: linear momentum still balances
    plan.com_velocity[0, 0] += 0.01  # and the cycle still closes
    _assert_fails(plan, {"com_integration", "linear_momentum"}, "com_integration", None)


def test_com_velocity_kinematic_is_informational():
    plan = rocking()
    r = check_plan(plan, com_velocity_kinematic_tol=1e-9)
    check = r["com_velocity_kinematic"]
    assert check.informational and not check.ok
    assert r.ok and check not in r.failed() and check in r.warnings()
    assert 1e-6 < check.value < DEFAULT_TOLERANCES["com_velocity_kinematic_tol"]
    assert "WARN" in r.table()


def test_periodicity_break():
    plan = build_plan(rocking_q(drift=0.01), 0.05, both_stance(21))
    plan.periodic = True
    r = _assert_fails(plan, {"periodicity"}, "periodicity", 20)
    assert "front_hip_q" in r["periodicity"].detail


def test_periodicity_stance_mismatch():
    plan = rocking()
    plan.feet[0].in_stance[-1] = False
    r = _assert_fails(plan, {"periodicity", "swing_clearance"}, "periodicity", 20)
    assert "stance differs" in r["periodicity"].detail


def test_periodicity_lets_base_x_advance_by_the_com_travel():
    plan = rocking()
    plan.q[-1, 0] += 0.01
    assert "periodicity" in failed(check_plan(plan))
    plan.com[-1, 0] += 0.01  # now both the stored and Drake's COM travel 0.01 m
    assert check_plan(plan)["periodicity"].ok


def test_body_box_in_a_bump_between_the_feet():
    # corners are over flat ground; only the box's bottom edge is inside the bump
    bump = {
        "name": "bump",
        "regions": [
            {"x_min": -1, "x_max": -0.05, "height": 0.0},
            {"x_min": -0.03, "x_max": 0.03, "height": 0.09},
            {"x_min": 0.05, "x_max": 1, "height": 0.0},
        ],
    }
    r = _assert_fails(standing(terrain=bump), {"body_clearance"}, "body_clearance", 0)
    assert r["body_clearance"].value == pytest.approx(0.09 - 0.075)


def test_body_box_into_a_step_face():
    step = {
        "name": "step",
        "regions": [
            {"x_min": -1, "x_max": 0.11, "height": 0.0},
            {"x_min": 0.12, "x_max": 1, "height": 0.08},
        ],
    }
    r = _assert_fails(standing(terrain=step), {"body_clearance"}, "body_clearance", 0)
    assert r["body_clearance"].value == pytest.approx(0.08 - 0.075)


def test_mass_changed():
    plan = standing()
    plan.mass += 0.1
    _assert_fails(plan, {"mass"}, "mass", None)


def test_gravity_changed():
    plan = standing()
    plan.gravity = np.array([0.0, 0.0, -9.8])
    _assert_fails(plan, {"gravity"}, "gravity", None)


def test_time_not_starting_at_zero():
    plan = standing()
    plan.t = plan.t + 0.1
    _assert_fails(plan, {"time"}, "time", 0)


def test_non_increasing_time():
    plan = flight()
    plan.t[5] = plan.t[4]
    r = check_plan(plan)
    assert "time" in failed(r) and r["time"].knot == 4


def test_wrong_names_skip_drake_checks():
    plan = standing()
    plan.position_names = ["x", *plan.position_names[1:]]
    r = _assert_fails(plan, {"names"}, "names", None)
    assert r["com"].skipped and r["foot_kinematics"].skipped
    assert "base_x" in r["names"].detail


def test_foot_kinematics_mismatch():
    plan = flight()
    plan.feet[0].position[K, 0] += 1e-3
    _assert_fails(plan, {"foot_kinematics"}, "foot_kinematics", K)


def test_foot_point_off_the_foot_sphere():
    _assert_fails(flight(leg=0.11), {"foot_points"}, "foot_points", None)


def test_swing_clearance_and_gaps():
    plan = flight()
    plan.clearance = 0.5
    r = _assert_fails(plan, {"swing_clearance"}, "swing_clearance", None)
    assert r.flight_knots == []
    # the same plan over a wide gap: no surface, no clearance requirement
    plan.terrain = Terrain.from_dict(
        {
            "name": "chasm",
            "regions": [
                {"x_min": -10, "x_max": -1, "height": 0.0},
                {"x_min": 1, "x_max": 10, "height": 0.0},
            ],
        }
    )
    r = check_plan(plan)
    assert r.ok and r.flight_knots == list(range(11))
    assert "over a gap" in r["swing_clearance"].detail


def test_swing_foot_inside_the_ground():
    plan = flight()
    low = min(f.position[:, 2].min() for f in plan.feet)
    plan.terrain = Terrain("high", (Region(-10.0, 10.0, low + 0.005),))
    r = check_plan(plan, body_clearance_tol=1.0)
    assert "swing_clearance" in failed(r)
    assert "inside the ground" in r["swing_clearance"].detail


def test_joint_limits():
    _assert_fails(flight(hips=(1.25, 0.0)), {"joint_limits"}, "joint_limits", 0)
    plan = flight()
    plan.v[K, 3] = 16.0  # front hip [rad/s] beyond the URDF's 15
    r = check_plan(plan)
    assert "joint_limits" in failed(r) and r["joint_limits"].knot == K


def test_tolerances_are_overridable():
    plan = standing()
    plan.feet[0].position[K, 2] += 1e-3
    r = check_plan(plan, position_tol=2e-3)
    assert r.ok and r["stance_on_ground"].tol == 2e-3
    with pytest.raises(ParameterError, match="unknown tolerance"):
        check_plan(plan, positon_tol=1.0)
    with pytest.raises(ParameterError):
        check_plan(plan, force_tol=-1.0)


# ---------------------------------------------------------- report and files
def test_report_outputs():
    plan = standing()
    plan.mass += 0.1
    r = check_plan(plan)
    text = r.table()
    for name in ALL_CHECKS:
        assert name in text
    assert "FAIL" in text and "mass" in text.splitlines()[-1]
    d = json.loads(json.dumps(r.to_dict()))
    assert d["ok"] is False and d["failed"] == ["mass"]
    assert {c["name"] for c in d["checks"]} == ALL_CHECKS
    assert r.max_violation == pytest.approx(0.1)
    assert plan.max_violation() == pytest.approx(0.1)
    assert plan.check().ok is False


def test_saved_plan_checks_the_same(tmp_path: Path):
    plan = rocking()
    plan.angular_momentum[7, 1] += 1e-3
    before = check_plan(plan).to_dict()
    loaded = Plan.load(plan.save(tmp_path / "rock.json"))
    after = check_plan(loaded).to_dict()
    assert after == before
    assert after["failed"] == ["angular_momentum", "angular_momentum_balance"]


def test_bad_plans_raise_footfall_errors():
    data = standing().to_dict()
    data["terrain"] = {"name": "nothing", "regions": []}
    with pytest.raises(PlanFileError, match="terrain: needs a non-empty list 'regions'"):
        Plan.from_dict(data)
    plan = standing()
    plan.feet[0].frame = "front_paw"
    with pytest.raises(PlanFileError, match="front_leg"):
        check_plan(plan)
    plan = standing()
    plan.urdf, plan.robot = "models/nope.urdf", "robodog"
    with pytest.raises(PlanFileError, match="robodog"):
        check_plan(plan)


def test_urdf_outside_the_package_is_not_used():
    plan = standing()
    plan.urdf = "../../../../etc/passwd"  # falls back to the registry robot's URDF
    assert check_plan(plan).ok


def test_checker_is_independent_of_the_optimizers():
    import footfall.checks as checks

    tree = ast.parse(Path(checks.__file__).read_text())
    imported = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            imported |= {a.name for a in node.names}
        elif isinstance(node, ast.ImportFrom):
            imported.add(node.module or "")
    footfall_modules = {m for m in imported if m.startswith("footfall")}
    assert footfall_modules <= {"footfall.errors", "footfall.robot"}, footfall_modules


@pytest.fixture(scope="module")
def knee_walk():
    return footfall.plan("walk", robot="sagittal_littledog")


def test_leg_clearance_finds_a_shank_in_the_ground(knee_walk):
    """The knee robot's shanks are capsules: on its own flat ground the walk's
    shanks stay clear at the knots and between them; on ground raised 2 cm
    (its feet 2 cm deep too) a shank is inside it, and leg_clearance says
    which, how deep and when. A robot without capsules skips the check."""
    from footfall.terrain import Region, Terrain

    ok = knee_walk.check()["leg_clearance"]
    assert ok.ok and not ok.skipped and ok.value == 0.0
    raised = copy.deepcopy(knee_walk)
    raised.terrain = Terrain("raised", (Region(-10.0, 10.0, 0.02),))
    bad = raised.check()["leg_clearance"]
    assert not bad.ok and 1e-3 < bad.value < 0.02
    assert "lower_leg" in bad.detail and "inside the ground" in bad.detail
    assert footfall.plan("pronk").check()["leg_clearance"].skipped
