"""The fast planar kinematics against Drake and against finite differences."""

import numpy as np
import pytest

import footfall
from footfall.kinematics import KnotFeatures, PlanarKinematics
from footfall.nlp.problem import _KnotKinematicsConstraint

ROBOT = footfall.get_robot("planar_littledog")


@pytest.fixture(scope="module")
def feats():
    return KnotFeatures(PlanarKinematics(ROBOT))


def drake_features(q, v):
    plant = ROBOT.make_plant()
    ctx = plant.CreateDefaultContext()
    plant.SetPositionsAndVelocities(ctx, np.concatenate([q, v]))
    com = plant.CalcCenterOfMassPositionInWorld(ctx)
    H = plant.CalcSpatialMomentumInWorldAboutPoint(ctx, com).rotational()
    out = [com[0], com[2], H[1]]
    for f in ROBOT.feet:
        p = plant.CalcPointsPositions(
            ctx, plant.GetFrameByName(f.frame), np.array(f.point).reshape(3, 1), plant.world_frame()
        ).ravel()
        out += [p[0], p[2]]
    bx, _, bz = ROBOT.body_box
    for sx in (1, -1):
        p = plant.CalcPointsPositions(
            ctx,
            plant.GetFrameByName(ROBOT.body),
            np.array([[sx * bx], [0], [-bz]]),
            plant.world_frame(),
        ).ravel()
        out.append(p[2])
    return np.array(out)


def test_values_match_drake(feats, rng):
    for _ in range(10):
        q, v = rng.uniform(-1.2, 1.2, 5), rng.uniform(-3, 3, 5)
        val, _ = feats.features1(q, v)
        np.testing.assert_allclose(val, drake_features(q, v), atol=1e-12)


def test_jacobian_matches_finite_differences(feats, rng):
    for _ in range(5):
        x = np.concatenate([rng.uniform(-1.2, 1.2, 5), rng.uniform(-3, 3, 5)])
        _, J = feats.features1(x[:5], x[5:])
        eps = 1e-6
        fd = np.empty_like(J)
        for j in range(10):
            d = np.zeros(10)
            d[j] = eps
            hi, _ = feats.features1((x + d)[:5], (x + d)[5:])
            lo, _ = feats.features1((x - d)[:5], (x - d)[5:])
            fd[:, j] = (hi - lo) / (2 * eps)
        np.testing.assert_allclose(J, fd, atol=1e-8)


def test_batched_equals_single(feats, rng):
    q, v = rng.uniform(-1, 1, (4, 5)), rng.uniform(-1, 1, (4, 5))
    val, jac = feats.features(q, v)
    for k in range(4):
        v1, j1 = feats.features1(q[k], v[k])
        np.testing.assert_array_equal(val[k], v1)
        np.testing.assert_array_equal(jac[k], j1)


def test_constraint_autodiff_gradient_matches_finite_differences(feats, rng):
    """The Drake-facing constraint: AutoDiff Jacobian equals central differences,
    including a non-identity incoming derivative (the chain rule branch)."""
    from pydrake.autodiffutils import ExtractGradient, ExtractValue, InitializeAutoDiff

    c = _KnotKinematicsConstraint(feats, 5)
    z = rng.uniform(-0.5, 0.5, c.n_in)
    for seed in (np.eye(c.n_in), rng.normal(size=(c.n_in, 3))):
        out = c(InitializeAutoDiff(z, seed))
        J = ExtractGradient(out)
        eps = 1e-6
        fd = (
            np.column_stack([(c(z + eps * e) - c(z - eps * e)) / (2 * eps) for e in np.eye(c.n_in)])
            @ seed
        )
        np.testing.assert_allclose(ExtractValue(out).ravel(), c(z), atol=1e-14)
        np.testing.assert_allclose(J, fd, atol=1e-8)


def test_self_check_catches_a_wrong_model():
    kin = PlanarKinematics(ROBOT)
    kin._body_models[0][2].D[-1] += 0.01  # move the body's COM in the model only
    with pytest.raises(footfall.FootfallError, match="disagrees with Drake"):
        kin.self_check()


def test_symbolic_expressions_equal_the_fast_values(feats, rng):
    """``KnotFeatures.expressions`` (the rows Drake evaluates itself under
    ``kinematics="symbolic"``) are the same functions as ``features1``."""
    from pydrake.symbolic import MakeVectorVariable

    q, v = MakeVectorVariable(5, "q"), MakeVectorVariable(5, "v")
    rows = feats.expressions(q, v)
    assert rows.shape == (feats.size,)
    for _ in range(5):
        qn, vn = rng.uniform(-1.2, 1.2, 5), rng.uniform(-3, 3, 5)
        env = dict(zip(list(q) + list(v), np.concatenate([qn, vn])))
        val, _ = feats.features1(qn, vn)
        np.testing.assert_allclose([e.Evaluate(env) for e in rows], val, atol=1e-12)


def test_a_registered_variant_robot_plans_and_checks(tmp_path, monkeypatch):
    """A user's variant of the robot (its own URDF and registry name, which
    differs from the URDF's robot name) plans and passes the physics checks;
    the planner reads its masses from its URDF."""
    import dataclasses

    from footfall.robot import ROBOTS, get_robot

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
