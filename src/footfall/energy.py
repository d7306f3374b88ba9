"""What a plan asks of its motors: joint torques, peak torque, positive work and
the cost of transport.

The torques are the plan's own, read the way the NLP means them (backward
Euler, as in its ``torque_limits`` rows): over interval n, the actuation u[n]
that realises the acceleration (v[n+1] - v[n]) / h[n] at the state
(q[n+1], v[n+1]) with the planned foot forces F[n], on the full rigid-body
model: ``B u = M a + bias - tau_g - sum_i J_i^T F_i``, J_i the Jacobian of
the material point where the plan puts foot i's force (a point foot's
``point``; a rolling sphere's lowest point). M, bias and tau_g come from
Drake, through the controllers' :class:`footfall.sim.controller.RobotModel`.
These are the torques the NLP's torque limits bound. They inherit the plan's
discretization:
where joints turn fast, a stance foot's material point moves in the discrete
reading (J(q[n+1]) v[n+1] is not 0), its force then does work, and the
plan's energy balance over a cycle does not close. :func:`simulated_effort`
gives the same measures from a simulation, where it does.

    >>> effort(plan).cost_of_transport          # doctest: +SKIP
    0.32
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cache

import numpy as np

from footfall.errors import ParameterError


@cache
def _model(robot_name: str):
    from footfall.robot import get_robot
    from footfall.sim.controller import RobotModel

    return RobotModel(get_robot(robot_name))


@dataclass
class Effort:
    """The motors' side of a plan or a simulation, over K intervals.

    Attributes:
        actuators: the actuated joints, in the plant's order.
        h: [K] the time steps [s].
        torque: [K, nu] joint torque over each interval [N m].
        speed: [K, nu] joint speed at each interval's end [rad/s].
        weight: m g, the robot's weight [N].
        distance: forward travel over the K intervals [m].
    """

    actuators: list[str]
    h: np.ndarray
    torque: np.ndarray
    speed: np.ndarray
    weight: float
    distance: float

    @property
    def peak_torque(self) -> float:
        """Largest |u| over all joints and intervals [N m]."""
        return float(np.max(np.abs(self.torque)))

    @property
    def positive_work(self) -> float:
        """sum_n h[n] sum_j max(0, u_j[n] omega_j[n]): the work the motors do [J].
        Negative work (braking) is not credited back: motors spend energy on it
        too, as in the usual mechanical cost of transport of legged robots."""
        return float(np.sum(self.h[:, None] * np.maximum(self.torque * self.speed, 0.0)))

    @property
    def cost_of_transport(self) -> float:
        """Mechanical cost of transport: positive work / (m g d) [-], with d the
        COM's forward travel; nan for a plan that does not move forward."""
        if not self.distance > 0:
            return float("nan")
        return self.positive_work / (self.weight * self.distance)


def effort(plan) -> Effort:
    """Joint torques, speeds and what follows from them, for ``plan``."""
    model = _model(plan.robot)
    if list(plan.position_names) != model.robot.position_names:
        raise ParameterError(
            f"plan positions {plan.position_names} do not match robot {plan.robot}'s "
            f"{model.robot.position_names}; re-plan with this footfall"
        )
    h = plan.h
    forces = np.stack([f.force for f in plan.feet], axis=1)  # [N-1, feet, 3] [N]
    u = np.zeros((len(h), model.nu))
    for n, dt in enumerate(h):
        q, v = plan.q[n + 1], plan.v[n + 1]
        d = model.update(q, v)  # M, bias, gravity; J at each sphere's lowest point
        tau = d["M"] @ ((v - plan.v[n]) / dt) + d["C"] - d["g"]
        for i, foot in enumerate(model.robot.feet):
            J = d["J"][i] if foot.rolling else _point_jacobian(model, foot)
            tau -= J.T @ forces[n, i]
        u[n] = model.B_pinv @ tau
    return Effort(
        actuators=list(model.actuator_names),
        h=h,
        torque=u,
        speed=plan.v[1:, model.actuator_v],
        weight=float(plan.mass * np.linalg.norm(plan.gravity)),
        distance=plan.stride,
    )


def _point_jacobian(model, foot) -> np.ndarray:
    """[3, nv] translational Jacobian of a point foot's ``point``, at the state of
    the model's last update."""
    from pydrake.multibody.tree import JacobianWrtVariable

    p = model.plant
    return p.CalcJacobianTranslationalVelocity(
        model.context,
        JacobianWrtVariable.kV,
        p.GetFrameByName(foot.frame),
        np.asarray(foot.point, dtype=float),
        model.world,
        model.world,
    )


def simulated_effort(sim) -> Effort:
    """The same measures from a simulation (:class:`footfall.sim.SimResult`):
    the applied joint torques and the joint speeds at each plant step, the
    distance the simulated base travelled."""
    model = _model(sim.plan.robot)
    log = sim.log
    return Effort(
        actuators=list(model.actuator_names),
        h=np.diff(log.t),
        torque=log.u[1:],
        speed=log.v[1:, model.actuator_v],
        weight=float(sim.plan.mass * np.linalg.norm(sim.plan.gravity)),
        distance=float(sim.metrics["distance"]),
    )
