"""The master arm and the gamepad of the teleop (issue 12): messages -> qd_c, pure."""

import math

import numpy as np
import pytest

from tactile_arm.control.node_config import check_teleop_params, joy_mapping, TELEOP_PARAMS
from tactile_arm.control.teleop_inputs import JoyAxis, JoyInput, JoyMapping, MasterFollower
from tactile_arm.params import defaults


def test_the_follower_feeds_the_masters_velocity_forward_and_corrects_the_error():
    f = MasterFollower(2, scale=[1.0, -0.5], offset=[0.1, 0.0], gain=10.0, max_speed=1.0)
    assert f.command(0.0) == (pytest.approx(np.zeros(2)), 'no master state yet')
    assert f.master(0.0, [0.0, 0.2], [0.2, 0.0]) == ''
    assert f.command(0.01)[1] == 'no arm state yet'
    f.arm(0.0, [0.05, -0.1])
    qd_c, why = f.command(0.01)
    assert why == ''
    # q_t = (0.1, -0.1); error (0.05, 0); qd_c = (0.2 + 0.5, -0.5 * 0 + 0)
    np.testing.assert_allclose(f.target(), [0.1, -0.1])
    np.testing.assert_allclose(qd_c, [0.7, 0.0])
    f.arm(0.01, [-1.0, -0.1])                       # far behind: bounded
    assert f.command(0.02)[0][0] == pytest.approx(1.0)
    # without velocities: the difference of the last two master positions
    g = MasterFollower(1, [1.0], [0.0], gain=1.0, max_speed=5.0)
    g.master(0.0, [0.0])
    g.master(0.01, [0.002])
    g.arm(0.01, [0.002])
    assert g.command(0.01)[0][0] == pytest.approx(0.2)


def test_a_silent_master_or_arm_and_bad_master_states_give_zero():
    f = MasterFollower(2, [1.0, 1.0], [0.0, 0.0], timeout_s=0.1)
    f.master(0.0, [0.5, 0.5])
    f.arm(0.0, [0.0, 0.0])
    assert np.any(f.command(0.05)[0] != 0.0)
    qd_c, why = f.command(0.2)
    assert why == 'master silent' and not qd_c.any()
    assert 'NaN' in f.master(0.3, [math.nan, 0.0])
    assert '3 values, need 2' in f.master(0.3, [0.0, 0.0, 0.0])
    assert 'NaN' in f.master(0.3, [0.0, 0.0], [math.inf, 0.0])
    assert f.command(0.3)[1] == 'master silent'       # the refused states changed nothing
    with pytest.raises(ValueError, match='scale and offset'):
        MasterFollower(2, [1.0], [0.0, 0.0])
    with pytest.raises(ValueError, match='gain'):
        MasterFollower(1, [1.0], [0.0], gain=0.0)


def _pad():
    return JoyInput(JoyMapping((JoyAxis(0, 0, -0.4), JoyAxis(1, 1, 0.4)), deadman_button=4,
                               resume_button=0, deadzone=0.05, timeout_s=0.1), n_joints=6)


def test_the_pad_jogs_only_while_the_deadman_is_held_and_stops_when_silent():
    pad = _pad()
    buttons = [0, 0, 0, 0, 1]
    assert pad.command(0.0)[1] == 'no joy message yet'
    assert pad.joy(0.0, [0.5, 0.02, 0.0], buttons) == ''
    qd_c, why = pad.command(0.05)
    assert why == '' and qd_c[0] == pytest.approx(-0.2) and qd_c[1] == 0.0   # dead zone
    pad.joy(0.06, [0.5, 0.0, 0.0], [0, 0, 0, 0, 0])
    assert pad.command(0.07) == (pytest.approx(np.zeros(6)), 'deadman released')
    pad.joy(0.08, [0.5, 0.0, 0.0], buttons)
    assert pad.command(0.19)[1] == 'joy silent'
    assert 'needs axis 1 and button 4' in pad.joy(0.2, [0.5], buttons)
    assert 'NaN' in pad.joy(0.2, [math.nan, 0.0], buttons)
    assert 'beyond' in pad.joy(0.2, [1.5, 0.0], buttons)


def test_the_resume_button_fires_once_per_press():
    pad = _pad()
    pad.joy(0.0, [0.0, 0.0], [1, 0, 0, 0, 1])
    assert pad.resume_pressed
    pad.joy(0.01, [0.0, 0.0], [1, 0, 0, 0, 1])       # still held: not again
    assert not pad.resume_pressed
    pad.joy(0.02, [0.0, 0.0], [0, 0, 0, 0, 1])
    pad.joy(0.03, [0.0, 0.0], [1, 0, 0, 0, 1])
    assert pad.resume_pressed


def test_the_shipped_joy_config_loads_and_bad_ones_are_refused(tmp_path):
    values = dict(defaults(TELEOP_PARAMS), mode='joy')
    mapping = joy_mapping(values)
    assert mapping.deadman_button == 4 and mapping.resume_button == 0 and mapping.axes
    assert check_teleop_params(values) is None
    bad = tmp_path / 'pad.yaml'
    bad.write_text('axes: [{axis: 0, joint: 0, scale: 0.4}]\ndeadman_buton: 4\n')
    assert 'unknown keys deadman_buton' in check_teleop_params(dict(values, joy_config=str(bad)))
    far = tmp_path / 'far.yaml'
    far.write_text('axes: [{axis: 0, joint: 9, scale: 0.4}]\ndeadman_button: 4\n')
    assert 'beyond the 6' in check_teleop_params(dict(values, joy_config=str(far)))
    assert 'no joy config' in check_teleop_params(dict(values, joy_config='nope.yaml'))


def test_master_parameters_must_fit_the_joints():
    values = dict(defaults(TELEOP_PARAMS), mode='master')
    assert check_teleop_params(values) is None
    assert 'master_scale needs n_joints=6' in check_teleop_params(dict(values,
                                                                       master_scale=[1.0]))
    assert 'master_joints needs n_joints=6 names' in check_teleop_params(
        dict(values, master_joints='a,b'))
