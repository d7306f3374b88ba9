"""Probe: re-plan the amble from the measured state inside a running controller.

An experiment, not a feature; lab/notebook.md has what it measured (session 8).
The question was whether re-planning (model-predictive control at the knot
rate) cures the amble's landing errors, which no tracking setting did.

At each nominal knot whose contacts match the measured ones (a foot counts as
down within the LQR's default touch height, 2 mm), the controller re-solves
the NLP over one period (N knots):

* the schedule is the amble's, rolled to start at that knot;
* the start is pulled to the measured state by a stiff quadratic cost. It is
  not fixed, because the planner's foot point and the simulated sphere
  disagree on a tilted leg (3.5 mm of body height at the first re-plan), so
  the measured state breaks the stance constraints;
* the end state is the nominal orbit one period on, and the footholds of
  every later landing are fixed to the nominal ones (within 0.5 mm);
* the cost is the distance to the nominal trajectory (positions, velocities,
  forces, time steps), so a re-plan is the smallest correction. With the
  gait's own cost, SNOPT moves to another local optimum;
* a foot that has just lifted may be below the swing clearance for 2 knots.

The LQR is then rebuilt on the new plan and swapped in while the simulation
runs. The last torque is kept, and the reference time restarts at the knot's
nominal time. ``--nominal`` re-plans from the nominal state instead of the
measured one: it must reproduce the run without re-planning. It does to
0.4 mm over the first stride; later strides drift apart, as small
differences grow in these walks.

    python lab/replan_probe.py --terrain flat --strides 4
    python lab/replan_probe.py --terrain flat --strides 4 --no-replan
"""

from __future__ import annotations

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "src"))  # footfall from this checkout

import argparse
import time
from dataclasses import replace

import numpy as np
from stones_probe import amble_problem  # this folder's sibling probe

import footfall.sim.lqr as lqr
import footfall.sim.run as sim_run
from footfall.nlp.problem import GaitProblem
from footfall.nlp.solve import SolveResult
from footfall.sim import simulate
from footfall.sim.controller import ControllerStats, controller_system
from footfall.sim.lqr import LqrGains
from footfall.sim.reference import make_reference
from footfall.terrain import get_terrain

START_WEIGHTS = (1e7, 1e4)  # pull of the re-plan's start to the measured q, v
TRACK_WEIGHTS = {"q": 1e3, "v": 10.0, "f": 1.0, "h": 1e4}  # pull to the nominal
RELAXED_KNOTS = 2  # knots on which a swing foot may be below the clearance
TOUCH = LqrGains().touch_height  # [m] a foot this close to the ground counts as down


class Nominal:
    """The periodic amble and its values, rolled to any knot of any stride."""

    def __init__(self, start_x: float, knots: int = 21, max_step: float | None = None):
        self.problem = amble_problem(knots, max_step, start_x)
        result = self.problem.solve()
        if not result.success:
            raise SystemExit(f"the nominal amble did not solve: {result.report['status']}")
        self.result = result
        self.values = self.problem.values(result.x)
        self.N = self.problem.N
        self.M = self.N - 1
        self.stride = self.problem.gait.stride
        self.T = self.problem.T
        self.t = np.concatenate([[0.0], np.cumsum(self.values["h"])])
        self.ix = self.problem.kin.base_x_index

    def time_of(self, knot: int) -> float:
        s, k = divmod(knot, self.M)
        return s * self.T + self.t[k]

    def knots(self, k: int) -> list[int]:
        """The nominal knots k, k+1, ..., k+M, wrapped into one period."""
        return [(k + j) % self.M for j in range(self.N)]

    def rolled(self, k: int, s: int) -> dict[str, np.ndarray]:
        """Values over knots k..k+M of stride s, x shifted to that stride."""
        knots = self.knots(k)
        intervals = knots[:-1]
        shift = np.array([self.stride * (s + (k + j) // self.M) for j in range(self.N)])
        out = {}
        for name, arr in self.values.items():
            if name in ("q", "v", "com", "comdot", "H"):
                a = arr[knots].copy()
                if name == "q":
                    a[:, self.ix] += shift
                elif name == "com":
                    a[:, 0] += shift
            elif name == "r":
                a = arr[:, knots].copy()
                a[:, :, 0] += shift
            elif name == "f":
                a = arr[:, intervals].copy()
            else:  # h, Hdot
                a = arr[intervals].copy()
            out[name] = a
        return out

    def replan(self, k: int, s: int, q: np.ndarray, v: np.ndarray) -> SolveResult:
        """The re-planning NLP from state (q, v) at knot k of stride s."""
        nom, N, M = self.problem, self.N, self.M
        gait = nom.gait.with_(schedule=nom.stance[:, self.knots(k)])
        ref = self.rolled(k, s)
        p = GaitProblem(gait, options=nom.options, start_x=float(ref["com"][0, 0]))
        prog, V, st = p.prog, p.vars, p.stance
        # free start and end (com x, its vertical speed at the start), own cost
        for b in p.bindings["periodicity"] + p.bindings["task"][:3]:
            prog.RemoveConstraint(b)
        for b in p.bindings["cost"]:
            prog.RemoveCost(b)
        nq = len(q)
        prog.AddBoundingBoxConstraint(q - 0.02, q + 0.02, V.q[0])
        prog.AddQuadraticErrorCost(START_WEIGHTS[0] * np.eye(nq), q, V.q[0])
        prog.AddQuadraticErrorCost(START_WEIGHTS[1] * np.eye(nq), v, V.v[0])
        prog.AddBoundingBoxConstraint(ref["q"][-1], ref["q"][-1], V.q[N - 1])
        prog.AddBoundingBoxConstraint(ref["v"][-1], ref["v"][-1], V.v[N - 1])
        for i in range(st.shape[0]):
            for j in range(1, N):
                if st[i, j]:  # every stance knot but those of the phase under way
                    under_way = st[i, : j + 1].all()
                    if not under_way:
                        x = ref["r"][i, j, 0]
                        prog.AddBoundingBoxConstraint(x - 5e-4, x + 5e-4, V.r[i, j, 0])
        relaxed = {
            V.r[i, j, 1].get_id()
            for i in range(st.shape[0])
            for j in range(RELAXED_KNOTS)
            if not st[i, j]
        }
        for b in p.bindings["stance"]:
            if len(b.variables()) == 1 and b.variables()[0].get_id() in relaxed:
                b.evaluator().set_bounds([p.ground - 0.002], [np.inf])
        w = TRACK_WEIGHTS
        for j in range(N):
            prog.AddQuadraticErrorCost(w["q"] * np.eye(nq), ref["q"][j], V.q[j])
            prog.AddQuadraticErrorCost(w["v"] * np.eye(nq), ref["v"][j], V.v[j])
        for j in range(M):
            prog.AddQuadraticErrorCost(w["h"] * np.eye(1), ref["h"][j : j + 1], V.h[j : j + 1])
            for i in range(st.shape[0]):
                prog.AddQuadraticErrorCost(w["f"] * np.eye(2), ref["f"][i, j], V.f[i, j])
        ref["q"][0], ref["v"][0] = q, v
        return p.solve(guess=p.variable_vector(ref))


class Replanning:
    """A controller core: the LQR of the latest re-plan."""

    def __init__(self, nominal, terrain, from_nominal, replan, model, ref, gains, dt, delay):
        self.nominal, self.terrain = nominal, terrain
        self.from_nominal, self.enabled = from_nominal, replan
        self.args = (model, gains, dt, delay)
        self.inner = lqr.PlanLQR(model, ref, gains, dt, delay, terrain)
        self.offset = 0.0
        self.stats = ControllerStats()
        self.last = self.inner.last
        self.next_knot = 1
        self.strides = ref.strides
        self.events: list[tuple[float, int, str, float]] = []

    def solve(self, tau, q, v):
        nom = self.nominal
        while self.enabled and nom.time_of(self.next_knot) <= tau + 1e-9:
            knot = self.next_knot
            self.next_knot += 1
            s, k = divmod(knot, nom.M)
            if s >= self.strides:
                break
            self._replan(tau, knot, s, k, q, v)
        u = self.inner.solve(tau - self.offset, q, v)
        self.last = self.inner.last
        return u

    def _replan(self, tau, knot, s, k, q, v):
        nom, (model, gains, dt, delay) = self.nominal, self.args
        d = model.update(q, v)
        down = [bool(p[2] - self.terrain.height(p[0]) < TOUCH) for p in d["p"]]
        if down != [bool(x) for x in nom.problem.stance[:, k]]:
            self.events.append((tau, knot, "contacts differ from the plan; kept", 0.0))
            return
        if self.from_nominal:
            r = nom.rolled(k, s)
            q, v = r["q"][0], r["v"][0]
        t0 = time.perf_counter()
        result = nom.replan(k, s, q, v)
        wall = time.perf_counter() - t0
        self.events.append((tau, knot, result.report["status"], wall))
        if not result.success:
            return
        plan = replace(result.to_plan(), terrain=self.terrain)
        new = lqr.PlanLQR(model, make_reference(plan, 1), gains, dt, delay, self.terrain)
        new._pinned = list(self.inner._pinned)
        mode = tuple(self.inner.last.get("mode", new.tables.modes[0]))
        new.last["u"] = self.inner.last["u"].copy()
        new.last["du"] = new.last["u"] - new.tables.u_ref[0][mode]
        self.inner = new
        self.offset = nom.time_of(knot)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--terrain", default="flat")
    ap.add_argument("--strides", type=int, default=4)
    ap.add_argument("--start-x", type=float, default=0.0965, help="COM x at knot 0 [m]")
    ap.add_argument("--knots", type=int, default=21, help="knots of the amble")
    ap.add_argument(
        "--max-step", type=float, help="largest time step, in multiples of T/(N-1) (default 2)"
    )
    ap.add_argument(
        "--touch",
        type=float,
        nargs=2,
        metavar=("TOUCH", "RELEASE"),
        help="the LQR's touch and release heights [m] (default 0.002 0.005)",
    )
    ap.add_argument("--no-replan", action="store_true", help="the plain LQR, for comparison")
    ap.add_argument("--nominal", action="store_true", help="re-plan from the nominal state")
    args = ap.parse_args()

    nominal = Nominal(args.start_x, args.knots, args.max_step)
    terrain = get_terrain(args.terrain)
    cores = []

    def make(model, ref, gains, control_period, time_step, ground):
        delay = time_step  # as make_lqr_controller: one plant step
        core = Replanning(
            nominal,
            terrain,
            args.nominal,
            not args.no_replan,
            model,
            ref,
            gains,
            control_period,
            delay,
        )
        cores.append(core)
        return controller_system(core, model, ref.t[0], control_period)

    sim_run.make_lqr_controller = make  # the run looks it up at call time
    t0 = time.perf_counter()
    gains = LqrGains()
    if args.touch:
        gains = LqrGains(touch_height=args.touch[0], release_height=args.touch[1])
    plan = replace(nominal.result.to_plan(), terrain=terrain)
    result = simulate(plan, strides=args.strides, gains=gains)
    for tau, knot, status, wall in cores[0].events:
        print(f"t = {tau:.3f} s, knot {knot:2d}: {status} ({wall:.2f} s)")
    print(result.summary())
    for e in result.metrics.touchdowns["events"]:
        landed = "not landed" if e["time"] is None else f"{e['time']:.3f} s at {e['x']:.4f} m"
        planned = f"{e['planned_time']:.3f} s at {e['planned_x']:.4f} m"
        print(f"  {e['foot']:5s} planned {planned}; {landed}")
    print(f"wall time {time.perf_counter() - t0:.1f} s")


if __name__ == "__main__":
    main()
