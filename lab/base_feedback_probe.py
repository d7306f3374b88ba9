"""Probe: joint PD plus feedback on the unactuated base through the stance legs.

The knee robot's default controller (feed-forward + joint PD in the plant)
has no feedback on the base: its walk stays up without tracking, its run and
its crossings fall. This probe adds to the feed-forward a correction that
asks the stance feet for the base wrench a PD on the base's (x, z, pitch)
error wants, W = diag(m, m, I) (Kp e + Kd de/dt), distributed over the feet
actually down (least squares through the base rows of J^T) and turned into
joint torques u = -(J^T dF) on the joint rows (what quasi-static legs need
to push the ground that way). The joint PD stays in the plant (implicit,
stiff); only the actuation input changes.

    python lab/base_feedback_probe.py [--gaits walk run] [--kp 100] [--kd 20]
        [--strides 10] [--terrain flat]

Not imported by footfall; it patches footfall.sim.run.add_pd_controller.
"""

from __future__ import annotations

import argparse

import numpy as np

import footfall
import footfall.sim as fs
from footfall.sim import run as sim_run

CONTACT_HEIGHT = 3e-3  # [m] a planned stance foot this close to the ground pushes


def add_base_feedback(kp: float, kd: float, kp_pitch: float, kd_pitch: float):
    """A replacement for add_pd_controller with the base feedback added."""

    def add(builder, plant, instance, model, ref, times, u_ff, time_step):
        from pydrake.systems.framework import BasicVector, LeafSystem
        from pydrake.systems.primitives import TrajectorySource
        from pydrake.trajectories import PiecewisePolynomial

        dtimes = np.arange(ref.t[0], ref.t[-1] + 0.5 * time_step, min(time_step * 5, 0.005))
        s = ref.sample(dtimes)
        xd = np.hstack([s["q"][:, model.actuator_q], s["v"][:, model.actuator_v]])
        dsrc = builder.AddSystem(TrajectorySource(PiecewisePolynomial.FirstOrderHold(dtimes, xd.T)))
        builder.Connect(dsrc.get_output_port(), plant.get_desired_state_input_port(instance))
        ff = PiecewisePolynomial.FirstOrderHold(times, u_ff.T)
        names = model.plant.GetPositionNames(add_model_instance_prefix=False)
        base_q = [names.index(n) for n in ("base_x", "base_y", "base_qz")]
        q_to_v = {qi: vi for vi, qi in model.v_to_q.items()}
        base_v = [q_to_v[i] for i in base_q]
        mass = model.plant.CalcTotalMass(model.context)
        inertia = mass * 0.1**2  # [kg m^2] about the pitch axis, roughly
        gains_p = np.array([mass * kp, mass * kp, inertia * kp_pitch])
        gains_d = np.array([mass * kd, mass * kd, inertia * kd_pitch])
        nq, nv = model.nq, model.nv
        terrain = ref.plan.terrain

        class BaseFeedback(LeafSystem):
            def __init__(self):
                super().__init__()
                self.state = self.DeclareVectorInputPort("state", nq + nv)
                self.DeclareVectorOutputPort("u", model.nu, self._out)

            def _out(self, context, output: BasicVector):
                t = context.get_time()
                x = self.state.Eval(context)
                q, v = x[:nq], x[nq:]
                u = ff.value(min(max(t, times[0]), times[-1])).ravel().copy()
                q_r, v_r, _ = ref.state(t)
                e = q_r[base_q] - q[base_q]
                de = v_r[base_v] - v[base_v]
                wrench = gains_p * e + gains_d * de
                d = model.update(q, v)
                stance = ref.in_stance(t)
                down = [
                    i
                    for i in range(len(model.feet))
                    if stance[i]
                    and d["p"][i][2] - terrain.height(float(d["p"][i][0])) < CONTACT_HEIGHT
                ]
                if down:
                    J = np.vstack([d["J"][i][[0, 2]] for i in down])  # [2k, nv]
                    G = J.T[base_v]  # base rows of J^T: [3, 2k]
                    dF = np.linalg.lstsq(G, wrench, rcond=None)[0]
                    u -= (J.T @ dF)[model.actuator_v]
                u = np.clip(u, -model.effort, model.effort)
                output.SetFromVector(u)

        system = builder.AddSystem(BaseFeedback())
        builder.Connect(plant.get_state_output_port(instance), system.get_input_port(0))
        builder.Connect(system.get_output_port(0), plant.get_actuation_input_port(instance))

    return add


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--gaits", nargs="+", default=["walk", "run"])
    ap.add_argument("--kp", type=float, default=100.0)
    ap.add_argument("--kd", type=float, default=20.0)
    ap.add_argument("--kp-pitch", type=float, default=100.0)
    ap.add_argument("--kd-pitch", type=float, default=20.0)
    ap.add_argument("--strides", type=int, default=10)
    ap.add_argument("--contacts", nargs="+", default=["point", "hydroelastic"])
    args = ap.parse_args()
    original = sim_run.add_pd_controller
    for gait in args.gaits:
        plan = footfall.plan(gait, robot="sagittal_littledog")
        for label, patch in (
            ("pd", original),
            ("pd+base", add_base_feedback(args.kp, args.kd, args.kp_pitch, args.kd_pitch)),
        ):
            sim_run.add_pd_controller = patch
            for contact in args.contacts:
                m = fs.simulate(plan, strides=args.strides, contact=contact).metrics
                print(
                    f"{gait:5s} {label:8s} {contact:12s} fell {m.fell!s:5s} "
                    f"t {m.fall_time} {m.fall_reason or ''} | speed ratio "
                    f"{m.speed_ratio:.3f}, landed {m.touchdowns['landed']}/"
                    f"{m.touchdowns['planned']}",
                    flush=True,
                )
    sim_run.add_pd_controller = original


if __name__ == "__main__":
    main()
