"""Gaits are data: a contact schedule plus the speed and stride it is run at.

A schedule says, per foot and knot, whether the foot is in stance. For a
periodic gait knot N-1 *is* knot 0 of the next cycle, so its column must equal
column 0. Schedules are written compactly, one row per foot, ``#`` for stance
and ``.`` for swing (``1``/``0`` and ``x``/``-`` work too)::

    front=#..........##########;back=###########.........#

The shipped schedules (N = 21, knot 0 first) and why they look like this:

* **walk** -- back foot down on knots 0-10, front foot on 11-20. Double support
  only at the wrap (knot 0 = 20): with 0.1 m legs and COM height >= 0.08 m two
  feet on the ground leave the body a 0.067 m window, so a second double-support
  hand-over would not fit a 0.2 m stride. The 10 -> 11 hand-over is direct.
* **run** -- back stance 2-8, front stance 9-16, then a flight of 17-20 and 0-1.
  Knot 0 is the flight apex, which is where the task's COMdot_z[0] = 0 belongs.
* **rigid-walk**, **rigid-run** -- the walk and the run for
  ``force_gating="both"``: a foot may push only over intervals with stance at
  both ends, so nothing pushes on a foot that is leaving the ground, as rigid
  contact demands (eq. (8) allows that push; the checker's ``liftoff_impulse``
  measures it). A straight leg cannot push along its axis, so the walk and
  run schedules above are then infeasible. These two hand the front foot
  over with three intervals of double support around the wrap (knots 19-1),
  so it can unload before it lifts. rigid-walk: back alone on 2-10, front
  alone on 11-18. rigid-run: the same with a flight on knots 11-12 between
  back and front stance; its lift comes from the legs swinging up while the
  body is ballistic. Both need the COM down to 0.05 m (``min_com_height``).
* **amble** -- a slower rigid-contact walk (0.3 m/s, 0.15 m stride) with
  double support at both hand-overs (knots 10-11 and 19-1), so no foot lifts
  off before the other one carries the body. The simulation follows it for
  5 strides (time-varying LQR, see :mod:`footfall.sim`). It keeps the body
  box 1 cm off the ground (``body_clearance``), as does the shuffle.
* **shuffle** -- the amble's schedule at 0.4 m/s with a 0.1 m stride
  (period 0.25 s): the walk speed with short steps, with the COM at least
  0.07 m up and a smooth motion (``SHUFFLE``). The simulation follows it for
  20 strides. The walk speed needs short steps on straight legs: at a 0.2 m
  stride every rigid-contact walk vaults its hip over the stance leg faster
  than sqrt(g L) = 0.99 m/s, where the ground would have to pull (see
  lab/notebook.md).
* **bound** -- back stance 1-6, flight 7-9, front stance 10-15, flight 16-0:
  two flights per stride.
* **pronk** -- both feet together on 0-6 and 14-20, flight on 7-13.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np

from footfall.errors import ParameterError, ScheduleError, UnknownNameError

#: The robot a gait made for any robot is planned for unless one is named.
DEFAULT_ROBOT = "planar_littledog"
#: Coulomb friction coefficient mu [-] of a gait or a crossing task unless set.
DEFAULT_FRICTION = 1.0
#: Swing-foot clearance epsilon above the ground [m] of a gait or a crossing task.
DEFAULT_CLEARANCE = 0.01

_STANCE = set("#1xX")
_SWING = set(".0-_")


@dataclass(frozen=True)
class Gait:
    """A contact schedule and the parameters of one gait cycle.

    Attributes:
        name: registry name.
        schedule: bool array [n_feet, N], True where the foot is in stance.
        feet: foot names, the rows of `schedule`.
        speed: mean forward speed [m/s].
        stride: forward travel per cycle [m]; the period is T = stride / speed [s].
        friction: Coulomb friction coefficient mu [-].
        clearance: swing-foot clearance epsilon above the ground [m].
        periodic: repeat the cycle (knot N-1 = knot 0 shifted by one stride).
        mirrored: the cycle is half a stride of a laterally symmetric gait
            (a trot): knot N-1 is knot 0 mirrored left to right (every foot
            as its mirror foot was, see :func:`footfall.robot.mirror_name`)
            and shifted by `stride`, so the whole stride is two cycles.
        description: one line for ``footfall gaits``.
        nlp_options: defaults for :class:`footfall.nlp.NlpOptions` fields that
            this gait needs (the rigid-contact gaits set ``force_gating`` and
            ``min_com_height``); options given explicitly override them.
        robots: the registered robots this gait is made for (empty: any).
    """

    name: str
    schedule: np.ndarray
    feet: tuple[str, ...] = ("front", "back")
    speed: float = 0.4
    stride: float = 0.2
    friction: float = DEFAULT_FRICTION
    clearance: float = DEFAULT_CLEARANCE
    periodic: bool = True
    mirrored: bool = False
    description: str = ""
    extra: dict = field(default_factory=dict, compare=False)
    nlp_options: dict = field(default_factory=dict, compare=False)
    robots: tuple[str, ...] = ()

    @property
    def robot(self) -> str:
        """The robot this gait is planned for unless one is named: the first
        it is made for, else the paper's."""
        return self.robots[0] if self.robots else DEFAULT_ROBOT

    def suits(self, robot: str) -> bool:
        """Whether this gait is made for the robot named `robot`: one it
        names, or any robot with its feet when it names none."""
        if self.robots:
            return robot in self.robots
        from footfall.robot import ROBOTS

        known = ROBOTS.get(robot)
        return known is None or tuple(known.foot_names) == tuple(self.feet)

    def __post_init__(self):
        sched = np.asarray(self.schedule)
        if sched.dtype != bool:
            if not np.isin(sched, (0, 1)).all():
                raise ScheduleError("a schedule holds only 0/1 (or True/False) entries")
            sched = sched.astype(bool)
        object.__setattr__(self, "schedule", sched)
        object.__setattr__(self, "feet", tuple(self.feet))
        self.validate()

    @property
    def knots(self) -> int:
        """Number of knots N."""
        return int(self.schedule.shape[1])

    @property
    def period(self) -> float:
        """Cycle time T = stride / speed [s]."""
        return self.stride / self.speed

    def stance(self, foot: str) -> np.ndarray:
        return self.schedule[self.feet.index(foot)]

    def with_(self, **changes) -> Gait:
        """A copy with some parameters changed (validated again)."""
        if "knots" in changes:
            changes["schedule"] = resample(self.schedule, int(changes.pop("knots")))
        return replace(self, **changes)

    def validate(self) -> None:
        s = self.schedule
        if s.ndim != 2 or s.shape[0] != len(self.feet):
            raise ScheduleError(
                f"schedule has shape {s.shape}; it needs one row per foot "
                f"({len(self.feet)}: {', '.join(self.feet)}) and one column per knot"
            )
        if s.shape[1] < 5:
            raise ScheduleError(f"schedule has {s.shape[1]} knots; use at least 5")
        if self.mirrored:
            if not self.periodic:
                raise ScheduleError("a mirrored gait is half of a periodic one: give periodic=True")
            pairs = self.mirror_pairs()
            if not np.array_equal(s[pairs, 0], s[:, -1]):
                raise ScheduleError(
                    "a mirrored schedule must end as it starts with left and right swapped "
                    f"(knot N-1 is knot 0 mirrored); first column {_col(s[:, 0])} mirrored "
                    f"is {_col(s[pairs, 0])}, last {_col(s[:, -1])}"
                )
        elif self.periodic and not np.array_equal(s[:, 0], s[:, -1]):
            raise ScheduleError(
                "a periodic schedule must end as it starts (knot N-1 is knot 0 of the "
                f"next cycle); first column {_col(s[:, 0])}, last {_col(s[:, -1])}"
            )
        for name, value, low in (("speed", self.speed, 0.0), ("stride", self.stride, 0.0)):
            if not np.isfinite(value) or value <= low:
                raise ParameterError(f"{name} must be a positive number, got {value}")
        if not np.isfinite(self.friction) or self.friction <= 0:
            raise ParameterError(f"friction mu must be positive, got {self.friction}")
        if not np.isfinite(self.clearance) or self.clearance < 0:
            raise ParameterError(f"clearance must be >= 0 m, got {self.clearance}")

    def mirror_pairs(self) -> list[int]:
        """Per foot, the row of its mirror foot ("left" and "right" swapped in
        its name); a foot without one raises ScheduleError."""
        from footfall.robot import mirror_indices, mirror_name

        pairs, missing = mirror_indices(self.feet)
        if missing:
            f = missing[0]
            raise ScheduleError(
                f"a mirrored gait pairs left and right feet by name; foot {f!r} has no "
                f"mirror foot {mirror_name(f)!r} among {list(self.feet)}"
            )
        return pairs

    def whole_stride(self) -> tuple[np.ndarray, float]:
        """The schedule [feet, M] and the travel [m] of one whole repeat: the
        cycle itself, or for a mirrored gait the cycle followed by its mirror
        image (2N - 1 knots, twice the stride)."""
        if not self.mirrored:
            return self.schedule, self.stride
        mirror = self.schedule[self.mirror_pairs()]
        return np.concatenate([self.schedule, mirror[:, 1:]], axis=1), 2 * self.stride

    def schedule_string(self) -> str:
        return ";".join(
            f"{f}={''.join('#' if x else '.' for x in row)}"
            for f, row in zip(self.feet, self.schedule)
        )

    def to_dict(self) -> dict:
        return {
            "name": self.name,
            "speed": self.speed,
            "stride": self.stride,
            "period": self.period,
            "knots": self.knots,
            "friction": self.friction,
            "clearance": self.clearance,
            "periodic": self.periodic,
            **({"mirrored": True} if self.mirrored else {}),
            "feet": list(self.feet),
            "schedule": self.schedule_string(),
            **({"nlp_options": dict(self.nlp_options)} if self.nlp_options else {}),
        }


def _col(c) -> str:
    return "".join("#" if x else "." for x in c)


def stance_runs(S: np.ndarray) -> list[np.ndarray]:
    """Knot indices of each stance phase of one schedule row, within 0..N-1.

    A periodic phase that wraps around shows up as two runs, one ending at
    knot N-1 and one starting at knot 0: its footholds differ by exactly one
    stride, which is what periodicity of q makes them.
    """
    runs, n, N = [], 0, len(S)
    while n < N:
        if S[n]:
            m = n
            while m < N and S[m]:
                m += 1
            runs.append(np.arange(n, m))
            n = m
        else:
            n += 1
    return runs


def resample(schedule: np.ndarray, knots: int) -> np.ndarray:
    """The same schedule on a different number of knots (nearest phase)."""
    if knots < 5:
        raise ParameterError(f"knots must be at least 5, got {knots}")
    n = schedule.shape[1]
    phase = np.linspace(0.0, 1.0, knots)
    idx = np.rint(phase * (n - 1)).astype(int)
    return schedule[:, idx]


def parse_schedule(text: str, feet: tuple[str, ...] | list[str] = ("front", "back")) -> np.ndarray:
    """Parse a compact schedule string or a schedule file into a bool array.

    Accepted: ``front=#..##;back=##..#`` (``:`` also separates names, rows may be
    given in robot foot order without names), or the path of a ``.json`` file
    ``{"front": "#..##", "back": [1, 1, 0, 0, 1]}`` or a text file with one
    ``name: row`` line per foot.
    """
    feet = tuple(feet)
    path = Path(text)
    if len(text) < 4096 and (path.suffix in (".json", ".txt", ".sched") or path.is_file()):
        if not path.is_file():
            raise ScheduleError(f"schedule file {text!r} does not exist (or is not a file)")
        try:
            body = path.read_text(encoding="utf-8")
        except (OSError, UnicodeDecodeError) as e:
            raise ScheduleError(f"schedule file {text}: cannot read it as text ({e})") from None
        if path.suffix == ".json":
            try:
                data = json.loads(body)
            except json.JSONDecodeError as e:
                raise ScheduleError(f"schedule file {text}: not valid JSON ({e})") from None
            if isinstance(data, dict) and "schedule" in data:
                data = data["schedule"]
            if not isinstance(data, dict):
                raise ScheduleError(
                    f"schedule file {text}: expected an object mapping foot names to rows"
                )
            rows = {str(k): v for k, v in data.items()}
        else:
            rows = _parse_rows(body.replace("\n", ";"), feet)
    else:
        rows = _parse_rows(text, feet)
    unknown = set(rows) - set(feet)
    missing = [f for f in feet if f not in rows]
    if unknown or missing:
        raise ScheduleError(
            f"schedule names feet {sorted(rows)}, the robot has {list(feet)}"
            + (f"; unknown: {sorted(unknown)}" if unknown else "")
            + (f"; missing: {missing}" if missing else "")
        )
    arr = [_parse_row(rows[f], f) for f in feet]
    lengths = {len(r) for r in arr}
    if len(lengths) != 1:
        raise ScheduleError(
            "schedule rows differ in length: "
            + ", ".join(f"{f}={len(r)}" for f, r in zip(feet, arr))
            + "; every foot needs one entry per knot"
        )
    return np.array(arr, dtype=bool)


def _parse_rows(text: str, feet: tuple[str, ...]) -> dict:
    parts = [p.strip() for p in text.replace(",", ";").split(";") if p.strip()]
    rows: dict = {}
    for i, part in enumerate(parts):
        for sep in ("=", ":"):
            if sep in part:
                name, row = part.split(sep, 1)
                if name.strip() in rows:
                    raise ScheduleError(f"schedule gives foot {name.strip()!r} twice; give it once")
                rows[name.strip()] = row.strip()
                break
        else:
            if i >= len(feet):
                raise ScheduleError(
                    f"schedule has {len(parts)} rows but the robot has {len(feet)} feet"
                )
            rows[feet[i]] = part
    return rows


def _parse_row(row, foot: str) -> list[bool]:
    if isinstance(row, str):
        out = []
        for ch in row.replace(" ", ""):
            if ch in _STANCE:
                out.append(True)
            elif ch in _SWING:
                out.append(False)
            else:
                raise ScheduleError(
                    f"schedule row for {foot!r} has {ch!r}; use '#' (stance) and '.' (swing)"
                )
        return out
    if isinstance(row, list) and all(x in (0, 1, True, False) for x in row):
        return [bool(x) for x in row]
    raise ScheduleError(f"schedule row for {foot!r} must be a string like '#..#' or a 0/1 list")


def _gait(name, rows, description, **params) -> Gait:
    feet = params.get("feet", ("front", "back"))
    return Gait(name=name, schedule=parse_schedule(rows, feet), description=description, **params)


#: the 3D LittleDog's feet, in its schedules' order
QUADRUPED_FEET = ("front_left", "front_right", "back_left", "back_right")


def _runs(knots: int, **stances) -> str:
    """A schedule string from each foot's stance knots [start, end), end
    exclusive (the Underactuated course's notation)."""
    rows = []
    for foot in QUADRUPED_FEET:
        row = ["."] * knots
        for start, end in stances.get(foot, ()):
            row[start:end] = "#" * (end - start)
        rows.append(f"{foot}={''.join(row)}")
    return ";".join(rows)


#: NLP settings of the rigid-contact gaits: a foot pushes only over intervals
#: with stance at both ends, and the COM may come down to 0.05 m (a higher
#: bound made the rigid run infeasible; lab/notebook.md, 2026-12-20).
RIGID_CONTACT = {"force_gating": "both", "min_com_height": 0.05}
#: The walks with double support at both hand-overs (amble, shuffle) also keep
#: the body box 1 cm off the ground (without it their plans graze it).
RIGID_WALK = {**RIGID_CONTACT, "body_clearance": 0.01}
#: The shuffle (0.4 m/s, short steps) also keeps its COM at 0.07 m (up from
#: RIGID_CONTACT's 0.05, so the setting is not redundant) and its
#: motion smooth (10x the accel weight): the simulation then follows it under
#: pushes, friction and mass errors, where its plan of least cost falls
#: (lab/notebook.md, 2026-12-20).
SHUFFLE = {**RIGID_WALK, "min_com_height": 0.07, "weights": {"accel": 1e-3}}

#: the gaits made for straight legs: they work around what a leg without a
#: knee cannot do (push along itself, land with load)
STRAIGHT_LEGS = ("planar_littledog",)

GAITS: dict[str, Gait] = {
    g.name: g
    for g in (
        _gait(
            "walk",
            "front=#..........##########;back=###########.........#",
            "walk: one foot down at every knot, double support only at the wrap",
            speed=0.4,
            stride=0.2,
        ),
        _gait(
            "run",
            "front=.........########....;back=..#######............",
            "run: back stance, front stance, then a flight phase",
            speed=0.5,
            stride=0.25,
        ),
        _gait(
            "rigid-walk",
            "front=##.........##########;back=###########........##",
            "walk that rigid contact can deliver: no push on a lifting foot",
            speed=0.4,
            stride=0.2,
            nlp_options=RIGID_CONTACT,
            robots=STRAIGHT_LEGS,
        ),
        _gait(
            "rigid-run",
            "front=##...........########;back=###########........##",
            "run that rigid contact can deliver: flight on knots 11-12",
            speed=0.5,
            stride=0.25,
            nlp_options=RIGID_CONTACT,
            robots=STRAIGHT_LEGS,
        ),
        _gait(
            "amble",
            "front=##........###########;back=############.......##",
            "slow rigid-contact walk, double support at both hand-overs",
            speed=0.3,
            stride=0.15,
            nlp_options=RIGID_WALK,
            robots=STRAIGHT_LEGS,
        ),
        _gait(
            "shuffle",
            "front=##........###########;back=############.......##",
            "rigid-contact walk at 0.4 m/s with short (0.1 m) strides",
            speed=0.4,
            stride=0.1,
            nlp_options=SHUFFLE,
            robots=STRAIGHT_LEGS,
        ),
        _gait(
            "bound",
            "front=..........######.....;back=.######..............",
            "bound: back stance, flight, front stance, flight",
            speed=0.5,
            stride=0.25,
        ),
        _gait(
            "pronk",
            "front=#######.......#######;back=#######.......#######",
            "pronk: both feet together, then a flight phase",
            speed=0.3,
            stride=0.12,
        ),
        # the 3D LittleDog's gaits, with the Underactuated course's numbers
        # (LITTLEDOG.md); the trots plan half a stride and mirror it, so their
        # cycle covers half the reference's stride (0.25 and 0.55 m)
        _gait(
            "walking-trot",
            _runs(
                21,
                front_left=[(0, 11)],
                front_right=[(8, 21)],
                back_left=[(8, 21)],
                back_right=[(0, 11)],
            ),
            "walking trot: diagonal pairs, with four feet down at each hand-over",
            feet=QUADRUPED_FEET,
            speed=0.4,
            stride=0.125,
            mirrored=True,
            robots=("littledog",),
        ),
        _gait(
            "running-trot",
            _runs(21, front_right=[(3, 17)], back_left=[(3, 17)]),
            "running trot: one diagonal pair down, then a flight",
            feet=QUADRUPED_FEET,
            speed=0.9,
            stride=0.275,
            mirrored=True,
            robots=("littledog",),
        ),
        _gait(
            "rotary-gallop",
            _runs(
                41,
                front_left=[(7, 19)],
                front_right=[(3, 15)],
                back_left=[(24, 35)],
                back_right=[(26, 38)],
            ),
            "rotary gallop: the feet land one after another around the body",
            feet=QUADRUPED_FEET,
            speed=1.0,
            stride=0.65,
            robots=("littledog",),
        ),
        _gait(
            "quadruped-bound",
            _runs(
                41,
                front_left=[(6, 18)],
                front_right=[(6, 18)],
                back_left=[(21, 32)],
                back_right=[(21, 32)],
            ),
            "bound on four legs: the front pair, then the back pair, flights between",
            feet=QUADRUPED_FEET,
            speed=1.2,
            stride=0.55,
            robots=("littledog",),
        ),
    )
}


def get_gait(name: str | Gait) -> Gait:
    """Look a gait up by name; an unknown name lists the known ones."""
    if isinstance(name, Gait):
        return name
    try:
        return GAITS[name]
    except KeyError:
        raise UnknownNameError("gait", name, list(GAITS)) from None
