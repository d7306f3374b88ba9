"""Settings of the fixed-mode NLP that are not part of the gait.

One default per field, here; a robot (``Robot.nlp_options``) and a gait
(``Gait.nlp_options``) override them by name, and explicit options override
both (:meth:`NlpOptions.for_gait`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from footfall.errors import ParameterError
from footfall.plan import INTEGRATIONS

COSTS = ("shaped", "paper")
FORCE_GATINGS = ("start", "both")
#: The default lower bound on the COM height above the ground [m].
DEFAULT_MIN_COM_HEIGHT = 0.07
#: The body's largest angle about each of its axes [rad] (the default and
#: the most of ``max_tilt``); it keeps the body box's lower corners its
#: lowest points.
MAX_TILT = math.pi / 3


def check_min_com_height(value, leg_length: float = math.inf) -> None:
    """Refuse a ``min_com_height`` outside its one valid range: above 0 m and
    below the robot's longest leg (`leg_length` [m]; any length when the robot
    is not known), where its feet could no longer reach the ground."""
    if not (
        isinstance(value, (int, float))
        and not isinstance(value, bool)
        and math.isfinite(value)
        and 0 < value < leg_length
    ):
        within = (
            f"in (0, {leg_length:g}) m for {leg_length:g} m legs"
            if math.isfinite(leg_length)
            else "a positive number of metres"
        )
        raise ParameterError(
            f"the minimum COM height (min_com_height) must be {within}, got {value!r}"
        )


def longest_leg(robot) -> float:
    """The longest leg of `robot` [m]: the bound :func:`check_min_com_height` uses."""
    return max(f.leg_length for f in robot.feet)


@dataclass(frozen=True)
class NlpOptions:
    """Formulation settings.

    Attributes:
        cost: "shaped" (the paper's cost plus pitch, pitch-rate and smoothness
            terms, see :mod:`footfall.nlp.costs`) or "paper" (exactly eq. (5)).
        min_com_height: lower bound on the COM's height above the lowest
            ground nearby [m], in (0, the robot's longest leg) (the paper:
            0.08, for the hips; on the straight-leg robot the legs put the
            COM 1.7 cm below them).
        body_clearance: margin between the body box and the ground [m].
        max_force: normal-force bound per foot, in m g (eq. (8): 4).
        period_slack: the cycle lasts T (1 +- period_slack) [-]; 0 fixes it
            to T = stride / speed, so a plan moves at the speed asked; the
            paper's eq. (2) allows 0.1.
        force_gating: when a foot may push over interval n (knots n to n+1):
            "start" (the paper's eq. (8)): if it is in stance at knot n;
            "both": if it is in stance at knots n and n+1, what rigid contact
            allows (with "start" the ground may push on a foot over the
            interval in which it rises; the checker reports that impulse as
            ``liftoff_impulse``).
        touchdown_speed: if set, a landing foot arrives at most this fast, per
            axis, over its last swing interval [m/s] (None: free); real
            contact stops a landing foot at once.
        effort_fraction: the joint torques of the plan stay within this
            fraction of the URDF effort limits [-] (1: the full limit; less
            leaves the tracking controller headroom).
        integration: how the knots are read over an interval, one of
            :data:`footfall.plan.INTEGRATIONS`: "backward_euler" (the paper's
            eq. (6)) or "trapezoidal" (velocities linear over the interval:
            the COM then follows each interval's constant force exactly, and
            a landing foot arrives at rest).
        max_tilt: the body's largest angle from level about each of its axes
            [rad], in (0, pi/3] (a planar body's pitch; a free body's roll,
            pitch and yaw, through its quaternion's vector part).
        weights: overrides of the cost weights, see :mod:`footfall.nlp.costs`.
    """

    cost: str = "shaped"
    min_com_height: float = DEFAULT_MIN_COM_HEIGHT
    body_clearance: float = 0.0
    max_force: float = 4.0
    period_slack: float = 0.0
    force_gating: str = "start"
    touchdown_speed: float | None = None
    effort_fraction: float = 1.0
    integration: str = "backward_euler"
    max_tilt: float = MAX_TILT
    weights: dict = field(default_factory=dict)

    @classmethod
    def for_gait(cls, gait, robot=None, **overrides) -> NlpOptions:
        """The options for planning `gait` on `robot`: the robot's defaults
        (``Robot.nlp_options``), then the gait's preset (``Gait.nlp_options``),
        then ``overrides``; ``min_com_height`` is checked against the robot's legs."""
        base = dict(getattr(robot, "nlp_options", {}) or {})
        known = set(cls.__dataclass_fields__)
        merged = {**base, **getattr(gait, "nlp_options", {}), **overrides}
        unknown = sorted(set(merged) - known)
        if unknown:
            raise ParameterError(
                f"unknown NLP options {unknown}; known: {', '.join(sorted(known))}"
            )
        if robot is not None:
            check_min_com_height(
                merged.get("min_com_height", DEFAULT_MIN_COM_HEIGHT), longest_leg(robot)
            )
        return cls(**merged)

    def __post_init__(self):
        if self.cost not in COSTS:
            raise ParameterError(f"unknown cost {self.cost!r}; choose one of {', '.join(COSTS)}")
        if self.force_gating not in FORCE_GATINGS:
            raise ParameterError(
                f"unknown force_gating {self.force_gating!r}; choose one of "
                f"{', '.join(FORCE_GATINGS)}"
            )
        if self.integration not in INTEGRATIONS:
            raise ParameterError(
                f"unknown integration {self.integration!r}; choose one of {', '.join(INTEGRATIONS)}"
            )
        check_min_com_height(self.min_com_height)
        for name, low, high in (
            ("body_clearance", 0.0, math.inf),
            ("period_slack", 0.0, 0.5),
        ):
            value = getattr(self, name)
            if not (isinstance(value, (int, float)) and low <= value <= high):
                raise ParameterError(f"{name} must be a number in [{low}, {high}], got {value!r}")
        if not (isinstance(self.max_force, (int, float)) and self.max_force > 0):
            raise ParameterError(
                f"max_force must be positive (multiples of m g), got {self.max_force!r}"
            )
        if self.touchdown_speed is not None and not self.touchdown_speed > 0:
            raise ParameterError(
                f"touchdown_speed must be positive [m/s] or None, got {self.touchdown_speed}"
            )
        if not (
            isinstance(self.max_tilt, (int, float))
            and not isinstance(self.max_tilt, bool)
            and 0 < self.max_tilt <= MAX_TILT
        ):
            raise ParameterError(
                f"max_tilt must be an angle in (0, {MAX_TILT:.4g}] rad (pi/3), got "
                f"{self.max_tilt!r}"
            )
        if not 0 < self.effort_fraction <= 1:
            raise ParameterError(f"effort_fraction must be in (0, 1], got {self.effort_fraction}")
