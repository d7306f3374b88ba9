"""Probe: joint PD whose joint targets are re-aimed from the measured state.

An experiment that lost (lab/notebook.md, 2026-12-21): worse than plain PD.
footfall's PD controller tracks the plan's joint angles, so nothing acts on
the base: in single stance the stance hip holds the body's angle to the leg,
not the body's pitch. Here the
PD's desired joint angles come from inverse kinematics on the measured state:

* a stance foot (planned in stance and touching): the leg's joints that put
  the foot where it *is*, relative to the base the plan wants there
  (the measured base x, the plan's height and pitch): the stance legs servo
  the body's height and pitch, as a Raibert hopper's hip servos its attitude;
* a swing foot: the joints that put the foot where the plan has it in the
  world (shifted by the base's x error), relative to the measured base: the
  swing foot keeps its planned height above the ground whatever the body's
  pitch.

One Gauss-Newton step from the plan's joint angles, corrections clipped.

    python lab/retarget_probe.py PLAN.json [--strides 10] [--contact point]
        [--stance-gain 1] [--swing-gain 1] [--baseline]
"""

from __future__ import annotations

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "src"))  # footfall from this checkout

import argparse

import numpy as np

import footfall.sim.run as sim_run
from footfall.plan import Plan
from footfall.sim import simulate

MAX_CORRECTION = 0.4  # [rad] per joint
TOUCH = 0.002  # [m] a foot sphere this close to the ground counts as touching
GAINS = {"stance": 1.0, "swing": 1.0}  # [-] share of each correction applied (--stance-gain ...)


def make_retarget_system(model, ref, terrain):
    from pydrake.systems.framework import BasicVector, LeafSystem

    plant, ctx = model.plant, model.plant.CreateDefaultContext()
    names = list(model.robot.position_names)
    ix, iz, ia = names.index("base_x"), names.index("base_y"), names.index("base_qz")
    nq, nu = model.nq, model.nu
    act_q, act_v = model.actuator_q, model.actuator_v
    world = plant.world_frame()
    from pydrake.multibody.tree import JacobianWrtVariable

    def feet_at(q):
        plant.SetPositions(ctx, q)
        out = []
        for (_, frame, centre, _), legv in zip(model.feet, model.leg_joints):
            p = plant.CalcPointsPositions(ctx, frame, centre.reshape(3, 1), world).ravel()
            J = plant.CalcJacobianTranslationalVelocity(
                ctx, JacobianWrtVariable.kV, frame, centre, world, world
            )
            out.append((p[[0, 2]], J[[0, 2]][:, legv]))
        return out

    class Retarget(LeafSystem):
        def __init__(self):
            super().__init__()
            self.state_port = self.DeclareVectorInputPort("state", nq + model.nv)
            self.DeclareVectorOutputPort("desired", 2 * nu, self._calc)

        def _calc(self, context, output: BasicVector):
            t = context.get_time()
            x = self.state_port.Eval(context)
            q = x[:nq]
            qr, vr, _ = ref.state(t)
            planned = ref.in_stance(t)
            target = qr.copy()
            actual = feet_at(q)
            # the base the plan wants now, at the measured x
            qb = qr.copy()
            qb[ix] = q[ix]
            at_ref = feet_at(qb)
            # the measured base with the plan's joints
            qm = qr.copy()
            qm[[ix, iz, ia]] = q[[ix, iz, ia]]
            at_measured = feet_at(qm)
            planned_feet = feet_at(qr)
            for i, legv in enumerate(model.leg_joints):
                p_act = actual[i][0]
                ground = terrain.height(p_act[0])
                touching = p_act[1] - model.feet[i][3] - ground < TOUCH
                if planned[i] and touching:
                    p_now, J = at_ref[i]
                    err, gain = p_act - p_now, GAINS["stance"]
                else:
                    goal = planned_feet[i][0] + np.array([q[ix] - qr[ix], 0.0])
                    p_now, J = at_measured[i]
                    err, gain = goal - p_now, GAINS["swing"]
                dq = gain * np.linalg.lstsq(J, err, rcond=None)[0]
                dq = np.clip(dq, -MAX_CORRECTION, MAX_CORRECTION)
                for k, iv in enumerate(legv):
                    target[model.v_to_q[iv]] += dq[k]
            output.SetFromVector(np.concatenate([target[act_q], vr[act_v]]))

    return Retarget()


def add_retargeted_pd(builder, plant, instance, model, ref, times, u_ff, time_step):
    from pydrake.systems.primitives import TrajectorySource
    from pydrake.trajectories import PiecewisePolynomial

    src = builder.AddSystem(TrajectorySource(PiecewisePolynomial.FirstOrderHold(times, u_ff.T)))
    builder.Connect(src.get_output_port(), plant.get_actuation_input_port(instance))
    system = builder.AddSystem(make_retarget_system(model, ref, PLAN.terrain))
    builder.Connect(plant.get_state_output_port(instance), system.state_port)
    builder.Connect(system.get_output_port(0), plant.get_desired_state_input_port(instance))


PLAN = None

if __name__ == "__main__":
    ap = argparse.ArgumentParser()
    ap.add_argument("plans", nargs="+")
    ap.add_argument("--strides", type=int, default=10)
    ap.add_argument("--contact", default="both")
    ap.add_argument("--baseline", action="store_true", help="plain PD, for the same table")
    ap.add_argument("--kp", type=float, default=None)
    ap.add_argument("--kd", type=float, default=None)
    ap.add_argument("--stance-gain", type=float, default=1.0)
    ap.add_argument("--swing-gain", type=float, default=1.0)
    a = ap.parse_args()
    GAINS.update(stance=a.stance_gain, swing=a.swing_gain)
    if not a.baseline:
        sim_run.add_pd_controller = add_retargeted_pd
    from footfall.sim.pd import PdGains

    gains = {}
    if a.kp is not None:
        gains["kp"] = a.kp
    if a.kd is not None:
        gains["kd"] = a.kd
    contacts = ["point", "hydroelastic"] if a.contact == "both" else [a.contact]
    for path in a.plans:
        PLAN = Plan.load(path)
        for contact in contacts:
            r = simulate(
                PLAN, strides=a.strides, contact=contact, controller="pd", gains=PdGains(**gains)
            )
            m = r.metrics.to_dict()
            print(
                Path(path).name,
                contact,
                "UP" if not m["fell"] else f"fell {m['fall_time']:.2f} s ({m['fall_reason']})",
                f"ratio {m['speed_ratio']:.3f}",
                "followed",
                r.metrics.followed,
                flush=True,
            )
