"""The two planners side by side, with numbers measured in the same run.

Every task is solved by three methods:

* ``nlp`` -- the fixed-mode NLP (paper section III.B). The contact schedule is
  given: on flat ground the registered periodic gait (one cycle of ``walk`` at
  the task's speed, or ``run``); on a terrain a non-periodic crossing from rest
  to rest, two steps per cycle (:func:`crossing_gait`), whose footholds come
  from the NLP's own guess (each stance phase on the segment under it).
* ``miqp`` -- the free-mode mixed-integer planner (section IV.B): it chooses
  the contacts and the footholds, with a centroidal model, McCormick-relaxed
  torque and a convex hull of each leg's reach. On flat ground it crosses two
  strides from rest to rest at the task's speed (it plans no periodic gaits).
* ``miqp+nlp`` -- the pipeline (:mod:`footfall.pipeline`): the MIQP's
  schedule and footholds, refined by the NLP on the exact model.

Each plan is then checked with :mod:`footfall.checks` and simulated in Drake
on the task's terrain. A row of the report holds, per task and method: solve
time, success, cost, the dynamics error against the exact multibody model
(torque relaxation error, reach violation, angular-momentum residual), the
physics check, and the simulated outcome (survived, distance, tracking error).
Nothing is read from stored results: :func:`compare` solves everything, and
:func:`write_report` writes what that run measured.

    >>> from footfall.comparison import compare
    >>> comparison = compare(["walk-0.4", "gap"], out="runs/compare")   # doctest: +SKIP
    >>> print(comparison.rows[0].summary())                              # doctest: +SKIP
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from footfall import __version__
from footfall.errors import FootfallError, ParameterError, SolveFailedError, UnknownNameError
from footfall.gaits import DEFAULT_CLEARANCE, DEFAULT_FRICTION
from footfall.miqp.solvers import DEFAULT_GAP, DEFAULT_TIME_LIMIT
from footfall.miqp.task import DEFAULT_KNOTS, DEFAULT_MIN_SWING_KNOTS
from footfall.nlp import plan_gait
from footfall.nlp.problem import FOOTHOLD_MODES
from footfall.pipeline import DEFAULT_FOOTHOLD_MODE
from footfall.plan import Plan, _jsonable, write_atomic, write_json
from footfall.terrain import TERRAINS, get_terrain

METHODS = ("nlp", "miqp", "miqp+nlp")
WALK_STRIDE = 0.2  # [m] the walk gait's stride at every speed
FLAT_DISTANCE = 0.4  # [m] the MIQP's flat crossing: two walking strides
# The NLP's terrain crossing: knots per two-step cycle; 14 converges faster
# than 20 and fails faster where the schedule does not fit (lab/notebook.md).
CYCLE_KNOTS = 14
CYCLE_LENGTH = 0.25  # [m] the longest forward travel per such cycle


@dataclass(frozen=True)
class Task:
    """One comparison task.

    Attributes:
        name: the task's name in the report.
        kind: "walk" (flat, steady walking), "run" (flat, with flight) or
            "terrain" (cross a registered terrain from rest to rest).
        terrain: registered terrain name.
        speed: mean forward speed [m/s].
        description: one line for the report.
    """

    name: str
    kind: str
    terrain: str = "flat"
    speed: float = 0.3
    description: str = ""


def _tasks() -> dict[str, Task]:
    tasks = {}
    flat = f"nlp: one periodic cycle; miqp: {FLAT_DISTANCE} m from rest to rest"
    for v in (0.2, 0.4, 0.6):
        tasks[f"walk-{v}"] = Task(
            f"walk-{v}",
            "walk",
            "flat",
            v,
            f"flat ground, walking at {v} m/s ({flat}, stride {WALK_STRIDE} m)",
        )
    tasks["run"] = Task(
        "run", "run", "flat", 0.5, f"flat ground, running at 0.5 m/s ({flat}, flight allowed)"
    )
    for name, terrain in TERRAINS.items():
        tasks[name] = Task(name, "terrain", name, 0.3, f"terrain {name}: {terrain.description}")
    return tasks


TASKS: dict[str, Task] = _tasks()
QUICK_TASKS = ("walk-0.4", "gap")
GROUPS = {
    "all": tuple(TASKS),
    "quick": QUICK_TASKS,
    "walk": tuple(n for n, t in TASKS.items() if t.kind == "walk"),
    "terrains": tuple(n for n, t in TASKS.items() if t.kind == "terrain"),
}


def resolve_tasks(names: Sequence[str | Task] | None) -> list[Task]:
    """Task names, group names (all, quick, walk, terrains) or Task objects
    -> tasks, in order, without repeats. Unknown names raise UnknownNameError."""
    if not names:
        names = GROUPS["all"]
    out: list[Task] = []
    for name in names:
        if isinstance(name, Task):
            if name not in out:
                out.append(name)
            continue
        for n in GROUPS.get(name, (name,)):
            if n not in TASKS:
                raise UnknownNameError("task", n, list(TASKS) + list(GROUPS))
            if TASKS[n] not in out:
                out.append(TASKS[n])
    return out


@dataclass
class Settings:
    """How hard each method tries.

    Attributes:
        knots: MIQP knots N (the refined plan keeps them).
        min_swing_knots: the MIQP's shortest swing [knots].
        time_limit: MIQP time limit [s] (None: :data:`DEFAULT_TIME_LIMIT`, or none
            with a node limit).
        gap: MIQP relative gap to stop at.
        node_limit: stop the MIQP after this many branch-and-bound nodes
            (None: no limit). A node limit, unlike a time limit, gives the
            same plan on any machine.
        foothold_mode: the pipeline's NLP foothold mode.
        simulate: simulate every plan.
    """

    knots: int = DEFAULT_KNOTS
    min_swing_knots: int = DEFAULT_MIN_SWING_KNOTS
    time_limit: float | None = None
    gap: float = DEFAULT_GAP
    node_limit: int | None = None
    foothold_mode: str = DEFAULT_FOOTHOLD_MODE
    simulate: bool = True

    @classmethod
    def quick(cls) -> Settings:
        """The MIQP stops after its root node (the warm start improved by
        SCIP's root heuristics, 5-10 s): the same plans on any machine, for CI."""
        return cls(node_limit=1)

    def validate(self) -> None:
        """Refuse settings no run can mean, before any solve (ParameterError,
        from the MIQP's and the pipeline's own validation)."""
        from footfall.miqp.solvers import resolve_limits
        from footfall.miqp.task import make_task

        make_task("flat", knots=self.knots, min_swing_knots=self.min_swing_knots)
        resolve_limits(self.time_limit, self.node_limit, self.gap)
        if self.foothold_mode not in FOOTHOLD_MODES:
            raise ParameterError(
                f"foothold mode must be one of {', '.join(FOOTHOLD_MODES)}, "
                f"got {self.foothold_mode!r}"
            )

    def describe(self) -> str:
        limits = []
        if self.node_limit is not None:
            limits.append(f"node limit {self.node_limit}")
        if self.time_limit is not None or self.node_limit is None:
            limits.append(f"time limit {self.time_limit or DEFAULT_TIME_LIMIT:g} s")
        limit = ", ".join(limits + [f"gap {100 * self.gap:g}%"])
        return f"MIQP {self.knots} knots, swings >= {self.min_swing_knots} knots, {limit}"


@dataclass
class Row:
    """One task solved by one method, and what the plan is worth.

    Attributes (units in brackets; nan / None where not measured):
        task, method: what was solved, and how.
        success: the planner returned a converged plan.
        failed_stage: the first stage that failed ("nlp", "miqp", "check",
            "sim") or None; reason says why in words.
        solve_time: solver time [s] (the pipeline: MIQP + NLP).
        cost: the method's own objective (not comparable across methods).
        check_ok: the plan passes the independent physics checks.
        check_failed: the names of the checks it fails.
        torque_error: worst |relaxed - true| centroidal torque [N m]
            (0 for NLP plans: they use the exact angular momentum).
        reach_error: worst distance of a planned foot from where its leg puts
            it on the multibody model, |p_foot - FK(q)| [m].
        momentum_residual: worst angular-momentum balance residual, H from
            Drake [N m s].
        survived, finished: the simulation stayed up / reached the plan's end.
        distance, planned_distance: base travel in the simulation / the plan [m].
        tracking_rms: base position tracking RMS [m].
        landed, landings_planned: planned footfalls and how many the simulated
            robot made (before it fell or the run ended).
        landing_error: the worst |simulated - planned| landing spot [m].
        fall: "t = .. s: reason" if the robot fell.
        files: the plan and simulation files written.
    """

    task: str
    method: str
    success: bool = False
    failed_stage: str | None = None
    reason: str = ""
    solve_time: float = math.nan
    cost: float = math.nan
    knots: int | None = None
    check_ok: bool | None = None
    check_failed: list[str] = field(default_factory=list)
    torque_error: float = math.nan
    reach_error: float = math.nan
    momentum_residual: float = math.nan
    survived: bool | None = None
    finished: bool | None = None
    distance: float = math.nan
    planned_distance: float = math.nan
    tracking_rms: float = math.nan
    landed: int | None = None
    landings_planned: int | None = None
    landing_error: float = math.nan
    fall: str = ""
    schedule: str = ""
    files: dict[str, str] = field(default_factory=dict)

    @property
    def ok(self) -> bool:
        """Every stage passed: a converged plan that passes the checks and
        is followed in simulation."""
        return self.failed_stage is None

    def summary(self) -> str:
        return (
            f"{self.task:>16} {self.method:>9}: "
            + ("ok" if self.ok else f"fails at {self.failed_stage}: {self.reason}")
            + f" (solve {self.solve_time:.2f} s)"
        )


@dataclass
class Comparison:
    """All rows of one comparison run, with the settings used."""

    tasks: list[Task]
    settings: Settings
    rows: list[Row]
    wall_time: float = 0.0
    out: Path | None = None

    def row(self, task: str, method: str) -> Row:
        for r in self.rows:
            if r.task == task and r.method == method:
                return r
        raise KeyError(f"no row for task {task!r} and method {method!r}")

    def to_dict(self) -> dict[str, Any]:
        return {
            "format": "footfall-compare",
            "version": 1,
            "settings": asdict(self.settings),
            "tasks": [asdict(t) for t in self.tasks],
            "wall_time": self.wall_time,
            "rows": [_jsonable(asdict(r)) for r in self.rows],
        }

    @classmethod
    def load(cls, path: str | Path) -> Comparison:
        """Read the ``results.json`` of a run back (unmeasured numbers, stored
        as null, come back as nan)."""
        import json

        path = Path(path)
        try:
            data = json.loads(path.read_text())
            if data.get("format") != "footfall-compare":
                raise ValueError("not a footfall-compare results file")
            nan_fields = {k for k, f in Row.__dataclass_fields__.items() if f.default is math.nan}
            rows = [
                Row(**{k: (math.nan if v is None and k in nan_fields else v) for k, v in r.items()})
                for r in data["rows"]
            ]
            return cls(
                tasks=[Task(**t) for t in data["tasks"]],
                settings=Settings(**data["settings"]),
                rows=rows,
                wall_time=float(data["wall_time"]),
                out=path.parent,
            )
        except (OSError, ValueError, KeyError, TypeError, AttributeError) as e:
            raise FootfallError(f"{path}: cannot read comparison results ({e})") from None


# --------------------------------------------------------------- the methods
def crossing_gait(
    distance: float,
    speed: float,
    friction: float = DEFAULT_FRICTION,
    clearance: float = DEFAULT_CLEARANCE,
):
    """A non-periodic walking schedule from rest to rest over `distance` [m]
    at mean `speed` [m/s]: as many two-step cycles as keep a cycle within
    :data:`CYCLE_LENGTH`, :data:`CYCLE_KNOTS` knots each (the front foot
    swings for the first half, the back foot for the second), both feet down
    at the start and for the last two knots (the NLP ends at rest)."""
    from footfall.gaits import Gait

    if not (math.isfinite(distance) and distance > 0):
        raise ParameterError(f"crossing distance must be positive [m], got {distance}")
    cycles = max(1, math.ceil(distance / CYCLE_LENGTH - 1e-9))
    K, half = CYCLE_KNOTS, CYCLE_KNOTS // 2
    S = np.ones((2, K * cycles), dtype=bool)
    for j in range(cycles):
        k0, last = K * j, j == cycles - 1
        S[0, k0 + 1 : k0 + half + (0 if last else 1)] = False  # front swing
        S[1, k0 + half + 1 : k0 + K - (2 if last else 0)] = False  # back swing
    return Gait(
        f"crossing-{cycles}x",
        S,
        speed=speed,
        stride=distance,
        friction=friction,
        clearance=clearance,
        periodic=False,
        description=f"{cycles} walking cycles from rest to rest over {distance:.3f} m",
    )


def _solve_nlp(task: Task) -> Plan:
    """The fixed-mode NLP's plan for `task` (raises SolveFailedError)."""
    if task.kind == "walk":
        return plan_gait("walk", speed=task.speed, stride=WALK_STRIDE)
    if task.kind == "run":
        return plan_gait("run", speed=task.speed)
    from footfall.nlp import GaitProblem
    from footfall.nlp.solve import require_success

    terrain = get_terrain(task.terrain)
    start = terrain.start if terrain.start is not None else 0.0
    goal = terrain.goal if terrain.goal is not None else start + FLAT_DISTANCE
    problem = GaitProblem(crossing_gait(goal - start, task.speed), terrain=terrain, start_x=start)
    return require_success(problem.solve())


def _miqp_settings(task: Task) -> dict[str, Any]:
    if task.kind in ("walk", "run"):
        s: dict[str, Any] = {"start": 0.0, "goal": FLAT_DISTANCE, "speed": task.speed}
        if task.kind == "run":
            s["flight"] = True
        return s
    return {"speed": task.speed}


# ---------------------------------------------------------------- measuring
def reach_error(plan: Plan) -> np.ndarray:
    """[N, feet] distance of each planned foot from the foot of the plan's
    own q on the multibody model, |p_foot - FK(q)| [m] (Drake). For a straight
    leg this is how far the foot is off its leg's arc."""

    robot = plan.robot_model()
    plant = robot.make_plant()
    ctx = plant.CreateDefaultContext()
    names = list(plant.GetPositionNames(add_model_instance_prefix=False))
    order = [list(plan.position_names).index(n) for n in names]
    out = np.zeros((plan.knots, len(plan.feet)))
    frames = [(plant.GetFrameByName(f.frame), np.asarray(f.point, float)) for f in plan.feet]
    for n in range(plan.knots):
        plant.SetPositions(ctx, plan.q[n, order])
        for i, (frame, point) in enumerate(frames):
            p = plant.CalcPointsPositions(ctx, frame, point.reshape(3, 1), plant.world_frame())
            out[n, i] = float(np.linalg.norm(p.ravel() - plan.feet[i].position[n]))
    return out


def measure_plan(row: Row, plan: Plan, report=None) -> None:
    """Fill the plan's numbers into `row`: cost, dynamics errors, check."""
    row.cost = float(plan.solver.get("cost", math.nan))
    row.knots = plan.knots
    row.schedule = ";".join(
        f"{f.name}={''.join('#' if s else '.' for s in f.in_stance)}" for f in plan.feet
    )
    row.reach_error = float(reach_error(plan).max())
    if plan.method == "miqp":
        row.torque_error = float(plan.extra.get("torque_relaxation_error_max", math.nan))
    else:
        row.torque_error = 0.0
    report = report if report is not None else plan.check()
    row.check_ok = bool(report.ok)
    row.check_failed = [c.name for c in report.failed()]
    if "angular_momentum_balance" in report:
        row.momentum_residual = float(report["angular_momentum_balance"].value)
    if not report.ok and row.failed_stage is None:
        row.failed_stage = "check"
        row.reason = f"fails the physics check ({', '.join(row.check_failed)})"


def measure_sim(row: Row, plan: Plan, folder: Path | None) -> None:
    """Simulate `plan` on its terrain and fill in the outcome."""
    from footfall.pipeline import judge_simulation
    from footfall.sim import simulate

    try:
        sim = simulate(plan)
    except FootfallError as e:
        row.survived = None
        if row.failed_stage is None:
            row.failed_stage, row.reason = "sim", f"the simulation could not run: {e}"
        return
    m = sim.metrics
    row.survived = not m.fell
    row.finished = bool(m.finished)
    row.distance = float(m.distance)
    row.planned_distance = float(m.planned_distance)
    row.tracking_rms = float(m.tracking["base_position_rms"])
    td = m.touchdowns
    row.landed, row.landings_planned = int(td["landed"]), int(td["planned"])
    if td["worst_error"] is not None:
        row.landing_error = abs(float(td["worst_error"]["error"]))
    if m.fell:
        row.fall = f"t = {float(m.fall_time):.3f} s: {m.fall_reason}"
    ok, why = judge_simulation(m)
    if not ok and row.failed_stage is None:
        row.failed_stage, row.reason = "sim", why
    if folder is not None:
        row.files["sim"] = str(sim.save(folder / "sim.json"))


# --------------------------------------------------------------------- run
def compare(
    tasks: Sequence[str | Task] | None = None,
    *,
    methods: Sequence[str] = METHODS,
    settings: Settings | None = None,
    out: str | Path | None = None,
    progress: Callable[[str], None] | None = None,
) -> Comparison:
    """Solve every task with every method, check and simulate each plan.

    Args:
        tasks: task or group names (see :data:`TASKS`, :data:`GROUPS`) or
            :class:`Task` objects (a task's terrain may be a terrain file);
            default all.
        methods: a subset of :data:`METHODS`.
        settings: MIQP effort and pipeline options (:class:`Settings`).
        out: folder; each plan goes to ``OUT/<task>/<method>/plan.json`` and
            its simulation to ``.../sim.json``, then :func:`write_report`
            writes ``OUT/report.md``, ``OUT/report.png`` and ``OUT/results.json``.
        progress: called with one line per finished row.

    A task that fails is a row saying which stage failed and why, never an
    exception (bad arguments still raise FootfallError).
    """
    chosen = resolve_tasks(tasks)
    for m in methods:
        if m not in METHODS:
            raise UnknownNameError("method", m, list(METHODS))
    settings = settings or Settings()
    settings.validate()
    say = progress or (lambda _line: None)
    out_dir = Path(out) if out is not None else None
    t_all = time.perf_counter()
    rows: list[Row] = []
    for task in chosen:
        folder = (out_dir / task.name) if out_dir is not None else None
        if "nlp" in methods:
            rows.append(_run_nlp(task, settings, folder))
            say(rows[-1].summary())
        if "miqp" in methods or "miqp+nlp" in methods:
            for row in _run_miqp(task, settings, folder, methods):
                rows.append(row)
                say(row.summary())
    comparison = Comparison(chosen, settings, rows, time.perf_counter() - t_all, out_dir)
    if out_dir is not None:
        write_report(comparison, out_dir)
    return comparison


def _run_nlp(task: Task, settings: Settings, folder: Path | None) -> Row:
    row = Row(task.name, "nlp")
    t0 = time.perf_counter()
    try:
        plan = _solve_nlp(task)
    except SolveFailedError as e:
        row.solve_time = time.perf_counter() - t0
        row.failed_stage, row.reason = "nlp", _one_line(e).split(". Try ")[0]
        return row
    except FootfallError as e:
        row.solve_time = time.perf_counter() - t0
        row.failed_stage, row.reason = "nlp", f"cannot set up the NLP: {_one_line(e)}"
        return row
    row.success = True
    row.solve_time = float(plan.solver.get("solve_time", time.perf_counter() - t0))
    _save(row, plan, folder, "nlp")
    measure_plan(row, plan)
    if settings.simulate:
        measure_sim(row, plan, folder / "nlp" if folder is not None else None)
    return row


def _run_miqp(task: Task, settings: Settings, folder: Path | None, methods) -> list[Row]:
    """The MIQP solve is shared: the miqp row is its plan, the miqp+nlp row
    its refinement (the pipeline's stages)."""
    from footfall.pipeline import cross_pipeline

    miqp_settings = {
        **_miqp_settings(task),
        "knots": settings.knots,
        "min_swing_knots": settings.min_swing_knots,
    }
    refine = "miqp+nlp" in methods
    result = cross_pipeline(
        task.terrain,
        refine=refine,
        simulate=False,
        miqp_settings=miqp_settings,
        time_limit=settings.time_limit,
        node_limit=settings.node_limit,
        gap=settings.gap,
        foothold_mode=settings.foothold_mode if refine else None,
    )
    rows = []
    mst = result.stage("miqp")
    miqp_time = float(mst.numbers.solve_time) if mst.numbers is not None else mst.seconds
    if "miqp" in methods:
        row = Row(task.name, "miqp", solve_time=miqp_time)
        if result.miqp_plan is None:
            row.failed_stage, row.reason = "miqp", mst.message
        else:
            row.success = True
            _save(row, result.miqp_plan, folder, "miqp")
            measure_plan(row, result.miqp_plan)
            if settings.simulate:
                measure_sim(row, result.miqp_plan, folder / "miqp" if folder else None)
        rows.append(row)
    if "miqp+nlp" in methods:
        row = Row(task.name, "miqp+nlp", solve_time=miqp_time)
        nst = result.stage("nlp")
        attempts = nst.numbers.attempts if nst.numbers is not None else []
        nlp_time = sum(float(a.solve_time) for a in attempts) if attempts else nst.seconds
        if result.miqp_plan is None:
            row.failed_stage, row.reason = "miqp", mst.message
        elif result.nlp_plan is None:
            row.solve_time = miqp_time + nlp_time
            row.failed_stage, row.reason = "nlp", nst.message
        else:
            plan = result.nlp_plan
            row.success = True
            row.solve_time = miqp_time + nlp_time
            _save(row, plan, folder, "miqp+nlp")
            measure_plan(row, plan, result.check)
            if settings.simulate:
                measure_sim(row, plan, folder / "miqp+nlp" if folder else None)
        rows.append(row)
    return rows


def _save(row: Row, plan: Plan, folder: Path | None, method: str) -> None:
    if folder is not None:
        row.files["plan"] = str(plan.save(folder / method / "plan.json"))


def _one_line(e: Exception) -> str:
    return " ".join(str(e).split())


# ------------------------------------------------------------------ report
def _fmt(x: float | None, spec: str = ".2f", scale: float = 1.0) -> str:
    if x is None or (isinstance(x, float) and not math.isfinite(x)):
        return "-"
    return format(x * scale, spec)


def _yes(x: bool | None) -> str:
    return "-" if x is None else ("yes" if x else "**no**")


def table_markdown(rows: Sequence[Row]) -> str:
    """The per-task, per-method table (Markdown)."""
    head = (
        "| task | method | success | solve time [s] | cost | torque relax. err. [N m] "
        "| reach viol. [mm] | momentum resid. [N m s] | physics check | sim: survived "
        "| sim: distance [m] (plan) | sim: tracking RMS [mm] "
        "| sim: landings (worst off [mm]) | first failing stage |\n"
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"
    )
    lines = [head]
    for r in rows:
        check = "-" if r.check_ok is None else ("pass" if r.check_ok else "**FAIL**")
        dist = (
            "-" if not math.isfinite(r.distance) else f"{r.distance:.3f} ({r.planned_distance:.3f})"
        )
        failed = "none" if r.ok else f"{r.failed_stage}: {r.reason}".replace("|", "/")
        lands = (
            "-"
            if r.landings_planned is None
            else f"{r.landed}/{r.landings_planned} ({_fmt(r.landing_error, '.0f', 1e3)})"
        )
        lines.append(
            f"| {r.task} | {r.method} | {_yes(r.success)} | {_fmt(r.solve_time)} "
            f"| {_fmt(r.cost, '.4g')} | {_fmt(r.torque_error)} | {_fmt(r.reach_error, '.1f', 1e3)} "
            f"| {_fmt(r.momentum_residual, '.2g')} | {check} | {_yes(r.survived)} | {dist} "
            f"| {_fmt(r.tracking_rms, '.0f', 1e3)} | {lands} | {failed} |"
        )
    return "\n".join(lines)


def report_markdown(c: Comparison, figure: str | None = "report.png") -> str:
    """The whole report: settings, methods, the table, the task list and the
    contact schedules."""
    s = c.settings
    lines = [
        "# footfall compare: the fixed-mode NLP against the mixed-integer planner",
        "",
        f"Generated by `footfall compare` (footfall {__version__}) on "
        f"{time.strftime('%Y-%m-%d %H:%M')}, from the solves of this run "
        f"({c.wall_time:.0f} s in all); nothing is read from stored results.",
        "",
        f"Settings: {s.describe()}; pipeline NLP foothold mode "
        f"{s.foothold_mode!r}; simulation {'on' if s.simulate else 'off'} (Drake, point "
        "contact, time-varying LQR tracking controller).",
        "",
        "Methods: **nlp** = fixed-mode NLP with a given schedule (periodic gait on flat "
        "ground; on a terrain a rest-to-rest crossing, two steps per cycle, footholds from "
        "its guess); **miqp** = free-mode mixed-integer planner (chooses contacts and "
        "footholds; centroidal model with relaxed torque and reach); **miqp+nlp** = the "
        "MIQP's schedule and footholds refined by the NLP on the exact multibody model.",
        "",
        "## Results",
        "",
    ]
    if figure:
        lines += [f"![solve time, dynamics error and simulated distance]({figure})", ""]
    lines.append(table_markdown(c.rows))
    lines += [
        "",
        "Columns: *success* = the planner returned a converged plan; *solve time* = "
        "solver time (miqp+nlp: MIQP + NLP); *cost* = each method's own objective, not "
        "comparable across methods; *torque relax. err.* = |McCormick torque - true "
        "torque of the plan's forces| (0 for NLP plans, which use the exact angular "
        "momentum); *reach viol.* = worst |planned foot - foot of the plan's q| on the "
        "multibody model (Drake); *momentum resid.* = worst angular-momentum balance "
        "residual with H from Drake; *physics check* = `footfall.checks`; *sim* = Drake "
        "simulation on the task's terrain (distance of the base, tracking RMS of its "
        "position, planned footfalls made and the worst distance of one from its "
        "planned spot).",
        "",
        "## Tasks",
        "",
    ]
    for t in c.tasks:
        lines.append(f"- **{t.name}**: {t.description}")
    schedules = [r for r in c.rows if r.schedule]
    if schedules:
        lines += ["", "## Contact schedules (`#` stance, `.` swing)", "", "```text"]
        for r in schedules:
            lines.append(f"{r.task:>16} {r.method:>9}  {r.schedule}")
        lines.append("```")
    return "\n".join(lines) + "\n"


def write_report(c: Comparison, out: str | Path) -> list[Path]:
    """Write OUT/report.md, OUT/report.png and OUT/results.json."""
    out = Path(out)
    from footfall.viz.comparison import plot_comparison

    paths = [plot_comparison(c, out / "report.png")]
    md = out / "report.md"
    write_atomic(md, report_markdown(c, "report.png"))
    paths.insert(0, md)
    res = out / "results.json"
    write_json(res, c.to_dict())
    paths.append(res)
    return paths
