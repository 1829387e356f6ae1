"""Unit tests of the scripted operator profiles (qd_c of Eq. 6)."""

import math

import numpy as np
import pytest

from tactile_arm.control.teleop_profiles import (
    constant_speed, load_profile, profile_from_dict, profile_from_yaml, Segment, VelocityProfile)

SEGMENTS_YAML = """
name: approach_and_back
n_joints: 2
after: hold
segments:
  - {duration: 1.0, velocity: [0.2, 0.0], ramp: 0.5}
  - {duration: 0.5, velocity: [-0.1, 0.4], ramp: 0.25}
"""


def test_segments_with_ramps_and_hold_after():
    p = profile_from_yaml(SEGMENTS_YAML)
    assert p.name == 'approach_and_back' and p.n_joints == 2 and p.duration == 1.5
    np.testing.assert_allclose(p.velocity(-1.0), [0.0, 0.0])     # start_velocity
    np.testing.assert_allclose(p.velocity(0.0), [0.0, 0.0])
    np.testing.assert_allclose(p.velocity(0.25), [0.1, 0.0])     # half way up the ramp
    np.testing.assert_allclose(p.velocity(0.75), [0.2, 0.0])
    np.testing.assert_allclose(p.velocity(1.125), [0.05, 0.2])   # half way: 0.2 -> -0.1
    np.testing.assert_allclose(p.velocity(1.4), [-0.1, 0.4])
    np.testing.assert_allclose(p.velocity(10.0), [-0.1, 0.4])    # after: hold
    samples = p.sample([0.0, 0.25, 10.0])
    assert samples.shape == (3, 2)
    np.testing.assert_allclose(samples[1], [0.1, 0.0])


def test_repeat_after_plays_the_segments_again():
    p = profile_from_yaml('after: repeat\nsegments:\n'
                          '  - {duration: 1.0, velocity: [0.2]}\n'
                          '  - {duration: 0.5, velocity: [-0.2]}\n')
    assert p.duration == 1.5
    for t, v in ((0.5, 0.2), (1.2, -0.2), (1.6, 0.2), (2.9, -0.2), (1500.4, 0.2)):
        np.testing.assert_allclose(p.velocity(t), [v], err_msg=f't={t}')
    with pytest.raises(ValueError, match='finite duration'):
        profile_from_yaml('after: repeat\nsegments: [{duration: .inf, velocity: [0.1]}]')


def test_constant_speed_toward_the_fixture():
    p = constant_speed(0.2, n_joints=6, joint=0, start_time=0.5, ramp=0.1, duration=2.0)
    np.testing.assert_allclose(p.velocity(0.4), np.zeros(6))
    np.testing.assert_allclose(p.velocity(0.55), [0.1, 0, 0, 0, 0, 0])
    np.testing.assert_allclose(p.velocity(1.0), [0.2, 0, 0, 0, 0, 0])
    assert p.duration == pytest.approx(2.6)
    np.testing.assert_allclose(p.velocity(2.7), np.zeros(6))       # after: zero (default)
    forever = profile_from_dict({'type': 'constant_speed', 'speed': -0.3, 'joint': 1,
                                 'n_joints': 3})
    assert math.isinf(forever.duration)
    np.testing.assert_allclose(forever.velocity(0.0), [0.0, -0.3, 0.0])
    np.testing.assert_allclose(forever.velocity(1e6), [0.0, -0.3, 0.0])


def test_yaml_infinity_and_file(tmp_path):
    path = tmp_path / 'approach.yaml'
    path.write_text('type: constant_speed\nspeed: 0.4\nduration: .inf\n')
    p = load_profile(path)
    assert p.n_joints == 6 and math.isinf(p.duration)
    np.testing.assert_allclose(p.velocity(100.0)[0], 0.4)


@pytest.mark.parametrize('text, message', [
    ('segments: [{duration: 1, velocity: [0.1]}]\nspeed: 1', r"unknown key\(s\) \['speed'\]"),
    ('segments: [{duration: 1, velocity: [0.1], rmap: 0.1}]', r"segments\[0\]: unknown key"),
    ('n_joints: 2\nsegments: [{duration: 1, velocity: [0.1]}]', 'must have 2 entries'),
    ('segments: [{duration: 1, velocity: [.nan]}]', r'velocity\[0\] must be finite'),
    ('segments: [{duration: .nan, velocity: [0.1]}]', r'segments\[0\].duration must be finite'),
    ('segments: [{duration: -1, velocity: [0.1]}]', 'duration must be > 0'),
    ('segments: [{duration: 1, velocity: [0.1], ramp: 2}]', 'ramp must be in'),
    ('segments: [{duration: .inf, velocity: [0.1]}, {duration: 1, velocity: [0]}]',
     'only the last segment'),
    ('segments: [{duration: 1, velocity: [true]}]', 'must be a number'),
    ('n_joints: 1\nsegments: [{duration: 1}]', 'missing key velocity'),
    ('segments: [{duration: 1}]', r'velocity must be a list \(or give n_joints\)'),
    ('segments: []', 'non-empty list'),
    ('segments: [{duration: 1, velocity: [0.1]}]\nafter: loop', 'after must be one of'),
    ('type: spline\nsegments: []', 'unknown profile type'),
    ('type: constant_speed\njoint: 0', 'missing key speed'),
    ('type: constant_speed\nspeed: .nan', 'speed must be finite'),
    ('type: constant_speed\nspeed: 0.2\njoint: 6', r'joint must be in \[0, 6\)'),
    ('type: constant_speed\nspeed: 0.2\nramp: 0\nduration: 0', 'ramp \\+ duration > 0'),
    ('type: constant_speed\nspeed: 0.2\nsegments: []', 'unknown key'),
    ('[1, 2]', 'must be a mapping'),
    ('segments: [{duration: 1, velocity: [0.1]', 'not valid YAML'),
])
def test_bad_profiles_are_refused_with_a_reason(text, message):
    with pytest.raises(ValueError, match=message):
        profile_from_yaml(text)


def test_direct_construction_checks_and_nan_time():
    with pytest.raises(ValueError, match='velocity must have 2'):
        VelocityProfile((Segment(1.0, (0.1,)),), (0.0, 0.0))
    with pytest.raises(ValueError, match='at least one segment'):
        VelocityProfile((), (0.0,))
    p = constant_speed(0.1, n_joints=1)
    with pytest.raises(ValueError, match='NaN'):
        p.velocity(float('nan'))
