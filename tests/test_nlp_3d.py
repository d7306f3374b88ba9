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
    0.25 m per half stride), planned from the default guess."""
    return footfall.plan("walking-trot", robot="littledog")


def test_walking_trot_converges_and_passes_every_check(trot):
    assert trot.succeeded and trot.solver["iterations"] <= 80
    report = trot.check()
    assert report.ok, [(c.name, c.detail) for c in report.checks if not c.ok]
    assert trot.mirrored and trot.periodic
    assert trot.stride == pytest.approx(0.25, abs=1e-9)
    assert trot.duration == pytest.approx(0.25 / 0.4, abs=1e-9)
    # the body sways toward the diagonal in stance (24 mm), within its half width
    assert np.abs(trot.com[:, 1]).max() < 0.04
    # and crouches to its COM bound (0.11 m) to reach the long stride at the hand-over
    assert trot.com[:, 2].min() == pytest.approx(0.11, abs=2e-3)


def test_trot_legs_pass_beside_each_other(trot):
    """At the hand-over the front foot of a side is behind its back foot
    (the stride is longer than the body), so the legs pass beside each other:
    their collision spheres stay apart in 3D although they cross along x."""
    feet = {f.name: f.position for f in trot.feet}
    along = feet["front_left"][:, 0] - feet["back_left"][:, 0]
    assert along.min() < 0.0
    gap = np.linalg.norm(feet["front_left"] - feet["back_left"], axis=1)
    assert gap.min() > 2 * 0.0103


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
    assert whole.shape == (4, 41) and travel == pytest.approx(0.5)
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
