"""Model-predictive control by re-planning (``controller="mpc"``).

The joint PD of :mod:`footfall.sim.pd` follows one plan open loop: nothing
acts on the unactuated base, and an error of the body's pitch or speed at a
touchdown grows through the stance like an inverted pendulum's (lab/notebook.md,
2026-12-21). This controller closes that loop with the planner itself. At every
knot of the plan whose contacts equal the previous knot's, it solves the
fixed-mode NLP again from the measured state, over as many knots as the plan
has: one period of a periodic gait, or the rest of a task (a crossing), its
last knot repeated until the count is reached (at rest in the guess and the
tracking reference, and fixed so at the re-plan's end):

* the schedule is the plan's from that knot on; a foot planned down but still
  in the air lands a knot later, one on the ground before its planned
  touchdown stays down; a task's stance feet stay on their terrain segments;
* the first knot is the measured q and v (a stance foot's height free within
  :data:`FOOT_SLACK`, which compliant contact lets it sink);
* the last knot is the plan's at that phase (all but base x), so each re-plan
  steers back onto the plan within one period, or ends where the task does;
* the cost is the gait's, plus the squared distance of every knot to the
  plan at its time, base x included (weights :class:`MpcGains`), which the
  gait's cost alone leaves flat in the swing; IPOPT starts from the plan
  shifted to the measured x, time steps fixed to the plan's.

The joint PD (in the plant, as for ``"pd"``) then follows the new plan, with
its inverse-dynamics torques fed forward. A re-plan that does not converge
within :data:`MAX_ITERATIONS` keeps the previous one, and the plan itself is
followed again once that has run out. The simulation waits for each solve:
about 0.2 s with its functions compiled as C (:mod:`footfall.nlp.compiled`,
used when the machine has a C compiler; built once per structure, some
seconds), 0.45 s without, so a run takes 10-25 times its simulated time.

Only NLP plans with trapezoidal integration (``NlpOptions.integration``) can
be followed so: under backward Euler a plan's flight falls about 1 cm faster
than physics (g h t / 2), which no re-plan from the measured state can then
reach.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field, replace

import numpy as np

from footfall.errors import FootfallError, ParameterError
from footfall.nlp.compiled import compiler
from footfall.sim.controller import Gains
from footfall.sim.model import RobotModel, feedforward_table
from footfall.sim.reference import make_reference

MAX_ITERATIONS = 60  # IPOPT iterations a re-plan may take
FOOT_SLACK = 0.003  # [m] a measured stance foot's height may be this far off the ground
TOUCH_HEIGHT = 0.002  # [m] a foot sphere this close to the ground is on it
FEEDFORWARD_STEP = 0.005  # [s] the feed-forward torques' table step


@dataclass(frozen=True)
class MpcGains(Gains):
    """Gains of the re-planning controller (``controller="mpc"``).

    Attributes:
        kp: the joint PD's stiffness [N m/rad].
        kd: its damping [N m s/rad].
        track: weight of each re-plan's distance to the plan in time, per
            knot and coordinate [1/m^2, 1/rad^2] (velocities weighted 0.01 s^2
            of that).
        track_x: the same for the base's forward position [1/m^2], which the
            plan has at every instant: it keeps the robot from falling behind.
    """

    controller = "mpc"

    kp: float = 20.0
    kd: float = 0.5
    track: float = 100.0
    track_x: float = 3000.0

    def __post_init__(self):
        for name in ("kp", "kd", "track", "track_x"):
            self._number(name)


@dataclass
class MpcStats:
    """What the re-planner did over a run."""

    solves: int = 0
    failures: int = 0
    solve_time: float = 0.0  # [s], in all
    iterations: list = field(default_factory=list)

    def to_dict(self) -> dict:
        return {
            "solves": self.solves,
            "failures": self.failures,
            "mean_solve_time": self.solve_time / max(self.solves, 1),
            "mean_iterations": float(np.mean(self.iterations)) if self.iterations else 0.0,
        }


def require_followable(plan) -> None:
    """Refuse a plan this controller cannot follow, saying why."""
    if plan.method != "nlp":
        raise ParameterError(
            "the mpc controller re-plans NLP plans (footfall plan, or footfall cross --refine); "
            "this plan is an MIQP plan: simulate it with --controller pd"
        )
    if plan.integration != "trapezoidal":
        raise ParameterError(
            "the mpc controller follows plans with trapezoidal integration (under backward "
            "Euler a plan's flight falls faster than physics); plan with --integration "
            "trapezoidal"
        )


class Replanner:
    """The plan as NLP values, and re-plans of it from measured states.

    A re-plan always has the plan's knot count N, so that one structure
    serves every re-plan. For a periodic gait it is one period of the cycle
    started at the knot it re-plans from; for a task (a crossing) it is the
    rest of the task, then the task's last knot again until N knots are
    reached: its guess and tracking reference stand there, its last knot is
    fixed at rest, and the knots between may move a little."""

    def __init__(self, plan, gains: MpcGains):
        from footfall.nlp.guess import guess_from_plan
        from footfall.nlp.options import NlpOptions
        from footfall.nlp.refine import problem_from_plan

        require_followable(plan)
        known = NlpOptions.__dataclass_fields__
        stored = {k: v for k, v in dict(plan.gait.get("options", {})).items() if k in known}
        self.options = NlpOptions(**{**stored, "integration": plan.integration})
        nominal = problem_from_plan(plan, options=self.options)
        self.robot, self.gait, self.terrain = nominal.robot, nominal.gait, nominal.terrain
        self.values = nominal.values(guess_from_plan(nominal, plan))
        self.plan, self.gains = plan, gains
        self.periodic = bool(plan.periodic)
        self.N = self.gait.knots
        self.ix = nominal.base_x_index
        S = self.gait.schedule
        N, M = self.N, self.N - 1
        if self.periodic:
            #: knots a re-plan may start at: a task's last two knots need the same
            #: contacts, and the last two of a rolled cycle are knots k-1 and k
            self.knots = [k for k in range(M) if (S[:, k] == S[:, (k - 1) % M]).all()]
        else:  # the start is at rest, the last knots hold it: nothing to re-plan there
            self.knots = [k for k in range(1, N - 2) if (S[:, k] == S[:, k - 1]).all()]
        if not self.knots:
            raise ParameterError(
                "the mpc controller re-plans from knots whose contacts equal the previous "
                "knot's, and this plan's schedule changes contacts at every knot"
            )
        self.stats = MpcStats()
        self.compiled = compiler() is not None  # functions as C: half the solve time

    def next_knot(self, k: int) -> int | None:
        """How many knots after knot k the next re-plan is due (a periodic
        gait's knots counted around its cycle, 0..N-2), or None when a task
        has no more."""
        if not self.periodic:
            later = [j for j in self.knots if j > k]
            return later[0] - k if later else None
        M = self.N - 1
        for j in range(1, M + 1):
            if (k + j) % M in self.knots:
                return j
        raise AssertionError("unreachable: __init__ refuses a schedule without start knots")

    def _indices(self, k: int) -> tuple[list[int], list[int], np.ndarray]:
        """A re-plan from knot k: the plan's knots and intervals at its N knots
        and N-1 intervals, and how far each knot is moved forward [m] (whole
        strides of a periodic gait)."""
        N, M = self.N, self.N - 1
        if self.periodic:
            knots = [(k + n) % M for n in range(N)]
            ints = [(k + n) % M for n in range(M)]
            laps = np.array([(k + n) // M for n in range(N)]) * self.gait.stride
            return knots, ints, laps
        knots = [min(k + n, N - 1) for n in range(N)]
        ints = [min(k + n, N - 2) for n in range(M)]
        return knots, ints, np.zeros(N)

    def _window(self, k: int, dx: float) -> dict:
        """The plan's values over a re-plan from knot k, x moved by dx [m]."""
        knots, ints, shift = self._indices(k)
        v = self.values
        out = {name: v[name][knots].copy() for name in ("q", "v", "com", "comdot", "H")}
        out["r"] = v["r"][:, knots].copy()
        out.update({name: v[name][ints].copy() for name in ("h", "Hdot")})
        out["f"] = v["f"][:, ints].copy()
        if not self.periodic:  # the task's last knot repeated: a guess with no acceleration
            held = np.arange(self.N - 1) + k > self.N - 2
            last = v["f"][:, -1].copy()
            last[:, 0], last[:, 1] = 0.0, last[:, 1] / max(last[:, 1].sum(), 1e-9)
            out["f"][:, held] = last[:, None, :]
            out["Hdot"][held] = 0.0
        shift = shift + dx
        ix = self.ix
        out["q"][:, ix] += shift
        out["com"][:, 0] += shift
        out["r"][:, :, 0] += shift[None, :]
        return out

    def _task(self, k: int, touching, track: dict):
        """The GaitProblem of a re-plan from knot k: the schedule (a foot
        planned down but still in the air lands a knot later, one on the ground
        early stays down), the footholds' terrain segments, the bounds centred
        on the plan's x there."""
        from footfall.nlp.problem import GaitProblem

        knots, _, _ = self._indices(k)
        S = self.gait.schedule[:, knots].copy()
        for i, down in enumerate(touching):
            if S[i, 1] and S[i, 0] != down:  # late or early landing
                S[i, 0] = down
        # the COM's travel left (at least 1 mm: a gait must move forward)
        stride = max(float(track["com"][-1, 0] - track["com"][0, 0]), 1e-3)
        # a task's stance feet stay on the plan's terrain segments
        footholds = None if self.periodic else np.where(S, track["r"][:, :, 0], np.nan)
        task = replace(
            self.gait,
            schedule=S,
            periodic=False,
            stride=stride,
            speed=stride / float(np.sum(track["h"])),
        )
        problem = GaitProblem(
            task,
            robot=self.robot,
            options=self.options,
            terrain=self.terrain,
            footholds=footholds,
            start_x=float(track["com"][0, 0]),
        )
        return problem, S

    def replan(self, k: int, q: np.ndarray, v: np.ndarray, touching, lap_x: float):
        """A plan of N knots from the plan's knot k at the measured (q, v),
        or None if the solve fails. `touching`: per foot, on the ground now;
        `lap_x`: the plan's x at knot k now, minus its x in the first cycle
        [m] (0 for a task)."""
        N, ix = self.N, self.ix
        guess = self._window(k, q[ix] - self.values["q"][k, ix])
        track = self._window(k, lap_x)
        p, S = self._task(k, touching, track)
        V, lo, hi = p.vars, p.lbx, p.ubx
        # the start is measured, the end is the plan's: undo the task's rest-to-rest bounds
        lo[V.com[:, 0]], hi[V.com[:, 0]] = -np.inf, np.inf
        lo[V.comdot], hi[V.comdot] = -np.inf, np.inf
        lo[V.q[0]], hi[V.q[0]] = q, q
        lo[V.v[0]], hi[V.v[0]] = v, v
        # the measured COM velocity is the full model's (a task's start at rest leaves it out)
        p.bound_rows("com_velocity", [0], 0.0, 0.0)
        for i in range(p.nf):
            if S[i, 0]:
                z = p.footholds["z"][i, 0]
                lo[V.r[i, 0, 1]], hi[V.r[i, 0, 1]] = z - FOOT_SLACK, z + FOOT_SLACK
            else:  # a swing foot starts where it is, clearance or not
                lo[V.r[i, 0, 1]] = p.ground - FOOT_SLACK
        keep = [j for j in range(p.nq) if j != ix]
        lo[V.q[N - 1, keep]] = hi[V.q[N - 1, keep]] = track["q"][-1, keep]
        lo[V.v[N - 1]] = hi[V.v[N - 1]] = track["v"][-1]
        # rows that the fixed first and last knots decide are not asked again
        # (a repeated equality stalls IPOPT)
        lo[V.r[:, N - 1, 1]], hi[V.r[:, N - 1, 1]] = -np.inf, np.inf
        for segment in ("corners", "legs_apart", "above_ground", "foot_velocity"):
            p.free_rows(segment, (0, N - 1))
        if not self.periodic and k < N - 2:
            # the task's last landing, followed by its rest: the rest keeps that
            # foot still already (GaitProblem frees the same row of a task)
            p.free_rows("foot_velocity", [N - 2 - k])
        elif self.periodic:  # the end is moving: a landing at knot N-2 arrives at rest
            p.bound_landings([N - 2])
        lo[V.h] = hi[V.h] = guess["h"]  # re-plans change the motion, not the timing
        p.free_rows("duration")
        w = np.full(p.nq, self.gains.track)
        w[ix] = self.gains.track_x
        p.set_tracking(track["q"], track["v"], w)
        x0 = np.clip(p.variable_vector(guess), lo, hi)
        t0 = time.perf_counter()
        options = {"max_iter": MAX_ITERATIONS}
        try:
            res = p.solve(guess=x0, solver_options=options, compiled=self.compiled)
        except FootfallError:  # the C build failed: the same solve, uncompiled
            self.compiled = False
            res = p.solve(guess=x0, solver_options=options)
        st = self.stats
        st.solves += 1
        st.solve_time += time.perf_counter() - t0
        st.iterations.append(res.report.iterations)
        if not res.success:
            st.failures += 1
            return None
        return res.to_plan()


class Following:
    """The plan the PD follows now: its reference from time t0 [s] on, and
    its feed-forward torques."""

    def __init__(self, model: RobotModel):
        self.model = model

    def set(self, plan, t0: float, strides: int = 1) -> None:
        self.ref = make_reference(plan, strides)
        self.times, self.u_ff, _ = feedforward_table(self.model, self.ref, FEEDFORWARD_STEP)
        self.t0 = t0

    def end(self) -> float:
        """When the plan followed ends [s]."""
        return self.t0 + float(self.ref.t[-1])

    def at(self, t: float) -> tuple[np.ndarray, np.ndarray]:
        """(feed-forward u [N m], desired joint state [q, v]) at time t [s]."""
        tr = min(max(t - self.t0, self.ref.t[0]), self.ref.t[-1])
        q, v, _ = self.ref.state(tr)
        m = self.model
        u = np.array([np.interp(tr, self.times, self.u_ff[:, j]) for j in range(m.nu)])
        return u, np.concatenate([q[m.actuator_q], v[m.actuator_v]])


def add_mpc_source(builder, plant, instance, following: Following):
    """Wire the plant's actuation and PD set-points to what `following` holds."""
    from pydrake.systems.framework import BasicVector, LeafSystem

    nu = following.model.nu

    class Source(LeafSystem):
        def __init__(self):
            super().__init__()
            self.DeclareVectorOutputPort("u", nu, self._u)
            self.DeclareVectorOutputPort("desired_state", 2 * nu, self._x)

        def _u(self, context, out: BasicVector):
            out.SetFromVector(following.at(context.get_time())[0])

        def _x(self, context, out: BasicVector):
            out.SetFromVector(following.at(context.get_time())[1])

    src = builder.AddSystem(Source())
    builder.Connect(src.get_output_port(0), plant.get_actuation_input_port(instance))
    builder.Connect(src.get_output_port(1), plant.get_desired_state_input_port(instance))


class Stepper:
    """Runs the simulator from re-plan to re-plan (``Built.stepper``)."""

    def __init__(
        self,
        replanner: Replanner,
        following: Following,
        model: RobotModel,
        terrain,
        strides: int,
        delay: float = 0.0,
        noise=None,
    ):
        self.replanner, self.following = replanner, following
        self.model, self.terrain = model, terrain
        self.strides = strides  # of the plan, when it is followed again after failed re-plans
        self.delay = delay  # [s] a re-plan reaches the actuators this long after its measurement
        #: (rng, position sigmas, velocity sigmas) of the measurement noise, or None
        self.noise = None
        if noise is not None:
            sq, sv = noise.sigmas(model.robot)
            self.noise = (np.random.default_rng(noise.seed), sq, sv)

    def advance(self, simulator, plant, instance, t_end: float, stopped) -> None:
        """Advance to t_end [s], re-planning at each start knot on the way;
        `stopped()` says the run has ended (a fall). Re-plans keep the plan's
        time steps, so its knot times say when the next one is due."""
        rp = self.replanner
        M, T = rp.N - 1, rp.plan.duration
        h = np.diff(np.asarray(rp.plan.t, dtype=float))
        context = simulator.get_mutable_context()
        pctx = plant.GetMyMutableContextFromRoot(context)
        k, t_knot = 0, 0.0
        while context.get_time() < t_end - 1e-9 and not stopped():
            j = rp.next_knot(k)
            if j is None:  # a task's last re-plan runs to its end
                simulator.AdvanceTo(t_end)
                return
            t_knot += float(sum(h[(k + n) % M] for n in range(j)))
            simulator.AdvanceTo(min(t_knot, t_end))
            if stopped() or context.get_time() >= t_end - 1e-9:
                return
            q = plant.GetPositions(pctx, instance)
            v = plant.GetVelocities(pctx, instance)
            if self.noise is not None:
                rng, sq, sv = self.noise
                q, v = q + rng.normal(0.0, sq), v + rng.normal(0.0, sv)
            feet = self.model.update(q, v)["p"]
            touching = [p[2] - self.terrain.height(p[0]) < TOUCH_HEIGHT for p in feet]
            k = (k + j) % M
            laps = round((t_knot - float(rp.plan.t[k])) / T)
            new = rp.replan(k, q, v, touching, laps * rp.gait.stride)
            if self.delay > 0:  # the old commands run on until the new ones arrive
                simulator.AdvanceTo(min(t_knot + self.delay, t_end))
                if stopped():
                    return
            if new is not None:
                self.following.set(new, t_knot)
            elif self.following.end() < t_knot + float(h[k]) + 1e-9:
                # the last re-plan ends before the next is due: back to the plan itself
                self.following.set(rp.plan, 0.0, strides=self.strides)
            # else the plan followed goes on; the next re-plan is due at its next start knot
