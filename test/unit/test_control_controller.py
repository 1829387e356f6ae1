"""The admittance_controller's pure pieces: J_c from the MJCF, the fail-safe, the controller."""

import math

import numpy as np
import pytest

from tactile_arm.control.admittance import AdmittanceConfig
from tactile_arm.control.contact_model import ArmKinematics
from tactile_arm.control.controller import (
    CollisionController, ControllerConfig, FAIL_SAFE, HOLD, WAITING)
from tactile_arm.control.fail_safe import ContactWatchdog, WatchdogConfig
from tactile_arm.control.momentum_observer import MomentumObserver, MomentumObserverConfig
from tactile_arm.sim.world import ArmWorld, WorldConfig

TOWARD = [0.2, 0.0, 0.0, 0.0, 0.0, 0.0]   # joint 1 toward the gauge fixture
AWAY = [-0.2, 0.0, 0.0, 0.0, 0.0, 0.0]
ZERO6 = np.zeros(6)


@pytest.fixture(scope='module')
def stiff_kinematics():
    return ArmKinematics.for_scenario('ur5e_taclink', 'stiff')


@pytest.fixture(scope='module')
def soft_kinematics():
    return ArmKinematics.for_scenario('ur5e_taclink', 'soft')


# --- J_c (Eq. 4) ---------------------------------------------------------------------------

@pytest.mark.parametrize('link', ['stiff', 'soft'])
def test_contact_jacobian_is_the_derivative_of_the_mjcf_kinematics(link, stiff_kinematics,
                                                                    soft_kinematics):
    kin = stiff_kinematics if link == 'stiff' else soft_kinematics
    rng = np.random.default_rng(5)
    local = np.array([0.05, -0.02, 0.13])   # a point on the barrel, in the link's frame
    h = 1e-6
    for _ in range(3):
        q = rng.uniform(-1.5, 1.5, 6)
        kin.set_joint_positions(q)
        x = kin.point_position(local)
        jac = kin.contact_jacobian(q, x)
        fd = np.zeros((3, 6))
        for j in range(6):
            dq = np.zeros(6)
            dq[j] = h
            kin.set_joint_positions(q + dq)
            plus = kin.point_position(local)
            kin.set_joint_positions(q - dq)
            fd[:, j] = (plus - kin.point_position(local)) / (2 * h)
        np.testing.assert_allclose(jac, fd, atol=1e-6)


def test_tau_c_pushes_joint_1_back_with_the_moment_arm_l_f(soft_kinematics):
    world = ArmWorld(WorldConfig(link='soft'))
    for k in range(500):           # into the fixture at 0.2 rad/s
        if k % 2 == 0:
            world.command_velocity(TOWARD)
        world.step()
    force, point = world.contact_summary()
    f = np.linalg.norm(force)
    assert f > 0.4
    tau_c = soft_kinematics.external_torque(world.joint_positions(), force, point)  # Eq. 4
    jac = soft_kinematics.contact_jacobian(world.joint_positions(), point)
    np.testing.assert_allclose(tau_c, jac.T @ force)
    assert tau_c[0] < 0.0                                  # away from the fixture
    assert -tau_c[0] / f == pytest.approx(0.5, abs=0.02)   # l_f = 0.5 m
    np.testing.assert_array_equal(soft_kinematics.external_torque(ZERO6, np.zeros(3), point),
                                  ZERO6)


def test_the_model_refuses_unknown_bodies_and_links():
    with pytest.raises(ValueError, match='not a body'):
        ArmKinematics.for_scenario('ur5e_taclink', 'stiff', contact_body='elbow_pad')
    with pytest.raises(ValueError, match='not moved by the arm joints'):
        ArmKinematics.for_scenario('ur5e_taclink', 'stiff', contact_body='gauge')
    with pytest.raises(ValueError, match='no link'):
        ArmKinematics.for_scenario('ur5e_taclink', 'rubber')


def _observe(world, kin, obs, command, steps):
    worst = 0.0
    for _ in range(steps):
        world.command_velocity(command)
        world.step()
        q, qd = world.joint_positions(), world.joint_velocities()
        mass, bias = kin.dynamics(q, qd)
        out = obs.update(q, qd, world.joint_loads(), 0.001, mass_matrix=mass, bias=bias)
        worst = max(worst, float(np.max(np.abs(out.residual))))
    return out, worst


def test_observer_on_the_model_dynamics_sees_j_c_transpose_f(stiff_kinematics):
    # the tau-observer with M(q) and bias from the controller's model, on the driver's joint
    # loads: quiet in free motion at the speed and acceleration limits of the experiments,
    # J_c^T F in a steady contact (the stiff link, Sec. IV-C)
    kin = stiff_kinematics
    config = MomentumObserverConfig(gain=(50.0,) * 6, threshold=(2.0,) * 6)
    world = ArmWorld(WorldConfig(link='stiff'))
    obs = MomentumObserver(config)
    for command in ([-0.4, 0, 0, 0, 0, 0], [0.0] * 6):   # accelerate, then stop (40 rad/s^2)
        out, worst = _observe(world, kin, obs, command, 250)
        assert worst < 1.5 and not out.detected
    world = ArmWorld(WorldConfig(link='stiff'))
    obs = MomentumObserver(config)
    for _ in range(2000):                                 # slowly into the fixture
        _observe(world, kin, obs, [0.1, 0, 0, 0, 0, 0], 1)
        if np.linalg.norm(world.contact_summary()[0]) > 1.0:
            break
    out, _ = _observe(world, kin, obs, [0.0] * 6, 400)   # the servo holds the preload
    force, point = world.contact_summary()
    assert np.linalg.norm(force) > 1.0 and not world.protective_stop.latched
    tau_c = kin.external_torque(world.joint_positions(), force, point)
    np.testing.assert_allclose(out.residual, tau_c, atol=0.02)
    assert out.detected == bool(np.max(np.abs(tau_c)) >= 2.0)


# --- the fail-safe -------------------------------------------------------------------------

def test_watchdog_trips_after_three_silent_periods_only_while_moving():
    wd = ContactWatchdog(WatchdogConfig(expected_rate_hz=100.0, timeout_periods=3.0,
                                        moving_velocity=0.01))
    moving, rest = [0.2, 0.0], [0.0, 0.0]
    first = wd.check(0.0, rest, rest)
    assert first.hold and not first.tripped and 'no contact estimate yet' in first.message
    wd.heard(1.0)
    assert not wd.check(1.030, moving, moving).hold          # 3 periods: still fine
    at_rest = wd.check(1.031, rest, rest)
    assert at_rest.hold and not at_rest.tripped               # silent, but nothing moves
    asked = wd.check(1.032, rest, moving)                     # the operator asks to move
    assert asked.hold and asked.tripped and 'fail-safe' in asked.message
    assert wd.check(1.5, rest, rest).tripped                  # stays tripped, arm stopped
    assert wd.trips == 1
    assert wd.heard(1.6) is True                              # resumes
    assert not wd.check(1.61, moving, moving).hold
    assert wd.check(1.7, moving, rest).tripped                # measured motion counts too
    assert wd.trips == 2


def test_watchdog_needs_silence_on_the_wall_clock_too():
    wd = ContactWatchdog(WatchdogConfig())
    wd.heard(1.0, wall=50.0)
    # a burst of joint states 40 ms of sim time ahead, handled 2 ms of wall time later
    assert not wd.check(1.040, [0.2], [0.2], wall=50.002).hold
    assert wd.check(1.040, [0.2], [0.2], wall=50.040).tripped
    assert not wd.check(1.020, [0.2], [0.2], wall=50.5).hold   # the sim time is fresh


def test_watchdog_refuses_bad_config():
    with pytest.raises(ValueError, match='expected_rate_hz'):
        WatchdogConfig(expected_rate_hz=0.0)
    with pytest.raises(ValueError, match='timeout_periods'):
        WatchdogConfig(timeout_periods=0.5)
    assert WatchdogConfig(expected_rate_hz=100.0, timeout_periods=3.0).timeout_s == \
        pytest.approx(0.03)


# --- the controller ------------------------------------------------------------------------

def _controller(kin, **kwargs) -> CollisionController:
    return CollisionController(ControllerConfig(AdmittanceConfig.paper(), **kwargs), kin)


def _feed(ctl, t, qd1=0.0, force=(0.0, 0.0, 0.0), operator=TOWARD):
    ctl.joint_state(t, ZERO6, [qd1, 0, 0, 0, 0, 0], ZERO6)
    if force is not None:
        ctl.contact_estimate(force)
        ctl.contact_point([-0.45, -0.22, 0.32])
    if operator is not None:
        ctl.operator_command(operator)
    return ctl.command()


def test_pass_through_then_fail_safe_then_resume(stiff_kinematics):
    ctl = _controller(stiff_kinematics)
    assert ctl.command().mode == WAITING
    step = _feed(ctl, 0.0)
    assert step.mode == 'pass_through' and step.joint_velocity[0] == pytest.approx(0.2)
    for k in range(1, 20):      # the estimate stops; the arm moves at 0.2 rad/s
        step = _feed(ctl, 0.002 * k, qd1=0.2, force=None)
    assert step.mode == FAIL_SAFE and step.fail_safe.tripped
    np.testing.assert_array_equal(step.joint_velocity, ZERO6)
    for k in range(20, 30):     # NaN is no sign of life: still held
        ctl.joint_state(0.002 * k, ZERO6, ZERO6, ZERO6)
        assert ctl.contact_estimate([math.nan, 0.0, 0.0]) == 'non_finite'
        ctl.operator_command(TOWARD)
        assert ctl.command().mode == FAIL_SAFE
    step = _feed(ctl, 0.062)    # back
    assert step.mode == 'pass_through' and step.joint_velocity[0] == pytest.approx(0.2)


def test_silent_estimate_at_rest_holds_without_tripping(stiff_kinematics):
    ctl = _controller(stiff_kinematics)
    step = _feed(ctl, 0.0, force=None, operator=[0.0] * 6)
    assert step.mode == HOLD and not step.fail_safe.tripped


def test_operator_silence_and_bad_inputs_never_move_the_arm(stiff_kinematics):
    ctl = _controller(stiff_kinematics, operator_timeout_s=0.1)
    assert _feed(ctl, 0.0).joint_velocity[0] == pytest.approx(0.2)
    step = _feed(ctl, 0.05, operator=None)
    assert step.joint_velocity[0] == pytest.approx(0.2)              # still fresh
    assert not np.any(_feed(ctl, 0.11, operator=None).joint_velocity)  # operator silent
    assert _feed(ctl, 0.12).joint_velocity[0] == pytest.approx(0.2)
    assert ctl.operator_command([math.inf, 0, 0, 0, 0, 0]) == 'non_finite'
    assert not np.any(ctl.command().joint_velocity)                   # refused -> zero
    assert ctl.operator_command([0.2, 0.0]) == 'wrong_length'
    assert ctl.joint_state(0.13, [math.nan] * 6, ZERO6) == 'non_finite'
    step = ctl.command()
    assert step.mode == 'refused' and not np.any(step.joint_velocity)
    assert ctl.contact_point([0.0, math.nan, 0.0]) == 'non_finite'


def test_an_operator_command_of_the_wrong_length_is_no_sign_of_life(stiff_kinematics):
    """3 values for a 6-joint arm are refused, and they do not keep the
    operator's previous command alive past operator_timeout_s."""
    ctl = _controller(stiff_kinematics, operator_timeout_s=0.1)
    assert _feed(ctl, 0.0).joint_velocity[0] == pytest.approx(0.2)
    for t in (0.04, 0.08, 0.12, 0.16):
        assert ctl.operator_command([0.2, 0.0, 0.0]) == 'wrong_length'
        step = _feed(ctl, t, operator=None)
    assert not np.any(step.joint_velocity) and ctl.operator_age() > 0.1
    assert ctl.operator_silences == 1


def _press_joint_1_back(ctl, kin, force_N: float):
    """The arm at zero moving toward the contact at 0.2 rad/s, and an estimate of
    ``force_N`` at a point of the link pushing joint 1 back; the command of that step, and the
    unit push direction."""
    _feed(ctl, 0.0)
    kin.set_joint_positions(ZERO6)
    point = kin.point_position([0.05, 0.0, 0.13])
    push = -kin.contact_jacobian(ZERO6, point)[:, 0]
    push /= np.linalg.norm(push)
    ctl.joint_state(0.002, ZERO6, [0.2, 0, 0, 0, 0, 0], ZERO6)
    ctl.contact_point(point)
    ctl.contact_estimate(force_N * push)
    ctl.operator_command(TOWARD)
    return ctl.command(), push


def test_reactive_on_contact_and_restart_when_time_goes_back(stiff_kinematics):
    ctl = _controller(stiff_kinematics)
    step, _ = _press_joint_1_back(ctl, stiff_kinematics, 0.8)
    assert step.mode == 'reactive' and step.engaged
    assert step.external_torque[0] < 0.0 and step.contact_force == pytest.approx(0.8)
    assert step.joint_velocity[0] < 0.2        # Eq. 3 decelerates joint 1 from qd_c(t0)
    assert ctl.joint_state(0.0, ZERO6, ZERO6, ZERO6) == 'time_reset'
    assert not ctl.strategy.engaged


def test_closed_loop_reactive_and_stop_on_the_soft_link(soft_kinematics):
    # the controller on the driver's world in-process, fed the ground truth like the process
    # test: reactive reverses joint 1 and the gauge force falls; stop halts
    results = {}
    for strategy in ('reactive', 'stop'):
        world = ArmWorld(WorldConfig(link='soft'))
        ctl = _controller(soft_kinematics, strategy=strategy)
        modes, cmd, gauge = [], [], []
        for k in range(700):
            ctl.joint_state(world.time, world.joint_positions(), world.joint_velocities(),
                            world.joint_loads())
            if k % 2 == 0:
                force, point = world.contact_summary()
                ctl.contact_estimate(force)
                ctl.contact_point(point)
                ctl.operator_command(TOWARD)
                step = ctl.command()
                world.command_velocity(step.joint_velocity)
                modes.append(step.mode)
                cmd.append(step.joint_velocity[0])
            world.step()
            gauge.append(np.linalg.norm(world.gauge_force()))
        results[strategy] = (modes, np.array(cmd), np.array(gauge), world)
    modes, cmd, gauge, _ = results['reactive']
    assert 'reactive' in modes and min(cmd) < -0.02
    assert max(gauge) > 0.4 and gauge[-1] < 0.5 * max(gauge)
    modes, cmd, gauge, world = results['stop']
    assert modes[-1] == 'stopped' and cmd[-1] == 0.0
    assert abs(world.joint_velocities()[0]) < 0.01


def test_controller_config_refuses_with_a_reason(stiff_kinematics):
    adm = AdmittanceConfig.paper()
    with pytest.raises(ValueError, match='strategy'):
        ControllerConfig(adm, strategy='reflex')
    with pytest.raises(ValueError, match='contact_source'):
        ControllerConfig(adm, contact_source='psychic')
    with pytest.raises(ValueError, match='observer_gain'):
        ControllerConfig(adm, observer_gain=-1.0)
    with pytest.raises(ValueError, match='joints'):
        CollisionController(ControllerConfig(AdmittanceConfig.paper(n_joints=4)),
                            stiff_kinematics)


# --- what a contact estimate may be (issue 11) ----------------------------------------------

START = np.array([0.0, -1.59, 1.687, -1.667, -1.571, 0.0])   # the driver's start pose


def _at_the_gauge(kin):
    """A point on the TacLink's skin where it meets the gauge (2 mm out of the rest surface
    in the simulated press) and a force into it of ``f`` N."""
    world = ArmWorld(WorldConfig(link='soft'))
    for _ in range(3000):
        world.command_velocity(TOWARD)
        world.step()
        force, point = world.contact_summary()
        if np.linalg.norm(force) > 0.8:
            return world.joint_positions(), np.asarray(point), np.asarray(force)
    raise AssertionError('no press')


def test_stale_future_and_implausible_estimates_are_refused_and_are_no_sign_of_life(
        soft_kinematics):
    ctl = _controller(soft_kinematics, max_estimate_force_N=2.0)
    t0 = 1.8e9                                         # system-clock stamps
    assert ctl.contact_estimate([0.0, 0.0, 0.5], stamp=t0) == 'no_joint_state'
    ctl.joint_state(t0, START, ZERO6, ZERO6)
    assert ctl.contact_estimate([0.0, 0.0, 0.5], stamp=t0 - 0.05) is None     # current
    assert ctl.contact_estimate([0.0, 0.0, 0.5], stamp=0.0) == 'stale'         # stamp 0
    assert ctl.contact_estimate([0.0, 0.0, 0.5], stamp=t0 - 0.2) == 'stale'
    assert ctl.contact_estimate([0.0, 0.0, 0.5], stamp=2 * t0) == 'future'     # 1.8e9 s ahead
    assert ctl.contact_estimate([0.0, 0.0, 0.5], stamp=t0 + 0.2) == 'future'
    assert ctl.contact_estimate([1e4, 0.0, 0.0], stamp=t0) == 'implausible_force'   # 10 kN
    assert ctl.contact_point([0.0, 0.0, 0.0], stamp=0.0) == 'stale'
    # a stream of refused estimates while the arm moves: the fail-safe trips as on silence
    for k in range(1, 30):
        t = t0 + 0.002 * k
        ctl.joint_state(t, START, TOWARD, ZERO6)
        ctl.contact_estimate([1e4, 0.0, 0.0], stamp=t)
        ctl.contact_estimate([0.0, 0.0, 0.5], stamp=0.0)
        ctl.operator_command(TOWARD)
        step = ctl.command()
    assert step.mode == FAIL_SAFE and not np.any(step.joint_velocity)


def test_a_point_off_the_arms_surface_is_refused_and_the_good_one_kept(soft_kinematics):
    q, point, force = _at_the_gauge(soft_kinematics)
    ctl = _controller(soft_kinematics)
    assert ctl.contact_point(point) == 'no_joint_state'
    ctl.joint_state(0.0, q, ZERO6, ZERO6)
    assert ctl.contact_point(point) is None                     # on the skin
    kin = soft_kinematics
    assert abs(kin.surface_distance(q, point)) < 0.005
    outward = point + 0.03 * (point - kin.point_position([0.0, 0.0, 0.13])) / np.linalg.norm(
        point - kin.point_position([0.0, 0.0, 0.13]))
    for bad in ([-0.45, -0.21, 0.32 + 0.5], [0.0, 0.0, 0.0], outward):
        assert ctl.contact_point(bad) == 'off_surface', bad
        assert ctl.last_off_surface_m > 0.01
    np.testing.assert_array_equal(ctl._point, point)            # the good one is kept
    # the forged point of the issue is 31 mm off the skin at the start pose
    ctl.joint_state(0.002, START, ZERO6, ZERO6)
    assert ctl.contact_point([-0.45, -0.21, 0.32]) == 'off_surface'


def test_the_reaction_moves_the_contact_point_at_most_at_the_safe_speed(soft_kinematics):
    q, point, force = _at_the_gauge(soft_kinematics)
    speeds = {}
    for safe in (math.inf, 0.25, 0.05):
        ctl = _controller(soft_kinematics, safe_speed_m_s=safe)
        for k in range(60):      # a strong contact (1 kN, plausible to this controller)
            ctl.joint_state(0.002 * k, q, ZERO6, ZERO6)
            assert ctl.contact_point(point) is None
            ctl.contact_estimate(1000.0 * force / np.linalg.norm(force))
            ctl.operator_command(TOWARD)
            step = ctl.command()
        assert step.engaged
        speeds[safe] = float(np.linalg.norm(
            soft_kinematics.contact_jacobian(q, point) @ step.joint_velocity))
    assert speeds[math.inf] > 0.25                     # the admittance alone goes faster
    assert speeds[0.25] == pytest.approx(0.25, rel=1e-6)
    assert speeds[0.05] == pytest.approx(0.05, rel=1e-6)


def test_resuming_is_refused_while_the_contact_is_still_there(stiff_kinematics):
    """~/clear (issue 15): a latched reaction is released only once f_c is below eps_c."""
    ctl = _controller(stiff_kinematics)
    step, push = _press_joint_1_back(ctl, stiff_kinematics, 0.8)
    assert step.engaged
    reason = ctl.clear()
    assert reason is not None and 'f_c = 0.8 N >= eps_c = 0.4 N' in reason
    assert ctl.strategy.engaged                       # still latched
    ctl.joint_state(0.004, ZERO6, ZERO6, ZERO6)
    ctl.contact_estimate(0.3 * push)                  # below eps_c: the contact has gone
    assert ctl.clear() is None and not ctl.strategy.engaged


# --- trust nothing: a pull, two publishers, the estimate against the tau-observer -----------

def test_the_outward_normal_is_radial_on_the_taclink_and_on_the_whole_arms_links(
        soft_kinematics):
    kin = soft_kinematics
    rng = np.random.default_rng(3)
    kin.set_joint_positions(START)
    axis_origin = kin.point_position([0.0, 0.0, 0.0])
    for _ in range(50):                 # anywhere on or in the skin, over its whole length
        phi, z, r = rng.uniform(0, 2 * np.pi), rng.uniform(0.0, 0.26), rng.uniform(0.03, 0.06)
        radial = np.array([np.cos(phi), np.sin(phi), 0.0])
        n = kin.surface_normal(START, kin.point_position(r * radial + [0.0, 0.0, z]))
        np.testing.assert_allclose(n, kin.point_position(radial) - axis_origin, atol=1e-9)
    arm = ArmKinematics.for_scenario('whole_arm_4dof', 'soft', 'auto')
    q = np.array([0.3, 0.2, 0.1, 0.4])
    arm.set_joint_positions(q)
    for body in ('upper_arm', 'forearm'):
        # a point beside the link's middle, 5 cm out along the body's x axis
        out = arm.point_position([0.05, 0.0, -0.14], body) - arm.point_position(
            [0.0, 0.0, -0.14], body)
        n = arm.surface_normal(q, arm.point_position([0.05, 0.0, -0.14], body))
        np.testing.assert_allclose(n, out / np.linalg.norm(out), atol=1e-9)


def test_a_force_that_pulls_on_the_skin_is_refused_and_is_no_sign_of_life(soft_kinematics):
    q, point, force = _at_the_gauge(soft_kinematics)
    inward = force / np.linalg.norm(force)
    n = soft_kinematics.surface_normal(q, point)
    assert float(inward @ n) < -0.9                     # the gauge pushes into the skin
    tangent = np.cross(n, [0.0, 0.0, 1.0])
    tangent /= np.linalg.norm(tangent)
    ctl = _controller(soft_kinematics)
    ctl.joint_state(0.0, q, ZERO6, ZERO6)
    assert ctl.contact_estimate(-1.5 * inward) is None     # no point yet: nothing to judge by
    assert ctl.contact_point(point) is None
    assert ctl.contact_estimate(1.5 * inward) is None
    assert ctl.contact_estimate(1.0 * tangent) is None               # friction: tangential
    assert ctl.contact_estimate(-1.5 * inward) == 'pulls_on_skin'    # out of the surface
    assert ctl.last_pull_ratio > 0.9
    assert ctl.contact_estimate(1.0 * tangent + 0.1 * n) == 'pulls_on_skin'
    np.testing.assert_array_equal(ctl._force, 1.0 * tangent)   # the last good one is kept
    loose = _controller(soft_kinematics, max_pull_ratio=1.0)      # the check off
    loose.joint_state(0.0, q, ZERO6, ZERO6)
    loose.contact_point(point)
    assert loose.contact_estimate(-1.5 * inward) is None
    with pytest.raises(ValueError, match='max_pull_ratio'):
        _controller(soft_kinematics, max_pull_ratio=1.5)
    # pulls only, while the arm moves: the fail-safe trips as on a silent estimate
    for k in range(1, 30):
        ctl.joint_state(0.002 * k, q, TOWARD, ZERO6)
        assert ctl.contact_estimate(-1.5 * inward) == 'pulls_on_skin'
        ctl.operator_command(TOWARD)
        step = ctl.command()
    assert step.mode == FAIL_SAFE and not np.any(step.joint_velocity)


def test_a_second_publisher_on_an_input_holds_zero_velocity_until_it_is_gone(
        stiff_kinematics):
    ctl = _controller(stiff_kinematics)
    assert _feed(ctl, 0.0).joint_velocity[0] == pytest.approx(0.2)
    assert ctl.input_publishers('/contact/wrench', 1) is False
    assert ctl.input_publishers('/contact/wrench', 2, ('/force_estimator [gid 01]',
                                                       '/forger [gid 02]')) is True
    step = _feed(ctl, 0.002)
    assert step.mode == 'refused' and not np.any(step.joint_velocity)
    assert '/contact/wrench has 2 publishers (/force_estimator [gid 01], /forger [gid 02])' \
        in step.reason and 'until one is gone' in step.reason
    assert ctl.input_publishers('/teleop/joint_velocity', 3) is True
    assert '/teleop/joint_velocity has 3 publishers' in ctl.crowded_inputs()
    ctl.input_publishers('/contact/wrench', 1)
    assert _feed(ctl, 0.004).mode == 'refused'                   # the operator's still two
    ctl.input_publishers('/teleop/joint_velocity', 1)
    assert ctl.crowded_inputs() == ''
    step = _feed(ctl, 0.006)
    assert step.mode == 'pass_through' and step.joint_velocity[0] == pytest.approx(0.2)


def test_an_estimate_the_tau_observer_contradicts_holds_the_arm_after_the_check_time(
        stiff_kinematics):
    """Nothing touches the arm (the drive torque is what the model needs: r = 0), but the
    estimate reports 10 N on the link: tau_c_1 = J_c^T F_c, 1.3 N m, against r_1 = 0. Held after
    observer_check_s, with the reason; without the check the reaction engages."""
    kin = stiff_kinematics
    q = START
    kin.set_joint_positions(q)
    point = kin.point_position([0.0, -0.03, 0.13])
    inward = kin.point_position([0.0, 0.0, 0.13]) - point
    forged = 10.0 * inward / np.linalg.norm(inward)
    _, bias = kin.dynamics(q, ZERO6)             # at rest: the drive holds gravity, no more

    def run(**kwargs):
        ctl = _controller(kin, max_estimate_force_N=150.0, **kwargs)
        steps = []
        for k in range(100):
            t = 0.002 * k
            ctl.joint_state(t, q, ZERO6, bias)
            assert ctl.contact_point(point) is None
            assert ctl.contact_estimate(forged) is None
            ctl.operator_command(ZERO6)
            steps.append((t, ctl.command()))
        return ctl, steps

    ctl, steps = run(max_observer_disagreement_Nm=1.0, observer_check_s=0.1)
    held = [t for t, s in steps if s.mode == 'refused']
    assert held and held[0] == pytest.approx(0.1 + 0.002, abs=0.0021), held[:3]
    # it reacts to the forgery for observer_check_s (the estimate's latency against the
    # observer's lag), then holds for as long as the two disagree
    assert all(s.mode == 'refused' and not np.any(s.joint_velocity)
               for t, s in steps if t >= held[0])
    last = steps[-1][1]
    assert 'disagrees with the tau-observer on joint 1' in last.reason
    tau_c = kin.external_torque(q, forged, point)                 # Eq. 4, r = 0
    assert ctl.disagreement_Nm == pytest.approx(abs(tau_c[0]), abs=1e-6) and abs(tau_c[0]) > 1.0
    _, unchecked = run()
    assert any(s.mode == 'reactive' for _, s in unchecked)
    with pytest.raises(ValueError, match='observer_check_s'):
        _controller(kin, max_observer_disagreement_Nm=1.0, observer_check_s=-1.0)


def test_the_dynamics_model_welds_the_skin_and_gives_the_same_m_and_bias(soft_kinematics):
    full = ArmKinematics(soft_kinematics.model, soft_kinematics.joints)     # no welded model
    assert soft_kinematics._dyn is not None and soft_kinematics._dyn[0].nv == 6
    rng = np.random.default_rng(2)
    for _ in range(3):
        q, qd = rng.normal(size=6), rng.normal(size=6)
        mass, bias = soft_kinematics.dynamics(q, qd)
        mass_full, bias_full = full.dynamics(q, qd)
        np.testing.assert_allclose(mass, mass_full, rtol=0, atol=1e-12)
        np.testing.assert_allclose(bias, bias_full, rtol=0, atol=1e-12)


def test_a_latched_control_stop_stays_stopped_while_the_estimate_comes_and_goes(
        soft_kinematics):
    """Strategy stop, the arm at rest after the stop, the estimate silent
    for a while and back (the whole arm's force vector publishes on change): the mode stays
    'stopped' (zero velocity), it does not alternate stopped/hold."""
    q, point, force = _at_the_gauge(soft_kinematics)
    ctl = _controller(soft_kinematics, strategy='stop')
    modes = []
    for k in range(200):
        t = 0.002 * k
        ctl.joint_state(t, q, ZERO6, ZERO6)
        if k < 5 or 100 <= k < 110:               # heard, silent 0.19 s, heard, silent
            ctl.contact_estimate(force)
            ctl.contact_point(point)
        ctl.operator_command(TOWARD)
        step = ctl.command()
        assert not np.any(step.joint_velocity)
        modes.append(step.mode)
    assert modes[0] == 'stopped' and set(modes) == {'stopped'}, sorted(set(modes))
