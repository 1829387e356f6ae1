"""Unit tests of the strategies ``reactive``, ``stop``, ``none`` and a 1-DOF collision loop."""

import numpy as np
import pytest

from tactile_arm.control.admittance import AdmittanceConfig, AdmittanceRule
from tactile_arm.control.common import CollisionStrategy, ContactInput, Mode
from tactile_arm.control.strategies import (
    ControlStopStrategy, make_strategy, PassThroughStrategy, STRATEGY_NAMES)
from tactile_arm.metrics.collision import collision_metrics

CFG = AdmittanceConfig.paper(n_joints=6, eps_c=0.4, velocity_limit=1.0)
QD_C = np.array([0.2, 0, 0, 0, 0, 0])
Z = np.zeros(6)


def force(f: float) -> ContactInput:
    return ContactInput.from_torque([-0.5 * f, 0, 0, 0, 0, 0], f)


def test_factory_by_name():
    assert isinstance(make_strategy('reactive', CFG), AdmittanceRule)
    assert isinstance(make_strategy('stop', CFG), ControlStopStrategy)
    assert isinstance(make_strategy('none', CFG), PassThroughStrategy)
    for name in STRATEGY_NAMES:
        strategy = make_strategy(name, CFG)
        assert isinstance(strategy, CollisionStrategy)
        assert strategy.name == name and strategy.n_joints == 6
    with pytest.raises(ValueError, match="unknown strategy 'reflex'; choose one of reactive, "
                                         'stop, none'):
        make_strategy('reflex', CFG)
    with pytest.raises(ValueError, match='unknown strategy'):
        make_strategy(None, CFG)
    with pytest.raises(ValueError, match='AdmittanceConfig'):
        make_strategy('stop', {'eps_c': 0.4})


def test_stop_halts_on_contact_and_latches():
    stop = make_strategy('stop', CFG)
    out = stop.update(Z, Z, QD_C, force(0.1), 0.002)
    assert out.mode is Mode.PASS_THROUGH and np.array_equal(out.joint_velocity, QD_C)
    out = stop.update(Z, Z, QD_C, force(0.5), 0.002)
    assert out.mode is Mode.STOPPED and out.engaged and np.all(out.joint_velocity == 0.0)
    assert 'stopped' in out.reason
    for _ in range(100):   # the force is gone, the operator still pushes: stays stopped
        out = stop.update(Z, Z, QD_C, force(0.0), 0.002)
        assert out.mode is Mode.STOPPED and np.all(out.joint_velocity == 0.0)
    assert out.reactive_elapsed == pytest.approx(0.202)
    stop.clear()
    out = stop.update(Z, Z, QD_C, force(0.0), 0.002)
    assert out.mode is Mode.PASS_THROUGH and np.array_equal(out.joint_velocity, QD_C)


def test_none_passes_through_and_limits():
    none = make_strategy('none', CFG)
    out = none.update(Z, Z, QD_C, force(3.0), 0.002)
    assert out.mode is Mode.PASS_THROUGH and not out.engaged
    assert np.array_equal(out.joint_velocity, QD_C) and out.reason == 'contact ignored'
    out = none.update(Z, Z, 5.0 * np.ones(6), force(0.0), 0.002)
    assert np.all(out.joint_velocity == 1.0)


@pytest.mark.parametrize('name', STRATEGY_NAMES)
def test_every_strategy_refuses_non_finite(name):
    strategy = make_strategy(name, CFG)
    for args in ((Z, Z, QD_C, force(float('nan')), 0.002),
                 (Z, Z, np.full(6, np.inf), force(0.0), 0.002),
                 (np.full(6, np.nan), Z, QD_C, force(0.0), 0.002),
                 (Z, Z, QD_C, force(0.0), float('nan'))):
        out = strategy.update(*args)
        assert out.mode is Mode.REFUSED and out.reason
        assert np.all(out.joint_velocity == 0.0)
        assert np.all(np.isfinite(out.external_torque))


def simulate(strategy_name: str, speed: float = 0.2, t_end: float = 3.0, dt: float = 0.002,
             blind_below_threshold: bool = False):
    """1-DOF base joint swinging a soft link into a fixture at l_f = 0.5 m (Sec. IV-B).

    Skin: a linear spring alpha_f = 54.3 N/m (Eq. 5), felt by the gauge; the estimate is the same
    force (or, with ``blind_below_threshold``, zero below 5 mm of depth, the TacLink's dead zone,
    Sec. IV-A); eps_c = alpha_f * 5 mm; the velocity loop is a first-order lag of 10 ms.
    """
    alpha_f, l_f, lag, depth_min = 54.3, 0.5, 0.01, 0.005
    cfg = AdmittanceConfig.paper(n_joints=1, eps_c=alpha_f * depth_min)
    strategy = make_strategy(strategy_name, cfg)
    fixture_angle = 0.1                  # rad at which the skin meets the fixture
    q, qd = 0.0, speed
    ts, gauge, engaged, cmd = [], [], [], []
    for k in range(int(round(t_end / dt))):
        depth = max(0.0, (q - fixture_angle) * l_f)
        f_true = alpha_f * depth
        f_est = 0.0 if blind_below_threshold and depth < depth_min else f_true
        contact = ContactInput.from_wrench([-f_est, 0.0, 0.0], [[l_f], [0.0], [0.0]])
        out = strategy.update([q], [qd], [speed], contact, dt)
        ts.append(k * dt)
        gauge.append(f_true)
        engaged.append(out.engaged)
        cmd.append(out.joint_velocity[0])
        qd += (out.joint_velocity[0] - qd) * (1.0 - np.exp(-dt / lag))
        q += qd * dt
    return collision_metrics(ts, gauge, engaged=engaged), np.array(gauge), np.array(cmd)


def test_collision_loop_reactive_stop_none():
    reactive, f_reactive, cmd = simulate('reactive')
    stop, f_stop, _ = simulate('stop')
    none, f_none, _ = simulate('none')
    # the gauge sees 0.05 N at 0.92 mm of depth: 9.2 ms after the skin meets the fixture at 0.5 s
    for m in (reactive, stop, none):
        assert m.collided and m.onset_time == pytest.approx(0.51, abs=0.0025)
    # the reaction starts at eps_c = 5 mm of depth, 4.1 mm after the onset at 0.1 m/s
    assert reactive.reacted and reactive.reactive_time == pytest.approx(0.041, abs=0.003)
    assert stop.reacted and stop.reactive_time == pytest.approx(reactive.reactive_time)
    assert not none.reacted and np.isnan(none.reactive_time)
    # the reactive arm reverses (Fig. 7c) and the force decays to zero (K = 0: quasi-statically
    # depth' = -alpha_f l_f^2 / c depth, a 0.37 s time constant): Table I's order of magnitude
    assert cmd.min() < 0.0
    assert reactive.recovered and 0.5 < reactive.recovery_time < 1.2
    assert reactive.peak_impact_force < 2.2
    # control stop halts in contact: the force stays; pass-through keeps pushing
    assert not stop.recovered and f_stop[-1] == pytest.approx(stop.peak_impact_force)
    assert not none.recovered and none.peak_impact_force == pytest.approx(f_none.max())
    assert max(reactive.peak_impact_force, stop.peak_impact_force) < none.peak_impact_force


def test_estimate_blind_below_eps_c_leaves_the_arm_resting_in_contact():
    # K = 0: "the robot ultimately becomes stationary when no external torque is applied"
    # (Sec. III-A), so it stops where the estimate vanishes: a sensor that reads 0 below 5 mm
    # leaves about alpha_f * 5 mm = 0.27 N on the gauge, never recovering
    metrics, gauge, _ = simulate('reactive', blind_below_threshold=True)
    assert metrics.reacted and not metrics.recovered
    assert gauge[-1] == pytest.approx(54.3 * 0.005, rel=0.2)
