"""From terrain to a physically checked crossing: MIQP -> NLP -> check -> simulation.

The two planners joined the way their authors meant them to be: the
mixed-integer planner (:mod:`footfall.miqp`) chooses when each foot is down
and where, with relaxed dynamics; the NLP (:func:`footfall.nlp.refine`) keeps
that schedule and those footholds and makes the motion exact on the multibody
model; the independent checker (:mod:`footfall.checks`) recomputes the
physics from the saved plan; Drake's simulation (:mod:`footfall.sim`) runs it
on the same terrain (one box per contact segment, nothing where the gaps are).

Each stage is one function, plan in, :class:`Stage` record out
(:func:`miqp_stage`, :func:`nlp_stage`, :func:`check_stage`,
:func:`sim_stage`); :func:`cross_pipeline` only sequences them. A record is
``ok``, ``failed`` (with the reason in words) or ``skipped`` (an earlier
stage failed, or it was not asked for), with a typed payload of the stage's
key numbers. The outputs of the stages that succeeded are written even when
a later one fails; nothing is half-written (every file goes through
:func:`footfall.plan.write_atomic`)::

    OUT/miqp/plan.json       the MIQP plan (method "miqp")
    OUT/nlp/plan.json        the refined plan (method "nlp")
    OUT/nlp/failed_plan.json the NLP's last iterate when it did not converge
    OUT/nlp/check.json       the physics check of the refined plan
    OUT/sim/sim.json         the simulation (plus sim_tracking.png, sim.html)
    OUT/pipeline.json        the stage records and the settings

    >>> from footfall.pipeline import cross_pipeline
    >>> result = cross_pipeline("gap", refine=True, simulate=True, out="runs/gap")  # doctest: +SKIP
    >>> print(result.table())                                   # doctest: +SKIP
    >>> result.ok, result.failed_stage                          # doctest: +SKIP
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from footfall.errors import FootfallError, ParameterError, SolveFailedError
from footfall.miqp.solvers import DEFAULT_GAP
from footfall.nlp.problem import FOOTHOLD_MODES
from footfall.nlp.refine import GUESSES as NLP_GUESSES
from footfall.nlp.solve import DEFAULT_SOLVER
from footfall.plan import FootTrajectory, Plan, _jsonable, write_json
from footfall.robot import get_robot
from footfall.terrain import Terrain, get_terrain

if TYPE_CHECKING:
    from footfall.sim.metrics import SimMetrics

STAGES = ("miqp", "nlp", "check", "sim")

#: How the NLP uses the MIQP's footholds: "guess" (they pick the terrain
#: segments and seed the NLP) or "target" (also a cost pulling the NLP's
#: footholds to them); the other is tried when the first does not converge.
#: Both converged on the same plans; "guess" has the bounded time.
DEFAULT_FOOTHOLD_MODE = "guess"
#: The NLP's COM height bound when it refines an MIQP plan [m] (the NLP's own
#: default is footfall.nlp.options.DEFAULT_MIN_COM_HEIGHT): the MIQP's plans
#: often need the body lower.
REFINE_MIN_COM_HEIGHT = 0.06

# The files each stage writes, relative to OUT (removed at the start of a run
# so that a folder never mixes the outputs of two runs).
STAGE_FILES = {
    "miqp": ["miqp/plan.json", "miqp/crossing.png", "miqp/animation.html"]
    + [f"miqp/{name}.png" for name in ("modes", "joints", "body", "forces", "feet")],
    "nlp": ["nlp/plan.json", "nlp/failed_plan.json", "nlp/animation.html"]
    + [f"nlp/{name}.png" for name in ("modes", "joints", "body", "forces", "feet")],
    "check": ["nlp/check.json", "miqp/check.json"],
    "sim": ["sim/sim.json", "sim/sim_tracking.png", "sim/sim.html"],
}


# ---------------------------------------------------------- stage payloads
@dataclass
class MiqpNumbers:
    """What the MIQP stage reached (units in brackets)."""

    status: str  # the solver's status ("optimal", "gaplimit", "nodelimit", ...)
    gap: float  # relative optimality gap reached [-]
    solve_time: float  # [s]
    first_solution_time: float  # when a first plan was known [s]
    cost: float  # objective of the plan [-]
    nodes: int  # branch-and-bound nodes
    torque_relaxation_error_max: float  # |tau_relaxed - tau_true| [N m]
    reach_error_max: float  # planned foot off its leg's arc [m]
    schedule: str  # "front=#..#;back=##.#"


@dataclass
class NlpAttempt:
    """One NLP solve of the MIQP's schedule."""

    foothold_mode: str
    min_com_height: float  # [m]
    force_gating: str
    guess: str
    status: str
    success: bool
    iterations: int | None
    solve_time: float | None  # [s]
    max_violation: float | None


@dataclass
class NlpNumbers:
    """What the NLP stage reached: the last attempt, and every attempt."""

    status: str
    success: bool
    iterations: int | None
    solve_time: float | None  # [s]
    cost: float | None
    max_violation: float | None
    foothold_mode: str
    min_com_height: float  # [m]
    attempts: list[NlpAttempt]
    schedule_changes: list[str]  # what nlp_ready changed in the MIQP's schedule
    foothold_shift_max: float  # largest move of a foothold from the MIQP's [m]


@dataclass
class CheckNumbers:
    """The physics check of the plan that was checked."""

    plan: str  # its method, "nlp" or "miqp"
    ok: bool
    max_violation: float
    failed: list[str]  # the names of the checks it fails


@dataclass
class SimNumbers:
    """The simulated outcome (units in brackets)."""

    survived: bool
    fell: bool
    fall_time: float | None  # [s]
    fall_reason: str
    finished: bool
    distance: float  # base travel [m]
    planned_distance: float  # [m]
    sim_time: float  # [s]
    base_position_rms: float  # tracking error [m]
    ground: str  # the simulated ground against the terrain, in words


@dataclass
class Stage:
    """What one stage did.

    Attributes:
        name: "miqp", "nlp", "check" or "sim".
        status: "ok", "failed" or "skipped".
        seconds: wall time of the stage [s].
        message: one line: the outcome, or why it failed / was skipped.
        files: paths the stage wrote.
        numbers: the stage's key numbers (:class:`MiqpNumbers`,
            :class:`NlpNumbers`, :class:`CheckNumbers`, :class:`SimNumbers`),
            or None where it did not get that far.
    """

    name: str
    status: str = "skipped"
    seconds: float = 0.0
    message: str = ""
    files: list[str] = field(default_factory=list)
    numbers: MiqpNumbers | NlpNumbers | CheckNumbers | SimNumbers | None = None

    @property
    def ok(self) -> bool:
        return self.status == "ok"

    @property
    def failed(self) -> bool:
        return self.status == "failed"

    def to_dict(self) -> dict[str, Any]:
        return {
            "name": self.name,
            "status": self.status,
            "seconds": self.seconds,
            "message": self.message,
            "files": list(self.files),
            "numbers": {} if self.numbers is None else _jsonable(asdict(self.numbers)),
        }


@dataclass
class PipelineResult:
    """The outcome of :func:`cross_pipeline`: one :class:`Stage` per stage and
    the objects each produced (None where a stage did not run or failed)."""

    terrain: str
    settings: dict[str, Any]
    stages: list[Stage]
    miqp_plan: Plan | None = None
    nlp_plan: Plan | None = None
    check: Any = None  # footfall.checks.CheckReport of the plan that was checked
    sim: Any = None  # footfall.sim.SimResult
    out: Path | None = None

    def stage(self, name: str) -> Stage:
        for s in self.stages:
            if s.name == name:
                return s
        raise KeyError(f"no stage {name!r}; stages: {[s.name for s in self.stages]}")

    @property
    def failed_stage(self) -> Stage | None:
        """The first stage that failed, or None."""
        return next((s for s in self.stages if s.failed), None)

    @property
    def ok(self) -> bool:
        """No stage failed (skipped stages that were not asked for are fine)."""
        return self.failed_stage is None

    @property
    def final_plan(self) -> Plan | None:
        """The refined plan if there is one, else the MIQP plan."""
        return self.nlp_plan if self.nlp_plan is not None else self.miqp_plan

    def table(self) -> str:
        """The stage table, then a verdict line."""
        lines = [f"{'stage':<6} {'status':<8} {'time s':>7}  result", "-" * 72]
        for s in self.stages:
            t = f"{s.seconds:7.1f}" if s.status != "skipped" else "      -"
            lines.append(f"{s.name:<6} {s.status:<8} {t}  {s.message}")
        bad = self.failed_stage
        if bad is None:
            lines.append(f"pipeline on {self.terrain!r}: every stage passed")
        else:
            lines.append(f"pipeline on {self.terrain!r}: FAILED at stage {bad.name}: {bad.message}")
        return "\n".join(lines)

    def to_dict(self) -> dict[str, Any]:
        bad = self.failed_stage
        return {
            "format": "footfall-pipeline",
            "version": 1,
            "terrain": self.terrain,
            "settings": _jsonable(self.settings),
            "ok": self.ok,
            "failed_stage": None if bad is None else bad.name,
            "stages": [s.to_dict() for s in self.stages],
        }

    def save(self, path: str | Path) -> Path:
        """Write the stage records as JSON (atomically)."""
        path = Path(path)
        write_json(path, self.to_dict())
        return path


@dataclass(frozen=True)
class Refinement:
    """How the NLP stage refines an MIQP plan (see :func:`cross_pipeline`)."""

    options: Any  # footfall.nlp.NlpOptions
    foothold_mode: str
    solver: str
    solver_options: dict[str, Any] | None
    guess: str


# ------------------------------------------------------------------ stages
def miqp_stage(
    crossing, *, out: Path | None = None, figures: bool = False, **solve
) -> tuple[Stage, Plan | None]:
    """Solve a built crossing (or record why none can be built: pass the
    :class:`~footfall.miqp.InfeasibleCrossingError`); `solve` are the
    arguments of :func:`footfall.miqp.solve_crossing` (solver, limits,
    verbose, params). Returns the record and the MIQP plan (None if the stage
    failed)."""
    from footfall import miqp

    s = Stage("miqp")
    t0 = time.perf_counter()
    try:
        if isinstance(crossing, miqp.InfeasibleCrossingError):
            raise crossing
        plan = miqp.solve_crossing(crossing, **solve)
    except miqp.InfeasibleCrossingError as e:
        _fail(s, t0, f"infeasible MIQP: {e}")
        return s, None
    except SolveFailedError as e:
        _fail(s, t0, f"the MIQP found no crossing: {e}")
        return s, None
    s.seconds = time.perf_counter() - t0
    sv, ex = plan.solver, plan.extra
    s.status = "ok"
    s.numbers = MiqpNumbers(
        status=sv.get("status"),
        gap=sv.get("gap"),
        solve_time=sv.get("solve_time"),
        first_solution_time=sv.get("first_solution_time", math.nan),
        cost=sv.get("cost"),
        nodes=sv.get("nodes"),
        torque_relaxation_error_max=ex.get("torque_relaxation_error_max"),
        reach_error_max=ex.get("reach_error_max"),
        schedule=plan.gait.get("schedule"),
    )
    n = s.numbers
    s.message = (
        f"{n.status}, gap {100 * float(n.gap):.1f}% (a first plan after "
        f"{float(n.first_solution_time):.2f} s), cost {float(n.cost):.4g}; relaxation: "
        f"torque error {float(n.torque_relaxation_error_max):.2f} N m, reach error "
        f"{1000 * float(n.reach_error_max):.1f} mm"
    )
    if out is not None:
        s.files.append(str(plan.save(out / "miqp" / "plan.json")))
        if figures:
            s.files += _figures(lambda: [_plot_crossing(plan, out / "miqp")])
            s.files += _figures(lambda: _plan_figures(plan, out / "miqp"))
    return s, plan


def nlp_stage(
    miqp_plan: Plan,
    refinement: Refinement,
    *,
    out: Path | None = None,
    figures: bool = False,
    say: Callable[[str], None] = lambda _line: None,
) -> tuple[Stage, Plan | None]:
    """Refine an MIQP plan on the exact model: its schedule and footholds,
    the asked foothold mode first, then the other. Returns the record and the
    refined plan (None unless it converged)."""
    s = Stage("nlp")
    t0 = time.perf_counter()
    try:
        reference, notes = nlp_ready(miqp_plan)
        plan, attempts = _refine(reference, refinement, say)
    except FootfallError as e:
        _fail(s, t0, f"the MIQP's schedule cannot be refined: {e}")
        return s, None
    s.seconds = time.perf_counter() - t0
    sv = plan.solver
    s.numbers = NlpNumbers(
        status=sv.get("status"),
        success=bool(sv.get("success")),
        iterations=sv.get("iterations"),
        solve_time=sv.get("solve_time"),
        cost=sv.get("cost"),
        max_violation=sv.get("max_violation"),
        foothold_mode=attempts[-1].foothold_mode,
        min_com_height=refinement.options.min_com_height,
        attempts=attempts,
        schedule_changes=notes,
        foothold_shift_max=foothold_shift(miqp_plan, plan),
    )
    tried = "; ".join(f"foothold mode {a.foothold_mode!r}: {a.status}" for a in attempts[:-1])
    if not plan.succeeded:
        s.status = "failed"
        s.message = (
            f"the NLP did not converge from the MIQP's guess: {sv['status']}, max "
            f"constraint violation {sv['max_violation']:.2e}"
            + (f" (also tried {tried})" if tried else "")
            + "; try more --knots, --min-swing 3 or a longer --duration"
        )
        if out is not None:
            s.files.append(str(plan.save(out / "nlp" / "failed_plan.json")))
        return s, None
    s.status = "ok"
    s.message = (
        f"{sv['status']}, {sv.get('iterations')} iterations, cost "
        f"{sv['cost']:.4g}, foothold mode {attempts[-1].foothold_mode!r}; footholds "
        f"moved up to {1000 * s.numbers.foothold_shift_max:.0f} mm from the MIQP's"
        + (f" (first tried {tried})" if tried else "")
        + (f"; {'; '.join(notes)}" if notes else "")
    )
    if out is not None:
        s.files.append(str(plan.save(out / "nlp" / "plan.json")))
        if figures:
            s.files += _figures(lambda: _plan_figures(plan, out / "nlp"))
    return s, plan


def check_stage(plan: Plan, terrain: str, *, out: Path | None = None) -> tuple[Stage, Any]:
    """The independent physics check of a plan, written next to it. Returns
    the record and the :class:`~footfall.checks.CheckReport`."""
    s = Stage("check")
    t0 = time.perf_counter()
    report = plan.check()
    s.seconds = time.perf_counter() - t0
    failed = report.failed()
    s.numbers = CheckNumbers(
        plan=plan.method,
        ok=report.ok,
        max_violation=report.max_violation,
        failed=[c.name for c in failed],
    )
    if report.ok:
        s.status = "ok"
        s.message = (
            f"{plan.method} plan passes every physics check on {terrain!r} "
            f"(worst residual {report.max_violation:.1e})"
        )
    else:
        worst = max(failed, key=lambda c: c.value / c.tol if c.tol > 0 else math.inf)
        s.status = "failed"
        s.message = (
            f"the {plan.method} plan fails {len(failed)} physics check(s) "
            f"({', '.join(c.name for c in failed)}); worst: {worst.name} {worst.detail}"
        )
    if out is not None:
        path = out / ("nlp" if plan.method == "nlp" else "miqp") / "check.json"
        write_json(path, report.to_dict())
        s.files.append(str(path))
    return s, report


def sim_stage(
    plan: Plan,
    *,
    sim_options: dict[str, Any] | None = None,
    out: Path | None = None,
    figures: bool = False,
    animation: bool = False,
) -> tuple[Stage, Any]:
    """Simulate a plan in Drake on its own terrain, after checking that the
    simulated ground is that terrain. Returns the record and the
    :class:`~footfall.sim.SimResult` (None if it could not run)."""
    s = Stage("sim")
    t0 = time.perf_counter()
    try:
        matches, ground_note = verify_ground(plan.terrain)
        if not matches:
            raise FootfallError(f"the simulated ground does not match the terrain: {ground_note}")
        from footfall.sim import run_and_save
        from footfall.sim import simulate as run_sim

        opts = dict(sim_options or {})
        if out is not None:
            sim = run_and_save(plan, out / "sim", html=animation, plots=figures, **opts)
            s.files += [str(p) for p in sim.files]
        else:
            sim = run_sim(plan, **opts)
    except FootfallError as e:
        _fail(s, t0, f"the simulation could not run: {e}")
        return s, None
    s.seconds = time.perf_counter() - t0
    ok, why = judge_simulation(sim.metrics)
    m = sim.metrics
    s.numbers = SimNumbers(
        survived=not m.fell,
        fell=bool(m.fell),
        fall_time=m.fall_time,
        fall_reason=m.fall_reason,
        finished=bool(m.finished),
        distance=m.distance,
        planned_distance=m.planned_distance,
        sim_time=m.sim_time,
        base_position_rms=m.tracking["base_position_rms"],
        ground=ground_note,
    )
    s.status = "ok" if ok else "failed"
    s.message = why
    return s, sim


# ------------------------------------------------------------------ the run
def cross_pipeline(
    terrain: str | Terrain = "gap",
    *,
    refine: bool = False,
    simulate: bool = False,
    miqp_settings: dict[str, Any] | None = None,
    miqp_solver: str = "scip",
    time_limit: float | None = None,
    node_limit: int | None = None,
    gap: float = DEFAULT_GAP,
    miqp_params: dict[str, Any] | None = None,
    foothold_mode: str | None = None,
    min_com_height: float | None = None,
    force_gating: str | None = None,
    nlp_settings: dict[str, Any] | None = None,
    nlp_guess: str | None = None,
    nlp_solver: str | None = None,
    nlp_solver_options: dict[str, Any] | None = None,
    sim_options: dict[str, Any] | None = None,
    out: str | Path | None = None,
    figures: bool = False,
    animation: bool = False,
    progress: Callable[[str], None] | None = None,
    verbose: bool = False,
) -> PipelineResult:
    """Cross `terrain`: MIQP -> NLP refine -> physics check -> Drake simulation.

    Args:
        terrain: a registered terrain name, a terrain JSON file or a Terrain.
        refine: run the NLP on the MIQP's schedule and footholds, then check
            the refined plan's physics (the check stage is the refined
            plan's: an MIQP plan is a relaxation). Off by default, as
            ``footfall cross`` without ``--refine``.
        simulate: run the final plan in Drake on the same terrain (off by
            default, as ``footfall cross`` without ``--simulate``).
        miqp_settings: :class:`footfall.miqp.CrossingTask` fields (knots,
            start, goal [m], duration [s], min_swing_knots, partitions,
            friction, flight, min_com_above_feet [m], ...); the NLP keeps
            the knots.
        miqp_solver: "scip" or "gurobi".
        time_limit: MIQP solver time limit [s] (None: DEFAULT_TIME_LIMIT, 20 s, or none when a
            node limit is given); node_limit: stop the MIQP after this many
            branch-and-bound nodes (the same plan on any machine).
        gap: MIQP relative optimality gap to stop at (0.05 = 5%).
        miqp_params: raw MIQP solver parameters.
        foothold_mode: "guess" (:data:`DEFAULT_FOOTHOLD_MODE`: the MIQP
            footholds pick the terrain segments and seed the NLP) or
            "target" (also a cost pulling the NLP's footholds to them). If
            the NLP does not converge, the other mode is tried.
        min_com_height: the NLP's lower bound on the COM height above z = 0
            [m] (:data:`REFINE_MIN_COM_HEIGHT`); the MIQP's bound above the
            stance feet is ``miqp_settings["min_com_above_feet"]``.
        force_gating: the NLP's force gating, "start" (the paper's eq. 8,
            the default) or "both" (a foot pushes only between two stance
            knots, as rigid contact allows); see :class:`footfall.nlp.NlpOptions`.
        nlp_settings: more :class:`footfall.nlp.NlpOptions` fields, e.g.
            ``{"body_clearance": 0.008, "touchdown_speed": 0.5}`` [m], [m/s].
        nlp_guess: where the NLP starts: "default" (its own guess: the body
            at constant speed, the default) or "reference" (the MIQP plan's
            trajectory, :func:`footfall.nlp.guess.guess_from_plan`).
        nlp_solver: "ipopt" (the NLP's default,
            :data:`footfall.nlp.solve.DEFAULT_SOLVER`) or "snopt";
            nlp_solver_options: passed to it (e.g. ``{"max_iter": 500}``).
            The NLP arguments apply only with ``refine``; given without it,
            they are refused.
        sim_options: keyword arguments of :func:`footfall.sim.simulate`
            (only with ``simulate``).
        out: output folder; None writes nothing.
        figures: also write PNG figures (crossing.png, the NLP plan's figures,
            sim_tracking.png).
        animation: also write sim.html (or, without simulation, animation.html
            of the final plan).
        progress: called with a line of text as each stage starts.
        verbose: print the MIQP solver's log.

    Returns a :class:`PipelineResult`; a stage that fails is recorded there
    (``result.failed_stage``), it is not raised. Bad input (an unknown terrain,
    a negative knot count, an unknown foothold mode) raises a FootfallError
    before anything is written.

    The function is long for its signature and this documentation, one
    keyword per stage setting; its body only validates them, records them and
    calls the four stage functions in order.
    """
    from footfall.miqp.solvers import resolve_limits

    ground = get_terrain(terrain)
    nlp_args = {
        "foothold_mode": foothold_mode,
        "min_com_height": min_com_height,
        "force_gating": force_gating,
        "nlp_settings": nlp_settings,
        "nlp_guess": nlp_guess,
        "nlp_solver": nlp_solver,
        "nlp_solver_options": nlp_solver_options,
    }
    _refuse_unused(refine, nlp_args, simulate, sim_options)
    settings = dict(miqp_settings or {})
    refinement = _refinement(get_robot(settings.get("robot", "planar_littledog")), **nlp_args)
    if (sim_options or {}).get("controller") == "mpc" and not (
        refine and refinement.options.integration == "trapezoidal"
    ):
        # the plan exists only after two stages: say it before they run
        raise ParameterError(
            "the mpc controller follows NLP plans with trapezoidal integration; refine the "
            "crossing with it (footfall cross --refine --integration trapezoidal)"
        )
    time_limit, node_limit = resolve_limits(time_limit, node_limit, gap, miqp_params)
    task, crossing = _crossing(ground, settings)
    solve = {
        "solver": miqp_solver,
        "time_limit": time_limit,
        "node_limit": node_limit,
        "gap": gap,
        "params": miqp_params,
    }
    record = {
        "terrain": ground.to_dict(),
        "refine": refine,
        "simulate": simulate,
        "miqp": {**settings, "knots": task.knots, "min_swing_knots": task.min_swing_knots}
        | {**solve, "params": dict(miqp_params or {})},
        "nlp": _nlp_record(refinement, nlp_settings),
        "sim": dict(sim_options or {}),
    }
    out_dir = Path(out) if out is not None else None
    if out_dir is not None:
        _remove_stale(out_dir)
    say = progress or (lambda _line: None)
    result = PipelineResult(ground.name, record, [], out=out_dir)

    size = "" if isinstance(crossing, Exception) else _size(crossing)
    say(f"miqp: choosing contacts and footholds on {ground.name!r} ({task.knots} knots{size})")
    stage, result.miqp_plan = miqp_stage(
        crossing, out=out_dir, figures=figures, verbose=verbose, **solve
    )
    result.stages.append(stage)

    result.nlp_plan = _next_stage(
        result,
        "nlp",
        ("--refine", refine),
        (result.miqp_plan, "no MIQP plan to refine"),
        lambda plan: nlp_stage(plan, refinement, out=out_dir, figures=figures, say=say),
        say,
        f"nlp: refining on the exact model (foothold mode {refinement.foothold_mode!r})",
    )
    result.check = _next_stage(
        result,
        "check",
        ("--refine", refine),
        (result.nlp_plan, "no plan to check"),
        lambda plan: check_stage(plan, ground.name, out=out_dir),
        say,
        "check: physics of the nlp plan, recomputed with Drake",
    )
    target = result.nlp_plan if refine else result.miqp_plan
    result.sim = _next_stage(
        result,
        "sim",
        ("--simulate", simulate),
        (target, "no plan to simulate"),
        lambda plan: sim_stage(
            plan, sim_options=sim_options, out=out_dir, figures=figures, animation=animation
        ),
        say,
        f"sim: running the {getattr(target, 'method', '')} plan in Drake on {ground.name!r}",
    )
    if out_dir is not None:
        if animation and result.sim is None and result.final_plan is not None:
            _final_animation(result, out_dir)
        result.save(out_dir / "pipeline.json")
    return result


def _refuse_unused(refine: bool, nlp_args: dict, simulate: bool, sim_options) -> None:
    """Arguments of a stage that was not asked for are refused, not ignored."""
    unused = [name for name, value in nlp_args.items() if value is not None and not refine]
    if sim_options and not simulate:
        unused.append("sim_options")
    if unused:
        raise ParameterError(
            f"{', '.join(unused)} given without the stage that uses them (refine=True for the "
            "NLP's, simulate=True for sim_options); drop them or ask for the stage"
        )


def _crossing(ground: Terrain, settings: dict[str, Any]):
    """The validated MIQP task and its built crossing, or the
    InfeasibleCrossingError the geometric pre-check found (the MIQP stage's
    failure, not bad input). Bad settings raise here, before anything runs."""
    from footfall import miqp
    from footfall.miqp.formulation import build

    if "min_com_height" in settings:
        raise ParameterError(
            "min_com_height is the NLP's COM height bound: give it as min_com_height=; the "
            "MIQP's bound above the stance feet is miqp_settings['min_com_above_feet']"
        )
    task = miqp.make_task(ground, **settings)
    try:
        return task, build(task)
    except miqp.InfeasibleCrossingError as e:
        return task, e


def _nlp_record(refinement: Refinement, nlp_settings) -> dict[str, Any]:
    """The NLP stage's settings as pipeline.json records them."""
    return {
        "solver": refinement.solver,
        "solver_options": dict(refinement.solver_options or {}),
        "foothold_mode": refinement.foothold_mode,
        "min_com_height": refinement.options.min_com_height,
        "force_gating": refinement.options.force_gating,
        "settings": dict(nlp_settings or {}),
        "guess": refinement.guess,
    }


def _next_stage(result, name, asked, given, run, say, line) -> Any:
    """Record stage `name` in `result`: "not asked for" when asked = (flag,
    False), "skipped" when the plan it needs is missing (given = (plan, why)),
    else say `line`, run it on the plan and keep its record. Returns what the
    stage produced (None if it did not run)."""
    flag, wanted = asked
    plan, missing = given
    if not wanted:
        result.stages.append(Stage(name, message=f"not asked for ({flag})"))
        return None
    if plan is None:
        result.stages.append(Stage(name, message=f"skipped: {missing}"))
        return None
    say(line)
    stage, product = run(plan)
    result.stages.append(stage)
    return product


def _size(crossing) -> str:
    size = crossing.size()
    return f", {size['variables']} variables, {size['unfixed_binaries']} free binaries"


def _refinement(
    robot,
    foothold_mode=None,
    min_com_height=None,
    force_gating=None,
    nlp_settings=None,
    nlp_guess=None,
    nlp_solver=None,
    nlp_solver_options=None,
) -> Refinement:
    """The NLP stage's settings for `robot` (None: the robot's own NLP
    options, then the pipeline's defaults), validated before anything runs."""
    from footfall.nlp import NlpOptions
    from footfall.nlp.options import check_min_com_height, longest_leg

    own = dict(robot.nlp_options)

    foothold_mode = DEFAULT_FOOTHOLD_MODE if foothold_mode is None else foothold_mode
    if foothold_mode not in FOOTHOLD_MODES:
        raise ParameterError(
            f"foothold mode must be one of {', '.join(FOOTHOLD_MODES)}, got {foothold_mode!r}"
        )
    if min_com_height is None:
        min_com_height = own.get("min_com_height", REFINE_MIN_COM_HEIGHT)
    check_min_com_height(min_com_height, longest_leg(robot))
    defaults = _refine_defaults()
    guess = defaults["guess"] if nlp_guess is None else nlp_guess
    if guess not in NLP_GUESSES:
        raise ParameterError(
            f"the NLP guess must be one of {', '.join(NLP_GUESSES)}, got {guess!r}"
        )
    extra = dict(nlp_settings or {})
    for key in ("min_com_height", "force_gating"):
        if key in extra:
            raise ParameterError(f"give {key} as its own argument, not in nlp_settings")
    if force_gating is not None:
        extra["force_gating"] = force_gating
    try:
        options = NlpOptions(**{**own, **extra, "min_com_height": min_com_height})
    except TypeError as e:
        raise ParameterError(f"unknown NLP setting: {e}") from None
    solver = DEFAULT_SOLVER if nlp_solver is None else nlp_solver
    return Refinement(options, foothold_mode, solver, nlp_solver_options, guess)


def _refine_defaults() -> dict[str, Any]:
    """The default of :func:`footfall.nlp.refine.refine`'s guess, read from its
    signature so that it lives in one place."""
    import inspect

    from footfall.nlp.refine import refine

    return {"guess": inspect.signature(refine).parameters["guess"].default}


def _final_animation(result: PipelineResult, out_dir: Path) -> None:
    """animation.html of the final plan, next to it, when nothing was simulated."""
    plan = result.final_plan
    refined = plan is result.nlp_plan
    folder = out_dir / ("nlp" if refined else "miqp")
    stage = result.stage("nlp" if refined else "miqp")
    stage.files += _figures(lambda: [_animation(plan, folder / "animation.html")])


def judge_simulation(metrics: SimMetrics) -> tuple[bool, str]:
    """Did the simulated robot do what the plan says? (ok, one line why).

    It must follow it (:attr:`footfall.sim.metrics.SimMetrics.followed`): not fall,
    finish the reference, and travel at least
    :data:`~footfall.sim.metrics.FOLLOWED_DISTANCE_FRACTION` of the planned distance."""
    from footfall.sim.metrics import FOLLOWED_DISTANCE_FRACTION

    m = metrics
    d, plan_d = float(m.distance), float(m.planned_distance)
    rms = 1000 * float(m.tracking["base_position_rms"])
    if m.fell:
        return False, (
            f"the robot fell at t = {float(m.fall_time):.3f} s of {m.planned_time:.3f} s: "
            f"{m.fall_reason} (travelled {d:.3f} of {plan_d:.3f} m{_landing_note(m)})"
        )
    if not m.finished:
        return False, (
            f"stayed up but did not finish the plan (travelled {d:.3f} of {plan_d:.3f} m "
            f"in {m.sim_time:.3f} of {m.planned_time:.3f} s)"
        )
    if d < FOLLOWED_DISTANCE_FRACTION * plan_d:
        return False, (
            f"stayed up but did not follow the plan: travelled {d:.3f} of {plan_d:.3f} m "
            f"(base tracking RMS {rms:.0f} mm)"
        )
    return True, (
        f"stayed up for {m.sim_time:.2f} s, travelled {d:.3f} of {plan_d:.3f} m, "
        f"base tracking RMS {rms:.1f} mm"
    )


def _landing_note(metrics: SimMetrics) -> str:
    """ ", landed k of n planned footfalls, the worst 16 mm beyond its spot"
    (empty without landing metrics): where a crossing goes wrong, that is
    usually why."""
    td = metrics.touchdowns
    if not td or not td.get("planned"):
        return ""
    note = f"; landed {td['landed']} of {td['planned']} planned footfalls"
    worst = td.get("worst_error")
    if worst is not None:
        side = "beyond" if worst["error"] >= 0 else "short of"
        note += (
            f", the worst {1000 * abs(worst['error']):.0f} mm {side} its spot "
            f"({worst['foot']} foot, {1000 * worst['delay']:+.0f} ms)"
        )
    return note


# ------------------------------------------------------------- helpers
def nlp_ready(plan: Plan) -> tuple[Plan, list[str]]:
    """A copy of an MIQP plan that the NLP can take, and what was changed.

    The NLP ends a non-periodic task at rest, so under backward Euler its last
    two knots have the same pose and must have the same contacts. The MIQP
    may land a foot on the very last knot; then that foot is put down one knot
    earlier, at its final foothold (a swing one knot shorter).
    """
    N = plan.knots
    notes: list[str] = []
    feet = []
    for f in plan.feet:
        stance = f.in_stance.copy()
        pos = f.position.copy()
        force = f.force.copy()
        if stance[N - 1] != stance[N - 2]:
            if stance[N - 1]:  # lands on the last knot: land one knot earlier
                stance[N - 2] = True
                pos[N - 2] = pos[N - 1]
                notes.append(f"{f.name} foot lands at knot {N - 2} instead of {N - 1}")
            else:  # lifts on the last knot: keep it down
                stance[N - 1] = True
                pos[N - 1] = pos[N - 2]
                notes.append(f"{f.name} foot stays down on the last knot {N - 1}")
        feet.append(FootTrajectory(f.name, f.frame, f.point, stance, pos, force))
    if not notes:
        return plan, notes
    from dataclasses import replace

    return replace(plan, feet=feet), notes


def foothold_shift(reference: Plan, refined: Plan) -> float:
    """Largest horizontal distance between a stance foothold of `refined`
    and the reference plan's foothold of the same foot at the same knot [m]
    (knots where both have the foot in stance)."""
    worst = 0.0
    for a in refined.feet:
        b = reference.foot(a.name)
        both = a.in_stance & b.in_stance
        if both.any():
            worst = max(worst, float(np.max(np.abs(a.position[both, 0] - b.position[both, 0]))))
    return worst


def simulated_ground(terrain: Terrain) -> list[tuple[float, float, float]]:
    """The ground the simulator builds for `terrain`, read back from Drake's
    SceneGraph: one (x_min, x_max, top height) [m] per collision geometry
    (a half-space reads as x from -inf to +inf)."""
    from pydrake.geometry import Box, HalfSpace

    from footfall.sim.plant import build_world

    world = build_world(get_robot("planar_littledog"), terrain)
    inspector = world.scene_graph.model_inspector()
    out = []
    for gid in world.ground_geometries:
        shape = inspector.GetShape(gid)
        X = inspector.GetPoseInFrame(gid)
        p = X.translation()
        if isinstance(shape, HalfSpace):
            normal = X.rotation().matrix()[:, 2]
            if not np.allclose(normal, [0, 0, 1]):
                raise FootfallError(f"the simulated ground half-space is tilted (normal {normal})")
            out.append((-math.inf, math.inf, float(p[2])))
        elif isinstance(shape, Box):
            if not np.allclose(X.rotation().matrix(), np.eye(3)):
                raise FootfallError("a simulated ground box is rotated")
            w, h = shape.width(), shape.height()
            out.append((float(p[0] - w / 2), float(p[0] + w / 2), float(p[2] + h / 2)))
        else:
            raise FootfallError(f"unexpected ground shape {type(shape).__name__}")
    return sorted(out)


def verify_ground(terrain: Terrain, tol: float = 1e-9) -> tuple[bool, str]:
    """Check that the simulator's ground is the plan's terrain: every contact
    segment is one box with its top at the segment's height over exactly the
    segment's x-range (so gaps are open and steps are where they should be).
    Returns (matches, one line)."""
    regions = sorted((r.x_min, r.x_max, r.height) for r in terrain.regions)
    built = simulated_ground(terrain)
    if len(built) == 1 and math.isinf(built[0][0]):
        ok = len(regions) == 1 and abs(built[0][2] - regions[0][2]) <= tol
        return ok, (
            f"one half-space at z = {built[0][2]:.3f} m for the single segment"
            if ok
            else f"a half-space at z = {built[0][2]:.3f} m for {len(regions)} segments"
        )
    if len(built) != len(regions):
        return False, f"{len(built)} ground boxes for {len(regions)} terrain segments"
    err = max(max(abs(a - b) for a, b in zip(g, r)) for g, r in zip(built, regions))
    n_gaps = sum(1 for a, b in zip(regions, regions[1:]) if b[0] > a[1] + 1e-12)
    n_steps = sum(1 for a, b in zip(regions, regions[1:]) if abs(b[2] - a[2]) > 1e-12)
    ok = err <= tol
    return ok, (
        f"{len(built)} boxes match the {len(regions)} segments ({n_gaps} gap(s), "
        f"{n_steps} height change(s)) to {err:.1e} m"
        if ok
        else f"ground boxes differ from the terrain segments by up to {err:.3g} m"
    )


def _refine(
    reference: Plan, refinement: Refinement, say: Callable[[str], None]
) -> tuple[Plan, list[NlpAttempt]]:
    """NLP attempts until one converges: the asked foothold mode, then the
    other one. Returns the converged plan (or the last failed attempt) and a
    record of each try."""
    from footfall.nlp.refine import refine as nlp_refine

    attempts: list[NlpAttempt] = []
    plan = None
    first = refinement.foothold_mode
    modes = [first] + [m for m in FOOTHOLD_MODES if m != first]
    for k, mode in enumerate(modes):
        if k > 0:
            say(f"nlp: did not converge; again with foothold mode {mode!r}")
        plan = nlp_refine(
            reference,
            foothold_mode=mode,
            solver=refinement.solver,
            solver_options=refinement.solver_options,
            options=refinement.options,
            keep_failed=True,
            guess=refinement.guess,
        )
        sv = plan.solver
        attempts.append(
            NlpAttempt(
                foothold_mode=mode,
                min_com_height=refinement.options.min_com_height,
                force_gating=refinement.options.force_gating,
                guess=refinement.guess,
                status=sv.get("status"),
                success=bool(sv.get("success")),
                iterations=sv.get("iterations"),
                solve_time=sv.get("solve_time"),
                max_violation=sv.get("max_violation"),
            )
        )
        if plan.succeeded:
            break
    assert plan is not None
    return plan, attempts


def _fail(stage: Stage, t0: float, message: str) -> None:
    stage.seconds = time.perf_counter() - t0
    stage.status = "failed"
    stage.message = " ".join(message.split())


def _remove_stale(out: Path) -> None:
    for files in STAGE_FILES.values():
        for rel in files:
            (out / rel).unlink(missing_ok=True)
    (out / "pipeline.json").unlink(missing_ok=True)


def _figures(make: Callable[[], list[Path]]) -> list[str]:
    try:
        return [str(p) for p in make()]
    except FootfallError as e:  # a figure must never sink a stage
        import sys

        print(f"figures not drawn: {e}", file=sys.stderr)
        return []


def _plot_crossing(plan: Plan, folder: Path) -> Path:
    from footfall.viz.crossing import plot_crossing

    return plot_crossing(plan, folder / "crossing.png")


def _plan_figures(plan: Plan, folder: Path) -> list[Path]:
    from footfall.viz import save_figures

    return save_figures(plan, folder)


def _animation(plan: Plan, path: Path) -> Path:
    from footfall.viz import save_animation

    return save_animation(plan, path)
