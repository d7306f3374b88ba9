"""Static figures of a plan: contact schedule, joints, body, forces, feet, snapshots.

Everything here reads a :class:`footfall.plan.Plan` and nothing else (plus the
robot's URDF, through Drake, for joint limits and forward kinematics), so the
same figures serve NLP plans, MIQP plans and simulated trajectories stored as
plans.

Conventions of the plots: time [s] or knot index on x; the world is the side
view (x forward, z up; a 3D robot's snapshot is an oblique view); forces are
per interval and drawn as steps over ``t[n] .. t[n+1]``; each foot keeps one
colour everywhere (the URDF's: front orange, back blue).
"""

from __future__ import annotations

import io
import os
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from footfall.errors import PlanFileError
from footfall.plan import Plan, write_atomic
from footfall.robot import Robot
from footfall.terrain import Terrain

# Colours of the URDF materials, so figures and the 3D view agree.
FOOT_COLORS = {"front": "#e6731a", "back": "#2673d9"}
RIGHT_COLORS = {"front": "#f2b27a", "back": "#8bb6ee"}  # a 3D robot's right feet
BODY_COLOR = "#59616b"
BODY_SHADES = ("#40464e", "#7d858f")  # the 3D body's faces turned away from the light
GROUND_COLOR = "#b9ad9c"
GROUND_EDGE = "#6b5f50"
FORCE_COLOR = "#2a9d8f"
ARROW_CAP = 0.12  # longest force arrow in the snapshots [m]; longer ones are cut and labelled
_FALLBACK = ["#2ca02c", "#9467bd", "#8c564b", "#e377c2", "#17becf", "#bcbd22"]

FIGURE_NAMES = ("modes", "joints", "body", "forces", "feet")
MANY_KNOTS = 80  # above this, plots drop per-knot markers (simulated trajectories)
DPI = 150


def foot_color(name: str, index: int = 0) -> str:
    """The colour of one foot in every figure (front orange, back blue; a
    right foot a lighter shade of its left one)."""
    end, _, side = name.partition("_")
    if end in FOOT_COLORS:
        return FOOT_COLORS[end] if side != "right" else RIGHT_COLORS[end]
    return _FALLBACK[index % len(_FALLBACK)]


def _short(name: str) -> str:
    """A foot's name for a crowded title: "front_left" -> "FL", "front" stays."""
    parts = name.split("_")
    return "".join(p[0].upper() for p in parts) if len(parts) > 1 else name


# --------------------------------------------------------------------- terrain
def _is_flat(terrain: Terrain, x_lo: float, x_hi: float) -> bool:
    """True when one height covers [x_lo, x_hi] without a gap."""
    xs = np.linspace(x_lo, x_hi, 400)
    z = terrain.height(xs)
    return bool(np.all(np.isfinite(z)) and np.ptp(z) < 1e-9)


# ------------------------------------------------------------------ kinematics
#: The side view: world x to the right, world z up (the camera on the -y side).
SIDE_VIEW = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])


def oblique_view(azimuth: float = 0.45, elevation: float = 0.3) -> np.ndarray:
    """An orthographic view [2, 3] (rows: the drawing's right and up in world
    axes) from the side view's camera turned by `azimuth` [rad] about world z
    towards the robot's front and raised by `elevation` [rad]."""
    ca, sa, cb, sb = np.cos(azimuth), np.sin(azimuth), np.cos(elevation), np.sin(elevation)
    right = np.array([ca, sa, 0.0])
    look = np.array([-sa * cb, ca * cb, -sb])  # from the camera into the scene
    return np.array([right, np.cross(right, look)])


def view_depth(view: np.ndarray) -> np.ndarray:
    """The direction [3] a view looks along, into the drawing (farther = larger)."""
    return np.cross(view[1], view[0])


@dataclass
class Pose2D:
    """A robot pose as drawn in a view (:data:`SIDE_VIEW` by default), all [m]
    in the drawing's plane."""

    body: list[np.ndarray]  # the body box's faces seen by the camera, far first: [4, 2] each
    com: np.ndarray  # [2]
    hips: dict[str, np.ndarray]  # foot name -> [2] hip joint
    legs: dict[str, np.ndarray]  # foot name -> [k, 2] hip, knee(s), foot centre
    foot_centres: dict[str, np.ndarray]  # foot name -> [2] centre of the foot sphere
    foot_points: dict[str, np.ndarray]  # foot name -> [2] contact point
    depth: dict[str, float]  # foot name -> how far its hip is behind the body's mid-plane [m]


class PlanKinematics:
    """Forward kinematics of a plan's robot, by Drake, with name-based q mapping."""

    def __init__(self, plan: Plan, robot: Robot | None = None):
        self.plan = plan
        self.robot = robot if robot is not None else plan.robot_model()
        self.plant = self.robot.make_plant()
        self.context = self.plant.CreateDefaultContext()
        names = list(self.plant.GetPositionNames(add_model_instance_prefix=False))
        missing = [n for n in names if n not in plan.position_names]
        if missing:
            raise PlanFileError(
                f"plan positions {plan.position_names} lack {missing} of robot "
                f"{self.robot.name!r}; the plan was made for a different robot model"
            )
        self._q_index = np.array([plan.position_names.index(n) for n in names])
        vnames = list(self.plant.GetVelocityNames(add_model_instance_prefix=False))
        missing = [n for n in vnames if n not in plan.velocity_names]
        if missing:
            raise PlanFileError(
                f"plan velocities {plan.velocity_names} lack {missing} of robot {self.robot.name!r}"
            )
        self._v_index = np.array([plan.velocity_names.index(n) for n in vnames])
        self._leg_joints = {f.name: self.robot.leg_joints(self.plant, f) for f in self.robot.feet}

    def plant_q(self, q_plan: np.ndarray) -> np.ndarray:
        """Positions in the plan's order -> the plant's order."""
        return np.asarray(q_plan)[..., self._q_index]

    def plant_v(self, v_plan: np.ndarray) -> np.ndarray:
        return np.asarray(v_plan)[..., self._v_index]

    def joint_levels(self) -> list[list[dict[str, Any]]]:
        """The legs' joints by level (hips, then knees, ...): per joint its
        foot, name, plan columns of its angle and rate, and URDF limits."""
        names_q = self.plant.GetPositionNames(add_model_instance_prefix=False)
        names_v = self.plant.GetVelocityNames(add_model_instance_prefix=False)
        levels: list[list[dict[str, Any]]] = []
        for foot in self.robot.feet:
            for level, j in enumerate(self._leg_joints[foot.name]):
                if level == len(levels):
                    levels.append([])
                levels[level].append(
                    {
                        "foot": foot.name,
                        "joint": j.name(),
                        "q_name": names_q[j.position_start()],
                        "v_name": names_v[j.velocity_start()],
                        "q_limits": (
                            float(j.position_lower_limits()[0]),
                            float(j.position_upper_limits()[0]),
                        ),
                        "v_limits": (
                            float(j.velocity_lower_limits()[0]),
                            float(j.velocity_upper_limits()[0]),
                        ),
                    }
                )
        return levels

    def pose(self, q_plan: np.ndarray, view: np.ndarray = SIDE_VIEW) -> Pose2D:
        """The robot at one position vector (plan order) as drawn in `view`
        (a [2, 3] orthographic projection of world points)."""
        plant, ctx = self.plant, self.context
        plant.SetPositions(ctx, self.plant_q(q_plan))
        X_WB = plant.EvalBodyPoseInWorld(ctx, plant.GetBodyByName(self.robot.body))
        into = view_depth(view)
        body = []
        for axis in range(3):
            for sign in (1.0, -1.0):
                # a face of the box, its corners in order around it
                a, b = [k for k in range(3) if k != axis]
                corners = []
                for u, w in ((1, 1), (-1, 1), (-1, -1), (1, -1)):
                    c = np.zeros(3)
                    c[axis], c[a], c[b] = sign, u, w
                    corners.append(X_WB.multiply(c * self.robot.body_box))
                normal = X_WB.rotation().matrix()[:, axis] * sign
                if normal @ into < -1e-9:  # it faces the camera
                    centre = np.mean(corners, axis=0)
                    body.append((float(centre @ into), np.array([view @ c for c in corners])))
        body = [face for _, face in sorted(body, key=lambda f: -f[0])]
        # the body's sideways axis, into the drawing: its left side is behind
        lateral = float(X_WB.rotation().matrix()[:, 1] @ into)
        X_BW = X_WB.inverse()
        hips, legs, centres, points, depth = {}, {}, {}, {}, {}
        for foot in self.robot.feet:
            X_WL = plant.GetFrameByName(foot.frame).CalcPoseInWorld(ctx)
            centre = X_WL.multiply(foot.centre)
            joints = [
                j.frame_on_child().CalcPoseInWorld(ctx).translation()
                for j in self._leg_joints[foot.name]
            ]
            if not joints:  # a leg fixed to the body: drawn from its frame's origin
                joints = [X_WL.translation()]
            depth[foot.name] = float(X_BW.multiply(joints[0])[1]) * lateral
            hips[foot.name] = view @ joints[0]
            legs[foot.name] = np.array([view @ p for p in (*joints, centre)])
            centres[foot.name] = view @ centre
            # the ground touches a rolling sphere straight below its centre
            point = (
                centre - [0.0, 0.0, foot.radius]
                if foot.rolling
                else X_WL.multiply(np.asarray(foot.point, dtype=float))
            )
            points[foot.name] = view @ point
        com = view @ plant.CalcCenterOfMassPositionInWorld(ctx)
        return Pose2D(body, com, hips, legs, centres, points, depth)


def check_drawable(plan: Plan) -> PlanKinematics:
    """Refuse a plan the viewers cannot draw: knot times that do not increase,
    positions or feet that do not match the robot's URDF (:class:`PlanFileError`).
    Returns the plan's kinematics."""
    if plan.knots < 2 or not np.all(np.diff(plan.t) > 0):
        raise PlanFileError(
            f"plan knot times must increase strictly (got {plan.knots} knots, smallest step "
            f"{np.diff(plan.t).min() if plan.knots > 1 else float('nan'):.3g} s); re-plan"
        )
    kin = PlanKinematics(plan)
    if sorted(f.name for f in plan.feet) != sorted(kin.robot.foot_names):
        raise PlanFileError(
            f"plan feet {[f.name for f in plan.feet]} do not match the feet "
            f"{kin.robot.foot_names} of robot {kin.robot.name!r}"
        )
    return kin


# ----------------------------------------------------------------- utilities
def _figure(width: float, height: float):
    """A matplotlib Figure on the Agg canvas, independent of pyplot's global state."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(width, height), layout="constrained")
    FigureCanvasAgg(fig)
    return fig


def _style(ax) -> None:
    ax.grid(True, color="#dddddd", linewidth=0.6)
    ax.set_axisbelow(True)
    for side in ("top", "right"):
        ax.spines[side].set_visible(False)


def _save(fig, path: Path, dpi: int = DPI) -> Path:
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=dpi, facecolor="white")
    write_atomic(path, buf.getvalue())
    return path


def _title(plan: Plan) -> str:
    gait = plan.gait.get("name", "plan")
    terrain = plan.terrain.name
    speed = plan.stride / max(plan.duration, 1e-12)
    return (
        f"{gait} ({plan.method}) on {terrain} terrain: {plan.knots} knots, "
        f"T = {plan.duration:.3f} s, stride {plan.stride:.3f} m, {speed:.2f} m/s"
    )


def _shade_swing(ax, t: np.ndarray, stance: np.ndarray, per_interval: bool) -> None:
    """Grey background where the foot is in swing (knot n or interval n)."""
    n = len(t) - 1 if per_interval else len(t)
    k = 0
    while k < n:
        if stance[k]:
            k += 1
            continue
        j = k
        while j + 1 < n and not stance[j + 1]:
            j += 1
        if per_interval:
            a, b = t[k], t[j + 1]
        else:
            a = t[k] if k == 0 else 0.5 * (t[k - 1] + t[k])
            b = t[j] if j == len(t) - 1 else 0.5 * (t[j] + t[j + 1])
        ax.axvspan(a, b, color="#000000", alpha=0.05, linewidth=0)
        k = j + 1


def _knot_style(plan: Plan) -> str:
    """Line with a marker per knot, or a plain line for dense trajectories."""
    return "-o" if plan.knots <= MANY_KNOTS else "-"


def _runs(mask: np.ndarray) -> list[tuple[int, int]]:
    """Inclusive index ranges where mask is True."""
    runs, k, n = [], 0, len(mask)
    while k < n:
        if mask[k]:
            j = k
            while j + 1 < n and mask[j + 1]:
                j += 1
            runs.append((k, j))
            k = j + 1
        else:
            k += 1
    return runs


# ------------------------------------------------------------------ figures
def plot_modes(plan: Plan, path: str | os.PathLike) -> Path:
    """The contact schedule: one row per foot, a bar over the knots in stance."""
    from matplotlib.patches import FancyBboxPatch

    n = plan.knots
    dense = n > MANY_KNOTS  # e.g. a simulated trajectory: no per-knot dots or ticks
    fig = _figure(min(14.0, max(6.0, 0.32 * n + 2.0)), 0.55 * len(plan.feet) + 1.7)
    ax = fig.add_subplot()
    rows = len(plan.feet)
    flight = ~np.any([f.in_stance for f in plan.feet], axis=0)
    for a, b in _runs(flight):
        ax.axvspan(a - 0.5, b + 0.5, color="#000000", alpha=0.06, linewidth=0)
        if (b - a + 1) < 0.06 * n:
            continue
        ax.text(
            0.5 * (a + b),
            rows - 0.45,
            "flight",
            ha="center",
            va="bottom",
            fontsize=8,
            color="#555555",
        )
    for i, foot in enumerate(plan.feet):
        y = rows - 1 - i
        color = foot_color(foot.name, i)
        ax.plot([-0.5, n - 0.5], [y, y], color="#cccccc", linewidth=1.0, zorder=1)
        for a, b in _runs(foot.in_stance):
            ax.add_patch(
                FancyBboxPatch(
                    (a - 0.38, y - 0.28),
                    b - a + 0.76,
                    0.56,
                    boxstyle="round,pad=0,rounding_size=0.15",
                    facecolor=color,
                    edgecolor="none",
                    zorder=2,
                )
            )
        if not dense:
            idx = np.arange(n)
            st = foot.in_stance
            ax.scatter(idx[st], np.full(st.sum(), y), s=9, color="white", zorder=3)
            ax.scatter(idx[~st], np.full((~st).sum(), y), s=9, color="#aaaaaa", zorder=3)
    ax.set_yticks(range(rows), [f.name for f in reversed(plan.feet)])
    ax.set_xlim(-0.7, n - 0.3)
    ax.set_ylim(-0.6, rows - 0.15)
    if not dense:
        ax.set_xticks(range(n))
    ax.tick_params(axis="x", labelsize=8)
    ax.set_xlabel("knot n")
    for side in ("top", "right", "left"):
        ax.spines[side].set_visible(False)
    ax.tick_params(axis="y", length=0)
    # Knot times on top (the knots need not be evenly spaced).
    top = ax.secondary_xaxis("top")
    ticks = list(range(0, n, max(1, n // 8)))
    top.set_xticks(ticks, [f"{plan.t[k]:.2f}" for k in ticks], fontsize=8)
    top.set_xlabel("t [s]", fontsize=9)
    top.spines["top"].set_visible(False)
    gait = plan.gait.get("name", "plan")
    fig.suptitle(f"Contact schedule of {gait} ({plan.method}): bars = foot in stance", fontsize=11)
    return _save(fig, Path(path))


def _level_name(joints: list[dict[str, Any]], row: int) -> str:
    """ "hip" for the joints front_hip and back_hip: what their names share
    once each foot's name is taken off."""
    rest = {j["joint"].removeprefix(j["foot"]).strip("_") for j in joints}
    return rest.pop() if len(rest) == 1 and "" not in rest else f"joint {row + 1}"


def plot_joints(plan: Plan, path: str | os.PathLike, kin: PlanKinematics | None = None) -> Path:
    """Every leg joint's angle [rad] and rate [rad/s] against time, a row per
    level of the legs (hips, then knees), with each joint's URDF limits
    (dashed, in its leg's colour)."""
    kin = kin or PlanKinematics(plan)
    levels = kin.joint_levels()
    fig = _figure(10.0, 0.9 + 2.9 * len(levels))
    axes = fig.subplots(len(levels), 2, sharex=True, squeeze=False)
    columns = (("q", "q_name", "angle [rad]"), ("v", "v_name", "rate [rad/s]"))
    for row, joints in enumerate(levels):
        level = _level_name(joints, row)
        for col, (key, name, unit) in enumerate(columns):
            ax = axes[row, col]
            _style(ax)
            values = []
            for i, j in enumerate(joints):
                y = plan.position(j[name]) if key == "q" else plan.velocity(j[name])
                color = foot_color(j["foot"], i)
                ax.plot(
                    plan.t,
                    y,
                    _knot_style(plan),
                    color=color,
                    markersize=3.5,
                    linewidth=1.8,
                    label=j["joint"],
                )
                limits = [b for b in j[f"{key}_limits"] if np.isfinite(b)]
                for b in limits:
                    ax.axhline(b, color=color, linestyle="--", linewidth=0.9, alpha=0.7)
                values += [*y, *limits]
            span = max(np.ptp(values), 1e-3)
            ax.set_ylim(min(values) - 0.08 * span, max(values) + 0.08 * span)
            ax.axhline(0.0, color="#999999", linewidth=0.6)
            ax.set_ylabel(f"{level} {unit}")
        axes[row, 0].legend(
            loc="lower left",
            bbox_to_anchor=(0.0, 1.0),
            fontsize=8,
            frameon=False,
            ncols=len(joints),
        )
    for ax in axes[-1]:
        ax.set_xlabel("t [s]")
    axes[0, 1].set_title(
        "dashed: URDF limits; angles counter-clockwise + in the side view",
        fontsize=8,
        loc="right",
        color="#555555",
    )
    fig.suptitle(_title(plan), fontsize=10)
    return _save(fig, Path(path))


def plot_body(plan: Plan, path: str | os.PathLike) -> Path:
    """COM height [m], body pitch [rad], COM x [m] and forward speed [m/s] against time."""
    fig = _figure(9.0, 5.6)
    (ax_z, ax_p), (ax_x, ax_vx) = fig.subplots(2, 2, sharex=True)
    t = plan.t
    c = "#333333"
    for ax in (ax_z, ax_p, ax_x, ax_vx):
        _style(ax)
    ax_z.plot(t, plan.com[:, 2], _knot_style(plan), color=c, markersize=3, label="COM")
    if "base_y" in plan.position_names:
        ax_z.plot(
            t, plan.position("base_y"), "--", color=BODY_COLOR, linewidth=1.0, label="body origin"
        )
    ax_z.set_ylabel("height z [m]")
    ax_z.set_title("COM height", fontsize=10, loc="left")
    ax_z.legend(fontsize=8, frameon=False)
    if "base_qz" in plan.position_names:
        pitch = plan.position("base_qz")
        ax_p.plot(t, pitch, _knot_style(plan), color=c, markersize=3)
        sec = ax_p.secondary_yaxis("right", functions=(np.degrees, np.radians))
        sec.set_ylabel("[deg]", fontsize=8)
    ax_p.axhline(0.0, color="#999999", linewidth=0.6)
    ax_p.set_ylabel("pitch [rad]\n(+ = nose up)")
    ax_p.set_title("Body pitch", fontsize=10, loc="left")
    ax_x.plot(t, plan.com[:, 0], _knot_style(plan), color=c, markersize=3)
    ax_x.set_ylabel("x [m]")
    ax_x.set_title("COM forward position", fontsize=10, loc="left")
    ax_x.set_xlabel("t [s]")
    ax_vx.plot(t, plan.com_velocity[:, 0], _knot_style(plan), color=c, markersize=3, label="COM ẋ")
    mean = plan.stride / max(plan.duration, 1e-12)
    ax_vx.axhline(
        mean, color="#2a9d8f", linestyle="--", linewidth=1.0, label=f"mean {mean:.3f} m/s"
    )
    ax_vx.set_ylabel("ẋ [m/s]")
    ax_vx.set_title("COM forward speed", fontsize=10, loc="left")
    ax_vx.set_xlabel("t [s]")
    ax_vx.legend(fontsize=8, frameon=False)
    fig.suptitle(_title(plan), fontsize=10)
    return _save(fig, Path(path))


def plot_forces(plan: Plan, path: str | os.PathLike) -> Path:
    """Contact forces per foot [N] as steps over each interval; Fx within ±μ·Fz."""
    rows = len(plan.feet)
    fig = _figure(10.0, 2.4 * rows + 0.8)
    axes = np.atleast_2d(fig.subplots(rows, 2, sharex=True))
    t, mu = plan.t, plan.friction
    weight = plan.mass * float(np.linalg.norm(plan.gravity))
    fz_max = max([weight] + [float(f.force[:, 2].max()) for f in plan.feet])
    fx_max = max(
        [0.1 * weight]
        + [float(np.abs(f.force[:, 0]).max()) for f in plan.feet]
        + [mu * float(f.force[:, 2].max()) for f in plan.feet]
    )
    for i, foot in enumerate(plan.feet):
        color = foot_color(foot.name, i)
        ax_z, ax_x = axes[i]
        for ax in (ax_z, ax_x):
            _style(ax)
            _shade_swing(ax, t, foot.in_stance, per_interval=True)
        fz, fx = foot.force[:, 2], foot.force[:, 0]
        ax_z.stairs(fz, t, color=color, linewidth=2.0, baseline=None, label="$F_z$")
        ax_z.stairs(fz, t, color=color, alpha=0.15, fill=True)
        ax_z.axhline(
            weight, color="#555555", linestyle=":", linewidth=1.0, label=f"m·g = {weight:.1f} N"
        )
        ax_z.set_ylim(min(0.0, fz.min()) - 0.05 * fz_max, 1.12 * fz_max)
        ax_z.set_ylabel(f"{foot.name}\nnormal $F_z$ [N]")
        ax_x.stairs(
            mu * fz,
            t,
            baseline=-mu * fz,
            fill=True,
            color="#888888",
            alpha=0.18,
            label=f"friction cone ±μ·$F_z$ (μ = {mu:g})",
        )
        ax_x.stairs(mu * fz, t, color="#888888", linewidth=0.8, baseline=None)
        ax_x.stairs(-mu * fz, t, color="#888888", linewidth=0.8, baseline=None)
        ax_x.stairs(fx, t, color=color, linewidth=2.0, baseline=None, label="$F_x$")
        ax_x.axhline(0.0, color="#999999", linewidth=0.6)
        ax_x.set_ylim(-1.1 * fx_max, 1.1 * fx_max)
        ax_x.set_ylabel("tangential $F_x$ [N]")
        if i == 0:
            ax_z.set_title("Normal force", fontsize=10, loc="left")
            ax_x.set_title("Tangential force", fontsize=10, loc="left")
            ax_z.legend(
                fontsize=8, frameon=False, loc="lower right", bbox_to_anchor=(1.0, 1.0), ncols=2
            )
            ax_x.legend(
                fontsize=8, frameon=False, loc="lower right", bbox_to_anchor=(1.0, 1.0), ncols=2
            )
    axes[-1, 0].set_xlabel("t [s]   (grey background: foot in swing)")
    axes[-1, 1].set_xlabel("t [s]")
    fig.suptitle(_title(plan), fontsize=10)
    return _save(fig, Path(path))


def plot_feet(plan: Plan, path: str | os.PathLike) -> Path:
    """Foot heights [m] above the ground with the clearance ε, and foot x [m]."""
    fig = _figure(8.0, 5.6)
    ax_z, ax_x = fig.subplots(2, 1, sharex=True)
    for ax in (ax_z, ax_x):
        _style(ax)
    t = plan.t
    terrain = plan.terrain
    xs = np.concatenate([f.position[:, 0] for f in plan.feet])
    flat = _is_flat(terrain, xs.min(), xs.max())
    # Dense times, to draw the ground under a foot between knots.
    td = np.linspace(t[0], t[-1], 20 * len(t))
    if flat:
        g = float(terrain.height(float(xs.mean())))
        ax_z.axhspan(g - 1.0, g, color=GROUND_COLOR, alpha=0.5, linewidth=0)
        ax_z.axhline(g, color=GROUND_EDGE, linewidth=1.2, label="ground")
        ax_z.axhline(
            g + plan.clearance,
            color="#555555",
            linestyle="--",
            linewidth=1.0,
            label=f"swing clearance ε = {plan.clearance * 1000:g} mm",
        )
    zmin = np.inf
    for i, foot in enumerate(plan.feet):
        color = foot_color(foot.name, i)
        z, x = foot.position[:, 2], foot.position[:, 0]
        st = foot.in_stance
        if not flat:
            gz = terrain.height(np.interp(td, t, x))
            ax_z.plot(
                td, gz, color=color, linewidth=1.0, alpha=0.6, label=f"ground under {foot.name}"
            )
            ax_z.plot(
                td, gz + plan.clearance, color=color, linestyle="--", linewidth=0.8, alpha=0.6
            )
            zmin = min(zmin, np.nanmin(gz) if np.isfinite(gz).any() else z.min())
        for ax, y in ((ax_z, z), (ax_x, x)):
            ax.plot(t, y, "-", color=color, linewidth=1.6, label=foot.name if ax is ax_x else None)
            if plan.knots > MANY_KNOTS:
                continue
            ax.plot(t[st], y[st], "o", color=color, markersize=5)
            ax.plot(
                t[~st], y[~st], "o", markerfacecolor="white", markeredgecolor=color, markersize=4.5
            )
        zmin = min(zmin, z.min())
    zs = np.concatenate([f.position[:, 2] for f in plan.feet])
    top = max(zs.max(), (g if flat else zmin) + 2.5 * plan.clearance)
    bottom = min(zmin, g if flat else zmin)
    pad = 0.12 * max(top - bottom, 0.01)
    ax_z.set_ylim(bottom - pad, top + pad)
    ax_z.set_ylabel("foot height z [m]")
    ax_z.set_title("Foot height", fontsize=10, loc="left")
    ax_z.legend(fontsize=8, frameon=False, loc="lower right", bbox_to_anchor=(1.0, 1.0), ncols=4)
    ax_x.set_ylabel("foot x [m]")
    ax_x.set_xlabel("t [s]   (filled marker: stance knot, open: swing knot)")
    ax_x.set_title("Foot forward position (flat in stance = no slip)", fontsize=10, loc="left")
    ax_x.legend(fontsize=8, frameon=False, loc="lower right", bbox_to_anchor=(1.0, 1.0), ncols=2)
    fig.suptitle(_title(plan), fontsize=10)
    return _save(fig, Path(path))


def save_figures(plan: Plan, out_dir: str | os.PathLike) -> list[Path]:
    """Write ``modes.png``, ``joints.png``, ``body.png``, ``forces.png`` and
    ``feet.png`` for ``plan`` into ``out_dir`` (created if needed); return the paths.

    Each file is written atomically, so an error never leaves half a PNG.
    """
    out = Path(out_dir)
    kin = check_drawable(plan)
    return [
        plot_modes(plan, out / "modes.png"),
        plot_joints(plan, out / "joints.png", kin),
        plot_body(plan, out / "body.png"),
        plot_forces(plan, out / "forces.png"),
        plot_feet(plan, out / "feet.png"),
    ]


# ------------------------------------------------------------------ snapshot
def _draw_ground(ax, terrain: Terrain, x_lo: float, x_hi: float, depth: float, ruler):
    """The terrain's segments between x_lo and x_hi [m], filled ``depth`` [m]
    down, with a tick every ``ruler`` [m] (None: no ticks)."""
    from matplotlib.patches import Rectangle

    for r in terrain.regions:
        h = r.height
        a, b = max(r.x_min, x_lo), min(r.x_max, x_hi)
        if b <= a:
            continue
        ax.add_patch(
            Rectangle(
                (a, h - depth), b - a, depth, facecolor=GROUND_COLOR, edgecolor="none", zorder=0
            )
        )
        ax.plot([a, b], [h, h], color=GROUND_EDGE, linewidth=1.6, zorder=1, solid_capstyle="butt")
        if a > x_lo:
            ax.plot([a, a], [h - depth, h], color=GROUND_EDGE, linewidth=1.0, zorder=1)
        if b < x_hi:
            ax.plot([b, b], [h - depth, h], color=GROUND_EDGE, linewidth=1.0, zorder=1)
        if ruler:
            ticks = np.arange(np.ceil(a / ruler) * ruler, b + 1e-9, ruler)
            for xt in ticks:
                major = abs(xt / (2 * ruler) - round(xt / (2 * ruler))) < 1e-6
                ax.plot(
                    [xt, xt],
                    [h - (0.012 if major else 0.006), h],
                    color=GROUND_EDGE,
                    linewidth=0.8,
                    zorder=1,
                )


def _draw_floor(ax, view: np.ndarray, x_mid: float, half: float, height: float, ruler: float):
    """Flat ground at `height` [m] seen in `view`: world x within `half` [m]
    of `x_mid`, a band across the robot's width, and a line across it every
    `ruler` [m] of x."""
    from matplotlib.patches import Polygon

    side = 0.2  # [m] the band reaches this far to each side of the robot
    x_lo, x_hi = x_mid - half, x_mid + half
    corners = [(x_lo, -side), (x_hi, -side), (x_hi, side), (x_lo, side)]
    band = np.array([view @ (x, y, height) for x, y in corners])
    ax.add_patch(Polygon(band, closed=True, facecolor=GROUND_COLOR, edgecolor="none", zorder=0))
    for xt in np.arange(np.ceil(x_lo / ruler) * ruler, x_hi + 1e-9, ruler):
        line = np.array([view @ (xt, -side, height), view @ (xt, side, height)])
        ax.plot(line[:, 0], line[:, 1], color=GROUND_EDGE, linewidth=0.5, alpha=0.6, zorder=1)


def _draw_robot(
    ax,
    pose: Pose2D,
    plan: Plan,
    n: int,
    force_scale: float,
    alpha: float = 1.0,
    forces: bool = True,
    radius: float = 0.01,
    view: np.ndarray = SIDE_VIEW,
):
    from matplotlib import patheffects
    from matplotlib.patches import Circle, FancyArrowPatch, Polygon

    z = 10
    # a leg behind the body's mid-plane is drawn behind the body, one in front
    # of it in front (a planar robot's legs lie in its plane: behind, hips shown)
    near = {f.name for f in plan.feet if pose.depth[f.name] < -1e-6}
    hidden = {f.name for f in plan.feet if pose.depth[f.name] > 1e-6}
    for i, foot in enumerate(plan.feet):
        color = foot_color(foot.name, i)
        leg, centre = pose.legs[foot.name], pose.foot_centres[foot.name]
        zl = z + 3 if foot.name in near else z
        ax.plot(
            leg[:, 0],
            leg[:, 1],
            color=color,
            linewidth=3.2,
            solid_capstyle="round",
            solid_joinstyle="round",
            alpha=alpha,
            zorder=zl,
        )
        ax.add_patch(
            Circle(
                centre,
                radius,
                facecolor=color,
                edgecolor="white",
                linewidth=0.6,
                alpha=alpha,
                zorder=zl + 1,
            )
        )
    for k, face in enumerate(pose.body):  # far faces first, the nearest lightest
        shade = BODY_COLOR if k == len(pose.body) - 1 else BODY_SHADES[k % len(BODY_SHADES)]
        ax.add_patch(
            Polygon(
                face,
                closed=True,
                facecolor=shade,
                edgecolor="#2f343a",
                linewidth=1.0,
                alpha=alpha,
                zorder=z + 2,
                joinstyle="round",
            )
        )
    for foot in plan.feet:
        for joint in pose.legs[foot.name][:-1]:  # hip, then any knee
            ax.add_patch(
                Circle(
                    joint,
                    0.006,
                    facecolor="white",
                    edgecolor="#2f343a",
                    linewidth=0.8,
                    alpha=alpha,
                    zorder=z + 4.5
                    if foot.name in near
                    else z + 1.5
                    if foot.name in hidden
                    else z + 3,
                )
            )
    # COM symbol: a circle on the body.
    ax.add_patch(
        Circle(
            pose.com,
            0.009,
            facecolor="white",
            edgecolor="black",
            linewidth=0.8,
            alpha=alpha,
            zorder=z + 4,
        )
    )
    ax.add_patch(
        Circle(pose.com, 0.0045, facecolor="black", edgecolor="none", alpha=alpha, zorder=z + 5)
    )
    if forces and n < plan.knots - 1:
        for foot in plan.feet:
            f = foot.force[n]
            if np.linalg.norm(f) * force_scale < 0.004:
                continue
            p = pose.foot_points[foot.name]
            vec = force_scale * (view @ f)
            length = float(np.hypot(*vec))
            halo = [patheffects.withStroke(linewidth=3.2, foreground="white")]
            if length > ARROW_CAP:
                vec *= ARROW_CAP / length
                ax.text(
                    *(p + 1.08 * vec),
                    f"{np.linalg.norm(f):.0f} N",
                    fontsize=6.5,
                    color=FORCE_COLOR,
                    ha="center",
                    va="bottom",
                    zorder=z + 7,
                    path_effects=halo,
                )
            tip = p + vec
            ax.add_patch(
                FancyArrowPatch(
                    p,
                    tip,
                    arrowstyle="-|>",
                    mutation_scale=9 * min(1.0, length / 0.025),
                    color=FORCE_COLOR,
                    linewidth=1.6,
                    alpha=alpha,
                    zorder=z + 6,
                    shrinkA=0,
                    shrinkB=0,
                    path_effects=halo,
                )
            )


def plot_snapshot(
    plan: Plan,
    path: str | os.PathLike,
    knots: Sequence[int] | None = None,
    panels: int = 6,
    forces: bool = True,
) -> Path:
    """A filmstrip: the robot drawn at a few knots, one panel each, in the
    side view (a 3D robot: in :func:`oblique_view`, from its right, front
    and above, its left legs behind the body).

    Each panel is a window of the same width following the robot, over the
    plan's terrain (ground ticks every 5 cm show the travel), with the COM
    path dotted and the contact forces of the interval starting at that knot
    as arrows (one scale for the whole strip, named in the caption; an arrow
    longer than 12 cm is cut there and labelled with its magnitude [N]).
    ``knots`` picks the knots; by default ``panels`` of them, evenly spread
    over one cycle.
    """
    kin = check_drawable(plan)
    n = plan.knots
    last = n - 2 if plan.periodic else n - 1  # knot N-1 repeats knot 0 in a periodic plan
    if knots is None:
        k = min(panels, last + 1)
        knots = sorted({int(round(x)) for x in np.linspace(0, last, k)})
    knots = [int(k) for k in knots]
    bad = [k for k in knots if not 0 <= k < n]
    if not knots or bad:
        from footfall.errors import ParameterError

        raise ParameterError(
            f"knots {bad or knots} are outside 0..{n - 1} of this plan; "
            "pick at least one knot in range"
        )
    terrain = plan.terrain
    spatial = not kin.robot.planar
    view = oblique_view() if spatial else SIDE_VIEW
    poses = {k: kin.pose(plan.q[k], view) for k in knots}
    all_z = np.concatenate(
        [
            np.r_[np.concatenate(p.body)[:, 1], [c[1] for c in p.foot_centres.values()]]
            for p in poses.values()
        ]
    )
    half_w = kin.robot.body_box[0] + 0.09
    under = terrain.height(np.concatenate([f.position[:, 0] for f in plan.feet]))
    ground = float(np.nanmin(under)) if np.isfinite(under).any() else 0.0
    z_lo = min(ground, all_z.min()) - 0.035
    z_hi = max(all_z.max(), ground + 0.16) + 0.03
    weight = plan.mass * float(np.linalg.norm(plan.gravity))
    per_10cm = _nice_ceil(1.5 * weight)  # newtons per 10 cm of arrow: m*g is about 5-7 cm
    force_scale = 0.1 / per_10cm  # [m/N]
    com_drawn = plan.com @ view.T

    # Manual layout [inches]: equal-aspect panels, room for two-line panel titles,
    # the figure title on top and a caption below.
    cols = len(knots)
    pw = 2.2
    ph = pw * (z_hi - z_lo) / (2 * half_w)
    gap, side, top, bottom = 0.1, 0.1, 0.8, 0.32
    width = 2 * side + cols * pw + (cols - 1) * gap
    height = top + ph + bottom
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(width, height))
    FigureCanvasAgg(fig)
    for i, k in enumerate(knots):
        ax = fig.add_axes(
            ((side + i * (pw + gap)) / width, bottom / height, pw / width, ph / height)
        )
        xc = float(com_drawn[k, 0])
        x_lo, x_hi = xc - half_w, xc + half_w
        if spatial:
            _draw_floor(ax, view, float(plan.com[k, 0]), 2 * half_w, ground, ruler=0.05)
        else:
            _draw_ground(ax, terrain, x_lo, x_hi, depth=ground - z_lo + 0.01, ruler=0.05)
        ax.plot(com_drawn[:, 0], com_drawn[:, 1], ":", color="#444444", linewidth=1.0, zorder=2)
        _draw_robot(
            ax,
            poses[k],
            plan,
            k,
            force_scale,
            forces=forces,
            radius=kin.robot.foot_radius,
            view=view,
        )
        stance = [_short(f.name) for f in plan.feet if f.in_stance[k]]
        ax.set_title(
            f"t = {plan.t[k]:.3f} s (knot {k})\n"
            + ("stance: " + " + ".join(stance) if stance else "flight"),
            fontsize=9,
            linespacing=1.3,
        )
        ax.set_xlim(x_lo, x_hi)
        ax.set_ylim(z_lo, z_hi)
        ax.set_xticks([])
        ax.set_yticks([])
        for s in ax.spines.values():
            s.set_color("#cccccc")
    fig.text(0.5, 1 - 0.12 / height, _title(plan), ha="center", va="top", fontsize=10)
    notes = "dotted: COM path   ·   ground ticks every 5 cm"
    if forces:
        notes += f"   ·   arrows: contact forces, 10 cm = {per_10cm:g} N (m·g = {weight:.1f} N)"
    fig.text(0.5, 0.1 / height, notes, ha="center", va="bottom", fontsize=8, color="#555555")
    return _save(fig, Path(path), dpi=200)


def _nice_ceil(x: float) -> float:
    """The smallest of 1, 2, 2.5, 5 times a power of ten that is >= x."""
    e = 10.0 ** np.floor(np.log10(x))
    for m in (1.0, 2.0, 2.5, 5.0, 10.0):
        if m * e >= x * (1 - 1e-12):
            return m * e
    return 10.0 * e
