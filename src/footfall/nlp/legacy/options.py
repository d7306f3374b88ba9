"""Settings of the fixed-mode NLP that are not part of the gait."""

from __future__ import annotations

from dataclasses import dataclass, field

from footfall.errors import ParameterError

COSTS = ("shaped", "paper")
KINEMATICS = ("symbolic", "planar", "drake")
FORCE_GATINGS = ("start", "both")


@dataclass(frozen=True)
class NlpOptions:
    """Formulation settings.

    Attributes:
        cost: "shaped" (default: the paper's cost plus pitch, pitch-rate and
            smoothness terms, see :mod:`footfall.nlp.costs`) or "paper"
            (exactly eq. (5)).
        min_com_height: lower bound on COM z [m]. The paper uses 0.08, but on
            this robot the legs (34% of the mass) put the COM 1.7 cm below the
            hips, so 0.08 holds the hips at >= 0.097 m, stance feet within
            +-0.024 m of them, and the 0.2 m walk becomes infeasible without
            rocking the body (measured: SNOPT info 13). 0.07 keeps the hips
            near 0.087 m, the geometry the paper's bound was meant to give.
        body_clearance: margin between the body box and the ground [m].
        max_force: normal-force bound as a multiple of m g (eq. 8 uses 4).
        step_bounds: (low, high) multiples of T/(N-1) for each time step h[n].
        duration_bounds: (low, high) multiples of T for sum(h).
        forward_velocity_nonnegative: keep COMdot_x >= 0 (eq. 15).
        kinematics: how the nonlinear rows (kinematics, hip torques, stance
            hip speed) are evaluated. "symbolic" (default): the planar
            kinematics model written as Drake symbolic expressions, which Drake
            evaluates and differentiates in C++ with no Python call during the
            solve; "planar": the same model in Python closures with
            hand-written Jacobians; "drake": Drake's AutoDiff MultibodyPlant
            in a Python closure per knot (the straightforward way, any robot,
            slowest). All three give the same rows to rounding; SNOPT's path,
            and so the local optimum it finds, can differ with that rounding.
        force_gating: when a foot may push over interval n (knots n to n+1):
            "start" (default, the paper's eq. (8)): if it is in stance at knot
            n; "both": if it is in stance at knots n and n+1. With "start" the
            ground may push on a foot over the interval in which it rises,
            which rigid contact cannot do (the checker reports that impulse as
            ``liftoff_impulse``); "both" forbids it. Measured with "both": the
            shipped gaits are infeasible (SNOPT info 13); a walk with double
            support at both hand-overs solves up to 0.3 m/s (0.15 m stride,
            min_com_height 0.06).
        touchdown_speed: if set, a landing foot's velocity at its touchdown
            knot, per axis, is at most this [m/s] (None: free; measured on the
            rigid walk: 0.85 m/s, which the simulation meets as an impact).
        stance_hip_speed: if set (a fraction c <= 1 [-]), at every stance knot the
            stance hip's speed satisfies |v_hip|^2 <= c g L cos(leg tilt): a
            rigid leg of length L cannot pull its hip round the top of its
            arc (None: unconstrained, the paper's formulation). Measured with
            c = 1: no rigid-contact walk at 0.4 m/s / 0.2 m stride and no run
            at 0.5 m/s / 0.25 m solves (N = 21); see ``tests/test_sim_limits.py``.
        effort_fraction: the hip torques of the plan stay within this
            fraction of the URDF effort limit [-] (1: the full limit; less
            leaves the tracking controller headroom).
        velocity_fraction: the same for the hip joints' velocity limits [-].
        scale_time_steps: let SNOPT see each time step as h / (T/(N-1)),
            O(1) like the other variables, through Drake's variable scaling
            (values stay in seconds; IPOPT does not take it). Measured on 24
            variants of walk, run, bound and pronk: the median solve 1.3x
            faster, faster in 18 of 24. It changes which local optimum SNOPT
            finds, and the rigid walks' presets turn it off: with it, the
            0.1 m/s amble and the shuffle fall in simulation (measured).
        weights: overrides of the cost weights, see :mod:`footfall.nlp.costs`.
    """

    cost: str = "shaped"
    min_com_height: float = 0.07
    body_clearance: float = 0.0
    max_force: float = 4.0
    step_bounds: tuple[float, float] = (0.5, 2.0)
    duration_bounds: tuple[float, float] = (0.9, 1.1)
    forward_velocity_nonnegative: bool = True
    kinematics: str = "symbolic"
    force_gating: str = "start"
    touchdown_speed: float | None = None
    stance_hip_speed: float | None = None
    effort_fraction: float = 1.0
    velocity_fraction: float = 1.0
    scale_time_steps: bool = True
    weights: dict = field(default_factory=dict)

    @classmethod
    def for_gait(cls, gait, **overrides) -> NlpOptions:
        """The options a gait asks for (``Gait.nlp_options``), then ``overrides``."""
        return cls(**{**getattr(gait, "nlp_options", {}), **overrides})

    def __post_init__(self):
        if self.cost not in COSTS:
            raise ParameterError(f"unknown cost {self.cost!r}; choose one of {', '.join(COSTS)}")
        if self.kinematics not in KINEMATICS:
            raise ParameterError(
                f"unknown kinematics {self.kinematics!r}; choose one of {', '.join(KINEMATICS)}"
            )
        if self.force_gating not in FORCE_GATINGS:
            raise ParameterError(
                f"unknown force_gating {self.force_gating!r}; choose one of "
                f"{', '.join(FORCE_GATINGS)}"
            )
        if self.touchdown_speed is not None and not self.touchdown_speed > 0:
            raise ParameterError(
                f"touchdown_speed must be positive [m/s] or None, got {self.touchdown_speed}"
            )
        if self.stance_hip_speed is not None and not 0 < self.stance_hip_speed <= 1:
            raise ParameterError(
                "stance_hip_speed must be a fraction in (0, 1] or None, "
                f"got {self.stance_hip_speed}"
            )
        for name in ("effort_fraction", "velocity_fraction"):
            value = getattr(self, name)
            if not 0 < value <= 1:
                raise ParameterError(f"{name} must be in (0, 1], got {value}")
        lo, hi = self.step_bounds
        if not 0 < lo <= 1 <= hi:
            raise ParameterError(
                f"step_bounds must satisfy 0 < low <= 1 <= high, got {self.step_bounds}"
            )
        lo, hi = self.duration_bounds
        if not 0 < lo <= 1 <= hi:
            raise ParameterError(
                f"duration_bounds must satisfy 0 < low <= 1 <= high, got {self.duration_bounds}"
            )
        if self.max_force <= 0:
            raise ParameterError(
                f"max_force must be positive (multiples of m g), got {self.max_force}"
            )
