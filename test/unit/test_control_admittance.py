"""Unit tests of the kinematic admittance (paper 001, Eqs. 3, 4, 6)."""

import math

import numpy as np
import pytest

from tactile_arm.control.admittance import AdmittanceConfig, AdmittanceRule, expm
from tactile_arm.control.common import ContactInput, Mode

M, C, L_F = 0.15, 5.0, 0.5   # Sec. IV-B: M = 0.15, c = 5, l_f = 0.5 m


def one_dof(**kwargs) -> AdmittanceRule:
    return AdmittanceRule(AdmittanceConfig(inertia=(M,), damping=(C,), **kwargs))


def contact_1dof(force: float) -> ContactInput:
    # the fixture pushes the link back along -x at the moment arm l_f: tau_c = -f l_f (Eq. 4)
    return ContactInput.from_wrench([-force, 0.0, 0.0], [[L_F], [0.0], [0.0]])


def closed_form(t, qd0, tau):
    """qd(t) = qd0 e^{-ct/M} + tau/c (1 - e^{-ct/M}) for K = 0 (tau = -F l_f)."""
    decay = np.exp(-C * t / M)
    return qd0 * decay + tau / C * (1.0 - decay)


@pytest.mark.parametrize('dt', [0.002, 0.01, 0.1])
def test_constant_force_matches_closed_form(dt):
    # dt = 0.1 s: c dt / M = 3.3, where explicit Euler would diverge; the ZOH solution is exact
    rule = one_dof()
    qd0, force = 0.2, 1.0
    out = rule.update([0.0], [qd0], [qd0], ContactInput.none(1), dt)
    assert out.mode is Mode.PASS_THROUGH and out.joint_velocity[0] == qd0
    velocities = []
    for _ in range(40):
        out = rule.update([0.0], [qd0], [qd0], contact_1dof(force), dt)
        assert out.mode is Mode.REACTIVE
        velocities.append(out.joint_velocity[0])
    t = dt * np.arange(1, 41)
    np.testing.assert_allclose(velocities, closed_form(t, qd0, -force * L_F), rtol=0, atol=1e-12)
    assert out.reactive_elapsed == pytest.approx(40 * dt)
    # reverses the direction and settles at -F l_f / c (moves away from the obstacle)
    assert velocities[-1] < 0.0


def test_jacobian_forms_agree():
    rng = np.random.default_rng(0)
    jac6 = rng.normal(size=(6, 4))
    f3 = np.array([0.1, -0.4, 1.2])
    wrench = np.concatenate([f3, np.zeros(3)])
    a = ContactInput.from_wrench(f3, jac6[:3])
    b = ContactInput.from_wrench(wrench, jac6)
    c = ContactInput.from_wrench(f3, jac6)   # a force with a 6 x n Jacobian: translational rows
    np.testing.assert_allclose(a.external_torque, jac6[:3].T @ f3)  # Eq. 4
    np.testing.assert_allclose(b.external_torque, a.external_torque)
    np.testing.assert_allclose(c.external_torque, a.external_torque)
    assert a.contact_force == pytest.approx(np.linalg.norm(f3))
    with_moment = ContactInput.from_wrench([0, 0, 1.0, 0.2, 0, 0], jac6)
    np.testing.assert_allclose(with_moment.external_torque,
                               jac6[:3].T @ [0, 0, 1.0] + jac6[3:].T @ [0.2, 0, 0])
    with pytest.raises(ValueError, match='rows'):
        ContactInput.from_wrench(wrench, jac6[:3])
    with pytest.raises(ValueError, match='3 x n or 6 x n'):
        ContactInput.from_wrench(f3, np.ones((4, 2)))


def test_mass_spring_damper_with_stiffness_matches_analytic():
    m, c, k, tau, v0 = 1.0, 0.4, 4.0, 0.8, 0.3
    rule = AdmittanceRule(AdmittanceConfig(inertia=(m,), damping=(c,), stiffness=(k,)))
    dt, steps = 0.01, 300
    got = [rule.update([0.0], [0.0], [v0], ContactInput.from_torque([tau], 1.0), dt)
           .joint_velocity[0] for _ in range(steps)]
    t = dt * np.arange(1, steps + 1)
    w = math.sqrt(k / m)
    zeta = c / (2.0 * math.sqrt(k * m))
    wd = w * math.sqrt(1.0 - zeta ** 2)
    a = -tau / k                      # e(0) = 0, particular solution tau / k
    b = (v0 + zeta * w * a) / wd
    env = np.exp(-zeta * w * t)
    v = env * (-zeta * w * (a * np.cos(wd * t) + b * np.sin(wd * t))
               + wd * (-a * np.sin(wd * t) + b * np.cos(wd * t)))
    np.testing.assert_allclose(got, v, atol=1e-10)


def test_expm_against_series_and_identity():
    a = np.array([[0.0, 1.0], [-4.0, -0.4]])
    np.testing.assert_allclose(expm(np.zeros((2, 2))), np.eye(2))
    e1 = expm(a * 0.3)
    np.testing.assert_allclose(e1 @ e1, expm(a * 0.6), atol=1e-12)
    np.testing.assert_allclose(expm(np.array([[-50.0]])), [[math.exp(-50.0)]], rtol=1e-9)


def test_switches_at_eps_c():
    rule = one_dof(eps_c=0.4)
    out = rule.update([0.0], [0.2], [0.2], contact_1dof(0.39), 0.002)
    assert out.mode is Mode.PASS_THROUGH and out.joint_velocity[0] == 0.2
    out = rule.update([0.0], [0.2], [0.2], contact_1dof(0.4), 0.002)   # f_c >= eps_c
    assert out.mode is Mode.REACTIVE and out.joint_velocity[0] < 0.2
    assert rule.state.engagements == 1
    np.testing.assert_allclose(rule.state.qd_c_t0, [0.2])


def test_detected_flag_overrides_force_threshold():
    rule = one_dof()
    out = rule.update([0.0], [0.2], [0.2], ContactInput.from_torque([-0.3], 0.0, True), 0.002)
    assert out.mode is Mode.REACTIVE
    rule.reset()
    out = rule.update([0.0], [0.2], [0.2], ContactInput.from_torque([-0.3], 9.0, False), 0.002)
    assert out.mode is Mode.PASS_THROUGH


@pytest.mark.parametrize('undriven, expected', [('hold', [0.1, 0.0, -0.05, 0.0, 0.3]),
                                                ('zero', [0.0] * 5)])
def test_zero_inertia_joints_not_driven(undriven, expected):
    cfg = AdmittanceConfig.paper(n_joints=6, undriven=undriven)
    assert list(cfg.driven) == [True] + [False] * 5
    rule = AdmittanceRule(cfg)
    qd_c0 = np.array([0.2, 0.1, 0.0, -0.05, 0.0, 0.3])
    tau = np.array([-0.5, 1.0, -2.0, 3.0, 0.7, -1.0])  # torque on every joint
    contact = ContactInput.from_torque(tau, 1.0)
    dt = 0.002
    for k in range(1, 101):
        qd_c = qd_c0 + 0.01 * (k - 1)  # the operator keeps changing it: ignored (Eq. 6)
        out = rule.update(np.zeros(6), np.zeros(6), qd_c, contact, dt)
        assert out.mode is Mode.REACTIVE
        np.testing.assert_array_equal(out.joint_velocity[1:], expected)
        assert out.joint_velocity[0] == pytest.approx(closed_form(k * dt, 0.2, -0.5), abs=1e-12)


def test_config_validation_reasons():
    with pytest.raises(ValueError, match='joint 1 has zero virtual inertia'):
        AdmittanceConfig(inertia=(0.15, 0.0), damping=(5.0, 1.0))
    with pytest.raises(ValueError, match='>= 0'):
        AdmittanceConfig(inertia=(-0.1,), damping=(5.0,))
    with pytest.raises(ValueError, match='2 entries'):
        AdmittanceConfig(inertia=(0.1, 0.1), damping=(5.0, 1.0, 2.0))
    with pytest.raises(ValueError, match='eps_c'):
        AdmittanceConfig(inertia=(0.1,), damping=(5.0,), eps_c=0.0)
    with pytest.raises(ValueError, match='eps_c'):
        AdmittanceConfig(inertia=(0.1,), damping=(5.0,), eps_c=float('nan'))
    with pytest.raises(ValueError, match='release'):
        AdmittanceConfig(inertia=(0.1,), damping=(5.0,), release='never')
    with pytest.raises(ValueError, match='velocity_limit'):
        AdmittanceConfig(inertia=(0.1,), damping=(5.0,), velocity_limit=0.0)
    with pytest.raises(ValueError, match='finite'):
        AdmittanceConfig(inertia=(float('inf'),), damping=(5.0,))
    with pytest.raises(ValueError, match='unknown admittance parameter'):
        AdmittanceConfig.from_dict({'inertia': [0.1], 'damping': [5.0], 'dampnig': [1.0]})
    with pytest.raises(ValueError, match='missing'):
        AdmittanceConfig.from_dict({'inertia': [0.1]})
    cfg = AdmittanceConfig.from_dict({'inertia': [0.15, 0.0], 'damping': [5.0, 0.0],
                                      'stiffness': [], 'velocity_limit': 1.0})
    assert cfg.stiffness == (0.0, 0.0) and cfg.velocity_limit == (1.0, 1.0)
    assert AdmittanceConfig.from_dict(cfg.as_dict()) == cfg


@pytest.mark.parametrize('bad', ['force', 'qd_c', 'q', 'qd', 'dt_nan', 'dt_zero'])
def test_non_finite_input_refused_and_state_kept(bad):
    dt = 0.002
    reference = one_dof()
    rule = one_dof()
    for _ in range(10):
        reference.update([0.0], [0.2], [0.2], contact_1dof(1.0), dt)
        rule.update([0.0], [0.2], [0.2], contact_1dof(1.0), dt)
    args = {'q': [0.0], 'qd': [0.2], 'qd_c': [0.2], 'contact': contact_1dof(1.0), 'dt': dt}
    if bad == 'force':
        args['contact'] = contact_1dof(float('nan'))
    elif bad == 'dt_nan':
        args['dt'] = float('nan')
    elif bad == 'dt_zero':
        args['dt'] = 0.0
    else:
        args[bad] = [float('inf')]
    out = rule.update(**args)
    assert out.mode is Mode.REFUSED and not out.ok and out.reason
    assert np.all(np.isfinite(out.joint_velocity)) and np.all(out.joint_velocity == 0.0)
    assert np.all(np.isfinite(out.external_torque))
    # the bad sample is skipped: the next good one continues the reactive run unchanged
    a = reference.update([0.0], [0.2], [0.2], contact_1dof(1.0), dt)
    b = rule.update([0.0], [0.2], [0.2], contact_1dof(1.0), dt)
    assert b.mode is Mode.REACTIVE and b.joint_velocity[0] == a.joint_velocity[0]


def test_wrong_shapes_raise():
    rule = one_dof()
    with pytest.raises(ValueError, match='qd_c must have 1'):
        rule.update([0.0], [0.0], [0.1, 0.2], ContactInput.none(1), 0.002)
    with pytest.raises(ValueError, match='external_torque'):
        rule.update([0.0], [0.0], [0.1], ContactInput.none(2), 0.002)


def test_velocity_limit_clips_without_wind_up():
    rule = one_dof(velocity_limit=0.05)
    dt = 0.002
    out = rule.update([0.0], [0.0], [0.2], contact_1dof(0.0), dt)
    assert out.joint_velocity[0] == 0.05              # pass-through is limited too
    for _ in range(200):                               # -F l / c = -0.5 rad/s, limited
        out = rule.update([0.0], [0.0], [0.2], contact_1dof(5.0), dt)
    assert out.joint_velocity[0] == -0.05
    out = rule.update([0.0], [0.0], [0.2], contact_1dof(0.0), dt)
    # the state was clipped: it decays from -0.05, not from beyond the limit
    assert out.joint_velocity[0] == pytest.approx(-0.05 * math.exp(-C * dt / M), abs=1e-12)


def run_release(release, forces, qd_c=None, dt=0.01, **kwargs):
    rule = one_dof(release=release, release_hold=0.05, **kwargs)
    modes = []
    for k, f in enumerate(forces):
        cmd = [0.2] if qd_c is None else [qd_c[k]]
        modes.append(rule.update([0.0], [0.0], cmd, contact_1dof(f), dt).mode)
    return rule, modes


def test_latched_stays_reactive_after_the_force_is_gone():
    rule, modes = run_release('latched', [1.0] * 5 + [0.0] * 200)
    assert all(m is Mode.REACTIVE for m in modes)
    # Sec. III-A: the arm ultimately becomes stationary when no torque is applied
    assert abs(rule.state.qd_d[0]) < 1e-9
    rule.clear()
    out = rule.update([0.0], [0.0], [0.2], contact_1dof(0.0), 0.01)
    assert out.mode is Mode.PASS_THROUGH and out.joint_velocity[0] == 0.2


def test_immediate_release_is_eq6_literally():
    _, modes = run_release('immediate', [1.0] * 3 + [0.0] + [1.0])
    assert modes == [Mode.REACTIVE] * 3 + [Mode.PASS_THROUGH, Mode.REACTIVE]


def test_settled_release_waits_for_hold_and_velocity():
    rule, modes = run_release('settled', [1.0] * 5 + [0.0] * 100, settle_velocity=1e-3)
    first_free = modes.index(Mode.PASS_THROUGH)
    # hold 0.05 s = 5 samples below eps_c, then |qd_d| decays from ~-0.1 at 33 1/s to 1e-3
    assert first_free >= 5 + 5
    expected = 5 + math.ceil(math.log(0.1 / 1e-3) / (C / M) / 0.01)
    assert abs(first_free - expected) <= 2
    assert all(m is Mode.PASS_THROUGH for m in modes[first_free:])
    assert rule.state.engagements == 1


def test_command_release_waits_for_the_operator():
    forces = [1.0] * 5 + [0.0] * 50
    qd_c = [0.2] * 30 + [0.0] * 25   # the operator stops commanding the approach at sample 30
    rule, modes = run_release('command', forces, qd_c=qd_c)
    assert all(m is Mode.REACTIVE for m in modes[:30])
    assert all(m is Mode.PASS_THROUGH for m in modes[30:])
    # a new contact starts a new t0
    out = rule.update([0.0], [0.0], [-0.1], contact_1dof(1.0), 0.01)
    assert out.mode is Mode.REACTIVE and rule.state.engagements == 2
    np.testing.assert_allclose(rule.state.qd_c_t0, [-0.1])


def test_measured_feedback_tracks_desired_mode_with_perfect_velocity_loop():
    dt = 0.0005
    desired = one_dof()
    measured = one_dof(feedback='measured')
    qd_meas = 0.2
    for _ in range(400):
        a = desired.update([0.0], [0.0], [0.2], contact_1dof(1.0), dt).joint_velocity[0]
        b = measured.update([0.0], [qd_meas], [0.2], contact_1dof(1.0), dt).joint_velocity[0]
        qd_meas = b      # the low-level loop tracks the command perfectly
    assert b == pytest.approx(a, abs=2e-3)
    # with the measured velocity stuck at 0, Eq. 3 integrates tau_c / M alone
    stuck = one_dof(feedback='measured')
    for _ in range(10):
        out = stuck.update([0.0], [0.0], [0.2], contact_1dof(1.0), 0.001)
    assert out.joint_velocity[0] == pytest.approx(0.2 - 10 * 0.001 * L_F / M, abs=1e-12)
