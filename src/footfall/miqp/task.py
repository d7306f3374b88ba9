"""What a crossing asks for: the request (:class:`CrossingTask`) and its cost weights.

Every field has one default, here, and one validation, :func:`validate`; the
pipeline (``footfall cross``) and ``footfall compare`` use these defaults and
override them by name.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field, replace
from numbers import Integral, Real
from typing import Any

from footfall.errors import FootfallError, ParameterError
from footfall.gaits import DEFAULT_CLEARANCE, DEFAULT_FRICTION
from footfall.robot import get_robot
from footfall.terrain import Terrain, get_terrain

#: Knots N of a crossing. At 12-16 knots the MIQP swings a foot for a single
#: knot (0.1-0.15 s), which the exact model cannot follow; 20 refine on every
#: registered terrain tried (lab/notebook.md).
DEFAULT_KNOTS = 20
#: A lifted foot stays off at least this many knots (1-knot swings do not refine).
DEFAULT_MIN_SWING_KNOTS = 2
#: Mean speed that sets the duration when none is given [m/s].
DEFAULT_SPEED = 0.3
#: Sizes past these are refused: the program grows with them and the solve
#: time steeply (N = 20 already stops at its time limit).
KNOT_RANGE = (4, 100)
MAX_PARTITIONS = 16
MAX_DURATION = 60.0  # [s]
MAX_TANGENTS = 64


class InfeasibleCrossingError(FootfallError):
    """No crossing exists for the request (e.g. a gap wider than any stride)."""


@dataclass(frozen=True)
class CostWeights:
    """Weights [-] of the dimensionless cost terms (:mod:`footfall.miqp.formulation`).

    The effort dominates on purpose: the small posture and smoothness terms
    are nearly free in the LP relaxation, so their weight is mostly
    optimality gap (measurements in lab/notebook.md).
    """

    effort: float = 1.0  # sum over feet and intervals of |lambda / mg|^2
    acceleration: float = 0.05  # sum of |dv / (g h)|^2
    swing: float = 0.001  # sum of |dr / (V h)|^2
    leg: float = 0.1  # sum of ((u_z + L) / L)^2, leg extension
    pitch: float = 0.02  # sum of (theta / max_pitch)^2
    angular_momentum: float = 0.02  # sum of (H / (I * max_pitch_rate))^2
    switches: float = 0.0  # per lift-off (linear)
    support: float = 0.0  # per foot and knot off the ground (linear)


@dataclass(frozen=True)
class CrossingTask:
    """Everything that defines a crossing problem.

    Attributes:
        terrain: the ground.
        start: COM x at the start [m]; the robot stands there at rest.
        goal: COM x at the end [m]; the robot ends at rest with both feet down.
        knots: number of knots N, in :data:`KNOT_RANGE`.
        duration: total time [s]; or None: (goal - start) / speed.
        speed: mean speed that sets the duration when none is given [m/s];
            None: :data:`DEFAULT_SPEED`. Give duration or speed, not both.
        partitions: McCormick pieces M per bilinear term (1 = plain envelope).
        friction: Coulomb coefficient mu [-].
        clearance: swing feet at least this high above the ground [m].
        foot_margin: stance feet at least this far inside a segment's ends [m].
        max_force: normal force bound per foot, in body weights [mg].
        max_pitch: |pitch| bound [rad].
        max_pitch_rate: |pitch rate| bound, as |H| <= I * rate [rad/s].
        max_leg_angle: world-frame leg angle bound of a straight leg's reach
            relaxation [rad] (a leg with a knee has its joint limits).
        swing_speed: foot speed bound V in swing [m/s].
        max_speed: COM speed bound, forward [m/s].
        max_vertical_speed: COM vertical speed bound [m/s].
        max_foot_spread: |front foot x - back foot x| at most this at every
            knot [m], or None; a bound keeps the steps short.
        min_com_above_feet: the COM at least this high above every stance
            foot [m], or None (the NLP's COM bound is a height above z = 0,
            :attr:`footfall.nlp.NlpOptions.min_com_height`).
        flight: allow knots with both feet off the ground.
        forward_only: feet and COM never move backward (needs goal >= start;
            adds strong ordering cuts); False lets the robot walk backwards.
        max_switches: cap on lift-offs per foot, or None.
        min_swing_knots: a foot that lifts off stays off this many knots.
        min_stance_knots: a foot that lands stays down this many knots.
        handover_knots: a foot lifts off only after both feet have stood
            together for this many intervals (0 = no constraint); rigid
            contact needs 1 or more, so that a foot unloads before it leaves.
        tangents: tangent lines of a straight leg's reach polygon (more: a
            tighter reach hull, a larger program).
        weights: cost weights.
        robot: robot registry name.
    """

    terrain: Terrain
    start: float = 0.0
    goal: float = 0.5
    knots: int = DEFAULT_KNOTS
    duration: float | None = None
    speed: float | None = None
    partitions: int = 1
    friction: float = DEFAULT_FRICTION
    clearance: float = DEFAULT_CLEARANCE
    foot_margin: float = 0.01
    max_force: float = 2.0
    max_pitch: float = 0.3
    max_pitch_rate: float = 3.0
    max_leg_angle: float = 0.9
    swing_speed: float = 1.0
    max_speed: float = 1.0
    max_vertical_speed: float = 0.5
    max_foot_spread: float | None = None
    min_com_above_feet: float | None = None
    flight: bool = False
    forward_only: bool = True
    max_switches: int | None = None
    min_swing_knots: int = DEFAULT_MIN_SWING_KNOTS
    min_stance_knots: int = 1
    handover_knots: int = 0
    tangents: int = 7
    weights: CostWeights = field(default_factory=CostWeights)
    robot: str = "planar_littledog"

    @property
    def total_time(self) -> float:
        """Duration of the crossing [s]."""
        if self.duration is not None:
            return float(self.duration)
        speed = DEFAULT_SPEED if self.speed is None else self.speed
        return max(abs(self.goal - self.start) / speed, 0.5)

    @property
    def time_step(self) -> float:
        """h = duration / (N - 1) [s]."""
        return self.total_time / (self.knots - 1)

    def to_dict(self) -> dict[str, Any]:
        d = asdict(self)
        d["terrain"] = self.terrain.name
        d["duration"] = self.total_time
        d["time_step"] = self.time_step
        return d


SETTINGS = tuple(f for f in CrossingTask.__dataclass_fields__ if f != "terrain")


def make_task(terrain: str | Terrain = "gap", **settings) -> CrossingTask:
    """A validated :class:`CrossingTask`; start and goal default to the
    terrain's suggested crossing, other fields to the robot's
    ``miqp_options``, then to the task's defaults. Bad settings raise
    ParameterError."""
    terrain = get_terrain(terrain)
    robot = get_robot(settings.get("robot", CrossingTask.robot))
    settings = {**robot.miqp_options, **settings}
    weights = settings.pop("weights", None)
    if isinstance(weights, dict):
        unknown = set(weights) - set(CostWeights.__dataclass_fields__)
        if unknown:
            raise ParameterError(
                f"unknown cost weight(s) {sorted(unknown)}; known: "
                f"{', '.join(CostWeights.__dataclass_fields__)}"
            )
        weights = CostWeights(**weights)
    elif weights is not None and not isinstance(weights, CostWeights):
        raise ParameterError(
            f"weights must be a CostWeights or a dict of them, got {type(weights).__name__}"
        )
    unknown = set(settings) - set(SETTINGS)
    if unknown:
        raise ParameterError(
            f"unknown crossing setting(s) {sorted(unknown)}; known: {', '.join(sorted(SETTINGS))}"
        )
    for key in ("start", "goal"):
        if settings.get(key) is not None:
            settings[key] = _number(key, settings[key])
    if settings.get("start") is None:
        settings["start"] = terrain.start if terrain.start is not None else 0.0
    if settings.get("goal") is None:
        settings["goal"] = terrain.goal if terrain.goal is not None else settings["start"] + 0.4
    task = CrossingTask(terrain=terrain, **settings)
    if weights is not None:
        task = replace(task, weights=weights)
    validate(task)
    return task


def _number(name: str, value: Any) -> float:
    if isinstance(value, bool) or not isinstance(value, Real) or not math.isfinite(value):
        raise ParameterError(f"{name} must be a finite number, got {value!r}")
    return float(value)


def _in_range(name, value, lo, hi, unit: str, lo_open=False, hi_open=False) -> None:
    v = _number(name, value)
    ok = (v > lo if lo_open else v >= lo) and (v < hi if hi_open else v <= hi)
    if not ok:
        span = f"{'(' if lo_open else '['}{lo:g}, {hi:g}{')' if hi_open else ']'}"
        raise ParameterError(f"{name} must be in {span} {unit}, got {value!r}")


def _integer(name, value, lo, hi) -> None:
    if isinstance(value, bool) or not isinstance(value, Integral) or not lo <= value <= hi:
        raise ParameterError(f"{name} must be an integer in [{lo}, {hi}], got {value!r}")


def validate(task: CrossingTask) -> None:
    """Refuse settings no crossing can mean (ParameterError), and a goal the
    speed limit cannot reach in time (InfeasibleCrossingError)."""
    from footfall.miqp.centroidal import CentroidalModel
    from footfall.robot import get_robot

    if not isinstance(task.terrain, Terrain):
        raise ParameterError(f"terrain must be a Terrain, got {type(task.terrain).__name__}")
    _integer("knots", task.knots, *KNOT_RANGE)
    N = task.knots
    _integer("partitions M", task.partitions, 1, MAX_PARTITIONS)
    for name in ("start", "goal"):
        _number(f"{name} [m]", getattr(task, name))
    if task.duration is not None and task.speed is not None:
        raise ParameterError(
            "give the duration [s] or the speed [m/s] of a crossing, not both: the speed "
            "only sets the duration"
        )
    if task.duration is not None:
        _in_range("duration", task.duration, 0.0, MAX_DURATION, "s", lo_open=True)
    if task.speed is not None:
        _in_range("speed", task.speed, 0.0, 5.0, "m/s", lo_open=True)
    if task.total_time > MAX_DURATION:
        raise ParameterError(
            f"the crossing would last {task.total_time:.3g} s (from x = {task.start} to "
            f"{task.goal} m); at most {MAX_DURATION:g} s: move the goal closer"
        )
    _in_range("friction", task.friction, 0.0, 10.0, "(mu)", lo_open=True)
    _in_range("clearance", task.clearance, 0.0, 0.1, "m")
    _in_range("foot_margin", task.foot_margin, 0.0, 0.1, "m")
    _in_range("max_force", task.max_force, 0.0, 20.0, "body weights", lo_open=True)
    _in_range("max_pitch", task.max_pitch, 0.0, math.pi / 2, "rad", hi_open=True)
    _in_range("max_pitch_rate", task.max_pitch_rate, 0.0, 100.0, "rad/s", lo_open=True)
    _in_range("max_leg_angle", task.max_leg_angle, 0.0, math.pi / 2, "rad", True, True)
    for name in ("swing_speed", "max_speed", "max_vertical_speed"):
        _in_range(name, getattr(task, name), 0.0, 20.0, "m/s", lo_open=True)
    if task.max_foot_spread is not None:
        _in_range("max_foot_spread", task.max_foot_spread, 0.0, 10.0, "m or None", lo_open=True)
    for name in ("flight", "forward_only"):
        if not isinstance(getattr(task, name), bool):
            raise ParameterError(f"{name} must be True or False, got {getattr(task, name)!r}")
    if task.max_switches is not None:
        _integer("max_switches", task.max_switches, 1, N)
    _integer("min_swing_knots", task.min_swing_knots, 1, N - 2)
    _integer("min_stance_knots", task.min_stance_knots, 1, N - 2)
    _integer("handover_knots", task.handover_knots, 0, N - 3)
    _integer("tangents", task.tangents, 2, MAX_TANGENTS)
    if not isinstance(task.weights, CostWeights):
        raise ParameterError(f"weights must be a CostWeights, got {type(task.weights).__name__}")
    for name, value in asdict(task.weights).items():
        _in_range(f"cost weight {name}", value, 0.0, 1e6, "[-]")
    if task.forward_only and task.goal < task.start:
        raise ParameterError(
            f"goal ({task.goal} m) is behind start ({task.start} m); forward_only crossings "
            "need goal >= start (set forward_only=False to walk backwards)"
        )
    model = CentroidalModel.from_robot(task.robot)
    if task.min_com_above_feet is not None:
        leg = min(f.leg_length for f in get_robot(task.robot).feet)
        _in_range("min_com_above_feet", task.min_com_above_feet, 0.0, leg, "m or None", True, True)
    for foot, leg in model.legs.items():
        if leg.dof != 1:  # a jointed leg's reach is cut to its limits already
            continue
        lo, hi = leg.lower[0], leg.upper[0]
        if task.max_leg_angle + task.max_pitch > min(-lo, hi) + 1e-9:
            raise ParameterError(
                f"max_leg_angle ({task.max_leg_angle}) + max_pitch ({task.max_pitch}) exceeds "
                f"the {foot} hip limit ({min(-lo, hi)} rad); lower one of them"
            )
    if abs(task.goal - task.start) > task.max_speed * task.total_time + 1e-9:
        raise InfeasibleCrossingError(
            f"the goal is {abs(task.goal - task.start):.3f} m away but at max_speed "
            f"{task.max_speed} m/s the robot covers only {task.max_speed * task.total_time:.3f} m "
            f"in {task.total_time:.2f} s; give a longer duration"
        )
