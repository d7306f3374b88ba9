import numpy as np
import pytest

from footfall.errors import ScheduleError
from footfall.gaits import GAITS, get_gait, parse_schedule, resample


def test_shipped_schedules():
    walk, run = get_gait("walk"), get_gait("run")
    assert walk.knots == run.knots == 21
    assert walk.schedule.any(axis=0).all()  # a foot down at every knot
    assert (~run.schedule.any(axis=0)).sum() >= 3  # flight knots
    both = walk.schedule.all(axis=0)
    assert both.sum() == 2 and both[0] and both[-1]  # double support only at the wrap
    for g in GAITS.values():  # knot N-1 is knot 0 (mirrored left to right for a trot)
        first = g.schedule[g.mirror_pairs(), 0] if g.mirrored else g.schedule[:, 0]
        assert np.array_equal(first, g.schedule[:, -1])


def test_parse_forms(tmp_path):
    a = parse_schedule("front=#..#;back=.##.")
    b = parse_schedule("1001, 0110")
    assert np.array_equal(a, b)
    f = tmp_path / "s.json"
    f.write_text('{"front": "#..#", "back": [0, 1, 1, 0]}')
    assert np.array_equal(parse_schedule(str(f)), a)
    t = tmp_path / "s.txt"
    t.write_text("front: #..#\nback: .##.\n")
    assert np.array_equal(parse_schedule(str(t)), a)


def test_parse_errors(tmp_path):
    with pytest.raises(ScheduleError, match="does not exist"):
        parse_schedule(str(tmp_path / "missing.json"))
    bad = tmp_path / "bad.json"
    bad.write_text("{not json")
    with pytest.raises(ScheduleError, match="not valid JSON"):
        parse_schedule(str(bad))
    with pytest.raises(ScheduleError, match="rows but the robot has 2 feet"):
        parse_schedule("#..#;#..#;#..#")


def test_resample_keeps_phase():
    walk = get_gait("walk")
    g = walk.with_(knots=41)
    assert g.knots == 41
    assert np.array_equal(g.schedule[:, 0], g.schedule[:, -1])
    assert abs(g.schedule.mean() - walk.schedule.mean()) < 0.05
    assert resample(walk.schedule, 21).shape == (2, 21)
