"""Simulation in Drake: physical outcomes, not "it ran".

Fixture plans are synthesised here (standing, swaying and leaning on both
feet: motions the hips can fully drive), so most default tests are quick and
do not depend on the planner. One default test walks a 0.1 m/s walk planned
for rigid contact (``force_gating="both"``, double support at both
hand-overs, about 3 s to plan). The planner's shipped walk and run are in the
slow tests at the end.
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

import footfall
import footfall.sim as fs
from footfall.cli import main
from footfall.errors import FootfallError, ParameterError
from footfall.plan import FootTrajectory, Plan, _jsonable, json_safe
from footfall.robot import GRAVITY, get_robot
from footfall.sim.metrics import SimMetrics
from footfall.sim.reference import make_reference, standing_plan

ROBOT = get_robot("planar_littledog")
MG = ROBOT.mass * 9.81  # [N]


def double_support_plan(base_x, duration: float, periodic: bool) -> Plan:
    """Both feet fixed at their standing spots, the body moved to base_x(t)
    [m] (t in [0, duration] s, 41 knots) with the hips: leg angle
    asin(-x / 0.1), body height 0.1 cos(angle). Forces: quasi-static share
    of m (g + a) per foot."""
    t = np.linspace(0.0, duration, 41)
    x = np.array([base_x(s) for s in t])
    theta = -np.arcsin(x / 0.1)
    h = 0.1 * np.cos(theta)
    names = ROBOT.position_names
    q = np.zeros((len(t), len(names)))
    q[:, names.index("base_x")] = x
    q[:, names.index("base_y")] = h
    q[:, names.index("front_hip_q")] = theta
    q[:, names.index("back_hip_q")] = theta
    v = np.gradient(q, t, axis=0)
    a = np.gradient(v, t, axis=0)
    plant = ROBOT.make_plant()
    ctx = plant.CreateDefaultContext()
    com, comv = [], []
    for qk, vk in zip(q, v):
        plant.SetPositions(ctx, qk)
        plant.SetVelocities(ctx, vk)
        com.append(plant.CalcCenterOfMassPositionInWorld(ctx))
        comv.append(plant.CalcCenterOfMassTranslationalVelocityInWorld(ctx))
    com, comv = np.array(com), np.array(comv)
    acc = np.zeros((len(t) - 1, 3))
    acc[:, 0] = a[:-1, names.index("base_x")]
    acc[:, 2] = a[:-1, names.index("base_y")]
    force = ROBOT.mass * (acc - GRAVITY) / 2.0
    feet = []
    for f, sx in zip(ROBOT.feet, (0.101, -0.101)):
        feet.append(
            FootTrajectory(
                name=f.name,
                frame=f.frame,
                point=np.array(f.point),
                in_stance=np.ones(len(t), dtype=bool),
                position=np.tile([sx, 0.0, 0.0], (len(t), 1)),
                force=force.copy(),
            )
        )
    return Plan.for_robot(
        ROBOT,
        position_names=names,
        t=t,
        q=q,
        v=v,
        feet=feet,
        com=com,
        com_velocity=comv,
        angular_momentum=np.zeros((len(t), 3)),
        mass=ROBOT.mass,
        friction=1.0,
        clearance=0.0,
        periodic=periodic,
        method="synthetic",
        gait={"name": "double-support"},
    )


@pytest.fixture(scope="module")
def stand():
    return standing_plan(duration=1.0)


@pytest.fixture(scope="module")
def sway():
    """2 cm forward and back, once a second, on both feet (periodic, stride 0)."""
    return double_support_plan(lambda s: 0.02 * np.sin(2 * np.pi * s), 1.0, periodic=True)


@pytest.fixture(scope="module")
def standing_run(stand):
    return fs.simulate(stand, strides=2)


# ---------------------------------------------------------------- reference
def test_reference_repeats_strides_shifted_by_the_stride():
    plan = standing_plan(duration=0.5, knots=6)
    ix = plan.position_names.index("base_x")
    plan.q[:, ix] = np.linspace(0.0, 0.1, 6)  # 0.1 m per cycle
    for f in plan.feet:
        f.position[:, 0] += np.linspace(0.0, 0.1, 6)
    ref = make_reference(plan, strides=3)
    assert ref.duration == pytest.approx(1.5)
    assert ref.distance == pytest.approx(0.3)
    for k in range(3):
        for n in range(6):
            q = ref.positions(k * 0.5 + plan.t[n])
            assert q[ix] == pytest.approx(plan.q[n, ix] + 0.1 * k, abs=1e-9), (k, n)
    assert ref.foot_x(1.25)[0] == pytest.approx(plan.feet[0].position[0, 0] + 0.25, abs=1e-9)


def test_a_time_a_rounding_error_from_a_knot_is_at_the_knot():
    """Feed-forward samples every dt land on the knots when the time steps are
    multiples of dt; np.arange puts them a rounding error either side. Both
    sides read the interval that starts at the knot, so a plan's 1e-9 s
    change cannot switch a sample's forces (it did: the knee walk's simulated
    speed ratio flipped between 0.83 and 0.94)."""
    plan = standing_plan(duration=0.5, knots=6)
    ref = make_reference(plan, strides=2)
    for n in range(1, 10):
        t = float(ref.t[n])
        assert ref.interval(t - 1e-12) == ref.interval(t) == ref.interval(t + 1e-12) == n
    assert ref.interval(float(ref.t[3]) - 1e-6) == 2  # but a microsecond before is before
    dt = 0.001
    samples = np.arange(ref.t[0], ref.t[-1] + 0.5 * dt, dt)
    on_knots = [ref.interval(float(t)) for t in samples[::100]]
    assert on_knots == list(range(len(on_knots) - 1)) + [len(ref.t) - 2]


def test_euler_reference_is_the_backward_euler_reading_of_the_plan():
    """Velocity linear between the knot velocities, acceleration over interval
    n equal to (v[n+1] - v[n]) / h[n] (what a backward-Euler plan's force on
    that interval produces), positions through the knots."""
    plan = double_support_plan(lambda s: 0.02 * np.sin(2 * np.pi * s), 1.0, periodic=True)
    plan.v[7] += 0.3  # a kink the spline would smooth over
    ref = make_reference(plan, strides=1)
    for n in (3, 6, 7, 20):
        t0, t1 = plan.t[n], plan.t[n + 1]
        h = t1 - t0
        q, v, a = ref.state(t0 + 0.25 * h)
        np.testing.assert_allclose(v, 0.75 * plan.v[n] + 0.25 * plan.v[n + 1], atol=1e-12)
        np.testing.assert_allclose(a, (plan.v[n + 1] - plan.v[n]) / h, atol=1e-9)
        np.testing.assert_allclose(ref.state(t0)[0], plan.q[n], atol=1e-12)
    # the kink is fed forward: accelerations of opposite sign around knot 7
    ix = plan.velocity_names.index("base_vx")
    jump = 0.3 / (plan.t[8] - plan.t[7])  # [m/s^2], 12 here; the sway itself is < 1
    assert ref.state(plan.t[7] - 1e-4)[2][ix] > 0.9 * jump
    assert ref.state(plan.t[7] + 1e-4)[2][ix] < -0.9 * jump


def test_reference_refuses_to_repeat_a_non_periodic_plan():
    plan = standing_plan()
    plan.periodic = False
    with pytest.raises(ParameterError, match="not periodic"):
        make_reference(plan, strides=3)


# ------------------------------------------------------------------ physics
def test_standing_plan_stands_still(standing_run):
    m, log = standing_run.metrics, standing_run.log
    assert not m.fell and m.finished
    assert m.sim_time == pytest.approx(2.0, abs=0.01)
    assert abs(m.distance) < 1e-3
    assert m.tracking["base_y"]["max"] < 3e-3  # [m]; only the contact sink
    assert m.tracking["base_qz"]["max"] < 1e-2  # [rad]
    assert m.tracking["joint_max"] < 1e-2  # [rad]
    # Newton: the feet carry the weight, half each
    fz = log.foot_force[-500:, :, 2].mean(axis=0)
    np.testing.assert_allclose(fz, [MG / 2, MG / 2], rtol=0.02)
    assert m.contact_model_ran == "point" and np.all(log.n_hydro == 0)
    assert m.body_contact_steps == 0


def test_hydroelastic_contact_really_runs(stand):
    r = fs.simulate(stand, strides=1, contact="hydroelastic")
    log, m = r.log, r.metrics
    assert not m.fell
    assert m.contact_model_ran == "hydroelastic"
    assert m.hydroelastic_fraction == pytest.approx(1.0)
    assert np.all(log.n_hydro[10:] == 2) and np.all(log.n_point[10:] == 0)
    assert log.foot_force[-100:, :, 2].sum(axis=1).mean() == pytest.approx(MG, rel=0.02)


def test_double_support_sway_is_tracked(sway):
    r = fs.simulate(sway, strides=2, controller="lqr")
    m = r.metrics
    assert not m.fell and m.finished
    tr = m.tracking
    # the stated bounds for a motion the hips can fully drive
    assert tr["base_x"]["rms"] < 2e-3 and tr["base_x"]["max"] < 3e-3  # [m]
    assert tr["base_y"]["max"] < 3e-3  # [m]
    assert tr["base_qz"]["max"] < 0.02  # [rad]
    assert tr["joint_rms"] < 0.02  # [rad]
    # it really swayed: +-2 cm
    x = r.log.q[:, 0]
    assert x.max() > 0.017 and x.min() < -0.017
    assert all(s["distance"] < 2e-3 for s in m.slip.values())


def test_leaning_forward_advances_x():
    plan = double_support_plan(
        lambda s: 0.03 * (1 - np.cos(np.pi * s)) / 2 - 0.015, 1.0, periodic=False
    )
    r = fs.simulate(plan, settle=0.3)
    m = r.metrics
    assert m.strides == 1 and not m.fell
    assert m.distance == pytest.approx(0.03, abs=3e-3)  # [m]
    assert m.mean_speed > 0


def test_small_push_survived_large_push_falls(stand):
    small = fs.simulate(stand, strides=1, push=(0.3, 0.5))
    assert not small.fell
    big = fs.simulate(stand, strides=1, push=(0.3, 8.0))
    assert big.fell and big.metrics.fall_time > 0.3
    assert big.metrics.fall_reason
    # the push moved the robot forward before it fell
    assert big.log.q[-1, 0] > 0.05


def test_push_is_the_stated_impulse(stand):
    """Momentum bookkeeping: with friction off (mu tiny) the body's forward
    momentum right after the push equals the impulse."""
    r = fs.simulate(stand, strides=1, push=(0.2, 0.3), friction=1e-4, stop_on_fall=False)
    log = r.log
    plant = ROBOT.make_plant()
    ctx = plant.CreateDefaultContext()
    k = int(np.searchsorted(log.t, 0.215))
    plant.SetPositions(ctx, log.q[k])
    plant.SetVelocities(ctx, log.v[k])
    p_x = ROBOT.mass * plant.CalcCenterOfMassTranslationalVelocityInWorld(ctx)[0]
    assert p_x == pytest.approx(0.3, rel=0.1)  # [N s]


def test_push_duration_spreads_the_impulse(stand):
    """Push.duration: the same 0.3 N s spread over 0.1 s has given half of
    itself 0.05 s in, all of it once the push is over."""
    push = fs.Push(0.2, 0.3, duration=0.1)
    assert push.force == pytest.approx(3.0)  # [N]
    r = fs.simulate(stand, strides=1, push=push, friction=1e-4, stop_on_fall=False)
    plant = ROBOT.make_plant()
    ctx = plant.CreateDefaultContext()
    momentum = []
    for t in (0.25, 0.315):
        k = int(np.searchsorted(r.log.t, t))
        plant.SetPositions(ctx, r.log.q[k])
        plant.SetVelocities(ctx, r.log.v[k])
        momentum.append(ROBOT.mass * plant.CalcCenterOfMassTranslationalVelocityInWorld(ctx)[0])
    assert momentum == pytest.approx([0.15, 0.3], rel=0.1)  # [N s]


def test_body_contact_is_a_fall_unless_turned_off(stand):
    """FallCriteria.body_contact: a hard push puts the body box on the ground,
    which ends the run; without the criterion the run goes on until the
    pitch criterion ends it later."""
    hit = fs.simulate(stand, strides=1, push=(0.3, 8.0))
    assert hit.fell and "touched the ground" in hit.metrics.fall_reason
    late = fs.simulate(stand, strides=1, push=(0.3, 8.0), fall=fs.FallCriteria(body_contact=False))
    assert late.fell and "pitch" in late.metrics.fall_reason
    assert late.metrics.fall_time > hit.metrics.fall_time
    assert late.metrics.body_contact_steps > 0


def test_mass_error_changes_the_load(stand):
    r = fs.simulate(stand, strides=1, mass_error=0.1)
    assert not r.fell
    assert r.log.foot_force[-200:, :, 2].sum(axis=1).mean() == pytest.approx(1.1 * MG, rel=0.01)


def test_low_friction_makes_the_feet_slip(sway):
    grip = fs.simulate(sway, strides=1)
    ice = fs.simulate(sway, strides=1, friction=0.02)
    assert ice.info.friction == pytest.approx(0.02)
    slip_grip = sum(s["distance"] for s in grip.metrics.slip.values())
    slip_ice = sum(s["distance"] for s in ice.metrics.slip.values())
    assert slip_ice > 10 * max(slip_grip, 1e-4)


def test_friction_is_mu_and_friction_scale_multiplies_the_plans(stand, tmp_path, capsys):
    """`friction` means mu in every command; `friction_scale` is the multiple
    of the plan's mu; giving both is refused."""
    import dataclasses

    plan = dataclasses.replace(stand, friction=0.5)
    mu = fs.simulate(plan, strides=1, controller="pd", friction=0.3).info
    assert (mu.friction, mu.friction_plan, mu.friction_scale) == pytest.approx((0.3, 0.5, 0.6))
    scaled = fs.simulate(plan, strides=1, controller="pd", friction_scale=0.5).info
    assert (scaled.friction, scaled.friction_scale) == pytest.approx((0.25, 0.5))
    assert fs.simulate(plan, strides=1, controller="pd").info.friction == pytest.approx(0.5)
    with pytest.raises(ParameterError, match="contradict"):
        fs.simulate(plan, friction=0.3, friction_scale=0.5)
    path = plan.save(tmp_path / "p.json")
    out = ["--strides", "1", "--controller", "pd", "--no-animation", "--no-figures"]
    assert (
        main(["simulate", str(path), "--friction", "0.3", *out, "--out", str(tmp_path / "a")]) == 0
    )
    options = json.loads((tmp_path / "a" / "sim.json").read_text())["options"]
    assert options["friction"] == pytest.approx(0.3)
    assert (
        main(["simulate", str(path), "--friction-scale", "2", *out, "--out", str(tmp_path / "b")])
        == 0
    )
    assert json.loads((tmp_path / "b" / "sim.json").read_text())["options"]["friction"] == 1.0
    capsys.readouterr()
    both = ["--friction", "0.3", "--friction-scale", "2"]
    assert main(["simulate", str(path), *both, *out, "--out", str(tmp_path / "c")]) == 2
    err = capsys.readouterr().err
    assert len(err.strip().splitlines()) == 1 and "--friction-scale" in err
    assert not (tmp_path / "c").exists()


def test_pd_controller_holds_with_its_gains(stand):
    r = fs.simulate(stand, strides=1, controller="pd", push=(0.3, 0.5))
    assert not r.fell
    # the plant's PD really acts (TAMSI, or gains set on a copy, would give 0)
    assert r.metrics.torque["front_hip"]["peak"] > 0.1


def test_torque_stays_within_the_urdf_limit(sway):
    r = fs.simulate(sway, strides=1, push=(0.5, 1.0))
    for name, tq in r.metrics.torque.items():
        assert tq["limit"] == pytest.approx(5.0)
        assert tq["peak"] <= tq["limit"] + 1e-9, name


# ------------------------------------------------------------- bad input
@pytest.mark.parametrize(
    "kwargs, message",
    [
        ({"contact": "magic"}, "contact model"),
        ({"friction": -1.0}, "friction"),
        ({"friction_scale": 0.0}, "friction_scale"),
        ({"mass_error": -2.0}, "mass error"),
        ({"controller": "mpc"}, "controller"),
        ({"strides": 0}, "strides"),
        ({"push": (-1.0, 1.0)}, "push"),
    ],
)
def test_bad_options_raise_a_footfall_error(stand, kwargs, message):
    with pytest.raises(FootfallError, match=message):
        fs.simulate(stand, **kwargs)


# ------------------------------------------------------------------ output
def test_run_and_save_writes_json_plot_and_animation(tmp_path):
    plan = standing_plan(duration=0.3, knots=4)
    r = fs.run_and_save(plan, tmp_path / "out", strides=1)
    data = json.loads((tmp_path / "out" / "sim.json").read_text())
    assert data["format"] == "footfall-sim" and data["version"] == 1
    traj = data["trajectory"]
    K = len(traj["t"])
    assert K == len(r.log.t) > 250
    assert len(traj["q"]) == K and len(traj["q"][0]) == 5 and len(traj["feet"][0]["force"]) == K
    m = SimMetrics.from_dict(data["metrics"])
    assert m.fell is False and m.contact_model_ran == "point"
    # the file's metrics are the result's, key for key, and read back to the same file
    assert list(data["metrics"]) == list(r.metrics.to_dict())
    assert json.dumps(json_safe(_jsonable(m.to_dict()))) == json.dumps(data["metrics"])
    assert math.isnan(m.speed_ratio), "the stand's 0 m/s plan: NaN, written as null"
    assert data["options"]["contact"] == "point"
    assert (tmp_path / "out" / "sim_tracking.png").stat().st_size > 10_000
    html = (tmp_path / "out" / "sim.html").read_text()
    assert len(html) > 100_000 and "<html" in html.lower()
    assert [p.name for p in r.files] == ["sim.json", "sim_tracking.png", "sim.html"]


def test_cli_simulate(tmp_path, capsys):
    plan = standing_plan(duration=0.5, knots=6)
    path = plan.save(tmp_path / "stand.json")
    code = main(
        ["simulate", str(path), "--strides", "1", "--no-animation", "--out", str(tmp_path / "o")]
    )
    out = capsys.readouterr().out
    assert code == 0
    assert "stayed up" in out and "ran point" in out
    assert (tmp_path / "o" / "sim.json").exists() and not (tmp_path / "o" / "sim.html").exists()
    # bad input: one line, exit status 2, no traceback
    assert main(["simulate", str(tmp_path / "missing.json")]) == 2
    assert "no such plan file" in capsys.readouterr().err
    assert main(["simulate", str(path), "--push", "soon"]) == 2
    assert "--push takes TIME,IMPULSE" in capsys.readouterr().err


# ------------------------------------------------- walks rigid contact allows
def rigid_contact_walk(speed: float, stride: float) -> Plan:
    """The shipped ``amble`` (``force_gating="both"``: no push on a lifting
    foot; double support at both hand-overs) at another speed and stride."""
    return footfall.plan("amble", speed=speed, stride=stride)


@pytest.fixture(scope="module")
def slow_walk():
    """0.1 m/s, 0.05 m stride."""
    plan = rigid_contact_walk(0.1, 0.05)
    assert plan.check()["liftoff_impulse"].value < 1e-6  # [N s]: nothing pushes a lifting foot
    return plan


def assert_walks(r, strides: int = 5) -> None:
    """Stays up for all strides, near the planned speed, and tracks the plan.
    Bounds [m, rad]: measured 0.012-0.04 rad pitch RMS and 0.05-0.09 rad joint
    RMS on the 0.1 and 0.2 m/s walks, point and hydroelastic contact; 0.12 rad
    joint RMS on the amble. The straight legs' sphere feet roll, where the
    plan pins a point: the simulated robot walks 5-28% faster than planned
    (the amble 1.13; the shuffle 1.05-1.28 over five 1e-6 rad perturbations
    of its plan's joint angles; lab/notebook.md, 2026-12-20)."""
    m = r.metrics
    assert not m.fell, m.fall_reason
    assert m.finished and m.strides == strides
    assert 0.8 <= m.speed_ratio <= 1.3
    assert m.distance > 0.8 * m.planned_distance
    # x advances in every stride, by at least half the planned stride
    assert len(m.stride_speeds) == strides
    assert min(m.stride_speeds) > 0.5 * m.planned_speed
    tr = m.tracking
    assert tr["base_pitch_rms"] < 0.06  # [rad]
    assert tr["joint_rms"] < 0.13  # [rad]
    assert tr["base_y"]["max"] < 0.02  # [m] body height
    assert m.body_contact_steps == 0
    assert all(t["peak"] <= t["limit"] + 1e-9 for t in m.torque.values())


def test_rigid_contact_walk_walks_five_strides(slow_walk):
    r = fs.simulate(slow_walk, strides=5)
    assert r.info.controller == "lqr"
    assert_walks(r)
    assert r.metrics.contact_model_ran == "point" and np.all(r.log.n_hydro == 0)
    # it walked: each foot was loaded and unloaded every stride (>= 5 touchdowns)
    for j in range(2):
        loaded = r.log.foot_force[:, j, 2] > 1.0
        assert np.count_nonzero(np.diff(loaded.astype(int)) == 1) >= 5
    # and every planned landing happened, near where and when it was planned
    # (measured: 3-11 mm beyond the planned spot, 1-4 ms late)
    td = r.metrics.touchdowns
    assert td["planned"] == 10 and td["landed"] == 10  # one per foot per stride
    for e in td["events"]:
        assert abs(e["error"]) < 0.02 and abs(e["delay"]) < 0.02, e  # [m], [s]
    assert "landings: 10 of 10 planned" in r.summary()


def test_shipped_amble_walks_five_strides():
    """`footfall plan amble` at its own 0.3 m/s: planned, checked, and walked."""
    plan = footfall.plan("amble")
    assert plan.check().ok
    r = fs.simulate(plan, strides=5)
    assert_walks(r)


@pytest.mark.slow
def test_shuffle_walks_five_strides_at_the_walk_speed():
    """`footfall plan shuffle`: 0.4 m/s (the walk's speed) with 0.1 m strides,
    a foot always down, no push on a lifting foot: it walks 5 strides, and
    its simulated mean speed is near the gait's 0.4 m/s too (the plan itself
    runs at exactly that; the rolling feet add 5-28 %: measured 1.05-1.28x
    over five 1e-6 rad perturbations of the plan's joint angles)."""
    plan = footfall.plan("shuffle")
    assert plan.check().ok
    assert plan.check()["liftoff_impulse"].value < 1e-6  # [N s]
    stance = np.array([f.in_stance for f in plan.feet])
    assert stance.any(axis=0).all()  # a foot down at every knot
    r = fs.simulate(plan, strides=5)
    assert_walks(r)
    assert 0.8 * 0.4 <= r.metrics.mean_speed <= 1.3 * 0.4  # [m/s]


@pytest.mark.slow
def test_faster_rigid_contact_walk_walks_on_hydroelastic_feet():
    plan = rigid_contact_walk(0.2, 0.1)
    r = fs.simulate(plan, strides=5, contact="hydroelastic")
    assert_walks(r)
    assert r.metrics.contact_model_ran == "hydroelastic"
    assert r.metrics.hydroelastic_fraction > 0.99


@pytest.mark.slow
def test_rigid_contact_walk_keeps_walking_for_twenty_strides(slow_walk):
    r = fs.simulate(slow_walk, strides=20)
    assert_walks(r, strides=20)


# -------------------------------------------------------- the planner's gaits
@pytest.mark.slow
@pytest.mark.parametrize("gait", ["walk_plan", "run_plan"])
def test_planned_gait_contact_model_runs(gait, request):
    plan = request.getfixturevalue(gait)
    r = fs.simulate(plan, strides=1, contact="hydroelastic")
    assert r.metrics.contact_model_ran == "hydroelastic"
    assert r.log.n_hydro.max() >= 1


@pytest.mark.slow
@pytest.mark.parametrize("gait", ["walk_plan", "run_plan"])
def test_euler_reading_explains_the_planned_forces(gait, request):
    """Inverse dynamics of the reference with the planned forces: the base
    force left unexplained (0 for an exact plan) is small when the plan is
    read as backward Euler (the simulation's reference), and large for a C2
    spline through the knot positions (built here for the comparison)."""
    from pydrake.trajectories import PiecewisePolynomial

    from footfall.sim.model import RobotModel, feedforward_table

    plan = request.getfixturevalue(gait)
    model = RobotModel(ROBOT)
    ref = make_reference(plan, 1)
    times, _, res = feedforward_table(model, ref, 1e-3)
    euler = float(np.sqrt(np.mean(res[:, :2] ** 2)))  # x and z [N]
    # the spline, periodic: padded with a stride on each side, so that its end
    # conditions fall outside the cycle
    ix = plan.position_names.index("base_x")
    q_pre, q_post = plan.q[:-1].copy(), plan.q[1:].copy()
    q_pre[:, ix] -= plan.q[-1, ix] - plan.q[0, ix]
    q_post[:, ix] += plan.q[-1, ix] - plan.q[0, ix]
    tp = np.concatenate([plan.t[:-1] - plan.t[-1], plan.t, plan.t[-1] + plan.t[1:]])
    pp = PiecewisePolynomial.CubicWithContinuousSecondDerivatives(
        tp, np.concatenate([q_pre, plan.q, q_post]).T, False
    )
    spline = []
    for t in times:
        tc = min(max(float(t), plan.t[0]), plan.t[-1])
        a = pp.EvalDerivative(tc, 2).ravel() if tc == t else np.zeros(len(plan.velocity_names))
        _, r = model.inverse_dynamics(
            pp.value(tc).ravel(), pp.EvalDerivative(tc, 1).ravel(), a, ref.forces(tc)
        )
        spline.append(r[:2])
    spline = float(np.sqrt(np.mean(np.array(spline) ** 2)))
    assert euler < 3.0  # [N], against m g = 26.9 N
    assert euler < 0.2 * spline


@pytest.mark.slow
@pytest.mark.xfail(
    strict=True,
    reason="a known limit of the shipped walk and run (default force gating): the LQR falls in "
    "the first stride, because in each lift-off interval the NLP lets the rising foot push, "
    "which rigid contact cannot deliver (the checker's liftoff_impulse note; "
    "lab/tests/test_feasibility.py measures the deficit)",
)
@pytest.mark.parametrize("gait", ["walk_plan", "run_plan"])
def test_planned_gait_walks_five_strides_at_speed(gait, request):
    plan = request.getfixturevalue(gait)
    r = fs.simulate(plan, strides=5)
    m = r.metrics
    assert not m.fell, m.fall_reason
    assert m.finished
    assert m.distance > 0.8 * m.planned_distance
    assert 0.8 <= m.speed_ratio <= 1.2


# ------------------------------------------------------------ the knee robot
@pytest.fixture(scope="module")
def knee_walk():
    return footfall.plan("walk", robot="sagittal_littledog")


@pytest.mark.parametrize("contact", ["point", "hydroelastic"])
def test_knee_walk_stays_up_for_ten_strides(knee_walk, contact):
    """The paper's walk (0.4 m/s, 0.2 m) on the knee robot, under its default
    controller (feed-forward + joint PD): ten strides without a fall, both
    feet landing every stride, moving forward near the planned speed."""
    r = fs.simulate(knee_walk, strides=10, contact=contact)
    m = r.metrics
    assert m.controller == "pd"
    assert not m.fell, m.fall_reason
    assert m.finished
    assert m.touchdowns["landed"] == m.touchdowns["planned"] == 20
    assert 0.85 <= m.speed_ratio <= 1.15


@pytest.mark.xfail(
    strict=True,
    reason="issue 17's tracking targets are not met yet: the joint PD keeps the knee walk up, "
    "but the back foot slides about 30 mm per stance and landings are up to 10 cm and 0.1 s "
    "off their plan (lab/notebook.md, 2026-12-20)",
)
def test_knee_walk_lands_where_and_when_planned(knee_walk):
    r = fs.simulate(knee_walk, strides=10)
    m = r.metrics
    assert 0.9 <= m.speed_ratio <= 1.1
    assert abs(m.touchdowns["worst_error"]["error"]) <= 0.01  # [m]
    assert abs(m.touchdowns["worst_delay"]["delay"]) <= 0.02  # [s]
    for foot, slip in m.slip.items():
        assert slip["distance"] <= 0.005 * 10, foot  # [m]: 5 mm per stance


class _Feet:
    """A stand-in for RobotModel in the landing tests: one foot whose
    contact point is at base_x."""

    feet = [("front", None, None)]
    nv = 1

    def update(self, q, v):
        return {"p": [np.array([q[0], 0.0, 0.0])]}


class _Ref:
    """A stand-in for Reference: knots every 0.1 s, one foot."""

    def __init__(self, stance):
        self.stance = np.array([stance], dtype=bool)
        self.t = 0.1 * np.arange(len(stance))
        self.q = np.c_[0.05 * np.arange(len(stance))]  # foot x at knot k: 0.05 k


def test_landings_skip_bounces_and_the_start():
    from footfall.sim.metrics import _landings

    t = 0.001 * np.arange(100)
    loaded = np.ones(100, dtype=bool)
    loaded[20:25] = False  # 5 ms in the air: a bounce, not a landing
    loaded[40:60] = False  # 20 ms in the air: lands at index 60
    assert _landings(t, loaded) == [60]
    loaded[:10] = False  # starting in the air counts from the start
    loaded[10:12] = True
    assert _landings(t, loaded) == [10, 60]


def test_touchdowns_match_each_planned_landing_to_the_nearest_contact():
    from footfall.sim.metrics import touchdowns

    # stance, swing over knots 2-4, lands at knot 5 (t = 0.5 s, x = 0.25 m)
    ref = _Ref([1, 1, 0, 0, 0, 1, 1, 1])
    t = 0.001 * np.arange(800)
    force = np.full((800, 1), 20.0)
    force[150:320, 0] = 0.0  # lifts at 0.15 s, scuffs down at 0.32 s ...
    force[340:530, 0] = 0.0  # ... and lands at 0.53 s
    x = np.c_[np.where(t < 0.53, 0.1, 0.262)]
    td = touchdowns(ref, t, force, x, _Feet())
    assert td["planned"] == 1 and td["landed"] == 1
    e = td["events"][0]
    assert e["planned_time"] == pytest.approx(0.5) and e["planned_x"] == pytest.approx(0.25)
    assert e["time"] == pytest.approx(0.53) and e["delay"] == pytest.approx(0.03)
    assert e["error"] == pytest.approx(0.012)
    assert td["worst_error"] is e and td["worst_delay"] is e
    # a run that stops before the landing reports it as not landed
    td = touchdowns(ref, t[:400], force[:400] * 0, x[:400], _Feet())
    assert td["landed"] == 0 and td["events"][0]["time"] is None and td["worst_error"] is None


@pytest.mark.parametrize(
    "fell, finished, distance, expected",
    [
        (False, True, 0.8, True),
        (False, True, 0.79, False),
        (False, False, 1.0, False),
        (True, True, 1.0, False),
    ],
)
def test_a_run_follows_its_plan_when_up_finished_and_far_enough(
    fell, finished, distance, expected, make_metrics
):
    m = make_metrics(fell=fell, finished=finished, distance=distance, planned_distance=1.0)
    assert m.followed is expected


def test_sim_metrics_from_dict_refuses_other_keys(make_metrics):
    d = make_metrics().to_dict()
    assert SimMetrics.from_dict(d) == make_metrics()
    with pytest.raises(FootfallError, match="missing fell"):
        SimMetrics.from_dict({k: v for k, v in d.items() if k != "fell"})
    with pytest.raises(FootfallError, match="unknown followed"):
        SimMetrics.from_dict(dict(d, followed=True))
