"""Bad input everywhere the CLI reads it: plan files (show, simulate),
terrain files (cross), robot files (plan, cross, sweep --robot FILE.json),
schedule strings and files (plan --schedule) and option values (numbers and
names of every command, the sweep's grids).

Several hundred mutated inputs, seeded and so the same on every run. Each
must be refused with exactly one line on stderr and exit status 2, no
traceback, and no file written anywhere (the test compares every path under
its folder before and after). The cases run in-process through
``footfall.cli.main`` (fast); a handful also as real subprocesses.
"""

from __future__ import annotations

import copy
import json
import math
import random
import subprocess
import sys
from pathlib import Path

import pytest

import footfall
from footfall.cli import main

SEED = 20261220
BAD_NUMBERS = ["nan", "inf", "-inf", "1e999", "abc", "", "1,5", "0x10", "--", "١٢"]


# ------------------------------------------------------------------ running
def _tree(root: Path) -> set[str]:
    return {str(p.relative_to(root)) for p in root.rglob("*")}


def _run(capsys, argv: list[str]) -> tuple[int, str, str]:
    """main(argv) in-process: (exit code, stdout, stderr); an exception
    escapes, and is the finding."""
    code = main([str(a) for a in argv])
    out = capsys.readouterr()
    return code, out.out, out.err


def _refused(capsys, root: Path, argv: list[str], case: str) -> str | None:
    """None if `argv` was refused as it must be, else what went wrong."""
    before = _tree(root)
    try:
        code, _, err = _run(capsys, argv)
    except Exception as e:  # noqa: BLE001 - a traceback is the finding
        return f"{case}: traceback {type(e).__name__}: {e}"
    lines = err.strip().splitlines()
    if code != 2:
        return f"{case}: exit {code} (want 2); stderr {err.strip()[:200]!r}"
    if len(lines) != 1 or "error" not in lines[0]:
        return f"{case}: stderr is not one error line: {err[:300]!r}"
    if "Traceback" in err:
        return f"{case}: traceback on stderr"
    made = _tree(root) - before
    if made:
        return f"{case}: left {sorted(made)[:3]} behind"
    return None


def _check_all(capsys, root: Path, cases: list[tuple[str, list[str]]], at_least: int) -> None:
    assert len(cases) >= at_least
    problems = [p for case, argv in cases if (p := _refused(capsys, root, argv, case))]
    assert not problems, f"{len(problems)} of {len(cases)} inputs not refused cleanly:\n" + (
        "\n".join(problems[:25])
    )


# ------------------------------------------------------------------ inputs
def _write(folder: Path, name: str, content) -> Path:
    path = folder / name
    if isinstance(content, bytes):
        path.write_bytes(content)
    elif isinstance(content, str):
        path.write_text(content, encoding="utf-8")
    else:
        path.write_text(json.dumps(content, allow_nan=True), encoding="utf-8")
    return path


def _plan_mutations(good: dict, rng: random.Random) -> list[tuple[str, object]]:
    """(name, file content) of plan files that must be refused."""
    text = json.dumps(good)
    out: list[tuple[str, object]] = []
    for k in sorted(rng.sample(range(1, len(text) - 1), 8)):
        out.append((f"truncated at {k}", text[:k]))
    out += [
        ("empty", ""),
        ("blank", " \n\t"),
        ("null", "null"),
        ("a list", "[]"),
        ("a number", "3"),
        ("a string", '"plan"'),
        ("binary", bytes(range(256))),
        ("latin-1", '{"format": "footfall-plan", "robot": "r\xe9"}'.encode("latin-1")),
    ]
    required = [
        "t", "q", "v", "feet", "com", "com_velocity", "angular_momentum", "mass", "gravity",
        "friction", "clearance", "periodic", "robot", "urdf", "position_names",
        "velocity_names", "format", "version",
    ]  # fmt: skip
    for key in required:
        d = copy.deepcopy(good)
        del d[key]
        out.append((f"without {key}", d))
    wrong = {
        "number": ["text", None, {}, [], [[1, "a"]], True, "3"],
        "array": ["text", 3, None, {}, [[1, "a"]], True],
        "flag": ["text", 3, None, {}, [], [[1, "a"]], 0],
    }
    kinds = {"mass": "number", "friction": "number", "clearance": "number", "periodic": "flag"}
    for key in ("t", "q", "feet", "com", "mass", "friction", "clearance", "gravity", "periodic"):
        for value in rng.sample(wrong[kinds.get(key, "array")], 3):
            d = copy.deepcopy(good)
            d[key] = value
            out.append((f"{key} = {value!r}", d))
    for key, value in (
        ("mass", -1.0), ("mass", 0.0), ("mass", math.inf), ("friction", -0.5),
        ("friction", 0.0), ("friction", math.nan), ("clearance", -0.01),
        ("clearance", math.inf), ("version", 2), ("format", "footfall-plan-x"),
        ("robot", "ロボット🤖"), ("robot", ""), ("periodic", "yes"),
        ("position_names", ["x", "z"]), ("gravity", [0.0, 0.0, math.nan]),
    ):  # fmt: skip
        d = copy.deepcopy(good)
        d[key] = value
        out.append((f"{key} = {value!r}", d))
    n = len(good["t"])
    for name, mutate in (
        ("t with a NaN", lambda d: d["t"].__setitem__(3, math.nan)),
        ("t going back", lambda d: d["t"].__setitem__(3, -1.0)),
        ("t all zero", lambda d: d.__setitem__("t", [0.0] * n)),
        ("q with inf", lambda d: d["q"][2].__setitem__(0, math.inf)),
        ("q one row short", lambda d: d["q"].pop()),
        ("q ragged", lambda d: d["q"][1].pop()),
        ("one knot", lambda d: d.update(t=d["t"][:1], q=d["q"][:1], v=d["v"][:1])),
        ("no feet", lambda d: d.__setitem__("feet", [])),
        ("a foot without name", lambda d: d["feet"][0].pop("name")),
        ("a foot named in unicode", lambda d: d["feet"][0].__setitem__("name", "前足")),
        ("in_stance of text", lambda d: d["feet"][0].__setitem__("in_stance", ["yes"] * n)),
        ("in_stance short", lambda d: d["feet"][0]["in_stance"].pop()),
        ("in_stance of 2s", lambda d: d["feet"][0].__setitem__("in_stance", [2] * n)),
        ("force one row long", lambda d: d["feet"][1]["force"].append([0.0, 0.0, 0.0])),
        ("point of 2", lambda d: d["feet"][1].__setitem__("point", [0.0, 0.0])),
        ("feet as a dict", lambda d: d.__setitem__("feet", {"front": 1})),
        ("terrain of text", lambda d: d.__setitem__("terrain", "gap")),
        ("terrain without regions", lambda d: d.__setitem__("terrain", {"name": "x"})),
        ("terrain region NaN", lambda d: d.__setitem__(
            "terrain", {"regions": [{"x_min": 0, "x_max": math.nan, "height": 0}]})),
        ("gait of text", lambda d: d.__setitem__("gait", "walk")),
        ("solver of a list", lambda d: d.__setitem__("solver", [1])),
        ("100000 knots claimed", lambda d: d.__setitem__("t", list(range(10**5)))),
    ):  # fmt: skip
        d = copy.deepcopy(good)
        mutate(d)
        out.append((name, d))
    return out


def _terrain_mutations(rng: random.Random) -> list[tuple[str, object]]:
    good = {
        "name": "ditch",
        "regions": [
            {"x_min": -1.0, "x_max": 0.17, "height": 0.0},
            {"x_min": 0.32, "x_max": 2.0, "height": 0.0},
        ],
        "start": 0.0,
        "goal": 0.5,
    }
    text = json.dumps(good)
    out: list[tuple[str, object]] = []
    for k in sorted(rng.sample(range(1, len(text) - 1), 6)):
        out.append((f"truncated at {k}", text[:k]))
    out += [("empty", ""), ("null", "null"), ("a number", "7"), ("binary", b"\xff\xfe\x00")]
    values = ["a", None, True, [], {}, math.nan, math.inf, -math.inf]
    for key in ("x_min", "x_max", "height"):
        for value in rng.sample(values, 4):
            d = copy.deepcopy(good)
            d["regions"][rng.randrange(2)][key] = value
            out.append((f"{key} = {value!r}", d))
        d = copy.deepcopy(good)
        del d["regions"][0][key]
        out.append((f"a region without {key}", d))
    for name, mutate in (
        ("regions of text", lambda d: d.__setitem__("regions", "flat")),
        ("no regions", lambda d: d.__setitem__("regions", [])),
        ("regions as a dict", lambda d: d.__setitem__("regions", {"a": 1})),
        ("a region of 2 numbers", lambda d: d["regions"].__setitem__(0, [0.0, 1.0])),
        ("a region of text", lambda d: d["regions"].__setitem__(0, "ground")),
        ("backwards region", lambda d: d["regions"][1].update(x_min=2.0, x_max=0.32)),
        ("overlapping regions", lambda d: d["regions"][1].__setitem__("x_min", 0.1)),
        ("a point region", lambda d: d["regions"][1].__setitem__("x_max", 0.32)),
        ("start of text", lambda d: d.__setitem__("start", "here")),
        ("goal NaN", lambda d: d.__setitem__("goal", math.nan)),
        ("goal far away", lambda d: d.__setitem__("goal", 1e9)),
        ("goal behind start", lambda d: d.__setitem__("goal", -0.5)),
        ("unicode keys", lambda d: d.__setitem__("régions", d.pop("regions"))),
        ("20000 segments", lambda d: d.__setitem__(
            "regions", [{"x_min": k * 0.01, "x_max": k * 0.01 + 0.008, "height": 0.0}
                        for k in range(-100, 19900)])),
    ):  # fmt: skip
        d = copy.deepcopy(good)
        mutate(d)
        out.append((name, d))
    return out


def _robot_mutations(good: dict, folder: Path, rng: random.Random) -> list[tuple[str, object]]:
    """(name, file content) of robot files that must be refused (`good` is a
    shipped robot's ``footfall robots --json``); writes the bad URDFs they name
    into `folder`."""
    (folder / "dir.urdf").mkdir()
    not_xml = _write(folder, "not_xml.urdf", "this is not a URDF")
    urdf = (Path(footfall.__file__).parent / good["urdf"]).read_text()
    cut = _write(folder, "cut.urdf", urdf[: len(urdf) // 3])
    text = json.dumps(good)
    out: list[tuple[str, object]] = []
    for k in sorted(rng.sample(range(1, len(text) - 1), 6)):
        out.append((f"truncated at {k}", text[:k]))
    out += [
        ("empty", ""),
        ("null", "null"),
        ("a list", "[]"),
        ("a number", "3"),
        ("binary", b"\x80\x81\xff"),
        ("latin-1", '{"name": "r\xe9"}'.encode("latin-1")),
    ]
    for key in ("name", "urdf", "body", "base_joint", "feet", "body_box"):
        d = copy.deepcopy(good)
        del d[key]
        out.append((f"without {key}", d))
    for key in ("name", "frame", "point", "hip_joint", "leg_length"):
        d = copy.deepcopy(good)
        del d["feet"][rng.randrange(2)][key]
        out.append((f"a foot without {key}", d))
    foot = {
        "name": ["", 3, None],
        "frame": ["no_such_link", "", 7],
        "hip_joint": ["no_such_joint", []],
        "point": [[0.0, -0.1], [0.0, 0.0, -0.1, 0.0], "bottom", 0.1, [0.0, 0.0, math.nan],
                  [math.inf, 0.0, -0.1], [0.0, "a", 0.0]],
        "leg_length": [0.0, -0.1, math.nan, math.inf, "long", None, True],
        "radius": [-0.01, math.nan, "small"],
        "rolling": ["no", 2, None],
    }  # fmt: skip
    for key, values in foot.items():
        for value in values:
            d = copy.deepcopy(good)
            d["feet"][rng.randrange(2)][key] = value
            out.append((f"a foot's {key} = {value!r}", d))
    fields = {
        "name": ["", 3, None],
        "urdf": ["no_such.urdf", "", 3, str(folder / "dir.urdf"), str(not_xml), str(cut)],
        "body": ["no_such_link", ""],
        "base_joint": ["no_such_joint", None],
        "feet": ["front", {"front": 1}, [], ["front"], [3]],
        "body_box": [[0.1, 0.05], [-0.165, 0.055, 0.025], [0.165, math.nan, 0.025], "box", 0],
        "nominal": [[0.1], "standing", {"base_y": "high"}, {"base_y": math.nan},
                    {"no_such_q": 0.1}],
        "planar": ["yes", 1],
        "nlp_options": ["fast", [1], {"no_such_option": 1}, {"min_com_height": -1.0},
                        {"min_com_height": 0.5}, {"effort_fraction": 0.0}],
        "controller": ["neural", 3, ""],
        "description": [{"a": 1}, 3],
    }  # fmt: skip
    for key, values in fields.items():
        for value in values:
            d = copy.deepcopy(good)
            d[key] = value
            out.append((f"{key} = {value!r}", d))
    for name, mutate in (
        ("one foot", lambda d: d["feet"].pop()),
        ("two feet of one name", lambda d: d["feet"][1].__setitem__("name", "front")),
        ("feet left and right", lambda d: [f.__setitem__("name", n)
                                           for f, n in zip(d["feet"], ("left", "right"))]),
        ("a foot on the body", lambda d: d["feet"][0].__setitem__("frame", "body")),
        ("unicode keys", lambda d: d.__setitem__("fëet", d.pop("feet"))),
    ):  # fmt: skip
        d = copy.deepcopy(good)
        mutate(d)
        out.append((name, d))
    return out


#: --speed / --stride values of `footfall sweep` that must be refused
SWEEP_GRIDS = [
    "", "0.2:0.6", "a:b:c", ":::", "1:2:3:4", "0.2:0.6:0", "0.2:0.6:-3", "0.2:0.6:2.5",
    "0.2:0.6:1", "0.2:0.6:x", "nan", "inf", "-inf", "1e999", "-0.3", "0", "0:0.5:5",
    "-0.3:0.3:3", "0.1:nan:3", "0.1:1:102", "0.1:1:100000000", "١٢", "0.2:0.6:١٢", "0.2,0.4",
]  # fmt: skip

SCHEDULE_STRINGS = [
    "",
    ";;;",
    "front=",
    "front=#..##",
    "front=#..##;back=#.#",
    "front=#..y#;back=##..#",
    "front=#..■#;back=##..#",
    "left=#..##;back=##..#",
    "front=#..##;back=##..#;middle=#####",
    "front=#..##;front=##..#;back=#####",
    "front=#.#;back=#.#",
    "#..##;##..#;#####",
    "front=2..22;back=22..2",
    "front=" + "#" * 100000 + ";back=" + "#" * 100000,
    "front:##..##:##;back=##",
    "前=#..##;后=##..#",
    "front=#....;back=.....",
    "front=#..##\nback=##..#",
]


def _schedule_files(folder: Path) -> list[tuple[str, Path]]:
    files = [
        ("empty json", _write(folder, "empty.json", "")),
        ("json list", _write(folder, "list.json", [[1, 0, 1, 1, 1], [1, 1, 0, 1, 1]])),
        ("json null", _write(folder, "null.json", "null")),
        ("json truncated", _write(folder, "cut.json", '{"front": "#..#')),
        ("json rows of 2s", _write(folder, "twos.json", {"front": [2] * 6, "back": [1] * 6})),
        ("json rows nested", _write(folder, "nest.json", {"front": [[1]] * 6, "back": [1] * 6})),
        ("json rows of numbers", _write(folder, "num.json", {"front": 5, "back": 6})),
        ("json row of text", _write(folder, "text.json", {"front": [1, "a"], "back": "#####"})),
        ("json wrapped wrong", _write(folder, "wrap.json", {"schedule": "front=#####"})),
        ("json missing foot", _write(folder, "miss.json", {"front": "#..###"})),
        ("json unicode foot", _write(folder, "uni.json", {"前": "#####", "back": "#####"})),
        ("json binary", _write(folder, "bin.json", b"\x80\x81\x82")),
        ("json huge", _write(folder, "huge.json", {"front": "#" * 10**5, "back": "#" * 10**5})),
        ("txt empty", _write(folder, "empty.txt", "")),
        ("txt binary", _write(folder, "bin.txt", bytes(range(128, 256)))),
        ("txt bad lines", _write(folder, "bad.txt", "front: #..##\nback ##..#\n")),
        ("txt lengths", _write(folder, "len.txt", "front: #..##\nback: ##..##\n")),
        ("sched bad char", _write(folder, "x.sched", "front=#..##;back=##..?")),
    ]
    folder_named = folder / "dir.json"
    folder_named.mkdir()
    files.append(("a folder named .json", folder_named))
    files.append(("a missing .txt", folder / "missing.txt"))
    return files


def _option_cases(plan_file: Path, rng: random.Random) -> list[tuple[str, list[str]]]:
    """(case, argv) of option values that must be refused."""
    numbers = {
        ("plan", "walk"): {
            "--speed": ["0", "-0.3", "5", "1e9"],
            "--stride": ["0", "-1", "3"],
            "--knots": ["4", "100000", "-21", "21.5"],
            "--friction": ["0", "-1", "1e6"],
            "--clearance": ["-0.01", "1"],
            "--min-com-height": ["0", "-0.07", "2"],
            "--strides": ["0", "-3", "1000000"],
            "--period-slack": ["-0.1", "2"],
        },
        ("show", plan_file): {"--strides": ["0", "10000"], "--fps": ["0", "-30", "1e6"]},
        ("simulate", plan_file): {
            "--strides": ["0", "100000"],
            "--friction": ["0", "-1"],
            "--friction-scale": ["0", "-2", "1e9"],
            "--mass-error": ["-1", "-5", "1e3"],
            "--settle": ["-1", "1e7"],
        },
        ("cross",): {
            "--start": ["1e9"],
            "--goal": ["-1e9", "1e9"],
            "--knots": ["3", "100000", "2.5"],
            "--duration": ["0", "-1", "1e6"],
            "--partitions": ["0", "1000000"],
            "--friction": ["0", "-1", "1e9"],
            "--max-switches": ["0", "-1"],
            "--min-swing": ["0", "1000"],
            "--min-stance": ["0", "1000"],
            "--max-foot-spread": ["0", "-0.2"],
            "--min-com-above-feet": ["0", "0.5"],
            "--handover": ["-1", "1000"],
            "--time-limit": ["0", "-60", "1e9"],
            "--node-limit": ["0", "-1", "1e3", "99999999999"],
            "--gap": ["1", "-0.01", "5"],
        },
        ("compare",): {
            "--time-limit": ["0", "1e9"],
            "--node-limit": ["0", "-5"],
            "--knots": ["2", "100000"],
        },
        ("sweep", "walk"): {
            "--speed": SWEEP_GRIDS,
            "--stride": rng.sample(SWEEP_GRIDS, 8),
            "--max-iter": ["0", "-1", "2.5"],
            "--workers": ["0", "-2", "1.5", "100000"],
        },
    }
    cases = []
    for command, options in numbers.items():
        for option, values in options.items():
            pool = values + rng.sample(BAD_NUMBERS, 3)
            for value in pool:
                cases.append((f"{' '.join(map(str, command))} {option} {value!r}",
                               [*command, f"{option}={value}"]))  # fmt: skip
    names = [
        ["plan", "hop"],
        ["plan", "wälk"],
        ["plan", ""],
        ["plan", "walk", "--solver", "cplex"],
        ["plan", "walk", "--cost", "cheap"],
        ["plan", "walk", "--force-gating", "never"],
        ["plan", "walk", "--solver-option", "no equals sign"],
        ["plan", "walk", "--robot", "spot"],
        ["plan", "walk", "--robot", ""],
        ["robots", "--all"],
        ["simulate", plan_file, "--contact", "soft"],
        ["simulate", plan_file, "--controller", "neural"],
        ["simulate", plan_file, "--delay", "0.5"],
        ["simulate", plan_file, "--delay", "-1"],
        ["simulate", plan_file, "--sensor-noise"],
        ["simulate", plan_file, "--interpolation", "quintic"],
        ["simulate", plan_file, "--push", "0.3"],
        ["simulate", plan_file, "--push", "nan,0.5"],
        ["simulate", plan_file, "--push", "0.3,1e9"],
        ["simulate", plan_file, "--push", "a,b"],
        ["cross", "--terrain", "lava"],
        ["cross", "--terrain", "ダム"],
        ["cross", "--terrain", ""],
        ["cross", "--solver", "cplex"],
        ["cross", "--foothold-mode", "target"],
        ["cross", "--refine", "--foothold-mode", "aim"],
        ["cross", "--refine", "--nlp-guess", "miqp"],
        ["cross", "--refine", "--min-com-height", "0"],
        ["cross", "--contact", "hydroelastic"],
        ["cross", "--controller", "mpc"],
        ["cross", "--integration", "trapezoidal"],
        ["cross", "--refine", "--integration", "rk4"],
        ["cross", "--simulate", "--controller", "neural"],
        ["compare", "--tasks", "lava"],
        ["compare", "--methods", "milp"],
        ["compare", "--quick", "--tasks", "gap"],
        ["sweep", "hop"],
        ["sweep", "wälk"],
        ["sweep", ""],
        ["sweep", "walk", "--robot", "spot"],
        ["sweep", "walk", "--robot", "missing.json"],
        ["sweep", "walk", "--workers", "2", "--scheduler", "tcp://127.0.0.1:9"],
        ["sweep", "walk", "--speed", "0.1:1:101", "--stride", "0.1:0.3:101"],
        ["sweep", "walk", "--speed", "0.1:1:100", "--stride", "0.1:0.3:101"],
        ["gaits", "--verbose"],
        ["nosuchcommand"],
        [],
    ]
    cases += [(" ".join(map(str, argv)) or "(no command)", argv) for argv in names]
    return cases


# -------------------------------------------------------------------- tests
@pytest.fixture(scope="module")
def good_plan(tmp_path_factory, request):
    """A valid plan file (the shipped walk) and its content."""
    plan = request.getfixturevalue("walk_plan")
    folder = tmp_path_factory.mktemp("good")
    path = plan.save(folder / "walk.json")
    return path, json.loads(path.read_text())


def test_bad_plan_files_are_refused(tmp_path, capsys, good_plan):
    _, good = good_plan
    rng = random.Random(SEED)
    inputs = tmp_path / "in"
    inputs.mkdir()
    cases = []
    for k, (name, content) in enumerate(_plan_mutations(good, rng)):
        path = _write(inputs, f"plan{k}.json", content)
        cases.append((f"show: plan file {name}", ["show", path, "--no-animation",
                                                  "--out", tmp_path / f"show{k}"]))  # fmt: skip
        if k % 2 == 0:  # simulate reads plan files the same way: every other one
            cases.append((f"simulate: plan file {name}", ["simulate", path, "--no-animation",
                          "--no-figures", "--out", tmp_path / f"sim{k}"]))  # fmt: skip
    (inputs / "folder.json").mkdir()
    for command in ("show", "simulate"):
        cases.append((f"{command}: a folder", [command, inputs / "folder.json"]))
        cases.append((f"{command}: a missing file", [command, inputs / "missing.json"]))
    # the default output folder is the plan's own: a refused plan writes nothing there
    cases.append(("show: default out", ["show", inputs / "plan0.json"]))
    _check_all(capsys, tmp_path, cases, at_least=120)


def test_bad_terrain_files_are_refused(tmp_path, capsys):
    rng = random.Random(SEED + 1)
    inputs = tmp_path / "in"
    inputs.mkdir()
    cases = []
    for k, (name, content) in enumerate(_terrain_mutations(rng)):
        path = _write(inputs, f"terrain{k}.json", content)
        cases.append((f"cross: terrain file {name}", ["cross", "--terrain", path,
                      "--no-figures", "--no-animation", "--out", tmp_path / f"o{k}"]))  # fmt: skip
    (inputs / "dir.json").mkdir()
    cases.append(("cross: a folder", ["cross", "--terrain", inputs / "dir.json"]))
    cases.append(("cross: a missing file", ["cross", "--terrain", inputs / "none.json"]))
    _check_all(capsys, tmp_path, cases, at_least=40)


def test_bad_robot_files_are_refused(tmp_path, capsys):
    """--robot FILE.json of `plan`, and of `cross` and `sweep` for every third:
    each a one-line error before any solve, nothing written."""
    from footfall.robot import CONTROLLERS
    from footfall.sim.run import CONTROLLERS as SIMULATED

    assert set(CONTROLLERS) == set(SIMULATED), "a robot file names the simulation's controllers"
    rng = random.Random(SEED + 3)
    inputs = tmp_path / "in"
    inputs.mkdir()
    good = footfall.get_robot("planar_littledog").to_dict()
    cases = []
    for k, (name, content) in enumerate(_robot_mutations(good, inputs, rng)):
        path = _write(inputs, f"robot{k}.json", content)
        cases.append((f"plan: robot file {name}", ["plan", "walk", "--robot", path,
                      "--no-figures", "--no-animation", "--out", tmp_path / f"p{k}"]))  # fmt: skip
        if k % 3 == 0 and "nlp_options" not in name:  # the sweep's points read those
            cases.append((f"sweep: robot file {name}", ["sweep", "walk", "--robot", path,
                          "--out", tmp_path / f"s{k}"]))  # fmt: skip
        if k % 3 == 1 and "feet left" not in name:  # wrong only for the walk's schedule
            cases.append((f"cross: robot file {name}", ["cross", "--robot", path,
                          "--node-limit", "1", "--no-figures", "--no-animation",
                          "--out", tmp_path / f"c{k}"]))  # fmt: skip
    (inputs / "dir.json").mkdir()
    for command in (["plan", "walk"], ["sweep", "walk"], ["cross"]):
        cases.append((f"{command[0]}: a folder", [*command, "--robot", inputs / "dir.json",
                      "--out", tmp_path / "x"]))  # fmt: skip
        cases.append((f"{command[0]}: a missing file", [*command, "--robot", inputs / "no.json",
                      "--out", tmp_path / "x"]))  # fmt: skip
    _check_all(capsys, tmp_path, cases, at_least=150)


def test_bad_schedules_are_refused(tmp_path, capsys):
    inputs = tmp_path / "in"
    inputs.mkdir()
    cases = []
    for k, text in enumerate(SCHEDULE_STRINGS):
        cases.append((f"plan --schedule {text[:30]!r}", ["plan", "walk", "--schedule", text,
                      "--no-figures", "--out", tmp_path / f"s{k}"]))  # fmt: skip
    for k, (name, path) in enumerate(_schedule_files(inputs)):
        cases.append((f"plan --schedule file: {name}", ["plan", "walk", "--schedule", path,
                      "--no-figures", "--out", tmp_path / f"f{k}"]))  # fmt: skip
    _check_all(capsys, tmp_path, cases, at_least=35)


def test_bad_option_values_are_refused(tmp_path, capsys, good_plan):
    plan_file, _ = good_plan
    rng = random.Random(SEED + 2)
    cases = [
        (case, [*argv, "--out", tmp_path / f"o{k}"] if argv[0] not in ("gaits", "robots") else argv)
        for k, (case, argv) in enumerate(_option_cases(plan_file, rng))
        if argv != ["nosuchcommand"] and argv
    ]
    cases += [("no command", []), ("an unknown command", ["nosuchcommand"])]
    _check_all(capsys, tmp_path, cases, at_least=260)


@pytest.mark.parametrize(
    "argv",
    [
        ["plan", "walk", "--knots", "100000"],
        ["show", "{truncated}"],
        ["cross", "--terrain", "{terrain}"],
        ["plan", "walk", "--schedule", "{schedule}"],
        ["simulate", "{folder}"],
    ],
    ids=["knots", "plan-file", "terrain-file", "schedule-file", "folder"],
)
def test_bad_input_as_a_real_process(tmp_path, good_plan, argv):
    """The same refusals from a shell: exit 2, one line, no traceback."""
    path, _ = good_plan
    files = {
        "{truncated}": _write(tmp_path, "cut.json", path.read_text()[:500]),
        "{terrain}": _write(tmp_path, "t.json", {"regions": [[0, "a", 0]]}),
        "{schedule}": _write(tmp_path, "s.txt", "front: #..y#\nback: ##..#\n"),
        "{folder}": tmp_path,
    }
    argv = [str(files.get(a, a)) for a in argv]
    before = _tree(tmp_path)
    r = subprocess.run(
        [sys.executable, "-m", "footfall.cli", *argv, "--out", str(tmp_path / "out")],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert r.returncode == 2, r.stderr
    assert len(r.stderr.strip().splitlines()) == 1 and "Traceback" not in r.stderr, r.stderr
    assert _tree(tmp_path) == before
