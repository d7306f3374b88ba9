"""Costs of the fixed-mode NLP.

``paper`` is eq. (5) exactly: sum_n (q - q0)' C1 (q - q0) + v' C2 v with unit
weights on z and the hip angles in C1, and on v_z and the hip rates in C2.

``shaped`` (the default) is what makes a walk look like a walk. The paper's
cost leaves pitch and pitch rate free, so the optimizer keeps the legs near
vertical by rocking the body instead (pitch swinging by 0.9 rad within one
0.05 s step). ``shaped`` adds:

* pitch and pitch rate to C1 and C2 (weights ``pitch``, ``pitch_rate``);
* a smoothness term on the change of v between knots, per unit nominal time
  step, so that no single step carries a jerk (``accel``);
* a small term on the change of the contact forces between intervals
  (``force_rate``), which spreads the load instead of spiking it;
* the time steps against their nominal T/(N-1), relative (``time_step``), so
  no knot is stretched to hide a fast motion or squeezed to fake a slow one;
* with ``foothold_mode="target"``, the stance feet against the given
  footholds (``foothold``, per m^2), e.g. the MIQP's.

All terms are quadratic, so Drake evaluates them natively. Weights can be
overridden with ``NlpOptions(weights={...})``.
"""

from __future__ import annotations

import numpy as np

PAPER_WEIGHTS = {"z": 1.0, "hip": 1.0, "vz": 1.0, "hip_rate": 1.0}
SHAPED_WEIGHTS = {
    "z": 10.0,
    "hip": 1.0,
    "pitch": 100.0,
    "vz": 1.0,
    "hip_rate": 0.01,
    "pitch_rate": 10.0,
    "accel": 1e-4,
    "force_rate": 1.0,
    "time_step": 1.0,
    "foothold": 1e3,
}


def weights_for(problem) -> dict:
    base = PAPER_WEIGHTS if problem.options.cost == "paper" else SHAPED_WEIGHTS
    w = dict(base)
    unknown = set(problem.options.weights) - set(SHAPED_WEIGHTS)
    if unknown:
        from footfall.errors import ParameterError

        raise ParameterError(
            f"unknown cost weights {sorted(unknown)}; known: {', '.join(SHAPED_WEIGHTS)}"
        )
    w.update(problem.options.weights)
    return w


def add_cost(problem) -> list:
    w = weights_for(problem)
    kin, prog, V, N, nq = problem.kin, problem.prog, problem.vars, problem.N, problem.nq
    robot = problem.robot
    hips = [robot.index(f"{f.hip_joint}_q") for f in robot.feet]
    c1, c2 = np.zeros(nq), np.zeros(nq)
    c1[kin.base_z_index] = w.get("z", 0.0)
    c1[kin.pitch_index] = w.get("pitch", 0.0)
    c1[hips] = w.get("hip", 0.0)
    c2[kin.base_z_index] = w.get("vz", 0.0)
    c2[kin.pitch_index] = w.get("pitch_rate", 0.0)
    c2[hips] = w.get("hip_rate", 0.0)
    q0 = robot.nominal_q()
    out = []
    for n in range(N):
        # Drake's QuadraticErrorCost is (x - x0)' Q (x - x0); the paper's has no 1/2.
        out.append(prog.AddQuadraticErrorCost(np.diag(c1), q0, V.q[n]))
        out.append(prog.AddQuadraticErrorCost(np.diag(c2), np.zeros(nq), V.v[n]))
    acc = w.get("accel", 0.0)
    if acc > 0:
        h0 = problem.T / (N - 1)
        D = np.hstack([np.eye(nq), -np.eye(nq)]) / h0
        Q = acc * D.T @ D
        for n in range(N - 1):
            out.append(
                prog.AddQuadraticCost(
                    2 * Q, np.zeros(2 * nq), np.concatenate([V.v[n + 1], V.v[n]]), is_convex=True
                )
            )
    fr = w.get("force_rate", 0.0)
    if fr > 0:
        D = np.hstack([np.eye(2), -np.eye(2)])
        Q = fr * D.T @ D
        for i in range(len(robot.feet)):
            for n in range(N - 2):
                out.append(
                    prog.AddQuadraticCost(
                        2 * Q,
                        np.zeros(4),
                        np.concatenate([V.f[i, n + 1], V.f[i, n]]),
                        is_convex=True,
                    )
                )
    wf = w.get("foothold", 0.0)
    if wf > 0 and problem.foothold_mode == "target" and problem.targets is not None:
        for i in range(len(robot.feet)):
            for n in range(N):
                target = problem.targets[i, n]
                if problem.stance[i, n] and np.isfinite(target):
                    Q = np.array([[wf]])
                    out.append(prog.AddQuadraticErrorCost(Q, [target], V.r[i, n, :1]))
    wt = w.get("time_step", 0.0)
    if wt > 0:
        h0 = problem.T / (N - 1)
        out.append(prog.AddQuadraticErrorCost(np.eye(N - 1) * wt / h0**2, np.full(N - 1, h0), V.h))
    return out
