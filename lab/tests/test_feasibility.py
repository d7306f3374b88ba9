"""lab/feasibility.py: what rigid contact cannot deliver of a plan."""

from __future__ import annotations

import numpy as np
import pytest
from feasibility import deficit_summary

import footfall


@pytest.fixture(scope="module")
def plans():
    """The shipped walk and run, and the amble at 0.1 m/s with a 0.05 m stride."""
    return (
        footfall.plan("walk"),
        footfall.plan("run"),
        footfall.plan("amble", speed=0.1, stride=0.05),
    )


def test_liftoff_deficit_of_the_shipped_gaits(plans):
    """What rigid contact cannot deliver, per cycle: with only the feet that
    stay down as contacts, torques within limits and forces in the friction
    cone, the best any controller can do leaves this base impulse unexplained.
    The rigid-contact walk: nothing (its own dynamics residual); the shipped
    walk and run: most of a stride's momentum, all of it in the intervals in
    which a foot lifts off while the plan still has it push.

    Bounds measured on the SNOPT plans of sessions 1-8. On the IPOPT walk of
    2026-12-20 the stance feet take over a little more of the push: the
    deficit is 1.78 N s of 3.98 N s pushed (0.448, under the 0.45 bound), so
    this study test fails there (lab/notebook.md)."""
    walk_plan, run_plan, slow_walk = plans
    ok = deficit_summary(slow_walk)
    assert ok["liftoff"] + ok["other"] < 0.03  # [N s]
    for plan, at_least in ((walk_plan, 1.5), (run_plan, 4.0)):  # [N s]
        s = deficit_summary(plan)
        assert s["liftoff"] > at_least
        assert s["liftoff"] > 10 * s["other"]
        assert s["liftoff"] > 0.4 * s["momentum"]
        # it is what the plan has the lifting feet push (the feet that stay
        # down can take over part of that push, here never more than 60%)
        pushed = sum(np.hypot(*r.planned_lift_impulse) for r in s["intervals"] if r.lifting)
        assert 0.4 * pushed < s["liftoff"] < 1.05 * pushed
