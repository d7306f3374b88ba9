"""Figures, animation and `footfall show`, on a small synthetic plan.

The plan is kinematically consistent (Drake forward kinematics): the robot
stands on both feet, fixed on flat ground, and sways fore and aft with both legs
parallel, so the body moves on a circle of the leg length. Forces are m*g/2 per
foot. It is not a dynamically consistent plan; the viewers do not need one.
"""

from __future__ import annotations

import base64
import dataclasses
import json
import re
import struct
from pathlib import Path

import numpy as np
import pytest

import footfall
from footfall.cli import main
from footfall.plan import FootTrajectory, Plan
from footfall.robot import get_robot

PNG_MAGIC = b"\x89PNG\r\n\x1a\n"
N = 9
SWAY = 0.25  # hip angle amplitude [rad]


def sway_plan(terrain: dict | None = None, n: int = N) -> Plan:
    robot = get_robot("planar_littledog")
    plant = robot.make_plant()
    ctx = plant.CreateDefaultContext()
    names = robot.position_names
    t = np.linspace(0.0, 0.4, n)
    w = 2 * np.pi / t[-1]
    theta = SWAY * np.sin(w * t)
    dtheta = SWAY * w * np.cos(w * t)
    leg = robot.feet[0].leg_length
    q = np.zeros((n, len(names)))
    v = np.zeros((n, len(robot.velocity_names)))
    # Both legs parallel at angle theta, feet fixed at x = +-0.101, z = 0:
    # the body origin is the foot point moved back along the leg.
    q[:, names.index("base_x")] = -leg * np.sin(theta)
    q[:, names.index("base_y")] = leg * np.cos(theta)
    q[:, names.index("front_hip_q")] = theta
    q[:, names.index("back_hip_q")] = theta
    vnames = robot.velocity_names
    v[:, vnames.index("base_vx")] = -leg * np.cos(theta) * dtheta
    v[:, vnames.index("base_vy")] = -leg * np.sin(theta) * dtheta
    v[:, vnames.index("front_hip_w")] = dtheta
    v[:, vnames.index("back_hip_w")] = dtheta
    feet, com, com_v = [], np.zeros((n, 3)), np.zeros((n, 3))
    weight = robot.mass * 9.81
    for foot in robot.feet:
        frame = plant.GetFrameByName(foot.frame)
        pos = np.zeros((n, 3))
        for k in range(n):
            plant.SetPositions(ctx, q[k])
            pos[k] = frame.CalcPoseInWorld(ctx).multiply(np.array(foot.point))
        force = np.tile([0.0, 0.0, weight / 2], (n - 1, 1))
        feet.append(
            FootTrajectory(
                foot.name, foot.frame, np.array(foot.point), np.ones(n, dtype=bool), pos, force
            )
        )
    for k in range(n):
        plant.SetPositions(ctx, q[k])
        plant.SetVelocities(ctx, v[k])
        com[k] = plant.CalcCenterOfMassPositionInWorld(ctx)
        com_v[k] = plant.CalcCenterOfMassTranslationalVelocityInWorld(ctx)
    kwargs = {} if terrain is None else {"terrain": terrain}
    return Plan.for_robot(
        robot,
        position_names=names,
        t=t,
        q=q,
        v=v,
        feet=feet,
        com=com,
        com_velocity=com_v,
        angular_momentum=np.zeros((n, 3)),
        mass=robot.mass,
        friction=0.8,
        clearance=0.01,
        periodic=True,
        method="nlp",
        gait={"name": "sway"},
        **kwargs,
    )


def png_size(path: Path) -> tuple[int, int]:
    data = path.read_bytes()
    assert data[:8] == PNG_MAGIC, f"{path.name} is not a PNG"
    assert data[12:16] == b"IHDR"
    return struct.unpack(">II", data[16:24])


@pytest.fixture(scope="module")
def plan() -> Plan:
    return sway_plan()


def test_synthetic_plan_is_kinematically_consistent(plan):
    # The fixture itself: feet stay put on the ground while the body sways.
    for f in plan.feet:
        assert np.allclose(f.position[:, 2], 0.0, atol=1e-12)
        assert np.ptp(f.position[:, 0]) < 1e-12
    assert np.ptp(plan.position("base_x")) > 0.04


def test_save_figures_writes_valid_pngs(plan, tmp_path):
    from footfall.viz import save_figures

    paths = save_figures(plan, tmp_path / "figs")
    assert [p.name for p in paths] == [
        "modes.png",
        "joints.png",
        "body.png",
        "forces.png",
        "feet.png",
    ]
    for p in paths:
        w, h = png_size(p)
        assert 600 <= w <= 3000 and 250 <= h <= 2500, (p.name, w, h)
        assert p.stat().st_size > 10_000, p.name  # a drawn figure, not a blank canvas
    # No temporary files left behind by the atomic writes.
    assert sorted(x.name for x in (tmp_path / "figs").iterdir()) == sorted(p.name for p in paths)


def test_snapshot_draws_the_robot_in_its_colours(plan, tmp_path):
    import matplotlib.image as mpimg

    from footfall.viz import plot_snapshot

    path = plot_snapshot(plan, tmp_path / "snapshot.png", panels=3)
    img = mpimg.imread(path)[..., :3]
    # The legs are drawn in the URDF colours: front orange, back blue.
    orange = np.all(np.abs(img - [0.90, 0.45, 0.10]) < 0.06, axis=-1).sum()
    blue = np.all(np.abs(img - [0.15, 0.45, 0.85]) < 0.06, axis=-1).sum()
    assert orange > 200 and blue > 200, (orange, blue)


def test_snapshot_rejects_knots_outside_the_plan(plan, tmp_path):
    from footfall.errors import ParameterError
    from footfall.viz import plot_snapshot

    with pytest.raises(ParameterError, match="outside"):
        plot_snapshot(plan, tmp_path / "s.png", knots=[0, N + 3])
    assert not (tmp_path / "s.png").exists()


def _unpack(b: bytes, i: int = 0):
    """Just enough of msgpack to read Meshcat's commands: (value, next index)."""
    c = b[i]
    if c <= 0x7F:
        return c, i + 1
    if c >= 0xE0:
        return c - 256, i + 1
    if 0x80 <= c <= 0x9F or 0xDC <= c <= 0xDF:  # array or map
        if c <= 0x9F:
            n, i = c & 0x0F, i + 1
        else:
            w = 2 if c in (0xDC, 0xDE) else 4
            n, i = int.from_bytes(b[i + 1 : i + 1 + w], "big"), i + 1 + w
        items = []
        for _ in range(2 * n if c <= 0x8F or c >= 0xDE else n):
            v, i = _unpack(b, i)
            items.append(v)
        is_map = c <= 0x8F or c >= 0xDE
        return (dict(zip(items[::2], items[1::2], strict=True)) if is_map else items), i
    if 0xA0 <= c <= 0xBF or c in (0xD9, 0xDA, 0xDB):
        w = {0xD9: 1, 0xDA: 2, 0xDB: 4}.get(c, 0)
        n = c & 0x1F if not w else int.from_bytes(b[i + 1 : i + 1 + w], "big")
        i += 1 + w
        return b[i : i + n].decode(), i + n
    if c in (0xC4, 0xC5, 0xC6):
        w = {0xC4: 1, 0xC5: 2, 0xC6: 4}[c]
        n = int.from_bytes(b[i + 1 : i + 1 + w], "big")
        return b[i + 1 + w : i + 1 + w + n], i + 1 + w + n
    if c in (0xC7, 0xC8, 0xC9):  # ext: Meshcat's typed arrays
        w = {0xC7: 1, 0xC8: 2, 0xC9: 4}[c]
        n = int.from_bytes(b[i + 1 : i + 1 + w], "big")
        return b[i + 2 + w : i + 2 + w + n], i + 2 + w + n
    if 0xD4 <= c <= 0xD8:  # fixext
        n = 1 << (c - 0xD4)
        return b[i + 2 : i + 2 + n], i + 2 + n
    if c == 0xC0:
        return None, i + 1
    if c in (0xC2, 0xC3):
        return c == 0xC3, i + 1
    if c == 0xCA:
        return struct.unpack(">f", b[i + 1 : i + 5])[0], i + 5
    if c == 0xCB:
        return struct.unpack(">d", b[i + 1 : i + 9])[0], i + 9
    widths = {0xCC: 1, 0xCD: 2, 0xCE: 4, 0xCF: 8, 0xD0: 1, 0xD1: 2, 0xD2: 4, 0xD3: 8}
    if c in widths:
        w = widths[c]
        return int.from_bytes(b[i + 1 : i + 1 + w], "big", signed=c >= 0xD0), i + 1 + w
    raise ValueError(f"msgpack type 0x{c:02x} not handled")


def meshcat_commands(html: str) -> list[dict]:
    payloads = re.findall(r"data:application/octet-binary;base64,([A-Za-z0-9+/=]+)", html)
    return [_unpack(base64.b64decode(p))[0] for p in payloads]


def test_animation_is_self_contained_and_replays_the_plan(plan, tmp_path):
    from footfall.viz import save_animation
    from footfall.viz.animation import FORCE_SCALE

    terrain = {
        "name": "gap",
        "regions": [
            {"x_min": -1.0, "x_max": 0.05, "height": 0.0},
            {"x_min": 0.15, "x_max": 1.0, "height": 0.02},
        ],
    }
    path = save_animation(sway_plan(terrain), tmp_path / "anim.html", strides=2, fps=30)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["anim.html"]
    html = path.read_text()
    assert "<html" in html[:1000].lower()
    assert not re.search(r"<script[^>]+src\s*=\s*[\"']?(https?:)?//", html, re.I)
    commands = meshcat_commands(html)
    # Terrain: one box per segment, its top face at the segment height.
    boxes = {
        c["path"]: c
        for c in commands
        if c["type"] == "set_transform" and c["path"].startswith("/footfall/terrain/")
    }
    assert sorted(boxes) == ["/footfall/terrain/region_0", "/footfall/terrain/region_1"]
    z_centre = [boxes[p]["matrix"][14] for p in sorted(boxes)]
    assert z_centre[1] - z_centre[0] == pytest.approx(0.02)
    # The recording: two cycles of 0.4 s at 30 fps, the body following the plan.
    (anim,) = [c for c in commands if c["type"] == "set_animation"]
    assert anim["options"]["play"] and anim["options"]["repetitions"] > 1000
    tracks = {a["path"]: {t["name"]: t for t in a["clip"]["tracks"]} for a in anim["animations"]}
    fps = {a["path"]: a["clip"]["fps"] for a in anim["animations"]}
    body_path = next(k for k in tracks if k.endswith("/body"))
    keys = tracks[body_path][".position"]["keys"]
    assert len(keys) == int(0.8 * 30) + 1
    t = np.array([k["time"] for k in keys]) / fps[body_path]
    x = np.array([k["value"][0] for k in keys])
    z = np.array([k["value"][2] for k in keys])
    base_x = plan.position("base_x")
    t_plan = np.concatenate([plan.t, plan.t[1:] + plan.duration])
    assert np.allclose(x, np.interp(t, t_plan, np.r_[base_x, base_x[1:]]), atol=1e-9)
    assert np.allclose(
        z,
        np.interp(t, t_plan, np.r_[plan.position("base_y"), plan.position("base_y")[1:]]),
        atol=1e-9,
    )
    # Force arrows: m*g/2 per foot, FORCE_SCALE per m*g, shown throughout (both feet in stance).
    arrow = tracks["/footfall/forces/front"]
    lengths = [k["value"][2] for k in arrow[".scale"]["keys"]]
    assert np.allclose(lengths, FORCE_SCALE / 2)
    assert all(k["value"] for k in arrow[".visible"]["keys"])


def test_simulation_animation_replays_the_log_beside_the_plan(tmp_path):
    """The one Meshcat writer on a simulation: the robot where the log has
    it, the plan as a ghost where the reference has it, the simulated foot
    forces as arrows of FORCE_SCALE per body weight."""
    import footfall.sim as fs
    from footfall.sim.reference import standing_plan
    from footfall.viz import save_sim_animation
    from footfall.viz.animation import FORCE_SCALE

    plan = standing_plan(duration=0.3, knots=4)
    r = fs.simulate(plan, strides=1, controller="pd", push=(0.1, 0.3))
    html = save_sim_animation(r, tmp_path / "sim.html", fps=30).read_text()
    assert not re.search(r"<script[^>]+src\s*=\s*[\"']?(https?:)?//", html, re.I)
    commands = meshcat_commands(html)
    (anim,) = [c for c in commands if c["type"] == "set_animation"]
    tracks = {a["path"]: {t["name"]: t for t in a["clip"]["tracks"]} for a in anim["animations"]}
    frames = np.arange(0.0, r.log.t[-1] + 1e-9, 1 / 30)
    k = np.searchsorted(r.log.t, frames)
    body = next(p for p in tracks if p.endswith("/body") and "ghost" not in p)
    x = np.array([key["value"][0] for key in tracks[body][".position"]["keys"]])
    np.testing.assert_allclose(x, r.log.q[k, 0], atol=1e-9)  # pushed forward: not the plan's
    assert x.max() > 1e-3
    ghost = np.array(
        [key["value"][0] for key in tracks["/footfall/plan_ghost/body"][".position"]["keys"]]
    )
    np.testing.assert_allclose(ghost, [r.reference.positions(t)[0] for t in frames], atol=1e-9)
    weight = plan.mass * 9.81
    arrow = tracks["/footfall/forces/front"]
    lengths = np.array([key["value"][2] for key in arrow[".scale"]["keys"]])
    want = np.linalg.norm(r.log.foot_force[k, 0], axis=1) * FORCE_SCALE / weight
    shown = want > 2e-3  # a force under ~0.5 N is not drawn (the first step carries none)
    assert [key["value"] for key in arrow[".visible"]["keys"]] == list(shown)
    assert shown[1:].all()
    np.testing.assert_allclose(lengths[shown], want[shown], rtol=1e-6)


def test_show_writes_figures_and_animation(plan, tmp_path, capsys):
    src = plan.save(tmp_path / "sway.json")
    out = tmp_path / "out"
    code = main(["show", str(src), "--out", str(out), "--strides", "1"])
    assert code == 0
    written = sorted(p.name for p in out.iterdir())
    assert written == [
        "animation.html",
        "body.png",
        "feet.png",
        "forces.png",
        "joints.png",
        "modes.png",
        "snapshot.png",
    ]
    printed = capsys.readouterr().out
    for name in written:
        assert name in printed


def test_show_defaults_to_the_plan_folder_and_can_skip_animation(plan, tmp_path):
    src = plan.save(tmp_path / "sway.json")
    assert main(["show", str(src), "--no-animation"]) == 0
    assert (tmp_path / "modes.png").is_file()
    assert not (tmp_path / "animation.html").exists()


@pytest.mark.parametrize("content", [None, "{not json", json.dumps({"format": "other"})])
def test_show_on_a_bad_plan_file_fails_cleanly(tmp_path, capsys, content):
    src = tmp_path / "plan.json"
    if content is not None:
        src.write_text(content)
    out = tmp_path / "out"
    code = main(["show", str(src), "--out", str(out)])
    assert code != 0
    err = capsys.readouterr().err
    assert "plan.json" in err and "Traceback" not in err
    assert not out.exists()


def test_show_rejects_zero_strides(plan, tmp_path, capsys):
    src = plan.save(tmp_path / "sway.json")
    code = main(["show", str(src), "--out", str(tmp_path / "o"), "--strides", "0"])
    assert code != 0
    assert "strides" in capsys.readouterr().err
    assert not (tmp_path / "o").exists()


def shifted(plan: Plan, stride: float) -> Plan:
    """The sway plan drifting forward by `stride` per cycle (for replay tests only)."""
    drift = np.linspace(0.0, stride, plan.knots)
    q, com = plan.q.copy(), plan.com.copy()
    q[:, plan.position_names.index("base_x")] += drift
    com[:, 0] += drift
    return dataclasses.replace(plan, q=q, com=com)


def test_replay_repeats_a_periodic_plan_one_stride_further_each_cycle(plan):
    from footfall.viz.animation import replay

    p = shifted(plan, 0.1)
    ix = p.position_names.index("base_x")
    t, q, forces, com = replay(p, strides=3, fps=50)
    assert len(t) == int(3 * p.duration * 50) + 1 and t[-1] == pytest.approx(3 * p.duration)
    assert q[-1, ix] == pytest.approx(p.q[-1, ix] + 2 * 0.1)
    # Frame by frame: cycle c is the plan, interpolated, shifted by c strides.
    c = np.minimum(np.floor(t / p.duration), 2)
    expected = np.interp(t - c * p.duration, p.t, p.q[:, ix]) + c * 0.1
    assert np.allclose(q[:, ix], expected, atol=1e-12)
    assert com[-1, 0] == pytest.approx(0.3)
    # A non-periodic plan plays once, whatever `strides` says.
    once = replay(dataclasses.replace(p, periodic=False), strides=3, fps=50)[0]
    assert once[-1] == pytest.approx(p.duration)


def test_replay_holds_each_interval_force(plan):
    from footfall.viz.animation import replay

    feet = [
        dataclasses.replace(f, force=f.force * np.arange(1, plan.knots)[:, None]) for f in plan.feet
    ]
    p = dataclasses.replace(plan, feet=feet)
    t, _, forces, _ = replay(p, strides=2, fps=200)
    for k in (0, len(t) // 3, len(t) - 2):
        n = np.searchsorted(p.t, t[k] % p.duration, side="right") - 1
        assert np.allclose(forces["back"][k], p.foot("back").force[n])


def test_replay_rejects_bad_settings(plan):
    from footfall.errors import ParameterError
    from footfall.viz.animation import replay

    for kwargs in ({"strides": 0}, {"strides": 1.5}, {"fps": 0.0}):
        with pytest.raises(ParameterError):
            replay(plan, **{"strides": 1, **kwargs})


def test_hip_limits_are_read_from_the_urdf(plan):
    from footfall.viz.figures import PlanKinematics

    (hips,) = PlanKinematics(plan).joint_levels()
    joints = {j["joint"]: j for j in hips}
    assert set(joints) == {"front_hip", "back_hip"}
    for j in joints.values():
        assert j["q_limits"] == (-1.2, 1.2) and j["v_limits"] == (-15.0, 15.0)
    assert joints["front_hip"]["q_name"] == "front_hip_q"


def test_knees_are_drawn_and_plotted(tmp_path):
    """The knee robot's legs are drawn hip - knee - foot, with the thigh's
    URDF length, and its joint figure has a row of knees with their limits."""
    from footfall.viz.figures import PlanKinematics, plot_joints

    knee_plan = footfall.plan("walk", robot="sagittal_littledog")
    kin = PlanKinematics(knee_plan)
    hips, knees = kin.joint_levels()
    assert [j["joint"] for j in knees] == ["front_knee", "back_knee"]
    assert knees[0]["q_limits"] == (-1.0, 3.1) and knees[1]["q_limits"] == (-3.1, 1.0)
    pose = kin.pose(knee_plan.q[5])
    for f in knee_plan.feet:
        hip, knee, foot = pose.legs[f.name]
        assert np.linalg.norm(knee - hip) == pytest.approx(0.0751, abs=1e-9)  # thigh [m]
        assert np.linalg.norm(foot - knee) == pytest.approx(0.1020, abs=1e-3)  # shank [m]
        np.testing.assert_allclose(pose.foot_points[f.name], foot - [0.0, 0.0103], atol=1e-12)
    assert plot_joints(knee_plan, tmp_path / "joints.png").stat().st_size > 10_000


def test_snapshot_pose_puts_the_feet_where_the_plan_says(plan):
    from footfall.viz.figures import PlanKinematics

    kin = PlanKinematics(plan)
    for n in (0, 3):
        pose = kin.pose(plan.q[n])
        for f in plan.feet:
            assert np.allclose(pose.foot_points[f.name], f.position[n, [0, 2]], atol=1e-12)
        assert np.allclose(pose.com, plan.com[n, [0, 2]], atol=1e-12)


@pytest.mark.parametrize(
    "change, message",
    [
        ({"t": np.r_[0.0, np.zeros(N - 1)]}, "increase"),
        ({"terrain": {"name": "x", "regions": [{"x_min": 0.0}]}}, "terrain"),
        ({"position_names": ["x", "z", "pitch", "a", "b"]}, "lack"),
    ],
)
def test_undrawable_plans_are_refused(plan, tmp_path, change, message):
    from footfall.errors import FootfallError
    from footfall.viz import save_figures

    with pytest.raises(FootfallError, match=message):
        save_figures(dataclasses.replace(plan, **change), tmp_path / "f")
    assert not (tmp_path / "f").exists()


def test_figures_over_a_gap_and_a_step(tmp_path):
    from footfall.viz import plot_feet, plot_snapshot

    terrain = {
        "name": "gap",
        "regions": [
            {"x_min": -1.0, "x_max": -0.03, "height": 0.0},
            {"x_min": 0.03, "x_max": 1.0, "height": 0.0},
        ],
    }
    p = sway_plan(terrain)
    for path in (
        plot_feet(p, tmp_path / "feet.png"),
        plot_snapshot(p, tmp_path / "snap.png", knots=[0, 2]),
    ):
        assert png_size(path)[0] > 600


def test_dense_trajectories_keep_the_schedule_figure_readable(tmp_path):
    # A simulated trajectory stored as a plan has hundreds of knots.
    from footfall.viz import plot_modes

    w_small, _ = png_size(plot_modes(sway_plan(n=15), tmp_path / "small.png"))
    w_dense, _ = png_size(plot_modes(sway_plan(n=600), tmp_path / "dense.png"))
    assert w_small < w_dense <= 14 * 150 + 50  # grows with the knots, up to 14 inches
