"""Run a plan in Drake's physics with contact and a tracking controller.

plan -> Reference (K strides, interpolated) -> discrete MultibodyPlant with
ground from plan.terrain -> controller (time-varying LQR, feed-forward +
PD, or PD on plans re-made from the measured state at every knot) ->
per-step log -> metrics, sim.json (and, from :mod:`footfall.viz`, the HTML
animation and the tracking plot)

Modules: :mod:`~footfall.sim.reference` (the plan in continuous time),
:mod:`~footfall.sim.base` (where a planar or free base is in q and v),
:mod:`~footfall.sim.plant` (the world), :mod:`~footfall.sim.model` (the
controllers' robot model), one module per controller with its gains
(:mod:`~footfall.sim.lqr`, :mod:`~footfall.sim.pd`, :mod:`~footfall.sim.mpc`),
:mod:`~footfall.sim.run` (diagram, start state, recording),
:mod:`~footfall.sim.metrics` and :mod:`~footfall.sim.result`.

>>> import footfall, footfall.sim
>>> result = footfall.sim.simulate(footfall.plan("walk"), strides=5)   # doctest: +SKIP
>>> result.fell, round(result.metrics.speed_ratio, 2)                 # doctest: +SKIP
"""

from __future__ import annotations

from pathlib import Path

from footfall.plan import Plan
from footfall.sim.lqr import LqrGains
from footfall.sim.metrics import SimMetrics
from footfall.sim.mpc import MpcGains
from footfall.sim.pd import PdGains
from footfall.sim.plant import CONTACT_MODELS
from footfall.sim.reference import Reference, make_reference, standing_plan
from footfall.sim.result import SimResult
from footfall.sim.run import CONTROLLERS, FallCriteria, Push, SensorNoise

__all__ = [
    "CONTACT_MODELS",
    "CONTROLLERS",
    "FallCriteria",
    "LqrGains",
    "MpcGains",
    "PdGains",
    "Push",
    "Reference",
    "SensorNoise",
    "SimMetrics",
    "SimResult",
    "make_reference",
    "run_and_save",
    "simulate",
    "standing_plan",
]


def simulate(
    plan: Plan,
    strides: int | None = None,
    contact: str = "point",
    push: Push | tuple[float, float] | None = None,
    friction: float | None = None,
    mass_error: float = 0.0,
    *,
    friction_scale: float | None = None,
    **options,
) -> SimResult:
    """Simulate ``plan`` in Drake and measure how well the robot follows it.

    Args:
        plan: a footfall plan (periodic plans are repeated; a mirrored half
            stride as its whole stride, :meth:`footfall.plan.Plan.whole_stride`).
        strides: number of cycles K (default 5 for a periodic plan, 1 otherwise;
            a mirrored plan's cycle is its whole stride).
        contact: "point" or "hydroelastic" (rigid ground, compliant feet).
        push: (time [s], impulse [N s]) -- a horizontal push on the body,
            forward if positive, spread over 0.01 s; or a :class:`Push`.
        friction: the simulated Coulomb mu [-] (default: the plan's mu).
        friction_scale: or the simulated mu as a multiple of the plan's [-]
            (not with ``friction``). The controller still assumes the plan's mu.
        mass_error: fractional error of every link's mass and inertia in the
            simulated robot (0.1 = 10 % heavier than the controller believes).

    Keyword-only options (their defaults live in :func:`footfall.sim.run.run`):
        controller: the robot's (``Robot.controller``, the default), or
            "lqr" (time-varying LQR around the plan,
            impact invariant, see :mod:`footfall.sim.lqr`), "pd"
            (inverse-dynamics feed-forward + joint PD, :mod:`footfall.sim.pd`)
            or "mpc" (joint PD on plans re-made from the measured state at
            every knot, :mod:`footfall.sim.mpc`; NLP plans with trapezoidal integration).
        gains: the controller's gains: :class:`LqrGains`,
            :class:`PdGains` or :class:`MpcGains` (default: that class's
            defaults); gains of another controller are refused.
        time_step: discrete plant step [s].
        discrete_approximation: "lagged" or "sap" (both honour actuator gains).
        fall: fall criteria (see :class:`FallCriteria`).
        settle: extra simulated time after the reference ends [s] (the last
            reference state is held; "mpc" goes on re-planning).
        stop_on_fall: stop the run when the robot falls.
        control_period: the LQR's update period [s] (the torque is
            held in between).
        actuation_delay: "mpc" only: each re-plan reaches the actuators this
            long after the state it starts from was measured [s] (the last
            one's commands run on meanwhile).
        sensor_noise: "mpc" only: a :class:`SensorNoise` on the state each
            re-plan starts from.

    Returns:
        :class:`SimResult` with ``metrics`` (:class:`SimMetrics`) and the per-step ``log``.
    """
    from footfall.sim.metrics import compute_metrics
    from footfall.sim.model import RobotModel
    from footfall.sim.run import run

    ref, log, info = run(
        plan,
        strides=strides,
        contact=contact,
        push=push,
        friction=friction,
        friction_scale=friction_scale,
        mass_error=mass_error,
        **options,
    )
    metrics = compute_metrics(ref, log, info, RobotModel(plan.robot_model()))
    # the plan the reference repeats (a mirrored half stride's whole stride)
    return SimResult(plan=ref.plan, reference=ref, log=log, info=info, metrics=metrics)


def run_and_save(
    plan: Plan,
    out_dir: str | Path,
    *,
    html: bool = True,
    plots: bool = True,
    **options,
) -> SimResult:
    """Simulate and write the outputs into ``out_dir``:

    * ``sim.json`` -- metrics and the simulated trajectory,
    * ``sim.html`` -- a self-contained Meshcat animation with contact forces,
    * ``sim_tracking.png`` -- planned against simulated motion and forces.

    ``options`` are those of :func:`simulate`. Returns the :class:`SimResult`;
    its ``files`` lists what was written.
    """
    out = Path(out_dir)
    result = simulate(plan, **options)
    out.mkdir(parents=True, exist_ok=True)
    result.files.append(result.save(out / "sim.json"))
    if plots:
        from footfall.viz.tracking import plot_tracking

        result.files.append(plot_tracking(result, out / "sim_tracking.png"))
    if html:
        from footfall.viz.animation import save_sim_animation

        result.files.append(save_sim_animation(result, out / "sim.html"))
    return result
