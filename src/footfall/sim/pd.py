"""Feed-forward + joint PD (``controller="pd"``).

The feed-forward torque is the plan's inverse dynamics *with the planned
contact forces*: the actuated rows of ``M(q) vdot + C(q, v) = tau_g(q) + B u +
sum_i J_i^T f_i`` evaluated on the reference. The PD runs inside the plant
(actuator gains, implicit in the discrete solver), so it is stiff and cheap.
The base is not fed back at all.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from footfall.sim.controller import Gains
from footfall.sim.model import RobotModel
from footfall.sim.reference import Reference


@dataclass(frozen=True)
class PdGains(Gains):
    """Gains of the joint PD (``controller="pd"``), the same on every hip.

    Attributes:
        kp: stiffness [N m/rad].
        kd: damping [N m s/rad].
    """

    controller = "pd"

    kp: float = 20.0
    kd: float = 0.5

    def __post_init__(self):
        self._number("kp")
        self._number("kd")


def add_pd_controller(
    builder, plant, instance, model: RobotModel, ref: Reference, times, u_ff, time_step: float
) -> None:
    """Feed the plant the feed-forward torque ``u_ff`` [K, nu] [N m] at
    ``times`` [K] [s] and the reference joint state as the actuators'
    desired state (the plant was built with the :class:`PdGains`), both
    interpolated linearly."""
    from pydrake.systems.primitives import TrajectorySource
    from pydrake.trajectories import PiecewisePolynomial

    src = builder.AddSystem(TrajectorySource(PiecewisePolynomial.FirstOrderHold(times, u_ff.T)))
    builder.Connect(src.get_output_port(), plant.get_actuation_input_port(instance))
    dtimes = np.arange(ref.t[0], ref.t[-1] + 0.5 * time_step, min(time_step * 5, 0.005))
    s = ref.sample(dtimes)
    xd = np.hstack([s["q"][:, model.actuator_q], s["v"][:, model.actuator_v]])
    dsrc = builder.AddSystem(TrajectorySource(PiecewisePolynomial.FirstOrderHold(dtimes, xd.T)))
    builder.Connect(dsrc.get_output_port(), plant.get_desired_state_input_port(instance))
