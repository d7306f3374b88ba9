"""Study (not a product test): why the 0.2 m-stride rigid walk of the straight-leg
robot falls in simulation. Measured on the SNOPT plans of sessions 3-8: its
back foot unloads more than 10 ms before the planned lift-off, where the hip
outruns sqrt(g L). On the IPOPT plan of 2026-12-20 the hip still outruns the
limit (by 42% of g L) but the foot unloads 9 ms early, so the 10 ms figure
below no longer holds; see lab/notebook.md. Run with
``python -m pytest lab/tests``.
"""

from __future__ import annotations

import numpy as np
import pytest

import footfall
import footfall.sim as fs
from footfall.nlp import GaitProblem, NlpOptions
from footfall.nlp.guess import guess_from_plan

G = 9.81  # [m/s^2]
LEG = 0.1  # [m] hip axis to contact point


def hip_velocity(q, v, sign: float) -> np.ndarray:
    """World (x, z) velocity of the front (+1) or back (-1) hip, 0.101 m from
    the base origin along the body [m/s]."""
    th, w = q[2], v[2]
    return np.array([v[0] - sign * 0.101 * np.sin(th) * w, v[1] + sign * 0.101 * np.cos(th) * w])


@pytest.mark.slow
def test_rigid_walk_back_foot_unloads_where_the_hip_outruns_sqrt_gL():
    """The physical outcome behind the walk's falls: the planned 0.4 m/s,
    0.2 m-stride rigid walk breaks the limit at its back foot's last stance
    knot, and in simulation that foot's normal force vanishes more than 10 ms
    before the planned lift-off, at a moment when |v_hip|^2 / L > g cos(tilt)."""
    gait = footfall.get_gait("rigid-walk")
    plan = footfall.plan(gait)
    prob = GaitProblem(gait, options=NlpOptions.for_gait(gait, stance_hip_speed=1.0))
    back = plan.feet[1].in_stance
    lift = int(np.flatnonzero(back[:-1] & ~back[1:])[0])  # last stance knot before the swing
    # the hip outruns the limit clearly (by 42% of g L on the IPOPT plan)
    assert prob.segment_values(guess_from_plan(prob, plan))["hip_speed"][lift, 1] > 0.2
    r = fs.simulate(plan, strides=1)
    t, fz = r.log.t, r.log.foot_force[:, 1, 2]
    # the step at which the back foot last went unloaded (< 1 N) before its planned lift-off
    loaded = np.flatnonzero((t < plan.t[lift]) & (fz >= 1.0))
    k = int(loaded[-1]) + 1
    assert t[k] < plan.t[lift] - 0.01
    vh = hip_velocity(r.log.q[k], r.log.v[k], -1.0)
    tilt = r.log.q[k, 4] + r.log.q[k, 2]
    assert vh @ vh / LEG > G * np.cos(tilt)
