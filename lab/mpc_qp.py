"""Probe: the re-planner with a whole-body QP below it instead of joint PD (issue 17).

The re-planner (``controller="mpc"``) re-plans at its start knots and a
joint PD with feed-forward torques follows each re-plan in between: nothing
acts on the unactuated base within a stance. Here the whole-body QP of
``footfall.sim.qp`` (contact forces in the friction cone, base and joint
accelerations, effort limits) tracks each re-plan at simulated time (its
phase clock off), every control period, in place of that PD.

    python lab/mpc_qp.py PLAN.json [--strides 10] [--contact point]
        [--base-kp 100] [--base-kd 20] [--joint-kp 400] [--joint-kd 40]

PLAN.json: an NLP plan with trapezoidal integration, e.g.
``footfall plan run --robot sagittal_littledog --integration trapezoidal``.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "src"))  # footfall from this checkout

import footfall.sim as fs
import footfall.sim.run as run
from footfall.plan import Plan
from footfall.sim.controller import controller_system
from footfall.sim.mpc import Following, Replanner, Stepper
from footfall.sim.qp import QpGains, WholeBodyQP


class PlainQP(WholeBodyQP):
    """The QP without its swing-clearance rows (``--no-clearance``): they
    extrapolate a descending foot through the ground and brake a planned landing."""

    def _constraints(self, P, tau, q, v, d, mode, active, rate):
        Ux, u0, A_in, lb, ub, soft = super()._constraints(P, tau, q, v, d, mode, active, rate)
        rows = range(len(lb) - self.n_feet, len(lb))
        lb[list(rows)], ub[list(rows)] = -np.inf, np.inf
        soft = [r for r in soft if r not in rows]
        P["ineq"].evaluator().UpdateCoefficients(A_in, lb, ub)
        return Ux, u0, A_in, lb, ub, soft


class MatchQP(PlainQP):
    """PlainQP whose leg joints track the re-plan hard (`--leg-weight`) when the
    foot is where the plan has it (in stance and touching, or in swing and in
    the air), and softly (the QP's stance weight) when they disagree (an early
    or late touchdown), so a leg does not push a touching foot along its swing."""

    leg_weight = 10.0

    def _cost(self, n, tau, q, v, d, mode, active, rate):
        import footfall.sim.qp as qpmod

        Q, b = super()._cost(n, tau, q, v, d, mode, active, rate)
        qr, vr, ar = self.ref.state(tau)
        err = np.clip(self.model.position_error(qr, q), -self.emax, self.emax)
        a_des = ar + self.kp * err + self.kd * (vr - v)
        planned, _ = self.ref.phase(tau)
        for i in range(self.n_feet):
            old = qpmod.STANCE_JOINT_WEIGHT if mode[i] else qpmod.SWING_JOINT_WEIGHT
            agree = bool(mode[i]) == bool(planned[i])
            new = self.leg_weight if agree else qpmod.STANCE_JOINT_WEIGHT
            for iv in self.leg_v[i]:
                Q[iv, iv] += new - old
                b[iv] += -(new - old) * a_des[iv]
        return Q, b


class FollowingQP:
    """A controller core: the whole-body QP on the re-plan `following` holds,
    at simulated time (the re-plan's own time is t - t0)."""

    def __init__(self, qp: WholeBodyQP, following: Following):
        self.qp, self.following = qp, following
        self.last, self.stats = qp.last, qp.stats

    def solve(self, t: float, q: np.ndarray, v: np.ndarray) -> np.ndarray:
        ref = self.following.ref
        self.qp.ref = ref
        tr = min(max(t - self.following.t0, float(ref.t[0])), float(ref.t[-1]))
        u = self.qp.solve(tr, q, v)
        if TRACE:
            qr = ref.positions(tr)
            print(
                f"t {t:.3f} tr {tr:.3f} mode {self.qp.last['mode']} u {np.round(u, 2)} "
                f"dq {np.round(q - qr, 3)} f {np.round(self.qp.last['f'][:, [0, 2]], 1).tolist()}"
                f" {self.qp.last['status']}"
            )
        return u


def patched_build(qp_gains: QpGains):
    original = run.build_diagram

    def build_diagram(plan, ref, model, *, controller, gains, control_period, **kw):
        if controller != "mpc":
            return original(
                plan,
                ref,
                model,
                controller=controller,
                gains=gains,
                control_period=control_period,
                **kw,
            )
        from pydrake.systems.framework import DiagramBuilder

        builder = DiagramBuilder()
        world = run.build_world(
            model.robot,
            plan.terrain,
            contact=kw["contact"],
            friction=kw["friction"],
            time_step=kw["time_step"],
            discrete_approximation=kw["discrete_approximation"],
            pd_gains=None,
            builder=builder,
        )
        plant, inst = world.plant, world.robot_instance
        following = Following(model)
        following.set(plan, 0.0, strides=ref.strides)
        cls = PlainQP if OPTS.get("no_clearance") else WholeBodyQP
        if OPTS.get("leg_weight"):
            MatchQP.leg_weight = OPTS["leg_weight"]
            cls = MatchQP
        qp = cls(model, following.ref, qp_gains, plan.friction, plan.terrain)
        core = FollowingQP(qp, following)
        system = builder.AddSystem(controller_system(core, model, 0.0, control_period))
        builder.Connect(plant.get_state_output_port(inst), system.state_port)
        builder.Connect(system.actuation_port, plant.get_actuation_input_port(inst))
        stepper = Stepper(
            Replanner(plan, gains),
            following,
            model,
            plan.terrain,
            ref.strides,
            delay=kw.get("actuation_delay", 0.0),
            noise=kw.get("sensor_noise"),
        )
        if kw.get("push") is not None:
            run._add_push(builder, plant, model.base.vx, kw["push"], kw["end_time"])
        with run.quiet_drake():
            diagram = builder.Build()
        world.diagram = diagram
        built = run.Built(diagram, world, None, {"rms": 0.0, "max": 0.0}, stepper)
        CORE["core"] = core
        CORE["model"] = model
        return built

    run.build_diagram = build_diagram


CORE = {}


def sim_effort(limit: float) -> None:
    """Every simulated actuator's effort limit `limit` [N m] (a diagnostic: the
    plan and the controllers still assume the URDF's)."""
    original = run.build_world

    def build_world(*a, **kw):
        def set_limits(plant):
            for i in plant.GetJointActuatorIndices():
                plant.get_mutable_joint_actuator(i).set_effort_limit(limit)

        kw["before_finalize"] = set_limits
        return original(*a, **kw)

    run.build_world = build_world


def soft_start(weight: float, soft_q: bool) -> None:
    """Each re-plan's start velocity (and with `soft_q` its positions) a cost
    `weight` * 0.01 s^2 |v0 - v_measured|^2 instead of a bound: under the
    trapezoid a fixed (q0, v0) decides the first interval, which makes a landing
    or a sunk stance foot at knot 1 degenerate (notebook, 2026-12-21)."""
    from footfall.nlp.problem import GaitProblem

    original = GaitProblem.solve

    def solve(self, *a, **kw):
        V, lo, hi = self.vars, self.lbx, self.ubx
        knot = self.p[self.structure.np_cycle :].reshape(self.N, self.structure.np_knot)
        L = self.structure.knot_param_layout
        x0 = np.asarray(kw["guess"], dtype=float)
        scale_v = self.scale.get("v", 1.0)
        scale_q = self.scale.get("q", 1.0)
        knot[0, L["track_v"]] = lo[V.v[0]] * scale_v
        knot[0, L["track_q"]] = lo[V.q[0]] * scale_q
        knot[0, L["track_weight"]] = weight
        lo[V.v[0]], hi[V.v[0]] = lo[V.v[1]], hi[V.v[1]]
        if soft_q:
            lo[V.q[0]], hi[V.q[0]] = lo[V.q[1]], hi[V.q[1]]
        kw["guess"] = np.clip(x0, lo, hi)
        return original(self, *a, **kw)

    GaitProblem.solve = solve


OPTS = {}
TRACE = False


def run_core_stats() -> dict:
    st = CORE["core"].stats
    return {
        "solves": st.solves,
        "failures": st.failures,
        "relaxed": st.relaxed,
        "ms_per_solve": round(1e3 * st.solve_time / max(st.solves, 1), 3),
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("plan")
    ap.add_argument("--strides", type=int, default=10)
    ap.add_argument("--contact", default="point")
    ap.add_argument("--base-kp", type=float, nargs=3, default=(100.0, 100.0, 100.0))
    ap.add_argument("--base-kd", type=float, nargs=3, default=(20.0, 20.0, 20.0))
    ap.add_argument("--joint-kp", type=float, default=400.0)
    ap.add_argument("--joint-kd", type=float, default=40.0)
    ap.add_argument("--control-period", type=float, default=2e-3)
    ap.add_argument("--push", type=float, nargs=2, default=None)
    ap.add_argument("--friction-scale", type=float, default=None)
    ap.add_argument("--mass-error", type=float, default=0.0)
    ap.add_argument("--baseline", action="store_true", help="the product's mpc (joint PD)")
    ap.add_argument("--trace", action="store_true")
    ap.add_argument("--trace-replans", action="store_true")
    ap.add_argument("--soft-start", type=float, default=0.0, help="weight on knot 0 [1/rad^2]")
    ap.add_argument("--soft-q", action="store_true")
    ap.add_argument("--replan-effort", type=float, default=0.0, help="re-plans' effort_fraction")
    ap.add_argument("--leg-weight", type=float, default=0.0, help="MatchQP's leg weight")
    ap.add_argument("--shank-ok", action="store_true", help="a part touching is no fall")
    ap.add_argument("--sim-effort", type=float, default=0.0, help="simulated effort limit [N m]")
    ap.add_argument("--dump", default=None)
    ap.add_argument("--dump-knot", type=int, default=3)
    ap.add_argument("--no-clearance", action="store_true")
    ap.add_argument("--landing-weight", type=float, default=None)
    ap.add_argument("--seek-weight", type=float, default=None)
    ap.add_argument("--single", type=float, nargs=3, default=None, help="SINGLE_SUPPORT_WEIGHT")
    ap.add_argument("--double", type=float, nargs=3, default=None, help="BASE_WEIGHT")
    ap.add_argument("--min-normal", type=float, default=None, help="MIN_NORMAL_FORCE [N]")
    ap.add_argument("--force-weight", type=float, default=None, help="FORCE_WEIGHT [1/N^2]")
    ap.add_argument("--stance-joint-weight", type=float, default=None)
    args = ap.parse_args()
    global TRACE
    TRACE = args.trace
    OPTS["no_clearance"] = args.no_clearance
    OPTS["leg_weight"] = args.leg_weight
    import footfall.sim.qp as qpmod

    if args.landing_weight is not None:
        qpmod.LANDING_WEIGHT = args.landing_weight
    if args.single is not None:
        qpmod.SINGLE_SUPPORT_WEIGHT = tuple(args.single)
    if args.double is not None:
        qpmod.BASE_WEIGHT = tuple(args.double)
    if args.force_weight is not None:
        qpmod.FORCE_WEIGHT = args.force_weight
    if args.stance_joint_weight is not None:
        qpmod.STANCE_JOINT_WEIGHT = args.stance_joint_weight
    if args.min_normal is not None:
        qpmod.MIN_NORMAL_FORCE = args.min_normal
    if args.seek_weight is not None:
        qpmod.SEEK_WEIGHT = args.seek_weight
    if not args.baseline:
        patched_build(
            QpGains(
                base_kp=tuple(args.base_kp),
                base_kd=tuple(args.base_kd),
                joint_kp=args.joint_kp,
                joint_kd=args.joint_kd,
                phase_time_constant=0.0,
            )
        )
    if args.trace_replans:
        import footfall.sim.mpc as mpcmod

        original = mpcmod.Replanner.replan

        def replan(self, k, q, v, touching, lap_x):
            out = original(self, k, q, v, touching, lap_x)
            if out is None and args.dump and k == args.dump_knot:
                np.savez(args.dump, k=k, q=q, v=v, touching=np.array(touching), lap_x=lap_x)
            qk = self.values["q"][k]
            feet = CORE["model"].update(q, v)["p"] if "model" in CORE else []
            print(
                f"re-plan k {k} touching {touching} ok {out is not None} "
                f"it {self.stats.iterations[-1]} dq {np.round(q - qk, 3)[1:]} "
                f"feet z {[round(1e3 * float(p[2]), 1) for p in feet]} mm "
                f"dv {np.round(v - self.values['v'][k], 2)}"
            )
            return out

        mpcmod.Replanner.replan = replan
    if args.replan_effort:
        import dataclasses

        import footfall.sim.mpc as mpcmod

        init = mpcmod.Replanner.__init__

        def __init__(self, plan, gains):
            init(self, plan, gains)
            self.options = dataclasses.replace(self.options, effort_fraction=args.replan_effort)

        mpcmod.Replanner.__init__ = __init__
    if args.sim_effort:
        sim_effort(args.sim_effort)
    if args.soft_start:
        soft_start(args.soft_start, args.soft_q)
    plan = Plan.load(args.plan)
    res = fs.simulate(
        plan,
        strides=args.strides,
        contact=args.contact,
        controller="mpc",
        control_period=args.control_period,
        push=None if args.push is None else tuple(args.push),
        friction_scale=args.friction_scale,
        mass_error=args.mass_error,
        fall=fs.FallCriteria(body_contact=not args.shank_ok),
    )
    m, info = res.metrics, res.info
    td = m.touchdowns
    we, wd = td["worst_error"], td["worst_delay"]
    print(
        f"fell {info.fell} at {info.fall_time} ({info.fall_reason}); speed ratio "
        f"{m.speed_ratio:.3f}; landings {td['landed']} of {td['planned']}; worst landing "
        f"{1e3 * we['error'] if we else float('nan'):+.1f} mm, "
        f"{1e3 * wd['delay'] if wd else float('nan'):+.1f} ms"
    )
    print("body-contact steps:", m.body_contact_steps)
    print("slip [mm]:", {k: round(1e3 * s["distance"], 1) for k, s in m.slip.items()})
    print("torque peak [N m]:", {k: round(s["peak"], 2) for k, s in m.torque.items()})
    print("re-plans:", info.qp, f"wall {info.wall_time:.0f} s")
    if not args.baseline:
        st = run_core_stats()
        print("qp:", st)


if __name__ == "__main__":
    main()
