"""From terrain to a physically checked crossing: MIQP -> NLP -> check -> simulation.

The two planners joined the way their authors meant them to be: the
mixed-integer planner (:mod:`footfall.miqp`) chooses when each foot is down
and where, with relaxed dynamics; the NLP (:func:`footfall.nlp.refine`) keeps
that schedule and those footholds and makes the motion exact on the multibody
model; the independent checker (:mod:`footfall.checks`) recomputes the
physics from the saved plan; Drake's simulation (:mod:`footfall.sim`) runs it
on the same terrain (one box per contact segment, nothing where the gaps are).

Each stage leaves one :class:`Stage` record: ``ok``, ``failed`` (with the
reason in words) or ``skipped`` (an earlier stage failed, or it was not
asked for). The outputs of the stages that succeeded are written even when a
later one fails; nothing is half-written (every file goes through
:func:`footfall.plan.write_atomic`)::

    OUT/miqp/plan.json       the MIQP plan (method "miqp")
    OUT/nlp/plan.json        the refined plan (method "nlp")
    OUT/nlp/failed_plan.json the NLP's last iterate when it did not converge
    OUT/nlp/check.json       the physics check of the refined plan
    OUT/sim/sim.json         the simulation (plus sim_tracking.png, sim.html)
    OUT/pipeline.json        the stage records and the settings

    >>> from footfall.pipeline import cross_pipeline
    >>> result = cross_pipeline("gap", out="runs/gap")          # doctest: +SKIP
    >>> print(result.table())                                   # doctest: +SKIP
    >>> result.ok, result.failed_stage                          # doctest: +SKIP
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from footfall.errors import FootfallError, ParameterError, SolveFailedError
from footfall.nlp.problem import FOOTHOLD_MODES
from footfall.nlp.refine import GUESSES
from footfall.plan import FootTrajectory, Plan, _jsonable, write_json
from footfall.terrain import Terrain, get_terrain

STAGES = ("miqp", "nlp", "check", "sim")

# Pipeline defaults, measured (see the README and the report of `footfall compare`):
# at 12-16 knots the MIQP swings a foot for a single knot of 0.1-0.15 s, which
# the exact model cannot follow (SNOPT info 13); 20 knots with swings of at
# least 2 knots refine on every registered terrain we tried.
DEFAULT_KNOTS = 20
DEFAULT_MIN_SWING_KNOTS = 2
DEFAULT_TIME_LIMIT = 60.0  # [s] the MIQP rarely proves a 5% gap at N = 20 in less
DEFAULT_GAP = 0.05
# Both modes measured on 10 MIQP plans of gap and stepping_stones (root node,
# 30 s and 60 s solves; benchmarks/bench_pipeline.py): each converged on 9 of
# 10 (the same 9). "guess": median 2.4 s, worst 3.7 s, footholds moved
# 35-72 mm from the MIQP's; "target": median 2.0 s, worst 8.4 s, moved 17-54
# mm. No mode simulated better (every plan fell). "guess" is the default for
# its bounded time; the other mode is tried when the first does not converge.
DEFAULT_FOOTHOLD_MODE = "guess"
# Where the NLP starts (footfall.nlp.refine). Measured on one MIQP plan each of
# gap, stepping_stones, gaps, step_up and step_down (N = 20, min_com_height
# 0.06, force gating "start"): both converge on all 5 and pass the check;
# "reference" (the MIQP's own trajectory) took 45-76 SNOPT iterations, 0.8-1.6
# s, "default" 62-288 iterations, 0.9-6.3 s; cost lower on 3 of 5 from
# "reference". Neither simulated (every plan fell at 0.19-0.75 s).
NLP_GUESSES = GUESSES
# The MIQP has no COM-height bound; its convex hull of each leg's reach lets
# the body sit lower than the NLP's default 0.07 m, with the feet up to ~0.33
# m apart. Refining at 0.07 m failed on 3 of 8 MIQP plans of gap and
# stepping_stones (SNOPT info 13 after 4-34 s); at 0.06 m 14 of 15 converged,
# in 1-8 s. Hips stay >= ~0.077 m, and the body box clears the ground.
PIPELINE_MIN_COM_HEIGHT = 0.06  # [m]
# The simulation stage passes when the robot stays up, finishes the reference
# and travels at least this share of the planned distance.
MIN_DISTANCE_FRACTION = 0.8

# The files each stage writes, relative to OUT (removed at the start of a run
# so that a folder never mixes the outputs of two runs).
STAGE_FILES = {
    "miqp": ["miqp/plan.json", "miqp/crossing.png", "miqp/animation.html"],
    "nlp": [
        "nlp/plan.json",
        "nlp/failed_plan.json",
        "nlp/modes.png",
        "nlp/joints.png",
        "nlp/body.png",
        "nlp/forces.png",
        "nlp/feet.png",
        "nlp/animation.html",
    ],
    "check": ["nlp/check.json", "miqp/check.json"],
    "sim": ["sim/sim.json", "sim/sim_tracking.png", "sim/sim.html"],
}


@dataclass
class Stage:
    """What one stage did.

    Attributes:
        name: "miqp", "nlp", "check" or "sim".
        status: "ok", "failed" or "skipped".
        seconds: wall time of the stage [s].
        message: one line: the outcome, or why it failed / was skipped.
        files: paths the stage wrote.
        numbers: the stage's key numbers (solver status, gap, cost, fall time, ...).
    """

    name: str
    status: str = "skipped"
    seconds: float = 0.0
    message: str = ""
    files: list[str] = field(default_factory=list)
    numbers: dict[str, Any] = field(default_factory=dict)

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
            "numbers": _jsonable(self.numbers),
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


# ------------------------------------------------------------------ the run
def cross_pipeline(
    terrain: str | Terrain = "gap",
    *,
    refine: bool = True,
    simulate: bool = True,
    knots: int = DEFAULT_KNOTS,
    min_swing_knots: int = DEFAULT_MIN_SWING_KNOTS,
    time_limit: float = DEFAULT_TIME_LIMIT,
    gap: float = DEFAULT_GAP,
    foothold_mode: str = DEFAULT_FOOTHOLD_MODE,
    min_com_height: float = PIPELINE_MIN_COM_HEIGHT,
    force_gating: str = "start",
    nlp_settings: dict[str, Any] | None = None,
    nlp_guess: str = "default",
    miqp_settings: dict[str, Any] | None = None,
    miqp_solver: str = "scip",
    miqp_options: dict[str, Any] | None = None,
    nlp_solver: str = "snopt",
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
        refine: run the NLP on the MIQP's schedule and footholds.
        simulate: run the final plan in Drake on the same terrain.
        knots: MIQP knots N (the NLP keeps them).
        min_swing_knots: the MIQP keeps a lifted foot off for at least this
            many knots (1-knot swings cannot be followed by the exact model).
        time_limit: MIQP solver time limit [s].
        gap: MIQP relative optimality gap to stop at (0.05 = 5%).
        foothold_mode: "guess" (the MIQP footholds pick the terrain segments
            and seed the NLP) or "target" (also a cost pulling the NLP's
            footholds to them). If the NLP does not converge, the other mode
            is tried.
        min_com_height: the NLP's lower bound on the COM height [m]
            (:data:`PIPELINE_MIN_COM_HEIGHT`; the NLP's own default is 0.07).
        force_gating: the NLP's force gating, "start" (the paper's eq. 8) or
            "both" (a foot pushes only between two stance knots, as rigid
            contact allows); see :class:`footfall.nlp.NlpOptions`.
        nlp_settings: more :class:`footfall.nlp.NlpOptions` fields, e.g.
            ``{"body_clearance": 0.008, "touchdown_speed": 0.5}`` [m], [m/s].
        nlp_guess: where the NLP starts: "default" (its own guess: the body
            at constant speed) or "reference" (the MIQP plan's trajectory,
            :func:`footfall.nlp.guess.guess_from_plan`).
        miqp_settings: more :class:`footfall.miqp.CrossingTask` fields (start,
            goal [m], duration [s], partitions, friction, flight, ...).
        miqp_solver: "scip" or "gurobi"; nlp_solver: "snopt" or "ipopt";
            nlp_solver_options: passed to the NLP solver (e.g.
            ``{"Major iterations limit": 500}``).
        miqp_options: more keyword arguments of the MIQP solve
            (:func:`footfall.miqp.solve_crossing`), e.g. ``{"node_limit": 300}``
            (a node limit makes the result independent of the machine's speed).
        sim_options: keyword arguments of :func:`footfall.sim.simulate`.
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
    """
    if foothold_mode not in FOOTHOLD_MODES:
        raise ParameterError(
            f"foothold mode must be one of {', '.join(FOOTHOLD_MODES)}, got {foothold_mode!r}"
        )
    if not (math.isfinite(time_limit) and time_limit > 0):
        raise ParameterError(f"the MIQP time limit must be positive [s], got {time_limit}")
    if not 0 <= gap < 1:
        raise ParameterError(f"the MIQP gap must be in [0, 1) (0.05 = 5%), got {gap}")
    if not (math.isfinite(min_com_height) and 0 < min_com_height < 0.1):
        raise ParameterError(
            f"the minimum COM height must be in (0, 0.1) m for 0.1 m legs, got {min_com_height}"
        )
    from footfall.nlp import NlpOptions

    if nlp_guess not in NLP_GUESSES:
        raise ParameterError(
            f"the NLP guess must be one of {', '.join(NLP_GUESSES)}, got {nlp_guess!r}"
        )
    extra_nlp = dict(nlp_settings or {})
    for key in ("min_com_height", "force_gating"):
        if key in extra_nlp:
            raise ParameterError(f"give {key} as its own argument, not in nlp_settings")
    try:
        nlp_options = NlpOptions(
            min_com_height=min_com_height, force_gating=force_gating, **extra_nlp
        )
    except TypeError as e:
        raise ParameterError(f"unknown NLP setting: {e}") from None
    ground = get_terrain(terrain)
    say = progress or (lambda _line: None)
    settings = dict(miqp_settings or {})
    settings.setdefault("knots", knots)
    settings.setdefault("min_swing_knots", min_swing_knots)
    record = {
        "terrain": ground.to_dict(),
        "refine": refine,
        "simulate": simulate,
        "miqp": {
            **settings,
            "solver": miqp_solver,
            "time_limit": time_limit,
            "gap": gap,
            "options": dict(miqp_options or {}),
        },
        "nlp": {
            "solver": nlp_solver,
            "solver_options": dict(nlp_solver_options or {}),
            "foothold_mode": foothold_mode,
            "min_com_height": min_com_height,
            "force_gating": force_gating,
            "settings": extra_nlp,
            "guess": nlp_guess,
        },
        "sim": dict(sim_options or {}),
    }
    from footfall import miqp

    # Bad settings are the caller's error: they raise here, before anything
    # runs. A request the geometric pre-check proves infeasible is not bad
    # input but the MIQP stage's failure.
    infeasible: FootfallError | None = None
    try:
        crossing = miqp.build_crossing(ground, **settings)
    except miqp.InfeasibleCrossingError as e:
        crossing, infeasible = None, e

    out_dir = Path(out) if out is not None else None
    if out_dir is not None:
        _remove_stale(out_dir)
    stages = [Stage(name) for name in STAGES]
    result = PipelineResult(ground.name, record, stages, out=out_dir)
    st = {s.name: s for s in stages}
    if not refine:
        st["nlp"].message = "not asked for (--refine)"
    if not simulate:
        st["sim"].message = "not asked for (--simulate)"

    # ----------------------------------------------------------------- MIQP
    s = st["miqp"]
    say(f"miqp: choosing contacts and footholds on {ground.name!r} ({settings['knots']} knots)")
    t0 = time.perf_counter()
    try:
        if infeasible is not None:
            raise infeasible
        plan = miqp.solve_crossing(
            crossing,
            solver=miqp_solver,
            time_limit=time_limit,
            gap=gap,
            verbose=verbose,
            **dict(miqp_options or {}),
        )
    except miqp.InfeasibleCrossingError as e:
        _fail(s, t0, f"infeasible MIQP: {e}")
    except SolveFailedError as e:
        _fail(s, t0, f"the MIQP found no crossing: {e}")
    else:
        s.seconds = time.perf_counter() - t0
        sv, ex = plan.solver, plan.extra
        s.status = "ok"
        s.numbers = {
            "status": sv.get("status"),
            "gap": sv.get("gap"),
            "solve_time": sv.get("solve_time"),
            "cost": sv.get("cost"),
            "nodes": sv.get("nodes"),
            "torque_relaxation_error_max": ex.get("torque_relaxation_error_max"),
            "reach_error_max": ex.get("reach_error_max"),
            "schedule": plan.gait.get("schedule"),
        }
        s.message = (
            f"{sv.get('status')}, gap {100 * float(sv.get('gap', math.nan)):.1f}%, "
            f"cost {float(sv.get('cost', math.nan)):.4g}; relaxation: torque error "
            f"{float(ex.get('torque_relaxation_error_max', math.nan)):.2f} N m, reach error "
            f"{1000 * float(ex.get('reach_error_max', math.nan)):.1f} mm"
        )
        result.miqp_plan = plan
        if out_dir is not None:
            s.files.append(str(plan.save(out_dir / "miqp" / "plan.json")))
            if figures:
                s.files += _figures(lambda: [_plot_crossing(plan, out_dir / "miqp")])

    # ------------------------------------------------------------------ NLP
    s = st["nlp"]
    if refine and result.miqp_plan is not None:
        say(f"nlp: refining on the exact model (foothold mode {foothold_mode!r})")
        t0 = time.perf_counter()
        try:
            reference, notes = nlp_ready(result.miqp_plan)
            plan, attempts = _refine(
                reference,
                foothold_mode,
                nlp_options,
                nlp_solver,
                nlp_solver_options,
                say,
                guess=nlp_guess,
            )
        except FootfallError as e:
            _fail(s, t0, f"the MIQP's schedule cannot be refined: {e}")
        else:
            s.seconds = time.perf_counter() - t0
            sv = plan.solver
            s.numbers = {
                "status": sv.get("status"),
                "success": bool(sv.get("success")),
                "iterations": sv.get("iterations"),
                "solve_time": sv.get("solve_time"),
                "cost": sv.get("cost"),
                "max_violation": sv.get("max_violation"),
                "foothold_mode": attempts[-1]["foothold_mode"],
                "min_com_height": min_com_height,
                "attempts": attempts,
                "schedule_changes": notes,
                "foothold_shift_max": foothold_shift(result.miqp_plan, plan),
            }
            tried = "; ".join(
                f"foothold mode {a['foothold_mode']!r}: {a['status']}" for a in attempts[:-1]
            )
            if plan.succeeded:
                s.status = "ok"
                s.message = (
                    f"{sv['status']}, {sv.get('iterations')} iterations, cost "
                    f"{sv['cost']:.4g}, foothold mode {attempts[-1]['foothold_mode']!r}; footholds "
                    f"moved up to {1000 * s.numbers['foothold_shift_max']:.0f} mm from the "
                    "MIQP's"
                    + (f" (first tried {tried})" if tried else "")
                    + (f"; {'; '.join(notes)}" if notes else "")
                )
                result.nlp_plan = plan
                if out_dir is not None:
                    s.files.append(str(plan.save(out_dir / "nlp" / "plan.json")))
                    if figures:
                        s.files += _figures(lambda: _plan_figures(plan, out_dir / "nlp"))
            else:
                s.status = "failed"
                s.message = (
                    f"the NLP did not converge from the MIQP's guess: {sv['status']}, max "
                    f"constraint violation {sv['max_violation']:.2e}"
                    + (f" (also tried {tried})" if tried else "")
                    + "; try more --knots, --min-swing 3 or a longer --duration"
                )
                if out_dir is not None:
                    s.files.append(str(plan.save(out_dir / "nlp" / "failed_plan.json")))
    elif refine:
        s.message = "skipped: no MIQP plan to refine"

    # ---------------------------------------------------------------- check
    s = st["check"]
    target = result.nlp_plan if refine else result.miqp_plan
    if target is not None:
        say(f"check: physics of the {target.method} plan, recomputed with Drake")
        t0 = time.perf_counter()
        report = target.check()
        s.seconds = time.perf_counter() - t0
        result.check = report
        failed = report.failed()
        s.numbers = {
            "plan": target.method,
            "ok": report.ok,
            "max_violation": report.max_violation,
            "failed": [c.name for c in failed],
        }
        if report.ok:
            s.status = "ok"
            s.message = (
                f"{target.method} plan passes every physics check on {ground.name!r} "
                f"(worst residual {report.max_violation:.1e})"
            )
        else:
            worst = max(failed, key=lambda c: c.value / c.tol if c.tol > 0 else math.inf)
            s.status = "failed"
            s.message = (
                f"the {target.method} plan fails {len(failed)} physics check(s) "
                f"({', '.join(c.name for c in failed)}); worst: {worst.name} {worst.detail}"
            )
        if out_dir is not None:
            path = out_dir / ("nlp" if target is result.nlp_plan else "miqp") / "check.json"
            write_json(path, report.to_dict())
            s.files.append(str(path))
    else:
        s.message = "skipped: no plan to check"

    # ------------------------------------------------------------------ sim
    s = st["sim"]
    final = result.nlp_plan if refine else result.miqp_plan
    if simulate and final is not None:
        say(f"sim: running the {final.method} plan in Drake on {ground.name!r}")
        t0 = time.perf_counter()
        try:
            matches, ground_note = verify_ground(final.terrain)
            if not matches:
                raise FootfallError(
                    f"the simulated ground does not match the terrain: {ground_note}"
                )
            from footfall.sim import run_and_save
            from footfall.sim import simulate as run_sim

            opts = dict(sim_options or {})
            if out_dir is not None:
                sim = run_and_save(final, out_dir / "sim", html=animation, plots=figures, **opts)
                s.files += [str(p) for p in sim.files]
            else:
                sim = run_sim(final, **opts)
        except FootfallError as e:
            _fail(s, t0, f"the simulation could not run: {e}")
        else:
            s.seconds = time.perf_counter() - t0
            result.sim = sim
            ok, why = judge_simulation(sim.metrics)
            m = sim.metrics
            s.numbers = {
                "survived": not m["fell"],
                "fell": bool(m["fell"]),
                "fall_time": m["fall_time"],
                "fall_reason": m["fall_reason"],
                "finished": bool(m["finished"]),
                "distance": m["distance"],
                "planned_distance": m["planned_distance"],
                "sim_time": m["sim_time"],
                "base_position_rms": m["tracking"]["base_position_rms"],
                "ground": ground_note,
            }
            s.status = "ok" if ok else "failed"
            s.message = why
    elif simulate:
        s.message = "skipped: no plan to simulate"

    if out_dir is not None and animation and result.sim is None and result.final_plan is not None:
        plan = result.final_plan
        folder = out_dir / ("nlp" if plan is result.nlp_plan else "miqp")
        stage = st["nlp"] if plan is result.nlp_plan else st["miqp"]
        stage.files += _figures(lambda: [_animation(plan, folder / "animation.html")])
    if out_dir is not None:
        result.save(out_dir / "pipeline.json")
    return result


def judge_simulation(metrics: dict[str, Any]) -> tuple[bool, str]:
    """Did the simulated robot do what the plan says? (ok, one line why).

    It must not fall, must finish the reference, and must travel at least
    :data:`MIN_DISTANCE_FRACTION` of the planned distance."""
    m = metrics
    d, plan_d = float(m["distance"]), float(m["planned_distance"])
    rms = 1000 * float(m["tracking"]["base_position_rms"])
    if m["fell"]:
        return False, (
            f"the robot fell at t = {float(m['fall_time']):.3f} s of {m['planned_time']:.3f} s: "
            f"{m['fall_reason']} (travelled {d:.3f} of {plan_d:.3f} m{_landing_note(m)})"
        )
    if not m["finished"]:
        return False, (
            f"stayed up but did not finish the plan ({m['phase_lag']:.2f} s behind at the time "
            f"limit; travelled {d:.3f} of {plan_d:.3f} m)"
        )
    if d < MIN_DISTANCE_FRACTION * plan_d:
        return False, (
            f"stayed up but did not follow the plan: travelled {d:.3f} of {plan_d:.3f} m "
            f"(base tracking RMS {rms:.0f} mm)"
        )
    return True, (
        f"stayed up for {m['sim_time']:.2f} s, travelled {d:.3f} of {plan_d:.3f} m, "
        f"base tracking RMS {rms:.1f} mm"
    )


def _landing_note(metrics: dict[str, Any]) -> str:
    """ ", landed k of n planned footfalls, the worst 16 mm beyond its spot"
    (empty without landing metrics): where a crossing goes wrong, that is
    usually why."""
    td = metrics.get("touchdowns")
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


def simulated_ground(terrain: dict[str, Any]) -> list[tuple[float, float, float]]:
    """The ground the simulator builds for `terrain`, read back from Drake's
    SceneGraph: one (x_min, x_max, top height) [m] per collision geometry
    (a half-space reads as x from -inf to +inf)."""
    from pydrake.geometry import Box, HalfSpace

    from footfall.robot import get_robot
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


def verify_ground(terrain: dict[str, Any], tol: float = 1e-9) -> tuple[bool, str]:
    """Check that the simulator's ground is the plan's terrain: every contact
    segment is one box with its top at the segment's height over exactly the
    segment's x-range (so gaps are open and steps are where they should be).
    Returns (matches, one line)."""
    regions = sorted(
        (float(r["x_min"]), float(r["x_max"]), float(r["height"])) for r in terrain["regions"]
    )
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
    reference: Plan,
    foothold_mode: str,
    options: Any,
    solver: str,
    solver_options: dict[str, Any] | None,
    say: Callable[[str], None],
    guess: str = "default",
) -> tuple[Plan, list[dict[str, Any]]]:
    """NLP attempts until one converges: the asked foothold mode, then the
    other one. Returns the converged plan (or the last failed attempt) and a
    record of each try."""
    from footfall.nlp.refine import refine as nlp_refine

    attempts: list[dict[str, Any]] = []
    plan = None
    modes = [foothold_mode] + [m for m in FOOTHOLD_MODES if m != foothold_mode]
    for k, mode in enumerate(modes):
        if k > 0:
            say(f"nlp: did not converge; again with foothold mode {mode!r}")
        plan = nlp_refine(
            reference,
            foothold_mode=mode,
            solver=solver,
            solver_options=solver_options,
            options=options,
            keep_failed=True,
            guess=guess,
        )
        sv = plan.solver
        attempts.append(
            {
                "foothold_mode": mode,
                "min_com_height": options.min_com_height,
                "force_gating": options.force_gating,
                "guess": guess,
                "status": sv.get("status"),
                "success": bool(sv.get("success")),
                "iterations": sv.get("iterations"),
                "solve_time": sv.get("solve_time"),
                "max_violation": sv.get("max_violation"),
            }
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
    from footfall.miqp.figures import plot_crossing

    return plot_crossing(plan, folder / "crossing.png")


def _plan_figures(plan: Plan, folder: Path) -> list[Path]:
    from footfall.viz import save_figures

    return save_figures(plan, folder)


def _animation(plan: Plan, path: Path) -> Path:
    from footfall.viz import save_animation

    return save_animation(plan, path)
