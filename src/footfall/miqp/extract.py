"""Turn a solved crossing program into a :class:`footfall.plan.Plan`."""

from __future__ import annotations

import numpy as np

from footfall.miqp.formulation import Crossing
from footfall.miqp.ik import PlanarIK
from footfall.miqp.solvers import SearchReport
from footfall.plan import FootTrajectory, Plan
from footfall.robot import get_robot


def values(cr: Crossing, x: np.ndarray) -> dict[str, np.ndarray]:
    """The solution's physical quantities as arrays (SI units, side view)."""
    v, N, nf = cr.v, cr.task.knots, len(cr.feet)

    def ev(arr):
        return np.vectorize(lambda e: e.value(x), otypes=[float])(arr)

    fu, tu = cr.bounds["force_unit"], cr.bounds["torque_unit"]
    out = {
        "com": np.column_stack([ev(v["cx"]), ev(v["cz"])]),
        "com_velocity": np.column_stack([ev(v["vx"]), ev(v["vz"])]),
        "pitch": ev(v["theta"]),
        "H": ev(v["H"]),
        "feet": np.stack([np.column_stack([ev(v["rx"][i]), ev(v["rz"][i])]) for i in range(nf)]),
        "contact": ev(v["contact"]),
        "force": fu
        * np.stack(
            [np.column_stack([ev(v["fx"][i]), ev(v["fz"][i])]) for i in range(nf)]
        ),  # [nf, N-1, 2] [N]
        "lambda": fu * ev(v["lam"]),
        "tau_relaxed": tu * ev(v["tau"]),
        "w": tu * ev(v["w"]),
        "zc": ev(v["zc"]),
        "zf": ev(v["zf"]),
    }
    # the true torque of the solution's own forces and positions (eq. 18)
    s = out["feet"][:, : N - 1, :] - out["com"][None, : N - 1, :]
    f = out["force"]
    out["tau_true"] = np.sum(s[..., 0] * f[..., 1] - s[..., 1] * f[..., 0], axis=0)
    out["in_stance"] = out["contact"] > 0.5
    region = np.full((nf, N), -1, dtype=int)
    for i in range(nf):
        for n in range(N):
            j = int(np.argmax(out["zc"][i, :, n]))
            if out["zc"][i, j, n] > 0.5:
                region[i, n] = j
    out["region"] = region
    return out


def to_plan(cr: Crossing, x: np.ndarray, report: SearchReport) -> Plan:
    """Build the plan: base pose and hip angles by IK, forces, schedule,
    the relaxation error per interval and the reach error per knot."""
    task, model = cr.task, cr.model
    robot = get_robot(task.robot)
    val = values(cr, x)
    N, nf, h = task.knots, len(cr.feet), cr.h
    t = h * np.arange(N)
    ik = PlanarIK(robot)
    feet_xz = {f: val["feet"][i] for i, f in enumerate(cr.feet)}
    pose = ik.solve(val["com"], val["pitch"], feet_xz)
    q = pose.q
    v = np.zeros_like(q)
    v[1:] = np.diff(q, axis=0) / h  # q[n+1] = q[n] + h v[n+1], as in the dynamics
    zeros = np.zeros(N)
    feet = []
    for i, foot in enumerate(robot.feet):
        pos = np.column_stack([val["feet"][i, :, 0], zeros, val["feet"][i, :, 1]])
        frc = np.column_stack([val["force"][i, :, 0], np.zeros(N - 1), val["force"][i, :, 1]])
        feet.append(
            FootTrajectory(
                name=foot.name,
                frame=foot.frame,
                point=np.asarray(foot.point, float),
                in_stance=val["in_stance"][i].copy(),
                position=pos,
                force=frc,
                radius=foot.radius,
                rolling=foot.rolling,
            )
        )
    com = np.column_stack([val["com"][:, 0], zeros, val["com"][:, 1]])
    comv = np.column_stack([val["com_velocity"][:, 0], zeros, val["com_velocity"][:, 1]])
    # counter-clockwise H in the side view is -H_y in Drake's world axes
    hw = np.column_stack([zeros, -val["H"], zeros])
    relax_err = np.abs(val["tau_relaxed"] - val["tau_true"])
    viol = cr.prog.violations(x)
    cost_terms = cr.prog.cost_terms(x)
    schedule = ";".join(
        f"{f}={''.join('#' if s else '.' for s in val['in_stance'][i])}"
        for i, f in enumerate(cr.feet)
    )
    regions_used = []
    for i in range(nf):
        row = []
        for n in range(N):
            j = val["region"][i, n]
            row.append(None if j < 0 else cr.contact_source[j])
        regions_used.append(row)
    gait = {
        "name": "cross",
        "planner": "miqp",
        "terrain": cr.terrain.name,
        "start": task.start,
        "goal": task.goal,
        "knots": N,
        "duration": task.total_time,
        "time_step": h,
        "speed": (task.goal - task.start) / task.total_time,
        "stride": task.goal - task.start,
        "period": task.total_time,
        "periodic": False,
        "partitions": task.partitions,
        "friction": task.friction,
        "clearance": task.clearance,
        "feet": list(cr.feet),
        "schedule": schedule,
        "settings": task.to_dict(),
    }
    solver = report.to_dict()
    solver.update(
        {
            "build_time": cr.build_time,
            "cost": float(sum(cost_terms.values())),
            "cost_terms": cost_terms,
            "max_violation": float(max(viol.values())) if viol else 0.0,
            "violations": viol,
            "size": cr.size(),
        }
    )
    extra = {
        "torque_relaxed": val["tau_relaxed"],
        "torque_true": val["tau_true"],
        "torque_relaxation_error": relax_err,
        "torque_relaxation_error_max": float(relax_err.max(initial=0.0)),
        "reach_error": pose.reach_error,
        "reach_error_max": float(pose.reach_error.max(initial=0.0)),
        "leg_shortening": pose.leg_stretch,
        "hip_at_limit": pose.at_limit,
        "ik_com_error_max": float(pose.com_error.max(initial=0.0)),
        "pitch": val["pitch"],
        "contact_region": regions_used,
        "out_of_reach": [
            {"knot": int(n), "foot": cr.feet[i], "error": float(pose.reach_error[n, i])}
            for n in range(N)
            for i in range(nf)
            if pose.reach_error[n, i] > 1e-3
        ],
        "discretization": "semi-implicit Euler: v[n+1] = v[n] + h (sum f[n] / m + g), "
        "c[n+1] = c[n] + h v[n+1]; force[n] acts at feet[n] over interval n",
        "inertia": model.inertia,
    }
    return Plan.for_robot(
        robot,
        t=t,
        q=q,
        v=v,
        feet=feet,
        com=com,
        com_velocity=comv,
        angular_momentum=hw,
        mass=model.mass,
        friction=task.friction,
        clearance=task.clearance,
        periodic=False,
        method="miqp",
        terrain=cr.terrain_dict(),
        gait=gait,
        solver=solver,
        extra=extra,
    )
