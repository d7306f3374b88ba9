"""The result of a simulation: metrics, the simulated trajectory, and the
``sim.json`` file format.

``sim.json`` layout (version 1)::

    format        "footfall-sim"
    version       1
    plan          {gait, method, robot, knots, duration [s], stride [m], friction,
                   terrain (the plan file's form)}
    options       how the run was set up (contact, controller, push, ...)
    metrics       see :class:`footfall.sim.metrics.SimMetrics` (its to_dict)
    trajectory    {t [K] [s], position_names, velocity_names, q [K][nq], v [K][nv],
                   u [K][nu] net actuation [N m], actuator_names,
                   feet: [{name, force [K][3] world [N], hydroelastic [K] bool}],
                   q_ref [K][nq] the reference at the same times}
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np

from footfall.plan import Plan, _jsonable, write_json
from footfall.sim.metrics import SimMetrics, _actuator_names

FORMAT = "footfall-sim"
VERSION = 1


@dataclass
class SimResult:
    """What :func:`footfall.sim.simulate` returns.

    Attributes:
        plan: the simulated plan.
        reference: the K-stride reference the controller tracked.
        log: the per-step record (t, q, v, u, foot forces, contact counts).
        info: the run's set-up and bookkeeping.
        metrics: the numbers (:class:`footfall.sim.metrics.SimMetrics`).
    """

    plan: Plan
    reference: object
    log: object
    info: object
    metrics: SimMetrics
    files: list = field(default_factory=list)  # paths written by run_and_save

    @property
    def fell(self) -> bool:
        return bool(self.metrics.fell)

    @property
    def survived(self) -> bool:
        """Stayed up for the whole reference."""
        return not self.fell

    def summary(self) -> str:
        """A few human-readable lines."""
        m = self.metrics
        tr = m.tracking
        lines = [
            f"{m.controller} controller, contact asked {m.contact_model_asked}, "
            f"ran {m.contact_model_ran} (hydroelastic share {m.hydroelastic_fraction:.2f}), "
            f"{m.strides} strides",
            (f"FELL at {m.fall_time:.3f} s: {m.fall_reason}")
            if m.fell
            else "stayed up"
            + (
                ""
                if m.finished
                else f", but did not finish the reference ({m.sim_time:.3f} of "
                f"{m.planned_time:.3f} s)"
            ),
            f"distance {m.distance:.3f} m in {m.sim_time:.3f} s "
            f"(plan {m.planned_distance:.3f} m"
            f" in {m.planned_time:.3f} s); mean speed {m.mean_speed:.3f} m/s vs plan "
            f"{m.planned_speed:.3f} m/s (ratio {m.speed_ratio:.2f})",
            f"tracking RMS: base position {tr['base_position_rms'] * 1000:.1f} mm, pitch "
            f"{tr['base_pitch_rms']:.3f} rad, joints {tr['joint_rms']:.3f} rad "
            f"(max {tr['joint_max']:.3f} rad)",
            "slip: " + ", ".join(f"{k} {v['distance'] * 1000:.1f} mm" for k, v in m.slip.items()),
            landing_line(m.touchdowns),
            "peak torque: "
            + ", ".join(f"{k} {v['peak']:.2f}/{v['limit']:.1f} N m" for k, v in m.torque.items()),
            f"real-time factor {m.real_time_factor:.2f} ({m.wall_time:.2f} s wall)",
        ]
        res = m.plan_dynamics_residual or {}
        if res.get("torque_required"):
            lines.append(
                "the plan itself (inverse dynamics with its forces) asks for "
                + ", ".join(
                    f"{k} {v:.2f}/{res['torque_limit'][k]:.1f} N m"
                    for k, v in res["torque_required"].items()
                )
                + f"; base residual RMS {res['rms']:.1f} (max {res['max']:.1f}) N or N m"
            )
        return "\n".join(line for line in lines if line)

    def to_dict(self) -> dict:
        ref, log, plan = self.reference, self.log, self.plan
        q_ref = ref.sample(log.t)["q"] if len(log.t) else np.zeros((0, len(plan.position_names)))
        return {
            "format": FORMAT,
            "version": VERSION,
            "plan": {
                "gait": plan.gait.get("name"),
                "method": plan.method,
                "robot": plan.robot,
                "knots": plan.knots,
                "duration": plan.duration,
                "stride": ref.shift,
                "friction": plan.friction,
                "terrain": plan.terrain.to_dict(),
            },
            "options": _jsonable(asdict(self.info)),
            "metrics": _jsonable(self.metrics.to_dict()),
            "trajectory": {
                "t": log.t.tolist(),
                "position_names": list(plan.position_names),
                "velocity_names": list(plan.velocity_names),
                "q": log.q.tolist(),
                "v": log.v.tolist(),
                "u": log.u.tolist(),
                "actuator_names": _actuator_names(self._model()),
                "feet": [
                    {
                        "name": f.name,
                        "force": log.foot_force[:, k, :].tolist(),
                        "hydroelastic": [bool(x) for x in log.foot_hydro[:, k]],
                    }
                    for k, f in enumerate(plan.feet)
                ],
                "q_ref": q_ref.tolist(),
            },
        }

    def _model(self):
        from footfall.sim.model import RobotModel

        return RobotModel(self.plan.robot_model())

    def save(self, path: str | Path) -> Path:
        """Write ``sim.json`` (atomically). Returns the path."""
        path = Path(path)
        write_json(path, self.to_dict(), indent=None)
        return path


def landing_line(td: dict | None) -> str:
    """One line on the planned landings (``SimMetrics.touchdowns``): how many
    happened, and the worst placement and timing; "" if none was planned."""
    if not td or not td["planned"]:
        return ""
    line = f"landings: {td['landed']} of {td['planned']} planned"
    e, d = td["worst_error"], td["worst_delay"]
    if e is not None:
        line += (
            f"; worst placement {1000 * e['error']:+.1f} mm ({e['foot']}, planned at "
            f"{e['planned_time']:.3f} s), worst timing {1000 * d['delay']:+.0f} ms "
            f"({d['foot']}, planned at {d['planned_time']:.3f} s); + is beyond / late"
        )
    return line
