import numpy as np
import pytest

import footfall


@pytest.fixture(scope="session")
def walk_plan():
    return footfall.plan("walk")


@pytest.fixture(scope="session")
def run_plan():
    return footfall.plan("run")


@pytest.fixture
def rng():
    return np.random.default_rng(7)


@pytest.fixture
def make_metrics():
    """A factory of :class:`footfall.sim.metrics.SimMetrics` for tests that
    judge metrics without simulating: a run that stayed up, finished and
    travelled its planned 0.5 m in 1.7 s; keyword arguments replace fields."""
    from footfall.sim.metrics import SimMetrics

    def make(**fields):
        values = {
            "fell": False,
            "fall_reason": "",
            "fall_time": None,
            "sim_time": 1.7,
            "planned_time": 1.7,
            "strides": 1,
            "distance": 0.5,
            "planned_distance": 0.5,
            "mean_speed": 0.5 / 1.7,
            "planned_speed": 0.5 / 1.7,
            "speed_ratio": 1.0,
            "stride_speeds": [0.5 / 1.7],
            "tracking": {"base_position_rms": 0.004},
            "finished": True,
            "slip": {},
            "touchdowns": {"planned": 0, "landed": 0, "events": []},
            "torque": {},
            "contact_model_asked": "point",
            "contact_model_ran": "point",
            "hydroelastic_fraction": 0.0,
            "body_contact_steps": 0,
            "real_time_factor": 1.0,
            "wall_time": 1.7,
            "controller": "lqr",
            "plan_dynamics_residual": {},
            "controller_stats": {},
        }
        values.update(fields)
        return SimMetrics(**values)

    return make
