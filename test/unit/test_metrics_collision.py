"""Unit tests of the collision metrics on synthetic signals with known answers (Table I)."""

import json
import math

import numpy as np
import pytest

from tactile_arm.metrics.collision import (
    aggregate, collision_metrics, CollisionMetrics, moving_median, summarize_trials)

DT = 0.001
T = np.arange(3000) * DT
THR = 0.055   # N, off the grid of force values so that no sample sits on the threshold
# the gauge: 0 until 1.0 s, up at 10 N/s to 1.5 N at 1.15 s, down at 2 N/s to 0 at 1.9 s
FORCE = np.interp(T, [0.0, 1.0, 1.15, 1.9, 3.0], [0.0, 0.0, 1.5, 0.0, 0.0])
ONSET, REACT, RECOVERED, PEAK = 1.006, 1.05, 1.873, 1.5
ENGAGED = T >= REACT - 1e-9
# the command: 0.2 rad/s, reversing from the reaction on (as in Fig. 7c)
COMMAND = np.where(ENGAGED, 0.2 * np.exp(-(T - REACT + DT) / 0.03) - 0.1
                   * (1.0 - np.exp(-(T - REACT + DT) / 0.03)), 0.2)


def test_known_answers_from_engaged_flag():
    m = collision_metrics(T, FORCE, engaged=ENGAGED, onset_threshold=THR)
    assert m.collided and m.reacted and m.recovered and m.reason == ''
    assert m.onset_time == pytest.approx(ONSET)
    assert m.reaction_start_time == pytest.approx(REACT)
    assert m.reactive_time == pytest.approx(REACT - ONSET)
    assert m.recovery_end_time == pytest.approx(RECOVERED)
    assert m.recovery_time == pytest.approx(RECOVERED - ONSET)
    assert m.peak_impact_force == pytest.approx(PEAK) and m.peak_time == pytest.approx(1.15)


def test_reaction_from_commanded_velocity_matches_the_flag():
    by_flag = collision_metrics(T, FORCE, engaged=ENGAGED, onset_threshold=THR)
    by_command = collision_metrics(T, FORCE, commanded_velocity=COMMAND, onset_threshold=THR)
    assert by_command.reactive_time == pytest.approx(by_flag.reactive_time)
    six = np.zeros((T.size, 6))
    six[:, 0] = COMMAND
    by_six = collision_metrics(T, FORCE, commanded_velocity=six, onset_threshold=THR)
    assert by_six.reactive_time == pytest.approx(by_flag.reactive_time)
    none = collision_metrics(T, FORCE, onset_threshold=THR)
    assert not none.reacted and math.isnan(none.reactive_time) and 'reaction' in none.reason
    assert none.recovered   # the other metrics still come out


def test_bounce_and_quiet_time():
    bump = np.interp(T, [1.95, 2.0, 2.05], [0.0, 0.3, 0.0], left=0.0, right=0.0)
    force = FORCE + bump
    to_end = collision_metrics(T, force, engaged=ENGAGED, onset_threshold=THR)
    assert to_end.recovery_end_time > 2.04          # back to zero and staying there
    short = collision_metrics(T, force, engaged=ENGAGED, onset_threshold=THR, quiet_time=0.05)
    assert short.recovery_end_time == pytest.approx(RECOVERED)
    assert to_end.peak_impact_force == short.peak_impact_force == pytest.approx(PEAK)


def test_no_collision_gives_nan_with_a_flag():
    rng = np.random.default_rng(1)
    m = collision_metrics(T, 0.01 * rng.standard_normal(T.size), engaged=np.zeros(T.size, bool))
    assert not m.collided and not m.reacted and not m.recovered
    assert math.isnan(m.reactive_time) and math.isnan(m.peak_impact_force)
    assert 'no collision' in m.reason
    assert isinstance(m, CollisionMetrics) and set(m.as_dict()) >= {'reactive_time', 'reason'}


def test_not_recovered_and_never_reacted():
    force = np.interp(T, [0.0, 1.0, 1.1, 3.0], [0.0, 0.0, 1.0, 1.2])
    m = collision_metrics(T, force, engaged=np.zeros(T.size, bool), onset_threshold=THR)
    assert m.collided and not m.reacted and not m.recovered
    assert math.isnan(m.recovery_time)
    assert m.peak_impact_force == pytest.approx(force[-1])      # to the end of the record
    assert 'never engaged' in m.reason and 'not back' in m.reason


def test_engaged_before_the_onset_gives_a_negative_reactive_time():
    m = collision_metrics(T, FORCE, engaged=T >= 0.9, onset_threshold=THR)
    assert m.reactive_time == pytest.approx(0.9 - ONSET)


def test_noisy_gauge_with_spikes():
    rng = np.random.default_rng(7)
    noisy = FORCE + 0.01 * rng.standard_normal(T.size)
    noisy[[500, 2500]] += 0.5                     # isolated spikes before and after contact
    raw = collision_metrics(T, noisy, engaged=ENGAGED, onset_threshold=THR)
    assert raw.onset_time == pytest.approx(0.5)   # fooled by the spike: why smoothing exists
    m = collision_metrics(T, noisy, engaged=ENGAGED, onset_threshold=THR, smoothing=0.011)
    assert m.onset_time == pytest.approx(ONSET, abs=0.003)
    assert m.recovery_end_time == pytest.approx(RECOVERED, abs=0.01)
    assert m.peak_impact_force == pytest.approx(PEAK, abs=0.03)
    # debounce + quiet_time instead of smoothing
    d = collision_metrics(T, noisy, engaged=ENGAGED, onset_threshold=0.1, debounce=0.005,
                          quiet_time=0.1)
    assert d.onset_time == pytest.approx(1.01, abs=0.004)
    assert d.recovery_end_time == pytest.approx(1.15 + (1.5 - 0.1) / 2.0, abs=0.02)


def test_non_finite_samples_are_dropped_and_inputs_checked():
    force = FORCE.copy()
    force[[100, 1100, 2200]] = np.nan
    m = collision_metrics(T, force, engaged=ENGAGED, onset_threshold=THR)
    assert m.recovery_time == pytest.approx(RECOVERED - ONSET)
    with pytest.raises(ValueError, match='strictly increasing'):
        collision_metrics(T[::-1], FORCE)
    with pytest.raises(ValueError, match='differ in length'):
        collision_metrics(T, FORCE[:-1])
    with pytest.raises(ValueError, match='engaged has'):
        collision_metrics(T, FORCE, engaged=ENGAGED[:-1])
    with pytest.raises(ValueError, match='onset_threshold'):
        collision_metrics(T, FORCE, onset_threshold=float('nan'))
    assert not collision_metrics(T, np.full(T.size, np.nan)).collided


def test_moving_median_removes_a_spike():
    x = np.zeros(21)
    x[10] = 5.0
    np.testing.assert_array_equal(moving_median(x, 5), np.zeros(21))
    np.testing.assert_array_equal(moving_median(x, 1), x)


def test_aggregate_mean_std_json_safe():
    row = aggregate([1.0, 2.0, 3.0, 4.0, 5.0])
    assert row == {'mean': 3.0, 'std': pytest.approx(math.sqrt(2.5))}   # sample std, ddof = 1
    assert aggregate([1.0, 2.0, 3.0, 4.0, 5.0], ddof=0)['std'] == pytest.approx(math.sqrt(2.0))
    assert aggregate([1.0, float('nan'), 3.0], with_count=True) == {
        'mean': 2.0, 'std': pytest.approx(math.sqrt(2.0)), 'n': 2}
    assert aggregate([]) == {'mean': None, 'std': None}
    assert aggregate([4.0]) == {'mean': 4.0, 'std': None}
    json.dumps(aggregate([float('nan')]), allow_nan=False)


def test_summarize_trials_row():
    good = collision_metrics(T, FORCE, engaged=ENGAGED, onset_threshold=THR)
    late = collision_metrics(T, FORCE, engaged=T >= 1.1, onset_threshold=THR)
    stuck = collision_metrics(T, np.interp(T, [0, 1.0, 1.1, 3.0], [0, 0, 1.0, 1.0]),
                              engaged=ENGAGED, onset_threshold=THR)
    row = summarize_trials([good, late, stuck])
    assert row['trials'] == 3 and row['collided'] == 3 and row['recovered'] == 2
    assert row['reactive_time_ms']['mean'] == pytest.approx(1e3 * np.mean(
        [REACT - ONSET, 1.1 - ONSET, REACT - ONSET]))
    assert row['recovery_time_ms']['mean'] == pytest.approx(1e3 * (RECOVERED - ONSET))
    assert row['peak_force_N']['mean'] == pytest.approx((1.5 + 1.5 + 1.0) / 3.0)
    json.dumps(row, allow_nan=False)
