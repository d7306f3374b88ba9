"""What a plan asks of its motors: peak joint torque, positive work and the
cost of transport; and the same from a simulation.

A plan's joint torques are the checker's (:func:`footfall.checks.joint_torques`):
over interval n, the actuation that realises the acceleration
(v[n+1] - v[n]) / h[n] at the state (q[n+1], v[n+1]) with the planned foot
forces F[n] at the feet's material contact points, on the full rigid-body
model -- the reading of the NLP's torque limits. They inherit the plan's
discretization: where joints turn fast, a stance foot's material point moves
in that reading (J(q[n+1]) v[n+1] is not 0), its force then does work, and
the plan's energy balance over a cycle need not close. A simulation's
numbers (:func:`simulated_effort`) are the physical ones.

    >>> effort(plan).cost_of_transport          # doctest: +SKIP
    0.32
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass
class Effort:
    """The motors' side of a plan or a simulation, over K intervals.

    Attributes:
        actuators: the actuated joints, in actuator order.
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
        """sum_k h[k] sum_j max(0, u_j[k] omega_j[k]): the work the motors do [J].
        Negative work (braking) is not credited back: motors spend energy on it
        too, as in the usual mechanical cost of transport of legged robots."""
        return float(np.sum(self.h[:, None] * np.maximum(self.torque * self.speed, 0.0)))

    @property
    def cost_of_transport(self) -> float:
        """Mechanical cost of transport: positive work / (m g d) [-], with d the
        forward travel; nan for a motion that does not move forward."""
        if not self.distance > 0:
            return float("nan")
        return self.positive_work / (self.weight * self.distance)


def _actuated(plan) -> tuple[list[str], list[int]]:
    names, v_index = zip(*plan.robot_model().actuated_joints)
    return list(names), list(v_index)


def effort(plan) -> Effort:
    """The plan's joint torques and speeds over each interval, and what follows;
    the distance is the COM's forward travel over the plan."""
    from footfall.checks import joint_torques

    names, v_index = _actuated(plan)
    return Effort(
        actuators=names,
        h=plan.h,
        torque=joint_torques(plan),
        speed=plan.v[1:, v_index],
        weight=float(plan.mass * np.linalg.norm(plan.gravity)),
        distance=plan.stride,
    )


def simulated_effort(sim) -> Effort:
    """The same from a simulation (:class:`footfall.sim.SimResult`): the applied
    joint torques and the joint speeds at each plant step; the distance is the
    simulated base's forward travel."""
    names, v_index = _actuated(sim.plan)
    log = sim.log
    return Effort(
        actuators=names,
        h=np.diff(log.t),
        torque=log.u[1:],
        speed=log.v[1:, v_index],
        weight=float(sim.plan.mass * np.linalg.norm(sim.plan.gravity)),
        distance=float(sim.metrics.distance),
    )
