"""Why the 0.2 m-stride walk falls in simulation: a straight 0.1 m leg cannot
carry its hip over the top faster than sqrt(g L) ~ 0.99 m/s.

A rigid leg of length L pinned at its foot moves its hip on a circle; at hip
speed |v| that takes a centripetal acceleration |v|^2 / L towards the foot,
and only gravity (g cos of the leg's tilt) can supply it: the ground does
not pull. ``NlpOptions(stance_hip_speed=c)`` imposes |v_hip|^2 <= c g L
cos(tilt) at the stance knots. The planner's 0.4 m/s, 0.2 m-stride
rigid-contact walk breaks it near its mid hand-over (the hip reaches
1.2-1.4 m/s there), and the simulated stance foot unloads before its
planned lift-off, which is the start of every fall measured on it.
"""

from __future__ import annotations

import numpy as np
import pytest

import footfall
import footfall.sim as fs
from footfall.errors import ParameterError, SolveFailedError
from footfall.nlp import GaitProblem, NlpOptions
from footfall.nlp.problem import _StanceHipSpeedConstraint

G = 9.81  # [m/s^2]
LEG = 0.1  # [m] hip axis to contact point


@pytest.fixture(scope="module")
def problem():
    gait = footfall.get_gait("rigid-walk")
    return GaitProblem(gait, options=NlpOptions.for_gait(gait, stance_hip_speed=1.0))


def hip_velocity(q, v, sign: float) -> np.ndarray:
    """World (x, z) velocity of the front (+1) or back (-1) hip, 0.101 m from
    the base origin along the body [m/s]."""
    th, w = q[2], v[2]
    return np.array([v[0] - sign * 0.101 * np.sin(th) * w, v[1] + sign * 0.101 * np.cos(th) * w])


def test_stance_hip_speed_row_is_the_centripetal_limit(problem):
    ev = _StanceHipSpeedConstraint(problem, 1, 1.0)  # the back foot
    # leg straight down, body level, base moving forward at 0.99 m/s = sqrt(g L)
    q = np.array([0.0, 0.1, 0.0, 0.0, 0.0])
    v = np.array([np.sqrt(G * LEG), 0.0, 0.0, 0.0, 0.0])
    assert ev(np.concatenate([q, v]))[0] == pytest.approx(0.0, abs=1e-9)
    # a tilted leg and a pitching body: |v_hip|^2 / (g L) - cos(tilt)
    q = np.array([0.02, 0.08, 0.1, 0.3, -0.4])
    v = np.array([0.5, -0.2, 2.0, 3.0, -4.0])
    vh = hip_velocity(q, v, -1.0)
    want = vh @ vh / (G * LEG) - np.cos(-0.4 + 0.1)
    assert ev(np.concatenate([q, v]))[0] == pytest.approx(want, rel=1e-6)


def test_stance_hip_speed_gradient_matches_finite_differences(problem):
    from pydrake.autodiffutils import ExtractGradient, InitializeAutoDiff

    ev = _StanceHipSpeedConstraint(problem, 0, 0.8)
    z = np.array([0.01, 0.09, -0.05, 0.2, 0.4, 0.6, 0.1, -1.5, 5.0, 2.0])
    grad = ExtractGradient(ev(InitializeAutoDiff(z).ravel()))[0]
    fd = [(ev(z + 1e-7 * e)[0] - ev(z - 1e-7 * e)[0]) / 2e-7 for e in np.eye(len(z))]
    np.testing.assert_allclose(grad, fd, atol=1e-5)


def test_the_limit_binds_only_on_stance_knots_whose_interval_is_stance(problem):
    rows = [
        b
        for b in problem.bindings["stance"]
        if "stance_hip_speed" in b.evaluator().get_description()
    ]
    S = problem.stance
    N = problem.N
    expected = sum(
        1 for i in range(S.shape[0]) for n in range(N) if S[i, n] and S[i, (n - 1) if n else N - 2]
    )
    assert len(rows) == expected > 0


@pytest.mark.parametrize(
    "field, value",
    [
        ("stance_hip_speed", 0.0),
        ("stance_hip_speed", 1.5),
        ("effort_fraction", 0.0),
        ("velocity_fraction", 1.2),
    ],
)
def test_limit_options_are_checked(field, value):
    with pytest.raises(ParameterError, match=field):
        NlpOptions(**{field: value})


@pytest.mark.slow
def test_rigid_walk_back_foot_unloads_where_the_hip_outruns_sqrt_gL():
    """The physical outcome behind the walk's falls: the planned 0.4 m/s,
    0.2 m-stride rigid walk breaks the limit at its back foot's last stance
    knot, and in simulation that foot's normal force vanishes more than 10 ms
    before the planned lift-off, at a moment when |v_hip|^2 / L > g cos(tilt)."""
    gait = footfall.get_gait("rigid-walk")
    plan = footfall.plan(gait)
    prob = GaitProblem(gait, options=NlpOptions.for_gait(gait))
    back = plan.feet[1].in_stance
    lift = int(np.flatnonzero(back[:-1] & ~back[1:])[0])  # last stance knot before the swing
    ev = _StanceHipSpeedConstraint(prob, 1, 1.0)
    assert ev(np.concatenate([plan.q[lift], plan.v[lift]]))[0] > 0.5
    r = fs.simulate(plan, strides=1)
    t, fz = r.log.t, r.log.foot_force[:, 1, 2]
    # the step at which the back foot last went unloaded (< 1 N) before its planned lift-off
    loaded = np.flatnonzero((t < plan.t[lift]) & (fz >= 1.0))
    k = int(loaded[-1]) + 1
    assert t[k] < plan.t[lift] - 0.01
    vh = hip_velocity(r.log.q[k], r.log.v[k], -1.0)
    tilt = r.log.q[k, 4] + r.log.q[k, 2]
    assert vh @ vh / LEG > G * np.cos(tilt)


@pytest.mark.slow
def test_with_the_limit_the_rigid_walk_is_infeasible():
    """Measured: 6 walk schedules at 0.4 m/s and 0.2 m stride (and 36 run
    schedules at 0.5 m/s and 0.25 m) all fail with the limit imposed."""
    gait = footfall.get_gait("rigid-walk")
    with pytest.raises(SolveFailedError):
        footfall.plan(gait, options=NlpOptions.for_gait(gait, stance_hip_speed=1.0))
