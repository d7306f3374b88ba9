"""The simulation of the spatial LittleDog (a free quaternion base + 12 joints):
the reference of a 3D plan, the base's coordinates, a standing robot, the
walking trot, and the CLI."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import footfall
import footfall.sim as fs
from footfall.cli import main
from footfall.errors import ParameterError
from footfall.plan import Plan
from footfall.robot import get_robot
from footfall.sim.base import base_of
from footfall.sim.model import RobotModel

ROBOT = get_robot("littledog")


@pytest.fixture(scope="module")
def trot():
    return footfall.plan("walking-trot")


def test_base_coordinates_of_both_kinds_of_robot():
    planar = get_robot("planar_littledog")
    b = base_of(planar.make_plant(), planar.base_joint)
    names = planar.position_names
    assert (names[b.x], names[b.up], names[b.angle]) == ("base_x", "base_y", "base_qz")
    assert b.planar and b.axes == (0, 2)
    b3 = base_of(ROBOT.make_plant(), ROBOT.base_joint)
    names3 = ROBOT.position_names
    assert (names3[b3.x], names3[b3.up]) == ("body_x", "body_z")
    assert [names3[i] for i in b3.quaternion] == ["body_qw", "body_qx", "body_qy", "body_qz"]
    assert ROBOT.velocity_names[b3.vx] == "body_vx" and not b3.planar


def test_roll_pitch_yaw_and_pose_error_of_a_free_body():
    from pydrake.common.eigen_geometry import AngleAxis
    from pydrake.math import RollPitchYaw, RotationMatrix

    b = base_of(ROBOT.make_plant(), ROBOT.base_joint)
    q = ROBOT.nominal_q()
    rpy = np.array([0.1, -0.2, 0.3])
    q[list(b.quaternion)] = RollPitchYaw(rpy).ToQuaternion().wxyz()
    np.testing.assert_allclose(b.roll_pitch_yaw(q), rpy, atol=1e-12)
    # the error is the world rotation vector that turns q onto q_ref
    q_ref = q.copy()
    turn = np.array([0.02, -0.01, 0.03])
    R = RollPitchYaw(rpy).ToRotationMatrix()
    dR = RotationMatrix(AngleAxis(np.linalg.norm(turn), turn / np.linalg.norm(turn)))
    q_ref[list(b.quaternion)] = dR.multiply(R).ToQuaternion().wxyz()
    q_ref[b.up] += 0.01
    e = b.error(q_ref, q)
    np.testing.assert_allclose(e[:3], turn, atol=1e-12)
    np.testing.assert_allclose(e[3:], [0.0, 0.0, 0.01], atol=1e-15)


def test_3d_reference_reproduces_the_knots_and_keeps_unit_quaternions(trot):
    ref = fs.make_reference(trot, strides=2)
    whole = trot.whole_stride()
    # the mirrored half stride is played as its whole stride, twice
    assert ref.period == pytest.approx(2 * trot.duration)
    assert len(ref.t) == 2 * (whole.knots - 1) + 1
    ix = trot.base_x_index
    assert ref.shift == pytest.approx(whole.q[-1, ix] - whole.q[0, ix])
    assert ref.distance == pytest.approx(2 * ref.shift)
    for k in range(len(ref.t)):
        q, v, _ = ref.state(float(ref.t[k]))
        np.testing.assert_allclose(q, ref.q[k], atol=1e-9)
        np.testing.assert_allclose(v, ref.v[k], atol=1e-12)
    # the second stride is the first one on along world x
    np.testing.assert_allclose(ref.q[len(whole.t) - 1 :, 4], ref.q[: len(whole.t), 4] + ref.shift)
    ts = np.linspace(ref.t[0], ref.t[-1], 1501)
    q = ref.sample(ts)["q"]
    np.testing.assert_allclose(np.linalg.norm(q[:, :4], axis=1), 1.0, atol=1e-12)
    # the slope of the quaternion at a knot is N(q) v, not v: a finite
    # difference of the interpolant matches the plan's angular velocity
    plant = ROBOT.make_plant()
    ctx = plant.CreateDefaultContext()
    for k in (3, 15, 30):
        t, dt = float(ref.t[k]), 1e-6
        qa, qb = ref.positions(t - dt), ref.positions(t + dt)
        plant.SetPositions(ctx, ref.q[k])
        expected = plant.MapVelocityToQDot(ctx, ref.v[k])
        np.testing.assert_allclose((qb - qa)[:4] / (2 * dt), expected[:4], atol=1e-4)


def test_planar_reference_interpolates_as_before():
    """For a planar robot N(q) = I: the interpolant is the cubic Hermite
    with the knot velocities as slopes."""
    from pydrake.trajectories import PiecewisePolynomial

    plan = footfall.plan("walk")
    ref = fs.make_reference(plan, strides=2)
    pp = PiecewisePolynomial.CubicHermite(ref.t, ref.q.T, ref.v.T)
    for t in np.linspace(ref.t[0], ref.t[-1], 37):
        np.testing.assert_array_equal(ref.positions(float(t)), pp.value(float(t)).ravel())


def test_standing_3d_robot_stays_up():
    plan = fs.standing_plan("littledog", duration=1.0)
    result = fs.simulate(plan, strides=2)
    m = result.metrics
    assert not m.fell and m.finished
    z = result.log.q[:, result.reference.base.up]
    assert abs(z[-1] - z[0]) < 2e-3  # [m]
    rpy = result.reference.base.roll_pitch_yaw(result.log.q)
    assert np.max(np.abs(rpy)) < 0.01  # [rad]
    assert all(s["distance"] < 1e-3 for s in m.slip.values())  # [m]
    # each foot carries its share of the weight at the end
    fz = result.log.foot_force[-1, :, 2]
    assert fz.sum() == pytest.approx(ROBOT.mass * 9.81, rel=0.02)
    assert np.all(fz > 0.15 * ROBOT.mass * 9.81)


def test_3d_contact_consistent_start_keeps_stance_feet_still(trot):
    model = RobotModel(ROBOT)
    ref = fs.make_reference(trot, 1)
    v0 = model.contact_consistent_velocity(trot.q[0], trot.v[0], ref.stance[:, 0])
    d = model.update(trot.q[0], v0)
    for i in np.flatnonzero(ref.stance[:, 0]):
        np.testing.assert_allclose(d["vfoot"][i], 0.0, atol=1e-9)


def test_planar_only_controllers_refuse_the_3d_robot(trot):
    for controller in ("lqr", "mpc"):
        with pytest.raises(ParameterError, match="planar robots"):
            fs.simulate(trot, strides=1, controller=controller)


def test_cli_simulates_a_littledog_plan(tmp_path, capsys, trot):
    path = trot.save(tmp_path / "plan.json")
    out = tmp_path / "sim"
    code = main(["simulate", str(path), "--strides", "1", "--out", str(out)])
    stdout = capsys.readouterr().out
    assert code == 0, stdout
    for name in ("sim.json", "sim.html", "sim_tracking.png"):
        assert (out / name).stat().st_size > 1000, name
    assert "landings:" in stdout and "peak torque" in stdout
    import json

    saved = json.loads((out / "sim.json").read_text())
    assert saved["plan"]["robot"] == "littledog"
    assert len(saved["trajectory"]["q"][0]) == 19


def test_robots_lists_littledog_as_simulated(capsys):
    assert main(["robots"]) == 0
    out = capsys.readouterr().out
    block = out[out.index("littledog: LittleDog in 3D") :]
    assert "simulated with: the pd controller" in block


#: A walking trot planned with the paper's cost (eq. 5) by this branch's
#: planner: a mirrored half stride of 0.25 m in 0.625 s (a whole stride 0.5 m
#: in 1.25 s, 0.4 m/s). Kept as a file so that the simulation is tested on a
#: fixed plan while the planner changes.
PAPER_TROT = Path(__file__).parent / "data" / "walking_trot_paper_cost.json"


@pytest.mark.slow
def test_a_walking_trot_stays_up_for_five_strides_under_pd():
    """The paper-cost trot runs 5 whole strides under the pd controller
    without a fall. Measured here (point contact, 1 ms): speed ratio 0.76,
    20 of 20 landings, worst timing +65 ms, joint torques at most the 2.5 N m
    limit (30% of the steps at it on some joint); the feet land hard
    (300-540 N spikes against m g = 27 N) and slide, and the body yaws by up
    to 0.4 rad, so the thresholds are loose."""
    plan = Plan.load(PAPER_TROT)
    result = fs.simulate(plan, strides=5)
    m = result.metrics
    assert m.controller == "pd"
    assert not m.fell and m.finished, m.fall_reason
    assert 0.6 < m.speed_ratio < 1.1
    td = m.touchdowns
    assert td["planned"] == 20 and td["landed"] >= 18
    assert abs(td["worst_delay"]["delay"]) < 0.15  # [s]
    for torque in m.torque.values():
        assert torque["peak"] <= torque["limit"] + 1e-9


@pytest.mark.slow
@pytest.mark.xfail(
    strict=True,
    raises=AssertionError,
    reason="measured: the walking trot falls under pd at the end of its first whole stride, "
    "rolling past 0.8 rad (0.62 s of 0.625 s): the plan balances the body on its stance "
    "diagonal with the COM up to 4 cm off it, and pd does not feed the base back",
)
def test_walking_trot_is_followed_for_five_strides(trot):
    result = fs.simulate(trot, strides=5)
    m = result.metrics
    assert not m.fell and m.followed
    assert 0.8 < m.speed_ratio < 1.2
    assert m.touchdowns["landed"] == m.touchdowns["planned"]
