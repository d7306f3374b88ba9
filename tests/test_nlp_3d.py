"""The 3D LittleDog (robot "littledog"): the NLP on a free body, its gaits,
and the mirrored half stride of the trots."""

import numpy as np
import pytest

import footfall
from footfall.cli import main
from footfall.errors import ScheduleError
from footfall.gaits import QUADRUPED_FEET, Gait, get_gait
from footfall.plan import Plan

GAITS_3D = ("walking-trot", "running-trot", "rotary-gallop", "quadruped-bound")


@pytest.fixture(scope="module")
def trot():
    """The walking trot with the Underactuated course's numbers (0.4 m/s,
    a 0.25 m stride, so 0.125 m per mirrored half), planned from the default
    guess."""
    return footfall.plan("walking-trot", robot="littledog")


def test_walking_trot_converges_and_passes_every_check(trot):
    assert trot.succeeded and trot.solver["iterations"] <= 80
    report = trot.check()
    assert report.ok, [(c.name, c.detail) for c in report.checks if not c.ok]
    assert trot.mirrored and trot.periodic
    assert trot.stride == pytest.approx(0.125, abs=1e-9)
    assert trot.duration == pytest.approx(0.125 / 0.4, abs=1e-9)
    # the body sways toward the diagonal in stance, well within its half width
    assert np.abs(trot.com[:, 1]).max() < 0.03
    assert trot.com[:, 2].min() >= 0.11 - 1e-6


def test_trot_keeps_the_legs_of_a_side_apart(trot):
    """The collision spheres of a side's front and back legs stay apart."""
    feet = {f.name: f.position for f in trot.feet}
    gap = np.linalg.norm(feet["front_left"] - feet["back_left"], axis=1)
    assert gap.min() > 2 * 0.0103


def test_running_trot_flies_between_diagonal_stances():
    """The running trot (0.9 m/s, 0.275 m per half stride): one diagonal
    pair down over knots 3-16, no foot down around it, so it flies."""
    plan = footfall.plan("running-trot", robot="littledog")
    assert plan.succeeded and plan.check().ok
    down = np.array([f.in_stance for f in plan.feet]).any(axis=0)
    assert not down[:3].any() and not down[17:].any()
    assert plan.com[0, 2] > plan.com[:, 2].min() + 0.002  # it comes down, and is thrown up


def _reference_cost(plan) -> float:
    """The running cost of the Underactuated course's LittleDog notebook,
    from the plan's knots: (q - q_home)' Q (q - q_home) + v' R v summed over
    the knots, Q = 1 on body z and the joints (5 on the hip rolls), R = 1 on
    the body's sideways and vertical velocity and the joint rates; the home
    pose of LITTLEDOG.md (body at 0.146 m)."""
    home = {"hip_roll": 0.1, "hip_pitch": 1.0, "knee": 1.55}
    names = plan.position_names
    q0, Q = np.zeros(len(names)), np.zeros(len(names))
    q0[names.index("body_qw")] = 1.0
    q0[names.index("body_z")], Q[names.index("body_z")] = 0.146, 1.0
    for k, name in enumerate(names):
        for joint, value in home.items():
            if joint in name:
                sign = {
                    "hip_roll": 1 if "left" in name else -1,
                    "hip_pitch": 1 if "front" in name else -1,
                    "knee": -1 if "front" in name else 1,
                }[joint]
                q0[k], Q[k] = sign * value, 5.0 if joint == "hip_roll" else 1.0
    R = np.array(
        [
            float(n in ("body_vy", "body_vz") or not n.startswith("body"))
            for n in plan.velocity_names
        ]
    )
    return float(np.sum(Q * (plan.q - q0) ** 2) + np.sum(R * plan.v**2))


def test_paper_cost_is_the_reference_cost_and_beats_its_plan():
    """On the 3D robot cost="paper" is the reference notebook's cost: the
    NLP's optimum equals that cost evaluated on the plan, and it is below
    the reference plan's 432.66 (LITTLEDOG.md), with footfall's torque
    limits and checks on top."""
    plan = footfall.plan("walking-trot", robot="littledog", cost="paper")
    assert plan.succeeded and plan.check().ok
    assert plan.solver["cost"] == pytest.approx(_reference_cost(plan), rel=1e-3)
    assert plan.solver["cost"] <= 432.66


def test_whole_stride_is_a_periodic_plan_that_checks(trot):
    """The mirrored half stride followed by its mirror image: 41 knots, twice
    the stride, every foot taking its mirror foot's part, and it passes the
    checks as an ordinary periodic plan."""
    whole = trot.whole_stride()
    assert whole.knots == 2 * trot.knots - 1 and not whole.mirrored
    assert whole.stride == pytest.approx(2 * trot.stride, abs=1e-9)
    fl = whole.foot("front_left").in_stance
    fr = trot.foot("front_right").in_stance
    np.testing.assert_array_equal(fl[trot.knots - 1 :], fr)
    assert whole.check().ok
    assert trot.whole_stride() is not whole and whole.whole_stride() is whole


def test_saved_trot_reads_back_mirrored(trot, tmp_path):
    path = trot.save(tmp_path / "trot.json")
    again = Plan.load(path)
    assert again.mirrored and again.check().ok


def test_mirrored_schedule_must_end_mirrored():
    good = get_gait("walking-trot")
    assert good.suits("littledog") and not good.suits("planar_littledog")
    S = good.schedule.copy()
    S[:, -1] = S[:, 0]  # ends as it starts: not its mirror image
    with pytest.raises(ScheduleError, match="mirrored"):
        Gait("bad", S, feet=QUADRUPED_FEET, mirrored=True)
    with pytest.raises(ScheduleError, match="mirror foot"):
        Gait("bad", np.ones((2, 9), bool), feet=("front_left", "back_left"), mirrored=True)
    whole, travel = good.whole_stride()
    assert whole.shape == (4, 41) and travel == pytest.approx(0.25)
    np.testing.assert_array_equal(whole[:, 0], whole[:, -1])


def test_cli_plans_a_3d_gait_for_its_robot(tmp_path, capsys, trot):
    """`footfall plan walking-trot` plans for the robot the gait is made for
    (no --robot); tests/test_sim_3d.py simulates such a plan."""
    out = tmp_path / "trot"
    code = main(["plan", "walking-trot", "--out", str(out), "--no-animation"])
    stdout = capsys.readouterr().out
    assert code == 0, stdout
    assert (
        "nlp plan for littledog" in stdout
        and "physics check (Drake, from the plan): pass" in stdout
    )
    assert (out / "snapshot.png").stat().st_size > 1000


def test_3d_gaits_are_listed_for_littledog(capsys):
    assert main(["gaits", "--robot", "littledog"]) == 0
    out = capsys.readouterr().out
    for name in GAITS_3D:
        assert name in out


@pytest.mark.slow
@pytest.mark.parametrize("name", ["rotary-gallop"])
def test_full_stride_gaits_converge(name):
    plan = footfall.plan(name, robot="littledog")
    assert plan.succeeded
    assert plan.check().ok


def test_3d_gait_on_a_planar_robot_is_refused(tmp_path, capsys):
    code = main(
        ["plan", "walking-trot", "--robot", "planar_littledog", "--out", str(tmp_path / "a")]
    )
    err = capsys.readouterr().err
    assert code == 2 and "feet" in err and "Traceback" not in err
    assert not (tmp_path / "a").exists()


def test_checker_sees_a_quaternion_off_the_unit_sphere_and_a_force_off_the_cone(trot):
    from dataclasses import replace

    q = trot.q.copy()
    q[5, :4] *= 1.05
    bad = replace(trot, q=q).check()
    assert not bad.ok and "position_integration" in [c.name for c in bad.checks if not c.ok]
    # the NLP's pyramid sits inside the Coulomb cone: no force leaves it
    for foot in trot.feet:
        F = foot.force
        assert np.all(np.hypot(F[:, 0], F[:, 1]) <= trot.friction * F[:, 2] + 1e-6)


def test_checker_sees_legs_crossing_under_the_body(trot):
    """The front legs side by side at one knot (the right one posed as the
    left) and rolled towards each other to their hip limits put the shanks
    into each other: legs_apart fails there; the plan keeps every pair apart."""
    from dataclasses import replace

    names = trot.position_names
    q = trot.q.copy()
    for joint in ("hip_pitch", "knee"):
        q[9, names.index(f"front_right_{joint}_q")] = q[9, names.index(f"front_left_{joint}_q")]
    q[9, names.index("front_left_hip_roll_q")] = -0.6
    q[9, names.index("front_right_hip_roll_q")] = 0.6
    legs = {c.name: c for c in replace(trot, q=q).check().checks}["legs_apart"]
    assert not legs.ok and legs.knot == 9
    assert "front_left" in legs.detail and "front_right" in legs.detail
    assert {c.name: c for c in trot.check().checks}["legs_apart"].ok


def test_mirroring_pairs_feet_by_name(trot):
    """A plan file may list its feet in any order: the whole stride and the
    periodicity check pair them by name."""
    from dataclasses import replace

    shuffled = replace(trot, feet=[trot.feet[k] for k in (0, 2, 1, 3)])
    assert shuffled.check().ok
    assert shuffled.whole_stride().check().ok


def test_a_mirrored_plan_refines_as_a_mirrored_problem(trot):
    from footfall.nlp.refine import problem_from_plan

    problem = problem_from_plan(trot)
    assert problem.gait.mirrored and problem.structure.spec.mirrored


def test_slow_derivatives_are_kept_on_disk(rng, monkeypatch):
    """The 3D structure's derivatives take seconds to build, so they are saved
    in the cache folder; a new process loads them (here: the process's own
    cache emptied), and they are the same functions."""
    from footfall.nlp import problem as nlp_problem
    from footfall.nlp import structure
    from footfall.nlp.model import cache_dir

    nlp_problem._STRUCTURES.clear()
    monkeypatch.setattr(structure, "load_functions", lambda path, count: None)
    built = nlp_problem.GaitProblem("walking-trot")  # built, and saved
    monkeypatch.undo()
    path = cache_dir() / f"nlp-derivatives-{built.structure._cache_key()}.casadi"
    assert path.is_file()
    nlp_problem._STRUCTURES.clear()
    loaded = nlp_problem.GaitProblem("walking-trot")
    assert loaded.structure is not built.structure
    x = built.initial_guess() + 0.01 * rng.standard_normal(built.n)
    lam = rng.standard_normal(built.structure.num_rows)
    for name, args in (
        ("grad_f", (x, built.p)),
        ("jac_g", (x, built.p)),
        ("hess_lag", (x, built.p, 0.7, lam)),
    ):
        a = getattr(built.structure, name).call(list(args))
        b = getattr(loaded.structure, name).call(list(args))
        for u, w in zip(a, b, strict=True):
            np.testing.assert_array_equal(u.full(), w.full(), err_msg=name)


def test_snapshot_draws_the_3d_robot_obliquely(trot, tmp_path):
    """The 3D snapshot projects the plan's own feet and COM through the
    oblique view, with the left legs behind the body and the right in front,
    and shows the body's top, side and front faces."""
    from footfall.viz.figures import PlanKinematics, oblique_view, plot_snapshot

    view = oblique_view()
    np.testing.assert_allclose(view @ view.T, np.eye(2), atol=1e-12)  # orthographic
    kin = PlanKinematics(trot)
    pose = kin.pose(trot.q[4], view)
    for f in trot.feet:
        np.testing.assert_allclose(pose.foot_points[f.name], view @ f.position[4], atol=1e-9)
        assert (pose.depth[f.name] > 0) == ("left" in f.name)
    np.testing.assert_allclose(pose.com, view @ trot.com[4], atol=1e-9)
    assert len(pose.body) == 3
    assert plot_snapshot(trot, tmp_path / "snapshot.png").stat().st_size > 10_000


def test_max_tilt_bounds_each_body_angle():
    """max_tilt bounds a free body's angle about each axis through its
    quaternion's vector part (sin(angle / 2) per axis), and a planar body's
    pitch; an angle outside (0, pi/3] is refused."""
    from footfall.errors import ParameterError
    from footfall.nlp import GaitProblem, NlpOptions

    gait = get_gait("walking-trot")
    robot = footfall.get_robot("littledog")
    p = GaitProblem(gait, options=NlpOptions.for_gait(gait, robot, max_tilt=0.1))
    # (the last knot is its mirrored first, by the periodicity rows)
    vector = p.vars.q[:-1][:, p.orientation_index]
    np.testing.assert_allclose(p.ubx[vector], np.sin(0.05))
    np.testing.assert_allclose(p.lbx[vector], -np.sin(0.05))
    free = GaitProblem(gait)
    np.testing.assert_allclose(free.ubx[free.vars.q[:-1][:, free.orientation_index]], 0.5)
    walk = GaitProblem("walk", options=NlpOptions(max_tilt=0.2))
    pitch = walk.vars.q[:-1, walk.orientation_index[0]]
    np.testing.assert_allclose(walk.ubx[pitch], 0.2)
    np.testing.assert_allclose(walk.lbx[pitch], -0.2)
    for bad in (0.0, 1.1, "0.1", None):
        with pytest.raises(ParameterError, match="max_tilt"):
            NlpOptions(max_tilt=bad)
