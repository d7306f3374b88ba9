"""The controllers' model of the robot: nominal masses, no ground.

One :class:`RobotModel` evaluates, at one state, everything the controllers
need (mass matrix, bias and gravity terms, and per foot its lowest sphere
point, Jacobian and bias acceleration); :func:`feedforward_table` is the
plan's inverse dynamics along a reference.
"""

from __future__ import annotations

import numpy as np

from footfall.robot import Robot
from footfall.sim.base import base_of
from footfall.sim.reference import Reference


class RobotModel:
    """The controller's model of the robot: nominal masses, no ground.

    ``update(q, v)`` evaluates everything the controllers need at one state:
    M [nv, nv], bias C v [nv], gravity tau_g [nv], and per foot the world
    position p [3], velocity [3], Jacobian J [3, nv] and bias Jdot v [3].
    ``base`` says where the base is in q and v (:class:`~footfall.sim.base.Base`).
    """

    def __init__(self, robot: Robot):
        from pydrake.multibody.tree import JacobianWrtVariable, JointIndex

        self.robot = robot
        self.plant = robot.make_plant()
        self.context = self.plant.CreateDefaultContext()
        self._wrt = JacobianWrtVariable.kV
        self.nq = self.plant.num_positions()
        self.nv = self.plant.num_velocities()
        self.base = base_of(self.plant, robot.base_joint)
        self.B = self.plant.MakeActuationMatrix()  # [nv, nu]
        self.nu = self.B.shape[1]
        self.B_pinv = np.linalg.pinv(self.B)
        self.actuated = np.flatnonzero(np.abs(self.B).sum(axis=1) > 0)
        acts = [self.plant.get_joint_actuator(i) for i in self.plant.GetJointActuatorIndices()]
        # Per actuator (plant order): the position / velocity index of its joint.
        self.actuator_q = np.array([a.joint().position_start() for a in acts])
        self.actuator_v = np.array([a.joint().velocity_start() for a in acts])
        self.actuator_names = [a.joint().name() for a in acts]
        self.unactuated = np.flatnonzero(np.abs(self.B).sum(axis=1) == 0)
        # A foot is a sphere (Foot.centre, Foot.radius); the ground touches its
        # lowest point, which moves on the sphere as the leg tilts.
        self.feet = [
            (f.name, self.plant.GetFrameByName(f.frame), f.centre, f.radius) for f in robot.feet
        ]
        # Per foot: the velocity indices of the joints between the body and it.
        self.leg_joints = [
            sorted(
                j.velocity_start() + k
                for j in robot.leg_joints(self.plant, f)
                for k in range(j.num_velocities())
            )
            for f in robot.feet
        ]
        self.effort = self.plant.GetEffortUpperLimits()
        self.q_lower = self.plant.GetPositionLowerLimits()
        self.q_upper = self.plant.GetPositionUpperLimits()
        self.v_to_q = {}
        for j in range(self.plant.num_joints()):
            joint = self.plant.get_joint(JointIndex(j))
            for k in range(joint.num_velocities()):
                self.v_to_q[joint.velocity_start() + k] = joint.position_start() + k
        self.world = self.plant.world_frame()

    def update(self, q: np.ndarray, v: np.ndarray) -> dict:
        p, c = self.plant, self.context
        p.SetPositions(c, q)
        p.SetVelocities(c, v)
        out = {
            "M": p.CalcMassMatrix(c),
            "C": p.CalcBiasTerm(c),
            "g": p.CalcGravityGeneralizedForces(c),
            "p": [],
            "J": [],
            "Jdv": [],
        }
        for _, frame, centre, radius in self.feet:
            # the material point of the sphere that is lowest right now
            R_WF = frame.CalcRotationMatrixInWorld(c)
            point = centre + R_WF.inverse() @ np.array([0.0, 0.0, -radius])
            out["p"].append(p.CalcPointsPositions(c, frame, point, self.world).ravel())
            out["J"].append(
                p.CalcJacobianTranslationalVelocity(
                    c, self._wrt, frame, point, self.world, self.world
                )
            )
            out["Jdv"].append(
                p.CalcBiasTranslationalAcceleration(
                    c, self._wrt, frame, point, self.world, self.world
                ).ravel()
            )
        out["vfoot"] = [J @ v for J in out["J"]]
        return out

    def position_error(self, q_ref: np.ndarray, q: np.ndarray) -> np.ndarray:
        """ "q_ref - q" in velocity coordinates [nv] (rad, m): the joints' angle
        differences and the base's :meth:`~footfall.sim.base.Base.error` (for
        a planar robot exactly q_ref - q)."""
        e = np.zeros(self.nv)
        e[list(self.base.rates)] = self.base.error(q_ref, q)
        for iv, iq in self.v_to_q.items():
            if iv not in self.base.rates:
                e[iv] = q_ref[iq] - q[iq]
        return e

    def contact_consistent_velocity(self, q: np.ndarray, v: np.ndarray, stance) -> np.ndarray:
        """The velocity closest to v (in the kinetic-energy metric) at which
        the feet in ``stance`` do not move [m/s, rad/s]. A plan's knot
        velocity need not keep its stance feet still (it is a finite
        difference); starting the simulation from it would begin with an
        impact."""
        d = self.update(q, v)
        J = np.vstack(
            [d["J"][i][list(self.base.axes)] for i in range(len(self.feet)) if stance[i]]
            or [np.zeros((0, self.nv))]
        )
        if J.shape[0] == 0:
            return v
        M = d["M"]
        # min (w - v)^T M (w - v) s.t. J w = 0  ->  w = v - M^-1 J^T (J M^-1 J^T)^-1 J v
        Minv_Jt = np.linalg.solve(M, J.T)
        lam = np.linalg.lstsq(J @ Minv_Jt, J @ v, rcond=None)[0]
        return v - Minv_Jt @ lam

    def inverse_dynamics(
        self, q: np.ndarray, v: np.ndarray, vdot: np.ndarray, forces: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray]:
        """Actuation u [N m] that realises vdot with the given world foot
        forces [n_feet, 3] [N], and the residual of the unactuated rows
        (what the base would need from outside: [N] or [N m])."""
        d = self.update(q, v)
        tau = d["M"] @ vdot + d["C"] - d["g"]
        for J, f in zip(d["J"], forces):
            tau -= J.T @ f
        return self.B_pinv @ tau, tau[self.unactuated]


def feedforward_table(
    model: RobotModel, ref: Reference, dt: float
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Inverse-dynamics torques along the reference every dt [s].

    Returns times [K], u [K, nu] [N m] and the base residual [K, n_unactuated].
    """
    times = np.arange(ref.t[0], ref.t[-1] + 0.5 * dt, dt)
    us, res = [], []
    for t in times:
        q, v, a = ref.state(float(t))
        u, r = model.inverse_dynamics(q, v, a, ref.forces(float(t)))
        us.append(u)
        res.append(r)
    return times, np.array(us), np.array(res)
