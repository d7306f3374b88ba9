"""Costs of the fixed-mode NLP.

``paper`` is eq. (5) exactly: sum_n (q - q0)' C1 (q - q0) + v' C2 v with unit
weights on the body height and the joint angles in C1, and on the vertical
velocity and the joint rates in C2. On a 3D robot it is the cost of the
Underactuated course's LittleDog notebook (the reference footfall's 3D gaits
are measured against): the same, with weight 5 on the hip roll angles
(``hip_roll``) and 1 on the sideways velocity (``vy``).

``shaped`` (the default) is what makes a walk look like a walk. The paper's
cost leaves pitch and pitch rate free, so the optimizer keeps the legs near
vertical by rocking the body. ``shaped`` adds:

* pitch and pitch rate to C1 and C2 (weights ``pitch``, ``pitch_rate``);
* the change of v between knots per nominal time step (``accel``), so no
  single step carries a jerk;
* the change of the contact forces between intervals (``force_rate``), which
  spreads the load instead of spiking it;
* the time steps against their nominal T/(N-1), relative (``time_step``);
* with ``foothold_mode="target"``, the stance feet against the given
  footholds (``foothold``, per m^2), e.g. the MIQP's;
* the joint torques as fractions of their effort limits (``torque``; 0 by
  default: it lowers their sum of squares, not their peak).

A hip roll joint (``hip_roll``) is a joint on the body that swings a leg
about the body's forward axis; its angle takes that weight instead of
``joint``'s. ``vy`` weighs the base's sideways velocity (3D robots only).

Every term is a weighted sum of squares; the weights are parameters of the
problem's structure, so both costs share one. Override them with
``NlpOptions(weights={...})``.
"""

from __future__ import annotations

from footfall.errors import ParameterError

PAPER_WEIGHTS = {"z": 1.0, "joint": 1.0, "hip_roll": 5.0, "vy": 1.0, "vz": 1.0, "joint_rate": 1.0}
SHAPED_WEIGHTS = {
    "z": 10.0,
    "joint": 1.0,
    "hip_roll": 1.0,
    "vy": 0.0,
    "pitch": 100.0,
    "vz": 1.0,
    "joint_rate": 0.01,
    "pitch_rate": 10.0,
    "accel": 1e-4,
    "force_rate": 1.0,
    "time_step": 1.0,
    "foothold": 1e3,
    "torque": 0.0,
}


def weights_for(options) -> dict[str, float]:
    """The cost weights of `options`: its cost's defaults, then ``options.weights``."""
    unknown = set(options.weights) - set(SHAPED_WEIGHTS)
    if unknown:
        raise ParameterError(
            f"unknown cost weights {sorted(unknown)}; known: {', '.join(SHAPED_WEIGHTS)}"
        )
    base = PAPER_WEIGHTS if options.cost == "paper" else SHAPED_WEIGHTS
    w = {k: 0.0 for k in SHAPED_WEIGHTS}
    w.update(base)
    w.update(options.weights)
    return w


#: the order of the weights in the structure's ``weights`` parameter
WEIGHT_NAMES = tuple(SHAPED_WEIGHTS)


def knot_cost(w: dict, c1, c2, q, q0, v, feet, targets, target_weights):
    """A knot's terms: (q - q0)' C1 (q - q0) + v' C2 v, and each stance foot's
    x against its target (weight 0 where there is none)."""
    import casadi as ca

    e = q - q0
    cost = ca.dot(c1, e * e) + ca.dot(c2, v * v)
    for i, r in enumerate(feet):
        cost += w["foothold"] * target_weights[i] * (r[0] - targets[i]) ** 2
    return cost


def interval_cost(w: dict, v0, v1, h, h0, effort):
    """An interval's terms: |v[n+1] - v[n]|^2 / h0^2, ((h - h0) / h0)^2 with
    h0 = T/(N-1) the nominal time step [s], and the joint torques as
    fractions of their effort limits, squared (`effort`: one per joint)."""
    import casadi as ca

    dv = (v1 - v0) / h0
    cost = w["accel"] * ca.dot(dv, dv) + w["time_step"] * ((h - h0) / h0) ** 2
    return cost + w["torque"] * sum(e * e for e in effort)


def force_rate_cost(w: dict, forces):
    """The change of the contact forces between intervals; forces [m g] has
    one column per interval."""
    import casadi as ca

    return w["force_rate"] * ca.sumsqr(forces[:, 1:] - forces[:, :-1])
