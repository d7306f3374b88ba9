"""The `footfall` command end to end, into temporary folders."""

import json

import numpy as np
import pytest

from footfall.cli import main
from footfall.gaits import GAITS
from footfall.plan import Plan
from footfall.sim.metrics import SimMetrics


def run_cli(capsys, *argv):
    code = main([str(a) for a in argv])
    out = capsys.readouterr()
    return code, out.out, out.err


def test_plan_walk_writes_everything(tmp_path, capsys):
    out = tmp_path / "walk"
    code, stdout, _ = run_cli(capsys, "plan", "walk", "--out", out)
    assert code == 0
    assert "success=True" in stdout and "physics check (Drake, from the plan): pass" in stdout
    for name in (
        "plan.json",
        "animation.html",
        "modes.png",
        "joints.png",
        "body.png",
        "forces.png",
        "feet.png",
    ):
        assert (out / name).stat().st_size > 1000, name
    plan = Plan.load(out / "plan.json")
    assert plan.succeeded and plan.check().ok
    # `footfall show` redraws from the file alone
    again = tmp_path / "again"
    code, stdout, _ = run_cli(capsys, "show", out / "plan.json", "--out", again, "--no-animation")
    assert code == 0 and (again / "modes.png").exists()


def test_plan_with_custom_parameters(tmp_path, capsys):
    out = tmp_path / "slow"
    code, stdout, _ = run_cli(
        capsys,
        "plan",
        "walk",
        "--speed",
        "0.3",
        "--knots",
        "17",
        "--no-animation",
        "--no-figures",
        "--out",
        out,
    )
    assert code == 0
    plan = Plan.load(out / "plan.json")
    assert plan.knots == 17
    assert plan.gait["speed"] == pytest.approx(0.3)
    assert plan.check().ok


def test_gaits_lists_parameters(capsys):
    code, stdout, _ = run_cli(capsys, "gaits")
    assert code == 0
    for name in ("walk", "run", "bound", "pronk", "m/s"):
        assert name in stdout


@pytest.mark.parametrize(
    "argv, message",
    [
        (["plan", "hop"], "unknown gait 'hop'; known gaits: " + ", ".join(sorted(GAITS))),
        (["plan", "walk", "--speed", "-0.2"], "--speed: expected a number in (0, 3] m/s"),
        (["plan", "walk", "--schedule", "front=#..#;back=#.#"], "differ in length"),
        (["plan", "walk", "--schedule", "front=#...#"], "missing: ['back']"),
        (["plan", "walk", "--knots", "2"], "--knots: expected a whole number in [5, 200]"),
        (["plan", "walk", "--knots", "100000"], "--knots: expected a whole number in [5, 200]"),
        (["plan", "walk", "--knots", "25", "--schedule", "front=#..##;back=##..#"], "give one"),
        (["simulate", "PLAN", "--friction", "0.5", "--friction-scale", "2"], "give one"),
        (["simulate", "PLAN", "--strides", "100000"], "--strides: expected a whole number"),
        (["compare", "--quick", "--node-limit", "5"], "--node-limit would change it"),
        (["plan", "walk", "--solver-option", "nonsense"], "KEY=VALUE"),
        (["plan", "walk", "--solver-option", "Bogus option=1"], "IPOPT refused a solver option"),
        (
            ["plan", "walk", "--solver", "snopt", "--solver-option", "Bogus option=1"],
            "SNOPT refused a solver option",
        ),
        (
            ["plan", "walk", "--solver", "ipopt", "--solver-option", "bogus_option=1"],
            "IPOPT refused a solver option",
        ),
    ],
)
def test_bad_input_is_a_message_not_a_traceback(tmp_path, capsys, walk_plan, argv, message):
    out = tmp_path / "out"
    argv = [walk_plan.save(tmp_path / "plan.json") if a == "PLAN" else a for a in argv]
    code, stdout, err = run_cli(capsys, *argv, "--out", out)
    assert code == 2
    assert message in err and "Traceback" not in err
    assert len(err.strip().splitlines()) == 1, err
    assert not out.exists(), "no output folder for a refused request"


@pytest.mark.parametrize(
    "argv",
    [
        ["plan", "walk"],
        ["simulate", "PLAN"],
        ["show", "PLAN"],
        ["cross", "--terrain", "gap"],
        ["compare", "--quick"],
    ],
)
def test_unwritable_output_folder_is_refused_before_any_work(tmp_path, capsys, walk_plan, argv):
    plan_file = walk_plan.save(tmp_path / "plan.json")
    argv = [plan_file if a == "PLAN" else a for a in argv]
    blocker = tmp_path / "a_file"
    blocker.write_text("not a folder")
    for out, message in (
        (blocker, "exists and is not a folder"),
        (blocker / "sub", "cannot write there"),  # a folder cannot be made inside a file
    ):
        code, stdout, err = run_cli(capsys, *argv, "--out", out)
        assert code == 2, (argv, out, err)
        assert message in err and "Traceback" not in err
        assert "wrote" not in stdout
    assert blocker.read_text() == "not a folder"


def test_output_folder_check_leaves_no_folder_behind(tmp_path, capsys):
    out = tmp_path / "new" / "deeper"
    code, _, err = run_cli(capsys, "plan", "hop", "--out", out)
    assert code == 2
    limit = ["--solver-option", "max_iter=1", "--no-animation", "--no-figures"]
    code, _, err = run_cli(capsys, "plan", "walk", *limit, "--out", out)
    assert code == 2 and "did not converge" in err
    assert not (tmp_path / "new").exists(), "a refused or failed plan leaves no folder"


def test_help_lists_only_meaningful_defaults(capsys):
    from footfall.cli import build_parser

    for command in ("plan", "simulate"):
        with pytest.raises(SystemExit):
            build_parser().parse_args([command, "--help"])
        text = capsys.readouterr().out
        assert "(default: None)" not in text and "(default: False)" not in text
        assert text.count("(default:") >= 3, text


def test_failed_solve_writes_nothing_unless_kept(tmp_path, capsys):
    out = tmp_path / "fail"
    limit = ["--solver-option", "max_iter=1", "--no-animation", "--no-figures"]
    code, _, err = run_cli(capsys, "plan", "walk", *limit, "--out", out)
    assert code == 2 and "did not converge" in err and "--keep-failed" in err
    assert not (out / "plan.json").exists()
    code, stdout, _ = run_cli(capsys, "plan", "walk", *limit, "--keep-failed", "--out", out)
    assert code == 1 and "success=False" in stdout
    assert not Plan.load(out / "plan.json").succeeded


@pytest.mark.parametrize(
    "content, message",
    [
        ("{not json", "not valid JSON"),
        ('{"format": "something-else"}', "not a footfall plan"),
        ('{"format": "footfall-plan", "version": 99}', "version 99 is not supported"),
        ('{"format": "footfall-plan", "version": 1, "t": [0, 1]}', "missing field"),
        ("[1, 2, 3]", "a plan is a JSON object"),
    ],
)
def test_corrupt_plan_file(tmp_path, capsys, content, message):
    bad = tmp_path / "bad.json"
    bad.write_text(content)
    out = tmp_path / "shown"
    code, _, err = run_cli(capsys, "show", bad, "--out", out)
    assert code == 2 and message in err and "Traceback" not in err
    assert not any(out.glob("*")) if out.exists() else True


def test_truncated_plan_file(tmp_path, capsys, walk_plan):
    path = walk_plan.save(tmp_path / "plan.json")
    text = path.read_text()
    path.write_text(text[: len(text) // 2])
    code, _, err = run_cli(capsys, "show", path, "--out", tmp_path / "o")
    assert code == 2 and "not valid JSON" in err


def test_plan_compiled_solves_the_same_plan(tmp_path, capsys, monkeypatch):
    from footfall.nlp import compiled

    if compiled.compiler() is None:
        pytest.skip("no C compiler on this machine")
    monkeypatch.setenv("FOOTFALL_CACHE_DIR", str(tmp_path / "cache"))
    argv = ["plan", "pronk", "--no-animation", "--no-figures", "--out"]
    assert run_cli(capsys, *argv, tmp_path / "vm")[0] == 0
    code, _, err = run_cli(capsys, *argv, tmp_path / "c", "--compiled")
    assert code == 0, err
    vm, fast = (Plan.load(tmp_path / name / "plan.json") for name in ("vm", "c"))
    assert fast.solver["compiled"] and not vm.solver["compiled"]
    assert fast.solver["iterations"] == vm.solver["iterations"]
    np.testing.assert_allclose(fast.q, vm.q, atol=1e-6)
    assert list((tmp_path / "cache").glob("nlp-*.so"))
    code, _, err = run_cli(capsys, *argv, tmp_path / "s", "--compiled", "--solver", "snopt")
    assert code == 2 and "IPOPT" in err and "Traceback" not in err
    assert not (tmp_path / "s").exists()


def test_plan_with_wrong_shapes(tmp_path, capsys, walk_plan):
    data = walk_plan.to_dict()
    data["q"] = data["q"][:-1]
    bad = tmp_path / "short.json"
    bad.write_text(json.dumps(data))
    code, _, err = run_cli(capsys, "show", bad, "--out", tmp_path / "o")
    assert code == 2 and "'q' has shape" in err


def test_plan_simulate_explains_a_fall_from_a_push_on_a_lifting_foot(tmp_path, capsys):
    # the walk (paper eq. 8 gating) pushes on a foot that lifts off: the
    # simulation falls, and the command says why and what to run instead
    out = tmp_path / "walk"
    code, stdout, _ = run_cli(
        capsys, "plan", "walk", "--simulate", "--no-figures", "--no-animation", "--out", out
    )
    assert code == 0  # a fall is a result, not an error
    assert "note, liftoff_impulse" in stdout and "FELL at" in stdout
    assert "hint:" in stdout and "shuffle" in stdout
    metrics = json.loads((out / "sim" / "sim.json").read_text())["metrics"]
    assert SimMetrics.from_dict(metrics).fell is True


def test_a_robot_file_plans_checks_and_simulates(tmp_path, capsys):
    """`footfall robots --json` gives a robot file; an edited copy is a new
    robot for every command, without registering it in Python."""
    code, stdout, _ = run_cli(capsys, "robots", "--json", "sagittal_littledog")
    assert code == 0
    spec = json.loads(stdout)
    spec["name"] = "stiff_dog"
    spec["nlp_options"]["effort_fraction"] = 0.9
    path = tmp_path / "stiff_dog.json"
    path.write_text(json.dumps(spec))
    out = tmp_path / "walk"
    code, stdout, _ = run_cli(
        capsys, "plan", "walk", "--robot", path, "--out", out, "--no-figures", "--no-animation"
    )
    assert code == 0, stdout
    assert "nlp plan for stiff_dog" in stdout and "pass" in stdout
    plan = Plan.load(out / "plan.json")
    assert plan.robot_model().name == "stiff_dog" and plan.check().ok
    code, stdout, _ = run_cli(
        capsys, "simulate", out / "plan.json", "--strides", 1, "--no-animation", "--no-figures"
    )
    assert code == 0 and "pd controller" in stdout


@pytest.mark.parametrize(
    "text, message",
    [
        ('{"name": "x"}', "lacks 'feet'"),
        ("[1, 2]", "expected a JSON object"),
        ("{", "is not JSON"),
        (b"\x83\x00\xff", "is not text"),
    ],
)
def test_a_bad_robot_file_is_a_one_line_error(tmp_path, capsys, text, message):
    path = tmp_path / "robot.json"
    if isinstance(text, bytes):
        path.write_bytes(text)
    else:
        path.write_text(text)
    out = tmp_path / "out"
    code, _, err = run_cli(capsys, "plan", "walk", "--robot", path, "--out", out)
    assert code == 2 and message in err and "Traceback" not in err
    assert not out.exists()


def test_cross_plans_the_robot_with_knees(tmp_path, capsys):
    out = tmp_path / "cross"
    argv = ["cross", "--terrain", "flat", "--robot", "sagittal_littledog", "--knots", "8"]
    argv += ["--node-limit", "5", "--no-figures", "--no-animation", "--out", out]
    code, stdout, err = run_cli(capsys, *argv)
    assert code == 0, err
    assert Plan.load(out / "miqp" / "plan.json").robot == "sagittal_littledog"
