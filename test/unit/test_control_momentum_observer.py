"""Unit tests of the tau-observer (generalized momentum observer, Sec. IV-C)."""

import math

import numpy as np
import pytest

from tactile_arm.control.momentum_observer import MomentumObserver, MomentumObserverConfig

GRAVITY = 9.81


def test_rotor_step_is_first_order_with_time_constant_one_over_k():
    # 1-DOF rotor, inertia J, motor torque piecewise constant per step (zero-order hold) and an
    # external torque step: qd is integrated exactly, so r follows 1 - exp(-K_O t) exactly
    inertia, k_o, dt, tau_ext, t_step = 0.1, 25.0, 0.001, 0.3, 0.5
    obs = MomentumObserver(MomentumObserverConfig(gain=(k_o,), threshold=(0.15,),
                                                  quadrature='previous'),
                           mass_matrix=np.array([[inertia]]))
    qd, q = 0.0, 0.0
    times, residual, detected = [], [], []
    for k in range(1500):
        t = k * dt
        tau_m = 0.2 * math.sin(6.0 * t)
        out = obs.update([q], [qd], [tau_m], dt)
        assert out.ok
        times.append(t)
        residual.append(out.residual[0])
        detected.append(out.detected)
        ext = tau_ext if t >= t_step - 1e-12 else 0.0
        qd += dt * (tau_m + ext) / inertia
        q += dt * qd
    times, residual = np.array(times), np.array(residual)
    expected = np.where(times > t_step, tau_ext * (1.0 - np.exp(-k_o * (times - t_step))), 0.0)
    np.testing.assert_allclose(residual, expected, atol=1e-9)
    # one time constant after the step: 63.2 %
    i = int(round((t_step + 1.0 / k_o) / dt))
    assert residual[i] / tau_ext == pytest.approx(1.0 - math.exp(-1.0), abs=1e-6)
    # detection at |r| >= 0.15 = tau_ext / 2: ln 2 / K_O after the step
    t_detect = times[detected.index(True)]
    assert t_detect == pytest.approx(t_step + math.log(2.0) / k_o, abs=dt)
    assert not any(detected[:int(t_step / dt)])


def pendulum_rhs(state, tau, m, length):
    q, qd = state
    return np.array([qd, (tau - m * GRAVITY * length * math.sin(q)) / (m * length ** 2)])


def test_pendulum_with_gravity_converges_and_does_not_false_trigger():
    m, length, k_o = 1.2, 0.4, 40.0
    dt, sub = 0.001, 10
    obs = MomentumObserver(MomentumObserverConfig(gain=(k_o,), threshold=(0.2,)),
                           mass_matrix=lambda q: np.array([[m * length ** 2]]),
                           gravity=lambda q: np.array([m * GRAVITY * length * math.sin(q[0])]))
    state = np.array([0.6, 0.0])
    worst_before, after = 0.0, []
    for k in range(3000):
        t = k * dt
        tau_m = 0.5 * math.sin(3.0 * t)
        out = obs.update([state[0]], [state[1]], [tau_m], dt)
        ext = 0.4 if t >= 1.5 else 0.0
        if t < 1.5:
            worst_before = max(worst_before, abs(out.residual[0]))
            assert not out.detected
        elif t > 1.5 + 5.0 / k_o:
            after.append(out.residual[0])
        h = dt / sub  # RK4 of the true pendulum between observer samples
        for j in range(sub):
            tau = 0.5 * math.sin(3.0 * (t + j * h)) + ext
            k1 = pendulum_rhs(state, tau, m, length)
            k2 = pendulum_rhs(state + 0.5 * h * k1, tau, m, length)
            k3 = pendulum_rhs(state + 0.5 * h * k2, tau, m, length)
            k4 = pendulum_rhs(state + h * k3, tau, m, length)
            state = state + h / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)
    # the swing is large (gravity torque up to 2.6 N m) yet r stays near zero without contact
    assert worst_before < 0.01
    np.testing.assert_allclose(after, 0.4, atol=0.01)


class TwoLinkArm:
    """Planar 2R arm in a vertical plane, point-ish links with inertia: M(q), C(q, qd), g(q)."""

    m1, m2, l1, lc1, lc2, i1, i2 = 2.0, 1.5, 0.5, 0.25, 0.2, 0.05, 0.03

    def mass(self, q):
        c2 = math.cos(q[1])
        m12 = self.m2 * (self.lc2 ** 2 + self.l1 * self.lc2 * c2) + self.i2
        m11 = (self.m1 * self.lc1 ** 2 + self.i1 + self.i2
               + self.m2 * (self.l1 ** 2 + self.lc2 ** 2 + 2 * self.l1 * self.lc2 * c2))
        return np.array([[m11, m12], [m12, self.m2 * self.lc2 ** 2 + self.i2]])

    def coriolis(self, q, qd):
        h = -self.m2 * self.l1 * self.lc2 * math.sin(q[1])
        return np.array([[h * qd[1], h * (qd[0] + qd[1])], [-h * qd[0], 0.0]])

    def gravity(self, q):
        g2 = self.m2 * self.lc2 * GRAVITY * math.cos(q[0] + q[1])
        return np.array([(self.m1 * self.lc1 + self.m2 * self.l1) * GRAVITY * math.cos(q[0]) + g2,
                         g2])

    def bias(self, q, qd):
        return self.coriolis(q, qd) @ qd + self.gravity(q)

    def rhs(self, x, tau):
        q, qd = x[:2], x[2:]
        return np.concatenate([qd, np.linalg.solve(self.mass(q), tau - self.bias(q, qd))])


@pytest.mark.parametrize('path', ['coriolis', 'bias', 'bias_per_step'])
def test_two_link_arm_both_dynamics_paths(path):
    arm = TwoLinkArm()
    cfg = MomentumObserverConfig(gain=(50.0, 50.0), threshold=0.3)
    if path == 'coriolis':
        obs = MomentumObserver(cfg, mass_matrix=arm.mass, coriolis=arm.coriolis,
                               gravity=arm.gravity)
    elif path == 'bias':
        obs = MomentumObserver(cfg, mass_matrix=arm.mass, bias=arm.bias)
    else:
        obs = MomentumObserver(cfg)   # the owner's MuJoCo path: arrays each step
    x = np.array([0.3, -0.8, 0.0, 0.0])
    dt, sub = 0.001, 5
    tau_ext = np.array([0.8, -0.5])
    worst_before, after = 0.0, []
    for k in range(2000):
        t = k * dt
        q, qd = x[:2], x[2:]
        # a PD-plus-gravity motor torque that keeps the arm swinging through its workspace
        target = np.array([0.3 + 0.6 * math.sin(2.0 * t), -0.8 + 0.8 * math.sin(3.0 * t)])
        tau_m = arm.gravity(q) + 30.0 * (target - q) - 3.0 * qd
        if path == 'bias_per_step':
            out = obs.update(q, qd, tau_m, dt, mass_matrix=arm.mass(q), bias=arm.bias(q, qd))
        else:
            out = obs.update(q, qd, tau_m, dt)
        ext = tau_ext if t >= 1.0 else np.zeros(2)
        if t < 1.0:
            worst_before = max(worst_before, float(np.max(np.abs(out.residual))))
        elif t > 1.0 + 6.0 / 50.0:
            after.append(out.residual)
        h = dt / sub
        for _ in range(sub):  # tau_m held over the sample period (ZOH), RK4 inside
            k1 = arm.rhs(x, tau_m + ext)
            k2 = arm.rhs(x + 0.5 * h * k1, tau_m + ext)
            k3 = arm.rhs(x + 0.5 * h * k2, tau_m + ext)
            k4 = arm.rhs(x + h * k3, tau_m + ext)
            x = x + h / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)
    assert worst_before < 0.05
    np.testing.assert_allclose(np.array(after), np.tile(tau_ext, (len(after), 1)), atol=0.05)
    assert out.detected


def test_non_finite_input_is_not_absorbed():
    obs = MomentumObserver(MomentumObserverConfig(gain=(10.0,), threshold=(1.0,)),
                           mass_matrix=np.array([[1.0]]))
    assert obs.update([0.0], [0.0], [0.0], 0.001).reason == 'initialised'
    for _ in range(100):
        obs.update([0.0], [0.0], [0.5], 0.001)  # torque but no motion: r -> -0.5
    before = obs.residual
    out = obs.update([0.0], [float('nan')], [0.5], 0.001)
    assert not out.ok and 'qd' in out.reason and not out.detected
    np.testing.assert_array_equal(out.residual, before)
    assert not obs.update([0.0], [0.0], [0.5], 0.0).ok
    assert obs.update([0.0], [0.0], [0.5], 0.001).ok


def test_contact_input_and_validation():
    obs = MomentumObserver(MomentumObserverConfig(gain=(10.0,), threshold=(0.1,)),
                           mass_matrix=np.array([[1.0]]))
    obs.update([0.0], [0.0], [0.0], 0.01)
    for _ in range(50):
        out = obs.update([0.0], [0.0], [1.0], 0.01)   # a held arm: r -> -tau_m (the obstacle)
    assert out.residual[0] == pytest.approx(-1.0, abs=0.01)
    contact = out.as_contact_input(contact_force=abs(out.residual[0]) / 0.5)
    assert contact.detected and contact.is_detected(eps_c=100.0)
    np.testing.assert_allclose(contact.external_torque, out.residual)
    with pytest.raises(ValueError, match='gain'):
        MomentumObserverConfig(gain=(0.0,), threshold=(1.0,))
    with pytest.raises(ValueError, match='threshold must have 2'):
        MomentumObserverConfig(gain=(1.0, 1.0), threshold=(1.0, 1.0, 1.0))
    with pytest.raises(ValueError, match='quadrature'):
        MomentumObserverConfig(gain=(1.0,), threshold=(1.0,), quadrature='simpson')
    with pytest.raises(ValueError, match='either coriolis'):
        MomentumObserver(MomentumObserverConfig(gain=(1.0,), threshold=(1.0,)),
                         coriolis=np.zeros((1, 1)), bias=np.zeros(1))
    with pytest.raises(ValueError, match='mass_matrix is needed'):
        MomentumObserver(MomentumObserverConfig(gain=(1.0,), threshold=(1.0,))).update(
            [0.0], [0.0], [0.0], 0.01)
    with pytest.raises(ValueError, match='shape'):
        MomentumObserver(MomentumObserverConfig(gain=(1.0, 1.0), threshold=1.0),
                         mass_matrix=np.eye(3)).update([0, 0], [0, 0], [0, 0], 0.01)
