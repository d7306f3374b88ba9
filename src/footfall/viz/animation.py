"""Self-contained HTML animations of plans and simulations, from Drake's Meshcat.

One writer (:func:`write_html`) serves both: the robot is loaded from its URDF
into a MultibodyPlant and drawn by a MeshcatVisualizer, posed frame by frame
from a :class:`Scene`, with the terrain as boxes and the contact forces as
arrows, and recorded into one offline HTML file (``Meshcat.StaticHtml``) that
plays in any browser without a network. :func:`save_animation` replays a plan
(its knots interpolated, first-order hold, to a steady frame rate);
:func:`save_sim_animation` replays a simulation's log with the plan as a
ghost.

These are kinematic replays ("stop motion"): the poses are set, not simulated.
"""

from __future__ import annotations

import logging
import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from pydrake.geometry import (
    Box,
    Cylinder,
    Meshcat,
    MeshcatCone,
    MeshcatVisualizer,
    MeshcatVisualizerParams,
    Rgba,
    Role,
    Sphere,
)
from pydrake.math import RigidTransform, RotationMatrix
from pydrake.multibody.plant import AddMultibodyPlantSceneGraph
from pydrake.multibody.tree import BodyIndex
from pydrake.systems.framework import DiagramBuilder

from footfall.errors import ParameterError
from footfall.plan import Plan, write_atomic
from footfall.viz.figures import PlanKinematics, check_drawable

FORCE_SCALE = 0.1  # arrow length per body weight m*g [m]
REACH_TOLERANCE = 1e-3  # a planned foot farther than this from its leg's tip is out of reach [m]
_REACH_RGBA = (0.85, 0.12, 0.10, 1.0)
_GROUND_RGBA = (0.62, 0.58, 0.52, 1.0)
_FORCE_RGBA = (0.16, 0.62, 0.56, 1.0)
_COM_RGBA = (0.15, 0.15, 0.15, 1.0)
_GHOST_RGBA = (0.2, 0.7, 0.3, 0.35)


def replay(plan: Plan, strides: int = 3, fps: float = 30.0):
    """The plan resampled for playback.

    A periodic plan is repeated ``strides`` times, each cycle shifted forward
    by ``plan.stride`` [m]; a non-periodic plan plays once. Positions are
    interpolated linearly between knots (first-order hold); forces are held
    over each interval.

    Returns ``(t, q, forces, com)``: frame times [s] (``fps`` per second),
    positions [frames, nq] in the plan's order, ``{foot: [frames, 3]}`` world
    forces [N], and the COM at the knots of all cycles [K, 3] [m].
    """
    if int(strides) != strides or strides < 1:
        raise ParameterError(f"strides must be a whole number >= 1, got {strides}")
    if not 0 < fps <= 240:
        raise ParameterError(f"fps must be in (0, 240] frames per second, got {fps}")
    cycles = int(strides) if plan.periodic else 1
    T, n = plan.duration, plan.knots
    if T <= 0:
        raise ParameterError(f"the plan lasts {T} s; it needs increasing knot times to play")
    ix = plan.base_x_index
    t_k, q_k, com_k = [], [], []
    for c in range(cycles):
        first = 0 if c == 0 else 1  # knot 0 of cycle c repeats knot N-1 of cycle c-1
        q = plan.q[first:].copy()
        com = plan.com[first:].copy()
        if ix is not None:
            q[:, ix] += c * plan.stride
        com[:, 0] += c * plan.stride
        t_k.append(plan.t[first:] - plan.t[0] + c * T)
        q_k.append(q)
        com_k.append(com)
    tk = np.concatenate(t_k)
    qk = np.concatenate(q_k)
    frames = max(2, int(np.floor(tk[-1] * fps + 1e-9)) + 1)
    ts = np.arange(frames) / fps
    ts[-1] = min(ts[-1], tk[-1])
    qs = np.column_stack([np.interp(ts, tk, qk[:, j]) for j in range(qk.shape[1])])
    # Interval of each frame within its cycle, for the piecewise-constant forces.
    local = np.clip(np.searchsorted(plan.t - plan.t[0], np.mod(ts, T), side="right") - 1, 0, n - 2)
    forces = {f.name: f.force[local] for f in plan.feet}
    return ts, qs, forces, np.concatenate(com_k)


@dataclass
class Scene:
    """What one recording shows, frame by frame.

    Attributes:
        t: [F] frame times [s].
        q: [F, nq] the robot's positions, in the plan's order [m, rad].
        forces: foot name -> [F, 3] world force on it [N], drawn as an arrow.
        com_path: [K, 3] a path drawn as a line, e.g. the planned COM [m].
        ghost: [F, nq] a second, translucent robot (the plan beside a
            simulation), in the plan's order; None for none.
        reach: per foot, the planned foot [F, 3] [m] and whether it is out of
            its leg's reach [F] (marked in red); None for no marks.
        caption: a line shown at the top of the page, or None.
    """

    t: np.ndarray
    q: np.ndarray
    forces: dict[str, np.ndarray]
    com_path: np.ndarray | None = None
    ghost: np.ndarray | None = None
    reach: tuple[dict, dict] | None = None
    caption: str | None = None


def write_html(
    kin: PlanKinematics,
    scene: Scene,
    path: str | os.PathLike,
    *,
    fps: float,
    show_forces: bool = True,
) -> Path:
    """The one Meshcat writer: record ``scene`` at ``fps`` [1/s] into a
    self-contained, looping HTML file at ``path`` (atomically), for the robot
    and over the terrain of ``kin.plan`` (its segments drawn as boxes), force
    arrows ``FORCE_SCALE`` long per body weight. Returns the path written."""
    ts, qs = scene.t, scene.q
    terrain = kin.plan.terrain
    force_scale = FORCE_SCALE / (kin.plan.mass * float(np.linalg.norm(kin.plan.gravity)))  # [m/N]
    builder = DiagramBuilder()
    plant, scene_graph = AddMultibodyPlantSceneGraph(builder, time_step=0.0)
    kin.robot.add_to(plant)
    plant.Finalize()
    meshcat = _offline_meshcat()
    try:
        MeshcatVisualizer.AddToBuilder(
            builder, scene_graph, meshcat, MeshcatVisualizerParams(publish_period=1.0 / fps)
        )
        diagram = builder.Build()
        context = diagram.CreateDefaultContext()
        plant_context = plant.GetMyMutableContextFromRoot(context)

        # The scene: terrain boxes (top face at each segment's height), the COM path.
        ix = kin.plan.base_x_index
        x_body = qs[:, ix] if ix is not None else scene.com_path[:, 0]
        if scene.ghost is not None and ix is not None:
            x_body = np.concatenate([x_body, scene.ghost[:, ix]])
        x_lo, x_hi = float(x_body.min()) - 0.35, float(x_body.max()) + 0.35
        thickness = 0.05
        for k, r in enumerate(terrain.regions):
            h = r.height
            a, b = max(r.x_min, x_lo - 0.5), min(r.x_max, x_hi + 0.5)
            if b <= a:
                continue
            name = f"/footfall/terrain/region_{k}"
            meshcat.SetObject(name, Box(b - a, 0.4, thickness), Rgba(*_GROUND_RGBA))
            meshcat.SetTransform(name, RigidTransform([0.5 * (a + b), 0.0, h - 0.5 * thickness]))
        if scene.com_path is not None:
            meshcat.SetLine(
                "/footfall/com_path", np.asarray(scene.com_path).T.copy(), 2.0, Rgba(*_COM_RGBA)
            )
        feet = list(scene.forces)
        if show_forces:
            for foot in feet:
                rgba = Rgba(*_FORCE_RGBA)
                # A unit shaft along +z from the parent origin, scaled to |F| per frame.
                meshcat.SetObject(f"/footfall/forces/{foot}/shaft", Cylinder(0.005, 1.0), rgba)
                meshcat.SetTransform(
                    f"/footfall/forces/{foot}/shaft", RigidTransform([0.0, 0.0, 0.5])
                )
                meshcat.SetObject(
                    f"/footfall/forces/{foot}_head", MeshcatCone(0.022, 0.011, 0.011), rgba
                )
        if scene.reach is not None:
            for foot in feet:
                rgba = Rgba(*_REACH_RGBA)
                meshcat.SetObject(f"/footfall/reach/{foot}/planned", Sphere(0.008), rgba)
                meshcat.SetObject(f"/footfall/reach/{foot}/bar/shaft", Cylinder(0.003, 1.0), rgba)
                meshcat.SetTransform(
                    f"/footfall/reach/{foot}/bar/shaft", RigidTransform([0.0, 0.0, 0.5])
                )
        ghost_bodies = _add_ghost(meshcat, plant, scene_graph) if scene.ghost is not None else []
        ghost_context = plant.CreateDefaultContext()

        meshcat.SetProperty("/Grid", "visible", False)
        meshcat.SetProperty("/Axes", "visible", False)
        # A side view from -y (x to the right, z up, as in the figures), a little
        # above the body, far enough back to keep the whole run in view.
        xc = 0.5 * (x_lo + x_hi)
        fov = 30.0  # vertical field of view [deg]
        distance = max(0.8, (x_hi - x_lo) / (2 * np.tan(np.radians(fov / 2)) * 1.5))
        meshcat.SetCamera(Meshcat.PerspectiveCamera(fov=fov))
        meshcat.SetCameraPose(
            camera_in_world=[xc, -distance, 0.07 + 0.04 * distance], target_in_world=[xc, 0.0, 0.07]
        )

        meshcat.StartRecording(frames_per_second=fps, set_visualizations_while_recording=False)
        q_plant = kin.plant_q(qs)
        ghost_plant = kin.plant_q(scene.ghost) if scene.ghost is not None else None
        for i, t in enumerate(ts):
            context.SetTime(float(t))
            plant.SetPositions(plant_context, q_plant[i])
            diagram.ForcedPublish(context)
            if ghost_bodies:
                plant.SetPositions(ghost_context, ghost_plant[i])
                for body in ghost_bodies:
                    X = plant.EvalBodyPoseInWorld(ghost_context, body)
                    meshcat.SetTransform(f"/footfall/plan_ghost/{body.name()}", X, float(t))
            if show_forces:
                for foot in feet:
                    _set_arrow(
                        meshcat,
                        foot,
                        plant,
                        plant_context,
                        kin,
                        scene.forces[foot][i],
                        force_scale,
                        float(t),
                    )
            if scene.reach is not None:
                targets, flagged = scene.reach
                for foot in feet:
                    _set_reach_mark(
                        meshcat,
                        foot,
                        plant,
                        plant_context,
                        kin,
                        targets[foot][i],
                        bool(flagged[foot][i]),
                        float(t),
                    )
        meshcat.StopRecording()
        recording = meshcat.get_mutable_recording()
        recording.set_autoplay(True)
        recording.set_loop_mode(recording.LoopMode.kLoopRepeat)
        recording.set_repetitions(1_000_000)  # loop "forever" (three.js counts plays)
        meshcat.PublishRecording()
        html = meshcat.StaticHtml()
    finally:
        del meshcat
    if scene.caption:
        html = _add_caption(html, scene.caption)
    path = Path(path)
    write_atomic(path, html.encode("utf-8"))
    return path


def _add_ghost(meshcat, plant, scene_graph) -> list:
    """The robot's illustration shapes once more, translucent green, under
    ``/footfall/plan_ghost``; returns the bodies to pose each frame."""
    inspector = scene_graph.model_inspector()
    bodies = []
    for index in range(plant.num_bodies()):
        body = plant.get_body(BodyIndex(index))
        frame_id = plant.GetBodyFrameIdIfExists(body.index())
        if frame_id is None:
            continue
        geometries = inspector.GetGeometries(frame_id, Role.kIllustration)
        for k, gid in enumerate(geometries):
            node = f"/footfall/plan_ghost/{body.name()}/{k}"
            meshcat.SetObject(node, inspector.GetShape(gid), Rgba(*_GHOST_RGBA))
            meshcat.SetTransform(node, inspector.GetPoseInFrame(gid))
        if geometries:
            bodies.append(body)
    return bodies


def save_animation(
    plan: Plan,
    path: str | os.PathLike,
    strides: int = 3,
    show_forces: bool = True,
    fps: float = 30.0,
    show_reach: bool = True,
) -> Path:
    """Write a self-contained HTML animation of ``plan`` to ``path``.

    Args:
        plan: the plan to replay.
        path: the ``.html`` file to write (atomically).
        strides: cycles to play for a periodic plan, each shifted forward by
            ``plan.stride`` [m] (a mirrored plan's cycle is its whole stride,
            :meth:`footfall.plan.Plan.whole_stride`); ignored for a
            non-periodic plan.
        show_forces: draw contact forces as arrows at the feet,
            ``FORCE_SCALE`` = 0.1 m per body weight m*g.
        fps: frame rate of the recording [1/s].
        show_reach: where a planned foot is out of its leg's reach (more than
            ``REACH_TOLERANCE`` from the tip of the leg in the drawn pose, e.g.
            a mixed-integer plan whose feet lie inside the leg's arc), mark the
            planned foot with a red ball joined to the leg's tip, and list those
            feet and times in a caption on the page.

    Returns the path written. The page loops the motion in real time; Meshcat's
    "Animations" panel can pause, scrub and slow it down.
    """
    plan = plan.whole_stride()  # a mirrored half stride plays as the whole
    kin = check_drawable(plan)
    ts, qs, forces, com = replay(plan, strides, fps)
    reach = reach_errors(plan, kin) if show_reach else None
    off_reach = reach is not None and bool((reach > REACH_TOLERANCE).any())
    scene = Scene(
        t=ts,
        q=qs,
        forces={f.name: forces[f.name] for f in plan.feet},
        com_path=com,
        reach=_reach_frames(plan, ts, reach) if off_reach else None,
        caption=reach_caption(plan, reach) if off_reach else None,
    )
    return write_html(kin, scene, path, fps=fps, show_forces=show_forces)


def save_sim_animation(result, path: str | os.PathLike, fps: float = 30.0) -> Path:
    """Write a self-contained HTML animation of a simulation
    (:class:`footfall.sim.SimResult`) to ``path``: the logged trajectory
    replayed (not re-simulated) with the simulated contact forces as arrows
    (``FORCE_SCALE`` per body weight), and the plan it tracked as a
    translucent green ghost with its COM path. Returns the path written."""
    plan, log, ref = result.plan, result.log, result.reference
    kin = check_drawable(plan)
    t_end = float(log.t[-1]) if len(log.t) else 0.0
    ts = np.arange(0.0, t_end + 1e-9, 1.0 / fps)
    k = np.minimum(np.searchsorted(log.t, ts), max(len(log.t) - 1, 0))
    scene = Scene(
        t=ts,
        q=log.q[k],
        forces={f.name: log.foot_force[k, j] for j, f in enumerate(plan.feet)},
        com_path=ref.com,
        ghost=np.array([ref.positions(float(t)) for t in ts]),
    )
    return write_html(kin, scene, path, fps=fps)


def reach_errors(plan: Plan, kin: PlanKinematics | None = None) -> np.ndarray:
    """[knots, feet] distance [m] in the side view between each planned foot
    (``plan.feet[i].position``) and the contact point of its leg in the pose
    ``plan.q``. Zero up to round-off for a plan whose q places the feet (an NLP
    plan); positive where a plan's feet are out of its legs' reach."""
    kin = kin if kin is not None else check_drawable(plan)
    out = np.zeros((plan.knots, len(plan.feet)))
    for n in range(plan.knots):
        pose = kin.pose(plan.q[n])
        for i, f in enumerate(plan.feet):
            out[n, i] = float(np.linalg.norm(pose.foot_points[f.name] - f.position[n, [0, 2]]))
    return out


def reach_caption(plan: Plan, reach: np.ndarray, tolerance: float = REACH_TOLERANCE) -> str:
    """One line per foot that is out of its leg's reach: when [s] and how far [mm]."""
    t = plan.t - plan.t[0]
    lines = []
    for i, f in enumerate(plan.feet):
        bad = reach[:, i] > tolerance
        if not bad.any():
            continue
        spans = []
        n = 0
        while n < len(bad):
            if bad[n]:
                m = n
                while m + 1 < len(bad) and bad[m + 1]:
                    m += 1
                spans.append(f"{t[n]:.2f} s" if m == n else f"{t[n]:.2f}-{t[m]:.2f} s")
                n = m + 1
            else:
                n += 1
        lines.append(
            f"{f.name} foot at t = {', '.join(spans)} "
            f"(up to {1000 * float(reach[bad, i].max()):.0f} mm off)"
        )
    return (
        "Out of the leg's reach (red: the planned foot, joined to where the leg ends): "
        + "; ".join(lines)
    )


def _add_caption(html: str, text: str) -> str:
    """A fixed caption at the top of the page (the text is escaped)."""
    import html as html_lib

    div = (
        '<div id="footfall-caption" style="position:fixed;top:8px;left:8px;right:280px;'
        "z-index:10;padding:6px 10px;background:rgba(255,255,255,0.85);color:#a01010;"
        'font:14px sans-serif;border-left:4px solid #c01a10">'
        f"{html_lib.escape(text, quote=False)}</div>"
    )
    k = html.rfind("</body>")
    return html[:k] + div + html[k:] if k >= 0 else html + div


def _reach_frames(plan: Plan, ts: np.ndarray, reach: np.ndarray):
    """Per frame: the planned foot position (world, interpolated between knots,
    shifted per cycle like the replay) and whether the nearest knot is out of
    reach. Only the knots are judged: between knots the interpolated pose and
    the interpolated foot differ slightly even when both knots agree."""
    T = plan.duration
    tk = plan.t - plan.t[0]
    cycle = np.floor(ts / T + 1e-9) if plan.periodic else np.zeros_like(ts)
    if plan.periodic:
        cycle = np.minimum(cycle, np.floor(ts[-1] / T + 1e-9))
    local = np.clip(ts - cycle * T, 0.0, T)
    nearest = np.clip(np.searchsorted(tk, local), 0, plan.knots - 1)
    left = np.clip(nearest - 1, 0, plan.knots - 1)
    nearest = np.where(np.abs(tk[left] - local) < np.abs(tk[nearest] - local), left, nearest)
    targets, flagged = {}, {}
    for i, f in enumerate(plan.feet):
        pos = np.column_stack([np.interp(local, tk, f.position[:, k]) for k in range(3)])
        pos[:, 0] += cycle * (plan.stride if plan.periodic else 0.0)
        targets[f.name] = pos
        flagged[f.name] = reach[nearest, i] > REACH_TOLERANCE
    return targets, flagged


def _set_reach_mark(
    meshcat,
    foot: str,
    plant,
    plant_context,
    kin: PlanKinematics,
    target: np.ndarray,
    visible: bool,
    t: float,
) -> None:
    """Show (or hide) the planned foot of one leg and a bar from the leg's tip to it."""
    base = f"/footfall/reach/{foot}"
    meshcat.SetProperty(f"{base}/planned", "visible", visible, t)
    meshcat.SetProperty(f"{base}/bar", "visible", visible, t)
    if not visible:
        return
    spec = kin.robot.foot(foot)
    X_WL = plant.GetFrameByName(spec.frame).CalcPoseInWorld(plant_context)
    tip = X_WL.multiply(np.asarray(spec.point, dtype=float))
    goal = np.asarray(target, dtype=float).copy()
    # in front of the robot (towards the side camera), like the force arrows
    tip[1] = goal[1] = -(kin.robot.body_box[1] + 0.02)
    meshcat.SetTransform(f"{base}/planned", RigidTransform(goal), t)
    d = goal - tip
    length = float(np.linalg.norm(d))
    R = RotationMatrix.MakeFromOneVector(d / length, 2) if length > 1e-9 else RotationMatrix()
    meshcat.SetTransform(f"{base}/bar", RigidTransform(R, tip), t)
    meshcat.SetProperty(f"{base}/bar", "scale", [1.0, 1.0, max(length, 1e-4)], t)


def _offline_meshcat() -> Meshcat:
    """A Meshcat used only to build the HTML: its server is never visited, so
    the "listening for connections" notice is kept off the user's console."""
    log = logging.getLogger("drake")
    level = log.level
    log.setLevel(logging.WARNING)
    try:
        return Meshcat()
    finally:
        log.setLevel(level)


def _set_arrow(
    meshcat,
    foot: str,
    plant,
    plant_context,
    kin: PlanKinematics,
    force: np.ndarray,
    scale: float,
    t: float,
) -> None:
    """Place, orient, scale (and hide when zero) one foot's force arrow at time t."""
    spec = kin.robot.foot(foot)
    X_WL = plant.GetFrameByName(spec.frame).CalcPoseInWorld(plant_context)
    p = X_WL.multiply(np.asarray(spec.point, dtype=float))
    # In front of the robot (towards the side camera), so the leg does not hide it.
    p[1] -= kin.robot.body_box[1] + 0.02
    f = np.asarray(force, dtype=float)
    length = float(np.linalg.norm(f)) * scale
    visible = length > 2e-3
    if visible:
        R = RotationMatrix.MakeFromOneVector(f / np.linalg.norm(f), 2)
    else:
        R, length = RotationMatrix(), 1e-3
    base = f"/footfall/forces/{foot}"
    meshcat.SetTransform(base, RigidTransform(R, p), t)
    meshcat.SetProperty(base, "scale", [1.0, 1.0, length], t)
    meshcat.SetProperty(base, "visible", visible, t)
    # The cone's apex is its frame origin; flip it so the apex is at the tip.
    R_head = R.multiply(RotationMatrix.MakeXRotation(np.pi))
    tip = p + R.col(2) * (length + 0.02)
    meshcat.SetTransform(f"{base}_head", RigidTransform(R_head, tip), t)
    meshcat.SetProperty(f"{base}_head", "visible", visible, t)


__all__ = [
    "FORCE_SCALE",
    "REACH_TOLERANCE",
    "Scene",
    "reach_caption",
    "reach_errors",
    "replay",
    "save_animation",
    "save_sim_animation",
    "write_html",
]
