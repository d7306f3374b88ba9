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
from footfall.errors import ParameterError, SolveFailedError
from footfall.nlp import GaitProblem, NlpOptions

G = 9.81  # [m/s^2]
LEG = 0.1  # [m] hip axis to contact point


@pytest.fixture(scope="module")
def problem():
    gait = footfall.get_gait("rigid-walk")
    return GaitProblem(gait, options=NlpOptions.for_gait(gait, stance_hip_speed=1.0))


def hip_speed_row(problem, q, v, knot: int = 5) -> np.ndarray:
    """The stance-hip-speed rows (one per foot) at a state placed at `knot`."""
    x = problem.initial_guess()
    x[problem.vars.q[knot]] = q
    x[problem.vars.v[knot]] = v
    return problem.segment_values(x)["hip_speed"][knot]


def test_stance_hip_speed_row_is_the_centripetal_limit(problem):
    # leg straight down, body level, base moving forward at 0.99 m/s = sqrt(g L)
    q = np.array([0.0, 0.1, 0.0, 0.0, 0.0])
    v = np.array([np.sqrt(G * LEG), 0.0, 0.0, 0.0, 0.0])
    assert hip_speed_row(problem, q, v)[1] == pytest.approx(0.0, abs=1e-12)
    # faster than sqrt(g L), or a tilted leg at that speed, breaks the limit
    assert hip_speed_row(problem, q, 1.1 * v)[1] > 0
    q_tilted = q.copy()
    q_tilted[4] = 0.4
    q_tilted[1] = LEG * np.cos(0.4)
    assert hip_speed_row(problem, q_tilted, v)[1] > 0
    assert hip_speed_row(problem, q, 0.9 * v)[1] < 0


def test_the_limit_binds_only_on_stance_knots_whose_interval_is_stance(problem):
    rows = problem._segments["hip_speed"]
    bounded = np.isfinite(problem.ubg[rows])  # [knots, feet]
    S = problem.stance
    N = problem.N
    expected = np.array(
        [[S[i, n] and S[i, (n - 1) if n else N - 2] for i in range(S.shape[0])] for n in range(N)]
    )
    np.testing.assert_array_equal(bounded, expected)
    assert bounded.any()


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
def test_with_the_limit_the_rigid_walk_is_infeasible():
    """Measured: 6 walk schedules at 0.4 m/s and 0.2 m stride (and 36 run
    schedules at 0.5 m/s and 0.25 m) all fail with the limit imposed."""
    gait = footfall.get_gait("rigid-walk")
    with pytest.raises(SolveFailedError):
        footfall.plan(gait, options=NlpOptions.for_gait(gait, stance_hip_speed=1.0))
