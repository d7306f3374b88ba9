"""Each controller's gains, and the run's settings: validated, reachable
(API and CLI), and each one changing what the simulated robot does in the way
its doc says.

The physical tests push a short standing plan (0.3 s, repeated 3 times) with
0.5 N s forward at 0.3 s and compare a gain against its default.
"""

from __future__ import annotations

import numpy as np
import pytest

import footfall.sim as fs
from footfall.cli import main
from footfall.errors import ParameterError
from footfall.sim.lqr import PlanLQR
from footfall.sim.model import RobotModel
from footfall.sim.reference import make_reference, standing_plan


@pytest.fixture(scope="module")
def stand():
    return standing_plan(duration=0.3, knots=4)


def pushed(plan, **options):
    return fs.simulate(plan, strides=3, push=(0.3, 0.5), **options)


def peak_torque(r) -> float:
    return max(t["peak"] for t in r.metrics.torque.values())  # [N m]


LQR_PERIOD = 4e-3  # [s] the LQR tests' control period: half the gain-table steps of the default


@pytest.fixture(scope="module")
def lqr_default(stand):
    return pushed(stand, control_period=LQR_PERIOD)


# ------------------------------------------------------------- validation
@pytest.mark.parametrize(
    "make, field",
    [
        (lambda: fs.LqrGains(r=0.0), "r"),
        (lambda: fs.LqrGains(base_q=(1.0, -1.0, 1.0)), "base_q"),
        (lambda: fs.LqrGains(base_qd="fast"), "base_qd"),
        (lambda: fs.LqrGains(joint_q=(1.0, 2.0)), "joint_q"),
        (lambda: fs.LqrGains(joint_qd=-0.1), "joint_qd"),
        (lambda: fs.LqrGains(touch_height=0.01), "release_height"),
        (lambda: fs.LqrGains(release_height=float("nan")), "release_height"),
        (lambda: fs.MpcGains(track=-1.0), "track"),
        (lambda: fs.MpcGains(track_x=float("inf")), "track_x"),
        (lambda: fs.PdGains(kp=-5.0), "kp"),
        (lambda: fs.PdGains(kd=True), "kd"),
    ],
)
def test_bad_gains_are_refused_with_the_field_named(make, field):
    with pytest.raises(ParameterError, match=field):
        make()


def test_gains_of_another_controller_are_refused(stand):
    with pytest.raises(ParameterError, match="takes PdGains.*controller='lqr'"):
        fs.simulate(stand, controller="pd", gains=fs.LqrGains())
    with pytest.raises(ParameterError, match="takes PdGains"):
        fs.simulate(stand, controller="pd", gains={"kp": 3.0})


def test_lqr_weights_fit_any_planar_robot():
    """The base's three weights, then one per joint, one per actuator: the
    shipped robot's 2 hips and the knee robot's 4 joints alike."""
    g = fs.LqrGains(base_q=(1.0, 2.0, 3.0), joint_q=4.0, base_qd=(5.0, 6.0, 7.0), joint_qd=8.0)
    q, qd, r = g.weights(5, 2)
    assert q.tolist() == [1, 2, 3, 4, 4] and qd.tolist() == [5, 6, 7, 8, 8] and r.tolist() == [1, 1]
    q, qd, r = g.weights(7, 4)
    assert q.tolist() == [1, 2, 3, 4, 4, 4, 4] and len(qd) == 7 and r.tolist() == [1] * 4


def test_gains_from_text_name_value_pairs():
    g = fs.LqrGains.from_text(["joint_q=100", "base_qd=1,2,3", "touch-height=0"])
    assert g == fs.LqrGains(joint_q=100.0, base_qd=(1.0, 2.0, 3.0), touch_height=0.0)
    assert fs.LqrGains.from_text([]) == fs.LqrGains()
    with pytest.raises(ParameterError, match="r, touch_height, release_height"):
        fs.LqrGains.from_text(["touch=0"])
    with pytest.raises(ParameterError, match="not a number"):
        fs.PdGains.from_text(["kp=stiff"])
    with pytest.raises(ParameterError, match="takes one number"):
        fs.PdGains.from_text(["kp=1,2"])


# ------------------------------------------------------------------- LQR
def test_lqr_weights_trade_torque_against_tracking(stand, lqr_default):
    """Scaling all three weights together is the same cost, so the same
    controller; a heavier torque weight lowers the peak torque, heavier
    position weights raise it, heavier velocity weights slow the body."""
    d = fs.LqrGains()
    heavier_q = {"base_q": tuple(10 * w for w in d.base_q), "joint_q": 10 * d.joint_q}
    heavier_qd = {"base_qd": tuple(10 * w for w in d.base_qd), "joint_qd": 10 * d.joint_qd}

    def run(**gains):
        return pushed(stand, gains=fs.LqrGains(**gains), control_period=LQR_PERIOD)

    same = run(**heavier_q, **heavier_qd, r=10.0)
    np.testing.assert_allclose(same.log.q, lqr_default.log.q, atol=1e-9)
    base_u = peak_torque(lqr_default)
    assert peak_torque(run(r=10.0)) < 0.8 * base_u
    assert peak_torque(run(**heavier_q)) > 1.1 * base_u
    slow = run(**heavier_qd)
    assert slow.log.v[:, 0].max() < 0.8 * lqr_default.log.v[:, 0].max()  # [m/s]


def test_lqr_touch_and_release_heights_are_the_contact_hysteresis(stand, lqr_default):
    """A foot counts as pinned below the touch height and stays pinned up to
    the release height (the standing plan's feet are planned in stance)."""
    model = RobotModel(_robot())
    ref = make_reference(stand, 1)

    def modes(gains, heights):
        lqr = PlanLQR(model, ref, gains, LQR_PERIOD, delay=1e-3, terrain=stand.terrain)
        out = []
        for z in heights:  # both feet at height z [m] above the flat ground
            d = {"p": [np.array([0.1, 0.0, z]), np.array([-0.1, 0.0, z])]}
            out.append(lqr.contact_mode(0.1, d)[0])
        return out

    heights = [0.0, 4e-3, 6e-3, 4e-3, 1e-3]
    assert modes(fs.LqrGains(), heights) == [True, True, False, False, True]
    wide = fs.LqrGains(touch_height=5e-3, release_height=8e-3)
    assert modes(wide, heights) == [True, True, True, True, True]
    tight = fs.LqrGains(touch_height=0.0, release_height=1e-4)
    assert modes(tight, [0.0, -1e-5, 5e-5, 2e-4, 5e-5]) == [True, True, True, False, False]


def _robot():
    from footfall.robot import get_robot

    return get_robot("planar_littledog")


# -------------------------------------------------------------------- PD
def test_pd_gains_are_the_joint_stiffness_and_damping(stand):
    base = pushed(stand, controller="pd")
    soft = pushed(stand, controller="pd", gains=fs.PdGains(kp=5.0))
    loose = pushed(stand, controller="pd", gains=fs.PdGains(kd=0.1))
    assert soft.log.q[:, 0].max() > 1.15 * base.log.q[:, 0].max()  # [m] pushed further
    assert loose.log.v[:, 0].max() > 1.1 * base.log.v[:, 0].max()  # [m/s] less damped


# ------------------------------------------------------------------- CLI
def test_cli_gain_sets_the_chosen_controllers_gains(stand, tmp_path, capsys):
    path = stand.save(tmp_path / "stand.json")
    out = ["--strides", "1", "--no-animation", "--no-figures", "--out", str(tmp_path / "o")]
    assert main(["simulate", str(path), "--controller", "pd", "--gain", "kp=30", *out]) == 0
    assert "stayed up" in capsys.readouterr().out
    assert main(["simulate", str(path), "--controller", "pd", "--gain", "q=1", *out]) == 2
    err = capsys.readouterr().err
    assert len(err.strip().splitlines()) == 1 and "kp, kd" in err and "Traceback" not in err


# ---------------------------------------------------------- run settings
def test_time_step_and_contact_approximation_set_the_plant(stand):
    coarse = fs.simulate(stand, strides=1, controller="pd", time_step=2e-3)
    assert coarse.info.time_step == 2e-3
    assert np.allclose(np.diff(coarse.log.t), 2e-3)  # one record per plant step [s]
    sap = fs.simulate(
        stand, strides=1, controller="pd", discrete_approximation="sap", push=(0.1, 0.3)
    )
    assert sap.info.discrete_approximation == "sap" and not sap.fell
    assert sap.metrics.torque["front_hip"]["peak"] > 0.1  # [N m]: SAP honours the PD gains
    with pytest.raises(ParameterError, match="TAMSI"):
        fs.simulate(stand, discrete_approximation="tamsi")
    with pytest.raises(ParameterError, match="time step"):
        fs.simulate(stand, time_step=0.1)


def test_control_period_is_the_controllers_update_rate(stand):
    r = fs.simulate(stand, strides=3, controller="lqr", control_period=4e-3)
    assert r.info.control_period == 4e-3
    assert r.metrics.controller_stats["solves"] == pytest.approx(r.metrics.sim_time / 4e-3, abs=2)
    with pytest.raises(ParameterError, match="control period"):
        fs.simulate(stand, control_period=0.5)


def test_fall_criteria_decide_what_counts_as_a_fall(stand):
    standing = fs.simulate(stand, strides=1, controller="pd")
    assert not standing.fell
    low = fs.simulate(stand, strides=1, controller="pd", fall=fs.FallCriteria(min_height=0.2))
    assert low.fell and "body height" in low.metrics.fall_reason
    assert low.metrics.fall_time < 0.01  # [s]: the body stands at about 0.1 m
    pushed_over = pushed(stand, controller="pd", fall=fs.FallCriteria(max_pitch=1e-4))
    assert pushed_over.fell and "pitch" in pushed_over.metrics.fall_reason  # it tips 0.3 mrad
    assert pushed_over.metrics.fall_time > 0.3  # [s] after the push, not before
