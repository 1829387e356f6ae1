"""The web viewer's live plots and its parameters (issue 12), without a browser or rclpy."""

import numpy as np
import pytest

from tactile_arm.viz.node_config import plot_joints
from tactile_arm.viz.view import MODE_LEVELS, ViewHistory

JOINTS = ('shoulder_pan_joint', 'elbow_joint')


def test_the_history_keeps_the_last_window_with_gaps_for_missing_inputs():
    h = ViewHistory(JOINTS[:1], window_s=10.0)
    h.add(100.0, None, 0.0, None, None, None)
    h.add(105.0, 0.4, 0.5, [0.2, 0.0], [0.1], 'pass_through')     # qd_c of 2 joints: plotted 1
    assert len(h) == 2
    h.add(111.0, 0.9, 1.0, [0.2], [-0.05], 'reactive')
    s = h.series()
    assert len(h) == 2                           # the sample at 100 s is out of the window
    np.testing.assert_allclose(s['t'], [-6.0, 0.0])
    np.testing.assert_allclose(s['f_c'], [0.4, 0.9])
    np.testing.assert_allclose(s['qd_d/shoulder_pan_joint'], [0.1, -0.05])
    assert np.isnan(s['qd_c/shoulder_pan_joint'][0]) and s['qd_c/shoulder_pan_joint'][1] == 0.2
    np.testing.assert_allclose(s['mode'], [MODE_LEVELS['pass_through'], MODE_LEVELS['reactive']])


def test_a_time_that_goes_back_starts_the_window_again():
    h = ViewHistory(JOINTS, window_s=5.0)
    h.add(50.0, 0.1, 0.1, None, None, 'hold')
    h.add(2.0, 0.2, 0.2, [0.0, 0.1], [0.0, 0.1], 'an unknown mode')
    s = h.series()
    assert len(h) == 1 and np.isnan(s['mode'][0])
    np.testing.assert_allclose(s['qd_c/elbow_joint'], [0.1])
    with pytest.raises(ValueError):
        ViewHistory(JOINTS, window_s=0.0)


def test_plot_joints_default_to_the_first_and_refuse_unknown_ones():
    assert plot_joints({'plot_joints': ''}, JOINTS) == ('shoulder_pan_joint',)
    assert plot_joints({'plot_joints': 'elbow_joint, shoulder_pan_joint'}, JOINTS) == \
        ('elbow_joint', 'shoulder_pan_joint')
    with pytest.raises(ValueError, match='no joint wrist'):
        plot_joints({'plot_joints': 'wrist'}, JOINTS)
