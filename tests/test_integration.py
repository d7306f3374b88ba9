"""Trapezoidal integration (NlpOptions.integration) and the re-planning controller
that follows its plans (controller="mpc"), on the knee robot."""

import json

import numpy as np
import pytest

import footfall
import footfall.sim as fs
from footfall.cli import main
from footfall.errors import ParameterError, PlanFileError
from footfall.nlp import NlpOptions
from footfall.plan import Plan

ROBOT = "sagittal_littledog"
G = 9.81


def trapezoidal(gait, **kw):
    g = footfall.get_gait(gait)
    robot = footfall.get_robot(ROBOT)
    return footfall.plan(
        gait, robot=ROBOT, options=NlpOptions.for_gait(g, robot, integration="trapezoidal"), **kw
    )


@pytest.fixture(scope="module")
def run_tr():
    return trapezoidal("run")


@pytest.fixture(scope="module")
def run_be():
    return footfall.plan("run", robot=ROBOT)


@pytest.mark.parametrize("gait", ["walk", "bound", "pronk"])
def test_trapezoidal_knee_gaits_converge_and_pass_the_checks(gait, tmp_path):
    plan = trapezoidal(gait)
    assert plan.succeeded, plan.solver["status"]
    assert plan.integration == "trapezoidal"
    report = Plan.load(plan.save(tmp_path / "plan.json")).check()
    assert report.ok, report.table()
    assert report["base_wrench"].value < 0.1, report["base_wrench"]  # [m g]


def _flight_drop_error(plan) -> float:
    """Worst gap [m] between the plan's COM height and a body thrown from the
    first knot of each flight phase, over that phase (exact ballistics)."""
    S = np.array([f.in_stance for f in plan.feet])
    t, z, vz = plan.t, plan.com[:, 2], plan.com_velocity[:, 2]
    worst, n = 0.0, 0
    while n < plan.knots:
        if S[:, n].any():
            n += 1
            continue
        m = n
        while m + 1 < plan.knots and not S[:, m + 1].any():
            m += 1
        s = t[n : m + 1] - t[n]
        ballistic = z[n] + vz[n] * s - 0.5 * G * s**2
        worst = max(worst, float(np.abs(z[n : m + 1] - ballistic).max()))
        n = m + 1
    return worst


def test_trapezoidal_flight_is_ballistic_and_backward_euler_falls_too_fast(run_tr, run_be):
    """Under backward Euler each flight knot falls g h^2 more than a thrown
    body (about 1 cm over the knee run's flight: what made the simulated
    robot land late); the trapezoid is exact for a constant force."""
    assert run_tr.check().ok
    assert _flight_drop_error(run_tr) < 1e-6
    assert _flight_drop_error(run_be) > 2e-3  # [m]


def landing_speeds(plan) -> list[float]:
    """The speed [m/s] of each landing foot's material point at its touchdown knot."""
    from footfall.sim.model import RobotModel

    model = RobotModel(plan.robot_model())
    S = np.array([f.in_stance for f in plan.feet])
    speeds = []
    for n in range(1, plan.knots):
        d = model.update(plan.q[n], plan.v[n])
        for i in range(len(plan.feet)):
            if S[i, n] and not S[i, n - 1]:
                speeds.append(float(np.linalg.norm(d["vfoot"][i])))
    return speeds


def test_trapezoidal_landings_arrive_at_rest(run_tr):
    """At every touchdown knot the landing foot's material point is still."""
    speeds = landing_speeds(run_tr)
    assert len(speeds) == 2 and max(speeds) < 1e-4, speeds


def test_the_checker_reads_a_plan_as_its_integration_says(run_tr, run_be, tmp_path):
    for plan, other in ((run_tr, "backward_euler"), (run_be, "trapezoidal")):
        data = plan.to_dict()
        data["integration"] = other
        misread = Plan.from_dict(data).check()
        assert not misread["position_integration"].ok
        assert not misread["com_integration"].ok
    data = run_tr.to_dict()
    data["integration"] = "rk4"
    with pytest.raises(PlanFileError, match="integration"):
        Plan.from_dict(data)
    del data["integration"]  # a plan file of before reads as backward Euler
    assert Plan.from_dict(data).integration == "backward_euler"


def test_unknown_integration_is_a_clear_error():
    with pytest.raises(ParameterError, match="integration"):
        NlpOptions(integration="rk4")


@pytest.mark.slow
def test_mpc_keeps_the_knee_run_up_and_on_time(run_tr):
    """Re-planned from the measured state at every knot, the paper's run on the
    knee robot stays up for four strides, lands every planned landing within
    20 ms, keeps near the planned speed and does not slip."""
    r = fs.simulate(run_tr, strides=4, controller="mpc")
    m = r.metrics
    assert m.controller == "mpc"
    assert not m.fell, m.fall_reason
    assert m.finished
    assert m.touchdowns["landed"] == m.touchdowns["planned"] == 8
    assert abs(m.touchdowns["worst_delay"]["delay"]) <= 0.02  # [s]
    assert 0.85 <= m.speed_ratio <= 1.1
    for foot, slip in m.slip.items():
        assert slip["distance"] <= 0.005 * 4, foot  # [m]: 5 mm per stance
    assert r.info.controller_stats["solves"] > 50


@pytest.mark.parametrize("laps", [0, 6])
def test_a_replan_from_the_plan_itself_converges_at_once_on_any_lap(run_tr, laps):
    """Re-planning from the plan's own state at one of its start knots, many
    strides on (the problem's bounds move with the robot), gives back the
    plan's motion from there within a few iterations."""
    from footfall.sim.mpc import MpcGains, Replanner

    rp = Replanner(run_tr, MpcGains())
    k = rp.knots[len(rp.knots) // 2]
    shift = laps * rp.gait.stride
    q, v = rp.values["q"][k].copy(), rp.values["v"][k]
    q[rp.ix] += shift
    touching = [bool(f.in_stance[k]) for f in run_tr.feet]
    new = rp.replan(k, q, v, touching, shift)
    assert new is not None, rp.stats
    assert rp.stats.iterations[-1] <= 30
    np.testing.assert_allclose(new.q[0], q, atol=1e-9)
    assert new.q[-1, rp.ix] == pytest.approx(run_tr.q[k, rp.ix] + shift + rp.gait.stride, abs=0.01)


def test_guess_from_a_trapezoidal_plan_is_the_plan_itself(run_tr):
    """The NLP's guess from a solved plan on its own grid gives that plan back:
    the angular momentum's torque is taken about the trapezoid's mean COM, and
    a rolling foot's contact point moves through its stance as the plan's
    does (a re-plan starts from it)."""
    from footfall.nlp.guess import guess_from_plan
    from footfall.nlp.refine import problem_from_plan

    options = NlpOptions(**{**run_tr.gait["options"], "integration": "trapezoidal"})
    problem = problem_from_plan(run_tr, options=options)
    x = guess_from_plan(problem, run_tr)
    g = np.asarray(problem.structure.g_fun(x, problem.p)).ravel()
    for segment in ("angular", "no_slip", "kinematics", "com"):
        rows = problem.segment_rows(segment).ravel()
        bounded = rows[np.isfinite(problem.lbg[rows])]
        off = np.maximum(problem.lbg[bounded] - g[bounded], g[bounded] - problem.ubg[bounded])
        assert off.max() <= 1e-6, segment


@pytest.fixture(scope="module")
def walk_task():
    """Two walking cycles from rest to rest on flat ground (40 knots, 0.5 m),
    trapezoidal: the last landing is at knot N-2, just before the rest."""
    from test_nlp_terrain import crossing

    gait = crossing()
    robot = footfall.get_robot(ROBOT)
    options = NlpOptions.for_gait(gait, robot, integration="trapezoidal")
    result = footfall.nlp.GaitProblem(gait, robot=robot, options=options).solve()
    assert result.success, result.report.status
    return result


def test_a_trapezoidal_task_converges_from_rest_to_rest(walk_task):
    """At rest, knot 0's COM-velocity row and a landing at knot N-2 say nothing
    the bounds do not (asking them again left IPOPT's multipliers unbounded:
    3000 iterations without convergence)."""
    assert walk_task.report.iterations <= 100
    plan = walk_task.to_plan()
    assert plan.check().ok
    speeds = landing_speeds(plan)  # the last, at knot N-2, kept still by the rest
    assert len(speeds) == 4 and max(speeds) < 1e-3, speeds


def test_a_replan_of_a_task_from_its_own_state_converges(walk_task):
    """The mpc re-plans a task over its remaining knots (its last knot
    repeated to fill the plan's knot count): from the plan's own state at
    start knots early to last, every re-plan converges and keeps the body on
    the rest of the plan."""
    from footfall.sim.mpc import MpcGains, Replanner

    plan = walk_task.to_plan()
    rp = Replanner(plan, MpcGains())
    assert rp.knots[0] >= 1 and rp.knots[-1] <= rp.N - 3
    for k in rp.knots[::4] + rp.knots[-1:]:
        q, v = rp.values["q"][k], rp.values["v"][k]
        touching = [bool(f.in_stance[k]) for f in plan.feet]
        new = rp.replan(k, q, v, touching, 0.0)
        assert new is not None, (k, rp.stats)
        rest, base = plan.knots - k, [0, 1, 2]  # x, z [m], pitch [rad]
        off = np.abs(new.q[:rest, base] - plan.q[k:, base]).max(axis=0)
        assert (off <= [0.005, 0.005, 0.02]).all(), (k, off)  # (it re-shapes swings)


@pytest.mark.slow
def test_mpc_follows_a_task_to_its_end(walk_task):
    """Re-planned from the measured state, the knee robot walks a task from
    rest to rest on flat ground: no fall, every planned landing made."""
    r = fs.simulate(walk_task.to_plan(), controller="mpc")
    m = r.metrics
    assert not m.fell, m.fall_reason
    assert m.finished
    assert m.touchdowns["landed"] == m.touchdowns["planned"] == 4
    assert m.distance >= 0.8 * m.planned_distance


def test_delay_and_noise_need_the_mpc(run_tr, tmp_path, capsys):
    """An actuation delay and sensor noise act on the re-plans; the other
    controllers take neither, and say so (no output left)."""
    with pytest.raises(ParameterError, match="mpc controller's re-plans only"):
        fs.simulate(run_tr, controller="pd", actuation_delay=0.005)
    with pytest.raises(ParameterError, match="mpc controller's re-plans only"):
        fs.simulate(run_tr, controller="lqr", sensor_noise=fs.SensorNoise())
    with pytest.raises(ParameterError, match="actuation delay"):
        fs.simulate(run_tr, controller="mpc", actuation_delay=-0.001)
    with pytest.raises(ParameterError, match="base_angle"):
        fs.SensorNoise(base_angle=float("nan"))
    path = run_tr.save(tmp_path / "plan.json")
    out = tmp_path / "sim"
    args = ["simulate", str(path), "--controller", "pd", "--sensor-noise", "--out", str(out)]
    assert main(args) == 2
    assert "re-plans only" in capsys.readouterr().err
    assert not out.exists()


@pytest.mark.slow
def test_delay_and_noise_change_the_run_and_noise_repeats_by_seed(run_tr):
    """A stride of the run under the mpc: a 5 ms delay and sensor noise each
    change what the robot does; the same noise seed gives the same run."""

    def base_path(**kw):
        r = fs.simulate(run_tr, strides=1, controller="mpc", **kw)
        return r.log.q[:, :3], r.info

    plain, _ = base_path()
    delayed, info = base_path(actuation_delay=0.005)
    assert info.actuation_delay == 0.005
    noisy, info = base_path(sensor_noise=fs.SensorNoise(seed=1))
    again, _ = base_path(sensor_noise=fs.SensorNoise(seed=1))
    assert info.sensor_noise["seed"] == 1
    n = min(len(plain), len(delayed), len(noisy))
    assert np.abs(delayed[:n] - plain[:n]).max() > 1e-4
    assert np.abs(noisy[:n] - plain[:n]).max() > 1e-4
    np.testing.assert_array_equal(noisy, again)


def test_mpc_refuses_plans_it_cannot_follow(run_be, tmp_path, capsys):
    with pytest.raises(ParameterError, match="trapezoidal"):
        fs.simulate(run_be, controller="mpc")
    path = run_be.save(tmp_path / "plan.json")
    out = tmp_path / "sim"
    assert main(["simulate", str(path), "--controller", "mpc", "--out", str(out)]) != 0
    assert "--integration trapezoidal" in capsys.readouterr().err
    assert not out.exists()


def test_plan_takes_integration_on_the_command_line(tmp_path):
    out = tmp_path / "pronk"
    code = main(
        [
            "plan",
            "pronk",
            "--robot",
            ROBOT,
            "--integration",
            "trapezoidal",
            "--out",
            str(out),
            "--no-figures",
            "--no-animation",
        ]
    )
    assert code == 0
    data = json.loads((out / "plan.json").read_text())
    assert data["integration"] == "trapezoidal"
    assert data["gait"]["options"]["integration"] == "trapezoidal"
