"""Terrains: registry, heights and gaps, plan-file form, files, free space."""

import json
import math

import numpy as np
import pytest

from footfall.errors import FootfallError, UnknownNameError
from footfall.plan import FLAT_TERRAIN
from footfall.terrain import (
    TERRAINS,
    Region,
    Terrain,
    TerrainError,
    get_terrain,
    load_terrain,
)

REQUIRED = {"flat", "gap", "gaps", "stepping_stones", "step_up", "step_down"}


def test_registry_has_the_named_terrains():
    assert REQUIRED <= set(TERRAINS)
    for name in REQUIRED:
        assert get_terrain(name).name == name


def test_unknown_terrain_lists_the_known_ones():
    with pytest.raises(UnknownNameError) as e:
        get_terrain("lava")
    msg = str(e.value)
    assert "lava" in msg
    for name in REQUIRED:
        assert name in msg


def test_height_is_the_segment_height_and_nan_over_a_gap():
    t = get_terrain("gap")
    (g0, g1) = t.gaps()[0]
    assert t.height(g0 - 0.05) == 0.0
    assert math.isnan(t.height(0.5 * (g0 + g1)))
    assert t.height(g1 + 0.05) == 0.0
    xs = np.array([g0 - 0.05, 0.5 * (g0 + g1), g1 + 0.05])
    hs = t.height(xs)
    assert hs.shape == (3,) and np.isnan(hs[1]) and hs[0] == hs[2] == 0.0


def test_steps_have_two_levels_and_the_edge_takes_the_higher():
    up, down = get_terrain("step_up"), get_terrain("step_down")
    edge = up.regions[0].x_max
    assert up.height(edge - 0.1) < up.height(edge + 0.1)
    assert down.height(edge - 0.1) > down.height(edge + 0.1)
    assert up.height(edge) == max(r.height for r in up.regions)
    assert up.gaps() == [] and down.gaps() == []


def test_gaps_of_the_registered_terrains():
    assert get_terrain("flat").gaps() == []
    assert len(get_terrain("gap").gaps()) == 1
    assert len(get_terrain("gaps").gaps()) >= 2
    stones = get_terrain("stepping_stones")
    assert len(stones.gaps()) >= 3
    assert all(b > a for a, b in stones.gaps())


def test_plan_file_form_round_trips():
    for t in TERRAINS.values():
        d = t.to_dict()
        assert d["name"] == t.name
        assert all(set(r) == {"x_min", "x_max", "height"} for r in d["regions"])
        back = Terrain.from_dict(json.loads(json.dumps(d)))
        assert back.regions == t.regions and back.name == t.name
        assert (back.start, back.goal) == (t.start, t.goal)


def test_reads_the_plan_flat_terrain():
    t = Terrain.from_dict(FLAT_TERRAIN.to_dict())
    assert t == FLAT_TERRAIN
    assert t.height(0.0) == 0.0 and t.height(-99.0) == 0.0


def test_height_of_an_array_is_the_height_of_each_x():
    """The array form agrees with the scalar one: over a gap, on a step's
    edge (the higher segment), and in the array's shape."""
    t = Terrain.from_dict(
        {
            "regions": [
                {"x_min": -1.0, "x_max": 0.1, "height": 0.0},
                {"x_min": 0.2, "x_max": 0.5, "height": 0.05},
                {"x_min": 0.5, "x_max": 1.0, "height": 0.02},
            ]
        }
    )
    xs = np.array([[-1.0, 0.0, 0.1, 0.15], [0.2, 0.5, 0.7, 2.0]])
    hs = t.height(xs)
    assert hs.shape == xs.shape
    want = [t.height(float(x)) for x in xs.ravel()]
    np.testing.assert_array_equal(hs.ravel(), want)
    assert np.isnan(hs[0, 3]) and hs[1, 1] == 0.05 and np.isnan(hs[1, 3])


def test_regions_are_sorted_and_validated():
    t = Terrain("t", (Region(1.0, 2.0, 0.0), Region(-1.0, 0.5, 0.1)))
    assert [r.x_min for r in t.regions] == [-1.0, 1.0]
    with pytest.raises(TerrainError, match="overlap"):
        Terrain("t", (Region(0.0, 1.0, 0.0), Region(0.5, 2.0, 0.0)))
    with pytest.raises(TerrainError, match="greater"):
        Terrain("t", (Region(1.0, 0.0, 0.0),))
    with pytest.raises(TerrainError, match="no contact regions"):
        Terrain("t", ())


def test_load_terrain_from_file(tmp_path):
    path = tmp_path / "ledge.json"
    path.write_text(
        json.dumps({"regions": [[-1, 0.2, 0.0], {"x_min": 0.3, "x_max": 2, "height": 0.02}]})
    )
    t = load_terrain(path)
    assert t.name == "ledge"
    assert t.height(0.25) != t.height(0.25)  # nan: a gap
    assert t.height(1.0) == pytest.approx(0.02)
    assert get_terrain(str(path)).regions == t.regions


@pytest.mark.parametrize(
    "content, match",
    [
        ("{not json", "not valid JSON"),
        (json.dumps({"name": "x"}), "regions"),
        (json.dumps({"regions": [{"x_min": 0, "height": 0}]}), "x_max"),
        (json.dumps({"regions": [{"x_min": "a", "x_max": 1, "height": 0}]}), "numbers"),
        (json.dumps({"regions": [[0, 1, 0], [0.5, 2, 0]]}), "overlap"),
        (json.dumps(3), "JSON object"),
    ],
)
def test_bad_terrain_files_give_clear_errors(tmp_path, content, match):
    path = tmp_path / "bad.json"
    path.write_text(content)
    with pytest.raises(TerrainError, match=match):
        load_terrain(path)


def test_missing_terrain_file(tmp_path):
    with pytest.raises(FootfallError, match="no such terrain file"):
        load_terrain(tmp_path / "nope.json")


def _effective_ground(t: Terrain, x: float) -> float:
    for a, b, g in t.ground_profile():
        if a - 1e-12 <= x <= b + 1e-12:
            return g
    return math.nan


def _dilated_ground(t: Terrain, x: float, eps: float) -> float:
    """Highest effective ground within eps of x."""
    lo, hi = t.x_range
    return max(
        g for a, b, g in t.ground_profile() if a <= min(x + eps, hi) and b >= max(x - eps, lo)
    )


@pytest.mark.parametrize("name", sorted(REQUIRED))
def test_free_boxes_cover_exactly_the_space_clear_of_the_ground(name):
    t = get_terrain(name).clipped(-0.5, 1.2)
    eps = 0.01
    boxes = t.free_regions(eps)
    rng = np.random.default_rng(0)
    lo, hi = t.x_range
    xs = np.concatenate(
        [
            rng.uniform(lo, hi, 400),
            [r.x_max + d for r in t.regions for d in (-2 * eps, -eps / 2, eps / 2, 2 * eps)],
        ]
    )
    for x in xs[(xs >= lo) & (xs <= hi)]:
        g = _dilated_ground(t, x, eps)
        for z in (g + eps + 1e-6, g + eps + 0.05, g + eps - 1e-3):
            inside = any(b.x_min <= x <= b.x_max and b.z_min <= z <= b.z_max for b in boxes)
            assert inside == (z >= g + eps), (x, z, g)
    # over a gap the swing foot may not dip below the lower neighbour
    for a, b in t.gaps():
        x = 0.5 * (a + b)
        left, right = t.height(a - 1e-6), t.height(b + 1e-6)
        assert _effective_ground(t, x) == min(left, right)


def test_clipped_keeps_only_the_window():
    t = get_terrain("gaps").clipped(0.0, 0.5)
    assert t.x_range == (0.0, 0.5)
    assert len(t.gaps()) == 2
    with pytest.raises(TerrainError):
        get_terrain("gap").clipped(0.18, 0.3)  # inside the gap: no ground
