"""The optimizer's model of the robot (ADAM, CasADi) against Drake's, and the
NLP's hand-assembled derivatives against CasADi's own.

Drake is the independent implementation here: the checker and the simulation
use it, the NLP never does.
"""

import dataclasses

import numpy as np
import pytest

import footfall
from footfall.nlp import GaitProblem, NlpOptions
from footfall.nlp.model import robot_functions
from footfall.robot import ROBOTS, Foot, get_robot


def drake_state(robot, q, v):
    plant = robot.make_plant()
    ctx = plant.CreateDefaultContext()
    plant.SetPositions(ctx, q)
    plant.SetVelocities(ctx, v)
    return plant, ctx


def random_state(robot, m, rng):
    """A random q (a unit quaternion for a free body) and v."""
    lim = robot.limits()
    q = rng.uniform(np.maximum(lim["q_lower"], -1.0), np.minimum(lim["q_upper"], 1.0))
    if hasattr(m.base, "quaternion"):
        k = m.base.quaternion
        q[k] /= np.linalg.norm(q[k])
    return q, rng.uniform(-3.0, 3.0, m.nv)


@pytest.mark.parametrize("name", ["planar_littledog", "littledog"])
def test_model_matches_drake(name, rng):
    """COM, momentum about the COM, foot points, mass matrix and bias forces
    at random states agree with Drake's MultibodyPlant to rounding."""
    robot = get_robot(name)
    m = robot_functions(robot)
    for _ in range(5):
        q, v = random_state(robot, m, rng)
        plant, ctx = drake_state(robot, q, v)
        com = plant.CalcCenterOfMassPositionInWorld(ctx)
        h = plant.CalcSpatialMomentumInWorldAboutPoint(ctx, com)
        lin, ang = (np.asarray(a).ravel() for a in m.momentum(q, v))
        np.testing.assert_allclose(np.asarray(m.com(q)).ravel(), com, atol=1e-12)
        np.testing.assert_allclose(ang, h.rotational(), atol=1e-12)
        np.testing.assert_allclose(lin, h.translational(), atol=1e-12)
        for foot in robot.feet:
            p = plant.GetFrameByName(foot.frame).CalcPoseInWorld(ctx).multiply(np.array(foot.point))
            np.testing.assert_allclose(
                np.asarray(m.point(foot.frame, foot.point)(q)).ravel(), p, atol=1e-12
            )
        np.testing.assert_allclose(
            np.asarray(m.mass_matrix(q)), plant.CalcMassMatrix(ctx), atol=1e-12
        )
        bias = plant.CalcBiasTerm(ctx) - plant.CalcGravityGeneralizedForces(ctx)
        np.testing.assert_allclose(np.asarray(m.bias(q, v)).ravel(), bias, atol=1e-10)


def test_free_body_kinematics_match_drake(rng):
    """The 3D robot's q̇(q, v) is Drake's MapVelocityToQDot; its velocity rows
    (the Cayley rule on the quaternion) vanish on an exact rotation by h w to
    third order in h |w| and keep the quaternion unit; rates_between recovers v."""
    import casadi as ca

    robot = get_robot("littledog")
    m = robot_functions(robot)
    qs, vs = ca.SX.sym("q", m.nq), ca.SX.sym("v", m.nv)
    qdot = ca.Function("qdot", [qs, vs], [m.base.qdot(qs, vs)])
    hs = ca.SX.sym("h")
    q1s = ca.SX.sym("q1", m.nq)
    step = ca.Function("step", [qs, q1s, hs, vs], [m.base.step(qs, q1s, hs, vs)])
    a, b = m.base.q_start, m.base.v_start
    for _ in range(5):
        q, v = random_state(robot, m, rng)
        plant, ctx = drake_state(robot, q, v)
        np.testing.assert_allclose(
            np.asarray(qdot(q, v)).ravel(), plant.MapVelocityToQDot(ctx, v), atol=1e-12
        )
        h = 1e-2
        w = v[b : b + 3]
        angle = np.linalg.norm(w) * h
        turn = np.concatenate([[np.cos(angle / 2)], np.sin(angle / 2) * w / np.linalg.norm(w)])
        w0, u0 = turn[0], turn[1:]
        w1, u1 = q[a], q[a + 1 : a + 4]
        q1 = q + h * plant.MapVelocityToQDot(ctx, v)  # then the quaternion exactly
        q1[a] = w0 * w1 - u0 @ u1
        q1[a + 1 : a + 4] = w0 * u1 + w1 * u0 + np.cross(u0, u1)
        np.testing.assert_allclose(np.linalg.norm(q1[a : a + 4]), 1.0, atol=1e-12)
        rows = np.asarray(step(q, q1, h, v)).ravel()
        assert rows.shape == (m.nv,)
        assert np.abs(rows).max() < angle**3
        np.testing.assert_allclose(
            m.base.rates_between(q[None], (q + 1e-6 * plant.MapVelocityToQDot(ctx, v))[None], 1e-6)[
                0
            ],
            v,
            atol=1e-5,
        )


def test_mirror_reflects_the_robot(rng):
    """The 3D robot mirrored left to right (Robot.mirror): every foot lands on
    its mirror foot's reflection, momentum reflects (the angular as a
    pseudovector), the standing pose is its own mirror image; a planar robot
    has no mirror."""
    robot = get_robot("littledog")
    m = robot_functions(robot)
    Mq, Mv, pairs = robot.mirror()
    assert [robot.feet[j].name for j in pairs] == [
        "front_right",
        "front_left",
        "back_right",
        "back_left",
    ]
    np.testing.assert_allclose(Mq @ robot.nominal_q(), robot.nominal_q(), atol=1e-15)
    S = np.diag([1.0, -1.0, 1.0])
    for _ in range(3):
        q, v = random_state(robot, m, rng)
        for foot, j in zip(robot.feet, pairs):
            other = robot.feet[j]
            p = np.asarray(m.point(foot.frame, foot.point)(q)).ravel()
            p_mirror = np.asarray(m.point(other.frame, other.point)(Mq @ q)).ravel()
            np.testing.assert_allclose(S @ p, p_mirror, atol=1e-12)
        lin, ang = (np.asarray(x).ravel() for x in m.momentum(q, v))
        lin_m, ang_m = (np.asarray(x).ravel() for x in m.momentum(Mq @ q, Mv @ v))
        np.testing.assert_allclose(S @ lin, lin_m, atol=1e-12)
        np.testing.assert_allclose(-S @ ang, ang_m, atol=1e-12)
    with pytest.raises(footfall.FootfallError, match="no free body"):
        get_robot("planar_littledog").mirror()


def test_unknown_link_is_a_clear_error():
    m = robot_functions(get_robot("planar_littledog"))
    with pytest.raises(footfall.FootfallError, match="no link 'knee'"):
        m.point("knee")


@pytest.mark.parametrize(
    "gait, kwargs",
    [
        ("walk", {}),
        ("shuffle", {"options": NlpOptions(touchdown_speed=0.5)}),
        ("run", {"robot": "sagittal_littledog"}),
    ],
)
def test_assembled_derivatives_equal_casadis_own(gait, kwargs, rng):
    """The structure assembles its gradient, Jacobian and Hessian of the
    Lagrangian from the knots' and intervals' own derivatives; at random
    points they equal CasADi's automatic derivatives of the whole g and f."""
    import casadi as ca

    p = GaitProblem(gait, **kwargs)
    s = p.structure
    x = p.initial_guess() + 0.05 * rng.standard_normal(p.n)
    lam_f, lam_g = 0.7, rng.standard_normal(s.num_rows)
    grad = ca.Function("ref_grad", [s.x, s.p], [ca.gradient(s.f, s.x)])
    jac = ca.Function("ref_jac", [s.x, s.p], [ca.jacobian(s.g, s.x)])
    lag = lam_f * s.f + ca.dot(ca.MX(lam_g), s.g)
    hess = ca.Function("ref_hess", [s.x, s.p], [ca.hessian(lag, s.x)[0]])
    np.testing.assert_allclose(s.grad_f(x, p.p)[1].full(), grad(x, p.p).full(), atol=1e-9)
    np.testing.assert_allclose(s.jac_g(x, p.p)[1].full(), jac(x, p.p).full(), atol=1e-9)
    H = hess(x, p.p).full()
    np.testing.assert_allclose(s.hess_lag(x, p.p, lam_f, lam_g).full(), np.triu(H), atol=1e-8)


def test_terrain_rows_have_assembled_derivatives_too(rng):
    """The same on a crossing (non-periodic, terrain-clearance rows)."""
    import casadi as ca

    from footfall.gaits import Gait, parse_schedule

    gait = Gait(
        name="step",
        schedule=parse_schedule("front=####....######;back=########....##"),
        speed=0.2,
        stride=0.12,
        periodic=False,
    )
    p = GaitProblem(gait, terrain="step_down", start_x=-0.04)
    assert not p.flat and "terrain" in p._segments
    s = p.structure
    x = p.initial_guess() + 0.02 * rng.standard_normal(p.n)
    lam = rng.standard_normal(s.num_rows)
    jac = ca.Function("ref_jac", [s.x, s.p], [ca.jacobian(s.g, s.x)])
    hess = ca.Function("ref_hess", [s.x, s.p], [ca.hessian(ca.dot(ca.MX(lam), s.g), s.x)[0]])
    np.testing.assert_allclose(s.jac_g(x, p.p)[1].full(), jac(x, p.p).full(), atol=1e-9)
    np.testing.assert_allclose(
        s.hess_lag(x, p.p, 0.0, lam).full(), np.triu(hess(x, p.p).full()), atol=1e-8
    )


def test_drake_translation_equals_the_casadi_rows(rng):
    """SNOPT sees the rows as Drake symbolic expressions translated from the
    same CasADi functions: they evaluate to the same numbers."""
    from pydrake.symbolic import Evaluate, MakeVectorVariable

    from footfall.nlp.snopt import to_drake

    p = GaitProblem("walk")
    s = p.structure
    pc = p.p[: s.np_cycle]
    pk = p.p[s.np_cycle : s.np_cycle + s.np_knot]
    z = MakeVectorVariable(s.nz, "z")
    rows = to_drake(s.knot_function, [z, pc, pk])
    zn = p.initial_guess()[: s.nz] + 0.01 * rng.standard_normal(s.nz)
    env = dict(zip(z, zn))
    value = Evaluate(np.array(rows).reshape(-1, 1), env).ravel()
    np.testing.assert_allclose(value, s.knot_function(zn, pc, pk)[0].full().ravel(), atol=1e-12)


def test_one_structure_serves_every_schedule_and_number():
    """The schedule and the gait's numbers are bounds and parameters: the
    walk, the run and a slower walk share one cached structure."""
    a = GaitProblem("walk")
    b = GaitProblem("run")
    c = GaitProblem(footfall.get_gait("walk").with_(speed=0.3, friction=0.6))
    assert a.structure is b.structure is c.structure
    assert b.cached and c.cached
    assert c.build_time < a.build_time or a.cached


def longer_legs_robot(tmp_path, length=0.13):
    """The shipped URDF with every leg stretched to `length` [m]: a robot given
    only by its URDF and a foot spec."""
    base = get_robot("planar_littledog")
    text = base.urdf_path.read_text()
    for old, new in (
        ('xyz="0 0 -0.05"', f'xyz="0 0 {-length / 2:.4f}"'),
        ('xyz="0 0 -0.09"', f'xyz="0 0 {-(length - 0.01):.4f}"'),
    ):
        assert old in text
        text = text.replace(old, new)
    urdf = tmp_path / "long_legs.urdf"
    urdf.write_text(text.replace('name="planar_littledog"', 'name="long_legs"'))
    feet = tuple(
        Foot(f.name, f.frame, (0.0, 0.0, -length), f.hip_joint, length, radius=f.radius)
        for f in base.feet
    )
    return dataclasses.replace(
        base, name="long_legs", urdf=str(urdf), feet=feet, nominal={"base_y": length}
    )


def test_a_robot_with_other_legs_plans_and_checks(tmp_path, monkeypatch):
    """No robot-specific code in the NLP: a robot with 0.13 m legs, given only
    by its URDF and foot spec, plans a walk that passes the physics checks,
    with its feet 0.13 m below the hips."""
    robot = longer_legs_robot(tmp_path)
    monkeypatch.setitem(ROBOTS, robot.name, robot)
    plan = footfall.plan("walk", robot=robot.name)
    assert plan.succeeded, plan.solver["status"]
    report = plan.check()
    assert report.ok, report.table()
    assert plan.com[:, 2].mean() > 0.09  # it stands taller than the 0.1 m robot


def test_a_registered_variant_robot_plans_and_checks(tmp_path, monkeypatch):
    """A user's variant of the robot (its own URDF and registry name, which
    differs from the URDF's robot name) plans and passes the physics checks;
    the planner reads its masses from its URDF."""
    base = get_robot("planar_littledog")
    text = base.urdf_path.read_text()
    assert text.count('<mass value="1.8"/>') == 1
    urdf = tmp_path / "heavy.urdf"
    urdf.write_text(text.replace('<mass value="1.8"/>', '<mass value="2.2"/>'))
    heavy = dataclasses.replace(base, name="heavy_littledog", urdf=str(urdf))
    monkeypatch.setitem(ROBOTS, heavy.name, heavy)
    assert heavy.urdf_robot_name == "planar_littledog"
    plan = footfall.plan("walk", robot=heavy.name)
    assert plan.robot == heavy.name
    assert plan.mass == pytest.approx(base.mass + 0.4)
    report = plan.check()
    assert report.ok, report.table()


def test_bend_limits_keep_each_knee_on_its_standing_side():
    """The planners' bounds: a knee stays on the side of zero it stands on
    (LittleDog's URDF range lets it fold through straight); hips and the
    straight-leg robot keep the URDF's limits."""

    knee = get_robot("sagittal_littledog")
    lower, upper = knee.bend_limits()
    urdf = knee.limits()
    names = knee.position_names
    home = knee.nominal_q()
    for name in ("front_knee_q", "back_knee_q"):
        i = names.index(name)
        assert (lower[i] >= 0.0) if home[i] > 0 else (upper[i] <= 0.0), name
        assert urdf["q_lower"][i] < 0.0 < urdf["q_upper"][i], name  # the URDF allows both
    for name in ("front_hip_q", "back_hip_q"):
        i = names.index(name)
        assert (lower[i], upper[i]) == (urdf["q_lower"][i], urdf["q_upper"][i])
    straight = get_robot("planar_littledog")
    assert np.array_equal(straight.bend_limits()[0], straight.limits()["q_lower"])
    assert np.array_equal(straight.bend_limits()[1], straight.limits()["q_upper"])
