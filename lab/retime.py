"""Lay a plan's steps onto a slow, uniform knot grid for the rigid-contact NLP.

A study, not a product path (formerly ``footfall.nlp.retime``); it imports
footfall's NLP internals, which the CasADi rewrite replaces.

The MIQP chooses the order of the steps and where each foot lands, on a
coarse grid (N = 20, 0.1-0.2 s per knot) where a swing lasts 2-3 knots and a
hand-over may have no double support. The exact NLP with rigid contact
(``NlpOptions(force_gating="both")``: a foot pushes only between two stance
knots) cannot follow such a schedule (SNOPT info 13). :func:`retime` keeps
what the MIQP decided -- the sequence of steps and the footholds -- and
rebuilds the timing: one foot swings at a time for ``swing_knots`` knots,
both feet stand for ``double_knots`` knots at every hand-over (so each foot
unloads before it lifts), and ``end_knots`` at the start and the end, all
knots ``knot_time`` [s] apart.

    >>> from retime import retime  # lab/ on sys.path                    # doctest: +SKIP
    >>> r = retime(miqp_plan, knot_time=0.03, swing_knots=7)       # doctest: +SKIP
    >>> plan = r.problem(foothold_mode="target").solve().to_plan()  # doctest: +SKIP

:func:`retime` returns a :class:`Retimed` (the gait, the footholds per stance
knot, the steps); :func:`retimed_problem` and :func:`refine_retimed` are the
counterparts of :func:`footfall.nlp.refine.problem_from_plan` and
:func:`footfall.nlp.refine.refine`. :func:`cycle_guess` starts the NLP from
a solved periodic walk (the ``amble``) laid onto the steps; on long
retimed crossings (80-120 knots) SNOPT rarely converges from its default
guess.

What was measured (planar LittleDog, SNOPT, December 2026):

* With the MIQP's own footholds (2-4 steps per foot of 0.2-0.3 m, feet up
  to 0.35 m apart) the rigid NLP does not converge on gap or
  stepping_stones from either guess (info 13): in single support the COM
  is 3-10 cm ahead of or behind the point foot, so the body falls like an
  inverted pendulum, and SNOPT shortens every swing to the time-step bound.
  Feasible sequences look like the amble: the back foot steps up to ~4 cm
  behind the front one, then the front one steps ~0.15 m.
* Such a sequence on stepping_stones (10 steps of 0.15 m, both feet on each
  stone), ``swing_knots=8, double_knots=3, knot_time=0.025`` with
  :func:`cycle_guess` from the amble: converges in 7-35 s and passes
  every physics check. It does not simulate: at the first hand-over the
  simulated front foot lands 2-3.5 cm past its foothold, off the 8 cm
  stone, and the back foot drags instead of swinging; the shipped amble,
  shifted onto the stones, falls the same way (its flat-ground walk relies
  on that drag). On the gap, the 0.17 m edge-to-edge steps did not converge.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from footfall.errors import ParameterError, ScheduleError
from footfall.gaits import Gait, stance_runs
from footfall.nlp.options import NlpOptions
from footfall.nlp.problem import GaitProblem
from footfall.plan import Plan
from footfall.terrain import Terrain

#: NLP options a retimed gait asks for (``Gait.nlp_options``): rigid contact
#: (the schedule has double support at every hand-over for exactly this).
RETIMED_NLP_OPTIONS = {"force_gating": "both"}


class RetimeError(ScheduleError):
    """A reference plan whose steps cannot be laid onto a new grid."""


@dataclass(frozen=True)
class Step:
    """One swing of the retimed schedule.

    Attributes:
        foot: the swinging foot's name.
        lift_off: first swing knot of the new grid (the foot was in stance at
            lift_off - 1).
        touchdown: first stance knot after the swing.
        x_from, x_to: the foothold it leaves and the one it lands on [m].
        reference_lift_off: the knot of the reference at which this foot lifted.
    """

    foot: str
    lift_off: int
    touchdown: int
    x_from: float
    x_to: float
    reference_lift_off: int

    @property
    def length(self) -> float:
        """Forward length of the step [m]."""
        return self.x_to - self.x_from


@dataclass(frozen=True)
class Retimed:
    """A reference plan's steps on a new, uniform knot grid.

    Attributes:
        gait: the non-periodic gait (schedule, duration, stride, friction,
            clearance); ``gait.nlp_options`` asks for rigid-contact gating.
        footholds: [feet, N] foothold x per stance knot [m], nan in swing;
            each stance phase keeps the reference's foothold.
        start_x: COM x at knot 0 [m] (the reference's).
        terrain: the reference's terrain.
        steps: the swings in order.
        serialized: how many of the reference's swings overlapped in time
            with the swing before them (they are one after the other here).
        knot_time: time between knots [s].
        swing_knots, double_knots, end_knots: the grid settings it was made with.
        robot: the robot's registry name.
    """

    gait: Gait
    footholds: np.ndarray
    start_x: float
    terrain: Terrain
    steps: tuple[Step, ...]
    serialized: int
    knot_time: float
    swing_knots: int
    double_knots: int
    end_knots: int
    robot: str = "planar_littledog"

    def to_dict(self) -> dict:
        """The settings and the steps, JSON-able (for a plan's ``extra``)."""
        return {
            "knot_time": self.knot_time,
            "swing_knots": self.swing_knots,
            "double_knots": self.double_knots,
            "end_knots": self.end_knots,
            "knots": self.knots,
            "serialized": self.serialized,
            "steps": [
                {"foot": s.foot, "lift_off": s.lift_off, "x_from": s.x_from, "x_to": s.x_to}
                for s in self.steps
            ],
        }

    @property
    def knots(self) -> int:
        return self.gait.knots

    def problem(
        self,
        *,
        foothold_mode: str = "guess",
        options: NlpOptions | None = None,
    ) -> GaitProblem:
        """The NLP on this schedule; options default to ``gait.nlp_options``
        (rigid contact). foothold_mode as in
        :func:`footfall.nlp.refine.problem_from_plan`."""
        return GaitProblem(
            self.gait,
            robot=self.robot,
            options=options,  # None: GaitProblem takes the gait's presets
            terrain=self.terrain,
            footholds=self.footholds,
            foothold_mode=foothold_mode,
            start_x=self.start_x,
        )


def retime(
    reference: Plan,
    *,
    knot_time: float = 0.03,
    swing_knots: int = 7,
    double_knots: int = 2,
    end_knots: int = 2,
    clearance: float | None = None,
) -> Retimed:
    """The contact sequence and footholds of `reference` on a uniform grid.

    Args:
        reference: a non-periodic plan (any method, typically the MIQP's)
            that starts and ends with every foot down and makes at least one
            step.
        knot_time: time between knots [s]; the duration is (N - 1) knot_time.
        swing_knots: knots a foot is off the ground per step (>= 1).
        double_knots: knots with both feet down at each hand-over between
            two steps (>= 2: with rigid contact a foot can push only over an
            interval with stance at both ends, so 2 knots give the landing
            foot one interval to take the load before the other one lifts).
        end_knots: knots with both feet down before the first step and after
            the last (>= 2: the task starts and ends at rest, and under
            backward Euler its last two knots need the same contacts).
        clearance: swing-foot clearance epsilon [m] (default: the reference's).

    One foot swings at a time, in the order of the reference's lift-offs
    (ties: the earlier touchdown, then the robot's foot order). Swings that
    overlap in the reference (both feet off the ground at once, a flight or
    a direct hand-over the MIQP allowed) are serialized: the second starts
    after the first has landed and ``double_knots`` have passed; their
    number is ``Retimed.serialized``. Each stance phase of a foot keeps the
    x of the matching stance phase of the reference (the mean over its
    knots) [m]; the terrain segment and height follow from it in the NLP.

    Raises :class:`RetimeError` for a reference without steps, a periodic
    reference, or one that starts or ends with a foot in the air, and
    :class:`footfall.errors.ParameterError` for bad grid settings.
    """
    _check_grid(knot_time, swing_knots, double_knots, end_knots, clearance)
    if reference.periodic:
        raise RetimeError(
            "the reference plan is periodic; retime lays out a crossing (a task from rest "
            "to rest), so give it a non-periodic plan, e.g. from `footfall cross`"
        )
    from footfall.robot import get_robot

    robot = get_robot(reference.robot)
    names = [f.name for f in reference.feet]
    if sorted(names) != sorted(robot.foot_names):
        raise RetimeError(f"plan feet {names} do not match robot feet {robot.foot_names}")
    feet = [reference.foot(name) for name in robot.foot_names]
    swings = []  # (reference lift-off, reference touchdown, foot index, phase index)
    holds: list[list[float]] = []  # per foot, the foothold x of each stance phase
    for i, foot in enumerate(feet):
        S = np.asarray(foot.in_stance, dtype=bool)
        if not (S[0] and S[-1]):
            where = "first" if not S[0] else "last"
            raise RetimeError(
                f"the {foot.name} foot is in the air at the reference's {where} knot; retime "
                "needs every foot down at the start and the end (the task starts and ends at "
                "rest); for an MIQP plan use footfall.pipeline.nlp_ready first"
            )
        runs = stance_runs(S)
        holds.append([float(np.mean(foot.position[run, 0])) for run in runs])
        for k in range(len(runs) - 1):
            swings.append((int(runs[k][-1]) + 1, int(runs[k + 1][0]), i, k))
    if not swings:
        raise RetimeError(
            "the reference plan makes no step (no foot ever leaves the ground); there is "
            "nothing to retime"
        )
    swings.sort(key=lambda s: (s[0], s[1], s[2]))
    serialized = sum(
        1 for prev, cur in zip(swings, swings[1:]) if cur[0] < prev[1]
    )  # lifted before the previous swing landed

    nf = len(feet)
    columns: list[np.ndarray] = [np.ones((nf, end_knots), dtype=bool)]
    steps: list[Step] = []
    knot = end_knots
    for k, (ref_lift, _, i, phase) in enumerate(swings):
        block = np.ones((nf, swing_knots), dtype=bool)
        block[i] = False
        columns.append(block)
        steps.append(
            Step(
                foot=feet[i].name,
                lift_off=knot,
                touchdown=knot + swing_knots,
                x_from=holds[i][phase],
                x_to=holds[i][phase + 1],
                reference_lift_off=ref_lift,
            )
        )
        knot += swing_knots
        hold = end_knots if k == len(swings) - 1 else double_knots
        columns.append(np.ones((nf, hold), dtype=bool))
        knot += hold
    schedule = np.hstack(columns)
    N = schedule.shape[1]

    footholds = np.full((nf, N), np.nan)
    for i in range(nf):
        runs = stance_runs(schedule[i])
        if len(runs) != len(holds[i]):  # cannot happen: each swing splits one phase
            raise RetimeError(
                f"internal: {feet[i].name} has {len(runs)} stance phases on the new grid "
                f"but {len(holds[i])} in the reference"
            )
        for run, x in zip(runs, holds[i]):
            footholds[i, run] = x

    stride = float(reference.com[-1, 0] - reference.com[0, 0])
    if not stride > 0:
        raise RetimeError(
            f"the reference plan does not move forward (COM travel {stride:.3f} m); the NLP "
            "task needs a positive stride"
        )
    duration = (N - 1) * knot_time
    gait = Gait(
        name=f"{reference.gait.get('name', reference.method)}-retimed",
        schedule=schedule,
        feet=tuple(robot.foot_names),
        speed=stride / duration,
        stride=stride,
        friction=reference.friction,
        clearance=reference.clearance if clearance is None else float(clearance),
        periodic=False,
        description=(
            f"{len(steps)} steps of the {reference.method} plan, {swing_knots}-knot swings, "
            f"{double_knots}-knot double support, {knot_time:.3f} s per knot"
        ),
        nlp_options=dict(RETIMED_NLP_OPTIONS),
    )
    return Retimed(
        gait=gait,
        footholds=footholds,
        start_x=float(reference.com[0, 0]),
        terrain=reference.terrain,
        steps=tuple(steps),
        serialized=serialized,
        knot_time=float(knot_time),
        swing_knots=int(swing_knots),
        double_knots=int(double_knots),
        end_knots=int(end_knots),
        robot=reference.robot,
    )


def cycle_guess(timed: Retimed, cycle: Plan) -> Plan:
    """A starting point for the NLP on a retimed schedule, made by laying a
    solved periodic gait (e.g. the ``amble``) onto its steps.

    The default guess (the body at constant speed, the feet on arcs) leaves
    SNOPT far from a rigid-contact crossing: with 80-120 knots it stops at
    info 13/31/43 (measured on gap and stepping_stones). A walk that already
    solves knows how the body must pitch, crouch and speed up around each
    swing. Each retimed step of foot i is mapped onto the cycle's block from
    foot i's lift-off to the other foot's (swing, then double support),
    knot by knot in proportion, shifted in x so that the cycle's standing foot
    stands on this step's standing foothold at lift-off (the shift blends
    into the next step's over the block); the first block is preceded by
    the cycle's double support, and the last is held at rest once the cycle's
    block runs out. Stance feet stand on the retimed footholds. Time steps,
    velocities and forces are the cycle's. The result is a Plan on exactly
    the retimed grid, to pass as ``guess`` (see
    :func:`footfall.nlp.guess.guess_from_plan`).

    The cycle must be periodic, on the same robot and feet, with one swing
    per foot per cycle and the two swings apart (a walk, not a bound or a
    pronk); otherwise :class:`RetimeError`.
    """
    from dataclasses import replace

    from footfall.plan import FootTrajectory

    if not cycle.periodic:
        raise RetimeError("the cycle for the guess must be a periodic plan (a solved walk)")
    feet = list(timed.gait.feet)
    if sorted(f.name for f in cycle.feet) != sorted(feet):
        raise RetimeError(
            f"the cycle's feet {[f.name for f in cycle.feet]} are not the schedule's {feet}"
        )
    P = cycle.knots - 1  # knot P is knot 0 of the next cycle
    stride, period = cycle.stride, cycle.duration
    lift = []
    for name in feet:
        S = np.asarray(cycle.foot(name).in_stance[:P], dtype=bool)
        lifts = [n for n in range(P) if S[n - 1] and not S[n]]
        if len(lifts) != 1 or S.all():
            raise RetimeError(
                f"the cycle's {name} foot lifts off {len(lifts)} times per cycle; the guess "
                "needs a walk with one swing per foot"
            )
        lift.append(lifts[0])
    if lift[0] == lift[1]:
        raise RetimeError("the cycle lifts both feet at once; the guess needs a walk")
    ix = cycle.position_names.index("base_x")

    def unroll(arr, u: float, xcol: int | None):
        k = int(np.floor(u))
        a = np.array(arr[k % P], dtype=float)
        b = np.array(arr[(k + 1) % P], dtype=float)
        if xcol is not None:
            a[xcol] += (k // P) * stride
            b[xcol] += ((k + 1) // P) * stride
        return a + (u - k) * (b - a)

    def clock(u: float) -> float:
        k = int(np.floor(u))
        t0 = cycle.t[k % P] + (k // P) * period
        t1 = cycle.t[(k + 1) % P] + ((k + 1) // P) * period
        return t0 + (u - k) * (t1 - t0)

    N, e = timed.knots, timed.end_knots
    index = {name: i for i, name in enumerate(feet)}
    src: list[tuple[float, float, bool]] = []  # (cycle index u, x shift, held)
    first = index[timed.steps[0].foot]
    u_end = float(lift[first] + 4 * P)  # start a few cycles in: indices stay positive
    shifts = []
    for st in timed.steps:
        i = index[st.foot]
        j = 1 - i
        base = u_end + ((lift[i] - u_end) % P)  # next lift-off of foot i in the cycle
        span = (lift[j] - lift[i]) % P
        stand = unroll(cycle.foot(feet[j]).position, base, 0)[0]
        shifts.append((base, span, timed.footholds[j, st.lift_off] - stand))
        u_end = base + span
    base0, _, dx0 = shifts[0]
    for n in range(e):
        src.append((base0 - e + n, dx0, False))
    for k, (base, span, dx) in enumerate(shifts):
        last = k == len(timed.steps) - 1
        m = timed.swing_knots + (timed.end_knots if last else timed.double_knots)
        per = span / (timed.swing_knots + timed.double_knots)
        dx_next = dx if last else shifts[k + 1][2]
        for n in range(m):
            u = base + n * per
            # the shift blends into the next block's, so the body moves on
            # smoothly where the steps are not the cycle's length
            blend = dx + (dx_next - dx) * min(n / m, 1.0)
            src.append((min(u, base + span), blend, u > base + span))
    assert len(src) == N

    q = np.array([unroll(cycle.q, u, ix) for u, _, _ in src])
    v = np.array([unroll(cycle.v, u, None) for u, _, _ in src])
    com = np.array([unroll(cycle.com, u, 0) for u, _, _ in src])
    comv = np.array([unroll(cycle.com_velocity, u, None) for u, _, _ in src])
    H = np.array([unroll(cycle.angular_momentum, u, None) for u, _, _ in src])
    dx = np.array([d for _, d, _ in src])
    held = np.array([h for _, _, h in src])
    q[:, ix] += dx
    com[:, 0] += dx
    v[held] = comv[held] = H[held] = 0.0
    t = np.array([clock(u) for u, _, _ in src])
    t -= t[0]
    for n in range(1, N):  # strictly increasing: held knots advance by knot_time
        if held[n] or t[n] < t[n - 1] + 0.25 * timed.knot_time:
            t[n] = t[n - 1] + (timed.knot_time if held[n] else 0.25 * timed.knot_time)
    trajectories = []
    for i, name in enumerate(feet):
        f = cycle.foot(name)
        pos = np.array([unroll(f.position, u, 0) for u, _, _ in src])
        pos[:, 0] += dx
        S = timed.gait.schedule[i]
        pos[S, 0] = timed.footholds[i, S]
        force = np.array([f.force[int(np.floor(u)) % P] for u, _, _ in src[:-1]])
        trajectories.append(FootTrajectory(f.name, f.frame, f.point, S.copy(), pos, force))
    return replace(
        cycle,
        t=t,
        q=q,
        v=v,
        feet=trajectories,
        com=com,
        com_velocity=comv,
        angular_momentum=H,
        periodic=False,
        method="guess",
        terrain=timed.terrain,
        gait=timed.gait.to_dict(),
        solver={},
        extra={"cycle_guess": {"cycle": cycle.gait.get("name"), "stride": stride}},
    )


def retimed_problem(
    reference: Plan,
    *,
    foothold_mode: str = "guess",
    options: NlpOptions | None = None,
    **grid,
) -> GaitProblem:
    """:func:`retime` then :meth:`Retimed.problem`; ``grid`` are retime's
    keyword arguments (knot_time [s], swing_knots, double_knots, end_knots,
    clearance [m])."""
    return retime(reference, **grid).problem(foothold_mode=foothold_mode, options=options)


def refine_retimed(
    reference: Plan,
    *,
    foothold_mode: str = "guess",
    options: NlpOptions | None = None,
    cycle: Plan | str | None = "amble",
    solver: str = "snopt",
    solver_options: dict | None = None,
    keep_failed: bool = False,
    **grid,
) -> Plan:
    """Solve the NLP on the retimed schedule (the counterpart of
    :func:`footfall.nlp.refine.refine`).

    cycle: where the solver starts: a periodic walk laid onto the steps
    (:func:`cycle_guess`): a solved Plan, or a registered gait name, solved
    here on flat ground first (the amble: about 3 s); None: the NLP's
    default guess. ``grid`` are :func:`retime`'s keyword arguments.

    Raises SolveFailedError if it does not converge (unless keep_failed).
    """
    from footfall.nlp.guess import guess_from_plan
    from footfall.nlp.solve import require_success

    timed = retime(reference, **grid)
    problem = timed.problem(foothold_mode=foothold_mode, options=options)
    x0 = None
    if cycle is not None:
        if isinstance(cycle, str):
            cycle = require_success(GaitProblem(cycle, robot=reference.robot).solve())
        x0 = guess_from_plan(problem, cycle_guess(timed, cycle))
    plan = require_success(
        problem.solve(solver=solver, solver_options=solver_options, guess=x0),
        keep_failed=keep_failed,
    )
    plan.extra["retimed_from"] = {
        "method": reference.method,
        "gait": reference.gait.get("name"),
        "foothold_mode": foothold_mode,
        "cycle": None if cycle is None else cycle.gait.get("name"),
        **timed.to_dict(),
    }
    return plan


def _check_grid(
    knot_time: float, swing_knots: int, double_knots: int, end_knots: int, clearance
) -> None:
    if not (isinstance(knot_time, (int, float)) and math.isfinite(knot_time) and knot_time > 0):
        raise ParameterError(f"knot_time must be a positive number of seconds, got {knot_time!r}")
    for name, value, low in (
        ("swing_knots", swing_knots, 1),
        ("double_knots", double_knots, 2),
        ("end_knots", end_knots, 2),
    ):
        if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < low:
            raise ParameterError(f"{name} must be an integer >= {low}, got {value!r}")
    if clearance is not None and not (math.isfinite(clearance) and clearance >= 0):
        raise ParameterError(f"clearance must be >= 0 m, got {clearance!r}")
